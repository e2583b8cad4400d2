"""A small motion library with the shape of the built-in demo character's clips, and problem builders.

Used by the benchmark suite and the tests; real scenes get their motions from clip preparation.
"""

import math

import numpy as np

from .problem import PROBLEM_FORMAT


def _root(duration, forward, left=None, turn=None, samples=11):
    times = np.linspace(0.0, duration, samples)
    f = forward(times)
    l = left(times) if left else np.zeros_like(times)
    t = turn(times) if turn else np.zeros_like(times)
    return {
        "times": times.tolist(),
        "forward": np.asarray(f, float).tolist(),
        "left": np.asarray(l, float).tolist(),
        "turn": np.asarray(t, float).tolist(),
    }


def demo_motions():
    """idle, walk (1.3 m/s, spread turns, three rates), jog (2.5 m/s), a running jump and a walking U-turn."""
    sway = lambda t: 0.02 * np.sin(2 * math.pi * t)  # noqa: E731  (the hips sway a little, as in mocap)
    u_radius, u_duration = 0.8, 2.4

    def u_forward(t):
        return u_radius * np.sin(math.pi * t / u_duration)

    def u_left(t):
        return u_radius * (1 - np.cos(math.pi * t / u_duration))

    return [
        {
            "name": "idle",
            "duration": 1.0,
            "cost": 0.6,
            "root": _root(1.0, lambda t: 0 * t, samples=2),
            "speeds": [1.0],
            "turns": [-90.0, 90.0, 45.0],
            "turn_mode": "start",
        },
        {
            "name": "walk",
            "duration": 1.0,
            "cost": 1.0,
            "root": _root(1.0, lambda t: 1.3 * t, sway),
            "speeds": [0.5, 1.0, 1.5],
            "turns": [-45.0, 45.0, 15.0],
            "turn_mode": "spread",
        },
        {
            "name": "jog",
            "duration": 0.8,
            "cost": 1.4,
            "root": _root(0.8, lambda t: 2.5 * t, samples=9),
            "speeds": [1.0],
            "turns": [-30.0, 30.0, 15.0],
            "turn_mode": "spread",
        },
        {
            "name": "jump",
            "duration": 1.2,
            "cost": 2.5,
            "root": _root(1.2, lambda t: 2.5 * t, samples=13),
            "speeds": [1.0],
            "turns": [0.0, 0.0, 0.0],
            "airborne": [0.35, 0.85],
            "clearance": 0.5,
        },
        {
            "name": "uturn",
            "duration": u_duration,
            "cost": 2.2,
            "root": _root(u_duration, u_forward, u_left, lambda t: 180.0 * t / u_duration, samples=25),
            "speeds": [1.0],
            "turns": [0.0, 0.0, 0.0],
        },
    ]


def demo_transitions():
    pairs = [
        ("idle", "idle", 0.0),
        ("idle", "walk", 0.1),
        ("walk", "walk", 0.0),
        ("walk", "idle", 0.1),
        ("walk", "jog", 0.1),
        ("jog", "jog", 0.0),
        ("jog", "walk", 0.1),
        ("jog", "jump", 0.2),
        ("jump", "jog", 0.1),
        ("jump", "walk", 0.2),
        ("walk", "uturn", 0.1),
        ("uturn", "walk", 0.0),
        ("idle", "uturn", 0.2),
    ]
    return [{"from": a, "to": b, "cost": c} for a, b, c in pairs]


def report_motions():
    """The library of issue #11's report: idle, walk, jog and jump, straight roots, turns to +-180 in
    steps of 15 degrees at the start of each clip."""

    def turnable(name, duration, distance, cost, **extra):
        motion = {
            "name": name,
            "duration": duration,
            "cost": cost,
            "root": _root(duration, lambda t: distance / duration * t, samples=11),
            "speeds": [1.0],
            "turns": [-180.0, 180.0, 15.0],
            "turn_mode": "start",
        }
        return {**motion, **extra}

    return [
        turnable("idle", 1.0, 0.0, 0.6),
        turnable("walk", 1.1, 1.45, 1.0, speeds=[0.5, 1.0, 1.5]),
        turnable("jog", 0.72, 2.0, 1.4),
        turnable("jump", 1.0, 2.4, 2.5, airborne=[0.25, 0.75], clearance=0.6),
    ]


def report_transitions():
    pairs = [
        ("idle", "walk"),
        ("walk", "walk"),
        ("walk", "jog"),
        ("jog", "jog"),
        ("jog", "jump"),
        ("jump", "jog"),
        ("jump", "walk"),
        ("walk", "idle"),
        ("jog", "walk"),
        ("idle", "idle"),
    ]
    return [{"from": a, "to": b, "cost": 0.1} for a, b in pairs]


def box(name, x, y, sx, sy, height=1.5, angle=0.0, track=None):
    obstacle = {"name": name, "center": [x, y], "size": [sx, sy], "angle": angle, "height": height}
    if track is not None:
        obstacle["track"] = track
    return obstacle


def pingpong_track(x, y, dx, dy, period, angle=0.0, phase=0.0, samples=9):
    """A cyclic back-and-forth track (the original's moving obstacles)."""
    times = np.linspace(0.0, period, samples)
    s = 0.5 - 0.5 * np.cos(2 * math.pi * (times / period + phase))
    return {
        "times": times.tolist(),
        "centers": [[x + dx * v, y + dy * v] for v in s],
        "angles": [angle] * samples,
        "cycle": True,
    }


def problem(
    start,
    goal,
    obstacles=(),
    *,
    heading=0.0,
    motion="idle",
    goal_radius=0.5,
    bounds=None,
    motions=None,
    transitions=None,
    radius=0.3,
    settings=None,
    goal_heading=None,
    goal_motions=None,
):
    data = {
        "format": PROBLEM_FORMAT,
        "character": {"position": list(start), "heading": heading, "radius": radius, "motion": motion},
        "goal": {
            "position": list(goal),
            "radius": goal_radius,
            "heading": goal_heading,
            "heading_tolerance": 30.0,
            "motions": goal_motions,
        },
        "motions": motions if motions is not None else demo_motions(),
        "transitions": transitions if transitions is not None else demo_transitions(),
        "obstacles": list(obstacles),
        "settings": settings or {"time_limit": 10.0},
    }
    if bounds is not None:
        data["bounds"] = list(bounds)
    return data
