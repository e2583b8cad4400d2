"""Obstacle-aware lower bounds of the distance left to the goal disk, and of the cost to cover it.

Two distance bounds, both around the static obstacles no jump clears: :class:`VisibilityHeuristic`,
exact round rectangles that lie inside what the disk must avoid (while obstacles are few), and
:class:`DistanceHeuristic`, a grid for cluttered scenes. The grid marks cells that the character's
disk cannot touch at all: the cell centre lies within (radius - half-diagonal) of an obstacle, or of
the bounds' edge. Every other cell stays open, so gaps the disk fits through stay open, and grid
distances never exceed real ones by more than the 16-connected excess (2.75%), which is divided out.
Its distances come from a backward Dijkstra from the goal by buckets one cell wide (Dial's algorithm:
each bucket is final at once, so it is expanded in array operations), resumed only as far as the
planner's queries need.

:class:`CoverageCost` turns a distance into the cheapest cost of covering it with whole motions. The
rest bound what turning costs on top: :class:`HeadingDeficit` the path a goal heading takes while moving,
:class:`LatticeDirections` the zigzag a heading lattice forces, and :class:`ArrivalBound` facing the way
and arriving, over the behaviour graph.
"""

import math

import numpy as np

from .geometry import rect_excess, rect_signed_distance

SQRT2 = math.sqrt(2.0)
# 16-connected moves (straight, diagonal, knight). The widest angle between neighbouring move directions
# is atan(1/2) = 26.57 degrees, so a grid path is at most 1/cos(13.28 deg) = 2.75% longer than straight.
GRID_EXCESS = 1.0 / math.cos(math.atan(0.5) / 2.0)
MAX_CELLS = 400_000


class DistanceHeuristic:
    def __init__(self, problem, blocking, *, cell=0.2, margin=2.0, corridor=None):
        """``blocking``: an ObstacleSet of the static obstacles no jump can clear. ``corridor``: a
        route.CorridorGrid; then only cells that may hold a root within the corridor are open."""
        self.goal = np.asarray(problem.goal_position, float)
        self.goal_radius = problem.goal_radius
        radius = problem.radius
        if corridor is not None:
            (xmin, ymin), (xmax, ymax) = corridor.extent(margin=cell)
        elif problem.bounds is not None:
            xmin, ymin, xmax, ymax = problem.bounds
        else:
            points = [problem.start_position, problem.goal_position]
            for i in range(len(blocking)):
                c, r = blocking.swept_circle(i)
                points += [(c[0] - r, c[1] - r), (c[0] + r, c[1] + r)]
            pts = np.asarray(points, float)
            xmin, ymin = pts.min(axis=0) - margin - radius
            xmax, ymax = pts.max(axis=0) + margin + radius
        area = (xmax - xmin) * (ymax - ymin)
        self.cell = cell = max(cell, math.sqrt(area / MAX_CELLS))
        self.origin = (xmin, ymin)
        self.nx = nx = max(1, int(math.ceil((xmax - xmin) / cell)))
        self.ny = ny = max(1, int(math.ceil((ymax - ymin) / cell)))
        self.width = nx + 2  # one blocked cell of padding all round
        self.max_distance = 2.0 * math.hypot(xmax - xmin, ymax - ymin)
        half_diagonal = cell * SQRT2 / 2.0
        self.slack = 2.0 * cell
        inflate = radius - half_diagonal

        cx = xmin + (np.arange(nx) + 0.5) * cell
        cy = ymin + (np.arange(ny) + 0.5) * cell
        blocked = np.ones((ny + 2, nx + 2), bool)
        inner = np.zeros((ny, nx), bool)
        for i in range(len(blocking)):
            center, reach = blocking.center[i], blocking.bounding_radius[i] + max(inflate, 0.0)
            c0, c1 = np.searchsorted(cx, [center[0] - reach, center[0] + reach])
            r0, r1 = np.searchsorted(cy, [center[1] - reach, center[1] + reach])
            if c0 >= c1 or r0 >= r1:
                continue
            gx, gy = np.meshgrid(cx[c0:c1], cy[r0:r1])
            sd = rect_signed_distance(
                gx, gy, center[0], center[1], blocking.angle[i], blocking.half[i, 0], blocking.half[i, 1]
            )
            inner[r0:r1, c0:c1] |= sd < inflate
        if problem.bounds is not None:
            bx, by = np.meshgrid(cx, cy)
            xmin_b, ymin_b, xmax_b, ymax_b = problem.bounds
            inside = np.minimum.reduce([bx - xmin_b, by - ymin_b, xmax_b - bx, ymax_b - by])
            inner |= inside < inflate
        if corridor is not None:
            bx, by = np.meshgrid(cx, cy)
            inner |= corridor.lower(bx, by) > corridor.half_width + half_diagonal
        blocked[1:-1, 1:-1] = inner
        self.blocked = blocked.ravel()
        size = self.blocked.size
        self.g = np.full(size, math.inf)
        self.closed = np.zeros(size, bool)
        w = self.width
        # (offset, length, the two cells a knight move passes between: one of them must be open)
        self.neighbours = [
            (1, cell, 0, 0),
            (-1, cell, 0, 0),
            (w, cell, 0, 0),
            (-w, cell, 0, 0),
            (w + 1, cell * SQRT2, 0, 0),
            (w - 1, cell * SQRT2, 0, 0),
            (-w + 1, cell * SQRT2, 0, 0),
            (-w - 1, cell * SQRT2, 0, 0),
        ]
        knight = cell * math.sqrt(5.0)
        for dr, dc in ((1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1)):
            # the move from (0, 0) to (dr, dc) crosses the cells at half-way, rounded both ways
            a = (dr // 2 if abs(dr) == 2 else 0) * w + (dc // 2 if abs(dc) == 2 else 0)
            b = (dr if abs(dr) == 1 else dr // 2) * w + (dc if abs(dc) == 1 else dc // 2)
            self.neighbours.append((dr * w + dc, knight, a, b))

        # Dijkstra from the goal disk by buckets one cell wide (Dial): every move is at least a cell long,
        # so a whole bucket is final at once and is expanded in array operations. Resumed only until the
        # cells the planner asks about are final.
        self.tentative = np.full(size, math.inf)  # g of the cells reached but not final
        neighbours = self.neighbours
        self.offsets = np.array([n[0] for n in neighbours], np.int64)
        self.steps = np.array([n[1] for n in neighbours])
        via = np.array([(n[2], n[3]) for n in neighbours], np.int64)
        self.knight = via[:, 0] != via[:, 1]
        self.knight_via = via[self.knight][None, :, :]  # (1, knight moves, the two cells between)
        gx, gy = np.meshgrid(cx, cy)
        d = np.hypot(gx - self.goal[0], gy - self.goal[1]).ravel()
        seeds = np.nonzero(d <= self.goal_radius + cell)[0]
        index = (seeds // nx + 1) * w + seeds % nx + 1
        keep = ~self.blocked[index]
        self.g[index[keep]] = self.tentative[index[keep]] = np.maximum(0.0, d[seeds[keep]] - self.goal_radius)
        self.frontier = index[keep]  # the cells with a finite tentative g, so no bucket scans the whole grid
        self.in_frontier = np.zeros(size, bool)
        self.in_frontier[self.frontier] = True

    def _resume(self, targets):
        """Make cells final, a bucket at a time, until every one of ``targets`` is (or nothing more is
        reachable); each bucket toward all 16 neighbours in one pass."""
        g, closed, blocked, tentative, in_frontier = self.g, self.closed, self.blocked, self.tentative, self.in_frontier
        size = len(blocked)
        while not closed[targets].all():
            frontier = self.frontier
            if not len(frontier):
                return
            values = tentative[frontier]
            take = values < values.min() + self.cell
            bucket = frontier[take]
            self.frontier = frontier[~take]
            in_frontier[bucket] = False
            closed[bucket] = True
            tentative[bucket] = math.inf
            base = g[bucket]
            n = bucket[:, None] + self.offsets  # (bucket, move)
            ok = (n >= 0) & (n < size)
            n = np.where(ok, n, 0)
            ok &= ~blocked[n] & ~closed[n]
            # a knight's move passes between two cells: one of them must be open
            between = bucket[:, None, None] + self.knight_via
            ok[:, self.knight] &= ~(blocked[between[..., 0]] & blocked[between[..., 1]])
            if not ok.any():
                continue
            n, reached = n[ok], (base[:, None] + self.steps)[ok]
            np.minimum.at(g, n, reached)
            tentative[n] = g[n]
            fresh = n[~in_frontier[n]]
            if len(fresh):
                fresh = np.unique(fresh)
                in_frontier[fresh] = True
                self.frontier = np.concatenate([self.frontier, fresh])

    def lower_bounds(self, xs, ys):
        """Lower bounds of the path length from each point to the goal disk (inf: unreachable)."""
        xs = np.asarray(xs, float)
        ys = np.asarray(ys, float)
        euclid = np.maximum(np.hypot(xs - self.goal[0], ys - self.goal[1]) - self.goal_radius, 0.0)
        cols = np.floor((xs - self.origin[0]) / self.cell).astype(np.int64)
        rows = np.floor((ys - self.origin[1]) / self.cell).astype(np.int64)
        inside = (cols >= 0) & (cols < self.nx) & (rows >= 0) & (rows < self.ny)
        result = euclid.copy()
        if not inside.any():
            return result
        index = (rows[inside] + 1) * self.width + cols[inside] + 1
        wanted = index[~self.closed[index] & ~self.blocked[index]]
        if len(wanted):
            self._resume(wanted)
        g = np.where(self.closed[index], self.g[index], math.inf)
        g = np.where(self.blocked[index], 0.0, g)  # a point in a fully blocked cell: fall back to Euclid
        grid = np.where(np.isinf(g), math.inf, g / GRID_EXCESS - self.slack)
        result[inside] = np.maximum(euclid[inside], grid)
        return result


class VisibilityHeuristic:
    """Exact shortest path length to the goal disk around rectangles that lie inside the obstacles' reach.

    The disk of radius r centred anywhere in a rectangle grown by r/sqrt(2) on each side touches the
    rectangle (its corners are r from the original's), so those grown rectangles are a subset of what
    the disk's centre must avoid, and the shortest path around them, bending only at their corners,
    is a lower bound of the real one. A point's distance is the cheapest of going straight to the goal
    or straight to a corner it sees, plus that corner's distance (Dijkstra over the visibility graph).
    Exact where the grid is approximate, and cheap while obstacles are few; :func:`distance_heuristic`
    picks the grid for cluttered scenes.
    """

    GROW = 1.0 / math.sqrt(2.0)
    EPS = 1e-9

    def __init__(self, problem, blocking):
        self.goal = np.asarray(problem.goal_position, float)
        self.goal_radius = problem.goal_radius
        grow = problem.radius * self.GROW - 1e-4
        centers, cos, sin = blocking.center, blocking.cos, blocking.sin
        hx, hy = blocking.half[:, 0] + grow, blocking.half[:, 1] + grow
        # Rectangles reaching into the goal disk are left out: then the straight way from any point of the
        # disk to its centre is open, and distance-to-centre minus the goal radius stays a lower bound.
        near_goal = (
            rect_signed_distance(self.goal[0], self.goal[1], centers[:, 0], centers[:, 1], blocking.angle, hx, hy)
            < self.goal_radius
        )
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], float)  # counter-clockwise
        lx, ly = signs[None, :, 0] * hx[:, None], signs[None, :, 1] * hy[:, None]
        corners = np.stack(
            [
                centers[:, None, 0] + cos[:, None] * lx - sin[:, None] * ly,
                centers[:, None, 1] + sin[:, None] * lx + cos[:, None] * ly,
            ],
            axis=-1,
        )
        keep = ~near_goal
        if problem.bounds is not None:
            # Every point the search asks about, and every corner it may go round (the others are no way
            # round), lies in the bounds shrunk by the radius, and so does the straight way between two
            # of them: a rectangle wholly outside that box (a wall along the edge) never blocks one.
            xmin, ymin, xmax, ymax = problem.bounds
            r = problem.radius
            x, y = corners[..., 0], corners[..., 1]
            keep &= ~(
                (x <= xmin + r).all(axis=1)
                | (x >= xmax - r).all(axis=1)
                | (y <= ymin + r).all(axis=1)
                | (y >= ymax - r).all(axis=1)
            )
        self.center, self.cos, self.sin, self.hx, self.hy = centers[keep], cos[keep], sin[keep], hx[keep], hy[keep]
        self.corners = corners[keep]
        vertices = self.corners.reshape(-1, 2)
        usable = ~self._inside_any(vertices)
        if problem.bounds is not None:
            x, y = vertices[:, 0], vertices[:, 1]
            usable &= (x > xmin + r) & (x < xmax - r) & (y > ymin + r) & (y < ymax - r)
            lo, hi = np.asarray(problem.bounds[:2], float), np.asarray(problem.bounds[2:], float)
        else:
            extent = np.vstack([vertices, self.goal, problem.start_position])
            lo, hi = extent.min(axis=0), extent.max(axis=0)
        self.max_distance = 2.0 * float(np.hypot(*(hi - lo))) + 4.0

        # The goal centre is point 0; its distance is 0. Each point's shadow behind each rectangle.
        points = np.vstack([self.goal[None, :], vertices[usable]])
        self.shadows = self._shadows(points)
        n = len(points)
        blocked = self._blocked(points, self._shadow_matrix(self.shadows))  # (n, n): from point i toward j
        length = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1])
        length[blocked | blocked.T] = math.inf
        dist = np.full(n, math.inf)
        dist[0] = 0.0
        done = np.zeros(n, bool)
        for _ in range(n):
            i = int(np.argmin(np.where(done, math.inf, dist)))
            if done[i] or not math.isfinite(dist[i]):
                break
            done[i] = True
            np.minimum(dist, dist[i] + length[i], out=dist)
        reachable = np.isfinite(dist)
        self.points, self.point_distance = points[reachable], dist[reachable]
        self.shadows = tuple(s[:, :, reachable] for s in self.shadows)
        self.shadow_matrix = self._shadow_matrix(self.shadows)
        # Below this a half-plane's u . q leaves the shadow whatever the product's rounding.
        self.outside = self.shadows[2] - 1e-9 * (1.0 + np.abs(self.shadows[2]))

    def _inside_any(self, p):
        """Points strictly inside any grown rectangle (their own rectangle's corners are on its edge)."""
        if not len(self.hx) or not len(p):
            return np.zeros(len(p), bool)
        qx, qy = rect_excess(
            p[:, None, 0], p[:, None, 1], self.center[:, 0], self.center[:, 1], self.cos, self.sin, self.hx, self.hy
        )
        return ((qx < -1e-7) & (qy < -1e-7)).any(axis=1)

    def _shadows(self, points):
        """Each point's shadow behind each rectangle: the wedge strictly between the directions a and b
        (counter-clockwise) from the point, beyond the chord from a to b; as three half-planes
        ux q_x + uy q_y > k, arrays (3, rectangles, points)."""
        n_points, n_rects = len(points), len(self.hx)
        rel = self.corners[None, :, :, :] - points[:, None, None, :]  # (P, R, 4, 2)
        toward = self.center[None, :, :] - points[:, None, :]  # (P, R, 2)
        cross = toward[..., None, 0] * rel[..., 1] - toward[..., None, 1] * rel[..., 0]
        dot = toward[..., None, 0] * rel[..., 0] + toward[..., None, 1] * rel[..., 1]
        angle = np.arctan2(cross, dot)
        at_point = np.hypot(rel[..., 0], rel[..., 1]) < 1e-9  # the point is this corner
        lo = np.argmin(np.where(at_point, math.inf, angle), axis=-1)
        hi = np.argmax(np.where(at_point, -math.inf, angle), axis=-1)
        take = np.indices((n_points, n_rects))
        a = rel[take[0], take[1], lo]  # (P, R, 2), relative to the point
        b = rel[take[0], take[1], hi]
        # The chord from a to b, its normal pointing away from the point (toward the centre when the
        # point lies on it, as a corner of a touching rectangle may).
        nx, ny = -(b[..., 1] - a[..., 1]), b[..., 0] - a[..., 0]
        side = nx * a[..., 0] + ny * a[..., 1]  # n . (a - point): > 0 when the point is behind n
        centre_side = nx * (toward[..., 0] - a[..., 0]) + ny * (toward[..., 1] - a[..., 1])
        flip = np.where(np.abs(side) > 1e-12, side < 0, centre_side < 0)
        nx, ny = np.where(flip, -nx, nx), np.where(flip, -ny, ny)
        norm = np.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        c = nx * (a[..., 0] + points[:, None, 0]) + ny * (a[..., 1] + points[:, None, 1])
        # As three half-planes u . q > k: left of a, right of b (seen from the point), beyond the chord.
        px, py = points[:, None, 0], points[:, None, 1]
        ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
        ux = np.stack([-ay, by, nx]).transpose(0, 2, 1)  # (3, R, P): rectangles outer, for fast reductions
        uy = np.stack([ax, -bx, ny]).transpose(0, 2, 1)
        k = np.stack([ax * py - ay * px, by * px - bx * py, c]).transpose(0, 2, 1) + self.EPS
        return ux, uy, k

    @staticmethod
    def _shadow_matrix(shadows):
        """The shadows' half-planes as one matrix, bounds, and the counts of rectangles and points."""
        ux, uy, k = shadows
        return np.stack([ux.ravel(), uy.ravel()]), k.ravel(), k.shape[1], k.shape[2]

    @staticmethod
    def _blocked(q, shadow_matrix):
        """(Q, P): whether the straight way from each query point to each point is blocked (one matrix
        product tests all the half-planes of all the points' shadows)."""
        matrix, bound, n_rects, n_points = shadow_matrix
        if not n_rects:
            return np.zeros((len(q), n_points), bool)
        inside = (q @ matrix > bound).reshape(len(q), 3, n_rects, n_points)
        return (inside[:, 0] & inside[:, 1] & inside[:, 2]).any(axis=1)

    def _blocked_near(self, q):
        """What :meth:`_blocked` answers for these query points, from only the shadows that reach their
        bounding box: a shadow one of whose half-planes leaves out all of the box holds none of them (the
        box is a few metres across, so most shadows of a wide scene drop out). Where most stay (a maze's
        walls all round), the one product over all of them is cheaper than gathering the rest."""
        ux, uy, k = self.shadows  # (3, rectangles, points)
        if not k.shape[1]:
            return np.zeros((len(q), k.shape[2]), bool)
        lo, hi = q.min(axis=0), q.max(axis=0)
        most = np.maximum(ux * lo[0], ux * hi[0]) + np.maximum(uy * lo[1], uy * hi[1])  # u . q over the box
        live = ~(most < self.outside).any(axis=0)
        if np.count_nonzero(live) > live.size // 2:
            return self._blocked(q, self.shadow_matrix)
        return self._blocked_by(q, live)

    def _blocked_by(self, q, live):
        """What :meth:`_blocked` answers, from only the shadows ``live`` (rectangles, points) marks."""
        ux, uy, k = self.shadows
        blocked = np.zeros((len(q), k.shape[2]), bool)
        point, rect = np.nonzero(live.T)  # grouped by point
        if not len(point):
            return blocked
        matrix = np.stack([ux[:, rect, point].ravel(), uy[:, rect, point].ravel()])
        inside = (q @ matrix > k[:, rect, point].ravel()).reshape(len(q), 3, len(point)).all(axis=1)
        starts = np.flatnonzero(np.r_[True, point[1:] != point[:-1]])
        blocked[:, point[starts]] = np.logical_or.reduceat(inside, starts, axis=1)
        return blocked

    def lower_bounds(self, xs, ys):
        """Lower bounds of the path length from each point to the goal disk (inf: unreachable)."""
        q = np.stack([np.asarray(xs, float).ravel(), np.asarray(ys, float).ravel()], axis=-1)
        result = np.empty(len(q))
        step = max(1, 100_000 // (len(self.points) * max(1, len(self.hx))))
        for start in range(0, len(q), step):
            chunk = q[start : start + step]
            via = np.hypot(chunk[:, None, 0] - self.points[:, 0], chunk[:, None, 1] - self.points[:, 1])
            via += self.point_distance
            via[self._blocked_near(chunk)] = math.inf
            result[start : start + len(chunk)] = via.min(axis=1)
        return np.maximum(result - self.goal_radius, 0.0)


def distance_heuristic(problem, blocking, max_obstacles=12):
    """The visibility heuristic while obstacles are few; in clutter most corners hide behind others and
    each query would try many before it finds one it sees, so there the grid is faster."""
    if len(blocking) <= max_obstacles:
        return VisibilityHeuristic(problem, blocking)
    return DistanceHeuristic(problem, blocking)


class CoverageCost:
    """Lower bound of the cost of covering a path length from a given current motion.

    ``cost(m, d)``: the cheapest sequence of motions, each a legal successor of the one before (the
    first a successor of m), whose root paths add up to at least d metres and whose last motion may end
    the plan. Each step's length is rounded *up* to the table's resolution and d rounded *down*, so the
    table never overestimates. It knows what cost per metre alone does not: transition costs, and that
    motions come whole (3 m of 2 m jogs takes two jogs). The table grows in chunks as far as queries
    reach, so a search near the goal never pays for distances it does not ask about.
    """

    def __init__(self, lengths, step_costs, successors, goal_motions, max_distance, resolution=0.005):
        """``successors[m]``: list of (b, transition cost); ``step_costs[b]``: the cost of one use of b."""
        self.resolution = resolution
        self.count = count = len(successors)  # may hold extra rows (the start's "any motion"), never a successor
        bins = [int(math.ceil(length / resolution - 1e-9)) for length in lengths]
        self.size = int(math.floor(max_distance / resolution)) + 2

        # Distance 0: what it costs from m to end in an allowed final motion.
        finish = np.array([0.0 if (goal_motions is None or m in goal_motions) else math.inf for m in range(count)])
        for _ in range(count):
            for m in range(count):
                for b, cost in successors[m]:
                    finish[m] = min(finish[m], cost + step_costs[b] + finish[b])
        edges = sorted((m, b, cost + step_costs[b], bins[b]) for m in range(count) for b, cost in successors[m])
        self.edge_source = np.array([e[0] for e in edges], np.int64)
        self.edge_target = np.array([e[1] for e in edges], np.int64)
        self.edge_cost = np.array([e[2] for e in edges], float)
        self.edge_bins = np.array([e[3] for e in edges], np.int64)
        self.sources, self.first_edge = np.unique(self.edge_source, return_index=True)
        moving = [n for n in bins if n > 0]
        self.chunk = max(1, min(moving)) if moving else self.size
        self.table = np.full((count, 1), math.inf)
        self.table[:, 0] = finish
        self.filled = 1
        self._least = None

    def _fill(self, upto):
        """Extend the table to cover bins [0, upto)."""
        upto = min(upto, self.size)
        if upto <= self.filled:
            return
        grown = np.full((self.count, upto), math.inf)
        grown[:, : self.filled] = self.table
        table = self.table = grown
        start = self.filled
        while start < upto:
            stop = min(upto, start + self.chunk)  # a step of any moving motion reaches back before the chunk
            idx = np.arange(start, stop)
            back = np.maximum(idx[None, :] - self.edge_bins[:, None], 0)
            for _ in range(self.count + 1):  # zero-length motions (idle) relax within the chunk
                via = table[self.edge_target[:, None], back] + self.edge_cost[:, None]
                best = np.minimum.reduceat(via, self.first_edge, axis=0)
                current = table[self.sources, start:stop]
                if not (best < current).any():
                    break
                table[self.sources, start:stop] = np.minimum(current, best)
            start = stop
        self.filled = upto

    def _bins(self, distances):
        """The table's columns for these distances (rounded down; inf and beyond it: the last), filled."""
        index = np.minimum(distances / self.resolution, self.size - 1).astype(np.int64)
        if index.size:
            self._fill(int(index.max()) + 1 + self.chunk)
        return index

    def least(self, distances):
        """The cheapest from any current motion, for distances of any shape (below 0: as 0)."""
        index = self._bins(np.maximum(np.asarray(distances, float), 0.0))
        if self._least is None or len(self._least) < self.filled:
            self._least = self.table.min(axis=0)
        return self._least[index]

    def cost(self, motion, distances):
        """Vectorised lookup for states in ``motion`` with lower-bound distances left."""
        distances = np.asarray(distances, float)
        index = self._bins(distances)  # before the table is read: filling it makes a new one
        result = self.table[motion, index]
        result[np.isinf(distances)] = math.inf
        return result


class HeadingDeficit:
    """How much longer than the straight way a plan must be to end facing the goal heading, when every
    motion that turns it also moves: a plan that must turn round (to arrive facing back where it came
    from) sweeps through headings that make little or no way toward the goal.

    Along the fixed direction u from a state to the goal, a plan's motions must make at least the
    straight distance less the goal radius of way; each motion j makes chord_j cos(a_j) of it (a_j: its
    chord's direction from u) and costs path_j of path length, path_j - chord_j cos(a_j) more than the
    way it makes. So the plan's path length is at least the straight distance plus the least such
    excess of any sequence of motions that turns the heading from the state's to the goal's, both
    taken from u. ``table[goal bin, heading bin]`` is that least excess over bins of BIN degrees: each
    step's excess is the least over its bin of headings, it may end in either bin its turn reaches, and
    it ends where any heading of the goal's bin, within the tolerance, may lie; so it never overestimates.
    ``motions``: (path length, chord length, chord direction, heading change) of each moving motion and
    turn, degrees from the heading it starts in.
    """

    BIN = 5.0

    def __init__(self, motions, tolerance):
        path, chord, direction, turn = (np.asarray(column, float) for column in zip(*motions))
        self.count = n = int(round(360.0 / self.BIN))
        centre = -180.0 + self.BIN * (np.arange(n) + 0.5)
        off = np.abs(_wrap(centre[:, None] + direction[None, :]))
        excess = np.maximum(path - chord * np.cos(np.radians(np.maximum(off - self.BIN / 2, 0.0))), 0.0)
        # (headings, motions): a step ends in this bin or the next (its headings span one bin's width);
        # of the motions that end in the same bins, only the least excess counts
        turns, group = np.unique(turn, return_inverse=True)
        least = np.full((n, len(turns)), math.inf)
        np.minimum.at(least, (slice(None), group), excess)
        first, excess = self._bin(centre[:, None] - self.BIN / 2 + turns), least
        done = np.abs(_wrap(centre[:, None] - centre[None, :])) <= self.BIN + tolerance + 1e-9  # (goal, heading)
        table = np.where(done, 0.0, math.inf)
        for _ in range(n + 1):
            either = np.minimum(table, np.roll(table, -1, axis=1))  # bin b and b + 1
            better = np.minimum(table, (either[:, first] + excess).min(axis=2))
            if np.array_equal(better, table):
                break
            table = better
        self.table = table
        finite = table[np.isfinite(table)]
        self.most = float(finite.max()) if finite.size else 0.0

    def _bin(self, degrees):
        return _heading_bins(degrees, self.BIN, self.count)

    def excess(self, headings, goal_headings):
        """The least excess path length (m) for states at these headings (degrees from u) to end facing
        these goal headings (degrees from u)."""
        return self.table[self._bin(goal_headings), self._bin(headings)]


class ArrivalBound:
    """What a plan costs beyond making its way, from the motion a state is in and its heading: each use
    of motion b after motion a costs w = transition(a, b) + step(b) - rate x (the way its chord makes
    along u, the direction from the state to the goal), and a plan costs rate x (its way) + the sum of
    its w, its way at least the straight distance less the goal radius. ``rate`` is the least cost per
    metre of way of any cycle over (motion, heading bin), the most way each step's chord makes from its
    bin (no cycle has a negative sum of w), so the least sum of w of any sequence that ends in a goal
    motion facing the goal heading, over (motion, heading bin), is a bound; an open sequence may make it
    negative (a cheap transition into a cheap motion). That rate is at least the least cost per metre of
    path of any cycle of the behaviour graph (``path_rate``), and more where roots drift or turns keep
    the chords off u; made without ``way_rate`` it is that one. A higher rate is not a higher bound
    everywhere: near the goal, sequences that make more way than the straight distance are credited
    more for it.

    A plan that makes way must also face it: for an angle A, either some step's chord lies within A of
    u (then the least sum of w of sequences with such a step), or none does, and its chords add up to
    at least the straight distance / cos(A), at no less than ``path_rate`` per metre beyond the least
    sum of (transition + step - path_rate x path length) of any sequence of the graph. The largest of
    these over ANGLES counts.
    """

    BIN = 5.0
    ANGLES = (15.0, 40.0)

    def __init__(self, moves, step_costs, successors, goal_motions, tolerance, way_rate=True):
        """``moves[b]``: (path length, chords (turns x 2, m, in the frame of the heading b starts in),
        heading changes (degrees)) of motion b at each of its turns; ``successors[row]``: (b, transition
        cost) for each row (the motions, then the start's); ``goal_motions``: the rows a plan may end in
        (None: any); ``tolerance``: the goal heading's, degrees (None: no goal heading); ``way_rate``:
        whether to raise the rate to the least per metre of way (see :func:`_way_rate`; it costs some
        3-80 ms), else the least per metre of path."""
        self.count = n = int(round(360.0 / self.BIN))
        rows = len(successors)
        centre = -180.0 + self.BIN * (np.arange(n) + 0.5)
        # per motion, each (turns, heading bins): the most way its chord may make, the first bin the step
        # may end in, whether it moves, and how far off u its chord may lie at best
        ways = []
        for _, chords, turns in moves:
            chords = np.asarray(chords, float).reshape(-1, 2)
            length = np.hypot(chords[:, 0], chords[:, 1])
            direction = np.degrees(np.arctan2(chords[:, 1], chords[:, 0]))
            off = np.maximum(np.abs(_wrap(centre[None, :] + direction[:, None])) - self.BIN / 2, 0.0)
            way = np.where(length[:, None] > 1e-9, length[:, None] * np.cos(np.radians(off)), 0.0)
            first = self._bin(centre[None, :] - self.BIN / 2 + np.asarray(turns, float)[:, None])
            ways.append((way, first, length[:, None] > 1e-9, off))
        self.successors = successors
        # a hair below the least cycle's rate (relative and absolute: cycles that cost nothing too), so
        # that no cycle's sum rounds to below 0
        self.path_rate = max(_cycle_rate([m[0] for m in moves], step_costs, successors) * (1.0 - 1e-9) - 1e-9, 0.0)
        rate = _way_rate(ways, step_costs, successors, self.path_rate) if way_rate else self.path_rate
        self.rate = max(rate * (1.0 - 1e-9) - 1e-9, self.path_rate)
        self.steps = [(cost - self.rate * way, *rest) for cost, (way, *rest) in zip(step_costs, ways)]
        ends = np.array([goal_motions is None or a in goal_motions for a in range(rows)])
        goals = n if tolerance is not None else 1
        terminal = np.full((goals, rows, n), math.inf)
        if tolerance is None:
            terminal[:, ends, :] = 0.0
        else:
            facing = np.abs(_wrap(centre[:, None] - centre[None, :])) <= self.BIN + tolerance + 1e-9  # (goal, heading)
            terminal[:, ends, :] = np.where(facing, 0.0, math.inf)[:, None, :]
        self.value = self._solve(terminal)
        self.free = _walk_values([m[0] for m in moves], step_costs, successors, ends, self.path_rate)
        self.phases = [(self._solve(np.full_like(terminal, math.inf), angle), angle) for angle in self.ANGLES]
        self.most = max(_most(self.value), *(_most(v) for v, _ in self.phases))

    def _bin(self, degrees):
        return _heading_bins(degrees, self.BIN, self.count)

    def _solve(self, terminal, angle=None):
        """The least sum of w from every (goal bin, row, heading bin) to a terminal; with ``angle``, of
        sequences that have a step within it of u, after which :attr:`value` holds."""
        # with an angle, a step within it of u may go on to :attr:`value` (the same every pass)
        done = [
            None if angle is None else self._onward(self.value, b, moves & (off < angle))
            for b, (_, _, moves, off) in enumerate(self.steps)
        ]
        value = terminal
        for _ in range(value[0].size + 1):  # Bellman-Ford: no cycle is negative, so each pass adds a step
            reach = []
            for b, (weight, *_) in enumerate(self.steps):
                onward = self._onward(value, b)
                if done[b] is not None:
                    onward = np.minimum(onward, done[b])
                reach.append((onward + weight[None]).min(axis=1))
            better = value.copy()
            for a, children in enumerate(self.successors):
                for b, cost in children:
                    better[:, a, :] = np.minimum(better[:, a, :], cost + reach[b])
            if np.array_equal(better, value):
                return value
            value = better
        raise ArithmeticError("the arrival bound did not settle")  # a negative cycle: never with the rate above

    def _onward(self, value, b, where=None):
        """(goal, turn, heading): the least of ``value`` where each turn of motion b may end (its first bin
        or the next); with ``where`` (turn, heading), inf elsewhere."""
        first = self.steps[b][1]
        either = np.minimum(value[:, b, :], np.roll(value[:, b, :], -1, axis=1))
        onward = either[:, first]
        return onward if where is None else np.where(where[None], onward, math.inf)

    def extra(self, rows, headings, goal_headings, straight):
        """The least cost beyond rate x straight (m) of plans from states in these rows (of
        ``successors``) at these headings (degrees from u) to the goal heading (degrees from u; ignored
        without one)."""
        h = self._bin(headings)
        g = self._bin(goal_headings) if self.value.shape[0] > 1 else np.zeros_like(h)
        rows = np.broadcast_to(rows, h.shape)
        direct = self.value[g, rows, h]
        best = direct
        for value, angle in self.phases:
            # no step within the angle: a path of at least straight / cos(angle) at the path rate
            spread = np.maximum(straight, 0.0) * (self.path_rate / math.cos(math.radians(angle)) - self.rate)
            best = np.maximum(best, np.minimum(value[g, rows, h], np.maximum(direct, spread + self.free[rows])))
        return best


def _cycle_rate(lengths, step_costs, successors, iterations=60):
    """The least cost per metre of path of any cycle of the behaviour graph (by bisection: no cycle's sum
    of transition + step - rate x length is negative)."""
    edges = [(a, b, cost + step_costs[b], lengths[b]) for a, children in enumerate(successors) for b, cost in children]
    shortest = min((length for *_, length in edges if length > 0), default=0.0)
    # no simple cycle costs more than every edge together over less than the shortest length
    low, high = 0.0, sum(c for _, _, c, _ in edges) / shortest if shortest > 0 else 0.0
    for _ in range(iterations):
        rate = (low + high) / 2
        if _negative_cycle(len(successors), [(a, b, c - rate * length) for a, b, c, length in edges]):
            high = rate
        else:
            low = rate
    return low


def _way_rate(ways, step_costs, successors, low, rounds=5, tries=7, passes=16):
    """The least cost per metre of way along u of any cycle over (row, heading bin), the graph the
    arrival bound's tables run on (at least ``low``, the cost per metre of path): more than the path's
    where a clip's root drifts or the heading lattice keeps the chords off u. A rate is taken only where
    the least sums of (step - rate x way) settle within ``passes`` (then no cycle's is negative); each
    round tries ``tries`` rates at once: above the highest taken, in a span that doubles from 1% until
    one fails (so at most 31% above ``low``), then strictly between the highest taken and the lowest
    failed. Only rates that settled are kept, so the answer is never above the true least rate."""
    if not ways or low <= 0.0:
        return low
    graph = _WayGraph(ways, step_costs, successors)
    high, span = None, 0.01 * low
    for _ in range(rounds):
        rates = np.linspace(low, low + span, tries + 1)[1:] if high is None else np.linspace(low, high, tries + 2)[1:-1]
        settled = graph.settles(rates, passes)
        if settled.all():
            low, span = float(rates[-1]), 2.0 * span
        else:
            first = int(np.argmin(settled))
            low, high = (float(rates[first - 1]) if first else low), float(rates[first])
    return low


class _WayGraph:
    """The (row, heading bin) graph of :func:`_way_rate` as padded arrays, made once for all its rounds."""

    def __init__(self, ways, step_costs, successors):
        self.rows, self.count, n = len(successors), len(ways), ways[0][0].shape[1]
        most = max(len(way) for way, *_ in ways)
        self.way = np.zeros((self.count, most, n))
        self.first = np.zeros((self.count, most, n), np.int64)
        self.step = np.full((self.count, most, 1), math.inf)  # inf: no such turn
        for b, (w, f, *_) in enumerate(ways):
            self.way[b, : len(w)], self.first[b, : len(f)], self.step[b, : len(w)] = w, f, step_costs[b]
        edges = sorted((a, b, cost) for a, children in enumerate(successors) for b, cost in children)
        self.source = np.array([a for a, _, _ in edges], np.int64)
        self.target = np.array([b for _, b, _ in edges], np.int64)
        self.cost = np.array([c for _, _, c in edges])[None, :, None]
        self.starts = np.flatnonzero(np.r_[True, self.source[1:] != self.source[:-1]])

    def settles(self, rates, passes):
        """For each rate, whether the least sums of (transition + step - rate x way) of sequences from every
        (row, heading bin), which may stop anywhere, settle within ``passes`` Bellman-Ford passes."""
        weight = self.step[None] - rates[:, None, None, None] * self.way[None]  # (rates, motions, turns, bins)
        motion, sources = np.arange(self.count)[:, None, None], self.source[self.starts]
        value = np.zeros((len(rates), self.rows, self.way.shape[2]))
        settled = np.zeros(len(rates), bool)
        for _ in range(passes):
            either = np.minimum(value[:, : self.count], np.roll(value[:, : self.count], -1, axis=2))
            reach = (weight + either[:, motion, self.first]).min(axis=2)  # (rates, motions, bins)
            better = np.minimum(value, 0.0)
            onward = np.minimum.reduceat(self.cost + reach[:, self.target], self.starts, axis=1)
            better[:, sources] = np.minimum(better[:, sources], onward)
            if np.array_equal(better, value):
                return np.ones(len(rates), bool)
            settled = (better == value).all(axis=(1, 2))
            value = better
        return settled


def _negative_cycle(count, edges):
    distance = [0.0] * count
    for _ in range(count + 1):
        changed = False
        for a, b, w in edges:
            if distance[a] + w < distance[b] - 1e-12:
                distance[b] = distance[a] + w
                changed = True
        if not changed:
            return False
    return True


def _walk_values(lengths, step_costs, successors, ends, rate):
    """The least sum of transition + step - rate x length of any sequence from each row that ends in a
    goal motion (no cycle's is negative)."""
    value = np.where(ends, 0.0, math.inf)
    for _ in range(len(successors) + 1):
        for a, children in enumerate(successors):
            for b, cost in children:
                value[a] = min(value[a], cost + step_costs[b] - rate * lengths[b] + value[b])
    return value


def _most(table):
    finite = table[np.isfinite(table)]
    return float(finite.max()) if finite.size else 0.0


def _wrap(degrees):
    return (np.asarray(degrees, float) + 180.0) % 360.0 - 180.0


def _heading_bins(degrees, width, count):
    """The bins of ``width`` degrees (``count`` round the circle, the first from -180) these headings lie in."""
    return (np.floor((_wrap(degrees) + 180.0) / width).astype(np.int64)) % count


class LatticeDirections:
    """The zigzag a heading lattice forces: when every heading change of every motion is a multiple of
    one period G (turns in whole steps, roots that end facing the way they started), a state's motions
    travel only along chords at fixed angles from its heading, the same set every G degrees. A
    displacement between two neighbouring directions of that set, a and b degrees from it, takes a path
    at least (sin a + sin b) / sin(a + b) times its length: a zigzag of both. Clips whose roots drift
    reach every direction over a few motions, and then nothing is made (:meth:`of` answers None).
    """

    SMALLEST_GAP = 3.0  # degrees: below it the factor is under 1.0004, not worth its time

    def __init__(self, period, directions, slack):
        self.period = period
        self.slack = slack
        lower = np.sort(np.unique(np.mod(directions, period)))
        self.edges = np.concatenate(([lower[-1] - period], lower, [lower[0] + period]))
        self.widest = float(np.diff(self.edges).max())
        self.most = 1.0 / math.cos(math.radians(min(self.widest, 179.0) / 2))  # half way across the widest gap

    @classmethod
    def of(cls, chords, turns, steps):
        """``chords``: (x, y) of every moving motion's chord at every turn, in the frame of the heading
        it starts in; ``turns``: every heading change (degrees) of every motion and turn; ``steps``: the
        most motions a plan can have. The heading changes' rounding errors add up over at most so many
        motions; the directions are widened by that much."""
        period = heading_period(turns)
        chords = np.asarray(chords, float).reshape(-1, 2)
        moving = np.hypot(chords[:, 0], chords[:, 1]) > 1e-6
        if period == 0.0 or not moving.any():
            return None
        whole = np.asarray(turns, float) / period
        residue = np.abs(whole - np.round(whole)) * period
        directions = np.degrees(np.arctan2(chords[moving, 1], chords[moving, 0]))
        made = cls(period, directions, float(residue.max(initial=0.0)) * steps + 1e-9)
        if made.widest < cls.SMALLEST_GAP or made.widest >= 170.0:
            return None  # negligible, or so few directions that a factor this large deserves no trust
        return made

    def factors(self, angles, windows):
        """The least path length per metre of displacement for displacements at these angles (degrees
        from the state's heading) give or take ``windows`` degrees (the goal disk's width as seen from the
        state)."""
        angles = np.mod(np.asarray(angles, float), self.period)
        # (the modulo of a tiny negative angle may round to the period itself: the last gap's top)
        at = np.minimum(np.searchsorted(self.edges, angles, side="right") - 1, len(self.edges) - 2)
        lower, upper = self.edges[at], self.edges[at + 1]
        gap = np.maximum(upper - lower - 2.0 * self.slack, 0.0)
        # Unimodal between the two directions: least at the window's end nearer to one of them.
        near = np.minimum(angles - lower, upper - angles) - np.asarray(windows, float) - self.slack
        near = np.radians(np.clip(near, 0.0, gap / 2.0))
        gap = np.radians(gap)
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = (np.sin(near) + np.sin(gap - near)) / np.sin(gap)
        return np.where(near > 0.0, factor, 1.0)


def heading_period(turns, micro=1e6, tolerance=1e-3):
    """The largest angle (degrees) that divides 360 and every heading change to within ``tolerance`` /
    ``micro`` degrees, or 0 when some heading change is no whole number of millionths of a degree."""
    period = round(360.0 * micro)
    for turn in np.abs(np.asarray(turns, float)).ravel():
        whole = round(turn * micro)
        if abs(turn * micro - whole) > tolerance:
            return 0.0
        period = math.gcd(period, whole)
    return period / micro
