"""Obstacle-aware lower bound of the distance left to the goal disk.

A grid over the planning region marks cells that the character's disk cannot touch at all: the cell
centre lies within (radius - half-diagonal) of a static obstacle that no jump clears, or of the bounds'
edge. Every other cell stays open, so gaps the disk fits through stay open and grid distances never
exceed real ones by more than the 8-connected excess (8.24%), which is divided out.

Distances come from a Reverse Resumable A* (Silver 2005): a backward search from the goal toward the
start that is resumed only as far as the planner's queries need, so an open field costs a corridor of
cells, not the whole grid.
"""

import heapq
import math

import numpy as np

from .geometry import rect_signed_distance

SQRT2 = math.sqrt(2.0)
# 16-connected moves (straight, diagonal, knight). The widest angle between neighbouring move directions
# is atan(1/2) = 26.57 degrees, so a grid path is at most 1/cos(13.28 deg) = 2.75% longer than straight.
GRID_EXCESS = 1.0 / math.cos(math.atan(0.5) / 2.0)
MAX_CELLS = 400_000


class DistanceHeuristic:
    def __init__(self, problem, blocking, *, cell=0.2, margin=2.0):
        """``blocking``: an ObstacleSet of the static obstacles no jump can clear."""
        self.goal = np.asarray(problem.goal_position, float)
        self.goal_radius = problem.goal_radius
        radius = problem.radius
        if problem.bounds is not None:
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
            sd = rect_signed_distance(gx, gy, center[0], center[1], blocking.angle[i],
                                      blocking.half[i, 0], blocking.half[i, 1])
            inner[r0:r1, c0:c1] |= sd < inflate
        if problem.bounds is not None:
            bx, by = np.meshgrid(cx, cy)
            xmin_b, ymin_b, xmax_b, ymax_b = problem.bounds
            inside = np.minimum.reduce([bx - xmin_b, by - ymin_b, xmax_b - bx, ymax_b - by])
            inner |= inside < inflate
        blocked[1:-1, 1:-1] = inner
        self.blocked = blocked.ravel()
        size = self.blocked.size
        self.g = np.full(size, math.inf)
        self.closed = np.zeros(size, bool)
        w = self.width
        # (offset, length, the two cells a knight move passes between: one of them must be open)
        self.neighbours = [(1, cell, 0, 0), (-1, cell, 0, 0), (w, cell, 0, 0), (-w, cell, 0, 0),
                           (w + 1, cell * SQRT2, 0, 0), (w - 1, cell * SQRT2, 0, 0),
                           (-w + 1, cell * SQRT2, 0, 0), (-w - 1, cell * SQRT2, 0, 0)]
        knight = cell * math.sqrt(5.0)
        for dr, dc in ((1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1)):
            # the move from (0, 0) to (dr, dc) crosses the cells at half-way, rounded both ways
            a = (dr // 2 if abs(dr) == 2 else 0) * w + (dc // 2 if abs(dc) == 2 else 0)
            b = (dr if abs(dr) == 1 else dr // 2) * w + (dc if abs(dc) == 1 else dc // 2)
            self.neighbours.append((dr * w + dc, knight, a, b))

        start = self.cell_index(*problem.start_position)
        self.start_rc = divmod(start, w) if start is not None else (0, 0)
        self.open = []
        seed_reach = self.goal_radius + cell
        for row in range(ny):
            y = cy[row]
            if abs(y - self.goal[1]) > seed_reach:
                continue
            for col in range(nx):
                d = math.hypot(cx[col] - self.goal[0], y - self.goal[1])
                if d <= seed_reach:
                    index = (row + 1) * w + col + 1
                    if not self.blocked[index]:
                        g = max(0.0, d - self.goal_radius)
                        if g < self.g[index]:
                            self.g[index] = g
                            heapq.heappush(self.open, (g + self._to_start(index), -g, index))

    def _to_start(self, index):
        row, col = divmod(index, self.width)
        dr, dc = row - self.start_rc[0], col - self.start_rc[1]
        return self.cell * math.sqrt(dr * dr + dc * dc)  # straight distance: consistent for any move set

    def cell_index(self, x, y):
        col = int(math.floor((x - self.origin[0]) / self.cell))
        row = int(math.floor((y - self.origin[1]) / self.cell))
        if 0 <= col < self.nx and 0 <= row < self.ny:
            return (row + 1) * self.width + col + 1
        return None

    def _resume(self, target):
        g_arr, closed, blocked, open_, neighbours = self.g, self.closed, self.blocked, self.open, self.neighbours
        size = len(blocked)
        while open_ and not closed[target]:
            _, neg_g, index = heapq.heappop(open_)
            g = -neg_g
            if closed[index] or g > g_arr[index]:
                continue
            closed[index] = True
            for offset, step, via_a, via_b in neighbours:
                n = index + offset
                if n < 0 or n >= size or blocked[n] or closed[n]:
                    continue
                if via_a != via_b and blocked[index + via_a] and blocked[index + via_b]:
                    continue
                ng = g + step
                if ng < g_arr[n]:
                    g_arr[n] = ng
                    heapq.heappush(open_, (ng + self._to_start(n), -ng, n))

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
        for i in index[~self.closed[index]]:
            if not self.closed[i] and not self.blocked[i]:
                self._resume(int(i))
        g = np.where(self.closed[index], self.g[index], math.inf)
        g = np.where(self.blocked[index], 0.0, g)  # a point in a fully blocked cell: fall back to Euclid
        grid = np.where(np.isinf(g), math.inf, g / GRID_EXCESS - self.slack)
        result[inside] = np.maximum(euclid[inside], grid)
        return result


class CoverageCost:
    """Lower bound of the cost of covering a path length from a given current motion.

    ``cost(m, d)``: the cheapest sequence of motions, each a legal successor of the one before (the
    first a successor of m), whose root paths add up to at least d metres and whose last motion may end
    the plan. Each step's length is rounded *up* to the table's resolution and d rounded *down*, so the
    table never overestimates. It knows what cost per metre alone does not: transition costs, and that
    motions come whole (3 m of 2 m jogs takes two jogs).
    """

    def __init__(self, lengths, step_costs, successors, goal_motions, max_distance, resolution=0.02):
        """``successors[m]``: list of (b, transition cost); ``step_costs[b]``: the cost of one use of b."""
        self.resolution = resolution
        count = len(successors)  # may hold extra rows (the start's "any motion"), never a successor
        bins = [int(math.ceil(length / resolution - 1e-9)) for length in lengths]
        self.size = size = int(math.floor(max_distance / resolution)) + 2
        table = np.full((count, size), math.inf)

        # Distance 0: what it costs from m to end in an allowed final motion.
        finish = np.array([0.0 if (goal_motions is None or m in goal_motions) else math.inf for m in range(count)])
        for _ in range(count):
            for m in range(count):
                for b, cost in successors[m]:
                    finish[m] = min(finish[m], cost + step_costs[b] + finish[b])
        table[:, 0] = finish

        moving = [n for n in bins if n > 0]
        chunk = max(1, min(moving)) if moving else size
        edges = [(m, b, cost + step_costs[b], bins[b]) for m in range(count) for b, cost in successors[m]]
        start = 1
        while start < size:
            stop = min(size, start + chunk)
            idx = np.arange(start, stop)
            for _ in range(count + 1):  # zero-length motions (idle) relax within the chunk
                changed = False
                for m, b, cost, n in edges:
                    source = table[b, np.maximum(idx - n, 0)] + cost
                    better = source < table[m, start:stop]
                    if better.any():
                        table[m, start:stop] = np.where(better, source, table[m, start:stop])
                        changed = True
                if not changed:
                    break
            start = stop
        self.table = table

    def cost(self, motion, distances):
        """Vectorised lookup for states in ``motion`` with lower-bound distances left."""
        distances = np.asarray(distances, float)
        finite = np.isfinite(distances)
        index = np.clip(np.floor(np.where(finite, distances, 0.0) / self.resolution).astype(np.int64), 0, self.size - 1)
        return np.where(finite, self.table[motion, index], math.inf)
