"""The horizon prunes only states that cannot reach the goal in time; found plans report their bound."""

import pytest

from motion_planner import examples as ex
from motion_planner.planner import plan
from motion_planner.problem import parse_problem
from motion_planner.validate import check_plan


def _solve(data):
    problem = parse_problem(data)
    return problem, plan(problem)


def test_a_goal_farther_than_the_horizon_allows_answers_no_path_at_once():
    _, result = _solve(ex.problem((0, 0), (400, 120), settings={"horizon": 120}))
    assert result["status"] == "no_path"
    assert result["stats"]["expansions"] == 0
    assert "settings.horizon" in result["message"]


def test_the_plan_whose_last_expanded_state_just_fits_the_horizon_is_still_found():
    data = ex.problem((0, 0), (30, 4), settings={"horizon": 1000})
    problem, free = _solve(data)
    assert free["status"] == "found"
    last = free["segments"][-1]["start_time"]
    data["settings"]["horizon"] = last + 1e-6
    _, tight = _solve(data)
    assert tight["status"] == "found"
    assert tight["cost"] == pytest.approx(free["cost"])
    assert check_plan(problem, tight) == []


@pytest.mark.parametrize("weight", [1.0, 1.05, 1.5])
def test_found_plans_report_a_bound_within_the_weight(weight):
    problem, result = _solve(
        ex.problem((0, 0), (40, 10), [ex.box("wall", 20, 5, 0.3, 12, height=2)], settings={"weight": weight})
    )
    assert result["status"] == "found"
    bound = result["stats"]["bound"]
    assert 1.0 <= bound <= weight + 1e-9
    # the bound is measured, not the weight echoed: the cost over it is at least the start's estimate
    assert result["cost"] / bound >= result["stats"]["heuristic_start"] - 1e-9
    if weight == 1.0:
        assert bound <= 1.0 + 0.011 / result["cost"]  # A* with the batch window of 0.01
