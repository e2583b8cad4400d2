"""Against an exhaustive uniform-cost search over exact states (no lattice merging) on small problems."""

import heapq
import math
import random

import numpy as np
import pytest
from estimates import assert_estimates_within_what_is_left, found_by_the_search

from motion_planner import examples as ex
from motion_planner import fuzz, trajectory
from motion_planner import planner as planner_module
from motion_planner.geometry import ObstacleSet
from motion_planner.planner import Planner
from motion_planner.problem import parse_problem
from motion_planner.validate import _collisions, check_plan

MAX_DEPTH = 4


def small_motions():
    root = lambda duration, distance: {  # noqa: E731
        "times": [0.0, duration / 2, duration],
        "forward": [0.0, distance / 2, distance],
        "left": [0.0, 0.0, 0.0],
        "turn": [0.0, 0.0, 0.0],
    }
    return [
        {"name": "idle", "duration": 1.0, "cost": 0.5, "root": root(1.0, 0.0), "turns": [-90.0, 90.0, 90.0]},
        {
            "name": "walk",
            "duration": 1.0,
            "cost": 1.0,
            "root": root(1.0, 1.3),
            "speeds": [1.0, 1.5],
            "turns": [-30.0, 30.0, 15.0],
            "turn_mode": "spread",
        },
        {
            "name": "jog",
            "duration": 0.8,
            "cost": 1.3,
            "root": root(0.8, 2.0),
            "turns": [-15.0, 15.0, 15.0],
            "turn_mode": "spread",
        },
    ]


def small_transitions():
    return [
        {"from": a, "to": b, "cost": c}
        for a, b, c in [
            ("idle", "walk", 0.1),
            ("idle", "idle", 0.0),
            ("walk", "walk", 0.0),
            ("walk", "jog", 0.2),
            ("jog", "jog", 0.0),
            ("jog", "walk", 0.1),
            ("walk", "idle", 0.1),
        ]
    ]


def exhaustive_optimum(problem, max_depth=MAX_DEPTH):
    """The cheapest plan of at most max_depth motions, by uniform-cost search over exact states."""
    obstacles = ObstacleSet(problem.obstacles)
    motions = {m.name: m for m in problem.motions}
    successors = {}
    for (a, b), cost in problem.transitions.items():
        successors.setdefault(a, []).append((b, cost))
    gx, gy = problem.goal_position
    heap = [
        (
            0.0,
            0,
            0,
            problem.start_position[0],
            problem.start_position[1],
            problem.start_heading,
            0.0,
            problem.start_motion,
        )
    ]
    counter = 1
    while heap:
        g, depth, _, x, y, h, t, current = heapq.heappop(heap)
        if (
            math.hypot(x - gx, y - gy) <= problem.goal_radius
            and (problem.goal_motions is None or current in problem.goal_motions)
            and (
                problem.goal_heading is None
                or abs((h - problem.goal_heading + 180.0) % 360.0 - 180.0) <= problem.goal_heading_tolerance + 1e-9
            )
        ):
            return g
        if depth == max_depth:
            continue
        for name, transition_cost in successors.get(current, []):
            motion = motions[name]
            for turn in motion.turns:
                heading = trajectory.segment_heading(h, motion, turn)
                for speed in motion.speeds:
                    duration = motion.duration / speed
                    real = np.linspace(0.0, duration, max(2, int(math.ceil(duration * 60)) + 1))
                    wx, wy, wh = trajectory.world_path(motion, turn, (x, y), heading, real * speed)
                    if _collisions(problem, obstacles, motion, wx, wy, t + real, real * speed, ""):
                        continue
                    step = transition_cost + motion.cost + problem.settings.time_weight * duration
                    heapq.heappush(
                        heap,
                        (g + step, depth + 1, counter, float(wx[-1]), float(wy[-1]), float(wh[-1]), t + duration, name),
                    )
                    counter += 1
    return math.inf


def small_problem(start_heading, goal, obstacles, weight=1.0, goal_motions=None, goal_heading=None):
    return ex.problem(
        (0.0, 0.0),
        goal,
        obstacles,
        heading=start_heading,
        motion="idle",
        goal_radius=0.6,
        motions=small_motions(),
        transitions=small_transitions(),
        goal_motions=goal_motions,
        goal_heading=goal_heading,
        settings={"weight": weight, "time_limit": 20.0},
    )


HAND_MADE = [
    (0.0, (4.5, 0.0), []),
    (0.0, (4.0, 1.5), [ex.box("crate", 2.0, 0.3, 0.6, 0.6)]),
    (90.0, (3.0, 2.5), [ex.box("wall", 1.5, 1.5, 0.3, 1.5)]),
    (0.0, (-2.0, 2.6), []),
    (45.0, (3.5, 3.5), [ex.box("post", 1.4, 1.4, 0.4, 0.4)]),
]


def random_problems(count=10, seed=3):
    rng = random.Random(seed)
    problems = []
    while len(problems) < count:
        distance, bearing = rng.uniform(2.5, 5.5), rng.uniform(-math.pi, math.pi)
        goal = (distance * math.cos(bearing), distance * math.sin(bearing))
        boxes = []
        for i in range(rng.randint(0, 3)):
            bx, by = rng.uniform(-4, 4), rng.uniform(-4, 4)
            if math.hypot(bx, by) < 1.2 or math.hypot(bx - goal[0], by - goal[1]) < 1.4:
                continue
            boxes.append(
                ex.box(f"box{i}", bx, by, rng.uniform(0.3, 1.2), rng.uniform(0.3, 1.2), angle=rng.uniform(0, 90))
            )
        problems.append((rng.choice([0.0, 30.0, 90.0, -120.0]), goal, boxes))
    return problems


@pytest.mark.parametrize(
    "case", HAND_MADE + random_problems(), ids=lambda c: f"h{c[0]:g}-goal{c[1][0]:.1f},{c[1][1]:.1f}"
)
def test_weight_1_is_within_2_percent_of_exhaustive_and_heuristic_is_admissible(case):
    problem = parse_problem(small_problem(*case))
    optimum = exhaustive_optimum(problem)
    planner = Planner(problem)
    assert planner.h_start <= optimum + 1e-9, "the heuristic overestimates at the start"
    result = planner.run()
    if not math.isfinite(optimum):
        assert result["status"] != "found" or len(result["segments"]) > MAX_DEPTH
        return
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []
    assert result["cost"] <= optimum * 1.02 + 1e-9


@pytest.mark.parametrize("goal_heading", [180.0, 90.0, -60.0])
@pytest.mark.parametrize("case", [HAND_MADE[0], HAND_MADE[1], (0.0, (1.5, 0.5), [])], ids=["open", "crate", "near"])
def test_goal_heading_is_within_2_percent_of_exhaustive_and_its_turning_bound_admissible(case, goal_heading):
    """Arriving facing a given way: the heuristic counts the turning still needed, never more than it costs."""
    problem = parse_problem(small_problem(*case, goal_heading=goal_heading))
    optimum = exhaustive_optimum(problem)
    planner = Planner(problem)
    assert planner.h_start <= optimum + 1e-9
    result = planner.run()
    assert result["status"] == "found" and check_plan(problem, result) == []
    assert result["cost"] <= optimum * 1.02 + 1e-9


@pytest.mark.parametrize("goal_heading", [180.0, -60.0])
@pytest.mark.parametrize(
    "case", [HAND_MADE[0], HAND_MADE[2]] + random_problems(2, seed=11), ids=["open", "wall", "r1", "r2"]
)
def test_turning_on_the_way_bound_is_admissible_and_keeps_the_plans(case, goal_heading, monkeypatch):
    """The bound that charges a goal heading's turning while moving, from the first expansion on: at the
    start and along the plan never above what is left (the exhaustive search's optimum at the start),
    and the plan as cheap as without it."""
    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 0)
    _assert_admissible_from_the_start(parse_problem(small_problem(*case, goal_heading=goal_heading)), "heading_deficit")


def _assert_admissible_from_the_start(problem, bound_name, **options):
    """With the bound set up before the first expansion (with these options): at the start never above
    the exhaustive optimum, along the plan never above what is left, the plan within 2% of the optimum."""
    optimum = exhaustive_optimum(problem)
    planner = Planner(problem)
    getattr(planner, f"_set_up_{bound_name}")(**options)
    (x, y), heading = problem.start_position, problem.start_heading
    distance, _ = planner.estimate_start()
    bound = planner._cost_to_go(planner.start_row, np.array([distance]), np.array([heading]), [x], [y])[0]
    assert bound <= optimum + 1e-9
    result = planner.run()
    assert result["status"] == "found" and check_plan(problem, result) == []
    assert result["cost"] <= optimum * 1.02 + 1e-9
    assert_estimates_within_what_is_left(planner, result)


def test_turning_on_the_way_lets_a_standing_turn_that_shuffles_cover_its_own_steps():
    """An idle that shuffles 15 cm as it turns (standing, by the lattice) may be all that is left: facing
    away 10 cm short of the goal disk, one idle turned round ends in it, facing the goal heading."""
    data = small_problem(180.0, (0.5, 0.0), [], goal_heading=0.0)
    data["goal"].update(radius=0.4, heading_tolerance=5.0)
    idle = data["motions"][0]
    idle["root"]["forward"] = [0.0, 0.075, 0.15]
    idle["turns"] = [-180.0, 180.0, 90.0]
    problem = parse_problem(data)
    planner = Planner(problem)
    planner._set_up_heading_deficit()
    row = planner.names.index("idle")
    bound = planner._cost_to_go(np.array([row]), np.array([0.1]), np.array([180.0]), [0.0], [0.0])[0]
    result = planner.run()
    assert result["status"] == "found" and [s["motion"] for s in result["segments"]] == ["idle"]
    assert bound <= result["cost"] + 1e-9


def test_turning_on_the_way_charges_for_arriving_facing_back(monkeypatch):
    """10 m of open field with the demo library, arriving facing back: turning round as it walks, or
    standing to turn, costs more than covering the distance; the plan is the same, found sooner."""
    data = ex.problem((0, 0), (10, 0), goal_heading=180.0)
    planner = Planner(parse_problem(data))
    planner._set_up_heading_deficit()
    rows, distances = np.array([planner.start_row] * 2), np.array([9.5, 9.5])
    plain = planner.coverage.cost(rows, distances)
    charged = planner._cost_to_go(rows, distances, np.array([0.0, 180.0]), np.zeros(2), np.zeros(2))
    assert charged[0] > plain[0] + 0.1, "facing the goal, it must still turn round on the way or stand"
    assert charged[1] >= plain[1]
    with_bound = Planner(parse_problem(data)).run()
    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 10**9)
    without = Planner(parse_problem(data)).run()
    assert with_bound["cost"] == pytest.approx(without["cost"])
    assert with_bound["stats"]["expansions"] < 0.7 * without["stats"]["expansions"]


def test_goal_heading_bound_counts_the_turn_still_needed():
    """In the goal disk, facing the wrong way: two idle turns of 90 degrees (0.5 each) are still to come."""
    planner = Planner(parse_problem(small_problem(0.0, (4.5, 0.0), [], goal_heading=180.0)))
    idle = planner.names.index("idle")
    away, nearly, facing = planner._cost_to_go(np.array([idle] * 3), np.zeros(3), np.array([0.0, 100.0, 160.0]))
    assert away == pytest.approx(1.0) and nearly == pytest.approx(0.5) and facing == 0.0


@pytest.mark.parametrize("weight", [1.5, 3.0])
@pytest.mark.parametrize("case", HAND_MADE[1:3], ids=["crate", "wall"])
def test_weighted_search_keeps_its_bound(case, weight):
    problem = parse_problem(small_problem(*case, weight=weight))
    optimum = exhaustive_optimum(problem)
    result = Planner(problem).run()
    assert result["status"] == "found" and check_plan(problem, result) == []
    assert result["cost"] <= weight * optimum * 1.02 + 1e-9


def test_arrive_at_rest_matches_exhaustive():
    problem = parse_problem(small_problem(0.0, (3.0, 0.5), [], goal_motions=["idle"]))
    optimum = exhaustive_optimum(problem)
    result = Planner(problem).run()
    assert result["segments"][-1]["motion"] == "idle"
    assert result["cost"] <= optimum * 1.02 + 1e-9


@pytest.mark.parametrize("seed", [5])
def test_turning_on_the_way_never_overestimates_along_random_plans(seed, monkeypatch):
    """Random problems given a goal heading (random libraries, with and without an idle that turns in
    place; obstacles low, tall and moving), the bound on from the first expansion: along every found
    plan, each state's estimate is at most what the plan still costs from it."""
    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 0)

    def given_a_goal_heading(index):
        data = fuzz.random_problem(seed, index, max_expansions=3000)
        data["goal"]["heading"] = float(np.random.default_rng([seed, index]).uniform(-180, 180))
        data["goal"]["heading_tolerance"] = 20.0
        return data

    checked = 0
    for index, planner, result in found_by_the_search(given_a_goal_heading(i) for i in range(40)):
        assert planner.deficit is not None
        assert_estimates_within_what_is_left(planner, result, (seed, index))
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize(
    "goal", [{}, {"goal_motions": ["idle"]}, {"goal_heading": 150.0}], ids=["free", "rest", "back"]
)
@pytest.mark.parametrize(
    "case", [HAND_MADE[0], HAND_MADE[2]] + random_problems(2, seed=13), ids=["open", "wall", "r1", "r2"]
)
@pytest.mark.parametrize("start_motion", ["idle", None], ids=["idle", "no-motion"])
def test_arrival_bound_is_admissible_and_keeps_the_plans(case, goal, start_motion, monkeypatch):
    """The bound on facing the way and arriving (ArrivalBound), from the first expansion on: at the start
    (in a motion, or in none: the graph's start row) never above the exhaustive search's optimum, along
    the plan never above what is left, and the plan as cheap as the optimum allows; charged per metre of
    way, as a long search's is."""
    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 0)
    monkeypatch.setattr(planner_module, "WAY_RATE_AFTER", 0)
    data = small_problem(*case, **goal)
    data["character"]["motion"] = start_motion
    _assert_admissible_from_the_start(parse_problem(data), "arrival", way_rate=True)


@pytest.mark.parametrize("seed", [6])
def test_arrival_bound_never_overestimates_along_random_plans(seed, monkeypatch):
    """Random problems as the fuzzer makes them (random libraries and graphs, goal headings and goal
    motions as it draws them; obstacles low, tall and moving), the arrival bound on from the first
    expansion (charged per metre of way, as a long search's is): along every found plan, each state's
    estimate is at most what the plan still costs."""
    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 0)
    monkeypatch.setattr(planner_module, "WAY_RATE_AFTER", 0)
    checked = 0
    problems = (fuzz.random_problem(seed, i, max_expansions=3000) for i in range(40))
    for index, planner, result in found_by_the_search(problems):
        assert planner.arrival is not None or planner.expansions == 0
        assert_estimates_within_what_is_left(planner, result, (seed, index))
        checked += 1
    assert checked >= 8


@pytest.mark.parametrize("failing", ["any rate", "the way rate"])
def test_an_arrival_bound_that_does_not_settle_is_planned_without(failing, monkeypatch):
    """Where the arrival bound does not settle the search plans without it; where only the one at the
    way's rate does not, a long search keeps the one at the path's."""
    made = planner_module.ArrivalBound

    def unsettled(*args, way_rate=True):
        if way_rate or failing == "any rate":
            raise ArithmeticError("the arrival bound did not settle")
        return made(*args, way_rate=way_rate)

    monkeypatch.setattr(planner_module, "TURNING_BOUND_AFTER", 0)
    monkeypatch.setattr(planner_module, "WAY_RATE_AFTER", 50)
    monkeypatch.setattr(planner_module, "ArrivalBound", unsettled)
    problem = parse_problem(small_problem(*HAND_MADE[1]))
    planner = Planner(problem)
    result = planner.run()
    assert result["status"] == "found" and check_plan(problem, result) == []
    assert planner.expansions > 50
    if failing == "any rate":
        assert planner.arrival is None
    else:
        assert planner.arrival.rate == pytest.approx(planner.arrival.path_rate)
