# SPDX-License-Identifier: GPL-3.0-or-later
"""The panel's Crowd section: the crowd collection, its members with their goals and variety, the buttons
and what the last crowd plan and bake came to (from typed properties: drawing parses no JSON)."""

import bpy

from ..scene.crowds import crowd_members
from ..summaries import wrap as _wrap
from .sidebar import SidebarPanel


class MOTION_PLANNER_UL_crowd(bpy.types.UIList):
    """The crowd collection's armatures (its other objects, the bodies and goals, are left out)."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_property, index=0, flt_flag=0):
        row = layout.row(align=True)
        row.label(text=item.name, icon='ARMATURE_DATA')
        row.prop(item.motion_planner, "goal", text="")

    def filter_items(self, context, data, propname):
        objects = getattr(data, propname)
        flags = [self.bitflag_filter_item if obj.type == 'ARMATURE' else 0 for obj in objects]
        order = [i for i, _ in sorted(enumerate(objects), key=lambda pair: pair[1].name)]
        return flags, [order.index(i) for i in range(len(objects))]


def active_member(settings):
    """The member the list's active row shows, or None."""
    if settings.crowd is None:
        return None
    objects = settings.crowd.all_objects
    if 0 <= settings.active_crowd_index < len(objects):
        obj = objects[settings.active_crowd_index]
        return obj if obj.type == 'ARMATURE' else None
    return None


class MOTION_PLANNER_PT_crowd(SidebarPanel, bpy.types.Panel):
    bl_label = "Crowd"
    bl_parent_id = "MOTION_PLANNER_PT_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        settings = context.scene.motion_planner
        layout = self.layout
        layout.prop(settings, "crowd")
        layout.operator("motion_planner.add_crowd", icon='COMMUNITY')
        if settings.crowd is not None:
            members = crowd_members(settings)
            layout.label(text=f"{len(members)} characters", icon='ARMATURE_DATA')
            layout.template_list(
                "MOTION_PLANNER_UL_crowd", "", settings.crowd, "all_objects", settings, "active_crowd_index", rows=4
            )
            member = active_member(settings)
            if member is not None:
                box = layout.box().column()
                box.use_property_split = True
                box.label(text=member.name, icon='ARMATURE_DATA')
                for name in ("goal", "start_delay", "speed_scale", "radius"):
                    box.prop(member.motion_planner, name)
        col = layout.column(align=True)
        col.scale_y = 1.2
        col.operator("motion_planner.plan_crowd", icon='TRACKING')
        col.operator("motion_planner.bake_crowd", icon='NLA')
        row = layout.row(align=True)
        for fmt, text in (('FBX', "Export FBX"), ('GLTF', "Export glTF")):
            op = row.operator("motion_planner.export", text=text, icon='EXPORT')
            op.format, op.crowd, op.target = fmt, True, settings.export_target  # the engine chosen above
        op = layout.operator("motion_planner.export_problem", text="Export Crowd Problem", icon='FILE_TEXT')
        op.crowd = True
        status = settings.crowd_status
        if status.plan_status:
            box = layout.box().column(align=True)
            box.label(
                text=f"{status.plan_status.replace('_', ' ').title()}: {status.found} of {status.characters} "
                f"found in {status.plan_seconds:.1f} s",
                icon='CHECKMARK' if status.plan_status == "found" else 'ERROR',
            )
            for line in _wrap(status.plan_message, 40):
                box.label(text=line)
            for line in _wrap(f"! Checker: {status.check}" if status.check else "", 40):
                box.label(text=line)
            if status.baked:
                box.label(text=f"Baked {status.baked} characters", icon='NLA')
                if status.characters > 1:
                    box.label(text=f"Closest two: {status.min_separation:.3f} m apart")
                box.label(text=f"Deviation at most {status.worst_deviation * 1000:.2f} mm")
            for line in _wrap(f"Not baked: {status.failed}" if status.failed else "", 40):
                box.label(text=line)


_classes = (MOTION_PLANNER_UL_crowd, MOTION_PLANNER_PT_crowd)
register, unregister = bpy.utils.register_classes_factory(_classes)
