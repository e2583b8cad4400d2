"""What the static obstacles prove about every path, on a grid: walled off, and how many jumps at least.

The distance heuristics only say "unreachable" where their own, looser, picture of the scene is
closed; a gap a little narrower than the character's disk stays open to them, and the search then
has to exhaust a whole region to answer. Here a cell is closed only when every point in it is too
close to an obstacle for the disk's centre (or outside the bounds shrunk by the radius), so the open
cells hold all the free space: when no chain of open cells (8-connected) joins the start to the goal
disk, no path does. Rows of open cells are labelled as runs and joined with the runs they touch in
the next row, so the work is array operations over runs, not cells.

With the low obstacles closed too, the open cells fall into regions that only a jump leaves: a path
between two regions farther apart than any airborne stretch is long takes at least two jumps, and so
on, which the heuristic charges for (hurdle rows, low walls).
"""

import math

import numpy as np

from .geometry import rect_signed_distance

MAX_CELLS = 2_000_000
FINEST_CELL = 0.04  # m
MAX_REGIONS = 400  # more separate regions than this: the jump count is not worth its set-up


class ClearanceGrid:
    """Cell centres over the scene and, per group of obstacles, which cells are closed to the disk's centre."""

    def __init__(self, problem, groups):
        r = self.radius = problem.radius
        points = np.array([problem.start_position, problem.goal_position], float)
        if problem.bounds is not None:
            xmin, ymin, xmax, ymax = problem.bounds
            xmin, ymin, xmax, ymax = xmin + r, ymin + r, xmax - r, ymax - r
        else:
            boxes = [points.min(axis=0), points.max(axis=0)]
            for group in groups:
                if len(group):
                    reach = group.bounding_radius[:, None] + r
                    boxes += [(group.center - reach).min(axis=0), (group.center + reach).max(axis=0)]
            (xmin, ymin), (xmax, ymax) = np.min(boxes, axis=0) - 1.0, np.max(boxes, axis=0) + 1.0  # a free ring
        self.bounded = problem.bounds is not None
        self.cell = cell = max(FINEST_CELL, math.sqrt(max(xmax - xmin, 1e-9) * max(ymax - ymin, 1e-9) / MAX_CELLS))
        self.nx, self.ny = int(math.ceil((xmax - xmin) / cell)) + 1, int(math.ceil((ymax - ymin) / cell)) + 1
        self.origin = (xmin, ymin)
        self.xs, self.ys = xmin + np.arange(self.nx) * cell, ymin + np.arange(self.ny) * cell  # bounds on the edge
        self.half_diagonal = cell / math.sqrt(2.0)
        self.groups = groups
        self.closed = [self._closed(group) for group in groups]
        self._open_regions = None

    def _closed(self, group):
        closed = np.zeros((self.ny, self.nx), bool)
        r, xs, ys = self.radius, self.xs, self.ys
        cos, sin = np.abs(group.cos), np.abs(group.sin)
        extent_x = cos * group.half[:, 0] + sin * group.half[:, 1] + r
        extent_y = sin * group.half[:, 0] + cos * group.half[:, 1] + r
        for i in range(len(group)):
            c = group.center[i]
            c0, c1 = np.searchsorted(xs, [c[0] - extent_x[i], c[0] + extent_x[i]])
            r0, r1 = np.searchsorted(ys, [c[1] - extent_y[i], c[1] + extent_y[i]])
            if c0 >= c1 or r0 >= r1:
                continue
            gx, gy = np.meshgrid(xs[c0:c1], ys[r0:r1])
            sd = rect_signed_distance(gx, gy, c[0], c[1], group.angle[i], group.half[i, 0], group.half[i, 1])
            closed[r0:r1, c0:c1] |= sd < r - self.half_diagonal
        return closed

    def labels_near(self, image, point, within):
        """The component labels (of ``image``, from :meth:`components`) of the open cells whose centres lie
        within ``within`` of ``point``."""
        px, py = point
        c0, c1 = np.searchsorted(self.xs, px - within, side="left"), np.searchsorted(self.xs, px + within, side="right")
        r0, r1 = np.searchsorted(self.ys, py - within, side="left"), np.searchsorted(self.ys, py + within, side="right")
        gx, gy = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
        near = np.hypot(self.xs[gx] - px, self.ys[gy] - py) <= within
        return set(image[gy[near] * self.nx + gx[near]].tolist()) - {-1}

    def open_regions(self):
        """:meth:`components` of the first group's closed cells, made once (a grid may serve many searches)."""
        if self._open_regions is None:
            self._open_regions = self.components(self.closed[0])
        return self._open_regions

    def components(self, closed):
        """A component label per cell of the open cells (8-connected); -1 where closed."""
        labels, rows, starts, ends = _runs(~closed)
        image = np.full(self.ny * self.nx, -1, np.int64)
        if len(labels):
            lengths = ends - starts
            first = rows * self.nx + starts
            cells = (
                np.repeat(first, lengths) + np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
            )
            image[cells] = np.repeat(labels, lengths)
        return image


def walled_off(problem, grid):
    """True when no path for the disk can join the start to the goal disk round the obstacles of the
    grid's first group."""
    if _straight_way_clear(problem, grid.groups[0]):
        return False
    image = grid.open_regions()
    near = grid.half_diagonal + 1e-9
    return not grid.labels_near(image, problem.start_position, near) & grid.labels_near(
        image, problem.goal_position, problem.goal_radius + near
    )


def _straight_way_clear(problem, group):
    """Whether the disk can go straight from the start to the goal centre round ``group``: samples a
    quarter radius apart, each farther than the radius and half the spacing from every obstacle (the
    bounds hold the whole segment: they are convex and hold both ends)."""
    start, goal = np.asarray(problem.start_position, float), np.asarray(problem.goal_position, float)
    if not len(group):
        return True
    spacing = problem.radius / 4.0
    count = max(2, int(math.ceil(np.hypot(*(goal - start)) / spacing)) + 1)
    u = np.linspace(0.0, 1.0, count)[:, None]
    points = start + u * (goal - start)
    d = rect_signed_distance(
        points[:, 0, None],
        points[:, 1, None],
        group.center[:, 0],
        group.center[:, 1],
        group.angle,
        group.half[:, 0],
        group.half[:, 1],
    )
    return bool((d > problem.radius + spacing / 2.0).all())


class JumpCount:
    """The fewest jumps any path from a point to the goal disk needs, by regions of the open cells with
    the low obstacles closed: a hop between two regions is a jump, possible only where they come
    within ``hop`` (the longest airborne stretch of any jump) of each other."""

    def __init__(self, problem, grid, hop):
        """``grid``: a ClearanceGrid of the obstacles no jump clears and of those some jump may."""
        self.grid = grid
        image = grid.components(grid.closed[0] | grid.closed[1])
        count = int(image.max()) + 1
        near = grid.half_diagonal + 1e-9
        goal = grid.labels_near(image, problem.goal_position, problem.goal_radius + near)
        start = grid.labels_near(image, problem.start_position, near)
        # Only where the start needs a jump is the count worth its set-up (low boxes in clutter part off
        # pockets, not the way).
        self.useful = 1 < count <= MAX_REGIONS and not start & goal
        if not self.useful:
            return
        # Each region's cells on its edge (an open cell beside a closed one) are where a hop leaves or lands.
        shaped = image.reshape(grid.ny, grid.nx)
        padded = np.pad(shaped, 1, constant_values=-1)
        edge = (shaped >= 0) & (
            (padded[:-2, 1:-1] < 0) | (padded[2:, 1:-1] < 0) | (padded[1:-1, :-2] < 0) | (padded[1:-1, 2:] < 0)
        )
        rows, cols = np.nonzero(edge)
        owner = shaped[rows, cols]
        points = np.stack([grid.xs[cols], grid.ys[rows]], axis=1)
        reach = hop + 2.0 * grid.half_diagonal  # cell centres stand for points up to half a diagonal away
        linked = np.zeros((count, count), bool)
        order = np.argsort(owner, kind="stable")
        owner, points = owner[order], points[order]
        bounds = np.searchsorted(owner, np.arange(count + 1))
        for a in range(count):
            mine = points[bounds[a] : bounds[a + 1]]
            others = points[bounds[a + 1] :]
            if not len(mine) or not len(others):
                continue
            lo, hi = mine.min(axis=0) - reach, mine.max(axis=0) + reach
            inside = np.all((others >= lo) & (others <= hi), axis=1)
            if not inside.any():
                continue
            candidates, whose = others[inside], owner[bounds[a + 1] :][inside]
            for start in range(0, len(mine), 512):
                block = mine[start : start + 512]
                close = (
                    np.hypot(block[:, None, 0] - candidates[None, :, 0], block[:, None, 1] - candidates[None, :, 1])
                    <= reach
                )
                hit = np.unique(whose[close.any(axis=0)])
                linked[a, hit] = linked[hit, a] = True
        jumps = np.full(count, np.inf)  # a region no chain of hops reaches: the goal is out of reach from it
        frontier = sorted(goal)
        jumps[frontier] = 0
        depth = 0
        while frontier:
            depth += 1
            reached = np.nonzero(linked[frontier].any(axis=0) & (jumps > depth))[0]
            jumps[reached] = depth
            frontier = reached.tolist()
        self.image, self.jumps = image, jumps
        # Outside the grid (no bounds) lies the free ring's region, which touches every side.
        self.outside = float(jumps[image[0]]) if not grid.bounded and image[0] >= 0 else 0.0

    def at(self, x, y):
        """Lower bounds of the jumps still needed from these points (0 where nothing is known)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        if not self.useful:
            return np.zeros(x.shape)
        grid = self.grid
        col = np.rint((x - grid.origin[0]) / grid.cell).astype(np.int64)
        row = np.rint((y - grid.origin[1]) / grid.cell).astype(np.int64)
        inside = (col >= 0) & (col < grid.nx) & (row >= 0) & (row < grid.ny)
        label = np.where(inside, self.image[np.clip(row, 0, grid.ny - 1) * grid.nx + np.clip(col, 0, grid.nx - 1)], -1)
        # A point in a closed cell (closer to a low obstacle than a clear pose can be): nothing is known.
        return np.where(inside, np.where(label >= 0, self.jumps[np.maximum(label, 0)], 0.0), self.outside)


def _runs(open_cells):
    """Connected components of the open cells (8-connected), as (label, row, start, end) per run of
    open cells along a row (end exclusive)."""
    ny, nx = open_cells.shape
    padded = np.zeros((ny, nx + 2), np.int8)
    padded[:, 1:-1] = open_cells
    edges = np.diff(padded, axis=1)
    row_a, start = np.nonzero(edges == 1)
    row_b, end = np.nonzero(edges == -1)  # both in row order, then column order: the i-th of each pair up
    count = len(start)
    if not count:
        return np.zeros(0, np.int64), row_a, start, end
    # Runs u in row y and v in row y + 1 touch (diagonals included) when v starts at most one past u's
    # end and ends at least one past u's start. Rows are kept apart by keys row * width + column.
    width = nx + 4
    key_start, key_end = row_a * width + start, row_a * width + end
    first = np.searchsorted(key_end, (row_a + 1) * width + start, side="left")  # the first v with end >= start
    last = np.searchsorted(key_start, (row_a + 1) * width + end, side="right")  # past the last v with start <= end
    first = np.minimum(first, last)
    pairs = last - first
    u = np.repeat(np.arange(count), pairs)
    v = np.repeat(first, pairs) + np.arange(len(u)) - np.repeat(np.cumsum(pairs) - pairs, pairs)
    labels = np.arange(count)
    while True:
        low = np.minimum(labels[u], labels[v])
        updated = labels.copy()
        np.minimum.at(updated, u, low)
        np.minimum.at(updated, v, low)
        updated = updated[updated]  # pointer jumping: follow labels to their labels
        if np.array_equal(updated, labels):
            break
        labels = updated
    # Consecutive labels 0..n-1, so they index arrays.
    return np.unique(labels, return_inverse=True)[1], row_a, start, end
