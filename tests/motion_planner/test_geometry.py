"""Obstacle geometry: rectangle distances against brute force, moving poses against hand-computed
values, and the bounds the planner relies on (swept circle, track bend, max speed) on seeded random tracks."""

import math
import warnings

import numpy as np
import pytest

from motion_planner.geometry import (
    ObstacleSet,
    RectCells,
    TrackTable,
    disk_outside_bounds,
    rect_distance,
    rect_excess,
    rect_signed_distance,
    rects_hit,
)
from motion_planner.problem import Obstacle, Track


def random_rects(rng, n):
    return (
        rng.uniform(-5, 5, n),
        rng.uniform(-5, 5, n),
        rng.uniform(-360, 360, n),
        rng.uniform(0.05, 3.0, n),
        rng.uniform(0.05, 3.0, n),
    )


def rect_world(cx, cy, angle, lx, ly):
    """World coordinates of points given in a rectangle's own frame."""
    a = math.radians(angle)
    return cx + math.cos(a) * lx - math.sin(a) * ly, cy + math.sin(a) * lx + math.cos(a) * ly


def corners(cx, cy, angle, hx, hy):
    return np.array([rect_world(cx, cy, angle, sx * hx, sy * hy) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def inside_polygon(px, py, polygon):
    """Strictly inside a convex counter-clockwise polygon, by edge cross products (independent of rect_excess)."""
    inside = np.ones(np.shape(px), bool)
    for (ax, ay), (bx, by) in zip(polygon, np.roll(polygon, -1, axis=0)):
        inside &= (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 0
    return inside


def test_rect_distance_matches_brute_force_sampling_of_the_rectangle():
    rng = np.random.default_rng(11)
    n_grid = 121
    for cx, cy, angle, hx, hy in zip(*random_rects(rng, 40)):
        u = np.linspace(-1, 1, n_grid)
        lx, ly = np.meshgrid(u * hx, u * hy)
        sx, sy = rect_world(cx, cy, angle, lx.ravel(), ly.ravel())
        px, py = cx + rng.uniform(-8, 8, 60), cy + rng.uniform(-8, 8, 60)
        brute = np.min(np.hypot(px[:, None] - sx[None], py[:, None] - sy[None]), axis=1)
        exact = rect_distance(px, py, cx, cy, angle, hx, hy)
        cell = math.hypot(2 * hx, 2 * hy) / (n_grid - 1)
        assert (exact <= brute + 1e-9).all(), "no sample of the rectangle is nearer than its distance"
        assert (brute - exact <= cell / 2 + 1e-9).all(), "the nearest sample is within half a cell of it"
        polygon = corners(cx, cy, angle, hx, hy)
        inside = inside_polygon(px, py, polygon)
        assert (exact[inside] == 0).all()
        assert (exact[~inside] >= 0).all()


def test_rect_distance_by_hand():
    # a 2 x 1 rectangle at (1, 2) turned 90 degrees: its long side runs along world Y
    assert rect_distance(1.0, 2.0 + 1.0 + 0.5, 1.0, 2.0, 90.0, 1.0, 0.5) == pytest.approx(0.5)
    assert rect_distance(1.0 + 0.5 + 3.0, 2.0, 1.0, 2.0, 90.0, 1.0, 0.5) == pytest.approx(3.0)
    assert rect_distance(1.0 + 0.5 + 3.0, 2.0 + 1.0 + 4.0, 1.0, 2.0, 90.0, 1.0, 0.5) == pytest.approx(5.0)
    assert rect_distance(1.4, 2.9, 1.0, 2.0, 90.0, 1.0, 0.5) == 0.0


def test_signed_distance_is_negative_inside_positive_outside_and_the_distance_to_the_edge():
    rng = np.random.default_rng(12)
    for cx, cy, angle, hx, hy in zip(*random_rects(rng, 40)):
        polygon = corners(cx, cy, angle, hx, hy)
        # points in the rectangle's frame, both inside and outside it
        lx, ly = rng.uniform(-2.5, 2.5, 200) * hx, rng.uniform(-2.5, 2.5, 200) * hy
        px, py = rect_world(cx, cy, angle, lx, ly)
        signed = rect_signed_distance(px, py, cx, cy, angle, hx, hy)
        inside = inside_polygon(px, py, polygon)
        assert (signed[inside] < 0).all() and (signed[~inside] >= 0).all()
        # inside: minus the distance to the nearest edge; outside: the plain distance
        edge = np.minimum(hx - np.abs(lx), hy - np.abs(ly))
        assert np.allclose(signed[inside], -edge[inside], atol=1e-9)
        assert np.allclose(signed[~inside], rect_distance(px, py, cx, cy, angle, hx, hy)[~inside], atol=1e-12)
        # brute force inside: the distance to densely sampled edges
        t = np.linspace(-1, 1, 401)
        ex = np.concatenate([t * hx, t * hx, np.full_like(t, hx), np.full_like(t, -hx)])
        ey = np.concatenate([np.full_like(t, hy), np.full_like(t, -hy), t * hy, t * hy])
        bx, by = rect_world(cx, cy, angle, ex, ey)
        brute = np.min(np.hypot(px[inside, None] - bx, py[inside, None] - by), axis=1)
        spacing = 2 * max(hx, hy) / 400
        assert np.allclose(-signed[inside], brute, atol=spacing / 2 + 1e-9)


def test_rects_hit_is_distance_below_radius_and_broadcasts():
    rng = np.random.default_rng(13)
    cx, cy, angle, hx, hy = random_rects(rng, 7)
    px, py = rng.uniform(-9, 9, (300, 1)), rng.uniform(-9, 9, (300, 1))
    radius = 0.4
    a = np.radians(angle)
    hit = rects_hit(px, py, cx, cy, np.cos(a), np.sin(a), hx, hy, radius)
    distance = rect_distance(px, py, cx, cy, angle, hx, hy)
    assert hit.shape == (300, 7)
    clear_cut = np.abs(distance - radius) > 1e-9
    assert (hit == (distance < radius))[clear_cut].all()
    assert hit.any() and not hit.all()


def static_set(cx, cy, angle, hx, hy):
    return ObstacleSet(
        Obstacle(name=f"o{i}", center=(x, y), size=(2 * a, 2 * b), angle=t, height=1.0)
        for i, (x, y, t, a, b) in enumerate(zip(cx, cy, angle, hx, hy))
    )


@pytest.mark.parametrize("seed", range(6))
def test_rect_cells_keep_every_pair_the_brute_force_finds(seed):
    """Boxes and long walls at any angle, the reach of several tables; points anywhere (off the grid too),
    on cell edges and corners, and just either side of the reach from rectangles' edges and corners."""
    rng = np.random.default_rng(seed)
    n = 60
    cx, cy, angle, hx, hy = random_rects(rng, n)
    long = rng.random(n) < 0.3
    hx[long] = rng.uniform(5.0, 30.0, long.sum())  # walls spanning many cells
    if seed == 0:
        angle[:] = rng.choice([0.0, 90.0, 180.0, -90.0], n)  # axis-aligned: edges fall on cell edges
    rects = static_set(cx, cy, angle, hx, hy)
    for reach in (0.7, 2.4, rng.uniform(0.3, 4.0)):
        cells = RectCells(rects, reach)
        c = cells.cell
        on_edges = cells.origin + c * rng.integers(-2, cells.shape + 2, (300, 2))
        edge_x = cells.origin[0] + c * rng.integers(0, cells.shape[0], 300)
        # points about ``reach`` from a rectangle: from its nearest point to a random one, out to that far
        j = rng.integers(0, n, 600)
        away = rng.uniform(-1.5, 1.5, (600, 2)) * (rects.half[j] + reach)
        nearest = np.clip(away, -rects.half[j], rects.half[j])
        out = away - nearest
        out /= np.maximum(np.hypot(*out.T), 1e-12)[:, None]
        local = nearest + out * reach * rng.choice([1.0 - 1e-9, 1.0, 1.0 + 1e-9], (600, 1))
        near_rects = np.c_[
            rects.center[j, 0] + rects.cos[j] * local[:, 0] - rects.sin[j] * local[:, 1],
            rects.center[j, 1] + rects.sin[j] * local[:, 0] + rects.cos[j] * local[:, 1],
        ]
        points = np.vstack(
            [
                rng.uniform(-50, 50, (2000, 2)),
                on_edges,
                np.c_[edge_x, rng.uniform(-40, 40, 300)],
                near_rects,
            ]
        )
        px, py = points.T.copy()
        s, j = cells.near(px, py)
        kept = rects.hits(px[s], py[s], j, reach)
        brute = np.nonzero(rects.hits(px[:, None], py[:, None], slice(None), reach))
        assert len(brute[0]) > 100
        assert np.array_equal(s[kept], brute[0]) and np.array_equal(j[kept], brute[1])
        assert len(s) < len(px) * n / 5, "the grid leaves out most pairs"


def test_rect_cells_grow_so_a_huge_rectangle_does_not_take_huge_lists():
    rects = static_set([0.0, 3.0], [0.0, 2e4], [30.0, 0.0], [5e4, 0.5], [5e4, 0.5])
    cells = RectCells(rects, 1.0)
    assert cells.count.size <= 4 * RectCells.MAX_CELLS and len(cells.members) <= 4 * RectCells.MAX_CELLS
    px, py = np.array([3.0, 3.0, 1e5]), np.array([2e4 + 1.2, 2e4 + 2.0, 1e5])
    s, j = cells.near(px, py)
    kept = rects.hits(px[s], py[s], j, 1.0)
    assert list(zip(s[kept], j[kept])) == [(0, 0), (0, 1), (1, 0)]


def test_rect_excess_along_the_rectangle_axes():
    # a 4 x 2 rectangle at the origin turned 30 degrees; a point 1 past its +X face along its own X axis
    a = math.radians(30.0)
    qx, qy = rect_excess(3.0 * math.cos(a), 3.0 * math.sin(a), 0.0, 0.0, math.cos(a), math.sin(a), 2.0, 1.0)
    assert qx == pytest.approx(1.0) and qy == pytest.approx(-1.0)


def test_disk_outside_bounds_by_hand_and_against_its_rim():
    bounds = (0.0, 0.0, 10.0, 5.0)
    assert disk_outside_bounds(5.0, 2.5, 1.0, bounds) == pytest.approx(-1.5)
    assert disk_outside_bounds(9.5, 2.5, 1.0, bounds) == pytest.approx(0.5)
    assert disk_outside_bounds(5.0, -0.25, 0.5, bounds) == pytest.approx(0.75)
    rng = np.random.default_rng(14)
    px, py, r = rng.uniform(-2, 12, 500), rng.uniform(-2, 7, 500), rng.uniform(0.1, 2, 500)
    poke = disk_outside_bounds(px, py, r, bounds)
    angles = np.linspace(0, 2 * math.pi, 721)
    rim_x, rim_y = px[:, None] + r[:, None] * np.cos(angles), py[:, None] + r[:, None] * np.sin(angles)
    rim_out = np.maximum.reduce([-rim_x, -rim_y, rim_x - 10.0, rim_y - 5.0]).max(axis=1)
    assert np.allclose(poke, rim_out, atol=1e-4)


def track(times, centers, angles, cycle):
    return Track(np.asarray(times, float), np.asarray(centers, float), np.asarray(angles, float), cycle)


def moving(track_, size=(2.0, 1.0), name="cart"):
    return Obstacle(name, tuple(track_.centers[0]), size, float(track_.angles[0]), 1.0, track_)


def test_poses_interpolate_hold_at_the_ends_and_wrap_a_cycle():
    times, centers, angles = [1.0, 3.0, 5.0], [[0.0, 0.0], [4.0, 2.0], [0.0, 0.0]], [10.0, 50.0, 10.0]
    held = ObstacleSet([moving(track(times, centers, angles, False))])
    cyclic = ObstacleSet([moving(track(times, centers, angles, True))])

    def pose(group, t):
        x, y, a = group.poses_at(0, np.array([t]))
        return np.broadcast_to(x, (1,))[0], np.broadcast_to(y, (1,))[0], np.broadcast_to(a, (1,))[0]

    # hand-computed: half way from 1 to 3; three quarters from 3 to 5
    assert pose(held, 2.0) == pytest.approx((2.0, 1.0, 30.0))
    assert pose(held, 4.5) == pytest.approx((1.0, 0.5, 20.0))
    assert pose(held, -3.0) == pytest.approx((0.0, 0.0, 10.0))  # before the track: its first sample
    assert pose(held, 9.0) == pytest.approx((0.0, 0.0, 10.0))  # after: its last
    # a cycle of period 4 that starts at 1 (its phase)
    assert pose(cyclic, 2.0) == pytest.approx((2.0, 1.0, 30.0))
    assert pose(cyclic, 6.0) == pytest.approx((2.0, 1.0, 30.0))
    assert pose(cyclic, 0.5) == pytest.approx((1.0, 0.5, 20.0))  # 0.5 is 4.5 one period back
    assert pose(cyclic, -1.0) == pytest.approx((4.0, 2.0, 50.0))
    assert pose(cyclic, 13.0 + 1e-12) == pytest.approx((0.0, 0.0, 10.0), abs=1e-9)
    # whole periods later it is where it was, at any time
    t = np.random.default_rng(15).uniform(-20, 20, 400)
    for k in (-3, 1, 7):
        assert np.allclose(np.c_[cyclic.poses_at(0, t)], np.c_[cyclic.poses_at(0, t + 4.0 * k)], atol=1e-9)


def test_unchanging_parts_of_a_pose_come_back_as_plain_numbers():
    still = Obstacle("crate", (3.0, -1.0), (1.0, 1.0), 25.0, 1.0)
    sliding = moving(track([0.0, 2.0], [[0.0, 5.0], [4.0, 5.0]], [40.0, 40.0], False))
    group = ObstacleSet([still, sliding])
    assert group.poses_at(0, np.linspace(0, 3, 5)) == (3.0, -1.0, 25.0)
    x, y, a = group.poses_at(1, np.array([0.0, 1.0, 2.0]))
    assert np.allclose(x, [0.0, 2.0, 4.0]) and y == 5.0 and a == 40.0
    assert isinstance(y, float) and isinstance(a, float)


def random_track(rng, cycle):
    n = int(rng.integers(2, 8))
    times = np.cumsum(rng.uniform(0.2, 1.5, n)) + rng.uniform(-1, 1)
    centers = rng.uniform(-4, 4, (n, 2))
    angles = np.cumsum(rng.uniform(-40, 40, n))
    if cycle:
        centers[-1], angles[-1] = centers[0], angles[0]
    return track(times, centers, angles, cycle)


def random_moving_set(seed):
    rng = np.random.default_rng(seed)
    obstacles = [
        moving(random_track(rng, bool(i % 2)), size=tuple(rng.uniform(0.2, 2.5, 2)), name=f"o{i}") for i in range(6)
    ]
    return ObstacleSet(obstacles), rng


def corner_paths(group, index, times):
    """World corners of obstacle ``index`` at ``times``: (len(times), 4, 2)."""
    x, y, a = (np.broadcast_to(v, np.shape(times)) for v in group.poses_at(index, times))
    hx, hy = group.half[index]
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = np.cos(np.radians(a))[:, None], np.sin(np.radians(a))[:, None]
    return np.stack(
        [x[:, None] + c * local[:, 0] - s * local[:, 1], y[:, None] + s * local[:, 0] + c * local[:, 1]], axis=-1
    )


@pytest.mark.parametrize("seed", [31, 32])
def test_track_table_poses_are_those_of_each_obstacle(seed):
    """One search over all tracks gives each obstacle's own pose: held ends, cycles, a one-sample track."""
    group, rng = random_moving_set(seed)
    group = ObstacleSet([*group.obstacles, moving(track([2.0], [[1.0, -1.0]], [30.0], False), name="parked")])
    table = TrackTable(group)
    index = rng.integers(0, len(group), 5000)
    times = rng.uniform(-10, 20, 5000)
    times[:40] = group.obstacles[0].track.times[rng.integers(0, len(group.obstacles[0].track.times), 40)]
    index[:40] = 0  # exactly on knots
    x, y, c, s = table.poses(index, times)
    cx, cy = table.centres(index[:, None], times[:, None])
    for i in range(len(group)):
        mine = index == i
        ex, ey, angle = (np.broadcast_to(v, mine.sum()) for v in group.poses_at(i, times[mine]))
        assert np.allclose(x[mine], ex, atol=1e-9) and np.allclose(y[mine], ey, atol=1e-9)
        assert np.allclose(c[mine], np.cos(np.radians(angle)), atol=1e-9)
        assert np.allclose(s[mine], np.sin(np.radians(angle)), atol=1e-9)
        assert np.allclose(cx[mine, 0], ex, atol=1e-9) and np.allclose(cy[mine, 0], ey, atol=1e-9)


def test_track_table_of_tracks_that_meet_in_time_warns_of_nothing():
    """One track ending when the next begins (0-2 s, then 2-4 s): nothing divides across the two."""
    group = ObstacleSet(
        [
            moving(track([0.0, 2.0], [[0.0, 0.0], [1.0, 0.0]], [0.0, 0.0], False), name="first"),
            moving(track([2.0, 4.0], [[5.0, 0.0], [5.0, 1.0]], [0.0, 90.0], False), name="then"),
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        table = TrackTable(group)
        x, y, c, s = table.poses(np.array([0, 1, 1]), np.array([1.0, 3.0, 9.0]))
    assert np.allclose(x, [0.5, 5.0, 5.0]) and np.allclose(y, [0.0, 0.5, 1.0])
    assert np.allclose(c, np.cos(np.radians([0.0, 45.0, 90.0])))


@pytest.mark.parametrize("seed", [21, 22, 23])
def test_swept_circle_contains_the_obstacle_at_every_time(seed):
    group, rng = random_moving_set(seed)
    for i, obstacle in enumerate(group.obstacles):
        centre, radius = group.swept_circle(i)
        tr = obstacle.track
        t = np.concatenate([tr.times, rng.uniform(tr.times[0] - 3, tr.times[-1] + 3, 2000)])
        reach = np.hypot(*(corner_paths(group, i, t) - np.asarray(centre)).transpose(2, 0, 1))
        assert reach.max() <= radius + 1e-9
    still = ObstacleSet([Obstacle("crate", (1.0, 2.0), (3.0, 4.0), 17.0, 1.0)])
    centre, radius = still.swept_circle(0)
    assert np.allclose(centre, (1.0, 2.0)) and radius == pytest.approx(2.5)


def test_max_speed_by_hand_and_above_every_corner_speed():
    # 4 m in 2 s while turning 90 degrees: 2 m/s plus (pi/2)/2 rad/s at the corners, sqrt(2) out
    group = ObstacleSet([moving(track([0.0, 2.0], [[0.0, 0.0], [4.0, 0.0]], [0.0, 90.0], False), size=(2.0, 2.0))])
    assert group.max_speed(0) == pytest.approx(2.0 + math.pi / 4 * math.sqrt(2.0))
    assert ObstacleSet([Obstacle("crate", (0, 0), (1, 1), 0.0, 1.0)]).max_speed(0) == 0.0
    for seed in (24, 25):
        group, _ = random_moving_set(seed)
        for i, obstacle in enumerate(group.obstacles):
            t = np.linspace(obstacle.track.times[0], obstacle.track.times[-1], 4001)
            path = corner_paths(group, i, t)
            speed = np.hypot(*np.diff(path, axis=0).transpose(2, 0, 1)) / np.diff(t)[:, None]
            assert speed.max() <= group.max_speed(i) + 1e-9


def test_track_kinks_by_hand():
    # east at 1 m/s for 1 s, then north at 1 m/s: a step of sqrt(2), and steps from and to rest at the ends
    group = ObstacleSet([moving(track([0.0, 1.0, 2.0], [[0, 0], [1, 0], [1, 1]], [0, 0, 0], False))])
    times, steps = group.track_kinks(0)
    assert np.allclose(times, [0.0, 1.0, 2.0]) and np.allclose(steps, [1.0, math.sqrt(2.0), 1.0])
    # as a cycle (back to the start in the third second) the wrap is a kink too, and there are no rests
    group = ObstacleSet([moving(track([0.0, 1.0, 2.0, 3.0], [[0, 0], [1, 0], [1, 1], [0, 0]], [0, 0, 0, 0], True))])
    times, steps = group.track_kinks(0)
    assert np.allclose(times, [0.0, 1.0, 2.0])
    assert np.allclose(steps, [math.hypot(2.0, 1.0), math.sqrt(2.0), math.hypot(1.0, 2.0)])


@pytest.mark.parametrize("seed", [31, 32, 33, 34])
def test_track_bend_bounds_how_far_any_corner_strays_from_its_chord(seed):
    """For every window of at most dt, each corner stays within the bound (at either end of the window)
    of the time-matched point on the straight line between where it is at the window's ends."""
    group, rng = random_moving_set(seed)
    strayed = 0.0
    for i, obstacle in enumerate(group.obstacles):
        tr = obstacle.track
        for dt in (0.05, 0.3):
            a = rng.uniform(tr.times[0] - 2, tr.times[-1] + 2, 600)
            a = np.concatenate([a, tr.times, tr.times - dt / 2, tr.times - dt])  # windows on and around kinks
            width = dt * rng.uniform(0.2, 1.0, len(a))
            b = a + width
            at_a, at_b = corner_paths(group, i, a), corner_paths(group, i, b)
            worst = np.zeros(len(a))
            for u in np.linspace(0.0, 1.0, 41):
                between = corner_paths(group, i, a + u * width)
                off = np.hypot(*(between - (at_a + u * (at_b - at_a))).transpose(2, 0, 1)).max(axis=1)
                worst = np.maximum(worst, off)
            bound = np.minimum(group.track_bend(i, dt, a), group.track_bend(i, dt, b))
            assert (worst <= bound + 1e-9).all(), (i, dt, float((worst - bound).max()))
            assert group.track_bend(i, dt) >= bound.max() - 1e-12  # the bound for any time covers every time
            strayed = max(strayed, worst.max())
    assert strayed > 0.01  # the tracks do bend: the bound was tested where it matters


def test_track_bend_bounds_short_cycles_whose_windows_span_periods():
    """A cycle shorter than two windows: one bound for all times, and it still holds."""
    rng = np.random.default_rng(35)
    for _ in range(6):
        tr = random_track(rng, True)
        tr.times = tr.times[0] + (tr.times - tr.times[0]) * 0.3 / (tr.times[-1] - tr.times[0])  # a 0.3 s period
        group = ObstacleSet([moving(tr, size=(0.6, 0.3))])
        dt = 0.2
        a = rng.uniform(-2, 2, 800)
        b = a + dt * rng.uniform(0.2, 1.0, len(a))
        at_a, at_b = corner_paths(group, 0, a), corner_paths(group, 0, b)
        worst = np.zeros(len(a))
        for u in np.linspace(0.0, 1.0, 81):
            between = corner_paths(group, 0, a + u * (b - a))
            worst = np.maximum(worst, np.hypot(*(between - (at_a + u * (at_b - at_a))).transpose(2, 0, 1)).max(axis=1))
        bound = group.track_bend(0, dt, a)
        assert np.ptp(bound) == 0.0 and bound[0] == group.track_bend(0, dt)
        assert (worst <= bound + 1e-9).all()


def test_track_bend_is_zero_for_still_and_straight_obstacles():
    still = Obstacle("crate", (0, 0), (1, 1), 0.0, 1.0)
    straight = moving(track([0.0, 4.0], [[0, 0], [8, 2]], [30.0, 30.0], False))
    group = ObstacleSet([still, straight])
    assert group.track_bend(0, 0.1) == 0.0
    assert np.array_equal(group.track_bend(0, 0.1, np.array([0.0, 1.0, 2.0])), np.zeros(3))
    # away from the ends (where it starts and stops) a straight, steady track needs no margin
    assert np.allclose(group.track_bend(1, 0.1, np.array([0.5, 2.0, 3.5])), 0.0)
    assert group.track_bend(1, 0.1, np.array([0.0]))[0] == pytest.approx(0.1 / 4 * math.hypot(2.0, 0.5))
