"""Bad input is an invalid_problem that names the JSON path of the field to fix."""

import copy
import json
import math

import pytest

from motion_planner import examples as ex
from motion_planner.planner import plan
from motion_planner.problem import ProblemError, parse_problem, parse_problem_text, turn_values


def base():
    return ex.problem((0, 0), (6, 0), [ex.box("crate", 3, 3, 1, 1)])


def mutate(change):
    data = copy.deepcopy(base())
    change(data)
    return data


def plan_of(data):
    try:
        problem = parse_problem(data)
    except ProblemError as error:
        return {"status": "invalid_problem", "path": error.path, "message": str(error)}
    return plan(problem)


def set_in(data, path, value):
    *parents, last = path
    for key in parents:
        data = data[key]
    data[last] = value


CASES = [
    ("no motions", lambda d: d.update(motions=[]), "motions"),
    (
        "unknown transition target",
        lambda d: d["transitions"].append({"from": "walk", "to": "swim"}),
        f"transitions[{len(ex.demo_transitions())}].to",
    ),
    ("unknown start motion", lambda d: set_in(d, ["character", "motion"], "swim"), "character.motion"),
    ("root times start late", lambda d: set_in(d, ["motions", 1, "root", "times", 0], 0.1), "motions[1].root.times"),
    ("root times end early", lambda d: set_in(d, ["motions", 1, "root", "times", -1], 0.9), "motions[1].root.times"),
    (
        "root times not increasing",
        lambda d: set_in(d, ["motions", 1, "root", "times", 3], 0.1),
        "motions[1].root.times",
    ),
    ("root column length", lambda d: d["motions"][1]["root"]["left"].pop(), "motions[1].root.left"),
    ("NaN position", lambda d: set_in(d, ["goal", "position", 0], math.nan), "goal.position[0]"),
    ("infinite cost", lambda d: set_in(d, ["motions", 0, "cost"], math.inf), "motions[0].cost"),
    ("zero duration", lambda d: set_in(d, ["motions", 2, "duration"], 0.0), "motions[2].duration"),
    ("negative duration", lambda d: set_in(d, ["motions", 2, "duration"], -1.0), "motions[2].duration"),
    ("zero speed", lambda d: set_in(d, ["motions", 1, "speeds"], [1.0, 0.0]), "motions[1].speeds[1]"),
    ("negative speed", lambda d: set_in(d, ["motions", 1, "speeds"], [-1.0]), "motions[1].speeds[0]"),
    ("zero radius", lambda d: set_in(d, ["character", "radius"], 0.0), "character.radius"),
    ("negative radius", lambda d: set_in(d, ["character", "radius"], -0.3), "character.radius"),
    (
        "turn step 0 with a range",
        lambda d: set_in(d, ["motions", 1, "turns"], [-45.0, 45.0, 0.0]),
        "motions[1].turns[2]",
    ),
    ("negative obstacle height", lambda d: set_in(d, ["obstacles", 0, "height"], -1.0), "obstacles[0].height"),
    ("weight below 1", lambda d: set_in(d, ["settings", "weight"], 0.5), "settings.weight"),
    ("bad turn mode", lambda d: set_in(d, ["motions", 1, "turn_mode"], "sideways"), "motions[1].turn_mode"),
    ("wrong format", lambda d: d.update(format="something-else/1"), "format"),
    ("duplicate motion name", lambda d: set_in(d, ["motions", 2, "name"], "walk"), "motions[2].name"),
    (
        "start overlapping an obstacle",
        lambda d: d["obstacles"].append(ex.box("post", 0.2, 0, 0.3, 0.3)),
        "character.position",
    ),
    (
        "start overlapping a moving obstacle",
        lambda d: d["obstacles"].append(ex.box("cart", 5, 5, 1, 1, track=ex.pingpong_track(0, 0, 0, 5, 4.0))),
        "character.position",
    ),
    ("goal inside a static obstacle", lambda d: d["obstacles"].append(ex.box("block", 6, 0, 3, 3)), "goal.position"),
]


@pytest.mark.parametrize("label, change, path", CASES, ids=[c[0] for c in CASES])
def test_bad_input_names_the_field(label, change, path):
    result = plan_of(mutate(change))
    assert result["status"] == "invalid_problem"
    assert result["path"] == path, result["message"]


def test_malformed_json_is_invalid():
    with pytest.raises(ProblemError, match="not valid JSON"):
        parse_problem_text('{"format": "motion-planner-problem/1", "motions": [')


def test_nan_literal_in_json_text_names_the_field():
    text = json.dumps(base()).replace('"radius": 0.3', '"radius": NaN', 1)
    with pytest.raises(ProblemError) as error:
        parse_problem_text(text)
    assert error.value.path == "character.radius"


def test_defaults_are_filled_in():
    data = base()
    walk = data["motions"][1]
    for key in ("speeds", "turns", "turn_mode"):
        del walk[key]
    del data["settings"]
    problem = parse_problem(data)
    motion = problem.motions[1]
    assert motion.speeds == [1.0] and motion.turns == [0.0] and motion.turn_mode == "start"
    assert problem.settings.time_limit == 10.0 and problem.settings.weight == 1.0
    assert problem.settings.horizon == 120.0 and problem.settings.max_expansions == 1_000_000


def test_start_turns_equal_modulo_360_count_once():
    assert len(turn_values(-180.0, 180.0, 15.0, "start")) == 24
    assert len(turn_values(-180.0, 180.0, 15.0, "spread")) == 25
    assert turn_values(-45.0, 45.0, 15.0, "spread") == [-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0]
