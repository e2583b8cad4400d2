# SPDX-License-Identifier: GPL-3.0-or-later
"""Crowds: Add Crowd, Plan Crowd (modal, with progress and Esc) and Bake Crowd.

Every member of ``scene.motion_planner.crowd`` shares the scene's motion library; the core plans them
together (``motion_planner.crowd``) so that no two touch, and each found member is baked on its own
armature exactly as Bake to Timeline bakes the character.
"""

import json
import math
import random
import threading

import bpy
import numpy as np
from bpy.props import FloatProperty, IntProperty
from mathutils import Matrix, Vector

from ..modal import PLAN_CROWD, ModalRun, crowd_being_planned
from ..motion_planner import crowd as core_crowd
from ..motion_planner.problem import ProblemError
from ..scene import baking as single_bake
from ..scene.crowds import build_crowd, check_members, crowd_members
from ..scene.owned import PRE_BAKE_KEY, clear_bake, pre_bake_basis, remove_crowd_preview
from ..scene.previews import draw_crowd_preview
from ..scene.reading import SceneError, character_radius
from ..scene.units import unit_scale

CROWD_COLLECTION = "Crowd"
TOUCH_SLACK_M = core_crowd.CONTACT_TOLERANCE  # the checker's: disks may overlap this much


# --- Add Crowd -------------------------------------------------------------------------------------


def _scatter(rng, count, centre, half, spacing, tries=4000):
    """``count`` points in the square of half-size ``half`` round ``centre``, each ``spacing`` from the
    others (rejection sampling), or None where they do not fit."""
    points = []
    for _ in range(tries):
        if len(points) == count:
            break
        p = (centre[0] + rng.uniform(-half, half), centre[1] + rng.uniform(-half, half))
        if all(math.dist(p, q) >= spacing for q in points):
            points.append(p)
    return points if len(points) == count else None


def duplicate_character(source, collection, name):
    """A copy of the character object sharing its armature data and clips (linked), with copies of its
    meshes bound to it; without the source's bake (tracks, actions, pre-bake transform)."""
    copy = source.copy()
    copy.name = name
    copy.animation_data_clear()
    if PRE_BAKE_KEY in copy:
        copy.matrix_basis = pre_bake_basis(source)
        del copy[PRE_BAKE_KEY]
    collection.objects.link(copy)
    for child in source.children:
        if child.type != 'MESH':
            continue
        mesh = child.copy()  # linked mesh data
        mesh.name = f"{name} {child.name.removeprefix(source.name).strip() or 'Body'}"
        mesh.animation_data_clear()
        mesh.parent = copy
        mesh.matrix_parent_inverse = child.matrix_parent_inverse.copy()
        for modifier in mesh.modifiers:
            if modifier.type == 'ARMATURE' and modifier.object == source:
                modifier.object = copy
        collection.objects.link(mesh)
    return copy


def add_goal_empty(collection, name, x, y):
    goal = bpy.data.objects.new(name, None)
    goal.empty_display_type = 'SINGLE_ARROW'
    goal.empty_display_size = 0.4
    goal.location = (x, y, 0.0)
    collection.objects.link(goal)
    return goal


def add_crowd(context, count, spread, seed):
    """A new crowd collection of ``count`` copies of the character scattered round the 3D cursor, each with
    a goal of its own in the same area; returns the collection. Raises SceneError."""
    scene = context.scene
    settings = scene.motion_planner
    source = settings.character
    scale = unit_scale(scene)
    radius = character_radius(settings, scale)  # scene units
    spacing = 2.0 * radius + 0.2 / scale
    centre = tuple(scene.cursor.location)[:2]
    rng = random.Random(seed)
    starts = _scatter(rng, count, centre, spread / 2.0, spacing)
    goals = _scatter(rng, count, centre, spread / 2.0, spacing)
    if starts is None or goals is None:
        raise SceneError(
            f"{count} characters of radius {radius * scale:.2f} m do not fit in {spread:g} x {spread:g}: "
            "make the spread larger or the count smaller"
        )
    collection = bpy.data.collections.new(CROWD_COLLECTION)
    scene.collection.children.link(collection)
    goal_collection = bpy.data.collections.new(f"{collection.name} Goals")
    collection.children.link(goal_collection)
    basis = pre_bake_basis(source)  # where the character stood before a bake of its own
    basis = source.matrix_basis.copy() if basis is None else basis
    for i, ((x, y), (gx, gy)) in enumerate(zip(starts, goals)):
        member = duplicate_character(source, collection, f"{source.name} {i + 1:02d}")
        yaw = Matrix.Rotation(rng.uniform(-math.pi, math.pi), 4, 'Z')
        member.matrix_basis = (
            Matrix.Translation(Vector((x, y, basis.translation.z)))
            @ yaw
            @ Matrix.LocRotScale(None, basis.to_quaternion(), basis.to_scale())
        )
        member.motion_planner.goal = add_goal_empty(goal_collection, f"{member.name} Goal", gx, gy)
    settings.crowd = collection
    return collection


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
        self.cancelled = False
        self.result = None
        self.error = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _progress(self, done, total, name):
        self.done, self.total, self.name = done, total, name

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
        return run.done, f"Planning the crowd: {run.done} of {run.total} characters" + (
            f", last {run.name}" if run.name else ""
        )

    def _finish(self, context):
        run = self._run
        if run.error is not None:
            self.report({'ERROR'}, f"The crowd planner failed: {run.error}")
            return {'CANCELLED'}
        return self._end(context, run.data, run.result)


# --- Bake Crowd ------------------------------------------------------------------------------------


def shared_clock_crowd(crowd_data):
    """The parsed crowd with every member's problem on the shared clock (the scene's: time 0 is the start
    frame), as the bake keys it; the planner's own views are on each member's clock."""
    zeroed = dict(crowd_data, characters=[dict(c, start_time=0.0) for c in crowd_data["characters"]])
    try:
        return core_crowd.parse_crowd(zeroed)
    except ProblemError as error:
        raise SceneError(f"the scene gives an invalid crowd at {error.path}: {error.detail}") from None


def _member_jobs(context, settings, crowd_data, plan):
    """(armature, parsed problem, plan, segments) for every member the plan found, after every check, so
    that nothing is baked where one of them cannot be; and the others' (name, status, message)."""
    members = {a.name: a for a in crowd_members(settings)}
    crowd = shared_clock_crowd(crowd_data)
    index = {c.name: c.index for c in crowd.characters}
    unknown = sorted(set(members) - {e.get("name") for e in plan.get("characters", [])})
    if unknown:
        raise SceneError(
            f"the crowd has members the last crowd plan does not know ({', '.join(unknown[:5])}"
            f"{' ...' if len(unknown) > 5 else ''}): press Plan Crowd again"
        )
    jobs, skipped = [], []
    for entry in plan.get("characters", []):
        name = entry.get("name")
        armature = members.get(name)
        if armature is None:
            raise SceneError(f"the crowd plan's \"{name}\" is no longer in the crowd: press Plan Crowd again")
        if entry.get("status") != "found":
            message = entry.get("message", "")
            if entry.get("segments"):  # the others were planned round its partial way, not round its start
                message += "; it stands at its start, though its partial plan moves it: see min_separation_m"
            skipped.append({"name": name, "status": entry.get("status"), "message": message})
            continue
        if not entry.get("segments"):
            skipped.append({"name": name, "status": "found", "message": "starts at its goal: it stands"})
            continue
        single_bake.check_bakeable(armature)
        i = plan["characters"].index(entry)
        problem = core_crowd.character_problem(crowd, index[name])
        single_plan = core_crowd.character_plan(plan, i, shared_clock=True)
        segments = single_bake.plan_segments(context, problem, single_plan)
        jobs.append((armature, problem, single_plan, segments))
    return jobs, skipped


def min_separation(origins, radii):
    """(smallest gap between two members' disks over all frames (m), the pair, the frame index);
    origins (N, F, 2) in metres."""
    if len(origins) < 2:
        return None, None, None
    best, pair, frame = math.inf, None, None
    for i in range(len(origins) - 1):  # one member against all later ones: (N - i - 1, F)
        gaps = np.linalg.norm(origins[i + 1 :] - origins[i], axis=-1) - (radii[i] + radii[i + 1 :])[:, None]
        j, k = np.unravel_index(np.argmin(gaps), gaps.shape)
        if gaps[j, k] < best:
            best, pair, frame = float(gaps[j, k]), (i, i + 1 + j), int(k)
    return best, pair, frame


def bake_crowd(context):
    """Bake every found member of the last crowd plan; returns the crowd report (dict). Raises SceneError,
    having changed nothing."""
    scene = context.scene
    settings = scene.motion_planner
    if not settings.last_crowd_plan:
        raise SceneError("there is no crowd plan yet: press Plan Crowd first")
    plan = json.loads(settings.last_crowd_plan)
    if plan.get("status") not in ("found", "partial"):
        raise SceneError(f"the last crowd plan found no one ({plan.get('status')}): plan again")
    check_members(settings)
    crowd_data = build_crowd(context)
    jobs, skipped = _member_jobs(context, settings, crowd_data, plan)
    if not jobs:
        raise SceneError("the last crowd plan has no one to bake: plan again")

    members = crowd_members(settings)
    for armature in members:
        clear_bake(armature)
    baked = []
    wm = context.window_manager
    wm.progress_begin(0, len(jobs) + 1)
    try:
        try:
            for n, (armature, problem, single_plan, segments) in enumerate(jobs):
                planned, pose, frame_end = single_bake.bake_keys(context, armature, problem, single_plan, segments)
                baked.append((armature, problem, segments, planned, pose, frame_end))
                wm.progress_update(n)
            frame0 = scene.frame_start
            last = max(b[5] for b in baked)
            frames = np.arange(frame0, last + 1, dtype=float)
            sampled = single_bake.sample_evaluated(scene, members, frames)
            wm.progress_update(len(jobs))
            cache = {}
            reports = []
            for armature, problem, segments, planned, pose, _ in baked:
                report = single_bake.quality_report(
                    context, armature, problem, segments, planned, pose, sampled[armature.name], cache
                )
                reports.append({"name": armature.name, **report})
        except Exception:  # nothing half-baked stays behind, nor a report of it
            for armature in members:
                clear_bake(armature)
            settings.last_crowd_report = ""
            raise
        scene.frame_end = last
    finally:
        wm.progress_end()
    scale = unit_scale(scene)
    radii = {c["name"]: c["radius"] for c in crowd_data["characters"]}
    origins = np.array([sampled[a.name][0][:, :2, 3] * scale for a in members])
    gap, pair, frame = min_separation(origins, np.array([radii[a.name] for a in members]))
    report = {
        "characters": reports,
        "not_baked": skipped,
        "frames": int(len(frames)),
        "min_separation_m": gap,
        "min_separation_pair": [members[i].name for i in pair] if pair else None,
        "min_separation_frame": int(frames[frame]) if frame is not None else None,
        "plan_deviation_max_m": max(r["plan_deviation_max_m"] for r in reports),
    }
    settings.last_crowd_report = json.dumps(report)  # its update fills the crowd status
    return report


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
