"""Goals walled off by static obstacles answer no_path at once, and open ones are never called walled off."""

import numpy as np
import pytest

from motion_planner import fuzz
from motion_planner import planner as planner_module
from motion_planner.examples import box, problem
from motion_planner.geometry import ObstacleSet
from motion_planner.planner import plan
from motion_planner.problem import parse_problem
from motion_planner.reachability import walled_off


def _pen(size, gap=0.0, t=0.2, at=(10.0, 0.0)):
    """Four walls round ``at``; the west one with a gap of ``gap`` m in its middle (0: closed)."""
    cx, cy = at
    h = size / 2
    walls = [box("north", cx, cy + h, size + t, t, height=2), box("south", cx, cy - h, size + t, t, height=2),
             box("east", cx + h, cy, t, size + t, height=2)]
    if gap:
        piece = (size - gap) / 2
        walls += [box("west_a", cx - h, cy + (gap + piece) / 2, t, piece, height=2),
                  box("west_b", cx - h, cy - (gap + piece) / 2, t, piece, height=2)]
    else:
        walls.append(box("west", cx - h, cy, t, size + t, height=2))
    return walls


@pytest.mark.parametrize("bounds", [None, (-5, -10, 20, 10)])
@pytest.mark.parametrize("size, gap", [(3.0, 0.0), (1.4, 0.0), (4.0, 0.5), (8.0, 0.52)])
def test_a_goal_penned_in_answers_no_path_with_the_reason_at_once(size, gap, bounds):
    result = plan(parse_problem(problem((0, 0), (10, 0), _pen(size, gap), bounds=bounds)))
    assert result["status"] == "no_path"
    assert result["stats"]["expansions"] == 0
    assert "wall it off" in result["message"] and "0.6 m" in result["message"]


def test_a_gap_a_little_wider_than_the_disk_is_walked_through():
    parsed = parse_problem(problem((0, 0), (10, 0), _pen(4.0, 0.64)))
    assert not walled_off(parsed, ObstacleSet(parsed.obstacles))
    result = plan(parsed)
    assert result["status"] == "found"


def test_bounds_closer_than_the_disk_to_a_wall_close_the_way_round_it():
    wall = [box("wall", 5, 0, 0.3, 7.5, height=2)]
    open_way = parse_problem(problem((0, 0), (10, 0), wall, bounds=(-2, -4.5, 12, 4.5)))
    closed = parse_problem(problem((0, 0), (10, 0), wall, bounds=(-2, -4.2, 12, 4.2)))
    assert not walled_off(open_way, ObstacleSet(open_way.obstacles))
    assert walled_off(closed, ObstacleSet(closed.obstacles))


@pytest.mark.parametrize("seed", [21, 22])
def test_never_walled_off_where_the_search_finds_a_way(seed, monkeypatch):
    """On random problems with walls: wherever the search without the proof finds a plan, the proof
    must not have said there is none."""
    monkeypatch.setattr(planner_module, "walled_off", lambda problem, blocking: False)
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
            assert not walled_off(parsed, ObstacleSet([o for o in parsed.obstacles if o.track is None]))
    assert checked >= 5
