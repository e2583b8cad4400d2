"""Random small problems for the property "every found plan passes the checker".

``python -m motion_planner.fuzz [--count N] [--seed S] [--write DIR] [--crowds]`` plans N random problems (random
motion libraries and behaviour graphs, static, low and moving obstacles, bounds or none, goal headings
and motions) and checks every found plan with the validator; the test suite runs a few hundred, this
command as many thousands as one likes. Problem ``i`` of seed ``S`` is the same on every machine.
"""

import argparse
import collections
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .geometry import rect_distance
from .planner import plan
from .problem import PROBLEM_FORMAT, ProblemError, parse_problem
from .validate import check_plan


def _root(rng, duration, distance, samples, curve=0.0):
    """A root path: forward at a steady pace with a little sway, bending by ``curve`` degrees in all."""
    times = np.linspace(0.0, duration, samples)
    u = times / duration
    turn = curve * u
    sway = rng.uniform(0.0, 0.03) * np.sin(2 * math.pi * u * rng.integers(1, 3))
    step = np.diff(u) * distance
    mid = np.radians((turn[:-1] + turn[1:]) / 2)
    forward = np.concatenate(([0.0], np.cumsum(step * np.cos(mid))))
    left = np.concatenate(([0.0], np.cumsum(step * np.sin(mid)))) + sway - sway[0]
    return {"times": times.tolist(), "forward": forward.tolist(), "left": left.tolist(), "turn": turn.tolist()}


def _turns(rng, widest):
    step = float(rng.choice([10.0, 15.0, 20.0, 30.0]))
    k = int(rng.integers(1, max(2, int(widest // step) + 1)))
    return [-k * step, k * step, step]


def random_motions(rng):
    """A random library: maybe an idle, 1-2 walks, maybe a jog, maybe a jump; and a behaviour graph."""
    motions = []
    if rng.random() < 0.7:
        motions.append(
            {
                "name": "idle",
                "duration": float(rng.uniform(0.6, 1.5)),
                "cost": float(rng.uniform(0.3, 1.0)),
                "root": {"times": [0.0, 1.0], "forward": [0.0, 0.0], "left": [0.0, 0.0], "turn": [0.0, 0.0]},
                "speeds": [1.0],
                "turns": _turns(rng, 180.0),
                "turn_mode": "start",
            }
        )
        motions[0]["root"]["times"][-1] = motions[0]["duration"]
    for i in range(int(rng.integers(1, 3))):
        duration = float(rng.uniform(0.8, 1.4))
        motions.append(
            {
                "name": f"walk{i}",
                "duration": duration,
                "cost": float(rng.uniform(0.8, 1.2)),
                "root": _root(
                    rng,
                    duration,
                    duration * rng.uniform(0.8, 1.8),
                    int(rng.integers(2, 30)),
                    curve=float(rng.choice([0.0, 0.0, rng.uniform(-20, 20)])),
                ),
                "speeds": sorted(
                    {
                        1.0,
                        *(float(v) for v in rng.choice([0.5, 0.75, 1.25, 1.5], int(rng.integers(0, 3)), replace=False)),
                    }
                ),
                "turns": _turns(rng, float(rng.choice([30.0, 60.0, 180.0]))),
                "turn_mode": str(rng.choice(["start", "spread"])),
            }
        )
    if rng.random() < 0.6:
        duration = float(rng.uniform(0.5, 1.0))
        motions.append(
            {
                "name": "jog",
                "duration": duration,
                "cost": float(rng.uniform(1.0, 1.8)),
                "root": _root(rng, duration, duration * rng.uniform(2.0, 4.0), int(rng.integers(2, 20))),
                "speeds": [1.0],
                "turns": _turns(rng, 45.0),
                "turn_mode": str(rng.choice(["start", "spread"])),
            }
        )
    if rng.random() < 0.6:
        duration = float(rng.uniform(0.7, 1.3))
        t0 = float(rng.uniform(0.1, 0.4)) * duration
        t1 = t0 + float(rng.uniform(0.2, 0.5)) * duration
        motions.append(
            {
                "name": "jump",
                "duration": duration,
                "cost": float(rng.uniform(1.5, 3.0)),
                "root": _root(rng, duration, float(rng.uniform(1.5, 3.0)), int(rng.integers(2, 40))),
                "speeds": [1.0],
                "turns": _turns(rng, 30.0) if rng.random() < 0.5 else [0.0, 0.0, 0.0],
                "turn_mode": "start",
                "airborne": [t0, min(t1, duration)],
                "clearance": float(rng.uniform(0.3, 0.7)),
            }
        )
    names = [m["name"] for m in motions]
    moving = [n for n in names if n != "idle"]
    edges = set()
    for a in names:  # every motion may go on to a moving one, so the graph never strands the character
        edges.add((a, moving[int(rng.integers(len(moving)))]))
        for b in names:
            if rng.random() < 0.4:
                edges.add((a, b))
    if "jump" in names:
        edges.add(("jump", moving[0]))
    transitions = [{"from": a, "to": b, "cost": float(rng.choice([0.0, 0.1, 0.2]))} for a, b in sorted(edges)]
    return motions, transitions


def _box(rng, name, x, y, tall):
    return {
        "name": name,
        "center": [x, y],
        "size": [float(rng.uniform(0.2, 2.5)), float(rng.uniform(0.2, 2.5))],
        "angle": float(rng.uniform(0, 180)),
        "height": float(rng.uniform(1.0, 2.0) if tall else rng.uniform(0.1, 0.6)),
    }


def random_problem(seed, index, max_expansions=20000):
    """Problem ``index`` of ``seed``: a field of 6-16 m with up to 8 boxes (some low enough to jump),
    maybe hurdles across the way, and up to 3 moving boxes; the start and goal are kept clear of the
    static boxes (a hurdle may still cover one: then the problem is invalid, as a user's may be)."""
    rng = np.random.default_rng([seed, index])
    motions, transitions = random_motions(rng)
    size = float(rng.uniform(6.0, 16.0))
    radius = float(rng.uniform(0.2, 0.45))
    start = [0.0, 0.0]
    angle = float(rng.uniform(-0.6, 0.6))
    goal = [size * math.cos(angle), size * math.sin(angle)]
    obstacles = []
    for i in range(int(rng.integers(0, 9))):
        x, y = float(rng.uniform(1.0, size - 1.0)), float(rng.uniform(-3.0, 3.0)) + goal[1] * 0.5
        if min(math.hypot(x - start[0], y - start[1]), math.hypot(x - goal[0], y - goal[1])) < 2.2 + radius:
            continue
        obstacles.append(_box(rng, f"box{i}", x, y, tall=rng.random() < 0.5))
    if rng.random() < 0.4:  # hurdles across the way: jumped where the library can, else walked round
        for i in range(int(rng.integers(1, 4))):
            x = float(rng.uniform(2.0, size - 2.0))
            obstacles.append(
                {
                    "name": f"hurdle{i}",
                    "center": [x, goal[1] * x / size],
                    "size": [float(rng.uniform(0.1, 0.5)), float(rng.uniform(3.0, 9.0))],
                    "angle": float(rng.uniform(-20, 20)),
                    "height": float(rng.uniform(0.2, 0.6)),
                }
            )
    for i in range(int(rng.choice([0, 0, 1, 2, 3]))):
        x = float(rng.uniform(2.0, size - 2.0))
        span, period = float(rng.uniform(2.0, 6.0)), float(rng.uniform(2.0, 6.0))
        times = np.linspace(0.0, period, 5)
        ys = -span / 2 + span * (0.5 - 0.5 * np.cos(2 * math.pi * times / period + rng.uniform(0, math.pi)))
        ys = ys + goal[1] * x / size
        ys[-1] = ys[0]
        cart = _box(rng, f"cart{i}", x, float(ys[0]), tall=rng.random() < 0.7)
        cart["track"] = {
            "times": times.tolist(),
            "centers": [[x, float(v)] for v in ys],
            "angles": [cart["angle"]] * 5,
            "cycle": True,
        }
        obstacles.append(cart)
    data = {
        "format": PROBLEM_FORMAT,
        "character": {
            "position": start,
            "heading": float(rng.uniform(-180, 180)),
            "radius": radius,
            "motion": motions[0]["name"] if rng.random() < 0.8 else None,
        },
        "goal": {
            "position": goal,
            "radius": float(rng.uniform(0.3, 0.8)),
            "heading": float(rng.uniform(-180, 180)) if rng.random() < 0.2 else None,
            "heading_tolerance": float(rng.uniform(20, 60)),
            "motions": ["idle"] if motions[0]["name"] == "idle" and rng.random() < 0.2 else None,
        },
        "motions": motions,
        "transitions": transitions,
        "obstacles": obstacles,
        "settings": {
            "time_limit": 5.0,
            "max_expansions": max_expansions,
            "weight": float(rng.choice([1.0, 1.0, 1.5])),
            "horizon": 40.0,
        },
    }
    if rng.random() < 0.5:
        data["bounds"] = [-2.0, min(-4.0, goal[1] - 4.0), size + 2.0, max(4.0, goal[1] + 4.0)]
    return data


def random_route_problem(seed, index, max_expansions=20000):
    """Problem ``index`` of ``seed`` with a route: a corridor along a polyline from the start through 1-4
    jittered points to the goal (half width 0.4-2 m) and, on most, 1-3 waypoints on it (some problems
    end up invalid: a waypoint in a box, as a user's may be)."""
    data = random_problem(seed, index, max_expansions)
    rng = np.random.default_rng([seed, index, 15])
    start, goal = np.array(data["character"]["position"], float), np.array(data["goal"]["position"], float)
    along = np.sort(rng.uniform(0.15, 0.85, int(rng.integers(1, 5))))
    normal = np.array([-(goal - start)[1], (goal - start)[0]]) / max(np.hypot(*(goal - start)), 1e-9)
    inner = [start + u * (goal - start) + normal * rng.uniform(-1.5, 1.5) for u in along]
    points = np.array([start, *inner, goal])
    data["corridor"] = {"points": points.round(4).tolist(), "half_width": float(rng.uniform(0.4, 2.0))}
    # static boxes across the route's centre line that no jump clears would close most corridors: they go
    dense = np.concatenate(
        [np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 0.1))) for a, b in zip(points, points[1:])]
    )
    radius = data["character"]["radius"]
    jumps = [m.get("clearance", 0.0) for m in data["motions"] if m.get("airborne")]
    data["obstacles"] = [
        o
        for o in data["obstacles"]
        if "track" in o
        or o["height"] <= max(jumps, default=-1)
        or rect_distance(
            dense[:, 0], dense[:, 1], o["center"][0], o["center"][1], o["angle"], o["size"][0] / 2, o["size"][1] / 2
        ).min()
        > radius + 0.3
    ]
    first = points[1] - points[0]  # facing roughly along the route: not every library turns on the spot
    data["character"]["heading"] = math.degrees(math.atan2(first[1], first[0])) + float(rng.uniform(-30, 30))
    if rng.random() < 0.7:
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
        waypoints = []
        for at in np.sort(rng.uniform(0.15, 0.85, int(rng.integers(1, 4)))) * arc[-1]:
            i = min(int(np.searchsorted(arc, at)), len(points) - 1)
            u = (at - arc[i - 1]) / max(arc[i] - arc[i - 1], 1e-9)
            p = points[i - 1] + u * (points[i] - points[i - 1])
            waypoints.append({"position": [float(p[0]), float(p[1])], "radius": float(rng.uniform(0.4, 1.0))})
        data["waypoints"] = waypoints
    if rng.random() < 0.5:
        data["settings"]["weight"] = 1.5  # weight 1 searches of long corridors are slow; the property is the same
    return data


def run(seed, count, write=None, max_expansions=20000, routes=False):
    """Plan ``count`` problems of ``seed`` (with ``routes``, :func:`random_route_problem`'s); returns
    (status counts, [(name, first error)] of bad plans)."""
    statuses = collections.Counter()
    bad = []
    for index in range(count):
        data = (random_route_problem if routes else random_problem)(seed, index, max_expansions)
        name = f"fuzz-s{seed}-{'route-' if routes else ''}{index:05d}"
        try:
            problem = parse_problem(data)
        except ProblemError:
            statuses["unparsed"] += 1
            continue
        result = plan(problem)
        statuses[result["status"]] += 1
        errors = check_plan(problem, result) if result["status"] == "found" else []
        if errors:
            bad.append((name, errors[0]))
            if write:
                Path(write).mkdir(parents=True, exist_ok=True)
                (Path(write) / f"{name}.json").write_text(json.dumps(data, indent=1))
    return statuses, bad


def random_crowd(seed, index, max_expansions=20000):
    """Crowd ``index`` of ``seed``: 2-5 characters (one sometimes with a library of its own) in a bounded
    field of 8-14 m with up to 5 boxes and maybe a moving cart, starts and goals apart, start delays and
    speed scales at random."""
    from .crowd import CROWD_FORMAT  # the crowd module imports the planner, as this one does

    rng = np.random.default_rng([seed, index, 14])
    motions, transitions = random_motions(rng)
    size = float(rng.uniform(8.0, 14.0))
    count = int(rng.integers(2, 6))
    radii = rng.uniform(0.2, 0.4, count)
    spots = []
    while len(spots) < 2 * count:
        p = rng.uniform(0.5, size - 0.5, 2)
        if all(math.dist(p, q) > 1.0 + 2 * radii.max() for q in spots):
            spots.append(p)
    obstacles = []
    for i in range(int(rng.integers(0, 6))):
        x, y = rng.uniform(1.0, size - 1.0, 2)
        if min(math.dist((x, y), q) for q in spots) > 2.0 + radii.max():
            obstacles.append(_box(rng, f"box{i}", float(x), float(y), tall=rng.random() < 0.7))
    cart_x = [x for x in rng.uniform(1.0, size - 1.0, 8) if min(abs(x - q[0]) for q in spots) > 1.0 + radii.max()]
    if rng.random() < 0.3 and cart_x:  # a cart going up and down a line no start or goal lies near
        x = float(cart_x[0])
        times = np.linspace(0.0, 4.0, 5)
        ys = size / 2 + 3.0 * np.cos(2 * math.pi * times / 4.0)
        obstacles.append(
            {
                "name": "cart",
                "center": [x, float(ys[0])],
                "size": [0.6, 0.6],
                "angle": 0.0,
                "height": 1.2,
                "track": {
                    "times": times.tolist(),
                    "centers": [[x, float(v)] for v in ys],
                    "angles": [0.0] * 5,
                    "cycle": True,
                },
            }
        )
    characters = []
    for i in range(count):
        start, goal = spots[2 * i], spots[2 * i + 1]
        character = {
            "name": f"c{i}",
            "position": [float(v) for v in start],
            "heading": float(rng.uniform(-180, 180)),
            "radius": float(radii[i]),
            "motion": motions[0]["name"] if rng.random() < 0.8 else None,
            "goal": {"position": [float(v) for v in goal], "radius": float(rng.uniform(0.3, 0.7))},
            "start_time": float(rng.choice([0.0, rng.uniform(0.0, 3.0)])),
            "speed_scale": float(rng.choice([1.0, rng.uniform(0.8, 1.25)])),
        }
        if i == 0 and rng.random() < 0.3:
            character["motions"], character["transitions"] = random_motions(rng)
            character["motion"] = character["motions"][0]["name"]
        characters.append(character)
    return {
        "format": CROWD_FORMAT,
        "bounds": [-0.5, -0.5, size + 0.5, size + 0.5],
        "obstacles": obstacles,
        "motions": motions,
        "transitions": transitions,
        "characters": characters,
        "settings": {
            "time_limit": 3.0,
            "max_expansions": max_expansions,
            "weight": float(rng.choice([1.0, 1.5, 2.0])),
            "horizon": 40.0,
        },
    }


def run_crowds(seed, count, write=None):
    """Plan ``count`` random crowds of ``seed``; returns (status counts, [(name, first error)] of bad plans)."""
    from .crowd import plan_crowd, validate_crowd

    statuses = collections.Counter()
    bad = []
    for index in range(count):
        data = random_crowd(seed, index)
        name = f"crowd-s{seed}-{index:05d}"
        result = plan_crowd(data)
        statuses[result["status"]] += 1
        errors = validate_crowd(data, result) if result["status"] in ("found", "partial") else []
        if errors:
            bad.append((name, errors[0]))
            if write:
                Path(write).mkdir(parents=True, exist_ok=True)
                (Path(write) / f"{name}.json").write_text(json.dumps(data, indent=1))
    return statuses, bad


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m motion_planner.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=int(time.time()) % 100000)
    parser.add_argument("--write", help="write the problems whose plan fails the checker into this folder")
    parser.add_argument("--routes", action="store_true", help="problems with a corridor and waypoints")
    parser.add_argument("--crowds", action="store_true", help="random small crowds instead (motion-planner-crowd/1)")
    args = parser.parse_args(argv)
    clock = time.perf_counter()
    if args.crowds:
        statuses, bad = run_crowds(args.seed, args.count, args.write)
    else:
        statuses, bad = run(args.seed, args.count, args.write, routes=args.routes)
    print(
        f"seed {args.seed}: {args.count} problems in {time.perf_counter() - clock:.1f} s: "
        + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items()))
    )
    print(f"found plans that fail the checker: {len(bad)}")
    for name, error in bad[:20]:
        print(f"  {name}: {error}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
