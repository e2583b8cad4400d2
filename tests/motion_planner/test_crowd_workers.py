"""Crowds planned on worker processes: characters planned ahead are kept only where they hold."""

import io
import json
import math
import pickle
import subprocess
import sys
import time

from paths import REPO_ROOT

from motion_planner import crowd_round, crowd_workers
from motion_planner import crowd_scenes as cs
from motion_planner.crowd import parse_crowd, plan_crowd, plan_parsed, validate_crowd


def assert_valid(data, result):
    assert result["status"] == "found", result["message"]
    assert validate_crowd(data, result) == []


def head_on():
    """B walks the way A walks back, at the same time: planned without A's path, B walks into A."""
    return cs.crowd(
        [
            cs.character("A", (0, 0), (8, 0)),
            cs.character("B", (8, 0.1), (0, 0), heading=180),
            cs.character("C", (0, 6), (8, 6)),
            cs.character("D", (8, 6.1), (0, 6), heading=180),
        ],
        bounds=[-3, -4, 11, 10],
    )


def test_a_plan_made_ahead_that_meets_one_planned_before_it_is_planned_again(monkeypatch):
    monkeypatch.setattr(crowd_workers, "RACE_AFTER", math.inf)  # the plans ahead are always waited for
    monkeypatch.setattr(crowd_workers, "MIN_CHARACTERS", 2)
    data = head_on()
    data["characters"] = data["characters"][:2]
    result = plan_crowd(data, workers=2)
    assert_valid(data, result)
    assert result["stats"]["workers"] == 2
    assert result["stats"]["replanned"] == 1  # the second, planned without the first's path, walked into it


def test_with_workers_every_plan_holds_and_every_character_is_planned():
    for data in (cs.crossing(5, per_side=4), cs.doorway(3, per_side=2, door=1.5, settings={"weight": 2.0})):
        one = plan_crowd(data)
        two = plan_crowd(data, workers=2)
        assert_valid(data, two)
        assert [e["name"] for e in two["characters"]] == [e["name"] for e in one["characters"]]
        assert two["stats"]["workers"] == 2 and one["stats"]["workers"] == 1


def test_workers_that_die_or_cannot_start_leave_their_characters_to_this_process(monkeypatch):
    data = head_on()
    monkeypatch.setattr(crowd_workers, "BOOT", "import sys; sys.exit(3)")
    result = plan_crowd(data, workers=2)
    assert_valid(data, result)
    monkeypatch.setattr(crowd_workers.sys, "executable", str(REPO_ROOT / "no-such-python"))
    result = plan_crowd(data, workers=2)
    assert_valid(data, result)
    assert result["stats"]["workers"] == 1


def test_cancel_stops_the_workers_too():
    data = cs.crossing(2, per_side=4)
    result = plan_parsed(parse_crowd(data), cancel=lambda: True, workers=2)
    assert result["status"] == "cancelled"
    assert {e["status"] for e in result["characters"]} == {"cancelled"}


def test_a_worker_reads_the_classes_of_a_package_named_otherwise():
    # inside Blender the core is bl_ext.<repository>.<extension>.motion_planner; a worker imports it as
    # motion_planner, and must find the classes the parent pickled under the long name
    parent = "bl_ext.user_default.character_motion_planner.motion_planner"
    data = pickle.dumps(crowd_round.RoundIndex, protocol=0).replace(
        crowd_round.__name__.encode(), f"{parent}.crowd_round".encode()
    )
    assert parent.encode() in data
    unpickler = crowd_workers._unpickler_from(parent)
    assert unpickler(io.BytesIO(data)).load() is crowd_round.RoundIndex


def test_cli_takes_a_worker_count(tmp_path):
    crowd_file, out = tmp_path / "crowd.json", tmp_path / "plan.json"
    crowd_file.write_text(json.dumps(head_on()))

    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "motion_planner", *map(str, args)], cwd=REPO_ROOT, capture_output=True, text=True
        )

    result = run("plan", crowd_file, "-o", out, "--workers", "2")
    assert result.returncode == 0, result.stderr
    plan = json.loads(out.read_text())
    assert plan["stats"]["workers"] == 2 and validate_crowd(head_on(), plan) == []
    bad = run("plan", crowd_file, "-o", out, "--workers", "-1")
    assert bad.returncode == 2 and "whole number" in bad.stderr


def test_workers_zero_means_one_per_core_at_most_eight(monkeypatch):
    monkeypatch.setattr(crowd_workers.os, "cpu_count", lambda: 3)
    assert crowd_workers.default_workers() == 3
    monkeypatch.setattr(crowd_workers.os, "cpu_count", lambda: 64)
    assert crowd_workers.default_workers() == 8
    monkeypatch.setattr(crowd_workers.os, "cpu_count", lambda: 2)
    data = head_on()
    assert plan_crowd(data, workers=0)["stats"]["workers"] == 2


SLOW_WORKER = (
    "import sys, time; sys.path.insert(0, sys.argv[1]); import motion_planner.crowd_workers as w\n"
    "plan = w.plan_character\n"
    "def slow(crowd, index, i, speed, stop, *rest):\n"
    "    entry = plan(crowd, index, i, speed, stop, *rest)\n"
    "    began = time.monotonic()\n"
    "    while i == 3 and not stop() and time.monotonic() - began < 60:  # a search that runs long\n"
    "        time.sleep(0.01)\n"
    "    return entry\n"
    "w.plan_character = slow\n"
    "w.serve(sys.argv[2])\n"
)


def test_a_plan_ahead_that_lost_its_race_is_abandoned_not_waited_for(monkeypatch):
    monkeypatch.setattr(crowd_workers, "BOOT", SLOW_WORKER)
    monkeypatch.setattr(crowd_workers, "RACE_AFTER", 0.05)
    data = cs.crossing(5, per_side=4)
    began = time.monotonic()
    result = plan_crowd(data, workers=2)
    assert_valid(data, result)
    assert time.monotonic() - began < 30  # the worker's 60 s search was called off
