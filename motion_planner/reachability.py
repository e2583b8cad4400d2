"""Whether static obstacles (and the bounds) wall the goal off from the start, proven on a grid.

The distance heuristics only say "unreachable" where their own, looser, picture of the scene is
closed; a gap a little narrower than the character's disk stays open to them, and the search then
has to exhaust a whole region to answer. Here a cell is closed only when every point in it is too
close to an obstacle for the disk's centre (or outside the bounds shrunk by the radius), so the open
cells hold all the free space: when no chain of open cells (8-connected) joins the start to the goal
disk, no path does. Rows of open cells are labelled as runs and joined with the runs they touch in
the next row, so the work is array operations over runs, not cells.
"""

import math

import numpy as np

from .geometry import rect_signed_distance

MAX_CELLS = 2_000_000
FINEST_CELL = 0.04  # m


def walled_off(problem, blocking):
    """True when no path for the disk can join the start to the goal disk round ``blocking``."""
    r = problem.radius
    start = np.asarray(problem.start_position, float)
    goal = np.asarray(problem.goal_position, float)
    if problem.bounds is not None:
        xmin, ymin, xmax, ymax = problem.bounds
        xmin, ymin, xmax, ymax = xmin + r, ymin + r, xmax - r, ymax - r
    else:
        if not len(blocking):
            return False
        reach = blocking.bounding_radius + r
        lo = np.minimum.reduce([(blocking.center - reach[:, None]).min(axis=0), start, goal])
        hi = np.maximum.reduce([(blocking.center + reach[:, None]).max(axis=0), start, goal])
        (xmin, ymin), (xmax, ymax) = lo - 1.0, hi + 1.0  # a free ring round everything: the outside is one
    cell = max(FINEST_CELL, math.sqrt(max(xmax - xmin, 1e-9) * max(ymax - ymin, 1e-9) / MAX_CELLS))
    nx, ny = int(math.ceil((xmax - xmin) / cell)) + 1, int(math.ceil((ymax - ymin) / cell)) + 1
    xs, ys = xmin + np.arange(nx) * cell, ymin + np.arange(ny) * cell  # cell centres; the bounds on the edge
    half_diagonal = cell / math.sqrt(2.0)
    closed = np.zeros((ny, nx), bool)
    cos, sin = np.abs(blocking.cos), np.abs(blocking.sin)
    extent_x = cos * blocking.half[:, 0] + sin * blocking.half[:, 1] + r
    extent_y = sin * blocking.half[:, 0] + cos * blocking.half[:, 1] + r
    for i in range(len(blocking)):
        c = blocking.center[i]
        c0, c1 = np.searchsorted(xs, [c[0] - extent_x[i], c[0] + extent_x[i]])
        r0, r1 = np.searchsorted(ys, [c[1] - extent_y[i], c[1] + extent_y[i]])
        if c0 >= c1 or r0 >= r1:
            continue
        gx, gy = np.meshgrid(xs[c0:c1], ys[r0:r1])
        sd = rect_signed_distance(gx, gy, c[0], c[1], blocking.angle[i], blocking.half[i, 0], blocking.half[i, 1])
        closed[r0:r1, c0:c1] |= sd < r - half_diagonal
    labels, run_row, run_start, run_end = _runs(~closed)
    if not len(labels):
        return True

    def runs_at(px, py, within):
        """Labels of the open runs with a cell whose centre lies within ``within`` of (px, py)."""
        rows = np.nonzero(np.abs(ys - py) <= within)[0]
        found = []
        for row in rows:
            half = math.sqrt(max(within * within - (ys[row] - py) ** 2, 0.0))
            a, b = np.searchsorted(xs, px - half, "left"), np.searchsorted(xs, px + half, "right")
            mine = np.nonzero((run_row == row) & (run_start < b) & (run_end > a))[0]
            found.extend(labels[mine].tolist())
        return set(found)

    near = half_diagonal + 1e-9
    return not (runs_at(start[0], start[1], near) & runs_at(goal[0], goal[1], problem.goal_radius + near))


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
            return labels, row_a, start, end
        labels = updated
