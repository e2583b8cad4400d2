"""Obstacles as arrays: oriented rectangles, static or moving along tracks."""

import math

import numpy as np


class ObstacleSet:
    """A group of obstacles with vectorised pose and clearance queries."""

    def __init__(self, obstacles):
        self.obstacles = list(obstacles)
        n = len(self.obstacles)
        self.half = np.array([[o.size[0] / 2.0, o.size[1] / 2.0] for o in self.obstacles], float).reshape(n, 2)
        self.height = np.array([o.height for o in self.obstacles], float)
        self.center = np.array([o.center for o in self.obstacles], float).reshape(n, 2)
        self.angle = np.array([o.angle for o in self.obstacles], float)
        self.bounding_radius = np.hypot(self.half[:, 0], self.half[:, 1])
        self.cos = np.cos(np.radians(self.angle))
        self.sin = np.sin(np.radians(self.angle))
        self._bends = {}  # (index, dt) -> what track_bend needs

    def __len__(self):
        return len(self.obstacles)

    def hits(self, px, py, index, radius):
        """Whether points lie closer than ``radius`` to obstacles ``index`` where they stand (static ones);
        all arguments broadcast: ``index`` a column of obstacles against rows of points, or ``slice(None)``."""
        c, half = self.center[index], self.half[index]
        return rects_hit(
            px, py, c[..., 0], c[..., 1], self.cos[index], self.sin[index], half[..., 0], half[..., 1], radius
        )

    def poses_at(self, index, times):
        """Centre x, y and angle of obstacle ``index`` at ``times``; a part of the pose that never
        changes comes back as a plain number (it broadcasts), which saves work in the hot path."""
        obstacle = self.obstacles[index]
        track = obstacle.track
        times = np.asarray(times, float)
        if track is None:
            return obstacle.center[0], obstacle.center[1], obstacle.angle
        t = times
        if track.cycle:
            period = track.times[-1] - track.times[0]
            t = track.times[0] + np.mod(times - track.times[0], period)
        out = []
        for values in (track.centers[:, 0], track.centers[:, 1], track.angles):
            out.append(float(values[0]) if np.all(values == values[0]) else np.interp(t, track.times, values))
        return tuple(out)

    def max_speed(self, index):
        """Fastest any point of obstacle ``index`` moves (m/s), from its track's straight pieces."""
        track = self.obstacles[index].track
        if track is None or len(track.times) < 2:
            return 0.0
        dt = np.diff(track.times)
        linear = np.hypot(*np.diff(track.centers, axis=0).T) / dt
        angular = np.radians(np.abs(np.diff(track.angles))) / dt * self.bounding_radius[index]
        return float(np.max(linear + angular))

    def track_kinks(self, index):
        """Where obstacle ``index``'s track changes velocity over one period (or its whole length): the
        times, and how much any of its points' velocity steps there (m/s). The ends of a track that does
        not cycle are steps from and to rest."""
        track = self.obstacles[index].track
        dt_piece = np.diff(track.times)
        velocity = np.diff(track.centers, axis=0) / dt_piece[:, None]
        spin = np.radians(np.diff(track.angles)) / dt_piece
        times = track.times[:-1]
        if track.cycle:
            before_v, before_w = velocity[-1], spin[-1]
        else:
            before_v, before_w = np.zeros(2), 0.0
            times = np.append(times, track.times[-1])
            velocity, spin = np.vstack([velocity, [0.0, 0.0]]), np.append(spin, 0.0)
        steps = np.hypot(*(velocity - np.vstack([before_v, velocity[:-1]])).T) + self.bounding_radius[index] * np.abs(
            spin - np.append(before_w, spin[:-1])
        )
        return times, steps

    def track_bend(self, index, dt, times=None):
        """How far any point of obstacle ``index`` can stray from the straight line between where it is
        at the two ends of a window of at most ``dt`` that has an end at each of ``times`` (or anywhere).

        Where the velocity steps by dv a fraction a into a window, the path leaves the chord by
        a (1 - a) dt |dv| <= dt |dv| / 4, and steps add up: dt / 4 times the steps within dt of the
        window's end. Turning adds its arcs' sagitta.
        """
        track = self.obstacles[index].track
        if track is None or len(track.times) < 2:
            return 0.0 if times is None else np.zeros(np.shape(times))
        if (index, dt) not in self._bends:
            self._bends[index, dt] = self._bend_table(index, dt)
        edges, values, at_edge, everywhere = self._bends[index, dt]
        if times is None:
            return float(at_edge.max()) if everywhere is None else everywhere
        if everywhere is not None:
            return np.full(np.shape(times), everywhere)
        t = np.asarray(times, float)
        if track.cycle:
            t = track.times[0] + np.mod(t - track.times[0], track.times[-1] - track.times[0])
        piece = np.searchsorted(edges, t)  # edges[piece - 1] < t <= edges[piece]
        on_edge = np.minimum(piece, len(edges) - 1)
        return np.where(edges[on_edge] == t, at_edge[on_edge], values[piece])

    def _bend_table(self, index, dt):
        """The bound as a step function of time: (edges, the bound strictly between them, with a piece
        before the first edge and one after the last, the bound at each edge), or one bound for all
        times where a window spans the neighbouring periods of a short cycle."""
        track = self.obstacles[index].track
        kinks, steps = self.track_kinks(index)
        spin = np.radians(np.abs(np.diff(track.angles)) / np.diff(track.times))
        sagitta = self.bounding_radius[index] * (1.0 - np.cos(min(float(np.max(spin)) * dt / 2.0, np.pi / 2)))
        if track.cycle:
            period = track.times[-1] - track.times[0]
            if dt >= period / 2:  # every step of three periods counts
                return None, None, None, dt / 4.0 * 3.0 * float(steps.sum()) + sagitta
            # the kinks of the periods before and after, for windows across the wrap
            kinks, steps = np.concatenate([kinks - period, kinks, kinks + period]), np.tile(steps, 3)
        edges = np.unique(np.concatenate([kinks - dt, kinks + dt]))
        inside = np.concatenate([[edges[0] - 1.0], (edges[:-1] + edges[1:]) / 2, [edges[-1] + 1.0]])
        values = dt / 4.0 * ((np.abs(inside[:, None] - kinks[None, :]) <= dt) @ steps) + sagitta
        # At an edge itself both neighbouring pieces' kinks are within dt: the larger bound holds there.
        at_edge = np.maximum(values[:-1], values[1:])
        return edges, values, at_edge, None

    def swept_circle(self, index):
        """Centre and radius of a circle containing obstacle ``index`` at all times."""
        obstacle = self.obstacles[index]
        if obstacle.track is None:
            return self.center[index], self.bounding_radius[index]
        centers = obstacle.track.centers
        lo, hi = centers.min(axis=0), centers.max(axis=0)
        mid = (lo + hi) / 2.0
        return mid, float(np.max(np.hypot(*(centers - mid).T))) + self.bounding_radius[index]


class TrackTable:
    """Every moving obstacle's track in one set of arrays, so that the poses of many obstacles at many
    times come from one search: the same piecewise-linear poses as :meth:`ObstacleSet.poses_at`."""

    def __init__(self, moving: ObstacleSet):
        times, xs, ys, angles, first, last, start = [], [], [], [], [], [], [0]
        for obstacle in moving.obstacles:
            track = obstacle.track
            t, c, a = track.times, track.centers, track.angles
            if len(t) == 1:  # one pose: a piece of any length that stays there
                t, c, a = np.append(t, t[0] + 1.0), np.vstack([c, c]), np.append(a, a)
            times.append(t)
            xs.append(c[:, 0])
            ys.append(c[:, 1])
            angles.append(a)
            first.append(t[0])
            last.append(t[-1])
            start.append(start[-1] + len(t))
        self.times = np.concatenate(times)
        values = np.stack([np.concatenate(xs), np.concatenate(ys), np.concatenate(angles)], axis=1)
        self.first, self.last = np.array(first), np.array(last)
        self.start = np.array(start[:-1])
        self.end = np.array(start[1:]) - 1  # the last knot of each track
        self.cycle = np.array([o.track.cycle for o in moving.obstacles], bool)
        self.period = np.where(self.cycle, self.last - self.first, np.inf)
        # Knot keys that sort by track, then time: each track's times shifted past the one before.
        span = self.last - self.first + 1.0
        self.offset = np.concatenate([[0.0], np.cumsum(span)[:-1]]) - self.first
        self.keys = self.times + np.repeat(self.offset, self.end - self.start + 1)
        # One row per piece (by its first knot), so that a query gathers once: its start time, the pose
        # there and the slopes (x, y, angle), and the cos and sin of its angle. A track's last knot starts
        # no piece (queries never land on it), its row only fills the table.
        span = self.times[1:] - self.times[:-1]
        span[self.end[:-1]] = 1.0  # from one track's last knot to the next one's first: no piece
        slope = np.zeros_like(values)
        slope[:-1] = (values[1:] - values[:-1]) / span[:, None]
        slope[self.end] = 0.0
        self.rotates = bool(np.any(slope[:, 2] != 0.0))
        a = np.radians(values[:, 2])
        self.pieces = np.column_stack([self.times, values, slope, np.cos(a), np.sin(a)])

    def poses(self, index, times):
        """Centre x, y and the cos and sin of the angle of obstacles ``index`` at ``times`` (broadcast)."""
        t, knot = self._pieces(np.asarray(index), np.asarray(times, float))
        piece = self.pieces[knot]
        dt = t - piece[..., 0]
        x, y = piece[..., 4] * dt + piece[..., 1], piece[..., 5] * dt + piece[..., 2]
        if not self.rotates:  # every angle is its piece's first
            return x, y, piece[..., 7], piece[..., 8]
        a = np.radians(piece[..., 6] * dt + piece[..., 3])
        return x, y, np.cos(a), np.sin(a)

    def centres(self, index, times):
        """Centre x, y of obstacles ``index`` at ``times`` (broadcast)."""
        t, knot = self._pieces(np.asarray(index), np.asarray(times, float))
        piece = self.pieces[knot]
        dt = t - piece[..., 0]
        return np.stack([piece[..., 4] * dt + piece[..., 1], piece[..., 5] * dt + piece[..., 2]])

    def _pieces(self, index, times):
        """The track time of each query and the knot that starts its piece."""
        first, last = self.first[index], self.last[index]
        t = np.where(self.cycle[index], first + np.mod(times - first, self.period[index]), times)
        t = np.minimum(np.maximum(t, first), last)  # before and after a track that does not cycle: its ends
        knot = np.searchsorted(self.keys, t + self.offset[index], side="right") - 1
        return t, np.minimum(np.maximum(knot, self.start[index]), self.end[index] - 1)


class RectCells:
    """Rectangles bucketed on a uniform grid: each cell lists the rectangles that come within ``reach``
    of some point of it, so a point's candidates are those of its own cell, however long a rectangle is.

    A cell lists a rectangle where the cell's centre lies within ``reach`` plus half the cell's diagonal
    of it (plus a slack for rounding), which holds wherever a point of the cell is closer than ``reach``.
    A point off the grid is farther than that from every rectangle: it gets its nearest edge cell's list.
    Cells are half the reach wide: narrower ones list each rectangle many more times for few fewer
    candidates, wider ones give many more.
    """

    SLACK = 1e-6  # m: far above the rounding of a cell index or a rectangle distance
    MAX_CELLS = 1 << 17  # cells are made wider where the grid, or its lists, would be about this long

    def __init__(self, rects: ObstacleSet, reach: float):
        extent = np.abs(rects.cos)[:, None] * rects.half + np.abs(rects.sin)[:, None] * rects.half[:, ::-1]
        box = extent + reach  # half sizes of each rectangle's box grown by the reach
        area = np.prod(np.ptp(np.r_[rects.center - box, rects.center + box], axis=0)) + 4 * np.sum(np.prod(box, axis=1))
        self.cell = cell = max(reach / 2, math.sqrt(area / self.MAX_CELLS))
        reach_cell = reach + cell * math.sqrt(0.5) + self.SLACK
        lo, hi = rects.center - extent - reach_cell, rects.center + extent + reach_cell
        self.origin = lo.min(axis=0)
        first = np.floor((lo - self.origin) / cell).astype(np.intp)
        last = np.floor((hi - self.origin) / cell).astype(np.intp)
        self.shape = last.max(axis=0) + 1
        # every (rectangle, cell) of each rectangle's box, its cells row by row
        span = last - first + 1
        count = span[:, 0] * span[:, 1]
        rect = np.repeat(np.arange(len(rects)), count)
        local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        ix, iy = first[rect, 0] + local // span[rect, 1], first[rect, 1] + local % span[rect, 1]
        near = rects.hits(self.origin[0] + (ix + 0.5) * cell, self.origin[1] + (iy + 0.5) * cell, rect, reach_cell)
        key = (ix * self.shape[1] + iy)[near]
        order = np.argsort(key, kind="stable")  # by cell, each cell's rectangles in index order
        self.members = rect[near][order]
        self.count = np.bincount(key, minlength=self.shape[0] * self.shape[1])
        self.start = np.cumsum(self.count) - self.count

    def near(self, px, py):
        """Candidate (point, rectangle) index pairs, sorted: every pair closer than ``reach``, and others."""
        ix = np.clip(np.floor((px - self.origin[0]) / self.cell), 0, self.shape[0] - 1).astype(np.intp)
        iy = np.clip(np.floor((py - self.origin[1]) / self.cell), 0, self.shape[1] - 1).astype(np.intp)
        key = ix * self.shape[1] + iy
        count = self.count[key]
        first = np.repeat(self.start[key] - (np.cumsum(count) - count), count)
        return np.repeat(np.arange(len(key)), count), self.members[first + np.arange(len(first))]


def rect_excess(px, py, cx, cy, cos, sin, hx, hy):
    """How far points stick out past a rectangle's half sizes along its local axes (negative inside)."""
    dx, dy = px - cx, py - cy
    return np.abs(cos * dx + sin * dy) - hx, np.abs(cos * dy - sin * dx) - hy


def rect_distance(px, py, cx, cy, angle_deg, hx, hy):
    """Distance from points to oriented rectangles (0 inside); all arguments broadcast."""
    a = np.radians(angle_deg)
    qx, qy = rect_excess(px, py, cx, cy, np.cos(a), np.sin(a), hx, hy)
    return np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))


def rects_hit(px, py, cx, cy, cos, sin, hx, hy, radius):
    """Whether points lie closer than ``radius`` to rectangles given by centre, cos/sin of angle and half
    sizes; all arguments broadcast. The fast form of ``rect_distance(...) < radius``."""
    qx, qy = rect_excess(px, py, cx, cy, cos, sin, hx, hy)
    np.maximum(qx, 0.0, out=qx)
    np.maximum(qy, 0.0, out=qy)
    return qx * qx + qy * qy < radius * radius


def rect_signed_distance(px, py, cx, cy, angle_deg, hx, hy):
    """Signed distance from points to oriented rectangles (negative inside)."""
    a = np.radians(angle_deg)
    qx, qy = rect_excess(px, py, cx, cy, np.cos(a), np.sin(a), hx, hy)
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return outside + np.minimum(np.maximum(qx, qy), 0.0)


def buried_in(obstacles, x, y, reach, radius):
    """The index of the first static obstacle (of problem obstacles) that every disk of ``radius`` centred
    within ``reach`` of (x, y) overlaps, or None: a goal or waypoint there can never be met."""
    for i, obstacle in enumerate(obstacles):
        if obstacle.track is not None:
            continue
        half_x, half_y = obstacle.size[0] / 2, obstacle.size[1] / 2
        sd = rect_signed_distance(x, y, obstacle.center[0], obstacle.center[1], obstacle.angle, half_x, half_y)
        if sd + reach < radius:
            return i
    return None


def disk_outside_bounds(px, py, radius, bounds):
    """How far a disk pokes out of [xmin, ymin, xmax, ymax] (<= 0 when inside)."""
    xmin, ymin, xmax, ymax = bounds
    return np.maximum.reduce([xmin - (px - radius), ymin - (py - radius), (px + radius) - xmax, (py + radius) - ymax])
