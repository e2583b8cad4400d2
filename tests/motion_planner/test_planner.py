"""The planner end to end on small problems: every plan it returns must pass the checker."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from motion_planner import examples as ex
from motion_planner import families, planner, trajectory
from motion_planner.planner import Planner, _Children, plan
from motion_planner.problem import parse_problem
from motion_planner.validate import check_plan


def solve(data):
    problem = parse_problem(data)
    result = plan(problem)
    return problem, result


def assert_valid(problem, result):
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []


def test_wall_right_in_front_of_the_start_is_walked_around():
    problem, result = solve(ex.problem((0, 0), (6, 0), [ex.box("wall", 0.85, 0, 0.3, 4.0, height=2.0)]))
    assert_valid(problem, result)
    xs = [s["position"][0] for s in result["segments"]] + [result["end"]["position"][0]]
    ys = [abs(s["position"][1]) for s in result["segments"]]
    assert max(ys) > 2.0 - 0.01, "the path must leave the wall's span to get around it"
    assert xs[-1] > 5.0


def test_open_field_plan_is_valid_and_heuristic_is_admissible_at_the_start():
    problem, result = solve(ex.problem((0, 0), (12, 3), [ex.box("crate", 5, 1, 1, 1)]))
    assert_valid(problem, result)
    assert result["stats"]["heuristic_start"] <= result["cost"] + 1e-9
    segments = result["segments"]
    assert segments[0]["motion"] in ("walk", "idle", "uturn")  # legal successors of the start motion idle
    assert result["stats"]["expansions"] > 0 and result["stats"]["generated"] >= result["stats"]["expansions"]


def test_plans_follow_the_clips_own_root_path():
    """A curved clip ends where the clip ends: the U-turn comes back toward its start, turned by 180."""
    problem = parse_problem(
        ex.problem((0, 0), (0, 1.6), [], motion=None, goal_radius=0.2, goal_heading=180.0, transitions=[])
    )
    result = plan(problem)
    assert_valid(problem, result)
    assert [s["motion"] for s in result["segments"]] == ["uturn"]
    assert result["end"]["position"] == pytest.approx([0.0, 1.6], abs=1e-9)
    assert result["end"]["heading"] == pytest.approx(180.0)


def test_spread_turn_walks_an_arc_per_the_contract_formula():
    walk = parse_problem(ex.problem((0, 0), (5, 0))).motions[1]
    turn = 45.0
    f, l, h = trajectory.local_path(walk, turn, walk.root.times)
    root = walk.root
    # p_k = sum over i < k of R(T (tau_i + tau_i+1) / 2D) (df_i, dl_i)
    expected = np.zeros((len(root.times), 2))
    for k in range(1, len(root.times)):
        a = math.radians(turn * (root.times[k - 1] + root.times[k]) / (2 * walk.duration))
        df, dl = root.forward[k] - root.forward[k - 1], root.left[k] - root.left[k - 1]
        expected[k] = expected[k - 1] + (math.cos(a) * df - math.sin(a) * dl, math.sin(a) * df + math.cos(a) * dl)
    assert np.allclose(np.c_[f, l], expected)
    assert h[-1] == pytest.approx(turn)
    assert math.hypot(f[-1], l[-1]) < 1.3  # an arc ends short of the straight stride


def test_low_hurdles_are_jumped_and_tall_ones_block_the_jump():
    corridor = (-2, -1.5, 14, 1.5)
    low = [ex.box("hurdle", 6, 0, 0.2, 3.0, height=0.4)]
    problem, result = solve(ex.problem((0, 0), (11, 0), low, bounds=corridor))
    assert_valid(problem, result)
    assert "jump" in [s["motion"] for s in result["segments"]]

    tall = [ex.box("wall", 6, 0, 0.2, 3.0, height=0.6)]
    problem, result = solve(ex.problem((0, 0), (11, 0), tall, bounds=corridor))
    assert result["status"] == "no_path"


def test_goal_walled_off_answers_no_path_at_once():
    walls = [
        ex.box("n", 10, 2, 4.3, 0.3, height=2),
        ex.box("s", 10, -2, 4.3, 0.3, height=2),
        ex.box("e", 12, 0, 0.3, 4.3, height=2),
        ex.box("w", 8, 0, 0.3, 4.3, height=2),
    ]
    problem, result = solve(ex.problem((0, 0), (10, 0), walls))
    assert result["status"] == "no_path"
    assert result["stats"]["expansions"] == 0
    assert "wall" in result["message"]


def test_a_start_boxed_in_by_a_wall_and_the_bounds_says_so_and_what_to_change():
    """Facing a wall 0.6 m ahead (a gap beside it), the bounds close behind and beside, and no motion that
    turns more than 30 degrees: no motion leaves the start; the answer says that, not only that the
    reachable space ran out."""
    motions = [m for m in ex.demo_motions() if m["name"] in ("walk", "jog")]
    for motion in motions:
        motion["turns"] = [-30.0, 30.0, 15.0]
    transitions = [t for t in ex.demo_transitions() if {t["from"], t["to"]} <= {"walk", "jog"}]
    wall = [ex.box("wall", 0.9, -0.4, 0.2, 1.2, height=2)]  # a gap of 0.8 m above it: not walled off
    data = ex.problem(
        (0, 0), (5, 0), wall, motion="walk", motions=motions, transitions=transitions, bounds=(-0.5, -1.0, 8, 1.0)
    )
    problem, result = solve(data)
    assert result["status"] == "no_path"
    assert "cannot get away from its start" in result["message"]
    assert '"wall"' in result["message"] and "the bounds" in result["message"] and "30 degrees" in result["message"]

    data["obstacles"] = []  # away from the wall, the same library plans
    assert solve(data)[1]["status"] == "found"

    data["settings"]["horizon"] = 0.5  # the horizon, not the start, keeps it from the goal: it says so
    _, result = solve(data)
    assert result["status"] == "no_path"
    assert "horizon" in result["message"] and "cannot get away" not in result["message"]


def test_budget_run_out_returns_the_best_partial_plan():
    data = ex.problem((0, 0), (30, 10), [ex.box("a", 10, 3, 2, 2)], settings={"max_expansions": 25})
    problem, result = solve(data)
    assert result["status"] == "budget"
    assert "max_expansions" in result["message"]
    assert result["segments"], "the best partial plan is kept"
    start_distance = math.hypot(30, 10)
    end = result["end"]["position"]
    assert math.hypot(end[0] - 30, end[1] - 10) < start_distance - 1.0
    partial = dict(result, status="found")
    errors = check_plan(problem, partial)
    assert all(e.startswith(("end:", "cost:", "duration:")) for e in errors), errors  # legal, just not there


def test_start_inside_goal_is_found_with_no_segments():
    problem, result = solve(ex.problem((1, 1), (1.2, 1.0), []))
    assert result["status"] == "found"
    assert result["segments"] == [] and result["cost"] == 0.0 and result["duration"] == 0.0


def test_same_problem_same_plan():
    data = ex.problem((0, 0), (10, -4), [ex.box("a", 4, -1, 1, 2), ex.box("b", 7, -3, 2, 0.5)])
    first = solve(data)[1]
    second = solve(data)[1]
    for result in (first, second):
        del result["stats"]["seconds"]
    assert first == second


@pytest.mark.parametrize("name", ["clutter-s12005-000", "grid-s11020-000"])
def test_the_static_obstacles_grid_plans_as_testing_every_pair_does(name, monkeypatch):
    problem = parse_problem(families.from_name(name).data)
    results = []
    for pairs in (0, 1 << 62):  # the grid for every batch, then for none
        monkeypatch.setattr(planner, "STATIC_GRID_PAIRS", pairs)
        results.append(plan(problem))
        del results[-1]["stats"]["seconds"]
    assert results[0] == results[1]
    assert results[0]["status"] == "found"


def test_cart_crossing_the_path_is_avoided_at_the_time_the_character_is_there():
    bounds = (-2, -5, 12, 5)
    free_problem, free_plan = solve(ex.problem((0, 0), (10, 0), [], bounds=bounds))
    assert_valid(free_problem, free_plan)
    collided = 0
    for phase in (0.0, 0.25, 0.5, 0.75):
        cart = ex.box("cart", 5, 0, 3.0, 1.0, track=ex.pingpong_track(5, -4, 0, 8, 4.0, phase=phase))
        problem, result = solve(ex.problem((0, 0), (10, 0), [cart], bounds=bounds))
        assert_valid(problem, result)
        collided += any("cart" in e for e in check_plan(problem, free_plan))
    assert collided, "the cart should cross the straight path for some phase, or this test proves nothing"


def test_sliding_gate_is_passed_by_waiting_for_it():
    gate_track = {
        "times": [0, 3.0, 4.0, 7.0, 8.0, 11.0],
        "centers": [[4, 0], [4, 0], [4, 2.4], [4, 2.4], [4, 0], [4, 0]],
        "angles": [0] * 6,
        "cycle": True,
    }
    obstacles = [
        ex.box("top", 4, 3.1, 0.3, 3.8, height=2.5),
        ex.box("bottom", 4, -3.1, 0.3, 3.8, height=2.5),
        ex.box("gate", 4, 0, 0.3, 2.4, height=2.5, track=gate_track),
    ]
    problem, result = solve(ex.problem((0, 0), (7, 0), obstacles, bounds=(-2, -5, 10, 5)))
    assert_valid(problem, result)
    assert result["duration"] > 3.0, "the gate is closed until t=3: the character must wait or dawdle"


def test_a_short_horizon_with_a_closed_gate_exhausts_to_no_path():
    gate_track = {"times": [0, 30.0, 31.0], "centers": [[4, 0], [4, 0], [4, 2.4]], "angles": [0] * 3, "cycle": False}
    obstacles = [
        ex.box("top", 4, 3.1, 0.3, 3.8, height=2.5),
        ex.box("bottom", 4, -3.1, 0.3, 3.8, height=2.5),
        ex.box("gate", 4, 0, 0.3, 2.4, height=2.5, track=gate_track),
    ]
    data = ex.problem((0, 0), (7, 0), obstacles, bounds=(-1, -1.2, 9, 1.2), settings={"horizon": 3.0})
    problem, result = solve(data)
    assert result["status"] == "no_path"
    assert "horizon" in result["message"]


def test_incremental_interface_progress_and_cancel():
    problem = parse_problem(ex.problem((0, 0), (14, 5), [ex.box("a", 6, 2, 1, 3)]))
    seen = []
    planner = Planner(problem, progress=seen.append)
    steps = 0
    while (result := planner.step(5)) is None:
        steps += 1
    assert result["status"] == "found" and steps >= 1
    assert seen and seen[0]["expansions"] == 5
    assert check_plan(problem, result) == []

    cancelled = Planner(problem, cancel=lambda: True).step(3)
    assert cancelled["status"] == "cancelled"


def test_arrive_at_rest_and_facing():
    problem, result = solve(ex.problem((0, 0), (6, -3), [], goal_motions=["idle"], goal_heading=-90.0))
    assert_valid(problem, result)
    assert result["segments"][-1]["motion"] == "idle"
    assert abs((result["end"]["heading"] + 90.0 + 180) % 360 - 180) <= 30.0


def test_time_weight_and_weight_change_the_cost_as_documented():
    data = ex.problem((0, 0), (10, 2), [], settings={"time_weight": 0.5})
    problem, result = solve(data)
    assert_valid(problem, result)
    assert all(s["speed"] >= 1.0 for s in result["segments"]), "time costs: no slow walking"
    optimal = result["cost"]
    weighted = dict(data, settings={"time_weight": 0.5, "weight": 2.0})
    problem_w, result_w = solve(weighted)
    assert_valid(problem_w, result_w)
    assert result_w["cost"] <= 2.0 * optimal * 1.02


def test_seed_mode_is_the_original_search():
    """Seed mode finds plans with its greedy metre heuristic, and checks collisions only on straight
    segments: around a wall its plan can cut the corner the checker sees."""
    from motion_planner.seed import SeedPlanner, seed_plan

    problem = parse_problem(ex.problem((0, 0), (8, 0), [ex.box("wall", 4, 0, 0.4, 3.0, height=2.0)]))
    result = seed_plan(problem)
    assert result["status"] == "found"
    planner = SeedPlanner(problem)
    assert planner.h_start == pytest.approx(8.0)  # the Euclidean distance in metres, not scaled to cost
    assert planner._seed_key(1.0, 2.0, 30.0, 5.0, 1) == (1.0, 2.0, 30.0)  # position and heading only
    ours = plan(problem)
    assert ours["cost"] <= result["cost"] + 1e-9 or check_plan(problem, result) != []


def test_lattice_bins_in_place_turns_by_their_step_and_moving_motions_finely():
    """Idle (no root travel, turns in 45 degree steps) shares a cell across 30 degrees; walk does not. Bins
    are centred on the start's heading (0 here)."""
    planner = Planner(parse_problem(ex.problem((0, 0), (12, 3), [])))
    idle, walk = planner.names.index("idle"), planner.names.index("walk")
    x, y, t = np.full(2, 5.1), np.full(2, 2.1), np.zeros(2)
    headings = np.array([30.0, 60.0])
    idle_codes = planner._codes(x, y, headings, t, np.full(2, idle))
    walk_codes = planner._codes(x, y, headings, t, np.full(2, walk))
    assert idle_codes[0] == idle_codes[1] and walk_codes[0] != walk_codes[1]
    assert planner._codes(x, y, np.array([20.0, 30.0]), t, np.full(2, idle))[0] != idle_codes[0]


def test_states_in_different_motions_expanded_together_get_the_children_their_own_motions_allow():
    """One pass over the table of every child row, masked per parent motion, makes exactly the children
    that one pass per motion over that motion's own table makes."""
    far_cart = ex.box("cart", 30, 30, 1, 1, track=ex.pingpong_track(30, 30, 0, 2, 4.0))  # keeps a table per motion
    problem = parse_problem(ex.problem((0, 0), (12, 0), [ex.box("crate", 4, 0.5, 1, 1), far_cart]))
    poses = [(0.0, 0.0, 0.0), (3.0, -2.0, 40.0), (6.0, 2.5, -90.0), (9.0, -1.0, 170.0)]

    def children(together):
        planner = Planner(problem)
        ids = np.array(
            [
                planner.states.add(x=x, y=y, h=h, t=1.0, motion=m, g=1.0, parent=0, turn=0.0, speed=1.0)
                for (x, y, h), m in zip(poses, range(len(planner.names)))
            ]
        )
        first = planner.states.count
        if together:
            planner.expand(ids, planner.children)
        else:
            for state in ids:
                planner.expand(np.array([state]), planner.tables[int(planner.states.motion[state])])
        st = planner.states
        made = range(first, st.count)
        return sorted(
            (int(st.parent[i]), planner.names[st.motion[i]], *(round(float(v[i]), 9) for v in (st.x, st.y, st.h, st.g)))
            for i in made
        )

    together = children(True)
    assert together == children(False)
    walk_state = 2  # the second pose, in motion 1 (walk): walk goes on to walk, idle, jog and uturn, never jump
    assert {c[1] for c in together if c[0] == walk_state} == {"walk", "idle", "jog", "uturn"}


def test_below_a_scouts_plan_a_cell_goes_to_a_child_cheaper_than_it():
    """Cells are chosen by g + the bound without the arrival part; a child as dear as the best plan found
    must not take a cell from (or keep it from) a child that is cheaper than that plan."""
    planner = Planner(parse_problem(ex.problem((0, 0), (20, 0), [])))
    walk = planner.names.index("walk")
    variant = int(np.nonzero(planner.children.var_motion == walk)[0][0])
    child = _Children(
        si=np.array([0, 0]),
        vi=np.array([variant, variant]),
        xs=np.array([1.30, 1.3001]),
        ys=np.zeros(2),
        hs=np.array([0.0, 0.01]),
        ts=np.ones(2),
        gs=np.array([1.0, 1.05]),
        motions=np.array([walk, walk]),
        passed=np.zeros(2, np.int64),
        distances=np.array([18.2, 18.2]),
    )
    child.claims = np.array([15.0, 15.0])  # the first would be the cell's pick ...
    child.bounds = np.array([19.5, 18.0])  # ... but only the second is below the plan's cost
    codes = planner._codes(child.xs, child.ys, child.hs, child.ts, child.motions, None, child.passed)
    assert codes[0] == codes[1]
    planner.upper = 20.0
    before = planner.states.count
    planner._queue_best_per_cell(SimpleNamespace(states=np.array([0])), planner.children, child)
    assert planner.states.count == before + 1
    assert planner.states.g[before] == pytest.approx(1.05)


@pytest.mark.parametrize("together", [True, False])
@pytest.mark.parametrize("nearer_first", [True, False])
@pytest.mark.parametrize("goal_x", [1.5, 30.0])
def test_near_the_goal_the_pose_nearer_it_keeps_a_cell_among_equals_whichever_came_first(
    together, nearer_first, goal_x
):
    """Which of two equally cheap poses in one cell comes first depends on the queue's order; in the fine
    zone round the goal, where the goal test decides between poses centimetres apart, the one nearer the
    goal keeps the cell, made in one batch or in two; farther away the first made keeps it."""
    planner = Planner(parse_problem(ex.problem((0, 0), (goal_x, 0), [], goal_radius=0.5)))
    walk = planner.names.index("walk")
    variant = int(np.nonzero(planner.children.var_motion == walk)[0][0])
    xs = [0.70, 0.68] if nearer_first else [0.68, 0.70]

    def children(rows):
        child = _Children(
            si=np.zeros(len(rows), np.int64),
            vi=np.full(len(rows), variant),
            xs=np.array([xs[i] for i in rows]),
            ys=np.zeros(len(rows)),
            hs=np.zeros(len(rows)),
            ts=np.ones(len(rows)),
            gs=np.full(len(rows), 1.0),
            motions=np.full(len(rows), walk),
            passed=np.zeros(len(rows), np.int64),
            distances=np.full(len(rows), 0.3),
        )
        child.claims = child.bounds = np.array([0.5, 0.5 + 1e-13])[rows]  # equal but for the last bits
        return child

    both = children([0, 1])
    codes = planner._codes(both.xs, both.ys, both.hs, both.ts, both.motions, None, both.passed)
    near = bool((np.abs(both.xs - goal_x) < planner.fine_zone).all())
    assert codes[0] == codes[1] and near == (goal_x < 10)
    batch = SimpleNamespace(states=np.array([0]))
    for rows in [[0, 1]] if together else [[0], [1]]:
        planner._queue_best_per_cell(batch, planner.children, children(rows))
    holder = planner.lattice.best_id[planner.lattice.slots(codes[:1])][0]
    assert planner.states.x[holder] == pytest.approx(0.70 if near else xs[0])


def test_where_the_bound_is_exact_the_search_dives():
    """On an open field whose plan costs what the start's bound says, the deepest states of the least f's
    bucket are expanded first and a batch holds only those a step from the deepest: a few times what a
    search expanding one state at a time needs, not the hundreds of siblings a full batch would hold."""

    class OneAtATime(Planner):
        batch_size = 1

    for goal, heading in (((60, 0), 0.0), ((100, 0), 90.0), ((30, -25), 120.0)):
        data = ex.problem(
            (0, 0), goal, [], heading=heading, motions=ex.report_motions(), transitions=ex.report_transitions()
        )
        batched, single = Planner(parse_problem(data)).run(), OneAtATime(parse_problem(data)).run()
        assert batched["cost"] == pytest.approx(single["cost"]) == pytest.approx(batched["stats"]["heuristic_start"])
        assert single["stats"]["expansions"] <= 2 * len(single["segments"])
        assert batched["stats"]["expansions"] <= 10 * single["stats"]["expansions"]


def test_of_the_goals_one_batch_reaches_the_cheapest_answers():
    """Within a bucket the deeper state leaves the queue first: of two goal states in one batch, 0.002
    apart, the plan is the cheaper one's, whichever was deeper."""

    class EveryoneHolds(Planner):
        def holders(self, ids):
            return np.ones(len(ids), bool)

    planner = EveryoneHolds(parse_problem(ex.problem((0, 0), (10, 0), [], goal_radius=0.5)))
    planner.open.clear()
    walk = planner.names.index("walk")
    for g in (9.999, 10.001):
        planner.add_child(0, x=10, y=0, h=0, t=8, motion=walk, g=g, turn=0, speed=1, estimate=0, distance=0)
    planner.expansions = 100  # past where batches hold one state
    result = planner.step(10)
    assert result["status"] == "found" and result["cost"] == pytest.approx(9.999)
    assert result["stats"]["bound"] == pytest.approx(1.0)


def _drifting_walk_problem(goal):
    """An open field and one walk whose root turns 10 degrees to the left over the clip, turned at its
    start in steps of 30 degrees: no run of it heads straight at a goal, so each metre of way costs more
    than a metre of path does."""
    walk = {
        "name": "walk",
        "duration": 1.0,
        "cost": 1.0,
        "root": ex._root(1.0, lambda t: 1.4 * t, turn=lambda t: 10.0 * t),
        "speeds": [1.0],
        "turns": [-60.0, 60.0, 30.0],
        "turn_mode": "start",
    }
    return ex.problem(
        (0.0, 0.0),
        goal,
        heading=0.0,
        motion="walk",
        motions=[walk],
        transitions=[{"from": "walk", "to": "walk", "cost": 0.1}],
        settings={"horizon": 200.0},
    )


def test_a_long_search_charges_per_metre_of_way(monkeypatch):
    """Past WAY_RATE_AFTER expansions the arrival bound charges per metre of way, not of path: with a
    walk whose root drifts that rate is higher, the plan the same and the estimates along it still at
    most what is left of it."""
    data = _drifting_walk_problem((60.0, 14.0))
    monkeypatch.setattr(planner, "TURNING_BOUND_AFTER", 0)
    plans = {}
    for after in (10**9, 0):
        monkeypatch.setattr(planner, "WAY_RATE_AFTER", after)
        search = Planner(parse_problem(data))
        result = search.run()
        assert result["status"] == "found" and check_plan(parse_problem(data), result) == []
        plans[after] = (search, result)
    (path, by_path), (way, by_way) = plans[10**9], plans[0]
    assert path.arrival.rate == pytest.approx(path.arrival.path_rate)
    assert way.arrival.rate > way.arrival.path_rate * 1.003
    assert by_way["cost"] == pytest.approx(by_path["cost"], abs=planner.BATCH_F_WINDOW)
    assert by_way["stats"]["expansions"] < by_path["stats"]["expansions"]
    st = way.states
    chain = [way.final_state]
    while st.parent[chain[-1]] >= 0:
        chain.append(int(st.parent[chain[-1]]))
    left = by_way["cost"] - st.g[chain]
    assert np.all(st.estimate[chain] <= left + 1e-9)
