# SPDX-License-Identifier: GPL-3.0-or-later
"""Add Demo Character: the built-in procedural humanoid and its motions (see scene.demo_character)."""

import bpy

from ..motion_planner import clips
from ..scene.demo_character import setup_demo_character
from ..scene.units import unit_scale


class MOTION_PLANNER_OT_setup_demo_character(bpy.types.Operator):
    """Add the built-in procedural character with idle, walk, jog and jump motions and a behaviour graph"""

    bl_idname = "motion_planner.setup_demo_character"
    bl_label = "Add Demo Character"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        if len(settings.motions):
            self.report(
                {'ERROR'},
                "The scene already has a motion library; remove its motions first "
                "(or use a new scene) so that nothing of yours is replaced",
            )
            return {'CANCELLED'}
        scale = unit_scale(context.scene)
        if abs(scale - 1.0) > 1e-9:
            self.report(
                {'ERROR'},
                f"The demo character is built in metres and this scene's Unit Scale is {scale:g}: try it in "
                "a scene with Unit Scale 1 (Scene Properties > Units)",
            )
            return {'CANCELLED'}
        try:
            armature = setup_demo_character(context)
        except (clips.ClipError, ValueError) as error:  # a bug in the generator, not in the user's scene
            self.report({'ERROR'}, f"Could not prepare the demo clips: {error}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Added \"{armature.name}\" with motions {', '.join(m.name for m in settings.motions)}")
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_setup_demo_character,)


register, unregister = bpy.utils.register_classes_factory(_classes)
