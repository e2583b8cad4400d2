"""One round of the crowd's prioritized planning: the index of those planned so far and of those still
to come, and one character planned against it (its plan an entry of the crowd plan, on the shared clock).
"""

import copy
import dataclasses
import math
import time

import numpy as np

from .crowd_index import CrowdIndex, GoalClock, Others, root_knots
from .planner import PLAN_FORMAT, Planner, collision_margin

SAMPLE_STEP = 1.0 / 60.0  # s on the shared clock
START_GRACE = 2.0  # s
GHOST_MARGIN = 0.05  # m


def shifted(entry, shift):
    plan = {key: copy.deepcopy(value) for key, value in entry.items() if key not in ("name", "start_time")}
    plan["format"] = PLAN_FORMAT
    for segment in plan.get("segments") or []:
        segment["start_time"] = float(segment["start_time"]) + shift
    if plan.get("end"):
        plan["end"]["time"] = float(plan["end"]["time"]) + shift
        plan["duration"] = plan["end"]["time"]
    return plan


def _entry(character, result):
    """A single plan (own clock) as the crowd plan's entry (shared clock)."""
    entry = {"name": character.name}
    entry.update(shifted(result, character.start_time))
    del entry["format"]
    entry["start_time"] = character.start_time
    if entry.get("end") is None:
        entry["end"] = {
            "time": character.start_time,
            "position": list(character.problem.start_position),
            "heading": character.problem.start_heading,
        }
        entry["duration"] = character.start_time
    return entry


def knots(character, entry):
    """(times, x, y) of a crowd plan entry's root path on the shared clock."""
    segments = entry.get("segments") or []
    return root_knots(character.problem, segments, clock_offset=0.0)


def _trajectory_clear(index, character, entry, speed, owner):
    """Whether a plan made in an earlier round still keeps clear of everything in ``index``: its path
    sampled at the knots and every 1/60 s with the planner's clearance, and its end where it stands."""
    t, x, y = knots(character, entry)
    dense = np.union1d(t, np.arange(0.0, t[-1], SAMPLE_STEP))
    xs, ys = np.interp(dense, t, x), np.interp(dense, t, y)
    clearance = character.radius + collision_margin(character.radius, speed)
    if index.near(xs, ys, dense, clearance, ignore=owner).any():
        return False
    return bool(index.clear_from([x[-1]], [y[-1]], [t[-1]], character.radius + 1e-3, ignore=owner)[0])


class RoundIndex:
    """One round's index of the crowd: the paths planned so far, and the start poses of those still to
    come. Those not planned yet stand at their start until their start_time, and are given START_GRACE
    more to get away (a character planned later could not leave a start that others pass right after it),
    held GHOST_MARGIN wider than they are: planned later, they keep the planner's margins and the
    others' bends from those who passed them, and must not find themselves boxed in at the start."""

    def __init__(self, crowd, box, reach, ghosts=True):
        self.crowd = crowd
        self.index = CrowdIndex(box, reach)
        self.ghosts = {
            c.index: self.index.add_hold(
                c.index, *c.problem.start_position, c.radius + GHOST_MARGIN, 0.0, c.start_time + START_GRACE
            )
            for c in (crowd.characters if ghosts else ())
        }

    def commit(self, i, entry):
        """Character ``i``'s plan is kept: its path says where it is from now on."""
        character = self.crowd.characters[i]
        t, x, y = knots(character, entry)
        self.index.add_path(i, t, x, y, character.radius)
        self.passed_on(i)

    def passed_on(self, i):
        """Character ``i`` is planned (its path may not be known here): its start pose ends at its
        start_time, as it does once the path is in."""
        if i in self.ghosts:
            self.index.end_hold(self.ghosts[i], self.crowd.characters[i].start_time)

    def reusable(self, i, entry, speed):
        """Whether ``entry``, a plan for ``i`` made against less than this index holds, may be kept."""
        character = self.crowd.characters[i]
        return entry["status"] != "cancelled" and _trajectory_clear(self.index, character, entry, speed, i)


def plan_character(crowd, index, i, speed, cancel=None):
    """Character ``i``'s entry, planned against the paths and poses in ``index`` (its ``stats.seconds``
    the time it took)."""
    started = time.perf_counter()
    character = crowd.characters[i]
    p = character.problem
    free = index.free_from(*p.goal_position, p.goal_radius, p.radius + 1e-3, ignore=i)
    if math.isinf(free):
        taken = _goal_taker(crowd, index, character)
        result = _not_planned(
            character,
            "no_path",
            f"its goal is taken for good by {taken} standing there (planned earlier); it waits at its start",
        )
    else:
        problem = _free_goal(index, character)
        clock = GoalClock(index, problem, i)
        others = Others(
            index,
            character.start_time,
            speed,
            owner=i,
            cache=crowd.__dict__.setdefault("_planner_cache", {}),
            goal_free=free,
            cost_per_second=_cost_per_second(p),
            goal_clock=clock if math.isfinite(clock.earliest) else None,
        )
        result = Planner(problem, cancel=cancel, others=others).run()
    entry = _entry(character, result)
    entry.setdefault("stats", {})["seconds"] = time.perf_counter() - started
    return entry


def kept(entry, started):
    """A copy of an entry made earlier, its ``stats.seconds`` the time spent on it since ``started``."""
    entry = copy.deepcopy(entry)
    entry.setdefault("stats", {})["seconds"] = time.perf_counter() - started
    return entry


def cancelled_entry(character):
    return _entry(character, _not_planned(character, "cancelled", "planning was cancelled"))


def plan_round(crowd, order, previous, speed, box, reach, progress, cancel):
    """Plan every character in ``order``, reusing ``previous`` entries that are still clear."""
    state = RoundIndex(crowd, box, reach)
    entries, cancelled = {}, False
    for done, i in enumerate(order, start=1):
        started = time.perf_counter()
        entry = previous.get(i)
        if entry is not None and entry["status"] == "found" and state.reusable(i, entry, speed):
            entry = kept(entry, started)
        elif cancelled:
            entry = kept(cancelled_entry(crowd.characters[i]), started)
        else:
            entry = plan_character(crowd, state.index, i, speed, cancel)
            cancelled = entry["status"] == "cancelled"
        state.commit(i, entry)
        entries[i] = entry
        if progress is not None:
            progress(done, len(order), crowd.characters[i].name)
    return entries, cancelled


def _free_goal(index, character, least=0.05):
    """The character's problem with its goal disk narrowed, where others stand in part of it for ever,
    to the widest disk inside it that none of them touches (a plan ending there ends in the goal)."""
    p = character.problem
    gx, gy = p.goal_position
    held = [
        (x, y, r)
        for owner, x, y, r, until in zip(
            index.hold_owner, index.hold_x, index.hold_y, index.hold_radius, index.hold_until
        )
        if owner != character.index and math.isinf(until) and math.hypot(x - gx, y - gy) < p.goal_radius + r + p.radius
    ]
    if not held:
        return p
    k = np.linspace(-p.goal_radius, p.goal_radius, 21)
    cx, cy = (v.ravel() for v in np.meshgrid(gx + k, gy + k))
    room = p.goal_radius - np.hypot(cx - gx, cy - gy)  # stays inside the goal
    for x, y, r in held:
        room = np.minimum(room, np.hypot(cx - x, cy - y) - r - p.radius - 1e-3)  # keeps clear of the one standing
    best = int(np.argmax(room))
    if room[best] < least:
        return p
    return dataclasses.replace(p, goal_position=(float(cx[best]), float(cy[best])), goal_radius=float(room[best]))


def _cost_per_second(problem):
    """The least any motion costs per second of playback (at its fastest rate)."""
    tw = problem.settings.time_weight
    return min((m.cost + tw * m.duration / max(m.speeds)) / (m.duration / max(m.speeds)) for m in problem.motions)


def _goal_taker(crowd, index, character):
    """The name of a character standing for ever where this one's goal is."""
    p = character.problem
    for owner, x, y, r, until in zip(index.hold_owner, index.hold_x, index.hold_y, index.hold_radius, index.hold_until):
        if (
            owner != character.index
            and math.isinf(until)
            and math.hypot(x - p.goal_position[0], y - p.goal_position[1]) < p.goal_radius + r + p.radius
        ):
            return f"\"{crowd.characters[owner].name}\""
    return "others"


def _not_planned(character, status, message):
    p = character.problem
    return {
        "format": PLAN_FORMAT,
        "status": status,
        "message": message,
        "cost": 0.0,
        "duration": 0.0,
        "segments": [],
        "end": {"time": 0.0, "position": list(p.start_position), "heading": p.start_heading},
        "stats": {"expansions": 0, "generated": 0, "seconds": 0.0},
    }
