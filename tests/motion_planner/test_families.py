"""The generated benchmark families: made again exactly from a seed, parseable, broken only where they say,
and every plan the planner finds on them passes the checker."""

import json

import numpy as np
import pytest

from motion_planner import bench, cli, families
from motion_planner.problem import parse_problem

SEED = 5
PLAN_SEED = 23  # the planning test's problems (a seed no one looked at while writing the generator)
TIME_LIMIT = 2.0  # s per problem in the planning test


def text(case):
    return json.dumps(case.data, sort_keys=True)


def test_a_case_depends_only_on_seed_family_and_index():
    few = families.cases(SEED, 2, invalid=1)
    more = {c.name: text(c) for c in families.cases(SEED, 3, invalid=2)}
    assert len(few) == len(families.FAMILIES) * 3
    for case in few:
        assert more[case.name] == text(case), "asking for more cases must not change the first ones"
        assert text(families.from_name(case.name)) == text(case), "a case is made again alone from its name"


def test_different_seeds_and_indices_give_different_problems():
    for family in families.FAMILIES:
        a, b, c = families.make(family, SEED, 0), families.make(family, SEED + 1, 0), families.make(family, SEED, 1)
        assert text(a) != text(b) and text(a) != text(c), family
        assert families.make_invalid(family, SEED, 0).data != families.make_invalid(family, SEED + 1, 0).data


def test_valid_cases_parse_and_invalid_ones_are_rejected_at_the_path_they_break():
    kinds = set()
    for case in families.cases(SEED, 3, invalid=4):
        data = json.loads(json.dumps(case.data))  # what --write puts in a file
        if case.expect != "invalid":
            assert case.expect in ("route", "unsolvable", "unknown"), case.name
            parse_problem(data)
            continue
        kinds.add(case.why)
        row = bench.run_case(data)
        assert (row["status"], row["path"]) == ("invalid_problem", case.path), (case.name, case.why, row["message"])
    assert len(kinds) >= 8, f"the invalid cases should break many different things, not {sorted(kinds)}"


def _graph_reaches(transitions, sources, names):
    seen, todo = set(sources), list(sources)
    while todo:
        a = todo.pop()
        for t in transitions:
            if t["from"] == a and t["to"] not in seen:
                seen.add(t["to"])
                todo.append(t["to"])
    return seen == set(names)


def test_motion_libraries_stay_in_the_issue_ranges_and_their_graphs_are_connected():
    jumps = idles = spread = start = 0
    for seed in range(150):
        lib = families.motion_library(np.random.default_rng(seed))
        data = {
            "format": "motion-planner-problem/1",
            "character": {"position": [0, 0], "heading": 0, "radius": 0.3, "motion": lib.start},
            "goal": {"position": [5, 0], "radius": 0.5},
            "motions": lib.motions,
            "transitions": lib.transitions,
        }
        problem = parse_problem(data)
        names = [m.name for m in problem.motions]
        for motion in problem.motions:
            speed = (motion.root.forward[-1] ** 2 + motion.root.left[-1] ** 2) ** 0.5 / motion.duration
            if motion.name.startswith("walk"):
                assert 0.8 <= motion.duration <= 1.4 and 0.75 <= speed <= 1.8, (seed, motion.name, speed)
            elif motion.name.startswith("run"):
                assert 1.95 <= speed <= 4.0, (seed, motion.name, speed)
            elif motion.name == "jump":
                assert 1.5 <= motion.root.forward[-1] <= 3.0 and motion.airborne is not None
                jumps += 1
            if motion.name != "jump" and motion.turn_range[2]:
                assert 10 <= motion.turn_range[2] <= 30
            spread += motion.turn_mode == "spread"
            start += motion.turn_mode == "start"
        idles += names[0] == "idle"
        assert 1 <= sum(n.startswith("walk") for n in names) <= 3
        for name in names:  # from every motion every other one can be reached: no dead ends
            assert _graph_reaches(lib.transitions, [name], names), (seed, name)
    assert 0 < jumps < 150 and 0 < idles < 150 and spread and start, "with and without jumps and idle, both modes"


def test_merged_rectangles_cover_exactly_the_blocked_cells():
    rng = np.random.default_rng(1)
    for share in (0.1, 0.5, 0.9):
        blocked = rng.random((40, 33)) < share
        cover = np.zeros(blocked.shape, int)
        rects = families.merge_cells(blocked)
        for c0, r0, c1, r1 in rects:
            cover[r0:r1, c0:c1] += 1
        assert np.array_equal(cover, blocked.astype(int)), "every blocked cell once, no open cell"
        runs = sum(np.count_nonzero(np.diff(np.concatenate(([0], row.astype(int), [0])))) // 2 for row in blocked)
        assert len(rects) <= runs
    corridor = np.ones((30, 30), bool)
    corridor[1:-1, 1:-1] = False
    assert len(families.merge_cells(corridor)) == 4  # a frame is four boxes, not 116


def test_static_route_tells_a_way_through_from_a_wall():
    bounds, start, goal = (0.0, 0.0, 10.0, 4.0), (1.0, 2.0), (9.0, 2.0)
    wall = lambda lo, hi, height=2.0: {"center": [5.0, (lo + hi) / 2], "size": [0.3, hi - lo], "height": height}  # noqa: E731
    assert families.static_route([wall(0, 4)], bounds, 0.3, start, goal) == "unsolvable"
    assert families.static_route([wall(0, 2.4)], bounds, 0.3, start, goal) == "route"  # a 1.6 m gap
    assert families.static_route([wall(0, 3.85)], bounds, 0.3, start, goal) == "unsolvable"  # 0.15 m for a 0.6 m disk
    assert families.static_route([wall(0, 3.5)], bounds, 0.3, start, goal) == "unknown"  # 0.5 m: too close to call
    low = families.static_route([wall(0, 4, height=0.4)], bounds, 0.3, start, goal, passable=0.5)
    assert low == "unknown", "a jump may get over it, but no walk gets round it"


PLAN_CASES = [families.case_name(f, PLAN_SEED, i) for f in families.FAMILIES for i in range(2)]


@pytest.fixture(scope="module")
def planned():
    """Each planning case once (a few seconds each at most), shared by the tests below."""
    rows = {}
    for name in PLAN_CASES:
        case = families.from_name(name)
        case.data["settings"]["time_limit"] = TIME_LIMIT
        rows[name] = bench.run_case(case.data)
    return rows


@pytest.mark.parametrize("name", PLAN_CASES)
def test_every_found_plan_passes_the_checker(planned, name):
    row = planned[name]
    assert row["status"] in ("found", "no_path", "budget"), row["message"]
    if row["status"] == "found":
        assert row["errors"] == []


def test_the_planning_cases_find_enough_plans_to_test_anything(planned):
    assert sum(row["status"] == "found" for row in planned.values()) >= len(PLAN_CASES) // 4


def test_written_cases_plan_the_same_from_the_command_line(tmp_path, capsys):
    name = f"gate-s{SEED}-000"
    assert (
        bench.main(
            [
                "--families",
                "--case",
                name,
                "--in-process",
                "--time-limit",
                str(TIME_LIMIT),
                "--write",
                str(tmp_path),
                "--json",
                str(tmp_path / "rows.json"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert name in out and "bad plan" in out
    row = json.loads((tmp_path / "rows.json").read_text())["rows"][0]
    code = cli.main(["plan", str(tmp_path / f"{name}.json"), "-o", str(tmp_path / "plan.json")])
    written = json.loads((tmp_path / "plan.json").read_text())
    assert written["status"] == row["status"] and code == (0 if row["status"] == "found" else 3)
    if row["status"] == "found":
        assert written["cost"] == pytest.approx(row["cost"])


def test_the_bench_run_as_a_command_holds_numpy_to_one_thread():
    """Its targets are for one core: started without the thread settings, it starts itself again with them,
    with the interpreter's own options and wrappers (a profiler) as they were."""
    line = ["python3", "-X", "importtime", "-m", "cProfile", "-m", "motion_planner.bench", "--families"]
    command, env = bench.one_core_restart(line, {"PATH": "/bin", "OPENBLAS_NUM_THREADS": "2"})
    assert command[1:] == line[1:]
    assert env["PATH"] == "/bin" and env["OPENBLAS_NUM_THREADS"] == env["OMP_NUM_THREADS"] == "1"
    assert bench.one_core_restart(line, env) is None, "once is enough"
