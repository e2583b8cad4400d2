"""A check the planner's tests share: along a found plan, no state was queued with a bound above what
the plan still cost from it (a necessary condition of an admissible heuristic, on real plans)."""


def assert_estimates_within_what_is_left(planner, result, context=None):
    states, state = planner.states, planner.final_state
    while state >= 0:
        assert states.estimate[state] <= result["cost"] - states.g[state] + 1e-9, context
        state = int(states.parent[state])
