"""Root paths of motions: the contract's formulas (formats.md, "motions") written out independently and
compared with trajectory.py on seeded random clips, plus the sampling guarantees the checker relies on."""

import math

import numpy as np
import pytest

from motion_planner import trajectory
from motion_planner.problem import Motion, RootPath


def random_motion(rng, turn_mode="spread", airborne=False):
    n = int(rng.integers(2, 30))
    duration = float(rng.uniform(0.3, 3.0))
    times = np.sort(rng.uniform(0.0, duration, n))
    times[0], times[-1] = 0.0, duration
    times = np.unique(times)
    forward = np.concatenate([[0.0], np.cumsum(rng.uniform(-0.05, 0.3, len(times) - 1))])
    left = np.concatenate([[0.0], np.cumsum(rng.normal(0, 0.08, len(times) - 1))])
    turn = np.concatenate([[0.0], np.cumsum(rng.normal(0, 8.0, len(times) - 1))])
    flight = tuple(sorted(rng.uniform(0.05, 0.95, 2) * duration)) if airborne else None
    return Motion(
        name="m",
        duration=duration,
        cost=1.0,
        root=RootPath(times, forward, left, turn),
        speeds=[1.0],
        turns=[-40.0, 0.0, 25.0],
        turn_range=(-40.0, 25.0, 0.0),
        turn_mode=turn_mode,
        airborne=flight,
    )


def rot(a_deg, x, y):
    a = math.radians(a_deg)
    return math.cos(a) * x - math.sin(a) * y, math.sin(a) * x + math.cos(a) * y


def contract_world_samples(motion, turn, p0, h0):
    """World root (x, y, heading) at the clip's own samples, by the contract's sum, one sample at a time."""
    root, d = motion.root, motion.duration
    x, y = [p0[0]], [p0[1]]
    for i in range(len(root.times) - 1):
        df, dl = root.forward[i + 1] - root.forward[i], root.left[i + 1] - root.left[i]
        if motion.turn_mode == "spread":
            dx, dy = rot(h0 + turn * (root.times[i] + root.times[i + 1]) / (2 * d), df, dl)
        else:
            dx, dy = rot(h0, df, dl)
        x.append(x[-1] + dx)
        y.append(y[-1] + dy)
    spread = turn * root.times / d if motion.turn_mode == "spread" else 0.0
    return np.array(x), np.array(y), h0 + root.turn + spread


def test_rotate_and_segment_heading_by_hand():
    assert trajectory.rotate(1.0, 0.0, 90.0) == pytest.approx((0.0, 1.0))
    assert trajectory.rotate(2.0, 1.0, 180.0) == pytest.approx((-2.0, -1.0))
    assert trajectory.rotate(1.0, 1.0, -45.0) == pytest.approx((math.sqrt(2.0), 0.0))
    start = random_motion(np.random.default_rng(0), "start")
    spread = random_motion(np.random.default_rng(0), "spread")
    assert trajectory.segment_heading(100.0, start, -30.0) == 70.0  # a start turn pivots first
    assert trajectory.segment_heading(100.0, spread, -30.0) == 100.0  # a spread turn does not


@pytest.mark.parametrize("mode", ["start", "spread"])
def test_world_path_follows_the_contract_formula(mode):
    rng = np.random.default_rng(40 if mode == "start" else 41)
    for _ in range(25):
        motion = random_motion(rng, mode)
        turn, p0, h0 = float(rng.uniform(-60, 60)), rng.uniform(-10, 10, 2), float(rng.uniform(-400, 400))
        heading = trajectory.segment_heading(h0, motion, turn)  # the segment's recorded heading
        ex, ey, eh = contract_world_samples(motion, turn, p0, heading)
        x, y, h = trajectory.world_path(motion, turn, p0, heading, motion.root.times)
        assert np.allclose(x, ex, atol=1e-9) and np.allclose(y, ey, atol=1e-9) and np.allclose(h, eh, atol=1e-9)
        # between samples: linear in clip time
        i = int(rng.integers(0, len(motion.root.times) - 1))
        u = float(rng.uniform())
        tau = motion.root.times[i] + u * (motion.root.times[i + 1] - motion.root.times[i])
        mx, my, _ = trajectory.world_path(motion, turn, p0, heading, [tau])
        assert mx[0] == pytest.approx(ex[i] + u * (ex[i + 1] - ex[i]), abs=1e-9)
        assert my[0] == pytest.approx(ey[i] + u * (ey[i + 1] - ey[i]), abs=1e-9)
        # the world path is the local path turned by the heading and moved to the start
        tau = rng.uniform(0, motion.duration, 50)
        f, l, dh = trajectory.local_path(motion, turn, tau)
        x, y, h = trajectory.world_path(motion, turn, p0, heading, tau)
        c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
        assert np.allclose(x, p0[0] + c * f - s * l) and np.allclose(y, p0[1] + s * f + c * l)
        assert np.allclose(h, heading + dh)


def test_local_path_starts_at_rest_clamps_clip_time_and_ignores_a_start_turn():
    rng = np.random.default_rng(42)
    motion = random_motion(rng, "spread")
    f, l, h = trajectory.local_path(motion, 30.0, [-1.0, 0.0, motion.duration, motion.duration + 5.0])
    assert (f[0], l[0], h[0]) == (0.0, 0.0, 0.0) and (f[1], l[1], h[1]) == (0.0, 0.0, 0.0)
    assert (f[3], l[3], h[3]) == (f[2], l[2], h[2])
    assert h[2] == pytest.approx(motion.root.turn[-1] + 30.0)
    start = random_motion(rng, "start")
    assert np.array_equal(
        np.c_[trajectory.local_path(start, 45.0, start.root.times)],
        np.c_[start.root.forward, start.root.left, start.root.turn],
    )


def test_path_length_adds_up_over_sub_ranges_and_is_the_same_for_every_turn():
    rng = np.random.default_rng(43)
    for _ in range(30):
        motion = random_motion(rng, "spread")
        whole = trajectory.path_length(motion)
        root = motion.root
        assert whole == pytest.approx(np.sum(np.hypot(np.diff(root.forward), np.diff(root.left))))
        cuts = np.sort(rng.uniform(0, motion.duration, 4))
        edges = np.concatenate([[0.0], cuts, [motion.duration]])
        parts = [trajectory.path_length(motion, a, b) for a, b in zip(edges[:-1], edges[1:])]
        assert sum(parts) == pytest.approx(whole, rel=1e-12, abs=1e-12)
        assert trajectory.path_length(motion, -3.0, motion.duration + 3.0) == pytest.approx(whole)
        assert trajectory.path_length(motion, cuts[1], cuts[1]) == 0.0
        for turn in motion.turns:  # an arc is the same path, bent: its length is unchanged
            x, y, _ = trajectory.world_path(motion, turn, (1.0, 2.0), 33.0, root.times)
            assert np.sum(np.hypot(np.diff(x), np.diff(y))) == pytest.approx(whole, rel=1e-12)


def test_peak_speed_by_hand():
    root = RootPath(
        np.array([0.0, 0.5, 1.0, 2.0]), np.array([0.0, 0.5, 2.0, 2.0]), np.array([0.0, 0.0, 2.0, 2.0]), np.zeros(4)
    )
    motion = Motion("m", 2.0, 1.0, root, [1.0], [0.0], (0.0, 0.0, 0.0))
    assert trajectory.peak_speed(motion) == pytest.approx(math.hypot(1.5, 2.0) / 0.5)
    assert trajectory.path_length(motion) == pytest.approx(0.5 + 2.5)
    assert trajectory.path_length(motion, 0.25, 0.75) == pytest.approx(0.25 + 0.25 * 5.0)


@pytest.mark.parametrize("seed", [44, 45])
def test_sample_times_respect_both_bounds_include_the_ends_and_the_flight(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        motion = random_motion(rng, "spread", airborne=bool(rng.integers(0, 2)))
        max_m, max_s = float(rng.uniform(0.05, 1.0)), float(rng.choice([math.inf, rng.uniform(0.02, 0.5)]))
        tau = trajectory.sample_times(motion, max_m, max_s)
        assert tau[0] == 0.0 and tau[-1] == motion.duration
        assert (np.diff(tau) > 0).all()
        speed = trajectory.peak_speed(motion)
        step = min(max_s, max_m / speed if speed > 0 else math.inf, motion.duration)
        assert np.diff(tau).max() <= step + 1e-9
        # no root piece moves farther than max_m between neighbouring samples
        f, l, _ = trajectory.local_path(motion, 0.0, tau)
        assert np.hypot(np.diff(f), np.diff(l)).max() <= max_m + 1e-9
        if motion.airborne is not None:
            assert np.isin(motion.airborne, tau).all()
        else:  # the even spacing uses no more samples than the bounds need
            assert len(tau) == max(1, math.ceil(motion.duration / step - 1e-9)) + 1


@pytest.mark.parametrize("mode", ["start", "spread"])
def test_sample_times_with_bends_leave_every_root_sample_near_its_chord(mode):
    rng = np.random.default_rng(46 if mode == "start" else 47)
    tolerance = 0.01
    added = 0
    for _ in range(40):
        motion = random_motion(rng, mode)
        plain = trajectory.sample_times(motion, 1.0)
        tau = trajectory.sample_times(motion, 1.0, bend_tolerance=tolerance)
        assert np.isin(plain, tau).all()
        assert np.isin(tau, np.union1d(plain, motion.root.times)).all(), "only the clip's own samples are added"
        added += len(tau) - len(plain)
        inner = motion.root.times[(motion.root.times > 0) & (motion.root.times < motion.duration)]
        after = np.searchsorted(tau, inner)
        keep = ~np.isin(inner, tau)
        inner, after = inner[keep], after[keep]
        for turn in motion.turns if mode == "spread" else [0.0]:
            f, l, _ = trajectory.local_path(motion, turn, tau)
            fi, li, _ = trajectory.local_path(motion, turn, inner)
            for k in range(len(inner)):
                a = np.array([f[after[k] - 1], l[after[k] - 1]])
                b = np.array([f[after[k]], l[after[k]]])
                p = np.array([fi[k], li[k]])
                ab = b - a
                u = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
                assert np.linalg.norm(p - (a + u * ab)) <= tolerance + 1e-12
    assert added > 20  # the random clips do bend: the guarantee was tested where it matters
