"""Every found plan passes the checker: on random problems, and on the cases that once failed it."""

import json
import math

import numpy as np
import pytest
from estimates import assert_estimates_within_what_is_left
from paths import REPO_ROOT

from motion_planner import fuzz, trajectory
from motion_planner.examples import box, problem, report_motions, report_transitions
from motion_planner.geometry import ObstacleSet
from motion_planner.planner import plan
from motion_planner.problem import parse_problem
from motion_planner.validate import check_plan


@pytest.mark.parametrize("seed", [11, 12])
def test_random_problems_plans_all_pass_the_checker(seed):
    statuses, bad = fuzz.run(seed, 120, max_expansions=3000)
    assert statuses["found"] >= 60  # the generator makes mostly solvable problems: the property is tested
    assert bad == []


def test_random_problems_are_the_same_for_a_seed_and_differ_between_seeds():
    assert json.dumps(fuzz.random_problem(3, 7)) == json.dumps(fuzz.random_problem(3, 7))
    assert json.dumps(fuzz.random_problem(3, 7)) != json.dumps(fuzz.random_problem(4, 7))


def test_a_jump_takes_off_clear_of_the_hurdle_between_two_samples():
    """Take-off between two root samples: the planner once tested the sample before (clear) and the one
    after (airborne) and missed the instant of take-off itself, 1 cm inside the hurdle."""
    data = problem(
        (0, 0),
        (24, 0),
        [box(f"h{i}", x, 0, 0.3, 6, height=0.5) for i, x in enumerate([6, 12, 18])],
        motions=report_motions(),
        transitions=report_transitions(),
        bounds=(-3, -3, 28, 3),
        goal_radius=0.6,
    )
    parsed = parse_problem(data)
    result = plan(parsed)
    assert result["status"] == "found"
    assert any(s["motion"] == "jump" for s in result["segments"])
    assert check_plan(parsed, result) == []
    jump = parsed.motions[3]
    tau = trajectory.sample_times(jump, 0.08)
    assert 0.25 in tau and 0.75 in tau  # the window's ends are samples, whatever the spacing


def test_bends_of_the_root_path_between_samples_become_samples():
    """A clip whose root zigzags between the planner's samples: its corners are sampled."""
    data = problem((0, 0), (3, 0))["motions"][1]
    data["root"] = {
        "times": [0.0, 0.25, 0.5, 0.75, 1.0],
        "forward": [0.0, 0.3, 0.6, 0.9, 1.2],
        "left": [0.0, 0.1, 0.0, -0.1, 0.0],
        "turn": [0.0] * 5,
    }
    motion = parse_problem(
        problem((0, 0), (3, 0), motions=[data], transitions=[{"from": "walk", "to": "walk"}], motion="walk")
    ).motions[0]
    coarse = trajectory.sample_times(motion, 1.0)
    assert not np.isin([0.25, 0.75], coarse).all()
    assert np.isin([0.25, 0.5, 0.75], trajectory.sample_times(motion, 1.0, bend_tolerance=1e-4)).all()


def _cart(times, ys, cycle=True):
    return box(
        "cart",
        0.0,
        ys[0],
        1.5,
        0.8,
        track={"times": times, "centers": [[0.0, y] for y in ys], "angles": [0.0] * len(times), "cycle": cycle},
    )


@pytest.mark.parametrize("cycle", [True, False])
def test_track_bend_bounds_how_far_a_reversing_cart_strays_from_its_chords(cycle):
    times, ys = [0.0, 1.0, 1.5, 3.0], [0.0, 2.0, -1.0, 0.0]
    obstacles = ObstacleSet(parse_problem(problem((5, 5), (9, 9), [_cart(times, ys, cycle)])).obstacles)
    dt = 0.1
    starts = np.linspace(-1.0, 7.0, 4001)
    a, b = starts, starts + dt
    worst_needed = np.zeros(len(starts))
    for u in np.linspace(0.0, 1.0, 21):
        t = a + u * dt
        y = obstacles.poses_at(0, t)[1]
        ya, yb = obstacles.poses_at(0, a)[1], obstacles.poses_at(0, b)[1]
        worst_needed = np.maximum(worst_needed, np.abs(y - (ya + u * (yb - ya))))
    bound = np.minimum(obstacles.track_bend(0, dt, a), obstacles.track_bend(0, dt, b))
    assert (worst_needed <= bound + 1e-12).all()
    assert worst_needed.max() > 0.05  # the reversals do stray: the bound is tested where it matters
    assert obstacles.track_bend(0, dt) >= bound.max() - 1e-12
    assert obstacles.track_bend(0, dt, np.array([0.5, 2.25])).max() < 1e-12  # far from kinks, no margin


def test_a_cart_reversing_beside_the_path_is_cleared_by_the_plan():
    """A cart that turns back between two of the planner's samples: the plan once cut its corner by 1.5 cm."""
    data = fuzz.random_problem(2, 26)
    parsed = parse_problem(data)
    result = plan(parsed)
    assert result["status"] == "found"
    assert check_plan(parsed, result) == []
    assert math.isfinite(result["cost"])


def _hurdle_problem(seed, index):
    """A fuzz problem with a row of hurdles across bounds the character cannot walk round, low enough
    for its jump (None where its library has no jump)."""
    data = fuzz.random_problem(seed, index, max_expansions=10000)
    rng = np.random.default_rng([seed, index, 1])
    gx, gy = data["goal"]["position"]
    data["goal"]["position"] = [gx, 0.0]
    data["goal"]["heading"] = None
    data["bounds"] = [-2.0, -3.0, gx + 2.0, 3.0]
    jumps = [m for m in parse_problem(data).motions if m.airborne is not None]
    if not jumps or jumps[0].clearance <= 0.1:
        return None
    # thin enough for the airborne stretch to carry the disk over it
    width = trajectory.path_length(jumps[0], *jumps[0].airborne) - 2 * data["character"]["radius"] - 0.15
    if width < 0.05:
        return None
    xs = np.sort(rng.uniform(2.0, gx - 2.0, int(rng.integers(1, 4))))
    data["obstacles"] = [
        {
            "name": f"h{i}",
            "center": [float(x), 0.0],
            "size": [float(rng.uniform(0.05, width)), 7.0],
            "angle": 0.0,
            "height": float(rng.uniform(0.05, jumps[0].clearance - 0.05)),
        }
        for i, x in enumerate(xs)
    ]
    data["settings"]["weight"] = 1.0
    return data


def test_no_state_on_a_found_plan_is_estimated_dearer_than_the_rest_of_the_plan():
    """The heuristic (distance, turning and the jumps a row of hurdles forces) never overestimates: along
    every found plan, each state's estimate is at most what the plan still costs from it."""
    from motion_planner.planner import Planner

    checked = 0
    for index in range(150):
        data = _hurdle_problem(31, index)
        if data is None:
            continue
        parsed = parse_problem(data)
        planner = Planner(parsed)
        result = planner.run()
        if result["status"] != "found" or not result["segments"]:
            continue
        checked += 1
        assert_estimates_within_what_is_left(planner, result)
    assert checked >= 10


def test_carts_whose_cycle_jumps_back_to_its_start_are_avoided():
    """Cyclic tracks that do not close: each cart starts on the way, slides 3-6 m off it, and is back on
    it at once, every period (a Cycles modifier on keys that do not meet makes such a track). Between
    two samples across the jump the cart is anywhere; plans must keep clear of it all the same (the
    planner used to hand out 13 plans of these 60 that the checker refuses)."""
    base = json.loads((REPO_ROOT / "motion_planner" / "benchmarks" / "05_carts.json").read_text())
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(20):
        data = json.loads(json.dumps(base))
        for obstacle in data["obstacles"]:
            if "track" in obstacle:
                cx = obstacle["center"][0]
                period = rng.uniform(1.5, 6.0)
                rng.uniform(0, period)  # (the draw that made the cases the planner once got wrong)
                start = [cx + rng.uniform(-1, 1), 0.0]
                obstacle["track"] = {
                    "times": [0.0, period],
                    "centers": [start, [cx, 6.0]],
                    "angles": [0.0, 0.0],
                    "cycle": True,
                }
                obstacle["center"] = [cx, 3.0]
        p = parse_problem(data)
        result = plan(p)
        if result["status"] == "found":
            found += 1
            assert check_plan(p, result) == []
    assert found >= 16
