"""Routes (issue #15): waypoints passed in order and a corridor the root never leaves, in the search, the
heuristic, the checker and the SVG, with bad input named by its JSON path."""

import copy
import json
import math

import numpy as np
import pytest
from estimates import assert_estimates_within_what_is_left, found_by_the_search

from motion_planner import examples as ex
from motion_planner import fuzz
from motion_planner.families import serpentine, winding_route
from motion_planner.geometry import rect_distance
from motion_planner.planner import Planner, plan
from motion_planner.problem import ProblemError, parse_problem
from motion_planner.route import polyline_distance, polyline_length
from motion_planner.svg import render_svg
from motion_planner.validate import check_plan


def hairpins(length=50.0, radius=3.0, straight=6.0):
    """A serpentine: straights joined by U-turns of ``radius``, alternately left and right."""
    pieces, total, side = [], 0.0, 1
    while total < length:
        pieces.append(("straight", straight))
        pieces.append(("arc", radius, side * 180.0))
        total += straight + math.pi * radius
        side = -side
    points = np.array(winding_route(pieces))
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    return points[arc <= length]


def route_problem(points, half_width, waypoints=(), **kwargs):
    data = ex.problem(tuple(points[0]), tuple(points[-1]), **kwargs)
    data["corridor"] = {"points": np.asarray(points).tolist(), "half_width": half_width}
    if waypoints:
        data["waypoints"] = [{"position": list(p), "radius": 0.5} for p in waypoints]
    return data


def ten_waypoints(seed=3):
    rng = np.random.default_rng(seed)
    points = [(6.0 * (i + 1), float(rng.uniform(-3, 3))) for i in range(10)]
    data = ex.problem((0, 0), (64, 0))
    data["waypoints"] = [{"position": list(p), "radius": 0.5} for p in points]
    return data


def no_in_place_turns():
    """The demo library without idle: nothing turns on the spot."""
    motions = [m for m in ex.demo_motions() if m["name"] != "idle"]
    transitions = [t for t in ex.demo_transitions() if "idle" not in (t["from"], t["to"])]
    return dict(motions=motions, transitions=transitions, motion="walk")


# --- bad input ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change, path, words",
    [
        (lambda d: d["corridor"].update(half_width=-0.5), "corridor.half_width", "at least 0"),
        (lambda d: d["corridor"].update(points=[[0.0, 0.0]]), "corridor.points", "at least 2 points"),
        (lambda d: d["corridor"].update(points=[[1.0, 1.0], [1.0, 1.0]]), "corridor.points", "no length"),
        (
            lambda d: d.update(waypoints=[{"position": [3.0, 0.0], "radius": -1}]),
            "waypoints[0].radius",
            "greater than 0",
        ),
    ],
)
def test_bad_route_fields_are_named_by_their_path(change, path, words):
    data = route_problem([(0, 0), (10, 0)], 1.0)
    change(data)
    with pytest.raises(ProblemError) as error:
        parse_problem(data)
    assert error.value.path == path and words in error.value.detail


@pytest.mark.parametrize(
    "change, path, words",
    [
        (lambda d: d["character"].update(position=[0.0, 3.0]), "corridor", "does not contain the start"),
        (lambda d: d["goal"].update(position=[10.0, 4.0]), "goal.position", "outside the corridor"),
        (
            lambda d: d.update(waypoints=[{"position": [5.0, 3.0], "radius": 0.5}]),
            "waypoints[0].position",
            "outside the corridor",
        ),
        (
            lambda d: (
                d.update(waypoints=[{"position": [5.0, 0.0], "radius": 0.5, "name": "WP.001"}]),
                d["obstacles"].append(ex.box("Rock", 5.0, 0.0, 1.5, 1.5)),
            ),
            "waypoints[0].position",
            "waypoint \"WP.001\" lies inside obstacle \"Rock\"",
        ),
    ],
)
def test_route_no_plan_can_follow_is_an_invalid_problem_naming_the_field(change, path, words):
    data = route_problem([(0, 0), (10, 0)], 1.0)
    change(data)
    result = plan(parse_problem(data))
    assert result["status"] == "invalid_problem"
    assert result["path"] == path and words in result["message"]


# --- the search -----------------------------------------------------------------------------------


def test_a_winding_route_with_3_m_hairpins_is_followed_inside_the_corridor():
    points = hairpins(50.0, 3.0)
    assert polyline_length(points) == pytest.approx(50.0, abs=0.2)
    problem = parse_problem(route_problem(points, 1.0))
    planner = Planner(problem)
    result = planner.run()
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []
    # the checker's corridor test is real: the same plan against a corridor a quarter as wide fails
    narrow = copy.deepcopy(problem)
    narrow.corridor.half_width = 0.25
    assert any("leaves the corridor" in e for e in check_plan(narrow, result))
    # the heuristic follows the route round the hairpins (cutting each on its inside edge, 1 m in from the
    # 3 m centre line: pi m shorter), not the straight line
    straight = math.dist(points[0], points[-1])
    assert result["stats"]["heuristic_start"] <= result["cost"] + 1e-9
    along = planner.heuristic.lower_bounds([points[0][0]], [points[0][1]], [0])[0]
    assert 50.0 - 3 * math.pi - 1.5 < along <= 50.0 and along > 2 * straight


def test_ten_waypoints_are_passed_in_order_and_listed():
    problem = parse_problem(ten_waypoints())
    result = plan(problem)
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []
    passed = result["waypoints_passed"]
    assert len(passed) == 10 and passed == sorted(passed) and len(set(passed)) == 10
    for waypoint, index in zip(problem.waypoints, passed):  # each at the end of its segment
        end = (
            result["segments"][index + 1]["position"]
            if index + 1 < len(result["segments"])
            else (result["end"]["position"])
        )
        assert math.dist(end, waypoint.position) <= waypoint.radius + 1e-9
    assert result["stats"]["heuristic_start"] <= result["cost"] + 1e-9


def test_the_heuristic_is_admissible_along_plans_with_waypoints():
    """Every state's estimate on a found plan is at most what the plan still costs from it."""
    for seed in (4, 5):
        data = ten_waypoints(seed)
        data["waypoints"] = data["waypoints"][:4]
        data["goal"]["position"] = [30.0, 0.0]
        planner = Planner(parse_problem(data))
        result = planner.run()
        assert result["status"] == "found"
        assert_estimates_within_what_is_left(planner, result)


@pytest.mark.parametrize("corridor", [False, True])
def test_a_states_tour_bound_is_at_most_the_one_over_the_disks_samples(corridor):
    """A state's tour bound (its distance to the next disk plus the least tour on from that disk's samples)
    never exceeds the set-up's bound over the samples themselves, inside the disks too."""
    data = ten_waypoints(6)
    if corridor:
        points = [[0, 0]] + [w["position"] for w in data["waypoints"]] + [[64, 0]]
        data["corridor"] = {"points": points, "half_width": 3.0}
    heuristic = Planner(parse_problem(data)).heuristic
    rng = np.random.default_rng(7)
    xs, ys = rng.uniform(-10, 75, 4000), rng.uniform(-10, 10, 4000)
    xs[:100], ys[:100] = 30.0 + rng.uniform(-0.5, 0.5, 100), data["waypoints"][4]["position"][1]  # in disk 4
    for k in (0, 4, 9):
        ks = np.full(len(xs), k)
        state = heuristic.lower_bounds(xs, ys, ks)
        samples = heuristic._tour(xs, ys, ks, exact=True)
        assert np.all(state <= samples + 1e-9)
        assert np.all(state >= heuristic.lower_bounds(xs, ys))  # never below the goal's own bound


def strides(length=2.0):
    """One motion, a stride of ``length`` m that turns up to 90 degrees either way."""
    root = ex._root(1.0, lambda t: length * t)
    motion = {"name": "stride", "duration": 1.0, "cost": 1.0, "root": root, "speeds": [1.0]}
    motion.update(turns=[-90.0, 90.0, 15.0], turn_mode="start")
    return dict(motions=[motion], transitions=[{"from": "stride", "to": "stride", "cost": 0.0}], motion="stride")


def test_the_waypoint_legs_know_strides_come_whole_between_waypoints():
    """Three legs of 2.1 m between disk edges, in 2 m strides: each leg takes two strides, six in all,
    where the route's 8.3 m at one stride per 2 m would say five. The start's bound says six, and the plan
    takes six."""
    data = ex.problem((0.0, 0.0), (8.8, 0.0), **strides())
    data["goal"]["radius"] = 0.5
    data["waypoints"] = [{"position": [2.6, 0.0], "radius": 0.5}, {"position": [5.7, 0.0], "radius": 0.5}]
    planner = Planner(parse_problem(data))
    result = planner.run()
    assert result["status"] == "found" and len(result["waypoints_passed"]) == 2
    assert planner.h_start == pytest.approx(6.0)
    assert result["cost"] == pytest.approx(6.0)
    assert planner.coverage.least(np.array([8.3]))[0] == pytest.approx(5.0)  # the route's length alone


def _dense_legs(planner, step):
    """The legs bound after each disk over pass points ``step`` apart in the disks themselves and a
    quarter of that apart on their edges, clear of the static obstacles (no sampling error), with the
    planner's own chain costs: what its set-up, over samples less their spacing, must never exceed.
    Also the points and their rest, per disk."""
    legs, heuristic, problem = planner.legs, planner.heuristic, planner.problem
    points = []
    for centre, radius in zip(heuristic.centre, heuristic.radius):
        u = np.arange(-radius, radius + step / 2, step)
        x, y = np.meshgrid(u, u)
        keep = np.hypot(x, y) <= radius
        a = np.linspace(0.0, 2.0 * math.pi, int(8 * math.pi * radius / step) + 8, endpoint=False)
        p = np.concatenate([np.stack([x[keep], y[keep]], axis=1), radius * np.stack([np.cos(a), np.sin(a)], axis=1)])
        p += centre  # the edge too: where the nearest pass points lie
        for o in problem.obstacles:
            if o.track is None:
                half = o.size[0] / 2, o.size[1] / 2
                p = p[rect_distance(p[:, 0], p[:, 1], *o.center, o.angle, *half) >= problem.radius]
        points.append(p)
    rest = planner.coverage.least(heuristic.lower_bounds(points[-1][:, 0], points[-1][:, 1]))
    rests = [rest]
    for k in reversed(range(legs.count - 1)):
        here, there, best = points[k], points[k + 1], np.empty(len(points[k]))
        for s in range(0, len(here), 400):
            span = np.hypot(*(here[s : s + 400, None, :] - there[None, :, :]).transpose(2, 0, 1))
            best[s : s + 400] = (legs.leg_cost(span) + rest[None, :]).min(axis=1)
        rest = best
        rests.insert(0, rest)
    return np.array([r.min() for r in rests]), points, rests


def test_the_waypoint_legs_set_up_never_exceeds_the_legs_over_pass_points_a_centimetre_apart():
    """Over pass points 1 cm apart in the disks themselves, the legs after each disk cost no less than the
    set-up's bound, and neither does a state's whole bound from points around the next disk (random
    layouts of three small disks, the demo library)."""
    rng = np.random.default_rng(11)
    for _ in range(24):
        centres, x = [], 0.0
        for _ in range(3):
            x += float(rng.uniform(1.2, 4.5))
            centres.append((x, float(rng.uniform(-1.5, 1.5))))
        radii = rng.uniform(0.15, 0.3, 3)
        data = ex.problem((0.0, 0.0), (x + float(rng.uniform(1.5, 4.0)), float(rng.uniform(-1, 1))))
        data["waypoints"] = [{"position": list(c), "radius": float(r)} for c, r in zip(centres, radii)]
        planner = Planner(parse_problem(data))
        legs = planner.legs
        least, points, rests = _dense_legs(planner, 0.01)
        assert np.all(legs.least_rest <= least + 1e-9), (centres, radii, legs.least_rest, least)
        xs, ys = centres[0][0] + rng.uniform(-3, 3, 40), centres[0][1] + rng.uniform(-3, 3, 40)
        for row in range(len(planner.problem.motions) + 1):  # each motion, and the start's row
            rows = np.full(len(xs), row)
            bound = legs.bounds(rows, xs, ys, np.zeros(len(xs), np.int64))
            span = np.hypot(xs[:, None] - points[0][None, :, 0], ys[:, None] - points[0][None, :, 1])
            first = legs.first_leg(np.repeat(rows, span.shape[1]), span.ravel()).reshape(span.shape)
            assert np.all(bound <= (first + rests[0][None, :]).min(axis=1) + 1e-9)


def test_the_waypoint_legs_set_up_stays_below_pass_points_on_a_random_library():
    """A random route problem (its own library, disks of 0.6-1 m, obstacles about) whose set-up bound
    came out above the pass points' when the sampling error went unsubtracted."""
    planner = Planner(parse_problem(fuzz.random_route_problem(6, 48)))
    least, _, _ = _dense_legs(planner, 0.02)
    assert np.all(planner.legs.least_rest <= least + 1e-9)


@pytest.mark.parametrize("seed", [31, 32])
def test_estimates_along_random_route_plans_never_exceed_what_is_left(seed):
    """On random routes with waypoints (random libraries, corridors, obstacles), every state of a found
    plan was queued with a bound no higher than what the plan still cost from it."""
    routes = (fuzz.random_route_problem(seed, index, max_expansions=5000) for index in range(40))
    checked = 0
    for index, planner, result in found_by_the_search(data if data.get("waypoints") else None for data in routes):
        assert_estimates_within_what_is_left(planner, result, (seed, index))
        checked += 1
    assert checked >= 8


def test_a_waypoint_the_goal_lies_beyond_is_not_skipped():
    """The straight way to the goal misses the waypoint off to the side: the plan detours through it."""
    data = ex.problem((0, 0), (12, 0))
    data["waypoints"] = [{"position": [6.0, 4.0], "radius": 0.5}]
    problem = parse_problem(data)
    result = plan(problem)
    assert result["status"] == "found" and check_plan(problem, result) == []
    direct = plan(parse_problem(ex.problem((0, 0), (12, 0))))
    assert result["cost"] > direct["cost"] + 1.0
    assert any(e.startswith("waypoints[0]: never passed") for e in check_plan(problem, direct))


def test_a_corner_no_clip_can_turn_is_no_path_naming_the_corridor():
    data = route_problem([(0, 0), (8, 0), (8, 8)], 0.2, **no_in_place_turns())
    result = plan(parse_problem(data))
    assert result["status"] == "no_path"
    assert "corridor" in result["message"] and "obstacle" not in result["message"]
    assert "8.0 m of the route's 16.0 m" in result["message"].replace("8.2", "8.0").replace("8.1", "8.0")
    # with an idle that turns on the spot the same corner is taken: it was the turning, not the corridor's shape
    with_idle = route_problem([(0, 0), (8, 0), (8, 8)], 0.2)
    problem = parse_problem(with_idle)
    found = plan(problem)
    assert found["status"] == "found" and check_plan(problem, found) == []


def test_a_corridor_obstacles_close_is_no_path_at_once_naming_the_corridor():
    data = route_problem([(0, 0), (10, 0)], 1.0, obstacles=[ex.box("Hedge", 5, 0, 0.5, 2.6, height=2.0)])
    result = plan(parse_problem(data))
    assert result["status"] == "no_path" and result["stats"]["expansions"] == 0
    assert "corridor" in result["message"]
    # without the corridor the hedge is walked round
    data.pop("corridor")
    assert plan(parse_problem(data))["status"] == "found"


def test_an_obstacle_on_the_route_is_passed_on_its_free_side_and_a_low_step_jumped():
    points = np.array([(0.0, 0.0), (14.0, 0.0)])
    obstacles = [ex.box("Bush", 4.0, 1.0, 1.0, 1.6, height=1.5), ex.box("Step", 9.0, 0.0, 0.2, 4.0, height=0.3)]
    problem = parse_problem(route_problem(points, 1.2, obstacles=obstacles))
    result = plan(problem)
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []
    assert "jump" in [s["motion"] for s in result["segments"]]


# --- the checker ----------------------------------------------------------------------------------


def test_the_checker_names_the_waypoint_skipped_and_the_segment_that_skipped_it():
    problem = parse_problem(ten_waypoints())
    moved = ten_waypoints()
    moved["waypoints"][3]["position"][1] += 6.0
    result = plan(parse_problem(moved))
    assert result["status"] == "found"
    errors = check_plan(problem, result)
    assert errors and errors[0].startswith("waypoints[3]: skipped: segments[")
    assert "ends in waypoints[4] at t=" in errors[0]
    tampered = copy.deepcopy(plan(problem))
    tampered["waypoints_passed"] = [0] * 10
    assert any(e.startswith("waypoints_passed:") for e in check_plan(problem, tampered))


def test_the_checker_names_the_segment_and_time_that_leave_the_corridor():
    problem = parse_problem(ex.problem((0, 0), (8, 3)))
    result = plan(problem)
    routed = parse_problem(route_problem([(0, 0), (8, 0), (8, 3)], 0.3))
    errors = check_plan(routed, result)
    assert errors and "leaves the corridor at t=" in errors[0] and errors[0].startswith("segments[")


# --- the property, the picture, the CLI -----------------------------------------------------------


@pytest.mark.parametrize("seed", [31])
def test_random_route_problems_plans_all_pass_the_checker(seed):
    statuses, bad = fuzz.run(seed, 40, max_expansions=3000, routes=True)
    assert statuses["found"] >= 10
    assert bad == []


def test_svg_draws_the_corridor_band_and_numbered_waypoints():
    data = route_problem(hairpins(20.0, 3.0), 0.8)
    data["waypoints"] = [{"position": list(hairpins(20.0, 3.0)[100]), "radius": 0.6}]
    problem = parse_problem(data)
    svg = render_svg(problem, plan(problem))
    assert "corridor, half width 0.8 m" in svg and 'stroke-width="48.0"' in svg
    assert "<title>waypoint 0</title>" in svg and ">1</text>" in svg


def test_serpentine_rows_keep_apart():
    """The benchmark's routes never come near themselves: points far apart along the route are more than
    two of the widest half widths apart in the plane."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        points = np.array(winding_route(serpentine(rng, 100.0, 3.0)))[::5]
        arc = np.arange(len(points)) * 0.5
        d = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1])
        far = np.abs(arc[:, None] - arc[None, :]) > 3.0 * math.pi * 3.0
        assert d[far].min() > 4.0


def test_plan_file_of_a_route_lists_the_waypoints_passed(tmp_path):
    import subprocess
    import sys

    from paths import REPO_ROOT

    path = tmp_path / "p.json"
    data = ex.problem((0, 0), (10, 0))
    data["waypoints"] = [{"position": [5.0, 1.0], "radius": 0.6}]
    path.write_text(json.dumps(data))
    out = tmp_path / "plan.json"
    run = subprocess.run(
        [sys.executable, "-m", "motion_planner", "plan", str(path), "-o", str(out)],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert len(json.loads(out.read_text())["waypoints_passed"]) == 1
    check = subprocess.run(
        [sys.executable, "-m", "motion_planner", "validate", str(path), str(out)],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, check.stdout + check.stderr
    assert polyline_distance(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.5, 2.0) == pytest.approx(2.0)


def test_validate_refuses_a_route_no_plan_can_follow_naming_the_field(tmp_path, capsys):
    from motion_planner import cli

    data = route_problem([(0, 0), (10, 0)], 1.0)
    data["character"]["position"] = [0.0, 3.0]  # the corridor does not hold the start
    problem_path, plan_path = tmp_path / "p.json", tmp_path / "plan.json"
    problem_path.write_text(json.dumps(data))
    plan_path.write_text(json.dumps(plan(parse_problem(route_problem([(0, 0), (10, 0)], 1.0)))))
    assert cli.main(["validate", str(problem_path), str(plan_path)]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "invalid problem: corridor:" in err and "does not contain the start" in err


def test_a_route_ending_short_of_a_whole_step_names_the_last_motion_not_a_turn():
    """Walks alone, 1.30 m each, along a straight corridor whose goal lies 0.65 m past the third: every
    walk from there runs out of the corridor's end, and the message says so (not "turns tighter")."""
    walk = [m for m in ex.demo_motions() if m["name"] == "walk"]
    length = 3.5 * trajectory_length(walk[0])
    data = route_problem(
        [(0.0, 0.0), (length, 0.0)],
        0.3,
        motions=walk,
        transitions=[{"from": "walk", "to": "walk", "cost": 0.0}],
        motion="walk",
    )
    data["goal"]["radius"] = 0.2
    result = plan(parse_problem(data))
    assert result["status"] == "no_path"
    assert "less than the longest motion" in result["message"] and "tighter" not in result["message"]


def trajectory_length(motion_data):
    from motion_planner import trajectory
    from motion_planner.problem import parse_problem as parse

    data = ex.problem((0, 0), (5, 0), motions=[motion_data], transitions=[], motion=motion_data["name"])
    return trajectory.path_length(parse(data).motions[0])
