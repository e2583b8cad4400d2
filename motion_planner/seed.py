"""Seed mode: a faithful re-creation of the original student project's search, for the benchmark.

What the original did, and this repeats: the Euclidean distance in metres to the goal, unscaled, as
the heuristic; two states equal only when their positions agree to 1e-6 m and their headings exactly;
collision only at the end pose's disk and along the straight segment from start to end (skipped for
obstacles a jump clears), moving obstacles sampled every 0.1 s along that segment; at most 30 s.
"""

import dataclasses
import math
import time

import numpy as np

from .geometry import disk_outside_bounds, rect_distance
from .planner import Planner

SEED_TIME_CAP = 30.0
SEGMENT_STEP_M = 0.05
MOVING_STEP_S = 0.1


class SeedPlanner(Planner):
    """The original search on the planner's hooks (:class:`Planner` says which): its own heuristic,
    duplicate test and expansion; the planner's queue, limits and plan output."""

    batch_size = 1  # the original expanded one state at a time
    scouts = False  # the baseline searches as it always did
    turning_bound = False  # its own heuristic: the planner's goal-heading tables would go unused

    def __init__(self, problem, **kwargs):
        self.best = {}
        capped = dataclasses.replace(problem.settings, time_limit=SEED_TIME_CAP)
        super().__init__(dataclasses.replace(problem, settings=capped), **kwargs)

    def estimate_start(self):
        x, y = self.problem.start_position
        d = math.hypot(x - self.problem.goal_position[0], y - self.problem.goal_position[1])
        return d, d

    def _seed_key(self, x, y, h, t, m):
        return (round(x, 6), round(y, 6), h)

    def _seed_state_key(self, state):
        st = self.states
        return self._seed_key(float(st.x[state]), float(st.y[state]), float(st.h[state]), 0.0, 0)

    def claim(self, state, f):
        self.best[self._seed_state_key(state)] = (f, state)

    def holders(self, ids):
        return np.array([self.best[self._seed_state_key(state)][1] == state for state in ids.tolist()], bool)

    def expand(self, states, table=None):
        for state in states:
            self._seed_expand_one(state)

    def _seed_expand_one(self, state):
        st = self.states
        table = self.children
        if not table.count:
            return
        parent = int(st.motion[state]) + 1
        px, py, ph, pt, pg = (float(v[state]) for v in (st.x, st.y, st.h, st.t, st.g))
        problem, static, moving = self.problem, self.static, self.moving
        r = problem.radius
        ca, sa = math.cos(math.radians(ph)), math.sin(math.radians(ph))
        v = np.nonzero(table.allowed[parent, table.var_row])[0]  # the variants this state's motion may go on to
        rows = table.var_row[v]
        ex = px + ca * table.end_x[rows] - sa * table.end_y[rows]
        ey = py + sa * table.end_x[rows] + ca * table.end_y[rows]
        ts = pt + table.var_duration[v]
        length = float(np.max(np.hypot(ex - px, ey - py))) if len(v) else 0.0
        u = np.linspace(0.0, 1.0, max(2, int(math.ceil(length / SEGMENT_STEP_M)) + 1))
        sx = px + (ex[:, None] - px) * u[None, :]
        sy = py + (ey[:, None] - py) * u[None, :]
        ok = np.ones(len(v), bool)
        if problem.bounds is not None:
            ok &= disk_outside_bounds(ex, ey, r, problem.bounds) <= 0
        if len(static):
            d_end = rect_distance(
                ex[:, None],
                ey[:, None],
                static.center[:, 0],
                static.center[:, 1],
                static.angle,
                static.half[:, 0],
                static.half[:, 1],
            )
            ok &= ~(d_end < r).any(axis=1)
            d_seg = rect_distance(
                sx[:, :, None],
                sy[:, :, None],
                static.center[:, 0],
                static.center[:, 1],
                static.angle,
                static.half[:, 0],
                static.half[:, 1],
            )
            hit = (d_seg < r).any(axis=1) & ~table.jump_static[rows]
            ok &= ~hit.any(axis=1)
        for i in range(len(moving)):
            cx, cy, angle = moving.poses_at(i, ts)
            ok &= rect_distance(ex, ey, cx, cy, angle, moving.half[i, 0], moving.half[i, 1]) >= r
            for k in np.nonzero(ok)[0]:
                if table.jump_moving[rows[k], i]:
                    continue
                duration = table.var_duration[v[k]]
                n = max(2, int(math.ceil(duration / MOVING_STEP_S)) + 1)
                frac = np.linspace(0.0, 1.0, n)
                mx, my, ma = moving.poses_at(i, pt + frac * duration)
                qx, qy = px + (ex[k] - px) * frac, py + (ey[k] - py) * frac
                if (rect_distance(qx, qy, mx, my, ma, moving.half[i, 0], moving.half[i, 1]) < r).any():
                    ok[k] = False
        gx, gy = problem.goal_position
        for k in np.nonzero(ok)[0].tolist():
            row = rows[k]
            x, y, h = float(ex[k]), float(ey[k]), float(ph + table.end_heading[row])
            g = pg + float(table.var_cost[parent, v[k]])
            key = self._seed_key(x, y, h, 0.0, 0)
            old = self.best.get(key)
            if old is not None and old[0] <= g:
                continue
            distance = math.hypot(x - gx, y - gy)
            child = self.add_child(
                state,
                x=x,
                y=y,
                h=h,
                t=float(ts[k]),
                motion=int(table.motion[row]),
                g=g,
                turn=float(table.turn[row]),
                speed=float(table.var_rate[v[k]]),
                estimate=distance,
                distance=distance,
            )
            self.best[key] = (g, child)


def seed_plan(problem):
    clock = time.perf_counter()
    planner = SeedPlanner(problem)
    result = planner.run()
    result["stats"]["seconds"] = time.perf_counter() - clock
    return result
