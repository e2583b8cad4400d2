# SPDX-License-Identifier: GPL-3.0-or-later
"""Editing the motion library and the behaviour graph from the panel."""

import bpy
from bpy.props import IntProperty

from ..scene.motion_library import default_graph


class MOTION_PLANNER_OT_remove_motion(bpy.types.Operator):
    """Remove the active motion from the library (its actions stay in the file), and its transitions"""

    bl_idname = "motion_planner.remove_motion"
    bl_label = "Remove Motion"
    bl_options = {'REGISTER', 'UNDO'}

    index: IntProperty(default=-1, options={'SKIP_SAVE'})

    @classmethod
    def poll(cls, context):
        if not len(context.scene.motion_planner.motions):
            cls.poll_message_set("The motion library is empty")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        index = self.index if self.index >= 0 else settings.active_motion_index
        if not 0 <= index < len(settings.motions):
            self.report({'ERROR'}, "No motion is selected")
            return {'CANCELLED'}
        name = settings.motions[index].name
        settings.motions.remove(index)
        for i in reversed(range(len(settings.transitions))):
            edge = settings.transitions[i]
            if name in (edge.source, edge.target):
                settings.transitions.remove(i)
        settings.active_motion_index = min(index, len(settings.motions) - 1)
        self.report({'INFO'}, f"Removed motion \"{name}\" and its transitions")
        return {'FINISHED'}


class MOTION_PLANNER_OT_add_transition(bpy.types.Operator):
    """Add a transition to the behaviour graph"""

    bl_idname = "motion_planner.add_transition"
    bl_label = "Add Transition"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if not len(context.scene.motion_planner.motions):
            cls.poll_message_set("Add motions to the library first")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        edge = settings.transitions.add()
        edge.source = edge.target = settings.motions[max(0, settings.active_motion_index)].name
        settings.active_transition_index = len(settings.transitions) - 1
        return {'FINISHED'}


class MOTION_PLANNER_OT_remove_transition(bpy.types.Operator):
    """Remove the active transition from the behaviour graph"""

    bl_idname = "motion_planner.remove_transition"
    bl_label = "Remove Transition"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if not len(context.scene.motion_planner.transitions):
            cls.poll_message_set("The behaviour graph has no transitions")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        index = settings.active_transition_index
        if not 0 <= index < len(settings.transitions):
            self.report({'ERROR'}, "No transition is selected")
            return {'CANCELLED'}
        settings.transitions.remove(index)
        settings.active_transition_index = min(index, len(settings.transitions) - 1)
        return {'FINISHED'}


class MOTION_PLANNER_OT_default_graph(bpy.types.Operator):
    """Replace the behaviour graph with the default one for the library's motion kinds"""

    bl_idname = "motion_planner.default_graph"
    bl_label = "Default Graph"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if not len(context.scene.motion_planner.motions):
            cls.poll_message_set("Add motions to the library first")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        edges = default_graph(settings.motions)
        settings.transitions.clear()
        for source, target, cost in edges:
            edge = settings.transitions.add()
            edge.source, edge.target, edge.cost = source, target, cost
        self.report({'INFO'}, f"The behaviour graph now has {len(edges)} transitions")
        return {'FINISHED'}


_classes = (
    MOTION_PLANNER_OT_remove_motion,
    MOTION_PLANNER_OT_add_transition,
    MOTION_PLANNER_OT_remove_transition,
    MOTION_PLANNER_OT_default_graph,
)
register, unregister = bpy.utils.register_classes_factory(_classes)
