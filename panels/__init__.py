# SPDX-License-Identifier: GPL-3.0-or-later
"""The N-panel (3D viewport sidebar, tab "Motion Planner")."""

import bpy

from .. import summaries
from ..scene.reading import character_radius
from ..scene.units import scene_fps, unit_scale
from . import crowd
from .sidebar import SidebarPanel


def _active_in(context, collection, kind):
    """The active object where it is of this kind and in this collection (its own settings are shown)."""
    obj = context.active_object
    if obj is not None and obj.type == kind and collection is not None and obj.name in collection.all_objects:
        return obj
    return None


class MOTION_PLANNER_UL_motions(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_property, index=0, flt_flag=0):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False, icon='ACTION' if item.inplace_action else 'ERROR')
        row.label(text=item.kind.title())
        row.prop(item, "cost", text="")


class MOTION_PLANNER_UL_transitions(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_property, index=0, flt_flag=0):
        settings = context.scene.motion_planner
        row = layout.row(align=True)
        row.prop_search(item, "source", settings, "motions", text="")
        row.label(icon='FORWARD')
        row.prop_search(item, "target", settings, "motions", text="")
        row.prop(item, "cost", text="")


class MOTION_PLANNER_PT_main(SidebarPanel, bpy.types.Panel):
    bl_label = "Motion Planner"

    def draw(self, context):
        layout = self.layout
        col = layout.column(align=True)
        col.scale_y = 1.3
        col.operator("motion_planner.plan_path", icon='TRACKING')
        col.operator("motion_planner.bake", icon='NLA')
        row = layout.row(align=True)
        row.operator("motion_planner.clear", icon='TRASH')
        settings = context.scene.motion_planner
        col = layout.column(align=True)
        col.prop(settings, "export_target", text="Engine")
        col.prop(settings, "export_animation_name", text="Animation")
        row = col.row(align=True)
        for fmt, text in (('FBX', "Export FBX"), ('GLTF', "Export glTF")):
            op = row.operator("motion_planner.export", text=text, icon='EXPORT')
            op.format, op.target = fmt, settings.export_target
        row = layout.row(align=True)
        row.operator("motion_planner.add_goal", icon='EMPTY_SINGLE_ARROW')
        row.operator("motion_planner.add_obstacle", icon='MESH_CUBE')
        if context.scene.motion_planner.character is None:
            layout.operator("motion_planner.setup_demo_character", icon='ARMATURE_DATA')


class MOTION_PLANNER_PT_character(SidebarPanel, bpy.types.Panel):
    bl_label = "Character"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "character")
        layout.prop(settings, "forward_axis")
        layout.prop(settings, "character_radius")
        if settings.character_radius <= 0 and settings.character is not None:
            unit = unit_scale(context.scene)
            source = "posed motions" if any(m.body_radius > 0 for m in settings.motions) else "rest pose"
            layout.label(text=f"Automatic radius: {character_radius(settings, unit) * unit:.2f} m ({source})")
        layout.prop_search(settings, "start_motion", settings, "motions")


class MOTION_PLANNER_PT_goal(SidebarPanel, bpy.types.Panel):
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


class MOTION_PLANNER_PT_route(SidebarPanel, bpy.types.Panel):
    bl_label = "Route"
    bl_parent_id = "MOTION_PLANNER_PT_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "route_curve")
        sub = layout.column()
        sub.active = settings.route_curve is not None
        sub.prop(settings, "route_half_width")
        layout.prop(settings, "waypoints")
        layout.operator("motion_planner.add_waypoint", icon='EMPTY_AXIS')
        obj = _active_in(context, settings.waypoints, 'EMPTY')
        if obj is not None:
            box = layout.box()
            box.label(text=obj.name, icon='EMPTY_AXIS')
            box.prop(obj.motion_planner, "waypoint_radius")
        if settings.goal is None and (settings.route_curve is not None or settings.waypoints is not None):
            layout.label(text="No goal: the route's end is the goal", icon='INFO')


class MOTION_PLANNER_PT_obstacles(SidebarPanel, bpy.types.Panel):
    bl_label = "Obstacles"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(settings, "obstacles")
        layout.prop(settings, "bounds")
        obj = _active_in(context, settings.obstacles, 'MESH')
        if obj is not None:
            box = layout.box()
            box.label(text=obj.name, icon='MESH_CUBE')
            box.prop(obj.motion_planner, "height_override")
            box.operator("motion_planner.make_pingpong", icon='ARROW_LEFTRIGHT')


class MOTION_PLANNER_PT_motions(SidebarPanel, bpy.types.Panel):
    bl_label = "Motions"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        row = layout.row()
        row.template_list("MOTION_PLANNER_UL_motions", "", settings, "motions", settings, "active_motion_index", rows=3)
        col = row.column(align=True)
        col.operator("motion_planner.remove_motion", icon='REMOVE', text="")
        add = layout.box()
        add.prop(settings, "new_motion_action")
        add.prop(settings, "new_motion_kind")
        op = add.operator("motion_planner.add_motion", icon='ADD')
        op.kind = settings.new_motion_kind
        op.action = settings.new_motion_action.name if settings.new_motion_action else ""
        if not 0 <= settings.active_motion_index < len(settings.motions):
            return
        item = settings.motions[settings.active_motion_index]
        col = layout.column()
        col.use_property_split = True
        col.prop(item, "action")
        col.prop(item, "kind")
        col.prop(item, "cost")
        col.prop(item, "speeds")
        sub = col.column(align=True)
        sub.prop(item, "turn_min")
        sub.prop(item, "turn_max")
        sub.prop(item, "turn_step")
        col.prop(item, "turn_mode")
        sub = col.column(align=True)
        sub.prop(item, "airborne_start")
        sub.prop(item, "airborne_end")
        col.prop(item, "clearance")
        info = layout.box().column(align=True)
        info.label(text=f"In-place: {item.inplace_action.name if item.inplace_action else 'not prepared'}")
        info.label(
            text=f"Frames {item.frame_start:g}-{item.frame_end:g} at {item.source_fps:g} fps, {item.duration:.2f} s"
        )
        info.label(text=f"Root bone: {item.root_bone or '-'}")
        info.label(text=f"Body radius: {item.body_radius:.2f} m")


class MOTION_PLANNER_PT_graph(SidebarPanel, bpy.types.Panel):
    bl_label = "Behaviour Graph"
    bl_parent_id = "MOTION_PLANNER_PT_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        row = layout.row()
        row.template_list(
            "MOTION_PLANNER_UL_transitions", "", settings, "transitions", settings, "active_transition_index", rows=4
        )
        col = row.column(align=True)
        col.operator("motion_planner.add_transition", icon='ADD', text="")
        col.operator("motion_planner.remove_transition", icon='REMOVE', text="")
        layout.operator("motion_planner.default_graph", icon='NODETREE')


class MOTION_PLANNER_PT_settings(SidebarPanel, bpy.types.Panel):
    bl_label = "Planner Settings"
    bl_parent_id = "MOTION_PLANNER_PT_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.use_property_split = True
        for name in (
            "weight",
            "time_limit",
            "max_expansions",
            "time_weight",
            "horizon",
            "crossfade_frames",
            "lock_feet",
        ):
            layout.prop(settings, name)
            hint = summaries.blend_hint(settings.crossfade_frames, scene_fps(context.scene))
            if name == "crossfade_frames" and hint:
                layout.label(text=hint, icon='INFO')
        layout.operator("motion_planner.export_problem", icon='FILE_TEXT')


class MOTION_PLANNER_PT_status(SidebarPanel, bpy.types.Panel):
    bl_label = "Status"
    bl_parent_id = "MOTION_PLANNER_PT_main"

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        col = layout.column(align=True)
        if not settings.last_plan:
            col.label(text="No plan yet", icon='INFO')
        else:
            for text, icon in summaries.plan_lines(settings.plan_summary):
                col.label(text=text, icon=icon)
        if settings.last_report and settings.report_summary.valid:
            box = layout.box().column(align=True)
            for index, text in enumerate(summaries.report_lines(settings.report_summary)):
                box.label(text=text, icon='NLA' if index == 0 else 'NONE')


_classes = (
    MOTION_PLANNER_UL_motions,
    MOTION_PLANNER_UL_transitions,
    MOTION_PLANNER_PT_main,
    MOTION_PLANNER_PT_character,
    MOTION_PLANNER_PT_goal,
    MOTION_PLANNER_PT_route,
    MOTION_PLANNER_PT_obstacles,
    MOTION_PLANNER_PT_motions,
    MOTION_PLANNER_PT_graph,
    MOTION_PLANNER_PT_settings,
    MOTION_PLANNER_PT_status,
)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_classes)


def register():
    _register_classes()
    crowd.register()  # the Crowd section, after the sections it follows


def unregister():
    crowd.unregister()
    _unregister_classes()
