"""Search-state arrays and the duplicate-detection lattice: codes map to slots one to one, through
probing collisions and table growth, on seeded random code sets."""

import json
import math

import numpy as np
import pytest

from motion_planner.lattice import FIELDS, Lattice, States


def insert_in_batches(lattice, codes, rng):
    """Slots of ``codes`` (distinct), given to the lattice in random batches; the code -> slot map seen."""
    seen = {}
    cuts = np.sort(rng.choice(np.arange(1, len(codes)), size=min(12, len(codes) - 1), replace=False))
    for batch in np.split(codes, cuts):
        for code, slot in zip(batch.tolist(), lattice.slots(batch).tolist()):
            seen[code] = slot
    return seen


def colliding_codes(lattice, count, rng):
    """``count`` distinct codes that all hash to one home place at the lattice's current size."""
    pool = np.unique(rng.integers(0, 1 << 40, 200_000))
    homes = lattice._home(pool)
    home = np.bincount(homes).argmax()
    chosen = pool[homes == home]
    assert len(chosen) >= count
    return chosen[:count]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_same_code_same_slot_and_distinct_codes_never_merge(seed):
    rng = np.random.default_rng(seed)
    lattice = Lattice(bits=4)  # 16 places: growth and probing happen many times over
    codes = np.unique(rng.integers(0, 1 << 62, 3000))
    rng.shuffle(codes)
    seen = insert_in_batches(lattice, codes, rng)
    slots = np.array([seen[c] for c in codes.tolist()])
    assert sorted(slots.tolist()) == list(range(len(codes))), "slots are 0.. used - 1, one per distinct code"
    assert lattice.used == len(codes)
    # asking again, in any order and mixed with new codes, gives the same slots and adds only the new ones
    order = rng.permutation(len(codes))
    fresh = np.setdiff1d(rng.integers(0, 1 << 62, 500), codes)
    again = lattice.slots(np.concatenate([codes[order], fresh]))
    assert np.array_equal(again[: len(codes)], slots[order])
    assert sorted(again[len(codes) :].tolist()) == list(range(len(codes), len(codes) + len(fresh)))
    assert lattice.used == len(codes) + len(fresh)
    assert 2 * lattice.used <= len(lattice.keys), "the table stays at most half full"


def test_codes_sharing_a_home_place_get_their_own_slots():
    rng = np.random.default_rng(4)
    lattice = Lattice(bits=10)
    codes = colliding_codes(lattice, 40, rng)
    slots = lattice.slots(codes)  # one batch: they all contend for the same first place
    assert len(set(slots.tolist())) == 40
    more = colliding_codes(Lattice(bits=10), 80, np.random.default_rng(5))
    more = np.setdiff1d(more, codes)
    first, second = lattice.slots(more), lattice.slots(codes)
    assert len(set(first.tolist()) | set(slots.tolist())) == 40 + len(more)
    assert np.array_equal(second, slots)


def test_new_slots_start_unclaimed_and_growth_keeps_every_entry():
    rng = np.random.default_rng(6)
    lattice = Lattice(bits=4)
    first = np.unique(rng.integers(0, 1 << 50, 6))
    slots = lattice.slots(first)
    assert np.all(np.isinf(lattice.best_f[slots])) and np.all(lattice.best_id[slots] == -1)
    lattice.best_f[slots] = np.arange(len(slots)) * 1.5
    lattice.best_id[slots] = 100 + np.arange(len(slots))
    bits = lattice.bits
    later = np.setdiff1d(rng.integers(0, 1 << 50, 5000), first)
    lattice.slots(later)
    assert lattice.bits > bits + 5, "the table grew"
    assert np.array_equal(lattice.slots(first), slots)
    assert np.array_equal(lattice.best_f[slots], np.arange(len(slots)) * 1.5)
    assert np.array_equal(lattice.best_id[slots], 100 + np.arange(len(slots)))
    assert len(lattice.best_f) >= lattice.used and len(lattice.best_id) >= lattice.used
    stored = np.sort(lattice.keys[lattice.keys != Lattice.EMPTY])
    assert np.array_equal(stored, np.sort(np.concatenate([first, later])))


def test_zero_and_the_largest_codes_are_ordinary_codes():
    lattice = Lattice(bits=4)
    edge = np.array([0, 1, (1 << 63) - 1, (1 << 63) - 2], np.int64)
    slots = lattice.slots(edge)
    assert sorted(slots.tolist()) == [0, 1, 2, 3]
    assert np.array_equal(lattice.slots(edge[::-1]), slots[::-1])
    assert lattice.slots(np.array([], np.int64)).shape == (0,)
    assert lattice.used == 4


def random_fields(rng, n):
    out = {}
    for name, dtype in FIELDS:
        out[name] = rng.integers(-5, 10_000, n) if dtype == np.int64 else rng.normal(0, 100, n)
    return out


def test_states_extend_and_add_round_trip_through_growth():
    rng = np.random.default_rng(7)
    states = States(capacity=4)
    expected = {name: [] for name, _ in FIELDS}
    for step in range(30):
        if step % 3 == 0:
            values = {name: v[0] for name, v in random_fields(rng, 1).items()}
            index = states.add(**values)
            assert index == len(expected["x"])
            for name in expected:
                expected[name].append(values[name])
        else:
            n = int(rng.integers(1, 40))
            arrays = random_fields(rng, n)
            ids = states.extend(**arrays)
            assert np.array_equal(ids, np.arange(len(expected["x"]), len(expected["x"]) + n))
            for name in expected:
                expected[name].extend(arrays[name].tolist())
    assert states.count == len(expected["x"]) > 4
    for name, dtype in FIELDS:
        stored = getattr(states, name)
        assert stored.dtype == dtype
        assert np.array_equal(stored[: states.count], np.asarray(expected[name], dtype)), name


def test_states_fields_left_out_are_minus_one_and_scalars_broadcast():
    states = States(capacity=2)
    first = states.add(x=1.5, y=-2.0)
    ids = states.extend(x=np.array([3.0, 4.0, 5.0]), motion=7)
    assert first == 0 and ids.tolist() == [1, 2, 3]
    assert states.x[:4].tolist() == [1.5, 3.0, 4.0, 5.0]
    assert states.y[0] == -2.0 and states.y[1:4].tolist() == [-1.0, -1.0, -1.0]
    assert states.motion[:4].tolist() == [-1, 7, 7, 7]
    assert states.parent[:4].tolist() == [-1, -1, -1, -1]


def _moved(data, dx, dy, turn):
    """The problem moved by (dx, dy) and turned by ``turn`` degrees about the origin, as a whole."""
    import copy

    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))

    def at(p):
        return [c * p[0] - s * p[1] + dx, s * p[0] + c * p[1] + dy]

    out = copy.deepcopy(data)
    out["character"]["position"] = at(out["character"]["position"])
    out["character"]["heading"] += turn
    out["goal"]["position"] = at(out["goal"]["position"])
    for obstacle in out.get("obstacles", []):
        obstacle["center"] = at(obstacle["center"])
        obstacle["angle"] = obstacle.get("angle", 0.0) + turn
    out.pop("bounds", None)
    return out


@pytest.mark.parametrize("name", ["01_open_field", "03_slalom", "08_field_40m"])
def test_a_problem_moved_or_turned_as_a_whole_is_planned_alike(name):
    """The lattice is laid out in the start's frame: moving the scene, or turning it, changes no plan cost."""
    from paths import REPO_ROOT

    from motion_planner.planner import plan
    from motion_planner.problem import parse_problem

    data = json.loads((REPO_ROOT / "motion_planner" / "benchmarks" / f"{name}.json").read_text())
    data.pop("bounds", None)
    costs = [
        plan(parse_problem(_moved(data, dx, dy, turn)))["cost"]
        for dx, dy, turn in ((0.0, 0.0, 0.0), (1.0e5, -2.0e5, 0.0), (37.5, -12.25, 33.0), (-4.0, 9.0, 211.0))
    ]
    assert costs == pytest.approx([costs[0]] * 4, abs=1e-6)
