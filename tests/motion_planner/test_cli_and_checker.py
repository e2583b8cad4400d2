"""The command line's files and exit codes, the checker's verdicts, and the SVG picture."""

import copy
import json
import subprocess
import sys

import pytest
from paths import REPO_ROOT

from motion_planner import examples as ex
from motion_planner.planner import plan
from motion_planner.problem import parse_problem
from motion_planner.svg import render_svg
from motion_planner.validate import check_plan


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "motion_planner", *map(str, args)], cwd=REPO_ROOT, capture_output=True, text=True
    )


@pytest.fixture
def wall_problem():
    return ex.problem((0, 0), (6, 0), [ex.box("wall", 0.85, 0, 0.3, 4.0, height=2.0)])


def write(path, data):
    path.write_text(json.dumps(data))
    return path


def test_plan_found_writes_plan_and_svg(tmp_path, wall_problem):
    problem_file = write(tmp_path / "p.json", wall_problem)
    out, svg = tmp_path / "plan.json", tmp_path / "plan.svg"
    result = run_cli("plan", problem_file, "-o", out, "--svg", svg, "--explored")
    assert result.returncode == 0, result.stderr
    assert result.stderr.startswith("found:") and result.stderr.count("\n") == 1
    written = json.loads(out.read_text())
    assert written["format"] == "motion-planner-plan/1" and written["status"] == "found"
    assert svg.read_text().startswith("<svg")
    check = run_cli("validate", problem_file, out)
    assert check.returncode == 0, check.stdout + check.stderr


@pytest.mark.parametrize(
    "status, change, code",
    [
        (
            "no_path",
            lambda d: d["obstacles"].extend(
                [
                    ex.box("n", 6, 1, 3.4, 0.3),
                    ex.box("s", 6, -1, 3.4, 0.3),
                    ex.box("e", 7.6, 0, 0.3, 2.3),
                    ex.box("w", 4.4, 0, 0.3, 2.3),
                ]
            ),
            3,
        ),
        ("budget", lambda d: d["settings"].update(max_expansions=2), 3),
        ("invalid_problem", lambda d: d["character"].update(radius=-1), 4),
    ],
)
def test_plan_file_is_written_in_every_case(tmp_path, wall_problem, status, change, code):
    data = copy.deepcopy(wall_problem)
    change(data)
    out = tmp_path / "plan.json"
    result = run_cli("plan", write(tmp_path / "p.json", data), "-o", out)
    assert result.returncode == code, result.stderr
    assert json.loads(out.read_text())["status"] == status
    assert result.stderr.startswith(status) and result.stderr.count("\n") == 1


def test_malformed_json_problem_is_invalid_with_exit_4(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    out = tmp_path / "plan.json"
    result = run_cli("plan", bad, "-o", out)
    assert result.returncode == 4
    assert json.loads(out.read_text())["status"] == "invalid_problem"


def test_usage_errors_exit_2(tmp_path):
    assert run_cli("plan").returncode == 2
    assert run_cli("frobnicate").returncode == 2
    assert run_cli("plan", tmp_path / "missing.json", "-o", tmp_path / "x.json").returncode == 2
    assert run_cli("validate", tmp_path / "missing.json").returncode == 2


def test_validate_rejects_a_tampered_plan_with_exit_1(tmp_path, wall_problem):
    problem = parse_problem(wall_problem)
    result = plan(problem)
    tampered = copy.deepcopy(result)
    tampered["segments"][1]["position"][0] += 0.5
    out = write(tmp_path / "plan.json", tampered)
    check = run_cli("validate", write(tmp_path / "p.json", wall_problem), out)
    assert check.returncode == 1
    assert "segments[1].position" in check.stdout


class TestChecker:
    @pytest.fixture
    def solved(self, wall_problem):
        problem = parse_problem(wall_problem)
        result = plan(problem)
        assert check_plan(problem, result) == []
        return problem, result

    def test_illegal_transition(self, solved):
        problem, result = solved
        bad = copy.deepcopy(result)
        bad["segments"][0]["motion"] = "jog"  # idle -> jog is not in the graph
        assert any("no transition idle -> jog" in e for e in check_plan(problem, bad))

    def test_illegal_speed_and_turn(self, solved):
        problem, result = solved
        bad = copy.deepcopy(result)
        walk = next(i for i, s in enumerate(bad["segments"]) if s["motion"] == "walk")
        bad["segments"][walk]["speed"] = 1.25
        bad["segments"][walk]["turn"] = 7.0
        errors = check_plan(problem, bad)
        assert any(".speed" in e for e in errors) and any(".turn" in e for e in errors)

    def test_collision_is_found(self, wall_problem):
        problem = parse_problem(wall_problem)
        straight = {
            "format": "motion-planner-plan/1",
            "status": "found",
            "cost": 0,
            "duration": 0,
            "segments": [
                {"motion": "walk", "speed": 1.0, "start_time": 0.0, "position": [0.0, 0.0], "heading": 0.0, "turn": 0.0}
            ],
        }
        assert any("penetrates obstacle \"wall\"" in e for e in check_plan(problem, straight))

    def test_wrong_cost_duration_and_goal(self, solved):
        problem, result = solved
        bad = copy.deepcopy(result)
        bad["cost"] += 1.0
        bad["duration"] += 1.0
        assert {e.split(":")[0] for e in check_plan(problem, bad)} == {"cost", "duration"}
        short = copy.deepcopy(result)
        short["segments"] = short["segments"][:-1]
        assert any(e.startswith("end:") for e in check_plan(problem, short))


def test_svg_shows_obstacles_path_start_and_goal():
    data = ex.problem(
        (0, 0),
        (8, 2),
        [
            ex.box("crate", 4, 1, 1, 1, height=0.4),
            ex.box("cart", 4, -3, 1, 1, track=ex.pingpong_track(4, -3, 0, 2, 3.0)),
        ],
    )
    problem = parse_problem(data)
    result = plan(problem)
    svg = render_svg(problem, result, explored=[(1.0, 1.0), (2.0, 0.5)])
    assert svg.count("<polygon") == 2  # both obstacles
    assert "crate (height 0.4 m)" in svg
    assert svg.count('stroke-dasharray="4 3"') == 1  # the cart's track
    assert svg.count("<polyline") == len(result["segments"]) + 1
    assert "<title>goal</title>" in svg and "<title>start</title>" in svg
    assert svg.count('r="1.2"') == 2  # explored states


def test_benchmark_runs_a_problem_and_reports_it(capsys):
    from motion_planner import bench

    assert bench.main(["--no-seed", "--only", "09_doorway", "--repeat", "2"]) == 0
    out = capsys.readouterr().out
    assert "09_doorway" in out and "found" in out and "solved and valid: 1/1" in out
