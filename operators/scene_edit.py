# SPDX-License-Identifier: GPL-3.0-or-later
"""Helpers that build a planning scene from the panel: a goal and obstacles at the 3D cursor."""

import bpy
from bpy.props import FloatProperty

OBSTACLES_COLLECTION_NAME = "Obstacles"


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
    verts = [(-hx, -hy, 0.0), (hx, -hy, 0.0), (hx, hy, 0.0), (-hx, hy, 0.0),
             (-hx, -hy, height), (hx, -hy, height), (hx, hy, height), (-hx, hy, height)]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


class MOTION_PLANNER_OT_add_goal(bpy.types.Operator):
    """Add an empty at the 3D cursor and make it the planning goal"""

    bl_idname = "motion_planner.add_goal"
    bl_label = "Add Goal"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No active scene")
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True

    def execute(self, context):
        goal = bpy.data.objects.new("Goal", None)
        goal.empty_display_type = 'SINGLE_ARROW'
        goal.empty_display_size = 0.5
        cursor = context.scene.cursor.location
        goal.location = (cursor.x, cursor.y, 0.0)
        context.collection.objects.link(goal)
        context.scene.motion_planner.goal = goal
        self.report({'INFO'}, f"Added goal \"{goal.name}\"")
        return {'FINISHED'}


class MOTION_PLANNER_OT_add_obstacle(bpy.types.Operator):
    """Add a box obstacle at the 3D cursor to the obstacles collection (made if missing)"""

    bl_idname = "motion_planner.add_obstacle"
    bl_label = "Add Obstacle"
    bl_options = {'REGISTER', 'UNDO'}

    size_x: FloatProperty(name="Width", default=1.0, min=0.01, unit='LENGTH')
    size_y: FloatProperty(name="Depth", default=1.0, min=0.01, unit='LENGTH')
    height: FloatProperty(name="Height", default=1.0, min=0.01, unit='LENGTH')

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No active scene")
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True

    def execute(self, context):
        collection = _obstacle_collection(context)
        mesh = _box_mesh("Obstacle", self.size_x, self.size_y, self.height)
        obstacle = bpy.data.objects.new("Obstacle", mesh)
        cursor = context.scene.cursor.location
        obstacle.location = (cursor.x, cursor.y, 0.0)
        collection.objects.link(obstacle)
        self.report({'INFO'}, f"Added obstacle \"{obstacle.name}\" to \"{collection.name}\"")
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_add_goal, MOTION_PLANNER_OT_add_obstacle)
register, unregister = bpy.utils.register_classes_factory(_classes)
