"""Other characters as obstacles: their exact root paths in a spatio-temporal index, for the planner.

A planned character's root path is piecewise linear in time between its clips' root samples (the
checker's and the bake's reading of the contract), so it is kept exactly, as knots. The index bins
each path by time (``TIME_BIN`` s) and, per bin, lists it in every cell of a uniform grid that its
swept box, grown by the widest query, overlaps; a query at (x, y, t) looks at one cell of one bin and
evaluates only the characters listed there, exactly, at t. After its last knot a character stands at
its end pose for ever: those poses, and the start poses of the characters not planned yet (which stand
there until their ``start_time``), sit in a grid of their own with the time span they hold for.

:class:`Others` is what the planner's hook sees: it removes children whose samples come closer to
another character than the sum of the radii plus the planner's margin for moving obstacles (the
chord dip of the relative path between samples) plus how far the other's path strays from its chords
within one sample spacing where its velocity steps (as for moving rectangles' tracks).
"""

import math

import numpy as np

from . import trajectory
from .planner import COARSE, relative_step

TIME_BIN = 0.5  # s
CELL = 2.0  # m
KEY_SPAN = 1.0e5  # s: (character, time) -> one sortable number; times stay below this
WINDOW = 1.0 / 30.0  # s: the planner's real-time sample spacing is at most this (planner.SAMPLE_STEP_S)


def root_knots(problem, segments, start_time=0.0, clock_offset=0.0):
    """(times, x, y) of a plan's root path on the shared clock: the start pose at 0, every clip root
    sample of every segment, and the end; the path is linear between them.

    ``segments``' start_time are on the character's own clock, which starts at ``clock_offset`` on the
    shared clock (and the character stands at its start until ``start_time`` there, its first motion
    starting at ``start_time``)."""
    motions = {m.name: m for m in problem.motions}
    times, xs, ys = [np.array([0.0])], [np.array([problem.start_position[0]])], [np.array([problem.start_position[1]])]
    for segment in segments:
        motion = motions[segment["motion"]]
        tau = motion.root.times
        x, y, _ = trajectory.world_path(motion, float(segment["turn"]), segment["position"], float(segment["heading"]),
                                        tau)
        times.append(clock_offset + float(segment["start_time"]) + tau / float(segment["speed"]))
        xs.append(x)
        ys.append(y)
    t, x, y = np.concatenate(times), np.concatenate(xs), np.concatenate(ys)
    # Segment joins repeat a knot (the next start agrees with the previous end within 1 mm): keep one.
    keep = np.concatenate([[True], np.diff(t) > 1e-9])
    return t[keep], x[keep], y[keep]


def velocity_bend(times, x, y, window=WINDOW):
    """How far a path linear between these knots strays, within any time window of ``window``, from the
    chord between its ends: window / 4 times the largest sum of velocity steps inside one window."""
    if len(times) < 2:
        return 0.0
    dt = np.diff(times)
    vx, vy = np.diff(x) / dt, np.diff(y) / dt
    vx, vy = np.concatenate([[0.0], vx, [0.0]]), np.concatenate([[0.0], vy, [0.0]])  # stands before and after
    steps = np.hypot(np.diff(vx), np.diff(vy))  # at each knot
    total = np.concatenate([[0.0], np.cumsum(steps)])
    upto = np.searchsorted(times, times + window, side="right")
    return float(window / 4.0 * np.max(total[upto] - total[:-1]))


def path_speed(times, x, y):
    if len(times) < 2:
        return 0.0
    return float(np.max(np.hypot(np.diff(x), np.diff(y)) / np.diff(times)))


class _Grid:
    """Uniform cells over a box; points outside fall into the border cells (so do entries: overlap stays)."""

    def __init__(self, box, cell=CELL):
        xmin, ymin, xmax, ymax = box
        self.origin = (xmin, ymin)
        self.cell = cell
        self.nx = max(1, int(math.ceil((xmax - xmin) / cell)))
        self.ny = max(1, int(math.ceil((ymax - ymin) / cell)))
        self.count = self.nx * self.ny

    def column(self, x):
        return np.clip(np.floor((np.asarray(x) - self.origin[0]) / self.cell).astype(np.int64), 0, self.nx - 1)

    def row(self, y):
        return np.clip(np.floor((np.asarray(y) - self.origin[1]) / self.cell).astype(np.int64), 0, self.ny - 1)

    def cells(self, x, y):
        return self.column(x) * self.ny + self.row(y)

    def boxes(self, x0, y0, x1, y1):
        """The cells each box overlaps, as (box index, cell) arrays."""
        c0, c1, r0, r1 = self.column(x0), self.column(x1), self.row(y0), self.row(y1)
        wc, wr = c1 - c0 + 1, r1 - r0 + 1
        n = wc * wr
        box = np.repeat(np.arange(len(n)), n)
        k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        col = c0[box] + k // wr[box]
        row = r0[box] + k % wr[box]
        return box, col * self.ny + row


class _Buckets:
    """key -> item ids, as sorted arrays (rebuilt when items were added since the last query)."""

    def __init__(self):
        self.keys, self.items = [], []
        self._dirty = True

    def add(self, keys, items):
        self.keys.append(np.asarray(keys, np.int64))
        self.items.append(np.asarray(items, np.int64))
        self._dirty = True

    def _build(self):
        keys = np.concatenate(self.keys) if self.keys else np.zeros(0, np.int64)
        items = np.concatenate(self.items) if self.items else np.zeros(0, np.int64)
        order = np.argsort(keys, kind="stable")
        self.sorted_keys, self.sorted_items = keys[order], items[order]
        self._dirty = False

    def pairs(self, keys):
        """(query index, item) for every item listed under each query's key."""
        if self._dirty:
            self._build()
        lo = np.searchsorted(self.sorted_keys, keys, side="left")
        hi = np.searchsorted(self.sorted_keys, keys, side="right")
        n = hi - lo
        total = int(n.sum())
        if not total:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        query = np.repeat(np.arange(len(keys)), n)
        at = np.arange(total) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo, n)
        return query, self.sorted_items[at]


class CrowdIndex:
    """Planned characters' root paths and the poses characters hold, indexed by time bin and grid cell.

    ``reach``: the widest clearance a query asks for beyond the other's radius (the coarse test's).
    """

    def __init__(self, box, reach):
        self.grid = _Grid(box)
        self.reach = reach
        self.moving = _Buckets()  # (time bin, cell) -> path
        self.holding = _Buckets()  # cell -> held pose
        self.knot_key, self.knot_x, self.knot_y = [], [], []
        self.first_knot, self.last_knot = [], []
        self.path_radius, self.path_bend, self.path_end, self.path_owner = [], [], [], []
        self.hold_x, self.hold_y, self.hold_radius, self.hold_from, self.hold_until, self.hold_owner = ([] for _ in
                                                                                                          range(6))
        self._arrays = None
        self.owners = set()

    def __len__(self):
        return len(self.path_radius)

    # --- building ----------------------------------------------------------------------------

    def add_path(self, owner, times, x, y, radius):
        """A planned character: its knots (from time 0) and, from its last knot on, its end pose for ever."""
        index = len(self.path_radius)
        self.knot_key.append(index * KEY_SPAN + np.asarray(times, float))
        self.knot_x.append(np.asarray(x, float))
        self.knot_y.append(np.asarray(y, float))
        start = sum(len(k) for k in self.knot_key[:-1])
        self.first_knot.append(start)
        self.last_knot.append(start + len(times) - 1)
        self.path_radius.append(radius)
        self.path_bend.append(velocity_bend(times, x, y))
        self.path_end.append(float(times[-1]))
        self.path_owner.append(owner)
        self.owners.add(owner)
        # Swept box per time bin: the knots inside and the positions at the bin edges.
        end = float(times[-1])
        bins = int(math.floor(end / TIME_BIN)) + 1
        edges = np.arange(bins + 1) * TIME_BIN
        ex, ey = np.interp(edges, times, x), np.interp(edges, times, y)
        kb = np.minimum(np.floor(np.asarray(times) / TIME_BIN).astype(np.int64), bins - 1)
        lo_x, hi_x = np.minimum(ex[:-1], ex[1:]), np.maximum(ex[:-1], ex[1:])
        lo_y, hi_y = np.minimum(ey[:-1], ey[1:]), np.maximum(ey[:-1], ey[1:])
        np.minimum.at(lo_x, kb, x)
        np.maximum.at(hi_x, kb, x)
        np.minimum.at(lo_y, kb, y)
        np.maximum.at(hi_y, kb, y)
        grow = radius + self.path_bend[-1] + self.reach
        box, cells = self.grid.boxes(lo_x - grow, lo_y - grow, hi_x + grow, hi_y + grow)
        self.moving.add(box * self.grid.count + cells, np.full(len(box), index))
        self.add_hold(owner, x[-1], y[-1], radius, end, math.inf)
        self._arrays = None

    def add_hold(self, owner, x, y, radius, start, until):
        """A pose held from ``start`` to ``until`` (a character not planned yet stands at its start)."""
        index = len(self.hold_radius)
        self.hold_x.append(float(x))
        self.hold_y.append(float(y))
        self.hold_radius.append(float(radius))
        self.hold_from.append(float(start))
        self.hold_until.append(float(until))
        self.hold_owner.append(owner)
        grow = radius + self.reach
        _, cells = self.grid.boxes(np.array([x - grow]), np.array([y - grow]), np.array([x + grow]),
                                   np.array([y + grow]))
        self.holding.add(cells, np.full(len(cells), index))
        self._arrays = None

    def _ready(self):
        if self._arrays is None:
            key = np.concatenate(self.knot_key) if self.knot_key else np.zeros(0)
            self._arrays = dict(
                key=key, kx=np.concatenate(self.knot_x) if self.knot_x else np.zeros(0),
                ky=np.concatenate(self.knot_y) if self.knot_y else np.zeros(0),
                first=np.array(self.first_knot, np.int64), last=np.array(self.last_knot, np.int64),
                radius=np.array(self.path_radius), bend=np.array(self.path_bend),
                path_owner=np.array(self.path_owner, np.int64),
                hx=np.array(self.hold_x), hy=np.array(self.hold_y), hr=np.array(self.hold_radius),
                hfrom=np.array(self.hold_from), huntil=np.array(self.hold_until),
                hold_owner=np.array(self.hold_owner, np.int64))
        return self._arrays

    def positions(self, paths, t):
        """Exact root positions of these paths at these times (standing before the first knot and after
        the last)."""
        a = self._ready()
        key = paths * KEY_SPAN + t
        j = np.clip(np.searchsorted(a["key"], key, side="right"), a["first"][paths] + 1, a["last"][paths])
        j = np.maximum(j, 1)
        t0, t1 = a["key"][j - 1], a["key"][j]
        span = t1 - t0
        u = np.clip(np.where(span > 0, (key - t0) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
        single = a["first"][paths] == a["last"][paths]
        u = np.where(single, 0.0, u)
        j0 = np.where(single, j, j - 1)
        return a["kx"][j0] + u * (a["kx"][j] - a["kx"][j0]), a["ky"][j0] + u * (a["ky"][j] - a["ky"][j0])

    # --- queries -----------------------------------------------------------------------------

    def near(self, x, y, t, clearance, bend=True, ignore=-1):
        """Whether each point (x, y) at time t lies closer than ``clearance`` + the other's radius (+ its
        bend) to another character's root; arrays of one shape, ``clearance`` a number (<= reach)."""
        shape = np.shape(x)
        x, y, t = (np.ravel(np.broadcast_to(v, shape)).astype(float) for v in (x, y, t))
        hit = np.zeros(len(x), bool)
        if not len(x):
            return hit.reshape(shape)
        a = self._ready()
        cells = self.grid.cells(x, y)
        if len(self.path_radius):
            bins = np.floor(t / TIME_BIN).astype(np.int64)
            q, paths = self.moving.pairs(bins * self.grid.count + cells)
            if len(q):
                keep = a["path_owner"][paths] != ignore
                q, paths = q[keep], paths[keep]
                px, py = self.positions(paths, t[q])
                reach = clearance + a["radius"][paths] + (a["bend"][paths] if bend else 0.0)
                close = (px - x[q]) ** 2 + (py - y[q]) ** 2 < reach * reach
                hit[q[close]] = True
        if len(self.hold_radius):
            q, holds = self.holding.pairs(cells)
            if len(q):
                tq = t[q]
                live = (tq >= a["hfrom"][holds]) & (tq <= a["huntil"][holds]) & (a["hold_owner"][holds] != ignore)
                q, holds = q[live], holds[live]
                reach = clearance + a["hr"][holds]
                close = (a["hx"][holds] - x[q]) ** 2 + (a["hy"][holds] - y[q]) ** 2 < reach * reach
                hit[q[close]] = True
        return hit.reshape(shape)

    def clear_from(self, x, y, t, clearance, ignore=-1):
        """Whether a disk standing at each (x, y) from time t on for ever keeps ``clearance`` + the
        other's radius from every other character (exactly: the distance to each path's pieces after t)."""
        x, y, t = (np.atleast_1d(np.asarray(v, float)) for v in (x, y, t))
        ok = np.ones(len(x), bool)
        if not len(x):
            return ok
        a = self._ready()
        if len(self.hold_radius):
            reach = clearance + a["hr"]
            live = (a["huntil"][None, :] >= t[:, None]) & (a["hold_owner"] != ignore)[None, :]
            close = (a["hx"][None, :] - x[:, None]) ** 2 + (a["hy"][None, :] - y[:, None]) ** 2 < reach[None, :] ** 2
            ok &= ~(live & close).any(axis=1)
        if len(self.path_radius):
            s = self._segments()
            for i in np.nonzero(ok)[0]:
                live = s["t1"] >= t[i]
                ax, ay, dx, dy, span = s["ax"][live], s["ay"][live], s["dx"][live], s["dy"][live], s["span"][live]
                u = np.clip(((x[i] - ax) * dx + (y[i] - ay) * dy) / span, 0.0, 1.0)
                reach = clearance + s["radius"][live]
                close = (ax + u * dx - x[i]) ** 2 + (ay + u * dy - y[i]) ** 2 < reach * reach
                ok[i] = not (close & (s["owner"][live] != ignore)).any()
        return ok

    def _segments(self):
        """Every path's pieces between knots, as arrays (for :meth:`clear_from`)."""
        a = self._ready()
        if "ax" not in a:
            kx, ky, key = a["kx"], a["ky"], a["key"]
            inner = np.ones(len(kx), bool)
            inner[a["last"]] = False  # a piece runs from each knot but a path's last to the next
            start = np.nonzero(inner)[0]
            paths = np.searchsorted(a["last"], start)  # the path each piece belongs to
            dx, dy = kx[start + 1] - kx[start], ky[start + 1] - ky[start]
            span = dx * dx + dy * dy
            a.update(ax=kx[start], ay=ky[start], dx=dx, dy=dy, span=np.where(span > 0, span, 1.0),
                     t1=key[start + 1] - paths * KEY_SPAN, radius=a["radius"][paths], owner=a["path_owner"][paths])
        return a

class Others:
    """The planner's hook (``Planner(..., others=...)``): other characters as moving disks.

    ``offset``: the planning character's clock starts at this time on the shared clock.
    ``max_speed``: the fastest any other character's root moves (for the planner's sample spacing).
    """

    def __init__(self, index, offset, max_speed, owner=-1):
        self.index = index
        self.offset = offset
        self.max_speed = max_speed
        self.owner = owner

    def exclude(self, planner, table, valid, px, py, pt, ca, sa):
        """Clear ``valid`` (states, variants) where a child's samples come too close to another character."""
        si, vi = np.nonzero(valid)
        if not len(si):
            return
        index = self.index
        mx, my, mtau, _ = table.moving
        coarse = table.coarse_columns
        rows = table.var_row[vi]
        rate = table.var_rate[vi][:, None]
        c, sn = ca[si, None], sa[si, None]
        kx, ky = mx[rows[:, None], coarse], my[rows[:, None], coarse]
        times = self.offset + pt[si, None] + mtau[rows[:, None], coarse] / rate
        step = relative_step(planner.obstacle_speed)
        close = index.near(px[si, None] + c * kx - sn * ky, py[si, None] + sn * kx + c * ky, times,
                           planner.radius_moving + COARSE / 2 * step, bend=False, ignore=self.owner)
        pair, column = np.nonzero(close[:, table.nearest_coarse])
        if not len(pair):
            return
        s, row = si[pair], rows[pair]
        x, y = mx[row, column], my[row, column]
        c, sn = ca[s], sa[s]
        times = self.offset + pt[s] + mtau[row, column] / table.var_rate[vi[pair]]
        hit = index.near(px[s] + c * x - sn * y, py[s] + sn * x + c * y, times, planner.radius_moving,
                         ignore=self.owner)
        valid[s[hit], vi[pair[hit]]] = False

    def can_stay(self, planner, x, y, t):
        """Whether the character may end there at t (on its own clock) and stand for ever."""
        return self.index.clear_from(x, y, self.offset + np.asarray(t, float), planner.problem.radius + 1e-3,
                                     ignore=self.owner)

    def last_standable(self, planner, state):
        """``state``, or its latest ancestor where the character can stop and stand for ever (a partial
        plan ends there); the start when none can (the crowd then reports it)."""
        st = planner.states
        chain = [state]
        while st.parent[chain[-1]] >= 0:
            chain.append(int(st.parent[chain[-1]]))
        ids = np.array(chain)
        ok = self.can_stay(planner, st.x[ids], st.y[ids], st.t[ids])
        return int(ids[np.argmax(ok)]) if ok.any() else int(ids[-1])
