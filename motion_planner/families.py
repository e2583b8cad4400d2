"""Problem families drawn from a seed, for ``python -m motion_planner.bench --families`` (issue #11).

Every problem's data depends only on (seed, family, index), so one case can be made again alone, and
shapes, sizes and motion libraries are drawn within the issue's ranges rather than picked, so that the
planner cannot be tuned to them by accident. A few problems per family are invalid by construction and
say which JSON path they break. Each valid one carries a label from the construction or from a grid
check of the static obstacles: ``route`` (a way for the disk exists; whether the motions can follow it is
the planner's business), ``unsolvable`` (walled off, or only a jump the library lacks gets past) or
``unknown``.
"""

import math
import re
import zlib
from collections import deque
from dataclasses import dataclass

import numpy as np

from .examples import _root, box, pingpong_track, problem
from .geometry import rect_distance

FAMILIES = ("open", "clutter", "hurdles", "maze", "rooms", "grid", "moving", "gate", "routes")
INVALID_PER_FAMILY = 3
TIME_LIMIT = 10.0  # s, the planner's default: a generated problem never asks for more
MAX_RADIUS = 0.4  # m; the constructions keep passages wider than twice this
UNKNOWN_MOTION = "moonwalk"


@dataclass
class Case:
    name: str
    family: str
    seed: int
    index: int
    data: dict  # the motion-planner-problem/1 JSON
    expect: str  # "route", "unsolvable", "unknown" or "invalid"
    why: str
    path: str | None = None  # for "invalid": the JSON path the answer must name


def case_name(family, seed, index, invalid=False):
    return f"{family}-s{seed}-{'bad' if invalid else ''}{index:03d}"


NAME = re.compile(r"^([a-z]+)-s(\d+)-(bad)?(\d+)$")


def from_name(name):
    """The case a name like ``clutter-s7-003`` (or ``clutter-s7-bad001``) stands for."""
    match = NAME.match(name)
    if not match or match.group(1) not in FAMILIES:
        raise ValueError(f"not a family case name: {name!r} (e.g. clutter-s7-003, families {', '.join(FAMILIES)})")
    family, seed, bad, index = match.groups()
    return (make_invalid if bad else make)(family, int(seed), int(index))


def cases(seed, count, families=FAMILIES, invalid=INVALID_PER_FAMILY):
    """``count`` valid and ``invalid`` invalid-by-construction cases of each family."""
    out = []
    for family in families:
        out += [make(family, seed, i) for i in range(count)]
        out += [make_invalid(family, seed, i) for i in range(invalid)]
    return out


def _rng(family, seed, index, invalid):
    # crc32, not hash(): str hashes change from one interpreter run to the next
    return np.random.default_rng([int(seed), zlib.crc32(family.encode()), int(index), int(invalid)])


def _u(rng, lo, hi, digits=3):
    return round(float(rng.uniform(lo, hi)), digits)


# --- motion libraries -----------------------------------------------------------------------------


@dataclass
class Library:
    motions: list
    transitions: list
    start: str  # the character's motion at time 0 (None: any)
    jump: dict  # None, or {"clearance", "airborne_m": length of root path while airborne, "length"}
    top_speed: float  # m/s, the fastest root speed of any motion at its fastest rate


def _clip(rng, name, speed, duration, cost, step, max_steps, bend, rates):
    """A moving clip: forward at ``speed`` with a little sway, bent by ``bend`` degrees over the clip."""
    length = speed * duration
    theta = math.radians(bend)
    arc = length / theta if theta else 0.0
    sway = _u(rng, 0.0, 0.03)

    def forward(t):
        return arc * np.sin(theta * t / duration) if theta else length * t / duration

    def left(t):
        curve = arc * (1.0 - np.cos(theta * t / duration)) if theta else 0.0 * t
        return curve + sway * np.sin(2.0 * math.pi * t / duration)

    k = int(rng.integers(0 if max_steps == 0 else 1, max_steps + 1))
    samples = max(5, int(round(duration * int(rng.integers(8, 16))))) + 1
    return {
        "name": name,
        "duration": duration,
        "cost": cost,
        "root": _root(duration, forward, left, lambda t: bend * t / duration, samples=samples),
        "speeds": rates,
        "turns": [-k * step, k * step, step if k else 0],
        "turn_mode": "spread" if rng.random() < 0.5 else "start",
    }


def motion_library(rng, jump_share=0.75):
    """1-3 walks, 0-2 jogs or runs, maybe an idle and (with ``jump_share``) a jump, and a behaviour graph
    that always leads from the start motion to every motion and back (sparse or dense beyond that)."""
    step = int(rng.integers(10, 31))
    motions = []
    if rng.random() < 0.7:
        duration = _u(rng, 0.8, 1.5, 2)
        span = 180 if rng.random() < 0.6 else 90
        motions.append(
            {
                "name": "idle",
                "duration": duration,
                "cost": _u(rng, 0.4, 0.8, 2),
                "root": _root(duration, lambda t: 0.0 * t, samples=2),
                "speeds": [1.0] if rng.random() < 0.7 else [1.0, 2.0],
                "turns": [-span, span, step],
                "turn_mode": "start",
            }
        )
    walk_rates = ([1.0], [0.75, 1.0, 1.25], [0.5, 1.0, 1.5], [0.8, 1.0, 1.2])
    walks = []
    for k in range(int(rng.integers(1, 4))):
        duration = _u(rng, 0.8, 1.4, 2)
        bend = _u(rng, -20, 20, 1) if rng.random() < 0.3 else 0.0
        walks.append(
            _clip(
                rng,
                f"walk{k + 1}",
                _u(rng, 0.8, 1.8),
                duration,
                round(duration * _u(rng, 0.8, 1.2), 3),
                step,
                3,
                bend,
                list(walk_rates[int(rng.integers(len(walk_rates)))]),
            )
        )
    jogs = []
    for k in range(int(rng.integers(0, 3))):
        duration = _u(rng, 0.5, 0.9, 2)
        bend = _u(rng, -10, 10, 1) if rng.random() < 0.2 else 0.0
        jogs.append(
            _clip(
                rng,
                f"run{k + 1}",
                _u(rng, 2.0, 4.0),
                duration,
                round(duration * _u(rng, 1.2, 1.8), 3),
                step,
                2,
                bend,
                [1.0] if rng.random() < 0.6 else [0.9, 1.0, 1.1],
            )
        )
    jump = None
    jumps = []
    if rng.random() < jump_share:
        length, duration = _u(rng, 1.5, 3.0), _u(rng, 0.7, 1.4, 2)
        t0, t1 = round(duration * _u(rng, 0.12, 0.3), 3), round(duration * _u(rng, 0.65, 0.88), 3)
        clip = _clip(
            rng,
            "jump",
            length / duration,
            duration,
            _u(rng, 1.5, 3.0),
            step,
            1 if rng.random() < 0.4 else 0,
            0.0,
            [1.0],
        )
        clip["airborne"] = [t0, t1]
        clip["clearance"] = _u(rng, 0.3, 0.8)
        jumps.append(clip)
        root = clip["root"]
        tau = np.union1d([t0, t1], [t for t in root["times"] if t0 < t < t1])
        path = np.hypot(
            np.diff(np.interp(tau, root["times"], root["forward"])),
            np.diff(np.interp(tau, root["times"], root["left"])),
        )
        jump = {"clearance": clip["clearance"], "length": length, "airborne_m": float(path.sum())}
    motions += walks + jogs + jumps
    names = [m["name"] for m in motions]

    edges = set()
    chain = [m["name"] for m in walks + jogs]  # slow to fast, each linked both ways
    for a, b in zip(chain, chain[1:]):
        edges |= {(a, b), (b, a)}
    edges.add((chain[0], chain[0]))
    edges |= {(n, n) for n in chain[1:] if rng.random() < 0.85}
    if names[0] == "idle":
        edges |= {("idle", chain[0]), (chain[0], "idle")}
        if rng.random() < 0.7:
            edges.add(("idle", "idle"))
    if jumps:
        edges |= {(chain[-1], "jump"), ("jump", chain[-1])}
    density = 0.6 if rng.random() < 0.5 else 0.05
    for a in names:
        for b in names:
            if rng.random() < density:
                edges.add((a, b))
    transitions = [{"from": a, "to": b, "cost": _u(rng, 0.0, 0.3, 2)} for a, b in sorted(edges)]

    start = "idle" if names[0] == "idle" else (None if rng.random() < 0.2 else chain[0])
    top = 0.0
    for m in motions:
        root = m["root"]
        steps = np.hypot(np.diff(root["forward"]), np.diff(root["left"])) / np.diff(root["times"])
        top = max(top, float(steps.max()) * max(m["speeds"]))
    return Library(motions, transitions, start, jump, top)


def _jump_verdict(lib, radius, thickness, height):
    """Whether the library's jump gets the disk over a wall this thick and high: the disk must be clear
    of it at take-off and landing, so the root must cover thickness + 2 radius while airborne (no way
    across is shorter than straight on). ``unknown`` within 0.2 m of that, where it depends on the
    run-up and on where the planner's samples fall."""
    jump = lib.jump
    need = thickness + 2 * radius
    if jump is None or height > jump["clearance"] or jump["airborne_m"] < need:
        return "unsolvable"
    return "route" if jump["airborne_m"] >= need + 0.2 else "unknown"


# --- grid checks ----------------------------------------------------------------------------------


def _bfs(free, start, diagonal=False):
    """Steps from cell ``start`` (row, col) to every cell over ``free`` cells (-1: not reached)."""
    rows, cols = free.shape
    padded = np.zeros((rows + 2, cols + 2), bool)
    padded[1:-1, 1:-1] = free
    flat = padded.ravel()
    width = cols + 2
    offsets = [1, -1, width, -width] + ([width + 1, width - 1, -width + 1, -width - 1] if diagonal else [])
    dist = np.full(flat.shape, -1, np.int64)
    origin = (start[0] + 1) * width + start[1] + 1
    if not flat[origin]:
        return dist.reshape(padded.shape)[1:-1, 1:-1]
    dist_list = dist.tolist()
    free_list = flat.tolist()
    dist_list[origin] = 0
    queue = deque([origin])
    while queue:
        cell = queue.popleft()
        d = dist_list[cell] + 1
        for offset in offsets:
            other = cell + offset
            if free_list[other] and dist_list[other] < 0:
                dist_list[other] = d
                queue.append(other)
    return np.asarray(dist_list, np.int64).reshape(padded.shape)[1:-1, 1:-1]


def static_route(obstacles, bounds, radius, start, goal, passable=-1.0, cell=0.25):
    """``route``, ``unsolvable`` or ``unknown`` for the static obstacles alone.

    ``route``: 4-connected cells all of whose points keep the disk clear of every obstacle join start
    and goal, so a path for the disk exists. ``unsolvable``: not even 8-connected cells whose centres
    come within half a cell diagonal of free space join them, with obstacles no higher than
    ``passable`` (what the library's jump clears) left out, so no path exists even jumping.
    """
    xmin, ymin, xmax, ymax = bounds
    cols, rows = int(math.ceil((xmax - xmin) / cell)), int(math.ceil((ymax - ymin) / cell))
    xs = xmin + (np.arange(cols) + 0.5) * cell
    ys = ymin + (np.arange(rows) + 0.5) * cell
    edge = np.minimum(
        np.minimum(xs[None, :] - xmin, xmax - xs[None, :]), np.minimum(ys[:, None] - ymin, ymax - ys[:, None])
    )
    near_all, near_blocking = edge.copy(), edge.copy()
    for o in obstacles:
        if "track" in o:
            continue
        (cx, cy), (sx, sy) = o["center"], o["size"]
        reach = math.hypot(sx, sy) / 2 + radius + cell
        c0, c1 = np.searchsorted(xs, [cx - reach, cx + reach])
        r0, r1 = np.searchsorted(ys, [cy - reach, cy + reach])
        if c0 >= c1 or r0 >= r1:
            continue
        d = rect_distance(xs[None, c0:c1], ys[r0:r1, None], cx, cy, o.get("angle", 0.0), sx / 2, sy / 2)
        window = (slice(r0, r1), slice(c0, c1))
        near_all[window] = np.minimum(near_all[window], d)
        if o["height"] > passable:
            near_blocking[window] = np.minimum(near_blocking[window], d)
    slack = cell / math.sqrt(2.0)

    def index(point):
        return (
            min(rows - 1, max(0, int((point[1] - ymin) / cell))),
            min(cols - 1, max(0, int((point[0] - xmin) / cell))),
        )

    g = index(goal)
    if _bfs(near_all >= radius + slack, index(start))[g] >= 0:
        return "route"
    if _bfs(near_blocking > radius - slack, index(start), diagonal=True)[g] < 0:
        return "unsolvable"
    return "unknown"


# --- families -------------------------------------------------------------------------------------


def _scatter(rng, count, area, keep_clear, clear_distance, lib, tall_share, prefix="box"):
    """Boxes of 0.4-2 m, at random angles, uniform over ``area``, none within ``clear_distance`` of the
    points in ``keep_clear``; low ones no higher than the library's jump clears (when it has one)."""
    x0, y0, x1, y1 = area
    boxes = []
    while len(boxes) < count:
        x, y = _u(rng, x0, x1), _u(rng, y0, y1)
        sx, sy = _u(rng, 0.4, 2.0), _u(rng, 0.4, 2.0)
        angle = _u(rng, 0.0, 90.0, 1)
        tall = rng.random() < tall_share
        if lib.jump is not None:
            low = _u(rng, 0.3, 1.0) * lib.jump["clearance"]
        else:
            low = _u(rng, 0.2, 0.6)
        height = _u(rng, 1.0, 2.5) if tall else round(low, 3)
        if any(math.hypot(x - px, y - py) < clear_distance + math.hypot(sx, sy) / 2 for px, py in keep_clear):
            continue
        boxes.append(box(f"{prefix}{len(boxes)}", x, y, sx, sy, height=height, angle=angle))
    return boxes


def _labelled(obstacles, bounds, radius, start, goal, lib, what):
    passable = lib.jump["clearance"] if lib.jump else -1.0
    label = static_route(obstacles, bounds, radius, start, goal, passable)
    return label, f"{what}; static obstacles on a 0.25 m grid: {label}"


def _open(rng, lib, radius):
    start = (_u(rng, -50, 50), _u(rng, -50, 50))
    distance = float(np.exp(rng.uniform(math.log(25.0), math.log(400.0))))
    a = rng.uniform(0.0, 2 * math.pi)
    goal = (round(start[0] + distance * math.cos(a), 3), round(start[1] + distance * math.sin(a), 3))
    return start, goal, [], None, "route", f"open field, goal {distance:.0f} m away", None


def _clutter(rng, lib, radius):
    size = _u(rng, 20, 80, 1)
    density = _u(rng, 0.03, 0.08)
    half = size / 2
    corner = half - 1.5
    sx, sy = rng.choice([-1, 1], 2)
    start = (round(float(sx) * corner + _u(rng, -0.5, 0.5), 3), round(float(sy) * corner + _u(rng, -0.5, 0.5), 3))
    goal = (round(-float(sx) * corner + _u(rng, -0.5, 0.5), 3), round(-float(sy) * corner + _u(rng, -0.5, 0.5), 3))
    bounds = (-half, -half, half, half)
    boxes = _scatter(rng, int(round(density * size * size)), bounds, [start, goal], 3.0, lib, _u(rng, 0.4, 0.8))
    label, why = _labelled(
        boxes, bounds, radius, start, goal, lib, f"{size:g} m field, {len(boxes)} boxes ({density:g} per m^2)"
    )
    return start, goal, boxes, bounds, label, why, None


def _hurdles(rng, lib, radius):
    width = _u(rng, 3.0, 8.0, 2)
    x, rows, needed = 0.0, [], []
    for k in range(int(rng.integers(2, 7))):
        x += _u(rng, 4.0, 8.0) if k == 0 else _u(rng, 3.0, 10.0)
        thickness = _u(rng, 0.1, 0.3)
        if rng.random() < 0.5:  # low, across the whole width unless it has a gap too
            height = round(_u(rng, 0.4, 0.95) * lib.jump["clearance"], 3) if lib.jump else _u(rng, 0.2, 0.6)
            gap = _u(rng, 1.0, 2.0) if rng.random() < 0.3 else 0.0
            if not gap:
                needed.append((thickness, height))
        else:
            height, gap = _u(rng, 1.0, 2.0), _u(rng, 1.0, 2.0)
        y_gap = _u(rng, -width / 2 + gap / 2, width / 2 - gap / 2) if gap else width / 2
        for lo, hi in ((-width / 2, y_gap - gap / 2), (y_gap + gap / 2, width / 2)):
            if hi - lo > 0.05:
                rows.append(
                    box(
                        f"hurdle{len(rows)}",
                        round(x, 3),
                        round((lo + hi) / 2, 3),
                        thickness,
                        round(hi - lo, 3),
                        height=height,
                    )
                )
    goal = (round(x + _u(rng, 2.5, 5.0), 3), _u(rng, -width / 2 + 0.8, width / 2 - 0.8))
    start = (0.0, _u(rng, -width / 2 + 0.8, width / 2 - 0.8))
    bounds = (-2.0, -width / 2, goal[0] + 2.0, width / 2)
    verdicts = [_jump_verdict(lib, radius, t, h) for t, h in needed]
    label = next((v for v in ("unsolvable", "unknown") if v in verdicts), "route")
    why = (
        f"{len(rows)} hurdle boxes in {width:g} m; {len(needed)} rows across the width"
        + (f", {verdicts.count('unsolvable')} the library's jump cannot clear" if "unsolvable" in verdicts else "")
        + (f", {verdicts.count('unknown')} it may just clear" if "unknown" in verdicts else "")
    )
    return start, goal, rows, bounds, label, why, None


def _merge(spans):
    spans = sorted(spans)
    out = []
    for a, b in spans:
        if out and a <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _wall_boxes(lines, thickness, height, prefix="wall"):
    """Thin walls from {("x" or "y", coordinate): [(from, to), ...]}: spans that touch become one box."""
    boxes = []
    for (axis, c), spans in sorted(lines.items()):
        for a, b in _merge(spans):
            mid, length = round((a + b) / 2, 4), round(b - a, 4)
            name = f"{prefix}{len(boxes)}"
            boxes.append(
                box(name, c, mid, thickness, length, height)
                if axis == "x"
                else box(name, mid, c, length, thickness, height)
            )
    return boxes


def _maze_links(rng, cols, rows, loops):
    """A random depth-first maze over cells (col, row), plus ``loops`` of the remaining walls opened."""
    seen = {(0, 0)}
    stack, links = [(0, 0)], set()
    while stack:
        c, r = stack[-1]
        options = [
            (c + dc, r + dr)
            for dc, dr in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= c + dc < cols and 0 <= r + dr < rows and (c + dc, r + dr) not in seen
        ]
        if not options:
            stack.pop()
            continue
        nxt = options[int(rng.integers(len(options)))]
        links.add(frozenset(((c, r), nxt)))
        seen.add(nxt)
        stack.append(nxt)
    for c in range(cols):
        for r in range(rows):
            for nxt in ((c + 1, r), (c, r + 1)):
                if nxt[0] < cols and nxt[1] < rows and rng.random() < loops:
                    links.add(frozenset(((c, r), nxt)))
    return links


def _far_cells(links, cells, rng):
    """Two cells far apart along the links (a random one's farthest, and that one's farthest) and how many
    links apart they are."""

    def farthest(origin):
        dist, queue = {origin: 0}, deque([origin])
        while queue:
            a = queue.popleft()
            for link in links:
                if a in link:
                    (b,) = link - {a}
                    if b not in dist:
                        dist[b] = dist[a] + 1
                        queue.append(b)
        far = max(dist, key=lambda k: (dist[k], k))
        return far, dist[far]

    a, _ = farthest(cells[int(rng.integers(len(cells)))])
    return (a, *farthest(a))


def _maze(rng, lib, radius):
    cols, rows = int(rng.integers(3, 11)), int(rng.integers(3, 11))
    size, thickness = _u(rng, 1.6, 3.5, 2), _u(rng, 0.1, 0.3, 2)
    links = _maze_links(rng, cols, rows, _u(rng, 0.0, 0.15))
    lines = {}
    for c in range(cols):
        for r in range(rows):
            if c + 1 < cols and frozenset(((c, r), (c + 1, r))) not in links:
                lines.setdefault(("x", round((c + 1) * size, 4)), []).append((r * size, (r + 1) * size))
            if r + 1 < rows and frozenset(((c, r), (c, r + 1))) not in links:
                lines.setdefault(("y", round((r + 1) * size, 4)), []).append((c * size, (c + 1) * size))
    walls = _wall_boxes(lines, thickness, _u(rng, 1.5, 3.0, 2))
    a, b, steps = _far_cells(links, [(c, r) for c in range(cols) for r in range(rows)], rng)
    centre = lambda cell: (round((cell[0] + 0.5) * size, 3), round((cell[1] + 0.5) * size, 3))  # noqa: E731
    return (
        centre(a),
        centre(b),
        walls,
        (0.0, 0.0, cols * size, rows * size),
        "route",
        f"{cols} x {rows} maze of {size:g} m cells, {len(walls)} walls",
        (steps + 1) * size,
    )


def _rooms(rng, lib, radius):
    widths = [_u(rng, 3.0, 8.0, 2) for _ in range(int(rng.integers(2, 6)))]
    heights = [_u(rng, 3.0, 8.0, 2) for _ in range(int(rng.integers(2, 5)))]
    xs, ys = np.concatenate(([0.0], np.cumsum(widths))), np.concatenate(([0.0], np.cumsum(heights)))
    thickness = _u(rng, 0.15, 0.3, 2)
    links = _maze_links(rng, len(widths), len(heights), 0.25)  # a door for every link
    lines = {}
    for c in range(len(widths)):
        for r in range(len(heights)):
            for (nc, nr), axis in (((c + 1, r), "x"), ((c, r + 1), "y")):
                if nc >= len(widths) or nr >= len(heights):
                    continue
                lo, hi = (ys[r], ys[r + 1]) if axis == "x" else (xs[c], xs[c + 1])
                lo, hi = float(lo), float(hi)
                key = (axis, round(float(xs[c + 1] if axis == "x" else ys[r + 1]), 4))
                spans = lines.setdefault(key, [])
                if frozenset(((c, r), (nc, nr))) in links:
                    margin = 0.5 + thickness
                    door = _u(rng, 1.0, min(2.0, hi - lo - 2 * margin))
                    d0 = _u(rng, lo + margin, hi - margin - door)
                    spans += [(lo, d0), (d0 + door, hi)]
                else:
                    spans.append((lo, hi))
    height = _u(rng, 2.0, 3.0, 2)
    walls = _wall_boxes(lines, thickness, height)
    furniture = []
    for c in range(len(widths)):  # 1.8 m clear along every wall, so the doors stay reachable
        for r in range(len(heights)):
            room_w, room_h = widths[c] - 3.6, heights[r] - 3.6
            if room_w > 0.3 and room_h > 0.3 and rng.random() < 0.4:
                furniture.append(
                    box(
                        f"furniture{len(furniture)}",
                        round(float(xs[c] + xs[c + 1]) / 2, 3),
                        round(float(ys[r] + ys[r + 1]) / 2, 3),
                        _u(rng, 0.3, min(2.0, room_w)),
                        _u(rng, 0.3, min(2.0, room_h)),
                        height=_u(rng, 0.3, 1.2),
                        angle=_u(rng, -10, 10, 1),
                    )
                )
    a, b, steps = _far_cells(links, [(c, r) for c in range(len(widths)) for r in range(len(heights))], rng)

    def spot(cell):
        """Anywhere in the room clear of its walls and furniture (the strip along its left wall always is)."""
        c, r = cell
        margin = 0.8 + thickness / 2
        x0, x1, y0, y1 = (
            float(xs[c]) + margin,
            float(xs[c + 1]) - margin,
            float(ys[r]) + margin,
            float(ys[r + 1]) - margin,
        )
        for _ in range(50):
            x, y = _u(rng, x0, x1), _u(rng, y0, y1)
            if all(
                rect_distance(x, y, f["center"][0], f["center"][1], f["angle"], f["size"][0] / 2, f["size"][1] / 2)
                > MAX_RADIUS + 0.2
                for f in furniture
            ):
                return x, y
        return round(x0 + _u(rng, 0.0, 0.2), 3), _u(rng, y0, y1)

    return (
        spot(a),
        spot(b),
        walls + furniture,
        (0.0, 0.0, float(xs[-1]), float(ys[-1])),
        "route",
        f"{len(widths)} x {len(heights)} rooms, {len(links)} doors, {len(furniture)} pieces of furniture",
        (steps + 1) * 2 * max(widths + heights),
    )


def merge_cells(blocked):
    """Blocked cells of a grid (rows = y, cols = x, 1 m each) as few rectangles: runs along each row,
    then runs with the same ends on consecutive rows stacked. -> [(col0, row0, col1, row1)], ends open."""
    rects, active = [], {}  # (c0, c1) -> first row
    rows = blocked.shape[0]
    for r in range(rows + 1):
        runs = set()
        if r < rows:
            line = np.concatenate(([False], blocked[r], [False])).astype(np.int8)
            change = np.flatnonzero(np.diff(line))
            runs = {(int(a), int(b)) for a, b in zip(change[::2], change[1::2])}
        for run in sorted(set(active) - runs):
            rects.append((run[0], active.pop(run), run[1], r))
        for run in sorted(runs - set(active)):
            active[run] = r
    return rects


def _grid_rooms(rng, n):
    free = np.zeros((n, n), bool)
    rooms = []
    for _ in range(200):
        w, h = int(rng.integers(4, max(6, n // 5))), int(rng.integers(4, max(6, n // 5)))
        c, r = int(rng.integers(1, n - w - 1)), int(rng.integers(1, n - h - 1))
        if free[max(0, r - 1) : r + h + 1, max(0, c - 1) : c + w + 1].any():
            continue
        free[r : r + h, c : c + w] = True
        rooms.append((c + w // 2, r + h // 2))
        if len(rooms) >= max(3, (n * n) // 120):
            break
    width = int(rng.integers(1, 3))
    order = [rooms[i] for i in rng.permutation(len(rooms))]
    pairs = list(zip(order, order[1:])) + [
        (order[int(rng.integers(len(order)))], order[int(rng.integers(len(order)))]) for _ in range(len(order) // 4)
    ]
    for (c0, r0), (c1, r1) in pairs:  # L-shaped corridors, one way round or the other
        if rng.random() < 0.5:
            free[r0 : r0 + width, min(c0, c1) : max(c0, c1) + width] = True
            free[min(r0, r1) : max(r0, r1) + width, c1 : c1 + width] = True
        else:
            free[min(r0, r1) : max(r0, r1) + width, c0 : c0 + width] = True
            free[r1 : r1 + width, min(c0, c1) : max(c0, c1) + width] = True
    return free, f"{len(rooms)} rooms, corridors {width} wide"


def _grid_maze(rng, n):
    width = int(rng.integers(max(1, n // 64), 5))
    cells = (n - 1) // (width + 1)
    links = _maze_links(rng, cells, cells, _u(rng, 0.0, 0.1))
    free = np.zeros((n, n), bool)
    at = lambda k: 1 + k * (width + 1)  # noqa: E731
    for c in range(cells):
        for r in range(cells):
            free[at(r) : at(r) + width, at(c) : at(c) + width] = True
    for link in links:
        (c0, r0), (c1, r1) = sorted(link)
        free[at(r0) : at(r1) + width, at(c0) : at(c1) + width] = True
    return free, f"maze, corridors {width} wide"


def _grid_streets(rng, n):
    free = np.ones((n, n), bool)
    street = int(rng.integers(2, 7))

    def cuts():
        out, k = [], street
        while k < n - street:
            length = int(rng.integers(6, 21))
            out.append((k, min(n - street, k + length)))
            k += length + street
        return out

    blocks = 0
    for c0, c1 in cuts():
        for r0, r1 in cuts():
            if rng.random() < 0.9:
                free[r0:r1, c0:c1] = False
                blocks += 1
    clutter = (rng.random((n, n)) < 0.01) & free
    free &= ~clutter
    return free, f"streets {street} wide, {blocks} blocks, {int(clutter.sum())} single cells"


def _grid(rng, lib, radius):
    kind = ("rooms", "maze", "streets")[int(rng.integers(3))]
    n = int(rng.choice({"rooms": [32, 64, 128], "maze": [32, 64, 128], "streets": [64, 128, 256]}[kind]))
    free, what = {"rooms": _grid_rooms, "maze": _grid_maze, "streets": _grid_streets}[kind](rng, n)
    open_cells = np.argwhere(free)
    for _ in range(10):  # not in a pocket walled off by single cells
        origin = tuple(int(v) for v in open_cells[int(rng.integers(len(open_cells)))])
        if (_bfs(free, origin) >= 0).sum() >= 0.5 * len(open_cells):
            break

    def far(cell):  # a random cell among those at least 80% as far as the farthest
        dist = _bfs(free, cell)
        far_cells = np.argwhere(dist >= 0.8 * dist.max())
        cell = tuple(int(v) for v in far_cells[int(rng.integers(len(far_cells)))])
        return cell, int(dist[cell])

    a, _ = far(origin)
    b, steps = far(a)
    height = _u(rng, 2.0, 3.0, 2)
    boxes = [
        box(f"cells{i}", (c0 + c1) / 2, (r0 + r1) / 2, c1 - c0, r1 - r0, height=height)
        for i, (c0, r0, c1, r1) in enumerate(merge_cells(~free))
    ]
    centre = lambda cell: (cell[1] + 0.5, cell[0] + 0.5)  # noqa: E731  (row = y, col = x)
    return (
        centre(a),
        centre(b),
        boxes,
        (0.0, 0.0, float(n), float(n)),
        "route",
        f"{n} x {n} grid level: {what}; {int((~free).sum())} blocked cells in {len(boxes)} boxes",
        float(steps),
    )


def _track_clear(points, reach, keep_clear, distance):
    """Whether a polyline of centres stays ``distance`` + ``reach`` from each point to keep clear."""
    p = np.asarray(points, float)
    a, b = p[:-1], p[1:]
    for q in keep_clear:
        q = np.asarray(q, float)
        ab = b - a
        t = np.clip(np.sum((q - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0.0, 1.0)
        gap = np.hypot(*(a + t[:, None] * ab - q).T)
        if gap.min() < distance + reach:
            return False
    return True


def _movers(rng, count, half, keep_clear, radius):
    """Ping-pong and looping carts that never come near the points to keep clear."""
    movers = []
    for _ in range(50 * count):
        if len(movers) == count:
            break
        sx, sy = _u(rng, 0.8, 2.0), _u(rng, 0.5, 1.2)
        speed = _u(rng, 0.8, 2.5)
        x, y = _u(rng, -half + 1, half - 1), _u(rng, -half + 1, half - 1)
        if rng.random() < 0.6:
            length, a = _u(rng, 3.0, 8.0), _u(rng, 0.0, 360.0, 1)
            dx, dy = round(length * math.cos(math.radians(a)), 3), round(length * math.sin(math.radians(a)), 3)
            track = pingpong_track(
                x, y, dx, dy, round(math.pi * length / speed, 3), angle=a, phase=_u(rng, 0.0, 1.0), samples=13
            )
        else:
            rho, direction = _u(rng, 1.5, 5.0), int(rng.choice([-1, 1]))
            period, phase, a = round(2 * math.pi * rho / speed, 3), _u(rng, 0.0, 2 * math.pi), _u(rng, 0.0, 180.0, 1)
            around = phase + direction * np.linspace(0.0, 2 * math.pi, 17)
            centres = np.column_stack((x + rho * np.cos(around), y + rho * np.sin(around)))
            centres[-1] = centres[0]
            track = {
                "times": np.linspace(0.0, period, 17).tolist(),
                "centers": centres.tolist(),
                "angles": [a] * 17,
                "cycle": True,
            }
        if not _track_clear(track["centers"], math.hypot(sx, sy) / 2, keep_clear, radius + 1.0):
            continue
        x0, y0 = track["centers"][0]
        movers.append(
            box(f"cart{len(movers)}", x0, y0, sx, sy, height=_u(rng, 1.0, 2.0), angle=track["angles"][0], track=track)
        )
    return movers


def _moving(rng, lib, radius):
    half = 15.0
    start = (-13.0, _u(rng, -10, 10))
    goal = (13.0, _u(rng, -10, 10))
    bounds = (-half, -half, half, half)
    density = _u(rng, 0.0, 0.03)
    statics = _scatter(rng, int(round(density * 4 * half * half)), bounds, [start, goal], 2.5, lib, 0.7)
    movers = _movers(rng, int(rng.integers(0, 51)), half, [start, goal], radius)
    label, why = _labelled(
        statics,
        bounds,
        radius,
        start,
        goal,
        lib,
        f"{len(movers)} moving carts and {len(statics)} static boxes in a 30 m field",
    )
    return start, goal, statics + movers, bounds, label, why, None


def _gate(rng, lib, radius):
    """Walls across the field, each with a sliding gate shut until after the character can first get there."""
    length, width = _u(rng, 10.0, 25.0, 2), _u(rng, 4.0, 10.0, 2)
    start = (0.0, _u(rng, -width / 2 + 0.8, width / 2 - 0.8))
    goal = (length, _u(rng, -width / 2 + 0.8, width / 2 - 0.8))
    walls = int(rng.integers(1, 3))
    obstacles = []
    for k in range(walls):
        x = round(length * (k + 1) / (walls + 1) + _u(rng, -1.0, 1.0), 3)
        thickness, gap, height = _u(rng, 0.2, 0.4), _u(rng, 1.2, 2.5), _u(rng, 2.0, 2.5)
        y = _u(rng, -width / 2 + gap / 2 + 0.3, width / 2 - gap / 2 - 0.3)
        for lo, hi in ((-width / 2, y - gap / 2), (y + gap / 2, width / 2)):
            obstacles.append(
                box(f"wall{len(obstacles)}", x, round((lo + hi) / 2, 3), thickness, round(hi - lo, 3), height=height)
            )
        shift = gap + 0.1 if y < 0 else -(gap + 0.1)  # slides over the longer wall
        shut = round(x / lib.top_speed + _u(rng, 1.5, 5.0), 3)  # still shut when the fastest could be there
        move, open_for, shut_again = _u(rng, 0.5, 1.5), _u(rng, 1.5, 4.0), _u(rng, 1.0, 4.0)
        times = np.cumsum([0.0, shut, move, open_for, move, shut_again]).round(3).tolist()
        centres = [[x, y], [x, y], [x, round(y + shift, 3)], [x, round(y + shift, 3)], [x, y], [x, y]]
        obstacles.append(
            box(
                f"gate{k}",
                x,
                y,
                thickness,
                round(gap + 0.2, 3),
                height=height,
                track={"times": times, "centers": centres, "angles": [0.0] * 6, "cycle": True},
            )
        )
    bounds = (-2.0, -width / 2, length + 2.0, width / 2)
    return (
        start,
        goal,
        obstacles,
        bounds,
        "route",
        f"{walls} wall(s) with a sliding gate, {length:g} x {width:g} m",
        None,
    )


def winding_route(pieces, step=0.1):
    """A polyline (points ``step`` apart) from the origin heading +X through ``pieces``: ("straight",
    length) or ("arc", radius, degrees; positive turns left)."""
    x, y, h = 0.0, 0.0, 0.0
    points = [(x, y)]
    for piece in pieces:
        if piece[0] == "straight":
            n = max(1, int(round(piece[1] / step)))
            ds, dh = piece[1] / n, 0.0
        else:
            _, radius, degrees = piece
            length = radius * math.radians(abs(degrees))
            n = max(1, int(round(length / step)))
            ds, dh = length / n, math.radians(degrees) / n
        for _ in range(n):  # each step along the chord of its arc piece
            x += ds * math.cos(h + dh / 2) * (1.0 if dh == 0 else math.sin(dh / 2) / (dh / 2))
            y += ds * math.sin(h + dh / 2) * (1.0 if dh == 0 else math.sin(dh / 2) / (dh / 2))
            h += dh
            points.append((round(x, 6), round(y, 6)))
    return points


def serpentine(rng, length, min_radius=3.0):
    """Pieces of a winding route about ``length`` long: straights joined by hairpins (U-turns) of radius
    ``min_radius``-2x that, alternately left and right, and now and then a wiggle (a bend and its opposite)
    that shifts a row toward the side the route winds on, so that rows never come near each other."""
    pieces, total, side = [], 0.0, 1
    while total < length:
        straight = _u(rng, 2.0, 10.0)
        pieces.append(("straight", straight))
        total += straight
        if rng.random() < 0.3:
            bend, radius = _u(rng, 30.0, 90.0, 1), _u(rng, min_radius, 2 * min_radius)
            pieces += [("arc", radius, side * bend), ("straight", _u(rng, 0.0, 3.0)), ("arc", radius, -side * bend)]
            total += 2 * radius * math.radians(bend)
        if total >= length:
            break
        radius = _u(rng, min_radius, 2 * min_radius)
        pieces.append(("arc", radius, side * 180.0))
        total += math.pi * radius
        side = -side
    return pieces


def _follows(lib, radius, half_width):
    """Whether some travelling motion of the library turns at least as tightly as ``radius`` (an arc of its
    widest spread turn, or a pivot whose straight stride bulges less than half the half width)."""
    for m in lib.motions:
        root = m["root"]
        length = float(np.sum(np.hypot(np.diff(root["forward"]), np.diff(root["left"]))))
        widest = math.radians(max(abs(m["turns"][0]), abs(m["turns"][1])))
        if length < 0.3 or widest == 0 or m.get("airborne"):
            continue
        if m.get("turn_mode") == "spread" and length / widest <= 0.8 * radius:
            return True
        if (
            m.get("turn_mode", "start") == "start"
            and length * length / (8 * radius) < half_width / 2
            and (widest >= length / radius)
        ):
            return True
    return False


def _routes(rng, lib, radius):
    """A winding route of 20-100 m with hairpins of 3-6 m radius and a corridor of 0.5-2 m half width,
    half of them with boxes on the route (tall ones at the side that leave half a metre of the corridor
    free for the root, low steps across it where the library jumps), half with waypoints on it."""
    length, half_width = _u(rng, 20.0, 100.0, 1), _u(rng, 0.5, 2.0, 2)
    min_radius = _u(rng, 3.0, 6.0, 2)
    points = np.array(winding_route(serpentine(rng, length, min_radius)))
    a = _u(rng, 0.0, 360.0, 1)
    c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
    origin = np.array([_u(rng, -20, 20), _u(rng, -20, 20)])
    points = np.round(origin + points @ np.array([[c, s], [-s, c]]), 4)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    points, arc = points[arc <= length], arc[arc <= length]
    obstacles, waypoints = [], []
    if rng.random() < 0.5:
        for k in range(int(rng.integers(1, 5))):
            at = _u(rng, 4.0, arc[-1] - 4.0)
            i = int(np.searchsorted(arc, at))
            d = points[min(i + 1, len(points) - 1)] - points[max(i - 1, 0)]
            heading = math.degrees(math.atan2(d[1], d[0]))
            n = np.array([-d[1], d[0]]) / np.hypot(*d)
            if lib.jump is not None and rng.random() < 0.5:  # a low step across the corridor, to jump
                depth = _u(rng, 0.1, 0.3)
                centre = points[i]
                obstacles.append(
                    box(
                        f"step{k}",
                        round(float(centre[0]), 3),
                        round(float(centre[1]), 3),
                        depth,
                        round(2 * half_width + 2.0, 3),
                        height=round(_u(rng, 0.3, 0.9) * lib.jump["clearance"], 3),
                        angle=round(heading, 2),
                    )
                )
            else:  # a tall box from one side, its inner edge at e across the corridor
                side = float(rng.choice([-1.0, 1.0]))
                edge = _u(rng, radius + 0.5 - half_width, half_width + 0.3)
                depth, span = _u(rng, 0.4, 1.5), _u(rng, 0.5, 2.0)
                centre = points[i] + side * n * (edge + span / 2)
                obstacles.append(
                    box(
                        f"box{k}",
                        round(float(centre[0]), 3),
                        round(float(centre[1]), 3),
                        depth,
                        span,
                        height=_u(rng, 1.0, 2.0),
                        angle=round(heading, 2),
                    )
                )
    if rng.random() < 0.5:
        at = 0.0
        while True:
            at += _u(rng, 5.0, 12.0)
            if at > arc[-1] - 3.0:
                break
            i = int(np.searchsorted(arc, at))
            waypoints.append({"position": [float(points[i][0]), float(points[i][1])], "radius": _u(rng, 0.5, 1.0, 2)})
    start, goal = tuple(points[0]), tuple(points[-1])
    near = [o for o in obstacles if min(np.hypot(*(np.array(o["center"]) - np.array(p))) for p in (start, goal)) < 3.0]
    obstacles = [o for o in obstacles if o not in near]
    label = "route" if not obstacles and _follows(lib, min_radius, half_width) else "unknown"
    why = (
        f"{arc[-1]:.0f} m route, hairpins from {min_radius:g} m radius, half width {half_width:g} m, "
        f"{len(obstacles)} obstacles on it, {len(waypoints)} waypoints"
    )
    # facing along the route, give or take 20 degrees: a corridor leaves no room to turn round in
    extra = {
        "corridor": {"points": points.tolist(), "half_width": half_width},
        "character": {"heading": round(a + _u(rng, -20.0, 20.0, 1), 1)},
        "goal": {"heading": None},
    }  # the route decides how the character arrives
    if waypoints:
        extra["waypoints"] = waypoints
    return start, goal, obstacles, None, label, why, float(arc[-1]), extra


BUILDERS = {
    "open": _open,
    "clutter": _clutter,
    "hurdles": _hurdles,
    "maze": _maze,
    "rooms": _rooms,
    "grid": _grid,
    "moving": _moving,
    "gate": _gate,
    "routes": _routes,
}


def _build(rng, family):
    lib = motion_library(rng, jump_share=0.9 if family == "hurdles" else 0.75)
    radius = _u(rng, 0.25, MAX_RADIUS, 2)
    start, goal, obstacles, bounds, label, why, route, *extra = BUILDERS[family](rng, lib, radius)
    # The horizon (s of planned motion) must not be what makes a far goal unreachable: 120 s, the
    # default, or 3 x what the fastest motion needs along the route, whichever is more.
    route = route or math.hypot(goal[0] - start[0], goal[1] - start[1])
    horizon = max(120.0, float(math.ceil(3.0 * route / lib.top_speed + 30.0)))
    goal_heading = _u(rng, -180, 180, 1) if rng.random() < 0.15 else None
    goal_motions = ["idle"] if lib.motions[0]["name"] == "idle" and rng.random() < 0.15 else None
    data = problem(
        start,
        goal,
        obstacles,
        heading=_u(rng, -180, 180, 1),
        motion=lib.start,
        goal_radius=_u(rng, 0.4, 1.0, 2),
        bounds=bounds,
        motions=lib.motions,
        transitions=lib.transitions,
        radius=radius,
        settings={"time_limit": TIME_LIMIT, "horizon": horizon},
        goal_heading=goal_heading,
        goal_motions=goal_motions,
    )
    for fields in extra:  # a family's own fields (routes: corridor, waypoints, the start heading)
        for key, value in fields.items():
            if isinstance(data.get(key), dict):
                data[key].update(value)
            else:
                data[key] = value
    return data, label, why


def make(family, seed, index):
    """Valid case ``index`` of a family for a seed."""
    data, label, why = _build(_rng(family, seed, index, False), family)
    return Case(case_name(family, seed, index), family, seed, index, data, label, why)


# --- invalid by construction ----------------------------------------------------------------------


def _corruptions(data):
    """(what, the JSON path it breaks, how to break the data in place) for each way this problem can be
    broken on its own, so that the path is the first and only thing wrong."""
    motions, obstacles = data["motions"], data["obstacles"]
    x, y = data["character"]["position"]
    r = data["character"]["radius"]
    gx, gy = data["goal"]["position"]
    g = data["goal"]["radius"]
    out = [
        (
            "the start inside an obstacle",
            "character.position",
            lambda d: d["obstacles"].append(box("on_start", x, y, 2 * r + 0.4, 2 * r + 0.4, height=1.0)),
        ),
        (
            "a start motion that is not in the library",
            "character.motion",
            lambda d: d["character"].update(motion=UNKNOWN_MOTION),
        ),
        (
            "a goal motion that is not in the library",
            "goal.motions[0]",
            lambda d: d["goal"].update(motions=[UNKNOWN_MOTION]),
        ),
        ("a negative radius", "character.radius", lambda d: d["character"].update(radius=-r)),
    ]
    if math.hypot(gx - x, gy - y) > (g + 0.5) * math.sqrt(2.0) + r + 0.1:  # the box must leave the start clear
        out.append(
            (
                "the goal inside an obstacle",
                "goal.position",
                lambda d: d["obstacles"].append(box("on_goal", gx, gy, 2 * g + 1.0, 2 * g + 1.0, height=1.0)),
            )
        )
    for i, motion in enumerate(motions):
        step = motion["turns"][2] or 10.0
        out += [
            (
                "a turn range whose max is below its min",
                f"motions[{i}].turns",
                lambda d, i=i, step=step: d["motions"][i].update(turns=[step, -step, step]),
            ),
            (
                "a negative turn step",
                f"motions[{i}].turns[2]",
                lambda d, i=i, step=step: d["motions"][i].update(turns=[-step, step, -step]),
            ),
            (
                "root times that do not start at 0",
                f"motions[{i}].root.times",
                lambda d, i=i: d["motions"][i]["root"]["times"].__setitem__(0, d["motions"][i]["root"]["times"][1] / 2),
            ),
            (
                "root times that do not end at the duration",
                f"motions[{i}].root.times",
                lambda d, i=i: d["motions"][i].update(duration=round(d["motions"][i]["duration"] * 1.1, 3)),
            ),
        ]
        if i > 0:
            out.append(
                (
                    "a motion name used twice",
                    f"motions[{i}].name",
                    lambda d, i=i: d["motions"][i].update(name=d["motions"][i - 1]["name"]),
                )
            )
        if motion.get("airborne"):
            out.append(
                (
                    "an airborne window past the clip's end",
                    f"motions[{i}].airborne",
                    lambda d, i=i: d["motions"][i].update(airborne=[0.1, round(d["motions"][i]["duration"] * 1.2, 3)]),
                )
            )
    for k in range(len(data["transitions"])):
        out.append(
            (
                "a transition to a motion that is not in the library",
                f"transitions[{k}].to",
                lambda d, k=k: d["transitions"][k].update(to=UNKNOWN_MOTION),
            )
        )
    if data.get("corridor"):
        out += [
            (
                "a corridor of negative half width",
                "corridor.half_width",
                lambda d: d["corridor"].update(half_width=-d["corridor"]["half_width"]),
            ),
            (
                "a corridor of one point",
                "corridor.points",
                lambda d: d["corridor"].update(points=d["corridor"]["points"][:1]),
            ),
        ]
    for k in range(len(data.get("waypoints") or [])):
        out.append(
            (
                "a waypoint inside an obstacle",
                f"waypoints[{k}].position",
                lambda d, k=k: d["obstacles"].append(
                    box(
                        "on_waypoint",
                        *d["waypoints"][k]["position"],
                        2 * d["waypoints"][k]["radius"] + 1.0,
                        2 * d["waypoints"][k]["radius"] + 1.0,
                        height=1.0,
                    )
                ),
            )
        )
    if obstacles:
        k = len(obstacles) - 1
        out.append(
            (
                "an obstacle of size 0",
                f"obstacles[{k}].size[1]",
                lambda d, k=k: d["obstacles"][k].update(size=[d["obstacles"][k]["size"][0], 0.0]),
            )
        )
    for k in [i for i, o in enumerate(obstacles) if "track" in o][:3]:
        out.append(
            (
                "a track whose times go backwards",
                f"obstacles[{k}].track.times",
                lambda d, k=k: d["obstacles"][k]["track"]["times"].reverse(),
            )
        )
    if data.get("bounds"):
        xmin, ymin, xmax, ymax = data["bounds"]
        out += [
            ("bounds with min and max swapped", "bounds", lambda d: d.update(bounds=[xmax, ymin, xmin, ymax])),
            (
                "a start outside the bounds",
                "character.position",
                lambda d: d["character"].update(position=[xmin - 5.0, ymin - 5.0]),
            ),
        ]
    return out


def make_invalid(family, seed, index):
    """Invalid case ``index``: a problem of the family broken in one way that names one JSON path."""
    rng = _rng(family, seed, index, True)
    data, _, _ = _build(rng, family)
    kinds = {}
    for option in _corruptions(data):  # each kind of breakage equally likely, however many places it has
        kinds.setdefault(option[0], []).append(option)
    options = kinds[sorted(kinds)[int(rng.integers(len(kinds)))]]
    what, path, change = options[int(rng.integers(len(options)))]
    change(data)
    return Case(
        case_name(family, seed, index, invalid=True),
        family,
        seed,
        index,
        data,
        "invalid",
        f"invalid by construction: {what}",
        path,
    )


# --- the route targets of issue #15 ----------------------------------------------------------------

ROUTE_TARGETS = ("winding_50m", "waypoints_10", "tight_corner")


def _demo_library(in_place_turns=True):
    from .examples import demo_motions, demo_transitions

    motions, transitions = demo_motions(), demo_transitions()
    if not in_place_turns:  # nothing turns on the spot: a corner tighter than the arcs cannot be taken
        motions = [m for m in motions if m["name"] != "idle"]
        transitions = [t for t in transitions if "idle" not in (t["from"], t["to"])]
    return motions, transitions


def route_target(target, seed, index):
    """Case ``index`` of one of the issue's route targets, drawn from the seed with the demo library:
    ``winding_50m``: a 50 m serpentine with hairpins of 3-6 m radius, half width 1 m (expect a plan);
    ``waypoints_10``: 10 waypoints (radius 0.5 m) 5-7 m apart, 3 m either side of a 60 m line (expect a
    plan passing them in order); ``tight_corner``: a 0.2 m half width corridor with a 90 degree corner
    and no motion that turns on the spot (expect no_path naming the corridor)."""
    rng = np.random.default_rng([int(seed), zlib.crc32(target.encode()), int(index)])
    if target == "winding_50m":
        points = np.array(winding_route(serpentine(rng, 52.0, 3.0)))
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
        points = points[arc <= 50.0]
        motions, transitions = _demo_library()
        data = problem(tuple(points[0]), tuple(points[-1]), heading=0.0, motions=motions, transitions=transitions)
        data["corridor"] = {"points": points.tolist(), "half_width": 1.0}
        return data, "route"
    if target == "waypoints_10":
        x, points = 0.0, []
        for _ in range(10):
            x += _u(rng, 5.0, 7.0)
            points.append([round(x, 3), _u(rng, -3.0, 3.0)])
        motions, transitions = _demo_library()
        data = problem((0.0, 0.0), (round(x + _u(rng, 3.0, 6.0), 3), 0.0), motions=motions, transitions=transitions)
        data["waypoints"] = [{"position": p, "radius": 0.5} for p in points]
        return data, "route"
    if target == "tight_corner":
        first, second = _u(rng, 4.0, 15.0), _u(rng, 4.0, 15.0)
        side = float(rng.choice([-1.0, 1.0]))
        a = _u(rng, 0.0, 360.0, 1)
        c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
        points = np.array([(0.0, 0.0), (first, 0.0), (first, side * second)]) @ np.array([[c, s], [-s, c]])
        motions, transitions = _demo_library(in_place_turns=False)
        data = problem(
            tuple(points[0]), tuple(points[-1]), heading=a, motion="walk", motions=motions, transitions=transitions
        )
        data["corridor"] = {"points": points.round(4).tolist(), "half_width": 0.2}
        return data, "unsolvable"
    raise ValueError(f"no route target {target!r}; known: {', '.join(ROUTE_TARGETS)}")
