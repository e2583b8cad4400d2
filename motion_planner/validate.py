"""The outside checker of formats.md: replays a plan against its problem and lists what is wrong."""

import math

import numpy as np

from . import trajectory
from .geometry import ObstacleSet, disk_outside_bounds, rect_distance
from .problem import TURN_SLACK, Problem
from .route import RouteCheck

POSITION_TOLERANCE = 1e-3  # m
HEADING_TOLERANCE = 1e-3  # degrees
TIME_TOLERANCE = 1e-3  # s
BOUNDS_TOLERANCE = 0.01  # m
PENETRATION_TOLERANCE = 1e-6  # m: numerical noise only
SAMPLE_STEP = 1.0 / 60.0  # s of real time


def _angle_difference(a, b):
    return (a - b + 180.0) % 360.0 - 180.0


def _turn_allowed(motion, turn):
    tmin, tmax, step = motion.turn_range
    if turn < tmin - TURN_SLACK or turn > tmax + TURN_SLACK:
        return False
    if step == 0:
        return abs(turn - tmin) <= TURN_SLACK
    k = round((turn - tmin) / step)
    return abs(tmin + k * step - turn) <= TURN_SLACK * max(1.0, abs(turn))


def check_plan(problem: Problem, plan: dict, sample_step: float = SAMPLE_STEP) -> list[str]:
    """Reasons the plan is not acceptable (an empty list: valid)."""
    errors = []
    if not isinstance(plan, dict) or plan.get("format") != "motion-planner-plan/1":
        return ["plan: format must be \"motion-planner-plan/1\""]
    if plan.get("status") != "found":
        return [f"plan: status is {plan.get('status')!r}, not 'found'"]
    motions = {m.name: m for m in problem.motions}
    obstacles = ObstacleSet(problem.obstacles)
    x, y = problem.start_position
    heading, clock = problem.start_heading, 0.0
    previous = problem.start_motion
    cost = 0.0
    route = RouteCheck(problem)
    segments = plan.get("segments") or []
    for i, segment in enumerate(segments):
        where = f"segments[{i}]"
        name = segment.get("motion")
        motion = motions.get(name)
        if motion is None:
            errors.append(f"{where}.motion: unknown motion {name!r}")
            break
        if previous is not None:
            if (previous, name) not in problem.transitions:
                errors.append(f"{where}.motion: no transition {previous} -> {name} in the behaviour graph")
            else:
                cost += problem.transitions[(previous, name)]
        speed, turn = float(segment.get("speed", 1.0)), float(segment.get("turn", 0.0))
        if not any(abs(speed - s) <= 1e-9 for s in motion.speeds):
            errors.append(f"{where}.speed: {speed:g} is not one of {name}'s speeds {motion.speeds}")
        if not _turn_allowed(motion, turn):
            errors.append(f"{where}.turn: {turn:g} is not in {name}'s turn range {list(motion.turn_range)}")
        px, py = segment["position"]
        expected_heading = trajectory.segment_heading(heading, motion, turn)
        if math.hypot(px - x, py - y) > POSITION_TOLERANCE:
            errors.append(f"{where}.position: starts {math.hypot(px - x, py - y):.4f} m from where the previous ended")
        if abs(_angle_difference(segment["heading"], expected_heading)) > HEADING_TOLERANCE:
            errors.append(
                f"{where}.heading: {segment['heading']:g} but the previous end heading and turn give "
                f"{expected_heading:g}"
            )
        if abs(segment["start_time"] - clock) > TIME_TOLERANCE:
            errors.append(f"{where}.start_time: {segment['start_time']:g} but the previous segment ended at {clock:g}")
        duration = motion.duration / speed
        count = max(2, int(math.ceil(duration / sample_step)) + 1)
        real = np.linspace(0.0, duration, count)
        wx, wy, wh = trajectory.world_path(motion, turn, (px, py), segment["heading"], real * speed)
        times = segment["start_time"] + real
        errors += _collisions(problem, obstacles, motion, wx, wy, times, real * speed, where)
        errors += route.segment(i, wx, wy, times)
        x, y, heading, clock = float(wx[-1]), float(wy[-1]), float(wh[-1]), segment["start_time"] + duration
        cost += motion.cost + problem.settings.time_weight * duration
        previous = name
    if errors:
        return errors
    goal = problem.goal_position
    if math.hypot(x - goal[0], y - goal[1]) > problem.goal_radius + POSITION_TOLERANCE:
        errors.append(f"end: {math.hypot(x - goal[0], y - goal[1]):.3f} m from the goal, more than its radius")
    if problem.goal_heading is not None and abs(_angle_difference(heading, problem.goal_heading)) > (
        problem.goal_heading_tolerance + HEADING_TOLERANCE
    ):
        errors.append(f"end: heading {heading:g} is not within {problem.goal_heading_tolerance:g} of the goal's")
    errors += route.final(plan)
    if problem.goal_motions is not None:
        last = segments[-1]["motion"] if segments else problem.start_motion
        if last not in problem.goal_motions:
            errors.append(f"end: the last motion {last!r} is not one of {problem.goal_motions}")
    if abs(plan.get("cost", math.nan) - cost) > 1e-3 * max(1.0, abs(cost)):
        errors.append(f"cost: {plan.get('cost')} but the steps add up to {cost:g}")
    if abs(plan.get("duration", math.nan) - clock) > TIME_TOLERANCE:
        errors.append(f"duration: {plan.get('duration')} but the segments end at {clock:g}")
    return errors


def _collisions(problem, obstacles, motion, wx, wy, times, clip_times, where):
    errors = []
    r = problem.radius
    if problem.bounds is not None:
        out = disk_outside_bounds(wx, wy, r, problem.bounds)
        if out.max() > BOUNDS_TOLERANCE:
            k = int(np.argmax(out))
            errors.append(f"{where}: leaves the bounds by {out[k]:.3f} m at t={times[k]:.3f} s")
    airborne = np.zeros(len(times), bool)
    if motion.airborne is not None:
        airborne = (clip_times > motion.airborne[0]) & (clip_times < motion.airborne[1])
    for i, obstacle in enumerate(obstacles.obstacles):
        cx, cy, angle = obstacles.poses_at(i, times)
        d = rect_distance(wx, wy, cx, cy, angle, obstacles.half[i, 0], obstacles.half[i, 1])
        inside = d < r - PENETRATION_TOLERANCE
        if motion.airborne is not None and obstacle.height <= motion.clearance:
            inside &= ~airborne
        if inside.any():
            k = int(np.argmax(inside))
            errors.append(
                f"{where}: the disk penetrates obstacle \"{obstacle.name}\" by {r - d[k]:.4f} m at t={times[k]:.3f} s"
            )
    return errors
