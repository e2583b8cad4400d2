"""A search near its limits sends scouts: a plan to answer with where the search runs out. At weight 1
a search that ends on its own within its limits answers as it would alone; a weighted one may answer with
a scout's plan, within its weight."""

import pytest

from motion_planner import examples as ex
from motion_planner import families
from motion_planner import planner as planner_module
from motion_planner.bench import suite_files
from motion_planner.planner import BATCH_F_WINDOW, SCOUT_AFTER, SCOUTS, Planner
from motion_planner.problem import load_problem, parse_problem
from motion_planner.seed import SeedPlanner
from motion_planner.validate import check_plan

# Open fields of the demo library from a start facing 0 degrees, unless given: A* on the 40 m diagonal
# takes some 1 100 expansions, on (50, 30) some 1 700 (weights 1.5 and 10 under 100 each), on (70, -20)
# from a start facing 135 degrees some 3 800.
FIELD = ((0, 0), (40, 12))


def _field(max_expansions, goal=FIELD[1], heading=0.0):
    settings = {"max_expansions": max_expansions, "time_limit": 600}
    return parse_problem(ex.problem(FIELD[0], goal, heading=heading, settings=settings))


class NoScout(Planner):
    scouts = False


def test_a_search_out_of_expansions_answers_with_the_scouts_plan_and_its_bound():
    problem = _field(1300, (50, 30))
    alone = NoScout(problem).run()
    assert alone["status"] == "budget"

    result = Planner(problem).run()
    assert result["status"] == "found", result["message"]
    assert check_plan(problem, result) == []
    stats = result["stats"]
    assert stats["scout_weight"] in [factor for factor, _ in SCOUTS]
    assert stats["expansions"] > 1300, "the scout's expansions come on top of the search's max_expansions"
    assert "settings.max_expansions" in result["message"] and "stats.bound" in result["message"]
    cheapest = NoScout(_field(10**6, (50, 30))).run()
    assert cheapest["status"] == "found"
    # the bound is what the search has proved: the cheapest plan costs at least the plan over the bound
    assert result["cost"] / stats["bound"] <= cheapest["cost"] + 1e-9
    assert cheapest["cost"] - BATCH_F_WINDOW - 1e-9 <= result["cost"] <= stats["scout_weight"] * cheapest["cost"]


def test_a_search_that_ends_on_its_own_after_a_scout_answers_as_it_would_alone():
    problem = _field(10_000, (70, -20), 135.0)
    alone = NoScout(problem).run()
    assert alone["stats"]["expansions"] > SCOUT_AFTER * 10_000, "the scout must be sent for this test"
    result = Planner(problem).run()
    assert result["status"] == alone["status"] == "found"
    assert result["cost"] == pytest.approx(alone["cost"], abs=BATCH_F_WINDOW)
    assert result["stats"]["bound"] == pytest.approx(1.0, abs=BATCH_F_WINDOW / result["cost"])
    assert check_plan(problem, result) == []


def test_where_nothing_cheaper_is_left_the_scouts_plan_is_the_answer_with_bound_one():
    # over the suite's hurdles the scouts find the cheapest plan at once: the search then rules out the rest
    problem = load_problem(next(p for p in suite_files() if p.stem == "04_hurdles"))
    problem.settings.max_expansions, problem.settings.time_limit = 1000, 600
    alone = NoScout(problem).run()
    assert alone["stats"]["expansions"] > SCOUT_AFTER * 1000, "the scouts must be sent for this test"
    result = Planner(problem).run()
    assert result["status"] == "found"
    assert result["stats"]["bound"] == 1.0 and "scout_weight" in result["stats"]
    assert result["message"].startswith("reached the goal in") and "stopped" not in result["message"]
    assert result["cost"] == pytest.approx(alone["cost"], abs=BATCH_F_WINDOW)


def test_a_scout_without_a_plan_leaves_the_budget_answer_as_it_was():
    problem = parse_problem(ex.problem((0, 0), (30, 10), [ex.box("a", 10, 3, 2, 2)], settings={"max_expansions": 25}))
    planner = Planner(problem)
    result = planner.run()
    assert planner.scouts_sent and result["status"] == "budget"
    alone = NoScout(problem).run()
    for key in ("status", "message", "cost", "segments", "end"):
        assert result[key] == alone[key]


class Recording(Planner):
    """Keeps each scout's weight, the cost it was to look below, and its answer."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.seen: list[tuple[float, float, dict]] = []

    def _step_scout(self, max_expansions):
        scout = self._scout
        assert scout is not None
        upper = scout.upper
        answer = super()._step_scout(max_expansions)
        if self._scout is not scout and scout.result is not None:
            self.seen.append((scout.settings.weight, upper, scout.result))
        return answer


def test_the_scouts_go_out_one_after_the_other_each_looking_below_the_plan_before():
    """A field where A* takes some 1 700 expansions and each scout under 100: with a limit of 1 300 both
    scouts go out, the second below the first's plan, and the cheaper plan answers."""
    problem = _field(1300, (50, 30))
    assert NoScout(problem).run()["status"] == "budget"
    planner = Recording(problem)
    result = planner.run()
    assert [weight for weight, _, _ in planner.seen] == [factor for factor, _ in SCOUTS]
    (_, first_upper, first), (_, second_upper, second) = planner.seen
    assert first_upper == float("inf") and first["status"] == "found"
    assert second_upper == first["cost"]
    assert second["status"] == "found" and second["cost"] < first["cost"], "weight 1.5 beats 10 on a 60 m field"
    assert result["status"] == "found" and result["cost"] == second["cost"]
    assert result["stats"]["scout_weight"] == SCOUTS[1][0]
    assert check_plan(problem, result) == []


def test_where_the_heuristic_is_far_below_the_cost_the_quick_scout_finds_the_plan(monkeypatch):
    """A maze's corridors: the heuristic charges a run per metre where only walks turn the corners. Weight
    1.5 needs some 32 000 expansions here, weight 10 under a hundred."""
    data = families.from_name("maze-s11020-001").data
    data["settings"] = dict(data.get("settings", {}), max_expansions=20_000, time_limit=600)
    problem = parse_problem(data)
    assert NoScout(problem).run()["status"] == "budget"
    result = Planner(problem).run()
    assert result["status"] == "found" and result["stats"]["scout_weight"] == SCOUTS[0][0]
    assert check_plan(problem, result) == []
    assert "settings.max_expansions" in result["message"] and result["stats"]["bound"] > 1.0
    monkeypatch.setattr(planner_module, "SCOUTS", ((1.5, 0.3),))  # a scout at 1.5 alone finds none
    assert Planner(problem).run()["status"] == "budget"


@pytest.mark.parametrize("max_expansions", [150, 3300])
def test_the_scout_takes_nothing_from_the_searchs_own_expansions(max_expansions):
    """A search that ends on its own within max_expansions still does, whatever the scout spent."""
    if max_expansions < 1000:
        problem = parse_problem(ex.problem((0, 0), (8, 0), [ex.box("u", 4, 0, 0.3, 4.0, height=2.0)]))
    else:
        problem = _field(max_expansions)
    problem.settings.max_expansions = max_expansions
    problem.settings.time_limit = 600
    alone = NoScout(problem).run()
    planner = Planner(problem)
    result = planner.run()
    if alone["stats"]["expansions"] > SCOUT_AFTER * max_expansions:
        assert planner.scouts_sent
    for key in ("status", "cost", "segments"):
        assert result[key] == alone[key]


@pytest.mark.parametrize("name, weight, max_expansions", [("field", 1.1, 2000), ("05_carts", 2.0, 500)])
def test_a_weighted_search_answers_within_its_weight_after_a_scout(name, weight, max_expansions):
    """Once the queue's least g + w h reaches the scout's cost, the scout's plan is within the weight."""
    if name == "field":
        problem = _field(max_expansions)
    else:
        problem = load_problem(next(p for p in suite_files() if p.stem == name))
        problem.settings.max_expansions, problem.settings.time_limit = max_expansions, 600
    problem.settings.weight = weight
    planner = Planner(problem)
    result = planner.run()
    assert planner.scouts_sent and result["status"] == "found"
    assert "stopped" not in result["message"]
    assert check_plan(problem, result) == []
    assert result["stats"]["bound"] <= weight + 1e-9
    problem.settings.weight, problem.settings.max_expansions = 1.0, 10**6
    cheapest = NoScout(problem).run()["cost"]
    assert result["cost"] <= weight * cheapest + BATCH_F_WINDOW


def test_progress_counts_the_scouts_expansions_and_cancel_stops_it():
    problem = _field(1500)
    seen = []
    planner = Planner(problem, progress=seen.append)
    while planner.step(50) is None and planner._scout is None:
        pass
    assert planner._scout is not None
    before = seen[-1]["expansions"]
    planner.step(50)
    assert seen[-1]["expansions"] > before

    cancelling = []
    planner = Planner(problem, cancel=lambda: bool(cancelling))
    while planner.step(50) is None and planner._scout is None:
        pass
    cancelling.append(True)
    result = planner.step(50)
    assert result is not None and result["status"] == "cancelled"


def test_seed_mode_never_scouts():
    planner = SeedPlanner(_field(100))
    result = planner.run()
    assert planner.expansions > SCOUT_AFTER * 100, "past where a search sends a scout"
    assert not planner.scouts_sent and "scout_weight" not in result["stats"]
