# SPDX-License-Identifier: GPL-3.0-or-later
"""Crowds: Add Crowd, Plan Crowd (modal, with progress and Esc) and Bake Crowd.

Every member of ``scene.motion_planner.crowd`` shares the scene's motion library; the core plans them
together (``motion_planner.crowd``) so that no two touch, and each found member is baked on its own
armature exactly as Bake to Timeline bakes the character.
"""

import json
import threading
import time

import bpy
from bpy.props import FloatProperty, IntProperty

from ..modal import PLAN_CROWD, ModalRun, crowd_being_planned
from ..motion_planner import crowd as core_crowd
from ..motion_planner.problem import ProblemError
from ..scene.crowd_baking import bake_crowd
from ..scene.crowds import add_crowd, build_crowd, crowd_members
from ..scene.owned import clear_bake, remove_crowd_preview
from ..scene.previews import draw_crowd_preview
from ..scene.reading import SceneError

TOUCH_SLACK_M = core_crowd.CONTACT_TOLERANCE  # the checker's: disks may overlap this much


class MOTION_PLANNER_OT_add_crowd(bpy.types.Operator):
    """Duplicate the character (sharing its clips) round the 3D cursor into a new crowd, each with its own goal"""

    bl_idname = "motion_planner.add_crowd"
    bl_label = "Add Crowd"
    bl_options = {'REGISTER', 'UNDO'}

    count: IntProperty(name="Count", default=20, min=1, max=500, description="How many characters")
    spread: FloatProperty(
        name="Spread",
        default=10.0,
        min=0.5,
        unit='LENGTH',
        description="Side of the square round the 3D cursor the starts and goals are scattered in",
    )
    seed: IntProperty(name="Seed", default=0, min=0, description="Random seed of the placement")

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if settings.character is None:
            cls.poll_message_set("Set the character (an armature) first")
            return False
        if not len(settings.motions):
            cls.poll_message_set("Add motions to the library first")
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True

    def execute(self, context):
        try:
            collection = add_crowd(context, self.count, self.spread, self.seed)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot add a crowd: {error}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Added the crowd \"{collection.name}\" of {self.count} characters with their goals")
        return {'FINISHED'}


# --- Plan Crowd ------------------------------------------------------------------------------------


def store_plan(settings, plan):
    """Keep the crowd plan and what the panel shows of it."""
    settings.last_crowd_plan = json.dumps(plan)  # its update fills the crowd status (summaries.fill_crowd_plan)


def plan_summary(plan):
    entries = plan.get("characters", [])
    found = sum(e.get("status") == "found" for e in entries)
    text = (
        f"{plan.get('status')}: {plan.get('message', '')} - {found} of {len(entries)} characters found in "
        f"{plan.get('stats', {}).get('seconds', 0.0):.1f} s"
    )
    failed = [f"{e['name']} ({e.get('status')}: {e.get('message', '')})" for e in entries if e.get("status") != "found"]
    return text + ("; not found: " + "; ".join(failed[:5]) + (" ..." if len(failed) > 5 else "") if failed else "")


class _CrowdRun:
    """The core's crowd planner running off the UI thread: it is plain Python and numpy and touches no
    Blender data; progress and the cancel flag pass through this object."""

    def __init__(self, data):
        self.plan_crowd = core_crowd.plan_crowd
        self.data = data
        self.done, self.total, self.name = 0, len(data["characters"]), ""
        self.since = time.monotonic()  # when the last character was done
        self.cancelled = False
        self.result = None
        self.error = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _progress(self, done, total, name):
        self.done, self.total, self.name = done, total, name
        self.since = time.monotonic()

    def status(self):
        """The status bar's text: how far, and how long the character being planned has taken."""
        text = f"Planning the crowd: {self.done} of {self.total} characters"
        text += f", last {self.name}" if self.name else ""
        waited = time.monotonic() - self.since
        return text + (f"; the next for {waited:.0f} s" if waited >= 1.0 and self.done < self.total else "")

    def _run(self):
        try:
            self.result = self.plan_crowd(self.data, progress=self._progress, cancel=lambda: self.cancelled)
        except Exception as error:  # reported on the UI thread: a bug in the core, never a traceback there
            self.error = error


class MOTION_PLANNER_OT_plan_crowd(ModalRun, bpy.types.Operator):
    """Plan every crowd member to its goal around the obstacles and each other"""

    bl_idname = PLAN_CROWD
    bl_label = "Plan Crowd"
    bl_options = {'REGISTER', 'UNDO'}

    timer_interval = 0.1  # the planner runs on its own thread: the timer only shows its progress
    cancelled_message = "Crowd planning cancelled; the scene is as it was"
    _run = None
    _scene = None

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if crowd_being_planned(cls):
            return False
        if settings.crowd is None:
            cls.poll_message_set("Set the crowd (a collection of armatures) first, or press Add Crowd")
            return False
        if not len(settings.motions):
            cls.poll_message_set("Add motions to the library first")
            return False
        return True

    def _read(self, context):
        try:
            data = build_crowd(context)
            core_crowd.parse_crowd(data)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot plan the crowd: {error}")
            return None
        except ProblemError as error:
            self.report(
                {'ERROR'}, f"Cannot plan the crowd: the scene gives an invalid crowd at {error.path}: {error.detail}"
            )
            return None
        return data

    def _end(self, context, data, plan):
        scene = self._scene or context.scene  # the scene it was started in, should the user switch
        settings = scene.motion_planner
        store_plan(settings, plan)
        if plan.get("status") in ("found", "partial"):
            draw_crowd_preview(scene, data, plan)
            # the independent checker, on the plan as kept: a contact is shown, not baked unnoticed
            problems = core_crowd.validate_crowd(data, plan)
            settings.crowd_status.check = "; ".join(problems[:3]) + (" ..." if len(problems) > 3 else "")
            if problems:
                self.report(
                    {'WARNING'}, f"{plan_summary(plan)}; the crowd checker finds: {settings.crowd_status.check}"
                )
                return {'FINISHED'}
        else:
            remove_crowd_preview()
        if plan.get("status") == "found":
            self.report({'INFO'}, plan_summary(plan))
            return {'FINISHED'}
        if plan.get("status") == "partial":
            self.report({'WARNING'}, plan_summary(plan))
            return {'FINISHED'}
        self.report({'ERROR'}, plan_summary(plan))
        return {'CANCELLED'}

    def execute(self, context):
        data = self._read(context)
        if data is None:
            return {'CANCELLED'}
        wm = context.window_manager
        wm.progress_begin(0, len(data["characters"]))
        try:
            plan = core_crowd.plan_crowd(data, progress=lambda done, total, name: wm.progress_update(done))
        finally:
            wm.progress_end()
        return self._end(context, data, plan)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        data = self._read(context)
        if data is None:
            return {'CANCELLED'}
        self._run = _CrowdRun(data)
        self._scene = context.scene
        started = self._begin_modal(context, max(1, self._run.total))
        self._run.thread.start()
        return started

    def _stop(self):
        """Stop the planner's thread and wait for it: nothing may touch the plan after the modal ends."""
        if self._run is not None and self._run.thread.is_alive():
            self._run.cancelled = True
            self._run.thread.join()

    def _advance(self, context):
        run = self._run
        if not run.thread.is_alive():
            return None
        return run.done, run.status()

    def _finish(self, context):
        run = self._run
        if run.error is not None:
            self.report({'ERROR'}, f"The crowd planner failed: {run.error}")
            return {'CANCELLED'}
        return self._end(context, run.data, run.result)


# --- Bake Crowd ------------------------------------------------------------------------------------


def bake_summary(report):
    gap = report["min_separation_m"]
    text = (
        f"Baked {len(report['characters'])} characters over {report['frames']} frames: deviation at most "
        f"{report['plan_deviation_max_m'] * 1000:.2f} mm, "
    )
    text += (
        f"closest two {gap:.3f} m apart ({' and '.join(report['min_separation_pair'])} at frame "
        f"{report['min_separation_frame']})"
        if gap is not None
        else "a crowd of one"
    )
    if report["not_baked"]:
        text += "; not baked: " + "; ".join(
            f"{s['name']} ({s['status']}: {s['message']})" for s in report["not_baked"][:5]
        )
    return text


class MOTION_PLANNER_OT_bake_crowd(bpy.types.Operator):
    """Bake every planned crowd member as Bake to Timeline bakes the character, each on its own armature"""

    bl_idname = "motion_planner.bake_crowd"
    bl_label = "Bake Crowd"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if crowd_being_planned(cls):
            return False
        if settings.crowd is None:
            cls.poll_message_set("Set the crowd first")
            return False
        if not settings.last_crowd_plan:
            cls.poll_message_set("Plan the crowd first")
            return False
        if settings.crowd_status.plan_status not in ("found", "partial"):
            cls.poll_message_set("The last crowd plan found no one")
            return False
        return True

    def execute(self, context):
        settings = context.scene.motion_planner
        try:
            report = bake_crowd(context)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot bake the crowd: {error}")
            return {'CANCELLED'}
        except (ValueError, KeyError, RuntimeError) as error:  # e.g. a bone renamed since Add Motion
            for armature in crowd_members(settings):
                clear_bake(armature)
            settings.last_crowd_report = ""
            self.report(
                {'ERROR'},
                f"Crowd bake failed and was removed: {error}; if a bone was renamed since Add "
                "Motion, register the motion again",
            )
            return {'CANCELLED'}
        level = (
            {'WARNING'}
            if report["not_baked"]
            or (report["min_separation_m"] is not None and report["min_separation_m"] < -TOUCH_SLACK_M)
            else {'INFO'}
        )
        self.report(level, bake_summary(report))
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_add_crowd, MOTION_PLANNER_OT_plan_crowd, MOTION_PLANNER_OT_bake_crowd)
register, unregister = bpy.utils.register_classes_factory(_classes)
