"""Crowds: reading and bad input, the crowd checker on hand-built plans, small crowds planned and checked,
partial answers, the index against brute force, and the command line."""

import copy
import json
import subprocess
import sys
import types

import numpy as np
import pytest
from paths import REPO_ROOT

from motion_planner import crowd_index
from motion_planner import crowd_scenes as cs
from motion_planner import examples as ex
from motion_planner.crowd import (
    CROWD_PLAN_FORMAT,
    character_plan,
    character_problem,
    min_separation,
    parse_crowd,
    plan_crowd,
    plan_parsed,
    validate_crowd,
)
from motion_planner.crowd_index import CrowdIndex, GoalClock, Others, root_knots
from motion_planner.crowd_round import _cost_per_second
from motion_planner.fuzz import random_crowd
from motion_planner.problem import ProblemError
from motion_planner.validate import check_plan


def two_walkers(**changes):
    data = cs.crowd([cs.character("A", (0, 0), (6, 0)), cs.character("B", (6, 0.2), (0, 0), heading=180)])
    data.update(changes)
    return data


def assert_valid(data, result, statuses=("found",)):
    assert result["status"] in statuses, result["message"]
    errors = validate_crowd(data, result)
    assert errors == [], errors[:3]


# --- reading and bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change, path, words",
    [
        (lambda d: d.update(characters=[]), "characters", ["empty"]),
        (lambda d: d["characters"][1].pop("goal"), "characters[1].goal", ["\"B\"", "no goal"]),
        (
            lambda d: d["characters"][1].update(position=[0.3, 0.1]),
            "characters[0].position, characters[1].position",
            ["\"A\"", "\"B\"", "touch"],
        ),
        (lambda d: d["characters"][0].update(speed_scale=0), "characters[0].speed_scale", ["greater than 0"]),
        (lambda d: d["characters"][1].update(start_time=-1), "characters[1].start_time", ["at least 0"]),
        (lambda d: d["characters"][1].update(radius=-0.3), "characters[1].radius", ["\"B\""]),
        (lambda d: d["characters"][1].update(name="A"), "characters[1].name", ["used twice"]),
        (
            lambda d: d["characters"][0].update(motions=[{"name": "idle"}]),
            "characters[0].motions[0].duration",
            ["\"A\"", "missing"],
        ),
        (
            lambda d: d["characters"][1]["goal"].update(position=[6.05, 0.0], radius=0.01),
            "characters[0].goal, characters[1].goal",
            ["cannot stand"],
        ),
        (lambda d: d["motions"][1].update(duration=-1), "motions[1].duration", ["greater than 0"]),
        (
            lambda d: (
                d.update(obstacles=[ex.box("hedge", 3.0, 4.0, 1.0, 1.0)]),
                d["characters"][1].update(waypoints=[{"position": [3.0, 4.0], "radius": 0.3}]),
            ),
            "characters[1].waypoints[0].position",
            ["\"B\"", "inside obstacle \"hedge\""],
        ),
    ],
)
def test_bad_input_names_the_field_and_the_character(change, path, words):
    data = two_walkers()
    change(data)
    with pytest.raises(ProblemError) as caught:
        parse_crowd(data)
    assert caught.value.path == path
    for word in words:
        assert word in str(caught.value)
    result = plan_crowd(data)  # never raises
    assert result["status"] == "invalid_problem" and result["path"] == path and result["characters"] == []


def test_own_motions_replace_the_shared_ones_and_speed_scale_multiplies_every_rate():
    data = two_walkers()
    own = [m for m in ex.demo_motions() if m["name"] in ("idle", "walk")]
    own[1]["speeds"] = [1.0]
    data["characters"][0]["motions"] = own
    data["characters"][0]["transitions"] = [
        t for t in ex.demo_transitions() if {t["from"], t["to"]} <= {"idle", "walk"}
    ]
    data["characters"][1]["speed_scale"] = 1.2
    crowd = parse_crowd(data)
    a, b = character_problem(crowd, 0), character_problem(crowd, 1)
    assert [m.name for m in a.motions] == ["idle", "walk"] and a.motions[1].speeds == [1.0]
    assert [m.speeds for m in b.motions if m.name == "walk"] == [pytest.approx([0.6, 1.2, 1.8])]
    result = plan_crowd(data)
    assert_valid(data, result)
    assert {s["motion"] for s in result["characters"][0]["segments"]} <= {"idle", "walk"}
    assert {round(s["speed"], 9) for s in result["characters"][1]["segments"] if s["motion"] == "walk"} <= {
        0.6,
        1.2,
        1.8,
    }


# --- the checker on hand-built plans ---------------------------------------------------------------


def hand_plan(data, segments_by_character):
    """A crowd plan that replays the given (shared-clock) segments, with cost and duration right."""
    crowd = parse_crowd(data)
    entries = []
    for character, segments in zip(crowd.characters, segments_by_character):
        p = character.problem
        t, x, y = root_knots(p, segments)
        motions = {m.name: m for m in p.motions}
        cost, previous = 0.0, p.start_motion
        for s in segments:
            cost += p.transitions[(previous, s["motion"])] + motions[s["motion"]].cost
            previous = s["motion"]
        end_time = t[-1] if segments else character.start_time
        entries.append(
            {
                "name": character.name,
                "status": "found",
                "message": "",
                "cost": cost,
                "duration": float(end_time),
                "start_time": character.start_time,
                "segments": segments,
                "end": {"time": float(end_time), "position": [float(x[-1]), float(y[-1])], "heading": 0.0},
            }
        )
    return {
        "format": CROWD_PLAN_FORMAT,
        "status": "found",
        "message": "",
        "characters": entries,
        "stats": {"seconds": 0.0, "order": []},
    }


def walks(start, count, t0=0.0):
    return [
        {
            "motion": "walk",
            "speed": 1.0,
            "start_time": t0 + k,
            "position": [start[0] + 1.3 * k, start[1]],
            "heading": 0.0,
            "turn": 0.0,
        }
        for k in range(count)
    ]


def test_checker_catches_a_walk_into_a_standing_character():
    data = cs.crowd(
        [cs.character("A", (0, 0), (5.2, 0), motion="walk"), cs.character("B", (3.0, 0.1), (3.0, 0.1), motion="walk")]
    )
    result = hand_plan(data, [walks((0, 0), 4), []])
    errors = validate_crowd(data, result)
    assert any("\"A\" and \"B\" touch" in e for e in errors), errors
    gap = min_separation(parse_crowd(data), result)
    assert gap < -0.4  # A walks right through B's disk


def test_checker_catches_a_contact_with_a_character_that_has_not_started_yet():
    # B stands at its start until t=5; A passes it at about t=2.3 (B's own walk, later, is far from A's end)
    data = cs.crowd(
        [
            cs.character("A", (0, 0), (5.2, 0), motion="walk"),
            cs.character("B", (3.0, 0.2), (6.9, -3.7), heading=-90.0, motion="walk", start_time=5.0),
        ]
    )
    b_walk = [
        {
            "motion": "walk",
            "speed": 1.0,
            "start_time": 5.0 + k,
            "position": [3.0, 0.2 - 1.3 * k],
            "heading": -90.0,
            "turn": 0.0,
        }
        for k in range(3)
    ]
    b_walk.append(
        {"motion": "idle", "speed": 1.0, "start_time": 8.0, "position": [3.0, 0.2 - 3.9], "heading": 0.0, "turn": 90.0}
    )
    b_walk += [
        {
            "motion": "walk",
            "speed": 1.0,
            "start_time": 9.0 + k,
            "position": [3.0 + 1.3 * k, 0.2 - 3.9],
            "heading": 0.0,
            "turn": 0.0,
        }
        for k in range(3)
    ]
    result = hand_plan(data, [walks((0, 0), 4), b_walk])
    for i in range(2):  # each on its own is a valid single-character plan
        assert check_plan(character_problem(parse_crowd(data), i), character_plan(result, i)) == []
    errors = validate_crowd(data, result)
    assert len(errors) == 1 and "\"A\" and \"B\" touch" in errors[0], errors
    # started first, B is out of the way
    data["characters"][1]["start_time"] = 0.0
    for s in b_walk:
        s["start_time"] -= 5.0
    assert validate_crowd(data, hand_plan(data, [walks((0, 0), 4), b_walk])) == []


def test_checker_catches_a_plan_that_is_wrong_on_its_own():
    data = two_walkers()
    result = plan_crowd(data)
    broken = copy.deepcopy(result)
    broken["characters"][1]["segments"][0]["speed"] = 7.0
    assert any(e.startswith("characters[1] (\"B\")") and "speed" in e for e in validate_crowd(data, broken))


# --- small crowds ----------------------------------------------------------------------------------


def test_crossing_groups_are_found_and_validate():
    data = cs.crossing(5, per_side=4)
    result = plan_crowd(data)
    assert_valid(data, result)
    crowd = parse_crowd(data)
    assert min_separation(crowd, result) >= -0.01
    for i, entry in enumerate(result["characters"]):
        own = character_plan(result, i)
        assert check_plan(character_problem(crowd, i), own) == []
        assert entry["segments"][0]["start_time"] == pytest.approx(entry["start_time"])
        shared = character_plan(result, i, shared_clock=True)
        assert shared["segments"] == entry["segments"] and shared["duration"] == entry["end"]["time"]
    assert result["stats"]["order"] and set(result["stats"]["character_seconds"]) == {c.name for c in crowd.characters}


def test_swap_through_a_doorway_is_found_and_validates():
    data = cs.doorway(3, per_side=2, door=1.5, settings={"time_limit": 10.0, "weight": 2.0})
    result = plan_crowd(data)
    assert_valid(data, result)


def test_goal_inside_another_characters_way():
    # A's goal lies in a corridor on B's way, too narrow to pass a standing character: A must arrive last
    walls = [ex.box("s", 3.5, -0.8, 9.0, 0.3), ex.box("nw", 0.75, 0.8, 3.5, 0.3), ex.box("ne", 5.75, 0.8, 4.5, 0.3)]
    data = cs.crowd(
        [
            cs.character("A", (3.0, 1.4), (3.0, 0.0), heading=-90, goal_radius=0.2),
            cs.character("B", (0.0, 0.0), (7.0, 0.0), start_time=2.0),
        ],
        walls,
        bounds=[-1, -3, 8, 4],
        settings={"time_limit": 2.0, "weight": 1.5},
    )
    result = plan_crowd(data)
    assert_valid(data, result)
    assert result["stats"]["order"][0] == "B"  # A's goal lies on B's way: A plans after B
    # planned the other way round, B finds no way past A standing; moved to the front, it does
    forced = plan_parsed(parse_crowd(data), order=[0, 1])
    assert_valid(data, forced)
    assert forced["stats"]["order"] == ["B", "A"] and forced["stats"]["rounds"] == 2


def test_a_boxed_in_character_is_partial_and_touches_no_one():
    walls = [
        ex.box("n", 0, 1.2, 2.4, 0.3),
        ex.box("s", 0, -1.2, 2.4, 0.3),
        ex.box("e", 1.2, 0, 0.3, 2.4),
        ex.box("w", -1.2, 0, 0.3, 2.4),
    ]
    data = cs.crowd(
        [
            cs.character("Boxed", (0, 0), (6, 0)),
            cs.character("Free", (3, 3), (3, -3), heading=-90),
            cs.character("Other", (5, -3), (5, 3), heading=90),
        ],
        walls,
        bounds=[-4, -5, 9, 5],
    )
    result = plan_crowd(data)
    assert result["status"] == "partial"
    statuses = {e["name"]: e["status"] for e in result["characters"]}
    assert statuses["Free"] == statuses["Other"] == "found" and statuses["Boxed"] == "no_path"
    assert "Boxed" in result["message"]
    assert_valid(data, result, statuses=("partial",))


def test_progress_and_cancel():
    data = cs.crossing(2, per_side=2)
    calls = []
    result = plan_crowd(data, progress=lambda done, total, name: calls.append((done, total, name)))
    assert [c[:2] for c in calls[:4]] == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert {c[2] for c in calls} == {e["name"] for e in result["characters"]}
    cancelled = plan_crowd(data, cancel=lambda: True)
    assert cancelled["status"] == "cancelled" and len(cancelled["characters"]) == 4


@pytest.mark.parametrize("index", range(12))
def test_random_small_crowds_found_plans_validate(index):
    data = random_crowd(9090, index)
    result = plan_crowd(data)
    assert result["status"] != "invalid_problem", result["message"]
    if result["status"] in ("found", "partial"):
        assert validate_crowd(data, result) == []


# --- the index ------------------------------------------------------------------------------------


def random_walk(rng, knots, seconds, step, spread):
    """A path of ``knots`` random steps (``seconds`` apart, from a range; ``step`` m), starting within
    ``spread`` m of the origin: its knot times and positions."""
    times = np.cumsum(np.concatenate([[0.0], rng.uniform(*seconds, knots)]))
    return times, np.cumsum(rng.normal(0, step, (knots + 1, 2)), axis=0) + rng.uniform(-spread, spread, 2)


def test_index_never_misses_what_brute_force_finds():
    rng = np.random.default_rng(5)
    index = CrowdIndex((-10, -10, 10, 10), reach=1.5)
    paths = []
    for owner in range(30):
        times, xy = random_walk(rng, 40, (0.05, 0.4), 0.3, 8)
        radius = float(rng.uniform(0.2, 0.4))
        index.add_path(owner, times, xy[:, 0], xy[:, 1], radius)
        paths.append((times, xy, radius))
    x, y = rng.uniform(-10, 10, (2, 20000))
    t = rng.uniform(0, 20, 20000)
    clearance = 0.3
    truth = np.zeros(len(x), bool)
    for times, xy, radius in paths:
        px, py = np.interp(t, times, xy[:, 0]), np.interp(t, times, xy[:, 1])
        truth |= np.hypot(px - x, py - y) < clearance + radius
    stay = index.clear_from(x[:200], y[:200], t[:200], clearance)  # first: its tables must not change near's
    found = index.near(x, y, t, clearance)
    assert truth.any() and not (truth & ~found).any()
    # and no looser than each path's stated bend
    loose = np.zeros(len(x), bool)
    for (times, xy, radius), bend in zip(paths, index.path_bend):
        px, py = np.interp(t, times, xy[:, 0]), np.interp(t, times, xy[:, 1])
        loose |= np.hypot(px - x, py - y) < clearance + radius + bend + 1e-9
    assert not (found & ~loose).any()
    for i in range(200):
        future = False
        for times, xy, radius in paths:
            ts = np.union1d(times[times > t[i]], np.linspace(t[i], times[-1] + 1, 400))
            px, py = np.interp(ts, times, xy[:, 0]), np.interp(ts, times, xy[:, 1])
            future |= bool((np.hypot(px - x[i], py - y[i]) < clearance + radius).any())
        assert not (future and stay[i])


def test_skipping_the_broad_phase_in_a_crowd_changes_no_plan(monkeypatch):
    data = cs.doorway(5, per_side=3, door=1.5, settings={"time_limit": 10.0, "weight": 2.0})

    def plans(crowded_share):
        monkeypatch.setattr(crowd_index, "BROAD_CROWDED", crowded_share)
        result = plan_crowd(data)
        return [(e["status"], e["segments"], e["stats"]["expansions"]) for e in result["characters"]]

    assert plans(0.0) == plans(2.0)  # skipped on all calls but every 32nd, against never


def test_free_times_are_the_last_time_anyone_comes_close():
    rng = np.random.default_rng(11)
    index = CrowdIndex((-6, -6, 6, 6), reach=1.5)
    paths = []
    for owner in range(12):
        times, xy = random_walk(rng, 12, (0.1, 1.5), 0.6, 3)
        xy[4] = xy[3]  # a stop: still within reach to its end
        index.add_path(owner, times, xy[:, 0], xy[:, 1], 0.3)
        paths.append((times, xy))
    x, y = rng.uniform(-4, 4, (2, 300))
    clearance = 0.35
    got = index.free_times(x, y, clearance)
    step = 2e-4
    for k in range(len(x)):
        last = 0.0
        for times, xy in paths:
            ts = np.arange(0.0, times[-1], step)
            close = np.hypot(np.interp(ts, times, xy[:, 0]) - x[k], np.interp(ts, times, xy[:, 1]) - y[k]) < 0.65
            if close.any():
                last = max(last, ts[close][-1])
            if np.hypot(*(xy[-1] - (x[k], y[k]))) < 0.65:
                last = np.inf  # it ends there: standing for ever
        assert last - 2e-6 <= got[k] <= last + step, (k, last, got[k])  # (less a microsecond, as said)
    assert np.isfinite(got).sum() > 50 and (got[np.isfinite(got)] > 0).sum() > 20


def test_a_goal_clock_sees_past_a_rim_that_a_passer_by_leaves_clear():
    # B walks up through A's goal (centre (4, 0), radius 0.5) 0.15 m left of its centre: 0.3 + 0.3 m
    # apart from B, a rim 5 cm wide on the right stays clear all along, where no motion of A's ends
    index = CrowdIndex((-2, -8, 8, 8), reach=1.5)
    times = np.concatenate([[0.0], np.linspace(1.0, 11.0, 101)])  # knots as dense as a plan's
    index.add_path(1, times, np.full(102, 3.85), np.concatenate([[-7.0], np.linspace(-7.0, 7.0, 101)]), 0.3)
    crowd = parse_crowd(sliver_crossing())
    clock = GoalClock(index, crowd.characters[0].problem, owner=0)
    assert index.free_from(4.0, 0.0, 0.5, 0.301, ignore=0) < 1.0  # the rim: clear all along
    assert 5.0 < clock.earliest < 7.0  # B reaches the disk at 5.6 s and leaves it by 6.9 s
    rng = np.random.default_rng(3)
    px, py = rng.uniform(3.4, 4.6, 4000), rng.uniform(-0.6, 0.6, 4000)
    pt = rng.uniform(0.0, 9.0, 4000)
    inside = np.hypot(px - 4.0, py) <= 0.5
    ends = inside & clock.allows(px, py, pt) & index.clear_from(px, py, pt, 0.301, ignore=0)
    assert ends.any() and (pt[ends] >= clock.earliest).all()  # no end before the bound
    assert clock.allows(px[inside], py[inside], np.full(inside.sum(), 7.0)).all()  # and all once B is gone
    # a cell waits for the last of its four corners
    ci, cj = np.meshgrid(np.arange(clock.cells), np.arange(clock.cells), indexing="ij")
    corners = [
        index.free_times(clock.origin[0] + (ci + di).ravel() * 0.1, clock.origin[1] + (cj + dj).ravel() * 0.1, 0.301, 0)
        for di in (0, 1)
        for dj in (0, 1)
    ]
    counted = np.isfinite(clock.times.ravel())  # the cells the disk reaches into: 88 of the 10 x 10
    assert counted.sum() == 88 and np.allclose(clock.times.ravel()[counted], np.max(corners, axis=0)[counted])
    # the planner's stand-for-ever test (on its own clock, from 0.5 s) refuses the clear rim before then
    others = Others(index, 0.5, 2.0, owner=0, goal_clock=clock)
    planner = types.SimpleNamespace(problem=crowd.characters[0].problem)
    assert index.clear_from([4.47], [0.0], [3.5], 0.301, ignore=0)[0]
    assert not others.can_stay(planner, [4.47], [0.0], [3.0])[0]
    assert others.can_stay(planner, [4.47], [0.0], [6.5])[0]  # and takes it once B is gone (7 s shared)


def test_a_character_whose_goal_others_cross_late_ends_after_them():
    data = sliver_crossing()
    result = plan_parsed(parse_crowd(data), order=[1, 0], rounds=1)
    assert_valid(data, result)
    crowd = parse_crowd(data)
    index = CrowdIndex((-2, -8, 8, 8), reach=1.5)
    index.add_path(1, *root_knots(crowd.characters[1].problem, result["characters"][1]["segments"], 0.0), 0.3)
    a = crowd.characters[0].problem
    earliest = GoalClock(index, a, 0).earliest
    assert result["characters"][0]["end"]["time"] >= earliest > 4.0
    # the search knew from the start that it could not end before then (A's own clock starts at 0.5 s)
    assert result["characters"][0]["stats"]["heuristic_start"] >= _cost_per_second(a) * (earliest - 0.5) - 1e-6


def sliver_crossing():
    """B walks up through A's goal 0.15 m left of its centre, as in the test above."""
    return cs.crowd(
        [
            cs.character("A", (2.5, 0), (4, 0), start_time=0.5),
            cs.character("B", (3.85, -7), (3.85, 7), heading=90, start_time=1.0),
        ],
        bounds=[-2, -8, 8, 8],
        settings={"time_limit": 10.0, "weight": 2.0},
    )


# --- command line ---------------------------------------------------------------------------------


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "motion_planner", *map(str, args)], cwd=REPO_ROOT, capture_output=True, text=True
    )


def test_cli_plans_and_validates_crowds_with_the_exit_codes_of_problems(tmp_path):
    crowd_file, out = tmp_path / "crowd.json", tmp_path / "plan.json"
    crowd_file.write_text(json.dumps(two_walkers()))
    result = run_cli("plan", crowd_file, "-o", out)
    assert result.returncode == 0 and result.stderr.startswith("found:"), result.stderr
    assert json.loads(out.read_text())["format"] == CROWD_PLAN_FORMAT
    assert run_cli("validate", crowd_file, out).returncode == 0
    tampered = json.loads(out.read_text())
    tampered["characters"][0]["segments"][0]["position"][0] += 0.5
    (tmp_path / "bad.json").write_text(json.dumps(tampered))
    check = run_cli("validate", crowd_file, tmp_path / "bad.json")
    assert check.returncode == 1 and "characters[0]" in check.stdout

    bad = two_walkers()
    bad["characters"][1].pop("goal")
    crowd_file.write_text(json.dumps(bad))
    result = run_cli("plan", crowd_file, "-o", out)
    assert result.returncode == 4 and "characters[1].goal" in result.stderr
    assert json.loads(out.read_text())["status"] == "invalid_problem"

    walls = [
        ex.box("n", 0, 1.2, 2.4, 0.3),
        ex.box("s", 0, -1.2, 2.4, 0.3),
        ex.box("e", 1.2, 0, 0.3, 2.4),
        ex.box("w", -1.2, 0, 0.3, 2.4),
    ]
    partial = cs.crowd(
        [cs.character("Boxed", (0, 0), (6, 0)), cs.character("Free", (3, 3), (3, -3), heading=-90)],
        walls,
        bounds=[-4, -5, 9, 5],
    )
    crowd_file.write_text(json.dumps(partial))
    result = run_cli("plan", crowd_file, "-o", out)
    assert result.returncode == 3 and result.stderr.startswith("partial:"), result.stderr
    assert run_cli("validate", crowd_file, out).returncode == 0
