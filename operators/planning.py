# SPDX-License-Identifier: GPL-3.0-or-later
"""Plan Path: the scene becomes a problem, the core plans it, the result is kept and drawn."""

import json
import time

import bpy
from bpy.props import BoolProperty, StringProperty

from .. import summaries
from ..modal import ModalRun, crowd_being_planned, path_being_planned
from ..motion_planner import Planner, ProblemError
from ..scene.baking import check_bakeable
from ..scene.crowds import build_crowd, clear_crowd
from ..scene.owned import (
    CROWD_PREVIEW_COLLECTION,
    PREVIEW_COLLECTION,
    clear_bake,
    remove_preview,
    restore_frame_end,
)
from ..scene.plan_problem import fingerprint
from ..scene.previews import draw_corridor_preview, draw_preview
from ..scene.reading import SceneError, bounding_box_fill, build_problem, prepare, reachable_motions
from ..scene.routes import has_route
from ..scene.units import lengths_at_unit_default, unit_scale

LOOSE_BOX_FILL = 0.85  # a mesh covering less of its box than this (a cylinder: 79%) is worth a warning
STEP_SECONDS = 0.05  # planning time per modal step, so the UI stays responsive


def finish(context, problem, plan, kept):
    """Keep and draw the plan; ``kept``: the fingerprint of the problem it was made for."""
    settings = context.scene.motion_planner
    settings.last_plan = json.dumps(plan)
    settings.last_plan_problem = kept
    if plan["status"] == "found":
        draw_preview(context.scene, problem, plan)
    elif problem is not None:
        draw_corridor_preview(context.scene, problem)  # the corridor is often why; no path is drawn
    else:
        remove_preview(context.scene)


class MOTION_PLANNER_OT_plan_path(ModalRun, bpy.types.Operator):
    """Plan a path for the character to the goal around the obstacles"""

    bl_idname = "motion_planner.plan_path"
    bl_label = "Plan Path"
    bl_options = {'REGISTER', 'UNDO'}

    cancelled_message = "Planning cancelled; the scene is as it was"
    _planner = None
    _problem = None
    _kept = ""
    _result = None

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if settings.character is None:
            cls.poll_message_set("Set the character (an armature) first")
            return False
        if settings.goal is None and not has_route(settings):
            cls.poll_message_set("Set the goal (an empty) or a route first")
            return False
        if not len(settings.motions):
            cls.poll_message_set("Add motions to the library first")
            return False
        return True

    def _start(self, context):
        self._warn_unit_defaults(context)
        self._warn_loose_boxes(context)
        try:  # planning works, but say now what would stop the bake
            check_bakeable(context.scene.motion_planner.character)
        except SceneError as error:
            self.report({'WARNING'}, f"Bake will refuse this character: {error}")
        try:
            data, problem = prepare(context)
            self._kept = fingerprint(data)
            return problem, Planner(problem)
        except (SceneError, ProblemError) as error:
            self.report({'ERROR'}, f"Cannot plan: {error}")
            return None, None

    def _warn_loose_boxes(self, context):
        settings = context.scene.motion_planner
        if settings.obstacles is None:
            return
        depsgraph = context.evaluated_depsgraph_get()
        for obj in sorted((o for o in settings.obstacles.all_objects if o.type == 'MESH'), key=lambda o: o.name):
            fill = bounding_box_fill(obj, depsgraph)
            if fill < LOOSE_BOX_FILL:
                self.report(
                    {'WARNING'},
                    f"Obstacle \"{obj.name}\" is planned as its bounding box, of which its mesh covers "
                    f"{fill:.0%} seen from above: split it into box-like objects for a closer fit",
                )

    def _warn_unit_defaults(self, context):
        settings, scale = context.scene.motion_planner, unit_scale(context.scene)
        for name, label, metres in lengths_at_unit_default(settings, scale):
            if name == "route_half_width" and settings.route_curve is None:
                continue
            value = getattr(settings, name)
            self.report(
                {'WARNING'},
                f"{label} is {value:g} scene units, {value * scale:g} m at this scene's unit scale "
                f"{scale:g}; for {metres:g} m set it to {metres / scale:g}",
            )

    def _end(self, context, plan):
        finish(context, self._problem, plan, self._kept)
        settings = context.scene.motion_planner
        if plan["status"] == "found":
            # a limit stopped the search with a plan not proved within the weight asked for
            level = 'WARNING' if settings.plan_summary.bound > settings.weight + 1e-9 else 'INFO'
            self.report({level}, summaries.plan_text(settings.plan_summary))
            return {'FINISHED'}
        unreached = sorted({m.name for m in settings.motions} - reachable_motions(settings))
        entered = {edge.target for edge in settings.transitions}
        only_first = sorted({m.name for m in settings.motions} - entered - set(unreached))
        note = (
            f" (the behaviour graph is disconnected: it never reaches {', '.join(unreached)} from the start "
            f"motion \"{settings.start_motion}\")"
            if unreached
            else f" (no transition leads into {', '.join(only_first)}, so the plan can only start with it; "
            "add transitions into it, or press Default Graph)"
            if only_first
            else ""
        )
        self.report({'ERROR'}, summaries.plan_text(settings.plan_summary) + note)
        return {'CANCELLED'}

    def execute(self, context):
        self._problem, planner = self._start(context)
        if planner is None:
            return {'CANCELLED'}
        return self._end(context, planner.run())

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        self._problem, self._planner = self._start(context)
        if self._planner is None:
            return {'CANCELLED'}
        if self._planner.result is not None:
            return self._end(context, self._planner.result)
        return self._begin_modal(context, 100)

    def _advance(self, context):
        """Plan for STEP_SECONDS; the share of the time limit used and how close it came, or None once
        the planner has a result."""
        planner = self._planner
        deadline = time.perf_counter() + STEP_SECONDS
        while self._result is None and time.perf_counter() < deadline:
            self._result = planner.step(64)
        if self._result is not None:
            return None
        status = planner.status()
        return min(99, int(100 * status["seconds"] / planner.settings.time_limit)), (
            f"Planning: {status['expansions']} expansions, {status['seconds']:.1f} s, "
            f"{status['closest_m']:.1f} m from the goal at best"
        )

    def _finish(self, context):
        return self._end(context, self._result)


class MOTION_PLANNER_OT_clear(bpy.types.Operator):
    """Remove the plan preview and the bake, leaving everything you made"""

    bl_idname = "motion_planner.clear"
    bl_label = "Clear"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if crowd_being_planned(cls) or path_being_planned(cls):  # its result would land on what was cleared
            return False
        if not (
            settings.last_plan
            or settings.last_report
            or PREVIEW_COLLECTION in bpy.data.collections
            or settings.last_crowd_plan
            or settings.last_crowd_report
            or CROWD_PREVIEW_COLLECTION in bpy.data.collections
        ):
            cls.poll_message_set("There is no plan or bake to clear")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        remove_preview(context.scene)
        if settings.character is not None:
            clear_bake(settings.character)
        settings.last_plan = ""
        settings.last_report = ""
        clear_crowd(settings)
        restore_frame_end(context.scene)
        self.report({'INFO'}, "Removed the plan preview and the bake")
        return {'FINISHED'}


class MOTION_PLANNER_OT_export_problem(bpy.types.Operator):
    """Write the scene's planning problem as JSON (for bug reports and benchmarks)"""

    bl_idname = "motion_planner.export_problem"
    bl_label = "Export Problem"
    bl_options = {'REGISTER'}

    filepath: StringProperty(subtype='FILE_PATH', default="")
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})
    crowd: BoolProperty(
        name="Crowd",
        default=False,
        description="Write the crowd's problem (motion-planner-crowd/1) instead of the character's",
    )

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if (
            settings.character is None or (settings.goal is None and not has_route(settings))
        ) and settings.crowd is None:
            cls.poll_message_set("Set the character and the goal (or a route) first")
            return False
        return True

    def execute(self, context):
        if not self.filepath:
            self.report({'ERROR'}, "Choose a file to write the problem to")
            return {'CANCELLED'}
        try:
            data = build_crowd(context) if self.crowd else build_problem(context)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot export the problem: {error}")
            return {'CANCELLED'}
        path = bpy.path.abspath(self.filepath)
        try:
            with open(path, "w", encoding="utf-8") as handle:
                json.dump(data, handle, indent=1)
        except OSError as error:
            self.report({'ERROR'}, f"Cannot write {path}: {error.strerror}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Wrote the problem to {path}")
        return {'FINISHED'}

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = bpy.path.ensure_ext(
                bpy.path.display_name_sanitized(context.scene.name) + ("_crowd" if self.crowd else "_problem"), ".json"
            )
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}


_classes = (MOTION_PLANNER_OT_plan_path, MOTION_PLANNER_OT_clear, MOTION_PLANNER_OT_export_problem)
register, unregister = bpy.utils.register_classes_factory(_classes)
