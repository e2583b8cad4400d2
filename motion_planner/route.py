"""Routes (formats.md, "Routes"): waypoints passed in order and a corridor the root never leaves.

The planner's state counts the waypoints passed so far (a waypoint counts when a motion *ends* within
its radius, the next one only after it), and a corridor is a constraint on the root, checked at the
same root samples as the obstacles against a precomputed grid of distances to the polyline. The
heuristic is the remaining route's length: along the corridor (a distance field over the corridor's
cells, from the goal) and through the waypoints still to pass, never the straight line alone.
"""

import math

import numpy as np

from . import trajectory
from .geometry import buried_in
from .heuristic import DistanceHeuristic
from .problem import ProblemError

GRID_CELL = 0.1  # m: the corridor distance grid at most; a fifteenth of the half width where that is finer
MAX_GRID_CELLS = 3_000_000
FIELD_CELL = 0.2  # m: the distance field along the corridor (the heuristic)
COARSE = 4  # the corridor test tries every COARSE-th root sample first


def polyline_distance(points, x, y, arc=False):
    """Exact distance of each point (x, y) to the polyline ``points`` (n, 2); with ``arc``, also the
    arc length along the polyline of the nearest point on it."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    shape = np.broadcast(x, y).shape
    px, py = np.broadcast_to(x, shape).ravel(), np.broadcast_to(y, shape).ravel()
    a, ab = points[:-1], np.diff(points, axis=0)
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
    starts = np.concatenate(([0.0], np.cumsum(np.sqrt(np.sum(ab * ab, axis=1)))))[:-1]
    best = np.empty(len(px))
    where = np.empty(len(px))
    chunk = max(1, 2_000_000 // len(a))
    for s in range(0, len(px), chunk):
        qx, qy = px[s : s + chunk, None], py[s : s + chunk, None]
        dx, dy = qx - a[:, 0], qy - a[:, 1]
        t = np.clip((dx * ab[:, 0] + dy * ab[:, 1]) / length2, 0.0, 1.0)
        dx -= t * ab[:, 0]
        dy -= t * ab[:, 1]
        d2 = dx * dx + dy * dy
        if not arc:
            best[s : s + chunk] = np.sqrt(d2.min(axis=1))
            continue
        k = np.argmin(d2, axis=1)
        rows = np.arange(len(k))
        best[s : s + chunk] = np.sqrt(d2[rows, k])
        where[s : s + chunk] = starts[k] + t[rows, k] * np.sqrt(length2[k])
    if arc:
        return best.reshape(shape), where.reshape(shape)
    return best.reshape(shape)


def polyline_length(points):
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


class CorridorGrid:
    """Distances to the corridor's polyline at the nodes of a grid around it (inf beyond half_width plus
    a cell), for bounds of the distance at any point: the distance is 1-Lipschitz, so a point's lies
    within its nearest node's distance plus or minus how far the point is from that node."""

    def __init__(self, corridor):
        self.points, self.half_width = corridor.points, corridor.half_width
        reach = self.half_width
        lo, hi = self.points.min(axis=0), self.points.max(axis=0)
        cell = min(GRID_CELL, max(0.015, self.half_width / 15.0))
        area = (hi[0] - lo[0] + 2 * reach + 0.5) * (hi[1] - lo[1] + 2 * reach + 0.5)
        self.cell = cell = max(cell, math.sqrt(area / MAX_GRID_CELLS))
        band = reach + 2 * cell + FIELD_CELL  # every node this near the polyline gets its distance (the field's
        # cells are closed by the lower bound at their centres: it must be finite up to half a diagonal out)
        self.origin = lo - band
        self.nx, self.ny = np.ceil((hi - lo + 2 * band) / cell).astype(int) + 1
        self.distance = np.full((self.ny, self.nx), np.inf)
        xs, ys = self.origin[0] + np.arange(self.nx) * cell, self.origin[1] + np.arange(self.ny) * cell
        # Pieces of the polyline about as long as the band is wide, each over the nodes of its own box.
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(self.points, axis=0).T))))
        cuts = np.unique(np.append(np.searchsorted(arc, np.arange(0.0, arc[-1], max(band, 0.5))), len(arc) - 1))
        for i, j in zip(cuts[:-1], cuts[1:]):
            piece = self.points[i : j + 1]
            (x0, y0), (x1, y1) = piece.min(axis=0) - band, piece.max(axis=0) + band
            c0, c1 = np.searchsorted(xs, [x0, x1])
            r0, r1 = np.searchsorted(ys, [y0, y1])
            if c0 >= c1 or r0 >= r1:
                continue
            d = polyline_distance(piece, xs[None, c0:c1], ys[r0:r1, None])
            window = self.distance[r0:r1, c0:c1]
            np.minimum(window, d, out=window)

    def inside_cells(self, limit, strict_by):
        """Lookups of the cells (each ``cell`` wide, centred on the nodes) every point of which lies within
        ``limit`` of the polyline, and within ``limit - strict_by``; :meth:`inside` reads them."""
        self._inside = [self.distance + self.cell / math.sqrt(2.0) <= limit - by for by in (0.0, strict_by)]
        for inside in self._inside:  # the border: where points off the grid are clipped to
            inside[[0, -1], :] = False
            inside[:, [0, -1]] = False

    def inside(self, x, y, both=False):
        """Whether each point surely lies within the limit of :meth:`inside_cells` (and with ``both``, also
        whether within the strict limit)."""
        col = np.clip(np.rint((x - self.origin[0]) * (1.0 / self.cell)).astype(np.int64), 0, self.nx - 1)
        row = np.clip(np.rint((y - self.origin[1]) * (1.0 / self.cell)).astype(np.int64), 0, self.ny - 1)
        index = row * self.nx + col
        if both:
            return self._inside[0].ravel()[index], self._inside[1].ravel()[index]
        return self._inside[0].ravel()[index]

    def extent(self, margin=0.0):
        """(lo, hi) corners of the corridor (half_width around the polyline) grown by ``margin``."""
        reach = self.half_width + margin
        return self.points.min(axis=0) - reach, self.points.max(axis=0) + reach

    def _nearest(self, x, y):
        col = np.rint((x - self.origin[0]) / self.cell).astype(np.int64)
        row = np.rint((y - self.origin[1]) / self.cell).astype(np.int64)
        inside = (col >= 0) & (col < self.nx) & (row >= 0) & (row < self.ny)
        col, row = np.clip(col, 0, self.nx - 1), np.clip(row, 0, self.ny - 1)
        offset = np.hypot(x - (self.origin[0] + col * self.cell), y - (self.origin[1] + row * self.cell))
        return np.where(inside, self.distance[row, col], np.inf), offset

    def upper(self, x, y):
        """At least the distance of each point to the polyline (inf: surely farther than half_width)."""
        d, offset = self._nearest(np.asarray(x, float), np.asarray(y, float))
        return d + offset

    def lower(self, x, y):
        """At most the distance of each point to the polyline (inf: farther than half_width + a cell)."""
        d, offset = self._nearest(np.asarray(x, float), np.asarray(y, float))
        return d - offset


def check_route(problem):
    """Route input no plan can satisfy, as a :class:`ProblemError` naming the field: a waypoint inside an
    obstacle, a corridor that does not hold the start, a waypoint or the goal out of the corridor's reach."""
    corridor = problem.corridor
    for i, waypoint in enumerate(problem.waypoints):
        j = buried_in(problem.obstacles, *waypoint.position, waypoint.radius, problem.radius)
        if j is not None:
            label = f"waypoint \"{waypoint.name}\"" if waypoint.name else "the waypoint"
            raise ProblemError(
                f"waypoints[{i}].position",
                f"{label} lies inside obstacle \"{problem.obstacles[j].name}\" "
                f"(obstacles[{j}]): no pose within its radius is clear of it; move the waypoint "
                "or the obstacle",
            )
    if corridor is None:
        return
    hw = corridor.half_width
    d = float(polyline_distance(corridor.points, *problem.start_position))
    if d > hw:
        raise ProblemError(
            "corridor",
            f"the corridor does not contain the start: the character stands {d:.2f} m "
            f"from the route, more than its half width {hw:g} m; move the character onto the route, "
            "start the route where the character stands, or widen it",
        )
    for i, waypoint in enumerate(problem.waypoints):
        d = float(polyline_distance(corridor.points, *waypoint.position))
        if d - waypoint.radius > hw:
            label = f"waypoint \"{waypoint.name}\"" if waypoint.name else "the waypoint"
            raise ProblemError(
                f"waypoints[{i}].position",
                f"{label} lies outside the corridor ({d:.2f} m from the "
                f"route, more than its half width {hw:g} m plus the waypoint's radius); move it "
                "onto the route",
            )
    d = float(polyline_distance(corridor.points, *problem.goal_position))
    if d - problem.goal_radius > hw:
        raise ProblemError(
            "goal.position",
            f"the goal lies outside the corridor ({d:.2f} m from the route, more "
            f"than its half width {hw:g} m plus the goal radius); move the goal onto the route or "
            "end the route at the goal",
        )


class RouteHeuristic:
    """Lower bounds of the path length left: the obstacle heuristic's, the distance along the corridor
    (a :class:`DistanceHeuristic` whose open cells are the corridor's), and, while waypoints are still
    to pass, the shortest tour through the waypoint disks still to pass and on to the goal.

    The tour: a shortest path from outside a disk visits it first at its boundary, and the rest of a tour
    is 1-Lipschitz in where it starts, so with each disk's boundary sampled at TOUR_SAMPLES points no
    more than ``delta`` from any boundary point, the best tour over the samples, less 2 ``delta`` per disk,
    bounds every tour from below (a disk holding the query point may also be passed where it stands).
    The set-up works that out from each sample; a search's states, of which there are many, take their
    distance to the next disk plus the least tour on from its samples (the waypoint legs' bound in
    :class:`WaypointLegs`, which knows more, is dearer to work out from every sample).
    """

    TOUR_SAMPLES = 96

    def __init__(self, problem, base, blocking, grid):
        self.base = base
        self.field = None
        if grid is not None:
            self.field = DistanceHeuristic(problem, blocking, cell=FIELD_CELL, corridor=grid)
        self.goal, self.goal_radius = np.asarray(problem.goal_position, float), problem.goal_radius
        waypoints = problem.waypoints
        self.count = len(waypoints)
        angles = np.linspace(0.0, 2.0 * math.pi, self.TOUR_SAMPLES, endpoint=False)
        self.centre = np.array([w.position for w in waypoints], float).reshape(-1, 2)
        self.radius = np.array([w.radius for w in waypoints], float)
        self.delta = 2.0 * self.radius * math.sin(math.pi / (2 * self.TOUR_SAMPLES))
        self.sx = self.centre[:, 0, None] + self.radius[:, None] * np.cos(angles)
        self.sy = self.centre[:, 1, None] + self.radius[:, None] * np.sin(angles)
        self.rest = np.zeros((self.count, self.TOUR_SAMPLES))  # tour on from each sample of disk k (k passed)
        for k in reversed(range(self.count)):
            self.rest[k] = self._tour(self.sx[k], self.sy[k], np.full(self.TOUR_SAMPLES, k + 1), exact=True)
        self.least_tour = self.rest.min(axis=1)  # a length, on from disk k
        finite = self.rest[np.isfinite(self.rest)]
        longest = float(finite.max()) + 2 * float(self.radius.max()) if len(finite) else 0.0
        if grid is not None:
            longest = max(longest, 2.0 * polyline_length(grid.points))
        self.max_distance = base.max_distance + 2.0 * longest + 4.0

    def _to_goal(self, xs, ys):
        d = np.maximum(
            self.base.lower_bounds(xs, ys), np.hypot(xs - self.goal[0], ys - self.goal[1]) - self.goal_radius
        )
        if self.field is not None:
            d = np.maximum(d, self.field.lower_bounds(xs, ys))
        return np.maximum(d, 0.0)

    def _cones(self, k, px, py):
        """The best tour over disk k's samples from each point: the least of (distance to a sample + the
        tour on from it), before the 2 ``delta`` that makes it a bound."""
        via = np.subtract.outer(px, self.sx[k])  # the distance to each sample, then the tour on: in place
        via *= via
        dy = np.subtract.outer(py, self.sy[k])
        dy *= dy
        via += dy
        np.sqrt(via, out=via)
        via += self.rest[k]
        return via.min(axis=1)

    def _tour(self, xs, ys, passed, exact=False):
        """Lower bounds of the tour from each point through the disks from ``passed`` on to the goal:
        over the next disk's samples where ``exact``, else by the distance to that disk (no more)."""
        out = self._to_goal(xs, ys)
        at = np.nonzero(passed < self.count)[0]
        if not len(at):
            return out
        ks, px, py = passed[at], xs[at], ys[at]
        gap = np.hypot(px - self.centre[ks, 0], py - self.centre[ks, 1]) - self.radius[ks]
        if exact:
            best = np.empty(len(at))
            for k in np.unique(ks).tolist():
                these = np.nonzero(ks == k)[0]
                best[these] = self._cones(k, px[these], py[these])
        else:  # no sample lies nearer than the disk
            best = np.maximum(gap, 0.0) + self.least_tour[ks]
        tour = np.maximum(best - 2.0 * self.delta[ks], 0.0)
        inside = gap <= 0.0
        if inside.any():  # the disk may be visited where the point stands
            tour[inside] = np.minimum(tour[inside], self._tour(px[inside], py[inside], ks[inside] + 1, exact))
        out[at] = np.maximum(out[at], tour)
        return out

    def lower_bounds(self, xs, ys, passed=None, exact=False):
        """Lower bounds of the path length left, with the waypoints passed (``exact``: over the next
        disk's samples, for a few points)."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        if self.count and passed is not None:
            return self._tour(xs, ys, np.asarray(passed), exact)
        return self._to_goal(xs, ys)

    def corridor_closed(self, x, y):
        """Whether the corridor field proves the goal unreachable from this point."""
        return self.field is not None and not math.isfinite(float(self.field.lower_bounds([x], [y])[0]))


class WaypointLegs:
    """Lower bounds of the cost left while waypoints are still to pass, that know motions come whole
    between them.

    A waypoint counts where a motion ends in its disk, so the motions after a state part into legs: to
    a point in the next disk, from there to a point in the one after, and so on to the goal. A leg whose
    root paths add up to L m spans at most L m, so it costs at least ``leg_cost`` of its straight span:
    the cheapest chain of whole motions that covers it (5 m of 2 m jogs takes three, or two and a walk
    with their transitions, which cost per metre alone does not know). Each disk's interior is sampled
    on a square grid, every point of it within ``delta`` of a sample: spans between samples, less
    ``delta`` at each end, are no longer than the true ones, and ``leg_cost`` grows with the span, so
    the least sum over the samples bounds the legs after the next disk from below. A state's own leg,
    from the motion it is in, spans at least its distance to the disk, whichever sample the rest starts
    from: one lookup a state.
    """

    SPACING = 0.05  # m between samples, or wider where a disk would get more than SAMPLES ...
    SAMPLES = 400
    MAX_PAIRS = 2_000_000  # ... or more sample pairs over all legs than this (long routes)

    def __init__(self, heuristic, legs, goal_cost):
        """``legs``: a :class:`CoverageCost` of chains that may end in any motion; ``goal_cost(span)``:
        the cheapest chain covering the span that ends the plan, after any motion."""
        self.count, self.first_leg, self.leg_cost = heuristic.count, legs.cost, legs.least
        self.centre, self.radius = heuristic.centre, heuristic.radius
        samples, deltas = [], []
        per_disk = max(16.0, min(self.SAMPLES, math.sqrt(self.MAX_PAIRS / max(1, self.count - 1))))
        for (cx, cy), r in zip(self.centre, self.radius):
            spacing = max(self.SPACING, 2.0 * r * math.sqrt(1.0 / per_disk), 1e-6)
            delta = spacing / math.sqrt(2.0)  # the farthest a point is from its square's nearest corner
            u = np.arange(-math.floor(r / spacing) - 1, math.floor(r / spacing) + 2) * spacing
            gx, gy = np.meshgrid(u, u)
            keep = np.hypot(gx, gy) <= r + delta  # a disk point's nearest sample lies within delta of it
            samples.append(np.stack([cx + gx[keep], cy + gy[keep]], axis=1))
            deltas.append(delta)
        last = samples[-1]
        rest = goal_cost(np.maximum(heuristic._to_goal(last[:, 0], last[:, 1]) - deltas[-1], 0.0))
        self.least_rest = np.zeros(self.count)  # from disk k on, over its samples
        self.least_rest[-1] = rest.min()
        for k in reversed(range(self.count - 1)):
            here, there = samples[k], samples[k + 1]
            span = np.hypot(here[:, None, 0] - there[None, :, 0], here[:, None, 1] - there[None, :, 1])
            span -= deltas[k] + deltas[k + 1]
            rest = (self.leg_cost(span) + rest[None, :]).min(axis=1)
            self.least_rest[k] = rest.min()

    def bounds(self, rows, xs, ys, passed):
        """Lower bounds of the cost left from states in these motions (rows of the coverage table) at
        (xs, ys) having passed ``passed`` (0 where all have been: the goal's bounds are the planner's)."""
        out = np.zeros(len(xs))
        at = np.nonzero(passed < self.count)[0]
        if len(at):
            k = passed[at]
            span = np.hypot(xs[at] - self.centre[k, 0], ys[at] - self.centre[k, 1]) - self.radius[k]
            out[at] = self.first_leg(rows[at], np.maximum(span, 0.0)) + self.least_rest[k]
        return out


# What the planner adds to half_width's complement so that clear samples mean a clear path: a root path
# point between two samples s apart lies within s/2 of one of them (the distance is 1-Lipschitz), plus the
# bend tolerance of the samples and numerical slack.
def corridor_margin(sample_step, bend_tolerance, numeric):
    return sample_step / 2.0 + bend_tolerance + numeric


class Route:
    """The planner's side of a route: waypoint counting and the corridor test of children."""

    def __init__(self, problem, margin, sample_step):
        self.problem = problem
        self.count = len(problem.waypoints)
        self.wx = np.array([w.position[0] for w in problem.waypoints], float)
        self.wy = np.array([w.position[1] for w in problem.waypoints], float)
        self.wr = np.array([w.radius for w in problem.waypoints], float)
        self.grid = CorridorGrid(problem.corridor) if problem.corridor is not None else None
        self.limit = problem.corridor.half_width - margin if problem.corridor is not None else None
        if self.grid is not None:
            self.grid.inside_cells(self.limit, COARSE / 2 * sample_step)

    def advance(self, passed, xs, ys):
        """Waypoints passed after motions ending at (xs, ys) by states that had passed ``passed``."""
        passed = np.array(passed, np.int64)
        for _ in range(self.count):
            k = np.minimum(passed, self.count - 1)
            hit = (passed < self.count) & (np.hypot(xs - self.wx[k], ys - self.wy[k]) <= self.wr[k])
            if not hit.any():
                break
            passed += hit
        return passed

    def reject(self, ok, px, py, ca, sa, cx, cy, table):
        """Clear ``ok`` (states, rows) where a child's root leaves the corridor at one of its samples. A row
        whose circle (centre cx, cy, radius table.circle_r) lies inside the corridor needs no samples."""
        if self.grid is None:
            return
        s, row = np.nonzero(ok & (self.grid.upper(cx, cy) + table.circle_r > self.limit))
        if not len(s):
            return
        # Every COARSE-th sample first, against the limit less how far the samples between stray from
        # them (at most COARSE/2 sample steps of path); only the pairs where that fails get every sample.
        columns = np.unique(np.append(np.arange(0, table.x.shape[1], COARSE), table.x.shape[1] - 1))
        c, sn = ca[s, None], sa[s, None]
        kx, ky = table.x[row[:, None], columns], table.y[row[:, None], columns]
        inside, strict = self.grid.inside(px[s, None] + c * kx - sn * ky, py[s, None] + sn * kx + c * ky, both=True)
        out = ~inside.all(axis=1)  # a coarse sample fails the test every sample must pass
        ok[s[out], row[out]] = False
        unsure = ~out & ~strict.all(axis=1)
        s, row = s[unsure], row[unsure]
        if not len(s):
            return
        c, sn = ca[s, None], sa[s, None]
        x = px[s, None] + c * table.x[row] - sn * table.y[row]
        y = py[s, None] + sn * table.x[row] + c * table.y[row]
        out = ~self.grid.inside(x, y).all(axis=1)
        ok[s[out], row[out]] = False

    def passed_list(self, counts):
        """``waypoints_passed`` from the passed counts at the start and after each segment."""
        out = []
        for index in range(1, len(counts)):
            out += [index - 1] * int(counts[index] - counts[index - 1])
        return out

    def exhausted_message(self, horizon, states):
        """Why the search ran dry, for a route: with a corridor, how far along it the search got (the
        state farthest along, of at most 4000 spread over all) and where."""
        corridor = self.problem.corridor
        if corridor is None:
            return (
                f"no path passes the {self.count} waypoint(s) in order within the horizon of {horizon:g} s; "
                "move the waypoints, or allow more motions or turns"
            )
        ids = np.arange(0, states.count, max(1, states.count // 4000))
        _, along = polyline_distance(corridor.points, states.x[ids], states.y[ids], arc=True)
        k = int(np.argmax(along))
        x, y = float(states.x[ids[k]]), float(states.y[ids[k]])
        length = polyline_length(corridor.points)
        if along[k] >= length - corridor.half_width - self.problem.goal_radius:
            most = int(states.passed[: states.count].max()) if self.count else 0
            what = [f"passes the waypoints in order (the best passed {most} of {self.count})"] if self.count else []
            if self.problem.goal_heading is not None:
                what.append("arrives facing the goal heading")
            if self.problem.goal_motions is not None:
                what.append(f"ends in one of {self.problem.goal_motions}")
            return (
                f"the search reached the end of the corridor (half width {corridor.half_width:g} m), but no "
                f"sequence of motions inside it {' and '.join(what) or 'ends in the goal'}; give the waypoints or "
                "the goal more room (a larger radius or a wider corridor), or add motions that turn more sharply"
            )
        reach = max((trajectory.path_length(m) for m in self.problem.motions), default=0.0)
        if along[k] >= length - corridor.half_width - self.problem.goal_radius - reach:
            return (
                f"no sequence of motions stays inside the corridor (half width {corridor.half_width:g} m) to its "
                f"end: the best got {float(along[k]):.1f} m of the route's {length:.1f} m, less than the longest "
                f"motion ({reach:.2f} m) short of it, and every motion from there runs out of the corridor's end "
                "or past the goal; end the route a little beyond the goal, give the goal a larger radius, or add "
                "a shorter motion (an idle, or a short step)"
            )
        return (
            f"no sequence of motions stays inside the corridor (half width {corridor.half_width:g} m) all the "
            f"way: the best got {float(along[k]):.1f} m of the route's {length:.1f} m, "
            f"to ({x:.2f}, {y:.2f}), where the route turns tighter than the clips can follow; widen the "
            "corridor, smooth the route there, or add motions that turn more sharply"
        )


class RouteCheck:
    """The checker's side (formats.md: waypoints held exactly as the goal, the corridor at the checker's
    samples with 1 cm slack): fed each segment's samples in order, it lists what breaks the route."""

    CORRIDOR_TOLERANCE = 0.01  # m
    POSITION_TOLERANCE = 1e-3  # m, as the goal's

    def __init__(self, problem):
        self.problem = problem
        self.passed = []  # segment index at whose end each waypoint was passed
        self.early = {}  # waypoint -> (segment, time) of a segment end in it before its turn came

    def segment(self, index, wx, wy, times):
        errors = []
        corridor = self.problem.corridor
        if corridor is not None:
            d = polyline_distance(corridor.points, wx, wy)
            if d.max() > corridor.half_width + self.CORRIDOR_TOLERANCE:
                k = int(np.argmax(d > corridor.half_width + self.CORRIDOR_TOLERANCE))
                errors.append(
                    f"segments[{index}]: the root leaves the corridor at t={times[k]:.3f} s: "
                    f"{d[k]:.3f} m from the route, more than its half width {corridor.half_width:g} m"
                )
        waypoints = self.problem.waypoints
        x, y, t = float(wx[-1]), float(wy[-1]), float(times[-1])
        while len(self.passed) < len(waypoints):
            w = waypoints[len(self.passed)]
            if math.hypot(x - w.position[0], y - w.position[1]) > w.radius + self.POSITION_TOLERANCE:
                break
            self.passed.append(index)
        for k in range(len(self.passed) + 1, len(waypoints)):
            w = waypoints[k]
            if k not in self.early and math.hypot(x - w.position[0], y - w.position[1]) <= w.radius:
                self.early[k] = (index, t)
        return errors

    def final(self, plan):
        errors = []
        waypoints = self.problem.waypoints
        if len(self.passed) < len(waypoints):
            k = len(self.passed)
            later = sorted(j for j in self.early if j > k)
            if later:
                index, t = self.early[later[0]]
                errors.append(
                    f"waypoints[{k}]: skipped: segments[{index}] ends in waypoints[{later[0]}] at "
                    f"t={t:.3f} s, but no segment end passes waypoints[{k}] before the plan ends"
                )
            else:
                errors.append(
                    f"waypoints[{k}]: never passed: no segment after "
                    + (f"segments[{self.passed[-1]}]" if self.passed else "the start")
                    + f" ends within its radius {waypoints[k].radius:g} m"
                )
        claimed = plan.get("waypoints_passed")
        if claimed is not None and list(claimed) != self.passed:
            errors.append(f"waypoints_passed: {claimed} but replaying the segments passes them at {self.passed}")
        return errors
