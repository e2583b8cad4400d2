"""The search's queue: integer keys that order as (f, -g, distance, id) tuples, and far states kept in
arrays until the heap nears them, without changing what is expanded when."""

import numpy as np
import pytest

from motion_planner import examples as ex
from motion_planner import planner as planner_module
from motion_planner.bench import suite_files
from motion_planner.planner import Planner, _key_f, _queue_keys
from motion_planner.problem import load_problem, parse_problem


def test_keys_order_as_the_tuples_do_with_ties_and_zeros():
    rng = np.random.default_rng(5)
    n = 3000
    f = rng.choice([0.0, 1.5, 2.25, 7.0, 1e6], n) + rng.choice([0.0, 1e-12, 0.25], n)
    g = rng.choice([0.0, 0.1 + 0.2, 0.3, 2.0, 1e5], n)
    distance = rng.choice([0.0, 0.5, 3.0, np.inf], n)
    ids = rng.permutation(n)
    keys = _queue_keys(f, g, distance, ids)
    tuples = list(zip(f.tolist(), (-g).tolist(), distance.tolist(), ids.tolist()))
    assert sorted(range(n), key=keys.__getitem__) == sorted(range(n), key=tuples.__getitem__)
    assert all(_key_f(k) == fk for k, fk in zip(keys, f.tolist()))


def _run(problem):
    planner = Planner(problem)
    far_seen = 0
    while (result := planner.step(256)) is None:
        far_seen = max(far_seen, planner._far_count)
    del result["stats"]["seconds"]
    return result, far_seen


@pytest.mark.parametrize("name", ["07_maze", "08_field_40m", "05_carts", "field_80m"])
def test_far_states_change_nothing_that_is_expanded(monkeypatch, name):
    if name == "field_80m":
        problem = parse_problem(ex.problem((0, 0), (80, 24)))
    else:
        problem = load_problem(next(p for p in suite_files() if p.stem == name))
    split, far_seen = _run(problem)
    assert far_seen > 0, "some states must wait in the far arrays for this test"
    monkeypatch.setattr(planner_module, "NEAR_SHARE", np.inf)
    whole, far_seen = _run(problem)
    assert far_seen == 0
    assert split == whole
