"""Crowd scenarios drawn from a seed, for the benchmark, the tests and the fuzzer (the demo character's
motions of :mod:`motion_planner.examples`)."""

import math

import numpy as np

from .crowd import CROWD_FORMAT


def _examples():
    """The example library, imported when a scene is made: it is a developer tool the extension's zip
    may leave out, and this module must still import there."""
    from . import examples

    return examples


def character(
    name, position, goal, *, heading=0.0, radius=0.3, goal_radius=0.5, start_time=0.0, motion="idle", speed_scale=1.0
):
    return {
        "name": name,
        "position": [float(position[0]), float(position[1])],
        "heading": float(heading),
        "radius": radius,
        "motion": motion,
        "goal": {"position": [float(goal[0]), float(goal[1])], "radius": goal_radius},
        "start_time": float(start_time),
        "speed_scale": float(speed_scale),
    }


def crowd(characters, obstacles=(), *, bounds=None, settings=None, motions=None, transitions=None):
    ex = _examples()
    data = {
        "format": CROWD_FORMAT,
        "motions": motions if motions is not None else ex.demo_motions(),
        "transitions": transitions if transitions is not None else ex.demo_transitions(),
        "obstacles": list(obstacles),
        "settings": settings or {"time_limit": 10.0},
        "characters": list(characters),
    }
    if bounds is not None:
        data["bounds"] = list(bounds)
    return data


def _spread(rng, count, low, high, gap, tries=2000):
    """``count`` points in the box [low, high] at least ``gap`` apart (rejection sampling)."""
    points = []
    for _ in range(tries * count):
        p = rng.uniform(low, high)
        if all(math.dist(p, q) >= gap for q in points):
            points.append(p)
            if len(points) == count:
                return np.array(points)
    raise ValueError(f"cannot place {count} points {gap} m apart")


def plaza(seed, count=100, size=40.0, boxes=30, settings=None):
    """A bounded square plaza with ``boxes`` boxes; characters start along all four edges (spread evenly,
    a little jitter, in staggered rows where one row has no room) and walk to random goals in the band
    along the opposite edge (at least 1.4 m apart), starting within 3 s of each other."""
    ex = _examples()
    rng = np.random.default_rng([seed, count])
    half = size / 2
    obstacles = []
    while len(obstacles) < boxes:
        x, y = rng.uniform(-half + 6, half - 6, 2)
        if any(math.hypot(x - o["center"][0], y - o["center"][1]) < 3.0 for o in obstacles):
            continue
        obstacles.append(
            ex.box(
                f"box{len(obstacles)}",
                float(x),
                float(y),
                float(rng.uniform(0.6, 2.5)),
                float(rng.uniform(0.6, 2.5)),
                angle=float(rng.uniform(0, 180)),
            )
        )
    sides = [((1, 0), 0.0), ((-1, 0), 180.0), ((0, 1), 90.0), ((0, -1), -90.0)]
    per_side = [count // 4 + (1 if k < count % 4 else 0) for k in range(4)]
    characters = []
    goals_taken = []
    for (direction, heading), n in zip(sides, per_side):
        # one row along the edge while there is 1.2 m each, else staggered rows 1.2 m apart
        rows = max(1, math.ceil(n * 1.2 / (size - 7.0)))
        along = np.linspace(-half + 3.5, half - 3.5, n) + rng.uniform(-0.1, 0.1, n) if n else []
        for k, s in enumerate(along):
            dx, dy = direction
            inset = 1.0 + 1.2 * (k % rows)
            start = (-dx * (half - inset), s) if dx else (s, -dy * (half - inset))
            for _ in range(1000):
                depth = rng.uniform(1.5, 8.0)
                lateral = rng.uniform(-half + 1.5, half - 1.5)
                goal = (dx * (half - depth), lateral) if dx else (lateral, dy * (half - depth))
                clear = all(math.hypot(goal[0] - o["center"][0], goal[1] - o["center"][1]) > 2.2 for o in obstacles)
                if clear and all(math.dist(goal, g) >= 1.4 for g in goals_taken):
                    break
            goals_taken.append(goal)
            characters.append(
                character(
                    f"P{len(characters):03d}", start, goal, heading=heading, start_time=float(rng.uniform(0.0, 3.0))
                )
            )
    return crowd(characters, obstacles, bounds=[-half, -half, half, half], settings=settings or {"time_limit": 10.0})


def doorway(seed, per_side=10, door=1.5, settings=None):
    """A wall across a room with one door of ``door`` m; ``per_side`` characters on each side, each to a
    goal on the other side (10 each way: the issue's swap)."""
    ex = _examples()
    rng = np.random.default_rng([seed, per_side])
    half_h = 8.0
    wall = 0.3
    top = half_h - door / 2
    obstacles = [
        ex.box("wall_n", 0.0, door / 2 + top / 2, wall, top, height=2.5),
        ex.box("wall_s", 0.0, -door / 2 - top / 2, wall, top, height=2.5),
    ]
    characters = []
    for side in (-1, 1):
        starts = _spread(rng, per_side, (2.0, -6.0), (8.5, 6.0), 1.0) * [side, 1]
        goals = _spread(rng, per_side, (2.0, -6.0), (8.5, 6.0), 1.4) * [-side, 1]
        for start, goal in zip(starts, goals):
            characters.append(
                character(
                    f"{'W' if side < 0 else 'E'}{len(characters):02d}",
                    start,
                    goal,
                    heading=0.0 if side < 0 else 180.0,
                    start_time=float(rng.uniform(0.0, 2.0)),
                )
            )
    return crowd(
        characters, obstacles, bounds=[-10.0, -half_h, 10.0, half_h], settings=settings or {"time_limit": 10.0}
    )


def crossing(seed, per_side=10, settings=None):
    """Two groups walking through each other on an open square."""
    rng = np.random.default_rng([seed, per_side, 2])
    characters = []
    for side in (-1, 1):
        starts = _spread(rng, per_side, (2.0, -5.0), (6.0, 5.0), 1.0) * [side, 1]
        goals = _spread(rng, per_side, (2.0, -5.0), (6.0, 5.0), 1.4) * [-side, 1]
        for start, goal in zip(starts, goals):
            characters.append(
                character(
                    f"{'W' if side > 0 else 'E'}{len(characters):02d}",
                    start,
                    goal,
                    heading=180.0 if side > 0 else 0.0,
                    start_time=float(rng.uniform(0, 1)),
                )
            )
    return crowd(characters, bounds=[-8.0, -7.0, 8.0, 7.0], settings=settings or {"time_limit": 10.0})
