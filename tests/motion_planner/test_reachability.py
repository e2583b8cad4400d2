"""Goals walled off by static obstacles answer no_path at once, and open ones are never called walled off."""

import numpy as np
import pytest

from motion_planner import fuzz
from motion_planner import planner as planner_module
from motion_planner.examples import box, problem
from motion_planner.geometry import ObstacleSet
from motion_planner.planner import plan
from motion_planner.problem import parse_problem
from motion_planner.reachability import ClearanceGrid, walled_off


def _walled_off(parsed):
    return walled_off(parsed, ClearanceGrid(parsed, [ObstacleSet([o for o in parsed.obstacles if o.track is None])]))


def _pen(size, gap=0.0, t=0.2, at=(10.0, 0.0)):
    """Four walls round ``at``; the west one with a gap of ``gap`` m in its middle (0: closed)."""
    cx, cy = at
    h = size / 2
    walls = [
        box("north", cx, cy + h, size + t, t, height=2),
        box("south", cx, cy - h, size + t, t, height=2),
        box("east", cx + h, cy, t, size + t, height=2),
    ]
    if gap:
        piece = (size - gap) / 2
        walls += [
            box("west_a", cx - h, cy + (gap + piece) / 2, t, piece, height=2),
            box("west_b", cx - h, cy - (gap + piece) / 2, t, piece, height=2),
        ]
    else:
        walls.append(box("west", cx - h, cy, t, size + t, height=2))
    return walls


@pytest.mark.parametrize("bounds", [None, (-5, -10, 20, 10)])
@pytest.mark.parametrize("size, gap", [(3.0, 0.0), (1.4, 0.0), (4.0, 0.5), (8.0, 0.52)])
def test_a_goal_penned_in_answers_no_path_with_the_reason_at_once(size, gap, bounds):
    result = plan(parse_problem(problem((0, 0), (10, 0), _pen(size, gap), bounds=bounds)))
    assert result["status"] == "no_path"
    assert result["stats"]["expansions"] <= planner_module.WALLS_CHECKED_AFTER + planner_module.BATCH
    assert "wall it off" in result["message"] and "0.6 m" in result["message"]


def test_a_gap_a_little_wider_than_the_disk_is_walked_through():
    parsed = parse_problem(problem((0, 0), (10, 0), _pen(4.0, 0.64)))
    assert not _walled_off(parsed)
    result = plan(parsed)
    assert result["status"] == "found"


def test_bounds_closer_than_the_disk_to_a_wall_close_the_way_round_it():
    wall = [box("wall", 5, 0, 0.3, 7.5, height=2)]
    open_way = parse_problem(problem((0, 0), (10, 0), wall, bounds=(-2, -4.5, 12, 4.5)))
    closed = parse_problem(problem((0, 0), (10, 0), wall, bounds=(-2, -4.2, 12, 4.2)))
    assert not _walled_off(open_way)
    assert _walled_off(closed)


@pytest.mark.parametrize("seed", [21, 22])
def test_never_walled_off_where_the_search_finds_a_way(seed, monkeypatch):
    """On random problems with walls: wherever the search without the proof finds a plan, the proof
    must not have said there is none."""
    monkeypatch.setattr(planner_module, "walled_off", lambda problem, grid: False)
    checked = 0
    rng = np.random.default_rng(seed)
    for index in range(40):
        data = fuzz.random_problem(seed, index, max_expansions=3000)
        gx, gy = data["goal"]["position"]
        size = float(rng.uniform(2.0, 4.0))
        pen = _pen(size, gap=float(rng.uniform(0.4, 1.2)), at=(gx, gy))
        data["obstacles"] = [o for o in data["obstacles"] if "track" in o] + pen
        parsed = parse_problem(data)
        result = planner_module.plan(parsed)
        if result["status"] == "found":
            checked += 1
            assert not _walled_off(parsed)
    assert checked >= 5


def test_hurdles_wider_than_any_jump_carries_the_disk_answer_no_path_naming_the_jumps():
    """The demo jump is airborne for 1.25 m of its path: a 0.3 m hurdle needs 0.3 + 0.6 m, a 1 m one 1.6 m."""

    def hurdles(width):
        return problem((0, 0), (12, 0), [box("hurdle", 6, 0, width, 3.0, height=0.4)], bounds=(-2, -1.5, 14, 1.5))

    result = plan(parse_problem(hurdles(1.0)))
    assert result["status"] == "no_path" and result["stats"]["expansions"] == 0
    assert "jump" in result["message"] and "wall" not in result["message"]
    assert plan(parse_problem(hurdles(0.3)))["status"] == "found"
