"""The search's queue: integer keys that order as (f's bucket, -g, distance, id) tuples, and far states
kept in arrays until the heap nears them, without changing what is expanded when."""

import heapq
from types import SimpleNamespace

import numpy as np
import pytest

from motion_planner import examples as ex
from motion_planner import planner as planner_module
from motion_planner.bench import suite_files
from motion_planner.planner import BATCH_F_WINDOW, BUCKET, Planner, _key_f, _queue_keys
from motion_planner.problem import load_problem, parse_problem


def test_keys_order_as_the_tuples_do_with_ties_and_zeros():
    rng = np.random.default_rng(5)
    n = 3000
    f = rng.choice([0.0, 1.5, 2.25, 7.0, 1e6], n) + rng.choice([0.0, 1e-12, -1e-12, 0.001, 0.002, 0.25], n)
    f = np.maximum(f, 0.0)
    g = rng.choice([0.0, 0.1 + 0.2, 0.3, 2.0, 1e5], n)
    distance = rng.choice([0.0, 0.5, 3.0, np.inf], n)
    ids = rng.permutation(n)
    keys = _queue_keys(f, g, distance, ids)
    # buckets of 0.0025 centred on its multiples: 1.5 - 1e-12, 1.5 and 1.501 are equals, 1.502 is not
    bucket = np.round(f / BUCKET).tolist()
    tuples = list(zip(bucket, (-g).tolist(), distance.tolist(), ids.tolist()))
    assert sorted(range(n), key=keys.__getitem__) == sorted(range(n), key=tuples.__getitem__)
    floors = np.array([_key_f(k) for k in keys])
    assert np.all(floors <= f) and np.all(f < floors + BUCKET)
    assert len(set(bucket)) > 10 and len(set((b, -x) for b, x in zip(bucket, g))) < n / 10  # ties to break


def _run(problem):
    planner = Planner(problem)
    far_seen = 0
    while (result := planner.step(256)) is None:
        far_seen = max(far_seen, planner._far_count)
    del result["stats"]["seconds"]
    return result, far_seen


@pytest.mark.parametrize(
    "name, near_share",
    [(n, None) for n in ("07_maze", "08_field_40m", "05_carts", "field_80m")] + [("08_field_40m", 0.0)],
)
def test_far_states_change_nothing_that_is_expanded(monkeypatch, name, near_share):
    if name == "field_80m":
        problem = parse_problem(ex.problem((0, 0), (80, 24)))
    else:
        problem = load_problem(next(p for p in suite_files() if p.stem == name))
    if near_share is not None:  # the far arrays begin right at the window's end
        monkeypatch.setattr(planner_module, "NEAR_SHARE", near_share)
    split, far_seen = _run(problem)
    assert far_seen > 0, "some states must wait in the far arrays for this test"
    monkeypatch.setattr(planner_module, "NEAR_SHARE", np.inf)
    whole, far_seen = _run(problem)
    assert far_seen == 0
    assert split == whole


def _heap(f, g, **planner):
    """What Planner's queue methods read, for states with these f and g: the heap and the states."""
    open_ = _queue_keys(f, g, np.ones(len(f)), np.arange(len(f)))
    heapq.heapify(open_)
    return SimpleNamespace(open=open_, states=SimpleNamespace(g=g, estimate=f - g), **planner)


@pytest.mark.parametrize("least", [0.0, 0.0004, 1.5, 7.0012, 123.4567])
def test_a_batch_spans_less_than_the_window_from_the_least(least):
    """A batch is the least f's bucket and the next three, whatever bucket that is (the first, at 0, is
    half as wide): no state popped with it has an f BATCH_F_WINDOW or more above it."""
    rng = np.random.default_rng(int(least * 1e4))
    n = 2000
    f = least + rng.uniform(0.0, 3 * BATCH_F_WINDOW, n)
    f[0] = least
    g = rng.uniform(0.0, 50.0, n)
    queue = _heap(f, g, _dive_bucket=-1, _deepest=np.inf, dive_step=0.5)
    popped = Planner._pop_batch(queue, n)
    index = np.floor(f / BUCKET + 0.5)  # the least's bucket and the next three
    assert sorted(popped.tolist()) == np.nonzero(index <= index[0] + 3)[0].tolist()
    assert f[popped].max() < least + BATCH_F_WINDOW


@pytest.mark.parametrize("record, same_bucket", [(True, True), (False, True), (True, False)])
def test_a_dive_takes_the_least_buckets_deepest_where_they_are_deeper_than_any_before(record, same_bucket):
    """A batch of the least bucket's states within dive_step of its deepest, where the last batch began
    in the same bucket and that deepest state is deeper than any popped before; else the whole window."""
    rng = np.random.default_rng(3)
    n = 2000
    f = 10.0 + rng.uniform(0.0, 3 * BATCH_F_WINDOW, n)
    g = rng.uniform(0.0, 9.0, n)
    index = np.floor(f / BUCKET + 0.5)
    head = index == index.min()
    deepest = g[head].max()
    before = deepest - 1.0 if record else deepest + 1.0
    queue = _heap(f, g, _dive_bucket=int(index.min()) if same_bucket else -1, _deepest=before, dive_step=0.5)
    popped = Planner._pop_batch(queue, n)
    expected = head & (g >= deepest - 0.5) if record and same_bucket else index <= index.min() + 3
    assert sorted(popped.tolist()) == np.nonzero(expected)[0].tolist()
    assert 1 < len(popped) < n
    assert queue._deepest == max(before, g[popped].max()) and queue._dive_bucket == index.min()


def test_the_least_queued_f_is_its_head_buckets_least_or_else_a_floor_below_it():
    rng = np.random.default_rng(8)
    n = 5000
    f = 42.0 + rng.uniform(0.0, 0.05, n)
    g = rng.uniform(0.0, 40.0, n)
    queue = _heap(f, g)
    assert Planner._least_queued_f(queue, most=n) == pytest.approx(f.min(), abs=1e-12)
    floor = Planner._least_queued_f(queue, most=10)  # more of the head's bucket queued than it looks through
    assert floor == _key_f(queue.open[0]) and f.min() - BUCKET < floor <= f.min()
