# SPDX-License-Identifier: GPL-3.0-or-later
"""Add Motion: an action of the character becomes a motion of the library (see scene.motion_library)."""

import bpy
from bpy.props import EnumProperty, FloatProperty, StringProperty

from ..motion_planner import clips
from ..properties import MOTION_KINDS
from ..scene.motion_library import prepare_motion
from ..scene.units import scene_fps


class MOTION_PLANNER_OT_add_motion(bpy.types.Operator):
    """Register an action as a motion: extract its root motion, make an in-place copy, find its cycle,
    contacts and flight"""

    bl_idname = "motion_planner.add_motion"
    bl_label = "Add Motion"
    bl_options = {'REGISTER', 'UNDO'}

    action: StringProperty(name="Action", description="Name of the action (empty: the character's active action)")
    kind: EnumProperty(name="Kind", items=MOTION_KINDS, default='WALK')
    frame_start: FloatProperty(name="Start Frame", default=0.0, description="0 and 0: find it automatically")
    frame_end: FloatProperty(name="End Frame", default=0.0)
    source_fps: FloatProperty(
        name="Source FPS",
        default=0.0,
        min=0.0,
        description="Frame rate the action's keys are at (0: the scene's, with a warning)",
    )
    root_bone: StringProperty(name="Root Bone", default="", description="Empty: find the hips automatically")
    name: StringProperty(name="Name", default="", description="Motion name (empty: from the kind)")

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if settings.character is None:
            cls.poll_message_set("Set the character (an armature) first")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        action = bpy.data.actions.get(self.action) if self.action else None
        if self.action and action is None:
            self.report({'ERROR'}, f"There is no action \"{self.action}\"")
            return {'CANCELLED'}
        if action is None and settings.character.animation_data is not None:
            action = settings.character.animation_data.action
        try:
            item, notes, warnings = prepare_motion(
                context, action, self.kind, self.frame_start, self.frame_end, self.source_fps, self.root_bone, self.name
            )
        except clips.ClipError as error:
            hint = (
                f" (Source FPS is 0, so the take was read at the scene's {scene_fps(context.scene):g} fps; "
                "if it was recorded at another rate, CMU's at 120, set Source FPS)"
                if self.source_fps <= 0 and any(word in str(error) for word in ("cycle", "m/s", "flight"))
                else ""
            )
            self.report({'ERROR'}, f"Cannot add the motion: {error}{hint}")
            return {'CANCELLED'}
        for note in notes:
            self.report({'INFO'}, note)
        for warning in warnings:
            self.report({'WARNING'}, warning)
        if self.source_fps <= 0:
            self.report(
                {'WARNING'},
                f"Read \"{item.name}\" at the scene's {item.source_fps:g} fps: Blender keeps no "
                "frame rate with an action, so if the take was recorded at another rate set Source FPS "
                "(or import BVH files with Update Scene FPS, which sets the scene's to the file's)",
            )
        self.report({'INFO'}, f"Added motion \"{item.name}\" ({item.kind.lower()}, {item.duration:.2f} s)")
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_add_motion,)


register, unregister = bpy.utils.register_classes_factory(_classes)
