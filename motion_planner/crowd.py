"""Crowds: many characters, each to its own goal, none touching another (formats.md, "Crowds").

Prioritized planning in space-time: characters are planned one after another with the single-character
planner, each against the static and moving obstacles and the exact root paths of those planned before
it (standing ones included: at their start until their ``start_time``, at their end for ever after), and
against the start poses of those still to come while they stand there. A character may only end where
it can stand for ever. Every pair is thus kept apart by construction (the later one avoided the earlier
one's whole path); :func:`validate_crowd` checks it independently.

Where priorities deadlock (a doorway, a swap, a goal on another's way) a character fails; it is then
moved to the front of the order and the crowd planned again, keeping every earlier plan that is still
clear of what now comes before it, for at most ``MAX_ROUNDS`` rounds; the best round is kept.

Each character plans on its own clock (0 = its ``start_time``): :func:`character_problem` is its
single-character problem (its motions, playback rates times its ``speed_scale``, moving obstacles'
tracks shifted onto its clock), which the plain checker accepts its plan against.
"""

import dataclasses
import math
import time

import numpy as np

from . import crowd_workers, trajectory
from .crowd_round import SAMPLE_STEP, knots, plan_round, shifted
from .geometry import ObstacleSet
from .planner import COARSE, collision_margin, relative_step
from .problem import PROBLEM_FORMAT, ProblemError, Track, _number, parse_problem
from .route import check_route
from .validate import check_plan

CROWD_FORMAT = "motion-planner-crowd/1"
CROWD_PLAN_FORMAT = "motion-planner-crowd-plan/1"
CONTACT_TOLERANCE = 0.01  # m: a checker accepts pairs no closer than the sum of the radii minus this
MAX_ROUNDS = 4
WAY_MARGIN = 0.0  # m: a point this near another's straight way (beyond the radii) lies on it
ORDER_SIGN = 1  # ties: the shorter way first (doorway swaps: fewer stuck behind the first through)
CHARACTER_KEYS = ("position", "heading", "radius", "motion")


@dataclasses.dataclass
class CrowdCharacter:
    name: str
    index: int
    problem: object  # its Problem, on its own clock
    start_time: float
    speed_scale: float

    @property
    def radius(self):
        return self.problem.radius


@dataclasses.dataclass
class Crowd:
    characters: list
    data: dict

    def __len__(self):
        return len(self.characters)


# --- reading -----------------------------------------------------------------------------------


def is_crowd(data):
    return isinstance(data, dict) and data.get("format") == CROWD_FORMAT


def _character_path(path, i, own):
    """Where an error in character i's problem lies in the crowd file."""
    head = path.split(".", 1)[0].split("[", 1)[0]
    if head == "character":
        return f"characters[{i}]" + path[len("character") :]
    if head in ("goal", "waypoints", "corridor") or (head in own and head in ("motions", "transitions")):
        return f"characters[{i}].{path}"
    return path


def parse_crowd(data):
    """Turn a decoded ``motion-planner-crowd/1`` into a :class:`Crowd` (raises :class:`ProblemError`)."""
    if not isinstance(data, dict):
        raise ProblemError("", "the crowd must be a JSON object")
    if data.get("format") != CROWD_FORMAT:
        raise ProblemError("format", f"must be \"{CROWD_FORMAT}\" (got {data.get('format')!r})")
    raw_characters = data.get("characters")
    if not isinstance(raw_characters, list):
        raise ProblemError("characters", "expected a list of characters")
    if not raw_characters:
        raise ProblemError("characters", "the crowd is empty: add at least one character")
    characters, names, shared = [], {}, {}
    for i, raw in enumerate(raw_characters):
        path = f"characters[{i}]"
        if not isinstance(raw, dict):
            raise ProblemError(path, "expected an object")
        name = raw.get("name", f"character {i}")
        if not isinstance(name, str) or not name:
            raise ProblemError(f"{path}.name", "expected a non-empty string")
        if name in names:
            raise ProblemError(f"{path}.name", f"the name \"{name}\" is used twice (also characters[{names[name]}])")
        names[name] = i
        if raw.get("goal") is None:
            raise ProblemError(f"{path}.goal", f"character \"{name}\" has no goal: give it one")
        start_time = _number(raw.get("start_time", 0.0), f"{path}.start_time", minimum=0.0)
        speed_scale = _number(raw.get("speed_scale", 1.0), f"{path}.speed_scale", minimum=0.0, exclusive=True)
        own = [key for key in ("motions", "transitions") if key in raw]
        problem_data = {
            "format": PROBLEM_FORMAT,
            "character": {key: raw[key] for key in CHARACTER_KEYS if key in raw},
            "goal": raw["goal"],
            "motions": raw.get("motions", data.get("motions")),
            "transitions": raw.get("transitions", data.get("transitions", [])),
            "obstacles": data.get("obstacles", []),
            "settings": data.get("settings"),
        }
        if data.get("bounds") is not None:
            problem_data["bounds"] = data["bounds"]
        for key in ("waypoints", "corridor"):
            if key in raw:
                problem_data[key] = raw[key]
        try:
            problem = parse_problem(problem_data)
            check_route(problem)  # a waypoint in an obstacle, a corridor without the start: as the planner would
        except ProblemError as error:
            where = _character_path(error.path, i, own)
            detail = (
                error.detail
                if where == error.path and not where.startswith("characters")
                else (f"character \"{name}\": {error.detail}")
            )
            raise ProblemError(where, detail) from None
        # Characters with the same motions share one list (and the planner its samples of them).
        motions_key = ("motions", i if "motions" in raw else None, speed_scale)
        if motions_key not in shared:
            shared[motions_key] = _scaled(problem.motions, speed_scale)
        problem.motions = shared[motions_key]
        problem.transitions = shared.setdefault(
            ("transitions", i if "transitions" in raw else None), problem.transitions
        )
        characters.append(CrowdCharacter(name, i, _on_own_clock(problem, start_time), start_time, speed_scale))
    _check_starts_and_goals(characters)
    return Crowd(characters, data)


def _scaled(motions, speed_scale):
    """Every playback rate times ``speed_scale``."""
    if speed_scale == 1.0:
        return motions
    return [dataclasses.replace(m, speeds=[s * speed_scale for s in m.speeds]) for m in motions]


def _on_own_clock(problem, start_time):
    """The problem with moving tracks shifted so that its time 0 is ``start_time`` on the shared clock."""
    if start_time:
        problem.obstacles = [
            o
            if o.track is None
            else dataclasses.replace(
                o, track=Track(o.track.times - start_time, o.track.centers, o.track.angles, o.track.cycle)
            )
            for o in problem.obstacles
        ]
    return problem


def _check_starts_and_goals(characters):
    """Starts that touch, and goals that cannot hold both characters, are bad input."""
    if len(characters) < 2:
        return
    start = np.array([c.problem.start_position for c in characters])
    goal = np.array([c.problem.goal_position for c in characters])
    radius = np.array([c.radius for c in characters])
    goal_radius = np.array([c.problem.goal_radius for c in characters])
    together = radius[:, None] + radius[None, :]
    upper = np.triu(np.ones((len(characters),) * 2, bool), 1)
    gap = np.hypot(*(start[:, None, :] - start[None, :, :]).transpose(2, 0, 1))
    touching = np.argwhere((gap < together) & upper)
    if len(touching):
        i, j = (int(v) for v in touching[0])
        a, b = characters[i], characters[j]
        raise ProblemError(
            f"characters[{i}].position, characters[{j}].position",
            f"the starts of \"{a.name}\" (characters[{i}]) and \"{b.name}\" (characters[{j}]) touch: "
            f"{gap[i, j]:.3f} m apart, less than their radii's {together[i, j]:g} m; move one of them",
        )
    gap = np.hypot(*(goal[:, None, :] - goal[None, :, :]).transpose(2, 0, 1))
    crowded = np.argwhere((gap + goal_radius[:, None] + goal_radius[None, :] < together) & upper)
    if len(crowded):
        i, j = (int(v) for v in crowded[0])
        a, b = characters[i], characters[j]
        raise ProblemError(
            f"characters[{i}].goal, characters[{j}].goal",
            f"the goals of \"{a.name}\" (characters[{i}]) and \"{b.name}\" (characters[{j}]) lie so "
            "close that the two cannot stand in them at once; move a goal or widen its radius",
        )


# --- single-character views --------------------------------------------------------------------


def character_problem(crowd, index):
    """Character ``index``'s single-character Problem, on its own clock (0 = its start_time)."""
    return crowd.characters[index].problem


def character_plan(crowd_plan, index, *, shared_clock=False):
    """Character ``index``'s entry as a ``motion-planner-plan/1``: on its own clock by default (what
    ``check_plan(character_problem(...))`` accepts), or on the shared clock (segments start at its
    start_time or later, for a bake on the scene's timeline)."""
    entry = crowd_plan["characters"][index]
    shift = 0.0 if shared_clock else -float(entry.get("start_time", 0.0))
    return shifted(entry, shift)


# --- planning ----------------------------------------------------------------------------------


def _speed_bound(crowd):
    """The fastest any character's root can move (m/s), and the fastest obstacle."""
    fastest = 0.0
    for c in crowd.characters:
        for m in c.problem.motions:
            fastest = max(fastest, trajectory.peak_speed(m) * max(m.speeds))
    obstacles = ObstacleSet(crowd.characters[0].problem.obstacles)
    carts = max((obstacles.max_speed(i) for i in range(len(obstacles))), default=0.0)
    return fastest, carts


def _box(crowd):
    bounds = crowd.characters[0].problem.bounds
    if bounds is not None:
        return bounds
    points = np.array(
        [c.problem.start_position for c in crowd.characters] + [c.problem.goal_position for c in crowd.characters]
    )
    lo, hi = points.min(axis=0) - 5.0, points.max(axis=0) + 5.0
    return (lo[0], lo[1], hi[0], hi[1])


def _reach(crowd, speed):
    """The widest clearance a planner's query asks for beyond the other's radius."""
    step = relative_step(speed)
    return max(c.radius + collision_margin(c.radius, speed) for c in crowd.characters) + COARSE / 2 * step + 1e-3


def initial_order(crowd):
    """Who plans first: a character whose start lies on others' straight ways gets out of the way first;
    one whose goal lies on others' ways arrives last (standing there, it would close them). Ties: the
    longer way first, then the file's order."""
    n = len(crowd)
    start = np.array([c.problem.start_position for c in crowd.characters])
    goal = np.array([c.problem.goal_position for c in crowd.characters])
    radius = np.array([c.radius for c in crowd.characters])

    def on_ways(points):  # (n,) how many others' start-goal segments pass within the radii of each point
        ax, ay = start[None, :, 0], start[None, :, 1]
        dx, dy = goal[None, :, 0] - ax, goal[None, :, 1] - ay
        span = np.where(dx * dx + dy * dy > 0, dx * dx + dy * dy, 1.0)
        u = np.clip(((points[:, None, 0] - ax) * dx + (points[:, None, 1] - ay) * dy) / span, 0.0, 1.0)
        d = np.hypot(ax + u * dx - points[:, None, 0], ay + u * dy - points[:, None, 1])
        hit = d < radius[:, None] + radius[None, :] + WAY_MARGIN
        np.fill_diagonal(hit, False)
        return hit.sum(axis=1)

    score = on_ways(goal) - on_ways(start)
    length = np.hypot(*(goal - start).T)
    return sorted(range(n), key=lambda i: (score[i], ORDER_SIGN * length[i], i))


def _touching(crowd, entries):
    plan = {"characters": [entries[i] for i in range(len(crowd))]}
    return bool(closest_pairs(crowd, plan, within=-CONTACT_TOLERANCE))


def _score(entries):
    found = sum(e["status"] == "found" for e in entries.values())
    return (found, -sum(e["cost"] for e in entries.values() if e["status"] == "found"))


def plan_crowd(data, *, progress=None, cancel=None, workers=1):
    """Plan a decoded crowd to a ``motion-planner-crowd-plan/1`` dict; bad input gives invalid_problem.

    ``progress(done, total, name)`` is called after each character; ``cancel()`` returning True stops."""
    clock = time.perf_counter()
    try:
        crowd = parse_crowd(data)
    except ProblemError as error:
        return {
            "format": CROWD_PLAN_FORMAT,
            "status": "invalid_problem",
            "message": str(error),
            "path": error.path,
            "characters": [],
            "stats": {"seconds": time.perf_counter() - clock, "order": []},
        }
    return plan_parsed(crowd, progress=progress, cancel=cancel, clock=clock, workers=workers)


def plan_parsed(crowd, *, progress=None, cancel=None, clock=None, rounds=MAX_ROUNDS, order=None, workers=1):
    """``workers`` > 1 plans characters ahead on that many processes (``crowd_workers``); 0, on one per
    core."""
    clock = time.perf_counter() if clock is None else clock
    workers = workers or crowd_workers.default_workers()
    fastest, carts = _speed_bound(crowd)
    speed = fastest  # other characters: the planner takes the faster of this and the carts itself
    box = _box(crowd)
    reach = _reach(crowd, max(fastest, carts))
    order = list(order) if order is not None else initial_order(crowd)
    pool = None
    if workers > 1 and len(crowd) >= crowd_workers.MIN_CHARACTERS:
        pool = crowd_workers.WorkerPool(crowd, min(workers, len(crowd)), speed, box, reach)
    try:
        return _plan_rounds(crowd, order, speed, box, reach, progress, cancel, clock, rounds, pool)
    finally:
        if pool is not None:
            pool.close()


def _plan_rounds(crowd, order, speed, box, reach, progress, cancel, clock, rounds, pool):
    best, previous, tried, replanned = None, {}, [], 0
    while True:
        if pool is not None and pool.size:
            entries, cancelled = pool.plan_round(crowd, order, previous, speed, box, reach, progress, cancel)
            replanned += pool.replanned
        else:
            entries, cancelled = plan_round(crowd, order, previous, speed, box, reach, progress, cancel)
        tried.append(order)
        failed = [i for i in order if entries[i]["status"] != "found"]
        # A failed character that could not stop anywhere clear stands at its start for ever, which those
        # planned before it avoided only until its start_time: such a round is not clean.
        clean = not failed or not _touching(crowd, entries)
        score = (clean,) + _score(entries)
        if best is None or score > best[0]:
            best = (score, entries, order)
        order = failed + [i for i in order if i not in failed]
        if cancelled or not failed or order in tried or len(tried) >= rounds + (not clean):
            break
        previous = entries
    (clean, *_), best, best_order = best
    characters = [best[i] for i in range(len(crowd))]
    statuses = [e["status"] for e in characters]
    found = statuses.count("found")
    if "cancelled" in statuses:
        status, message = "cancelled", f"planning was cancelled ({found} of {len(crowd)} characters planned)"
    elif found == len(crowd):
        status, message = "found", f"all {len(crowd)} characters reach their goals"
    elif found:
        missing = [f"{e['name']} ({e['status']}: {e['message']})" for e in characters if e["status"] != "found"]
        status = "partial"
        message = f"{found} of {len(crowd)} characters reach their goals; not: " + "; ".join(missing)
        if not clean:
            message += "; the ones not planned stand where others pass: check the plan"
    else:
        status = next(s for s in statuses if s != "found")
        message = f"no character reaches its goal; the first: {characters[0]['message']}"
    return {
        "format": CROWD_PLAN_FORMAT,
        "status": status,
        "message": message,
        "characters": characters,
        "stats": {
            "seconds": time.perf_counter() - clock,
            "order": [crowd.characters[i].name for i in best_order],
            "rounds": len(tried),
            "workers": max(1, pool.size) if pool is not None else 1,
            "replanned": replanned,
            "character_seconds": {e["name"]: e["stats"]["seconds"] for e in characters},
        },
    }


# --- checking ----------------------------------------------------------------------------------


def _positions(crowd, plan, times):
    """(characters, times) x and y of every character's root at these shared-clock times."""
    xs, ys = [], []
    for character, entry in zip(crowd.characters, plan["characters"]):
        t, x, y = knots(character, entry)
        xs.append(np.interp(times, t, x))
        ys.append(np.interp(times, t, y))
    return np.array(xs), np.array(ys)


def _sample_times(crowd, plan):
    last = max((float((e.get("end") or {}).get("time", 0.0)) for e in plan["characters"]), default=0.0)
    return np.linspace(0.0, last, max(2, int(math.ceil(last / SAMPLE_STEP)) + 1))


def closest_pairs(crowd, plan, within=0.0):
    """[(gap, name a, name b, time)] of every pair whose gap (distance minus the radii) at a sample time
    falls below ``within``, the smallest gap per pair; sampled every 1/60 s or closer."""
    times = _sample_times(crowd, plan)
    xs, ys = _positions(crowd, plan, times)
    radius = np.array([c.radius for c in crowd.characters])
    n = len(radius)
    cell = 2.0 * float(radius.max()) + max(within, 0.0) + 1e-6
    worst = {}
    # Per time: sort by cell, compare each with the characters of its own and the neighbouring cells.
    cx, cy = np.floor(xs / cell).astype(np.int64), np.floor(ys / cell).astype(np.int64)
    k = np.broadcast_to(np.arange(len(times)), xs.shape)
    ox, oy = cx.min(), cy.min()
    width = int(cy.max() - oy) + 3
    height = int(cx.max() - ox) + 3
    key = ((k * height + (cx - ox + 1)) * width + (cy - oy + 1)).ravel()
    who = np.broadcast_to(np.arange(n)[:, None], xs.shape).ravel()
    order = np.argsort(key, kind="stable")
    skey, swho = key[order], who[order]
    fx, fy, ft = xs.ravel(), ys.ravel(), k.ravel()
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            target = key + dx * width + dy
            lo, hi = np.searchsorted(skey, target, "left"), np.searchsorted(skey, target, "right")
            count = hi - lo
            if not count.sum():
                continue
            a = np.repeat(np.arange(len(key)), count)
            b = swho[np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) + np.repeat(lo, count)]
            ia = who[a]
            keep = ia < b
            a, ia, b = a[keep], ia[keep], b[keep]
            tb = ft[a]
            gap = np.hypot(fx[a] - xs[b, tb], fy[a] - ys[b, tb]) - radius[ia] - radius[b]
            low = gap < within
            for g, i, j, t in zip(gap[low].tolist(), ia[low].tolist(), b[low].tolist(), tb[low].tolist()):
                if (i, j) not in worst or g < worst[i, j][0]:
                    worst[i, j] = (g, float(times[t]))
    return sorted((g, crowd.characters[i].name, crowd.characters[j].name, t) for (i, j), (g, t) in worst.items())


def min_separation(crowd, plan):
    """The smallest gap (distance minus the sum of the radii, m) between any two characters over the
    plan, standing ones included; ``None`` for a crowd of one. (The bake reports it as min_separation_m.)"""
    if len(crowd) < 2:
        return None
    pairs = closest_pairs(crowd, plan, within=1.0)
    if pairs:
        return pairs[0][0]
    # no pair ever comes within 1 m: then an exact minimum over every pair at the sample times
    times = _sample_times(crowd, plan)
    xs, ys = _positions(crowd, plan, times)
    radius = np.array([c.radius for c in crowd.characters])
    best = math.inf
    for i in range(len(crowd) - 1):
        gap = np.hypot(xs[i + 1 :] - xs[i], ys[i + 1 :] - ys[i]) - radius[i + 1 :, None] - radius[i]
        best = min(best, float(gap.min()))
    return best


def validate_crowd(crowd_data, plan):
    """Reasons a crowd plan is not acceptable (an empty list: valid), as formats.md's checker."""
    try:
        crowd = crowd_data if isinstance(crowd_data, Crowd) else parse_crowd(crowd_data)
    except ProblemError as error:
        return [f"crowd: {error}"]
    if not isinstance(plan, dict) or plan.get("format") != CROWD_PLAN_FORMAT:
        return [f"plan: format must be \"{CROWD_PLAN_FORMAT}\""]
    entries = plan.get("characters")
    if not isinstance(entries, list) or len(entries) != len(crowd):
        return [f"plan: has {len(entries) if isinstance(entries, list) else 'no'} characters, the crowd {len(crowd)}"]
    errors = []
    statuses = []
    for i, (character, entry) in enumerate(zip(crowd.characters, entries)):
        where = f"characters[{i}] (\"{character.name}\")"
        if entry.get("name") != character.name:
            errors.append(f"{where}: named {entry.get('name')!r} in the plan")
        if abs(float(entry.get("start_time", 0.0)) - character.start_time) > 1e-9:
            errors.append(f"{where}.start_time: {entry.get('start_time')} but the crowd says {character.start_time:g}")
        status = entry.get("status")
        statuses.append(status)
        own = character_plan(plan, i)
        segments = own.get("segments") or []
        if segments and abs(segments[0]["start_time"]) > 1e-3:
            errors.append(
                f"{where}: its first motion starts at {segments[0]['start_time'] + character.start_time:g} "
                f"s, not at its start_time {character.start_time:g}"
            )
        if status == "found":
            problems = check_plan(character.problem, own)
        else:  # a partial plan: every motion legal and clear, only the goal not reached
            problems = [
                e
                for e in check_plan(character.problem, dict(own, status="found"))
                if not e.startswith(("end:", "cost:", "duration:"))
            ]
        errors += [f"{where}: {e}" for e in problems]
    if errors:
        return errors
    found = statuses.count("found")
    expected = "found" if found == len(statuses) else "partial" if found else None
    if expected and plan.get("status") != expected and plan.get("status") != "cancelled":
        errors.append(f"status: {plan.get('status')!r} but {found} of {len(statuses)} characters are found")
    for gap, a, b, t in closest_pairs(crowd, plan, within=-CONTACT_TOLERANCE):
        errors.append(f"characters \"{a}\" and \"{b}\" touch: {-gap:.4f} m closer than their radii at t={t:.3f} s")
    return errors


# --- command line (cli.py dispatches here on the file's format) -------------------------------


def cli_plan(data, output, write_json, workers=1):
    """``plan CROWD.json -o OUT.json``: (exit status name, one line for stderr)."""
    result = plan_crowd(data, workers=workers)
    write_json(output, result)
    status = result["status"]
    if status == "found":
        return "found", (
            f"found: {result['message']}, {result['stats']['seconds']:.2f} s, "
            f"order {', '.join(result['stats']['order'][:5])}{'...' if len(result['characters']) > 5 else ''}"
        )
    return status, f"{status}: {result['message']}"


def cli_validate(data, plan):
    """``validate CROWD.json CROWDPLAN.json``: the reasons it is not valid (empty: valid), or a ProblemError."""
    parse_crowd(data)
    return validate_crowd(data, plan)
