"""Checks the planner's tests share: along a found plan, no state was queued with a bound above what
the plan still cost from it (a necessary condition of an admissible heuristic, on real plans)."""

from motion_planner.planner import Planner
from motion_planner.problem import ProblemError, parse_problem


def assert_estimates_within_what_is_left(planner, result, context=None):
    states, state = planner.states, planner.final_state
    while state >= 0:
        assert states.estimate[state] <= result["cost"] - states.g[state] + 1e-9, context
        state = int(states.parent[state])


def found_by_the_search(problems):
    """(index, planner, plan) for each problem (data; None to skip) that parses and that the search itself
    finds a plan for (not a scout: its states are another search's)."""
    for index, data in enumerate(problems):
        if data is None:
            continue
        try:
            planner = Planner(parse_problem(data))
        except ProblemError:
            continue
        result = planner.run()
        if result["status"] == "found" and not result.get("stats", {}).get("scout_weight"):
            yield index, planner, result
