# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake to Timeline: the last plan becomes NLA strips and root-motion keys on the character (see
scene.baking), followed by its quality report."""

import json

import bpy

from .. import summaries
from ..modal import path_being_planned
from ..scene.baking import bake
from ..scene.owned import clear_bake
from ..scene.reading import SceneError
from ..scene.units import scene_fps


class MOTION_PLANNER_OT_bake(bpy.types.Operator):
    """Turn the last plan into NLA strips of the motions and root-motion keys on the character"""

    bl_idname = "motion_planner.bake"
    bl_label = "Bake to Timeline"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if path_being_planned(cls):  # the plan it would bake is about to be replaced
            return False
        if settings.character is None:
            cls.poll_message_set("Set the character first")
            return False
        if not settings.last_plan:
            cls.poll_message_set("Plan a path first")
            return False
        if settings.plan_summary.status not in ("found", ""):  # "": a plan from before summaries; bake() checks
            cls.poll_message_set("The last plan did not reach the goal")
            return False
        return True

    def execute(self, context):
        try:
            report = bake(context)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot bake: {error}")
            return {'CANCELLED'}
        except (ValueError, KeyError, RuntimeError) as error:  # a failure half way (missing bones are refused before)
            settings = context.scene.motion_planner
            if settings.character is not None:
                clear_bake(settings.character)
            settings.last_report = ""
            self.report(
                {'ERROR'},
                f"Bake failed and was removed: {error}; if a bone was renamed since Add "
                "Motion, register the motion again",
            )
            return {'CANCELLED'}
        summary = context.scene.motion_planner.report_summary
        text = summaries.report_text(summary)
        if bpy.app.background:
            print(json.dumps(report, indent=1))
        if summary.has_clearance and summary.clearance_m < 0.0:
            self.report(
                {'WARNING'},
                f"{text}; the character's disk cuts {-summary.clearance_m:.3f} m into an obstacle: check "
                "the obstacles along the path (and Radius), then plan and bake again",
            )
        else:
            hint = summaries.blend_hint(context.scene.motion_planner.crossfade_frames, scene_fps(context.scene))
            if hint and report.get("pose_pop_ratio", 0.0) > summaries.POP_LIMIT:
                self.report({'WARNING'}, f"{text}; poses pop ({report['pose_pop_ratio']:.2f}x the clips' own): {hint}")
            else:
                self.report({'INFO'}, text)
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_bake,)


register, unregister = bpy.utils.register_classes_factory(_classes)
