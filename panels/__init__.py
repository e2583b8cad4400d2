# SPDX-License-Identifier: GPL-3.0-or-later
"""The N-panel (3D viewport sidebar, tab "Motion Planner")."""

import bpy

PANEL_CATEGORY = "Motion Planner"


class _MotionPlannerPanel:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = PANEL_CATEGORY


class MOTION_PLANNER_PT_main(_MotionPlannerPanel, bpy.types.Panel):
    bl_label = "Motion Planner"

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        row.operator("motion_planner.add_goal", icon='EMPTY_SINGLE_ARROW')
        row.operator("motion_planner.add_obstacle", icon='MESH_CUBE')


class MOTION_PLANNER_PT_character(_MotionPlannerPanel, bpy.types.Panel):
    bl_label = "Character"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "character")
        layout.prop(settings, "forward_axis")
        layout.prop(settings, "character_radius")
        layout.prop(settings, "start_motion")


class MOTION_PLANNER_PT_goal(_MotionPlannerPanel, bpy.types.Panel):
    bl_label = "Goal"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "goal")
        layout.prop(settings, "goal_radius")
        layout.prop(settings, "goal_use_heading")
        sub = layout.column()
        sub.active = settings.goal_use_heading
        sub.prop(settings, "goal_heading_tolerance")
        layout.prop(settings, "goal_end_at_rest")


class MOTION_PLANNER_PT_obstacles(_MotionPlannerPanel, bpy.types.Panel):
    bl_label = "Obstacles"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "obstacles")
        layout.prop(settings, "bounds")
        obj = context.active_object
        if obj is not None and obj.type == 'MESH':
            layout.prop(obj.motion_planner, "height_override", text=f"{obj.name} Height")


class MOTION_PLANNER_PT_settings(_MotionPlannerPanel, bpy.types.Panel):
    bl_label = "Planner Settings"
    bl_parent_id = "MOTION_PLANNER_PT_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        for name in ("weight", "time_limit", "max_expansions", "time_weight", "horizon", "crossfade_frames"):
            layout.prop(settings, name)


_classes = (
    MOTION_PLANNER_PT_main,
    MOTION_PLANNER_PT_character,
    MOTION_PLANNER_PT_goal,
    MOTION_PLANNER_PT_obstacles,
    MOTION_PLANNER_PT_settings,
)
register, unregister = bpy.utils.register_classes_factory(_classes)
