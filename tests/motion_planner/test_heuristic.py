"""The distance heuristics against real paths, and the lattice's cell table."""

import heapq
import math
import random

import numpy as np
import pytest

from motion_planner import examples as ex
from motion_planner.geometry import ObstacleSet, rect_distance
from motion_planner.heuristic import (
    ArrivalBound,
    DistanceHeuristic,
    HeadingDeficit,
    LatticeDirections,
    VisibilityHeuristic,
    heading_period,
)
from motion_planner.lattice import Lattice
from motion_planner.problem import parse_problem

CELL = 0.1


def random_problem(seed):
    rng = random.Random(seed)
    boxes = [
        ex.box(
            f"b{i}",
            round(rng.uniform(1, 9), 2),
            round(rng.uniform(-4, 4), 2),
            round(rng.uniform(0.2, 3), 2),
            round(rng.uniform(0.2, 3), 2),
            height=2.0,
            angle=round(rng.uniform(0, 90), 1),
        )
        for i in range(6)
    ]
    return parse_problem(ex.problem((-1, 0), (11, 0), boxes, bounds=(-2, -5, 12, 5)))


def grid_path_lengths(problem, obstacles):
    """Lengths of real collision-free paths from every grid cell to the goal disk (16-connected Dijkstra on
    cells whose centre keeps radius + cell from every obstacle: every point of a move between them is
    within 0.71 cell of a free centre, so the disk stays clear)."""
    xmin, ymin, xmax, ymax = problem.bounds
    xs = np.arange(xmin + CELL / 2, xmax, CELL)
    ys = np.arange(ymin + CELL / 2, ymax, CELL)
    gx, gy = np.meshgrid(xs, ys)
    clearance = np.min(
        rect_distance(
            gx[..., None],
            gy[..., None],
            obstacles.center[:, 0],
            obstacles.center[:, 1],
            obstacles.angle,
            obstacles.half[:, 0],
            obstacles.half[:, 1],
        ),
        axis=-1,
    )
    edge = np.minimum.reduce([gx - xmin, gy - ymin, xmax - gx, ymax - gy])
    free = (clearance > problem.radius + CELL) & (edge > problem.radius + CELL)
    ny, nx = free.shape
    dist = np.full(free.shape, math.inf)
    goal_d = np.hypot(gx - problem.goal_position[0], gy - problem.goal_position[1])
    heap = []
    for r, c in zip(*np.nonzero(free & (goal_d <= problem.goal_radius))):
        dist[r, c] = 0.0
        heap.append((0.0, int(r), int(c)))
    heapq.heapify(heap)
    moves = [(dr, dc) for dr in range(-2, 3) for dc in range(-2, 3) if (dr, dc) != (0, 0) and math.gcd(dr, dc) == 1]
    while heap:
        d, r, c = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr, dc in moves:
            rr, cc = r + dr, c + dc
            if not (0 <= rr < ny and 0 <= cc < nx) or not free[rr, cc]:
                continue
            if abs(dr) == 2 and not (free[r + dr // 2, c] and free[r + dr // 2, cc]):
                continue  # a knight move: the two cells it passes between must be free too
            if abs(dc) == 2 and not (free[r, c + dc // 2] and free[rr, c + dc // 2]):
                continue
            nd = d + CELL * math.hypot(dr, dc)
            if nd < dist[rr, cc]:
                dist[rr, cc] = nd
                heapq.heappush(heap, (nd, rr, cc))
    return gx, gy, dist


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("kind", [VisibilityHeuristic, DistanceHeuristic])
def test_heuristic_never_exceeds_a_real_path_and_knows_the_walls(seed, kind):
    problem = random_problem(seed)
    obstacles = ObstacleSet(problem.obstacles)
    gx, gy, real = grid_path_lengths(problem, obstacles)
    reachable = np.isfinite(real)
    assert reachable.sum() > 100
    bound = kind(problem, obstacles).lower_bounds(gx[reachable], gy[reachable])
    assert np.all(bound <= real[reachable] + 1e-9), "the heuristic overestimates a real path"
    straight = np.maximum(
        np.hypot(gx[reachable] - problem.goal_position[0], gy[reachable] - problem.goal_position[1])
        - problem.goal_radius,
        0.0,
    )
    assert np.all(bound >= straight - 1e-9)
    if kind is VisibilityHeuristic:  # exact around the obstacles: close to the real paths wherever they bend
        assert np.mean(real[reachable] - bound) < 0.15 * np.mean(real[reachable] - straight) + 0.3


@pytest.mark.parametrize("seed", range(6))
def test_visibility_queries_test_only_the_shadows_near_them_and_answer_the_same(seed):
    """Each query's blocked sight lines from the shadows near the queries' box, against all of them."""
    problem = random_problem(seed)
    heuristic = VisibilityHeuristic(problem, ObstacleSet(problem.obstacles))
    rng = np.random.default_rng(seed)
    everything = VisibilityHeuristic._shadow_matrix(heuristic.shadows)
    for size in (0.5, 3.0, 20.0):
        centre = rng.uniform((-2, -5), (12, 5))
        q = centre + rng.uniform(-size / 2, size / 2, (200, 2))
        q = np.vstack([q, heuristic.points[:5], heuristic.corners.reshape(-1, 2)[:8]])  # on shadow edges too
        near = heuristic._blocked_near(q)
        assert np.array_equal(near, VisibilityHeuristic._blocked(q, everything))
        every = np.ones(heuristic.shadows[2].shape[1:], bool)  # the gathering path, with all shadows
        assert np.array_equal(heuristic._blocked_by(q, every), near)
    small = rng.uniform((-2, -5), (12, 5)) + rng.uniform(-0.1, 0.1, (20, 2))
    ux, uy, _ = heuristic.shadows
    lo, hi = small.min(axis=0), small.max(axis=0)
    most = np.maximum(ux * lo[0], ux * hi[0]) + np.maximum(uy * lo[1], uy * hi[1])
    assert (most < heuristic.outside).any(axis=0).any(), "a small box leaves some shadows out"


def test_visibility_heuristic_goes_round_a_wall_exactly():
    """Straight to the wall's grown corner, then straight to the goal: the exact length of the taut string."""
    problem = parse_problem(ex.problem((0, 0), (6, 0), [ex.box("wall", 3, 0, 0.2, 4.0, height=2.0)], goal_radius=0.5))
    heuristic = VisibilityHeuristic(problem, ObstacleSet(problem.obstacles))
    grow = problem.radius / math.sqrt(2) - 1e-4
    corner = (3 - 0.1 - grow, 2 + grow), (3 + 0.1 + grow, 2 + grow)
    expected = math.hypot(*corner[0]) + (corner[1][0] - corner[0][0]) + math.hypot(6 - corner[1][0], corner[1][1]) - 0.5
    assert heuristic.lower_bounds([0.0], [0.0])[0] == pytest.approx(expected, abs=1e-6)


def test_visibility_heuristic_walled_off_goal_is_unreachable():
    walls = [
        ex.box("left", 4, 0, 0.3, 6, height=2.0),
        ex.box("right", 8, 0, 0.3, 6, height=2.0),
        ex.box("top", 6, 2.85, 4.3, 0.3, height=2.0),
        ex.box("bottom", 6, -2.85, 4.3, 0.3, height=2.0),
    ]
    problem = parse_problem(ex.problem((0, 0), (6, 0), walls, bounds=(-2, -5, 12, 5)))
    heuristic = VisibilityHeuristic(problem, ObstacleSet(problem.obstacles))
    assert math.isinf(heuristic.lower_bounds([0.0], [0.0])[0])
    assert heuristic.lower_bounds([6.0], [0.5])[0] == 0.0


def test_visibility_heuristic_leaves_out_walls_along_the_edge_of_the_bounds():
    """A room's walls just outside where the disk can be never block a way the search asks about."""
    inner = [ex.box("post", 3, 0.5, 0.6, 2.0, height=2.0), ex.box("crate", 6, -1, 1.0, 1.0, height=2.0, angle=30)]
    edge = [
        ex.box("north", 4, 3.1, 14, 0.3, height=2.0),
        ex.box("south", 4, -3.1, 14, 0.3, height=2.0),
        ex.box("west", -3.1, 0, 0.3, 6, height=2.0),
    ]
    bounds = (-3, -3, 11, 3)
    room = parse_problem(ex.problem((-1, 0), (9, 0), inner + edge, bounds=bounds))
    bare = parse_problem(ex.problem((-1, 0), (9, 0), inner, bounds=bounds))
    heuristic = VisibilityHeuristic(room, ObstacleSet(room.obstacles))
    assert len(heuristic.hx) == len(inner)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-2.7, 10.7, 400), rng.uniform(-2.7, 2.7, 400)
    expected = VisibilityHeuristic(bare, ObstacleSet(bare.obstacles)).lower_bounds(x, y)
    assert np.array_equal(heuristic.lower_bounds(x, y), expected)


def test_lattice_gives_each_code_one_slot_across_growth():
    rng = np.random.default_rng(0)
    lattice, seen = Lattice(bits=4), {}
    for _ in range(300):
        codes = np.unique(rng.integers(0, 20_000, size=rng.integers(1, 200)) * 7919)
        slots = lattice.slots(codes)
        for code, slot in zip(codes.tolist(), slots.tolist()):
            assert seen.setdefault(code, slot) == slot
    assert len(set(seen.values())) == len(seen) == lattice.used
    assert np.all(np.isinf(lattice.best_f[: lattice.used]))


@pytest.mark.parametrize("seed", range(5))
def test_heading_deficit_never_exceeds_the_excess_of_any_sequence_that_ends_facing_the_goal(seed):
    """Every sequence of up to four motions from a random heading, ending within the tolerance of a
    random goal heading (both from the way to the goal), makes at least the table's excess."""
    rng = np.random.default_rng(seed)
    motions = []
    for _ in range(int(rng.integers(2, 4))):
        path = float(rng.uniform(0.8, 2.5))
        chord = path * float(rng.uniform(0.9, 1.0))
        step = float(rng.uniform(10, 40))
        bend, spread = float(rng.uniform(-5, 5)), bool(rng.random() < 0.5)
        for turn in step * np.arange(-2, 3):
            direction = turn / 2 if spread else turn  # a spread turn's chord points half way
            motions.append((path, chord, direction + float(rng.uniform(-3, 3)), turn + bend))
    tolerance = float(rng.uniform(0, 40))
    deficit = HeadingDeficit(motions, tolerance)
    path, chord, direction, turn = (np.array(c) for c in zip(*motions))
    count = 150
    starts, goals = rng.uniform(-180, 180, count), rng.uniform(-180, 180, count)
    goals[:30] = starts[:30] + rng.uniform(-tolerance, tolerance, 30)  # some facing it already
    heading, excess = starts[:, None], np.zeros((count, 1))
    needed = deficit.excess(starts, goals)
    facing = np.abs((starts - goals + 180) % 360 - 180) <= tolerance  # no motion needed at all
    assert np.all(needed[facing] == 0.0)
    for _ in range(4):  # every sequence one motion longer: (start, sequence) flattened
        excess = (excess[:, :, None] + path - chord * np.cos(np.radians(heading[:, :, None] + direction))).reshape(
            count, -1
        )
        heading = (heading[:, :, None] + turn).reshape(count, -1)
        facing = np.abs((heading - goals[:, None] + 180) % 360 - 180) <= tolerance
        least = np.where(facing, excess, np.inf).min(axis=1)
        assert np.all(needed <= least + 1e-9)
    assert deficit.excess(np.array([0.0]), np.array([180.0]))[0] > 0, "turning round while moving costs way"


def test_heading_period_is_the_largest_angle_dividing_every_turn_and_360():
    assert heading_period([15.0, -30.0, 45.0, 0.0]) == 15.0
    assert heading_period([21.0, 28.0, -84.0]) == 1.0  # 7 does not divide 360: round the circle, every degree
    assert heading_period([12.5, 90.0]) == 2.5
    assert heading_period([15.0, 30.0 + 1e-7]) == 0.0  # a root that drifts a ten-millionth of a degree


@pytest.mark.parametrize("seed", range(5))
def test_lattice_directions_never_ask_for_more_path_than_any_sequence_that_reaches_the_goal(seed):
    """Every sequence of up to four motions from a random heading, whose end lies in a goal disk near
    it, has at least the bound's length of chords."""
    rng = np.random.default_rng(seed)
    period = float(rng.choice([10.0, 12.0, 15.0, 20.0, 30.0, 45.0]))
    chords, turns = [], []
    for _ in range(int(rng.integers(1, 4))):
        length, offset, spread = float(rng.uniform(0.5, 2.5)), float(rng.uniform(-4, 4)), rng.random() < 0.5
        for turn in period * np.arange(-int(rng.integers(1, 4)), int(rng.integers(1, 4)) + 1):
            direction = math.radians((turn / 2 if spread else turn) + offset)
            chords.append((length * math.cos(direction), length * math.sin(direction)))
            turns.append(turn)
    turns.append(float(rng.choice([0.0, 2 * period])))  # a standing turn, or none
    lattice = LatticeDirections.of(chords, turns, steps=4)
    assert lattice is not None
    chords, turns = np.array(chords), np.array(turns[: len(chords)])
    start = float(rng.uniform(-180, 180))
    heading, x, y, made = np.array([start]), np.zeros(1), np.zeros(1), np.zeros(1)
    for _ in range(4):  # every sequence one motion longer
        angle = np.radians(heading[:, None])
        cos, sin = np.cos(angle), np.sin(angle)
        x = (x[:, None] + cos * chords[:, 0] - sin * chords[:, 1]).ravel()
        y = (y[:, None] + sin * chords[:, 0] + cos * chords[:, 1]).ravel()
        made = (made[:, None] + np.hypot(chords[:, 0], chords[:, 1])).ravel()
        heading = (heading[:, None] + turns).ravel()
        radius = rng.uniform(0.01, 0.5, len(x))
        towards = rng.uniform(0, 2 * np.pi, len(x))
        gx, gy = x + radius * np.cos(towards) * 0.999, y + radius * np.sin(towards) * 0.999
        away = np.hypot(gx, gy)
        windows = np.degrees(np.arcsin(np.clip(radius / away, 0, 1)))
        bound = (away - radius) * lattice.factors(np.degrees(np.arctan2(gy, gx)) - start, windows)
        assert np.all(bound <= made + 1e-9)
    edges = lattice.factors(np.array([-1e-17, 0.0, lattice.period, -lattice.period]), np.zeros(4))
    assert np.all(edges >= 1.0)  # the modulo rounds a tiny negative angle up to the period itself


def test_lattice_directions_ask_for_the_zigzag_between_two_directions_and_nothing_of_drifting_clips():
    straight = [(1.0, 0.0), (math.cos(math.radians(30)), math.sin(math.radians(30)))]
    lattice = LatticeDirections.of(straight, [0.0, 30.0], steps=100)
    a, b = math.radians(10.0), math.radians(20.0)
    expected = (math.sin(a) + math.sin(b)) / math.sin(a + b)
    assert lattice.factors(np.array([10.0, 40.0, 0.0]), np.zeros(3)) == pytest.approx([expected, expected, 1.0])
    assert lattice.factors(np.array([10.0]), np.array([10.0]))[0] == pytest.approx(1.0)  # the disk spans it
    assert lattice.factors(np.array([-1e-17]), np.zeros(1))[0] == 1.0  # its modulo rounds up to the period
    assert LatticeDirections.of(straight, [0.0, 30.0 + 0.37], steps=100) is None  # drift reaches every direction
    assert LatticeDirections.of(straight, [0.0, 1.0], steps=100) is None  # directions 1 degree apart: negligible


def _random_graph(rng):
    """A random library as ArrivalBound takes it: (path length, chords, heading changes) per motion, step
    costs, and successors per row (the motions, then the start's)."""
    count = int(rng.integers(2, 5))
    moves, steps = [], []
    for m in range(count):
        standing = m == 0 and rng.random() < 0.5
        step = float(rng.uniform(5, 40))
        turns = step * np.arange(-int(rng.integers(0, 4)), int(rng.integers(1, 4)) + 1) + float(rng.uniform(-3, 3))
        length = 0.0 if standing else float(rng.uniform(0.5, 3.0))
        spread = rng.random() < 0.5
        direction = np.radians((turns / 2 if spread else turns) + rng.uniform(-2, 2, len(turns)))
        chord = length * rng.uniform(0.9, 1.0, len(turns))
        moves.append((length, np.column_stack((chord * np.cos(direction), chord * np.sin(direction))), turns))
        steps.append(float(rng.uniform(0.3, 2.0)))
    successors = []
    for _ in range(count + 1):
        children = [b for b in range(count) if rng.random() < 0.6] or [int(rng.integers(count))]
        successors.append([(b, float(rng.choice([0.0, rng.uniform(0, 0.4)]))) for b in children])
    return moves, steps, successors


def _one_motion_on(moves, steps, successors, row, heading, x, y):
    """(motion, heading, x, y after it, its cost) of every motion and turn that may follow a state."""
    a = math.radians(heading)
    for b, transition in successors[row]:
        _, chords, turns = moves[b]
        for (cx, cy), turn in zip(chords, turns):
            nx, ny = x + math.cos(a) * cx - math.sin(a) * cy, y + math.sin(a) * cx + math.cos(a) * cy
            yield b, heading + turn, nx, ny, transition + steps[b]


@pytest.mark.parametrize("seed", range(16))
def test_arrival_bound_never_exceeds_what_any_sequence_that_arrives_costs(seed):
    """Every sequence of up to four motions from a random row and heading costs at least the bound for
    a goal disk and goal heading where it ends (its last motion one the goal allows)."""
    rng = np.random.default_rng(seed)
    moves, steps, successors = _random_graph(rng)
    count = len(moves)
    start_row, start_heading = int(rng.integers(count + 1)), float(rng.uniform(-180, 180))
    goal_motions = None
    if rng.random() < 0.5:  # some of them, one at least a step from the start
        goal_motions = {int(b) for b in rng.choice(count, int(rng.integers(1, count + 1)))}
        goal_motions.add(successors[start_row][0][0])
    tolerance = None if rng.random() < 0.4 else float(rng.uniform(0, 40))
    bound = ArrivalBound(moves, steps, successors, goal_motions, tolerance)
    # (row, heading, x, y, cost) of every sequence so far
    frontier = [(start_row, start_heading, 0.0, 0.0, 0.0)]
    checked = 0
    for _ in range(4):
        grown = []
        for row, heading, x, y, cost in frontier:
            for b, turned, nx, ny, step in _one_motion_on(moves, steps, successors, row, heading, x, y):
                grown.append((b, turned, nx, ny, cost + step))
        frontier = [grown[i] for i in rng.permutation(len(grown))[:3000]]
        for row, heading, x, y, cost in frontier:
            if goal_motions is not None and row not in goal_motions:
                continue
            # a small disk round the end, and a large one that holds it from anywhere round the start
            radius = float(rng.choice([0.001, 0.01, 0.05])) * float(rng.uniform(1, 2))
            angle = float(rng.uniform(0, 2 * math.pi))
            near = (x + 0.99 * radius * math.cos(angle), y + 0.99 * radius * math.sin(angle), radius)
            reach, angle = math.hypot(x, y) * float(rng.uniform(0.5, 1.5)), float(rng.uniform(0, 2 * math.pi))
            far_x, far_y = reach * math.cos(angle), reach * math.sin(angle)
            for gx, gy, radius in (near, (far_x, far_y, math.hypot(far_x - x, far_y - y) * 1.001 + 1e-6)):
                toward = math.degrees(math.atan2(gy, gx))
                straight = math.hypot(gx, gy) - radius
                turn = float(rng.uniform(-tolerance, tolerance)) if tolerance is not None else 0.0
                extra = bound.extra(
                    np.array([start_row]),
                    np.array([start_heading - toward]),
                    np.array([heading + turn - toward]),
                    np.array([straight]),
                )[0]
                assert bound.rate * straight + extra <= cost + 1e-9
                checked += 1
    assert checked > 0


def test_arrival_bound_charges_turning_round_to_make_way():
    """A walk that turns 30 degrees a step, facing away from a far goal, must turn round first: six
    walks of little or negative way, on top of the rate."""
    walk = (
        1.0,
        np.array([[math.cos(math.radians(t)), math.sin(math.radians(t))] for t in (-30, 0, 30)]),
        [-30.0, 0.0, 30.0],
    )
    bound = ArrivalBound([walk], [1.0], [[(0, 0.0)], [(0, 0.0)]], None, None)
    assert bound.rate == pytest.approx(1.0)
    facing, away = bound.extra(np.array([0, 0]), np.array([0.0, 180.0]), np.array([0.0, 180.0]), np.array([50.0, 50.0]))
    assert facing == pytest.approx(0.0, abs=1e-6)
    assert away > 2.0


def test_arrival_bound_allows_for_a_cheap_way_into_a_dear_cycle():
    """A walk that cannot turn, entered from the start for nothing but from itself at 1.0: the graph's
    rate is (0.1 + 1.0) per metre, so one walk from the start costs less than the rate says. Heading 20
    degrees off the way to a goal disk that holds its end, no step lies within 15 degrees of the way;
    the bound must still stay below the walk's 0.1."""
    walk = (1.0, np.array([[1.0, 0.0]]), [0.0])
    bound = ArrivalBound([walk], [0.1], [[(0, 1.0)], [(0, 0.0)]], None, None)
    assert bound.rate == pytest.approx(1.1, rel=1e-6)
    for walks in (1, 2, 3):
        cost = 0.1 * walks + 1.0 * (walks - 1)
        length = float(walks)  # the walks end at (length, 0); the disk round g holds that end
        gx, gy = (
            length * math.cos(math.radians(20)) ** 2,
            -length * math.cos(math.radians(20)) * math.sin(math.radians(20)),
        )
        radius = math.hypot(length - gx, gy) + 1e-6
        straight = math.hypot(gx, gy) - radius
        toward = math.degrees(math.atan2(gy, gx))
        extra = bound.extra(np.array([1]), np.array([-toward]), np.array([-toward]), np.array([straight]))[0]
        assert bound.rate * straight + extra <= cost + 1e-9


def _drifting_walk(drift, step=30.0):
    """A walk 1.5 m long whose root turns ``drift`` degrees over the clip, turned at its start by
    -2 .. 2 steps: (path length, chords, heading changes) as ArrivalBound takes them."""
    turns = step * np.arange(-2, 3)
    half = math.radians(drift) / 2
    chord = 1.5 * math.sin(half) / half if drift else 1.5  # an arc's chord
    direction = np.radians(turns + drift / 2)
    chords = np.column_stack((chord * np.cos(direction), chord * np.sin(direction)))
    return 1.5, chords, turns + drift


def _periodic_ratios(moves, steps, successors, longest=5):
    """Cost per metre of displacement of every sequence of up to ``longest`` (motion, turn) pairs whose
    heading changes add up to a whole turn, so that repeating it goes on straight: what a plan that
    repeats it for ever pays per metre it makes at best."""
    pairs = [(b, k) for b, (_, chords, _) in enumerate(moves) for k in range(len(chords))]
    cost_of = {(a, b): c for a, children in enumerate(successors[: len(moves)]) for b, c in children}
    ratios = []

    def grow(sequence):
        if sequence:
            heading, x, y, cost = 0.0, 0.0, 0.0, 0.0
            for (a, _), (b, k) in zip(sequence[-1:] + sequence[:-1], sequence):
                if (a, b) not in cost_of:
                    break
                cx, cy = moves[b][1][k]
                r = math.radians(heading)
                x, y = x + math.cos(r) * cx - math.sin(r) * cy, y + math.sin(r) * cx + math.cos(r) * cy
                heading += moves[b][2][k]
                cost += cost_of[(a, b)] + steps[b]
            else:
                turned = (heading + 180.0) % 360.0 - 180.0
                if abs(turned) < 1e-6 and math.hypot(x, y) > 1e-9:
                    ratios.append(cost / math.hypot(x, y))
        if len(sequence) < longest:
            for pair in pairs:
                grow(sequence + [pair])

    grow([])
    return ratios


@pytest.mark.parametrize("drift", [-10.0, 0.0, 10.0])
def test_arrival_rate_counts_the_way_chords_make_not_their_length(drift):
    """Where a walk's root drifts, or its turns keep its chords off the way, no straight run makes a
    metre of way per metre of path: the arrival bound's rate is the least cost per metre of way of any
    cycle (more than per metre of path), and still no more than a repeated sequence of motions pays."""
    walk = _drifting_walk(drift)
    stand = (0.0, np.zeros((3, 2)), [-90.0, 0.0, 90.0])
    moves, steps = [walk, stand], [1.0, 0.4]
    successors = [[(0, 0.05), (1, 0.1)], [(0, 0.2), (1, 0.0)], [(0, 0.0), (1, 0.0)]]
    bound = ArrivalBound(moves, steps, successors, None, None)
    ratios = _periodic_ratios(moves, steps, successors)
    assert ratios
    assert bound.rate <= min(ratios) + 1e-9
    assert bound.path_rate == pytest.approx(1.05 / 1.5, rel=1e-6)
    if drift:
        assert bound.rate > bound.path_rate * 1.003


@pytest.mark.parametrize("seed", range(8))
def test_arrival_bound_holds_along_long_straight_runs(seed):
    """The rate holds over many motions: a run of 40 motions from a random library, each chosen to make
    much way toward a far point for its cost, ending in a goal disk round its end, costs at least the
    bound (the rate taken 2% too high, its tables as they are, fails 2 of these 8 seeds)."""
    rng = np.random.default_rng(1000 + seed)
    moves, steps, successors = _random_graph(rng)
    bound = ArrivalBound(moves, steps, successors, None, None)
    count = len(moves)
    for _ in range(20):
        aim = math.radians(float(rng.uniform(-180, 180)))
        start_heading = float(rng.uniform(-180, 180))
        row, heading, x, y, cost = count, start_heading, 0.0, 0.0, 0.0
        for _ in range(40):
            best = None
            for b, turned, nx, ny, step in _one_motion_on(moves, steps, successors, row, heading, x, y):
                way = (nx - x) * math.cos(aim) + (ny - y) * math.sin(aim)
                score = way - step * float(rng.uniform(0.0, 0.3)) + float(rng.normal(0.0, 0.05))
                if best is None or score > best[0]:
                    best = (score, b, turned, nx, ny, cost + step)
            _, row, heading, x, y, cost = best
        toward = math.degrees(math.atan2(y, x))
        straight = math.hypot(x, y) - 0.01  # a goal disk of 1 cm round the end
        heading = np.array([start_heading - toward])
        extra = bound.extra(np.array([count]), heading, heading, np.array([straight]))[0]
        assert bound.rate * straight + extra <= cost + 1e-9


def test_arrival_rate_charges_a_zigzag_its_turns_force():
    """A walk that only turns 40 degrees either way (straight roots) zigzags 20 degrees off the way: its
    rate per metre of way is above its rate per metre of path, and the bound stays below what the
    zigzag costs over 10 to 160 motions."""
    chords = np.array([[1.5 * math.cos(math.radians(t)), 1.5 * math.sin(math.radians(t))] for t in (-40, 40)])
    walk = (1.5, chords, [-40.0, 40.0])
    bound = ArrivalBound([walk], [1.0], [[(0, 0.1)], [(0, 0.0)]], None, None)
    assert bound.rate > bound.path_rate * 1.03
    for steps in (10, 40, 160):
        # from a heading 60 degrees off the way: -40 first, then +40, -40, ... each chord 20 degrees off
        heading, x, y, cost = 60.0, 0.0, 0.0, 0.0
        for i in range(steps):
            heading += -40.0 if i % 2 == 0 else 40.0
            x, y = x + 1.5 * math.cos(math.radians(heading)), y + 1.5 * math.sin(math.radians(heading))
            cost += 1.0 + (0.1 if i else 0.0)
        toward = math.degrees(math.atan2(y, x))
        radius = 1.6  # holds every end of a zigzag step round the goal
        straight = math.hypot(x, y) - radius
        extra = bound.extra(np.array([1]), np.array([60.0 - toward]), np.array([0.0]), np.array([straight]))[0]
        assert bound.rate * straight + extra <= cost + 1e-9
