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
from .heuristic import DistanceHeuristic, VisibilityHeuristic
from .planner import COARSE

TIME_BIN = 0.5  # s
CELL = 2.0  # m
TICK = 1.0 / 60.0  # s: paths are kept as their positions at these ticks
HEURISTIC_CELL = 0.4  # m
GOAL_CLOCK_SPACING = 0.1  # m
BROAD_RECHECK, BROAD_CROWDED = 32, 0.97  # calls, share: Others.exclude skips its broad phase in a crowd
WINDOW = 1.0 / 30.0  # s: the planner's real-time sample spacing is at most this (planner.SAMPLE_STEP_S)


def root_knots(problem, segments, clock_offset=0.0):
    """(times, x, y) of a plan's root path on the shared clock: the start pose at 0, every clip root
    sample of every segment, and the end; the path is linear between them, and the character stands at
    its start until its first segment begins.

    ``segments``' start_time count from ``clock_offset`` on the shared clock."""
    motions = {m.name: m for m in problem.motions}
    times, xs, ys = [np.array([0.0])], [np.array([problem.start_position[0]])], [np.array([problem.start_position[1]])]
    for segment in segments:
        motion = motions[segment["motion"]]
        tau = motion.root.times
        x, y, _ = trajectory.world_path(
            motion, float(segment["turn"]), segment["position"], float(segment["heading"]), tau
        )
        times.append(clock_offset + float(segment["start_time"]) + tau / float(segment["speed"]))
        xs.append(x)
        ys.append(y)
    t, x, y = np.concatenate(times), np.concatenate(xs), np.concatenate(ys)
    # Segment joins repeat a knot (the next start agrees with the previous end within 1 mm): keep one.
    keep = np.concatenate([[True], np.diff(t) > 1e-9])
    return t[keep], x[keep], y[keep]


def path_speed(times, x, y):
    """The fastest the path moves between two knots (m/s)."""
    dt = np.diff(times)
    return float(np.max(np.hypot(np.diff(x), np.diff(y))[dt > 0] / dt[dt > 0], initial=0.0))


def velocity_steps(times, x, y, window):
    """The largest sum of velocity steps (m/s) at the knots inside any time window of ``window`` of a
    path linear between these knots, standing before the first and after the last."""
    if len(times) < 2:
        return 0.0
    dt = np.diff(times)
    vx, vy = np.diff(x) / dt, np.diff(y) / dt
    vx, vy = np.concatenate([[0.0], vx, [0.0]]), np.concatenate([[0.0], vy, [0.0]])
    steps = np.hypot(np.diff(vx), np.diff(vy))  # at each knot
    total = np.concatenate([[0.0], np.cumsum(steps)])
    upto = np.searchsorted(times, times + window, side="right")
    return float(np.max(total[upto] - total[:-1]))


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
        k = np.floor((np.asarray(x) - self.origin[0]) / self.cell).astype(np.int64)
        return np.minimum(np.maximum(k, 0), self.nx - 1)  # np.clip's dispatch costs more than this

    def row(self, y):
        k = np.floor((np.asarray(y) - self.origin[1]) / self.cell).astype(np.int64)
        return np.minimum(np.maximum(k, 0), self.ny - 1)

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
    """key -> item ids in compressed rows (rebuilt when items were added since the last query); keys at
    or past the last one asked for are empty."""

    def __init__(self):
        self.keys, self.items = [], []
        self._dirty = True

    def add(self, keys, items):
        self.keys.append(np.asarray(keys, np.int64))
        self.items.append(np.asarray(items, np.int64))
        self._dirty = True

    def build(self, size):
        """Make keys 0 .. size - 1 ready (``size`` past every key added)."""
        if not self._dirty and len(self.start) == size + 1:
            return
        keys = np.concatenate(self.keys) if self.keys else np.zeros(0, np.int64)
        items = np.concatenate(self.items) if self.items else np.zeros(0, np.int64)
        self.sorted_items = items[np.argsort(keys, kind="stable")]
        self.start = np.concatenate([[0], np.cumsum(np.bincount(keys, minlength=size))])
        self._dirty = False

    def counts(self, keys):
        return self.start[keys + 1] - self.start[keys]

    def pairs(self, keys):
        """(query index, item) for every item listed under each query's key."""
        lo = self.start[keys]
        n = self.start[keys + 1] - lo
        total = int(n.sum())
        if not total:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        query = np.repeat(np.arange(len(keys)), n)
        at = np.arange(total) + np.repeat(lo - (np.cumsum(n) - n), n)
        return query, self.sorted_items[at]


class CrowdIndex:
    """Planned characters' root paths and the poses characters hold, indexed by time bin and grid cell.

    Paths are kept as their exact positions every ``TICK`` s, linear between ticks: a lookup is one
    index operation, and it strays from the true path by at most TICK / 4 times the velocity steps
    within a tick (added to that character's clearance, with its bend within a planner's sample spacing).
    ``reach``: the widest clearance a query asks for beyond the other's radius (the coarse test's).
    """

    def __init__(self, box, reach):
        self.grid = _Grid(box)
        self.reach = reach
        self.moving = _Buckets()  # (time bin, cell) -> path
        self.holding = _Buckets()  # cell -> held pose
        self.bins = 1  # time bins holding any path (one more, empty, follows)
        self.ticks_x, self.ticks_y, self.tick_first, self.tick_count = [], [], [], []
        self.knots = []
        self.path_radius, self.path_bend, self.path_error, self.path_end, self.path_owner = [], [], [], [], []
        self.path_speed = []
        self._path_owners = set()
        self.hold_x, self.hold_y, self.hold_radius, self.hold_from, self.hold_until, self.hold_owner = (
            [] for _ in range(6)
        )
        self._arrays = None
        self._ticks_total = 0
        self._pieces, self._piece_buckets, self._piece_total = [], _Buckets(), 0

    def __len__(self):
        return len(self.path_radius)

    # --- building ----------------------------------------------------------------------------

    def add_path(self, owner, times, x, y, radius):
        """A planned character: its knots (from time 0) and, from its last knot on, its end pose for ever."""
        times, x, y = (np.asarray(v, float) for v in (times, x, y))
        index = len(self.path_radius)
        end = float(times[-1])
        count = max(2, int(math.ceil(end / TICK - 1e-9)) + 1)
        ticks = np.arange(count) * TICK
        self.ticks_x.append(np.interp(ticks, times, x))
        self.ticks_y.append(np.interp(ticks, times, y))
        self.tick_first.append(self._ticks_total)
        self.tick_count.append(count)
        self._ticks_total += count
        self.knots.append((times, x, y))
        error = TICK / 4.0 * velocity_steps(times, x, y, TICK)
        self.path_radius.append(float(radius))
        self.path_error.append(error)
        # a tick's velocity is an average over it: the ticks' steps within a window lie within the path's
        # steps within the window and a tick each side
        self.path_bend.append(error + WINDOW / 4.0 * velocity_steps(times, x, y, WINDOW + 2 * TICK))
        self.path_end.append(end)
        self.path_owner.append(owner)
        self._path_owners.add(owner)
        self.path_speed.append(path_speed(times, x, y))
        self._add_pieces(index, times, x, y)
        # Swept box per time bin: the knots inside and the positions at the bin edges; one bin more, standing
        # at the end (a coarse sample just after the end stands for fine ones just before it).
        bins = int(math.floor(end / TIME_BIN)) + 2
        edges = np.arange(bins + 1) * TIME_BIN
        ex, ey = np.interp(edges, times, x), np.interp(edges, times, y)
        kb = np.minimum(np.floor(times / TIME_BIN).astype(np.int64), bins - 1)
        lo_x, hi_x = np.minimum(ex[:-1], ex[1:]), np.maximum(ex[:-1], ex[1:])
        lo_y, hi_y = np.minimum(ey[:-1], ey[1:]), np.maximum(ey[:-1], ey[1:])
        np.minimum.at(lo_x, kb, x)
        np.maximum.at(hi_x, kb, x)
        np.minimum.at(lo_y, kb, y)
        np.maximum.at(hi_y, kb, y)
        grow = radius + self.path_bend[-1] + self.reach
        box, cells = self.grid.boxes(lo_x - grow, lo_y - grow, hi_x + grow, hi_y + grow)
        self.moving.add(box * self.grid.count + cells, np.full(len(box), index))
        self.bins = max(self.bins, bins)
        self.add_hold(owner, x[-1], y[-1], radius, end, math.inf)

    def add_hold(self, owner, x, y, radius, start, until):
        """A pose held from ``start`` to ``until`` (a character not planned yet stands at its start)."""
        index = len(self.hold_radius)
        for values, value in (
            (self.hold_x, x),
            (self.hold_y, y),
            (self.hold_radius, radius),
            (self.hold_from, start),
            (self.hold_until, until),
            (self.hold_owner, owner),
        ):
            values.append(value)
        grow = radius + self.reach
        _, cells = self.grid.boxes(
            np.array([x - grow]), np.array([y - grow]), np.array([x + grow]), np.array([y + grow])
        )
        self.holding.add(cells, np.full(len(cells), index))
        self._arrays = None
        return index

    def end_hold(self, index, until):
        """Let held pose ``index`` end at ``until`` (earlier than it was said to)."""
        self.hold_until[index] = min(self.hold_until[index], float(until))
        self._arrays = None

    def _ready(self):
        if self._arrays is None:

            def cat(parts):
                return np.concatenate(parts) if parts else np.zeros(0)

            self.moving.build((self.bins + 1) * self.grid.count)
            self.holding.build(self.grid.count)
            self._arrays = dict(
                tx=cat(self.ticks_x),
                ty=cat(self.ticks_y),
                # a tick's step to the next (the last of a path's ticks is never a step's start)
                dx=np.diff(cat(self.ticks_x), append=0.0),
                dy=np.diff(cat(self.ticks_y), append=0.0),
                first=np.array(self.tick_first, np.int64),
                last=np.array(self.tick_count, np.int64) - 2,
                radius=np.array(self.path_radius),
                bend=np.array(self.path_bend),
                error=np.array(self.path_error),
                speed=np.array(self.path_speed),
                path_owner=np.array(self.path_owner, np.int64),
                hx=np.array(self.hold_x, float),
                hy=np.array(self.hold_y, float),
                hr=np.array(self.hold_radius, float),
                hfrom=np.array(self.hold_from, float),
                huntil=np.array(self.hold_until, float),
                hold_owner=np.array(self.hold_owner, np.int64),
            )
        return self._arrays

    def positions(self, paths, t):
        """Root positions of these paths at these times (standing after their end)."""
        a = self._ready()
        f = t / TICK
        k = np.minimum(np.maximum(np.floor(f).astype(np.int64), 0), a["last"][paths])
        u = np.minimum(np.maximum(f - k, 0.0), 1.0)
        j = a["first"][paths] + k
        return a["tx"][j] + u * a["dx"][j], a["ty"][j] + u * a["dy"][j]

    def _bin_keys(self, t, cells):
        bins = np.minimum(np.floor(t / TIME_BIN).astype(np.int64), self.bins)  # past every path: the empty bin
        return bins * self.grid.count + cells

    # --- queries -----------------------------------------------------------------------------

    def anyone_near(self, x, y, reach, t0, t1):
        """Whether any path or held pose is listed in a cell within ``reach`` of (x, y) in a time bin
        from t0 to t1 (arrays: one answer each): where not, no query there can find anyone."""
        self._ready()
        box, cells = self.grid.boxes(x - reach, y - reach, x + reach, y + reach)
        found = np.zeros(len(x), bool)
        if len(self.hold_radius):
            found[box[self.holding.counts(cells) > 0]] = True
        if len(self.path_radius):
            b0 = np.minimum(np.floor(t0 / TIME_BIN).astype(np.int64), self.bins)
            b1 = np.minimum(np.floor(t1 / TIME_BIN).astype(np.int64), self.bins)
            span = (b1 - b0 + 1)[box]
            which = np.repeat(np.arange(len(box)), span)
            bins = b0[box][which] + np.arange(int(span.sum())) - np.repeat(np.cumsum(span) - span, span)
            listed = self.moving.counts(bins * self.grid.count + cells[which]) > 0
            found[box[which[listed]]] = True
        return found

    def path_candidates(self, x, y, t, ignore=-1):
        """(point, path) for every path listed in each point's cell and time bin but ``ignore``'s."""
        self._ready()
        if not len(self.path_radius):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        q, paths = self.moving.pairs(self._bin_keys(t, self.grid.cells(x, y)))
        if ignore in self._path_owners and len(q):  # (a character planning has no path here yet)
            keep = self._arrays["path_owner"][paths] != ignore
            q, paths = q[keep], paths[keep]
        return q, paths

    def hold_candidates(self, x, y, ignore=-1):
        """(point, held pose) for every held pose listed in each point's cell but ``ignore``'s."""
        self._ready()
        if not len(self.hold_radius):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        q, holds = self.holding.pairs(self.grid.cells(x, y))
        if len(q):
            keep = self._arrays["hold_owner"][holds] != ignore
            q, holds = q[keep], holds[keep]
        return q, holds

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
            q, paths = self.moving.pairs(self._bin_keys(t, cells))
            if len(q):
                if ignore >= 0:
                    keep = a["path_owner"][paths] != ignore
                    q, paths = q[keep], paths[keep]
                px, py = self.positions(paths, t[q])
                reach = clearance + a["radius"][paths] + (a["bend"][paths] if bend else a["error"][paths])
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
        other's radius from every other character (exactly: the distance to each path's pieces after t;
        ``clearance`` at most ``reach``)."""
        x, y, t = (np.atleast_1d(np.asarray(v, float)) for v in (x, y, t))
        ok = np.ones(len(x), bool)
        if not len(x):
            return ok
        a = self._ready()
        if len(self.hold_radius):
            q, holds = self.holding.pairs(self.grid.cells(x, y))
            live = (a["huntil"][holds] >= t[q]) & (a["hold_owner"][holds] != ignore)
            reach = clearance + a["hr"][holds]
            close = (a["hx"][holds] - x[q]) ** 2 + (a["hy"][holds] - y[q]) ** 2 < reach**2
            ok[q[live & close]] = False
        if len(self.path_radius) and ok.any():
            s = self._segments()
            q, pieces = s["buckets"].pairs(self.grid.cells(x, y))
            live = (s["t1"][pieces] >= t[q]) & (s["owner"][pieces] != ignore)
            q, pieces = q[live], pieces[live]
            ax, ay, dx, dy = s["ax"][pieces], s["ay"][pieces], s["dx"][pieces], s["dy"][pieces]
            u = np.clip(((x[q] - ax) * dx + (y[q] - ay) * dy) / s["span"][pieces], 0.0, 1.0)
            reach = clearance + s["radius"][pieces]
            close = (ax + u * dx - x[q]) ** 2 + (ay + u * dy - y[q]) ** 2 < reach * reach
            ok[q[close]] = False
        return ok

    def free_from(self, x, y, goal_radius, clearance, ignore=-1, spacing=0.1):
        """A lower bound of the earliest time from which some disk centred in the goal disk (x, y,
        ``goal_radius``) keeps ``clearance`` + the others' radii from everyone for ever (inf: never).

        On grid points ``spacing`` apart over the disk, with the clearance less half a diagonal (every
        centre lies that close to a grid point), the last time someone comes that close to a grid point
        (``free_times``) bounds it for every centre near it; the least over the grid points bounds the
        truth."""
        half = spacing / math.sqrt(2.0)
        k = np.arange(-math.ceil((goal_radius + half) / spacing), math.ceil((goal_radius + half) / spacing) + 1)
        gx, gy = np.meshgrid(x + k * spacing, y + k * spacing)
        inside = np.hypot(gx - x, gy - y) <= goal_radius + half
        latest = self.free_times(gx[inside], gy[inside], clearance - half, ignore)
        return float(latest.min()) if len(latest) else 0.0

    def free_times(self, px, py, clearance, ignore=-1):
        """For each point, the last time anyone comes within ``clearance`` + their radius of it (inf:
        someone stands there for ever; 0: no one does), less a microsecond for rounding."""
        a = self._ready()
        px, py = np.asarray(px, float), np.asarray(py, float)
        latest = np.zeros(len(px))
        cells = self.grid.cells(px, py)
        if len(self.hold_radius):
            q, holds = self.holding.pairs(cells)
            reach = clearance + a["hr"][holds]
            close = ((a["hx"][holds] - px[q]) ** 2 + (a["hy"][holds] - py[q]) ** 2 < reach**2) & (
                a["hold_owner"][holds] != ignore
            )
            np.maximum.at(latest, q[close], a["huntil"][holds[close]])
        if len(self.path_radius):
            s = self._segments()
            q, pieces = s["buckets"].pairs(cells)
            keep = s["owner"][pieces] != ignore
            q, pieces = q[keep], pieces[keep]
            last = _last_within(s, px[q], py[q], pieces, clearance + s["radius"][pieces])
            np.maximum.at(latest, q, last)
        return latest

    def _segments(self):
        """Every path's pieces between knots, as arrays with a cell index (for :meth:`clear_from`)."""
        a = self._ready()
        if "pieces" not in a:
            pieces = {key: np.concatenate([part[key] for part in self._pieces]) for key in self._pieces[0]}
            self._piece_buckets.build(self.grid.count)
            pieces["buckets"] = self._piece_buckets
            a["pieces"] = pieces
        return a["pieces"]

    def _add_pieces(self, index, times, x, y):
        if len(times) == 1:
            times, x, y = np.append(times, times), np.append(x, x), np.append(y, y)
        ax, ay, bx, by = x[:-1], y[:-1], x[1:], y[1:]
        dx, dy = bx - ax, by - ay
        span = dx * dx + dy * dy
        n = len(ax)
        grow = self.path_radius[index] + self.reach
        piece, cells = self.grid.boxes(
            np.minimum(ax, bx) - grow, np.minimum(ay, by) - grow, np.maximum(ax, bx) + grow, np.maximum(ay, by) + grow
        )
        self._piece_buckets.add(cells, piece + self._piece_total)
        self._piece_total += n
        self._pieces.append(
            dict(
                ax=ax,
                ay=ay,
                dx=dx,
                dy=dy,
                span=np.where(span > 0, span, 1.0),
                t0=times[:-1],
                t1=times[1:],
                radius=np.full(n, self.path_radius[index]),
                owner=np.full(n, self.path_owner[index]),
            )
        )


def _last_within(s, x, y, pieces, reach):
    """The last time each piece (of ``CrowdIndex._segments`` ``s``) comes within ``reach`` of its point,
    0 where it never does: on a piece the root moves at one velocity, so it is within reach over one
    interval, between the roots u of |a + u d - p| = reach; a piece standing still is, to its end."""
    ex, ey = s["ax"][pieces] - x, s["ay"][pieces] - y
    dx, dy = s["dx"][pieces], s["dy"][pieces]
    qa = dx * dx + dy * dy
    qb = dx * ex + dy * ey
    disc = qb * qb - qa * (ex * ex + ey * ey - reach * reach)
    moving = qa > 1e-18
    root = np.sqrt(np.maximum(disc, 0.0))
    safe = np.where(moving, qa, 1.0)
    enter = np.where(moving, (-qb - root) / safe, 0.0)
    leave = np.where(moving, (-qb + root) / safe, 1.0)
    inside = np.where(moving, (disc > 0.0) & (leave > 0.0) & (enter < 1.0), ex * ex + ey * ey < reach * reach)
    t0, t1 = s["t0"][pieces], s["t1"][pieces]
    return np.where(inside, t0 + np.clip(leave, 0.0, 1.0) * (t1 - t0) - 1e-6, 0.0)


class GoalClock:
    """When each part of a crowd character's goal disk is clear for ever, on a grid: a plan may end in a
    grid cell only once all four of its corners are clear, so the least of the cells' times bounds the
    end time exactly for the goal the search tests (``Others.wait_cost``). A bound taken over every point
    instead is set by slivers: a passer-by who crosses the goal late but misses its rim by a cm leaves a
    bound far below the time any motion can end there, and the search then plays out every way of
    passing the time in between."""

    def __init__(self, index, problem, owner, spacing=GOAL_CLOCK_SPACING):
        gx, gy = problem.goal_position
        radius = problem.goal_radius
        self.centre, self.radius, self.spacing = (gx, gy), radius, spacing
        self.cells = 2 * math.ceil(radius / spacing)
        self.origin = (gx - self.cells / 2 * spacing, gy - self.cells / 2 * spacing)
        k = np.arange(self.cells + 1) * spacing
        px, py = np.meshgrid(self.origin[0] + k, self.origin[1] + k, indexing="ij")
        corners = index.free_times(px.ravel(), py.ravel(), problem.radius + 1e-3, owner).reshape(px.shape)
        self.times = np.maximum.reduce([corners[:-1, :-1], corners[1:, :-1], corners[:-1, 1:], corners[1:, 1:]])
        # the cells the disk reaches into (their nearest point to the centre lies in it, by more than
        # rounding: a cell that only touches the rim is left out, and no plan ends in a cell left out)
        lo_x, lo_y = px[:-1, :-1], py[:-1, :-1]
        nx = np.clip(gx, lo_x, lo_x + spacing) - gx
        ny = np.clip(gy, lo_y, lo_y + spacing) - gy
        self.times[np.hypot(nx, ny) > radius - 1e-9] = np.inf
        self.earliest = float(self.times.min())

    def allows(self, x, y, t):
        """Whether a plan may end at (x, y) at shared time t, as far as the grid says."""
        x, y, t = (np.asarray(v, float) for v in (x, y, t))
        inside = np.hypot(x - self.centre[0], y - self.centre[1]) <= self.radius
        i = np.clip(np.floor((x - self.origin[0]) / self.spacing).astype(np.int64), 0, self.cells - 1)
        j = np.clip(np.floor((y - self.origin[1]) / self.spacing).astype(np.int64), 0, self.cells - 1)
        return ~inside | (t >= self.times[i, j])


class Others:
    """The planner's hook (``Planner(..., others=...)``): other characters as moving disks.

    ``offset``: the planning character's clock starts at this time on the shared clock.
    ``max_speed``: the fastest any other character's root moves (for the planner's sample spacing).
    """

    def __init__(
        self, index, offset, max_speed, owner=-1, cache=None, goal_free=0.0, cost_per_second=0.0, goal_clock=None
    ):
        """``goal_free``: a bound of when the goal is clear somewhere for ever; ``goal_clock`` (a
        GoalClock), which gates where in the goal a plan may end, may raise it to its earliest time."""
        self.goal_clock = goal_clock
        self.goal_free = max(goal_free, goal_clock.earliest) if goal_clock is not None else goal_free
        self.cost_per_second = cost_per_second
        self.index = index
        self.offset = offset
        self.max_speed = max_speed
        self.owner = owner
        self.cache = {} if cache is None else cache
        self._reach_key, self._reach = None, None
        self._broad_calls, self._crowded_share = 0, 0.0  # (a moving average over the broad phase's calls)

    def wait_cost(self, times):
        """A lower bound of the cost left for states at these times (own clock): the plan cannot end
        before ``free_from`` (the goal's earliest time to stand for ever), and no motion costs less per
        second than ``cost_per_second``."""
        return self.cost_per_second * np.maximum(self.goal_free - self.offset - np.asarray(times, float), 0.0)

    def shared(self, key, make):
        """What ``make()`` gives, made once per key for the whole crowd (the key names what it depends on;
        ids of the crowd's shared motion lists, which the crowd keeps alive)."""
        if key not in self.cache:
            self.cache[key] = make()
        return self.cache[key]

    def exclude(self, planner, table, valid, px, py, pt, ca, sa):
        """Clear ``valid`` (states, variants) where a child's samples come too close to another character.

        Every COARSE-th sample first, against each character listed in its cell, with the clearance grown
        by how far the two can move apart in COARSE / 2 samples (this row's sample spacing, that
        character's top speed); then the samples around a coarse one that came close, against only the
        characters it came close to, and of those only the ones far enough from the coarse sample to come
        within reach at the most the two can close in per sample. A row padded to its table's width
        repeats its last sample: samples that are only that padding are left out (they repeat its test)."""
        index = self.index
        # Broad phase: states with no one listed within their children's reach in the bins they span.
        t0 = self.offset + pt
        self._broad_calls += 1
        if self._broad_calls % BROAD_RECHECK == 0 or self._crowded_share < BROAD_CROWDED:
            crowded = index.anyone_near(px, py, table.reach, t0, t0 + float(table.var_duration.max()))
            if len(px):
                self._crowded_share = 0.9 * self._crowded_share + 0.1 * float(crowded.mean())
        else:  # nearly every state has been crowded of late: the broad phase spares none (and changes no answer)
            crowded = np.ones(len(px), bool)
        si, vi = np.nonzero(valid & crowded[:, None])
        if not len(si):
            return
        a = index._ready()
        mx, my, mtau, _ = table.moving
        own_step, clip_step, lo, run_end, keep, last = self._spacing(table)
        rows = table.var_row[vi]
        rate = table.var_rate[vi]
        base = planner.radius_moving
        path_reach, hold_reach = self._reaches(base)
        # One entry per coarse sample of each child (pair: which child, column: which coarse column).
        pair, column = np.nonzero(keep[rows])
        row = rows[pair]
        s = si[pair]
        at = table.coarse_columns[column]
        kx, ky = mx[row, at], my[row, at]
        c, sn = ca[s], sa[s]
        wx = px[s] + c * kx - sn * ky
        wy = py[s] + sn * kx + c * ky
        wt = self.offset + pt[s] + mtau[row, at] / rate[pair]
        spread = (COARSE / 2.0 * own_step[rows])[pair]  # own travel to any sample a coarse one stands for
        seconds = (COARSE / 2.0 * clip_step[rows] / rate)[pair]

        # Per close (coarse sample, other): the distance at the coarse sample and the fine test's reach.
        # A sample m columns away can come at most m * ``step`` closer (own step and the other's travel
        # per column): only those that can come within reach are tested. A coarse sample is one of the
        # samples it stands for: where it hits, its child is out, and nothing more of that child is tested
        # (held poses first: they are fewer, and a child they rule out needs no look at the paths).
        step = own_step[rows][pair]
        dead = np.zeros(len(si), bool)  # children already ruled out by a coarse sample's own hit
        groups = []  # (coarse sample, distance squared, fine reach, step, kind 0 path / 1 hold, item)
        q, holds = index.hold_candidates(wx, wy, self.owner)
        if len(q):
            tq = wt[q]
            sq = seconds[q]
            hfrom, huntil = a["hfrom"][holds], a["huntil"][holds]
            # a pose held over [from, until] may matter to a coarse sample up to ``seconds`` away
            live = (tq >= hfrom - sq) & (tq <= huntil + sq)
            reach_f = hold_reach[holds]
            reach = reach_f + spread[q]
            d2 = (a["hx"][holds] - wx[q]) ** 2 + (a["hy"][holds] - wy[q]) ** 2
            close = live & (d2 < reach * reach)
            own = close & (d2 < reach_f * reach_f) & (tq >= hfrom) & (tq <= huntil)
            dead[pair[q[own]]] = True
            q, holds = q[close], holds[close]
            groups.append((q, d2[close], reach_f[close], step[q], np.ones(len(q), np.int64), holds))
        # Paths: each child's last coarse sample first (the farthest from its parent, which is clear, it is
        # the likeliest to hit), then the other coarse samples of the children still alive.
        last_of_child = np.ones(len(pair), bool)
        last_of_child[:-1] = pair[1:] != pair[:-1]
        for chosen in (last_of_child, ~last_of_child):
            ask = np.nonzero(chosen & ~dead[pair])[0]
            q, paths = index.path_candidates(wx[ask], wy[ask], wt[ask], self.owner)
            if not len(q):
                continue
            q = ask[q]
            ox, oy = index.positions(paths, wt[q])
            speed = a["speed"][paths]
            reach_f = path_reach[paths]
            reach = reach_f + spread[q] + speed * seconds[q]
            d2 = (ox - wx[q]) ** 2 + (oy - wy[q]) ** 2
            close = d2 < reach * reach
            dead[pair[q[close & (d2 < reach_f * reach_f)]]] = True
            q, paths = q[close], paths[close]
            groups.append(
                (
                    q,
                    d2[close],
                    reach_f[close],
                    step[q] + speed[close] * (clip_step[rows] / rate)[pair[q]],
                    np.zeros(len(q), np.int64),
                    paths,
                )
            )
        valid[si[dead], vi[dead]] = False
        if not groups:
            return
        sample, d2, reach, step, kind, item = (np.concatenate(v) for v in zip(*groups))
        keep_on = ~dead[pair[sample]]
        sample, d2, reach, step, kind, item = (v[keep_on] for v in (sample, d2, reach, step, kind, item))
        if not len(sample):
            return
        # The samples each close coarse one stands for (a contiguous run of columns, padding left out),
        # less those it proves clear: |column - centre| * step < distance - reach.
        col, r = column[sample], row[sample]
        centre = np.minimum(table.coarse_columns[col], last[r])  # a padded coarse sample is the last one
        gap = np.sqrt(d2) - reach - 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            least = np.where(gap <= 0.0, 0, np.where(step > 0.0, np.ceil(gap / np.where(step > 0, step, 1.0)), 99))
        least = least.astype(np.int64)
        lo_run, hi_run = lo[col], run_end[r, col]  # [lo_run, hi_run)
        # columns at least ``least`` from the centre: [lo_run, centre - least] and [centre + least, hi_run)
        # (the whole run when least is 0)
        left_hi = np.minimum(centre - least + 1, hi_run)  # exclusive
        left_hi = np.where(least == 0, np.minimum(centre + 1, hi_run), left_hi)
        right_lo = np.maximum(centre + np.maximum(least, 1), lo_run)
        n_left = np.maximum(left_hi - lo_run, 0)
        n_right = np.maximum(hi_run - right_lo, 0)
        starts = np.concatenate([lo_run, right_lo])
        n = np.concatenate([n_left, n_right])
        which = np.concatenate([np.arange(len(sample))] * 2)
        k = np.repeat(which, n)
        fine = np.repeat(starts, n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        sample, kind, item = sample[k], kind[k], item[k]
        pair = pair[sample]
        s, row = si[pair], rows[pair]
        x, y = mx[row, fine], my[row, fine]
        c, sn = ca[s], sa[s]
        fx, fy = px[s] + c * x - sn * y, py[s] + sn * x + c * y
        ft = self.offset + pt[s] + mtau[row, fine] / rate[pair]
        hit = np.zeros(len(pair), bool)
        on_path = kind == 0
        if on_path.any():
            paths = item[on_path]
            ox, oy = index.positions(paths, ft[on_path])
            reach = path_reach[paths]
            hit[on_path] = (ox - fx[on_path]) ** 2 + (oy - fy[on_path]) ** 2 < reach * reach
        held = ~on_path
        if held.any():
            holds = item[held]
            reach = hold_reach[holds]
            t = ft[held]
            hit[held] = (
                ((a["hx"][holds] - fx[held]) ** 2 + (a["hy"][holds] - fy[held]) ** 2 < reach * reach)
                & (t >= a["hfrom"][holds])
                & (t <= a["huntil"][holds])
            )
        valid[s[hit], vi[pair[hit]]] = False

    def _reaches(self, base):
        """The fine test's reach to each path and held pose (``base`` + their radius, + a path's bend), made
        once per character and index size: the per-candidate sums were a good part of each query."""
        index = self.index
        key = ("reaches", base, len(index.path_radius), len(index.hold_radius))
        if self._reach_key != key:
            a = index._ready()
            self._reach_key, self._reach = key, (base + a["radius"] + a["bend"], base + a["hr"])
        return self._reach

    def _spacing(self, table):
        """Per row of a child table: the longest step between its samples (m, relative to the parent),
        the longest in clip time (s); for each coarse column the first column of the run it stands for;
        per (row, coarse column) where that run ends (before the row's padding) and whether it holds any
        of the row's own samples; per row its last own sample's column."""
        key = ("spacing", id(table))
        if key not in self.cache:
            mx, my, mtau, _ = table.moving
            own = np.max(np.hypot(np.diff(mx, axis=1), np.diff(my, axis=1)), axis=1, initial=0.0)
            clip = np.max(np.diff(mtau, axis=1), axis=1, initial=0.0)
            columns = np.arange(len(table.coarse_columns))
            lo = np.searchsorted(table.nearest_coarse, columns, side="left")
            hi = np.searchsorted(table.nearest_coarse, columns, side="right")
            # a row's last own sample: the first with its last clip time (padding repeats it)
            last = np.argmax(mtau >= mtau[:, -1:], axis=1)
            run_end = np.minimum(hi[None, :], last[:, None] + 1)
            keep = lo[None, :] <= last[:, None]
            self.cache[key] = (own, clip, lo, run_end, keep, last, table)  # the table is kept: its id stays its own
        return self.cache[key][:6]

    def heuristic(self, problem, blocking):
        """The distance bound for the planner: the grid's, on cells of ``HEURISTIC_CELL`` (a crowd plans
        one search per character, and the grid's backward search is most of a character's set-up)."""
        if len(blocking) <= 12:
            return VisibilityHeuristic(problem, blocking)
        return DistanceHeuristic(problem, blocking, cell=HEURISTIC_CELL)

    def can_stay(self, planner, x, y, t):
        """Whether the character may end there at t (on its own clock) and stand for ever."""
        t = self.offset + np.asarray(t, float)
        ok = self.index.clear_from(x, y, t, planner.problem.radius + 1e-3, ignore=self.owner)
        if self.goal_clock is not None:
            ok &= self.goal_clock.allows(x, y, t)
        return ok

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
