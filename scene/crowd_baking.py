# SPDX-License-Identifier: GPL-3.0-or-later
"""Baking a crowd plan: every found member baked on its own armature exactly as the character is
(:mod:`.baking`), the report's frames sampled in one pass for all of them, and how close any two came.
Every check runs before anything is baked, so a refused bake changes nothing."""

import json
import math

import numpy as np

from ..motion_planner import crowd as core_crowd
from ..motion_planner.problem import ProblemError
from . import baking as single_bake
from .crowds import build_crowd, check_members, crowd_members
from .owned import clear_bake, set_baked_frame_end
from .reading import SceneError
from .units import unit_scale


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
        set_baked_frame_end(scene, last)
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
