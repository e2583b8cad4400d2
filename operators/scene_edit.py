# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers that build a planning scene from the panel: a goal and obstacles at the 3D cursor."""

import re

import bpy
from bpy.props import EnumProperty, FloatProperty
from mathutils import Vector

from ..animation.clip_data import channelbag
from ..scene.units import apply_metre_defaults, unit_scale

OBSTACLES_COLLECTION_NAME = "Obstacles"
WAYPOINTS_COLLECTION_NAME = "Waypoints"


def _obstacle_collection(context):
    """The scene's obstacle collection, created and linked to the scene if there is none yet."""
    settings = context.scene.motion_planner
    if settings.obstacles is None:
        collection = bpy.data.collections.new(OBSTACLES_COLLECTION_NAME)
        context.scene.collection.children.link(collection)
        settings.obstacles = collection
    return settings.obstacles


def _box_mesh(name, size_x, size_y, height):
    """A box mesh standing on the ground plane with its origin at the bottom centre."""
    hx, hy = size_x / 2.0, size_y / 2.0
    verts = [
        (-hx, -hy, 0.0),
        (hx, -hy, 0.0),
        (hx, hy, 0.0),
        (-hx, hy, 0.0),
        (-hx, -hy, height),
        (hx, -hy, height),
        (hx, hy, height),
        (-hx, hy, height),
    ]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def _empty_at_cursor(context, name, display, size, collection):
    """A new empty on the ground under the 3D cursor, linked into ``collection``."""
    empty = bpy.data.objects.new(name, None)
    empty.empty_display_type, empty.empty_display_size = display, size
    cursor = context.scene.cursor.location
    empty.location = (cursor.x, cursor.y, 0.0)
    collection.objects.link(empty)
    return empty


def _metre_defaults_note(context):
    """Set the lengths still at their scene-unit default to metres (see scene.units); what to add to the
    operator's report about it."""
    scaled = apply_metre_defaults(context.scene.motion_planner, unit_scale(context.scene))
    return f" ({', '.join(scaled)} set to metres in this scene's units)" if scaled else ""


class _AddAtCursor:
    """Adding objects needs a scene in Object Mode."""

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No active scene")
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True


class MOTION_PLANNER_OT_add_goal(_AddAtCursor, bpy.types.Operator):
    """Add an empty at the 3D cursor and make it the planning goal"""

    bl_idname = "motion_planner.add_goal"
    bl_label = "Add Goal"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        goal = _empty_at_cursor(context, "Goal", 'SINGLE_ARROW', 0.5, context.collection)
        context.scene.motion_planner.goal = goal
        self.report({'INFO'}, f"Added goal \"{goal.name}\"{_metre_defaults_note(context)}")
        return {'FINISHED'}


class MOTION_PLANNER_OT_add_waypoint(_AddAtCursor, bpy.types.Operator):
    """Add an empty at the 3D cursor to the waypoints collection (made if missing): passed after the others"""

    bl_idname = "motion_planner.add_waypoint"
    bl_label = "Add Waypoint"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        settings = context.scene.motion_planner
        if settings.waypoints is None:
            collection = bpy.data.collections.new(WAYPOINTS_COLLECTION_NAME)
            context.scene.collection.children.link(collection)
            settings.waypoints = collection
        collection = settings.waypoints
        note = _metre_defaults_note(context)  # before the radius is read for the empty's size
        # named to sort after the ones there, as waypoints are taken in name order
        numbers = [
            int(m.group(1))
            for o in collection.all_objects
            if o.type == 'EMPTY'
            for m in [re.search(r"(\d+)\D*$", o.name)]
            if m
        ]
        name = f"Waypoint {max(numbers, default=0) + 1:03d}"
        # drawn as big as the radius it is passed within
        waypoint = _empty_at_cursor(context, name, 'SPHERE', settings.goal_radius, collection)
        self.report({'INFO'}, f"Added waypoint \"{waypoint.name}\" to \"{collection.name}\"{note}")
        return {'FINISHED'}


class MOTION_PLANNER_OT_add_obstacle(_AddAtCursor, bpy.types.Operator):
    """Add a box obstacle at the 3D cursor to the obstacles collection (made if missing)"""

    bl_idname = "motion_planner.add_obstacle"
    bl_label = "Add Obstacle"
    bl_options = {'REGISTER', 'UNDO'}

    size_x: FloatProperty(name="Width", default=1.0, min=0.01, unit='LENGTH')
    size_y: FloatProperty(name="Depth", default=1.0, min=0.01, unit='LENGTH')
    height: FloatProperty(name="Height", default=1.0, min=0.01, unit='LENGTH')

    def execute(self, context):
        collection = _obstacle_collection(context)
        mesh = _box_mesh("Obstacle", self.size_x, self.size_y, self.height)
        obstacle = bpy.data.objects.new("Obstacle", mesh)
        cursor = context.scene.cursor.location
        obstacle.location = (cursor.x, cursor.y, 0.0)
        collection.objects.link(obstacle)
        self.report({'INFO'}, f"Added obstacle \"{obstacle.name}\" to \"{collection.name}\"")
        return {'FINISHED'}


def key_pingpong(obj, axis, speed, distance, frame_start, fps):
    """Cyclic location keys: out ``distance`` along the axis at ``speed`` and back, repeating forever."""
    if axis == 'LOCAL_X':
        direction = obj.matrix_world.to_3x3().normalized() @ Vector((1.0, 0.0, 0.0))
        direction.z = 0.0
        direction.normalize()
    else:
        direction = Vector((1.0, 0.0, 0.0))
    if obj.parent is not None:  # keys are in the parent's space
        direction = obj.parent.matrix_world.to_3x3().inverted() @ direction
    animation = obj.animation_data
    if animation is not None and animation.action is not None:
        bag = channelbag(animation.action, getattr(animation, "action_slot", None))
        for fcurve in [fc for fc in (bag.fcurves if bag else []) if fc.data_path == "location"]:
            bag.fcurves.remove(fcurve)
    half = distance / speed * fps
    start = obj.location.copy()
    for frame, offset in ((frame_start, 0.0), (frame_start + half, distance), (frame_start + 2 * half, 0.0)):
        obj.location = start + direction * offset
        obj.keyframe_insert("location", frame=frame)
    obj.location = start
    animation = obj.animation_data
    bag = channelbag(animation.action, getattr(animation, "action_slot", None))
    for fcurve in bag.fcurves:
        if fcurve.data_path == "location":
            for point in fcurve.keyframe_points:
                point.interpolation = 'LINEAR'
            if not any(m.type == 'CYCLES' for m in fcurve.modifiers):
                fcurve.modifiers.new('CYCLES')


class MOTION_PLANNER_OT_make_pingpong(bpy.types.Operator):
    """Key the selected obstacles to move back and forth, cyclically"""

    bl_idname = "motion_planner.make_pingpong"
    bl_label = "Move Back and Forth"
    bl_options = {'REGISTER', 'UNDO'}

    axis: EnumProperty(
        name="Axis",
        items=(
            ('GLOBAL_X', "Global X", "Along the world's X axis"),
            ('LOCAL_X', "Local X", "Along the obstacle's own X axis"),
        ),
        default='GLOBAL_X',
    )
    speed: FloatProperty(name="Speed", default=1.0, min=0.01, unit='VELOCITY')
    distance: FloatProperty(name="Distance", default=4.0, min=0.01, unit='LENGTH')

    @classmethod
    def poll(cls, context):
        if not [o for o in context.selected_objects if o.type == 'MESH']:
            cls.poll_message_set("Select the obstacles (mesh objects) to move")
            return False
        return True

    def execute(self, context):
        scene = context.scene
        fps = scene.render.fps / scene.render.fps_base
        moved = []
        for obj in context.selected_objects:
            if obj.type != 'MESH':
                continue
            if obj.animation_data is not None and obj.animation_data.action is not None:
                self.report({'WARNING'}, f"\"{obj.name}\" is already animated; its location keys are replaced")
            key_pingpong(obj, self.axis, self.speed, self.distance, scene.frame_start, fps)
            moved.append(obj.name)
        self.report({'INFO'}, f"{len(moved)} obstacle(s) now move back and forth: {', '.join(moved)}")
        return {'FINISHED'}


_classes = (
    MOTION_PLANNER_OT_add_goal,
    MOTION_PLANNER_OT_add_waypoint,
    MOTION_PLANNER_OT_add_obstacle,
    MOTION_PLANNER_OT_make_pingpong,
)
register, unregister = bpy.utils.register_classes_factory(_classes)
