"""The behaviour planner: A* over (position, heading, time, motion) after Lau & Kuffner (SCA 2005).

Each state's children come from the behaviour graph; every child motion is tried at each of its turns
and playback rates, along the clip's own root path, and checked against the obstacles at the time the
character is there. States keep their exact pose; a lattice (position cell, heading bin, motion, and a
time bin where obstacles move) only decides which of two states reaching the same cell survives.
"""

import copy
import dataclasses
import heapq
import math
import time
from collections.abc import Callable

import numpy as np

from . import trajectory
from .geometry import (
    ObstacleSet,
    RectCells,
    TrackTable,
    buried_in,
    disk_outside_bounds,
    rect_distance,
    rect_excess,
    rects_hit,
)
from .heuristic import ArrivalBound, CoverageCost, HeadingDeficit, LatticeDirections, distance_heuristic
from .lattice import Lattice, States
from .problem import Problem, ProblemError
from .reachability import ClearanceGrid, JumpCount, walled_off
from .route import Route, RouteHeuristic, WaypointLegs, check_route, corridor_margin

PLAN_FORMAT = "motion-planner-plan/1"
SAMPLE_STEP_M = 0.08  # root path samples at most this far apart ...
SAMPLE_STEP_S = 1.0 / 30.0  # ... and, where obstacles move, at most this far apart in real time
MOVING_STEP_M = 0.15  # ... and no farther than the fastest obstacle moves in that time
NUMERIC_MARGIN = 5e-4  # m
BEND_TOLERANCE = 2e-4  # m: root paths may bend this far off the chord between two samples (it is in the margin)
COARSE = 8  # moving obstacles: every COARSE-th sample first, the rest only where those come close
JUMP_TOLERANCE = 1e-5  # m (and degrees): a cycle ending this near its start closes (well inside the margins)
BATCH = 256  # at most this many states are expanded in one pass (64 where obstacles move: denser samples);
BATCH_GROWTH = 2  # the batch grows by one every this many expansions (first one at a time: easy problems dive)
STATIC_GRID_PAIRS = 4096  # (states x static obstacles) from which the obstacles' grid is faster than all pairs
WALLS_CHECKED_AFTER = 256  # expansions: a search that has not ended by then is asked whether walls close it
TURNING_BOUND_AFTER = 256  # expansions: from then on a goal heading's bound also charges turning on the way
WAY_RATE_AFTER = 16384  # expansions: from then on the arrival bound charges per metre of way (see ArrivalBound)
BATCH_F_WINDOW = 0.01  # a batch: f less than this above the least bucket's floor (plans cost at most this more)
# The queue holds one integer per state, which orders as the tuple (f's bucket, -g, distance to the goal, id)
# would, and compares several times faster: the bucket's index, the bits of -g and of the distance (non-negative
# doubles order as their bits do; -g as the largest int64 less g's), then the id, 64 bits each. Within a bucket
# the deeper state goes first: f itself would order equals by the last bits of costs summed in different orders.
KEY_FIELD = 64
BUCKETS = 4  # buckets to a batch window (windows of one bucket made smaller batches: more passes for as many states)
BUCKET = BATCH_F_WINDOW / BUCKETS
NEAR_SHARE = 0.005  # states with f more than this share (and the window) above the least bucket wait in arrays
NEGATE = (1 << 63) - 1
ID_MASK = (1 << KEY_FIELD) - 1
# A search still running after SCOUT_AFTER of its time or expansion limit sends scouts, one after the other:
# the same search at each SCOUTS weight times its own, with up to that share of the limits (expansions on
# top of the search's, time not). The first, nearly greedy, finds some plan fast where the heuristic is far
# below the cost (corridors); the next looks for a cheaper one below that plan's cost. The search goes on
# below the best plan's cost, and answers with it (and how far from the cheapest it may be) at its limit,
# or once its queue's least g + w h reaches it.
SCOUT_AFTER = 0.2
SCOUTS = ((10.0, 0.1), (1.5, 0.2))  # (weight factor, share of the limits)


def relative_step(max_obstacle_speed):
    """How far apart two neighbouring root samples can be, relative to any obstacle."""
    return SAMPLE_STEP_M + max_obstacle_speed * _moving_step(max_obstacle_speed)


def collision_margin(radius, max_obstacle_speed):
    """What to add to the radius so that clear samples mean a clear path.

    Between two samples s apart (relative to an obstacle) the disk's centre can dip at most
    s^2 / (8 r) closer to a rectangle's corner than at the samples; flat sides give no dip.
    """
    step = relative_step(max_obstacle_speed)
    return step * step / (8.0 * radius) + BEND_TOLERANCE + NUMERIC_MARGIN


def _moving_step(max_obstacle_speed):
    """Real-time sample spacing where obstacles move: 1/30 s, shorter for fast obstacles."""
    return min(SAMPLE_STEP_S, MOVING_STEP_M / max_obstacle_speed) if max_obstacle_speed > 0 else SAMPLE_STEP_S


class Samples:
    """A motion's root at chosen clip times, for every turn, relative to the parent's end pose."""

    def __init__(self, motion, tau):
        self.tau = tau
        xs, ys, hs = [], [], []
        for turn in motion.turns:
            f, l, dh = trajectory.local_path(motion, turn, tau)
            offset = turn if motion.turn_mode == "start" else 0.0
            x, y = trajectory.rotate(f, l, offset)
            xs.append(x)
            ys.append(y)
            hs.append(dh + offset)
        self.x, self.y, self.heading = np.asarray(xs), np.asarray(ys), np.asarray(hs)
        if motion.airborne is not None:
            t0, t1 = motion.airborne
            self.airborne = (tau > t0) & (tau < t1)
        else:
            self.airborne = np.zeros(tau.shape, bool)


class Primitives:
    """One motion tried at all its turns: path samples for static obstacles (close enough in space) and,
    where obstacles move, denser ones (close enough in time at the slowest playback rate)."""

    def __init__(self, motion, dynamic, max_obstacle_speed=0.0):
        self.motion = motion
        self.turns = np.asarray(motion.turns, float)
        self.static = Samples(motion, trajectory.sample_times(motion, SAMPLE_STEP_M, bend_tolerance=BEND_TOLERANCE))
        self.end_heading = self.static.heading[:, -1]
        self.chords = np.column_stack((self.static.x[:, -1], self.static.y[:, -1]))  # (turns, 2): where each ends
        self.moving = None
        if dynamic:
            max_step_s = _moving_step(max_obstacle_speed) * min(motion.speeds)
            self.moving = Samples(motion, trajectory.sample_times(motion, SAMPLE_STEP_M, max_step_s, BEND_TOLERANCE))


def _rate_order(speeds):
    """Playback rates with the clip's own rate first: among equally good children it is kept."""
    return sorted(speeds, key=lambda rate: (abs(math.log(rate)), rate))


def _useful_rates(speeds, dynamic, time_weight):
    """The playback rates worth trying. Where nothing moves, rates of one clip and turn end in the same
    pose and only time differs, so one rate dominates the others: the fastest when time costs, else the
    clip's own (all cost the same). Where obstacles move, timing matters and every rate is tried."""
    if dynamic:
        return _rate_order(speeds)
    if time_weight > 0:
        return [max(speeds)]
    return _rate_order(speeds)[:1]


class ChildTable:
    """Every child of every state, as padded arrays, so one expansion is a few array operations.

    A row is (child motion, turn); a variant is (row, playback rate). The rows are those of every motion
    the behaviour graph leads into, and each parent (a motion, or the start: index motion + 1) has its
    own mask of allowed rows and costs of variants, so a batch of states in different motions is one
    pass (the maze: half as many passes as one per motion). Rows of shorter clips are padded with their
    last sample, which changes no collision result.
    """

    def __init__(self, successors, prims, motions, static, moving, time_weight, dynamic):
        """``successors``: {parent motion (-1: the start): [(child motion, transition cost)]}."""
        targets = sorted({b for children in successors.values() for b, _ in children})
        rows = [(b, j) for b in targets for j in range(len(prims[b].turns))]
        self.count = len(rows)
        if not rows:
            return
        self.x, self.y, _, self.airborne = self._padded([prims[b].static for b in targets])
        self.moving = None
        if dynamic:
            self.moving = self._padded([prims[b].moving for b in targets])
            width = self.moving[0].shape[1]
            self.coarse_columns = np.unique(np.append(np.arange(0, width, COARSE), width - 1))
            self.nearest_coarse = np.argmin(np.abs(np.arange(width)[:, None] - self.coarse_columns[None, :]), axis=1)
        self.motion = np.array([b for b, _ in rows])
        self.turn = np.array([prims[b].turns[j] for b, j in rows])
        self.end_x, self.end_y = self.x[:, -1].copy(), self.y[:, -1].copy()
        self.end_heading = np.array([prims[b].end_heading[j] for b, j in rows])
        self.reach = float(np.max(np.hypot(self.x, self.y)))
        # A circle around each row's samples: rows whose circle keeps clear of an obstacle need no samples.
        lo_x, hi_x, lo_y, hi_y = self.x.min(axis=1), self.x.max(axis=1), self.y.min(axis=1), self.y.max(axis=1)
        self.circle_x, self.circle_y = (lo_x + hi_x) / 2, (lo_y + hi_y) / 2
        self.circle_r = np.max(np.hypot(self.x - self.circle_x[:, None], self.y - self.circle_y[:, None]), axis=1)
        self.any_airborne = bool(self.airborne.any())
        clearance = np.array([motions[b].clearance if motions[b].airborne else -1.0 for b, _ in rows])
        self.jump_static = static.height[None, :] <= clearance[:, None]
        self.jump_moving = moving.height[None, :] <= clearance[:, None]

        variants = [
            (r, rate)
            for r, (b, _) in enumerate(rows)
            for rate in _useful_rates(motions[b].speeds, dynamic, time_weight)
        ]
        self.var_row = np.array([r for r, _ in variants])
        self.var_rate = np.array([rate for _, rate in variants])
        self.var_duration = np.array([motions[rows[r][0]].duration / rate for r, rate in variants])
        self.longest_duration = float(self.var_duration.max())
        self.var_end_x, self.var_end_y = self.end_x[self.var_row], self.end_y[self.var_row]
        self.var_end_heading = self.end_heading[self.var_row]
        self.var_motion, self.var_turn = self.motion[self.var_row], self.turn[self.var_row]
        step = np.array([motions[b].cost for b in self.var_motion]) + time_weight * self.var_duration
        self.allowed = np.zeros((len(motions) + 1, self.count), bool)  # (parent, row)
        self.var_cost = np.full((len(motions) + 1, len(variants)), np.inf)  # (parent, variant)
        for a, children in successors.items():
            for b, cost in children:
                self.allowed[a + 1, self.motion == b] = True
                self.var_cost[a + 1, self.var_motion == b] = cost + step[self.var_motion == b]

    @staticmethod
    def _padded(samples):
        """(x, y, tau, airborne) of every turn of each successor's samples, one row per (successor, turn),
        shorter clips padded with their last sample."""
        width = max(len(s.tau) for s in samples)

        def pad(values):  # (turns, n) -> (turns, width)
            return np.concatenate([values, np.repeat(values[:, -1:], width - values.shape[1], axis=1)], axis=1)

        turns = [len(s.x) for s in samples]
        return (
            np.vstack([pad(s.x) for s in samples]),
            np.vstack([pad(s.y) for s in samples]),
            np.vstack([np.repeat(pad(s.tau[None, :]), n, axis=0) for s, n in zip(samples, turns)]),
            np.vstack([np.repeat(pad(s.airborne[None, :]), n, axis=0) for s, n in zip(samples, turns)]),
        )


class _Batch:
    """The states expanded together: their poses and costs as arrays, and each child row's bounding
    circle placed in the world from each of them, (states, rows)."""

    def __init__(self, st, states, table):
        self.states = states
        self.px, self.py, self.ph, self.pt, self.pg = (
            st.x[states],
            st.y[states],
            st.h[states],
            st.t[states],
            st.g[states],
        )
        self.parent = st.motion[states] + 1  # the row of the behaviour graph's tables (0: before any motion)
        radians = np.radians(self.ph)
        self.ca, self.sa = np.cos(radians), np.sin(radians)
        ca, sa = self.ca[:, None], self.sa[:, None]
        self.cx = self.px[:, None] + ca * table.circle_x - sa * table.circle_y
        self.cy = self.py[:, None] + sa * table.circle_x + ca * table.circle_y


class _Children:
    """Candidate children of a batch, one entry per valid (state ``si``, variant ``vi``) pair."""

    def __init__(self, **arrays):
        self.__dict__.update(arrays)

    def where(self, keep):
        return _Children(**{name: values[keep] for name, values in self.__dict__.items()})


class Planner:
    """Incremental A*: call :meth:`step` until it returns a plan dict (or use :func:`plan`).

    A different search (seed mode, the benchmark's baseline) subclasses it through its hooks only:
    :meth:`estimate_start`, :meth:`claim`, :meth:`holders` and :meth:`expand`, with :meth:`add_child` to
    queue what it makes, and ``batch_size``. Everything with a leading underscore may change freely.
    """

    batch_size = BATCH
    scouts = True  # whether a search near its limits sends scouts (see SCOUT_AFTER)
    turning_bound = True  # whether a goal heading's bound charges turning on the way (see TURNING_BOUND_AFTER)

    def __init__(
        self,
        problem: Problem,
        *,
        progress: Callable[[dict], object] | None = None,
        cancel: Callable[[], bool] | None = None,
        others=None,
    ):
        """``others``: other characters as moving disks (crowd_index.Others), or None."""
        self._clock = time.perf_counter()
        self.others = others
        self.problem = problem
        self.settings = problem.settings
        self.progress = progress
        self.cancel = cancel
        self._set_up_obstacles()
        # A crowd's characters share their motions' samples and tables (others.shared: key -> made once).
        shared = others.shared if others is not None else (lambda key, make: make())
        prims = shared(
            ("primitives", id(problem.motions), self.obstacle_speed),
            lambda: [Primitives(m, self.dynamic, self.obstacle_speed) for m in problem.motions],
        )
        self._set_up_behaviour_graph()
        self._set_up_child_tables(prims, shared)
        self._check_start_and_goal()
        check_route(problem)
        self.route = Route(problem, corridor_margin(SAMPLE_STEP_M, BEND_TOLERANCE, NUMERIC_MARGIN), SAMPLE_STEP_M)
        self._set_up_heuristic(prims)
        self._set_up_search()
        self._start()

    def _set_up_obstacles(self):
        """Static and moving obstacles, and the margins that make the samples' tests conservative."""
        p = self.problem
        self.static = ObstacleSet([o for o in p.obstacles if o.track is None])
        self._static_cells: dict[float, RectCells] = {}  # by reach: made when first needed
        self.moving = ObstacleSet([o for o in p.obstacles if o.track is not None])
        self.dynamic = len(self.moving) > 0 or self.others is not None
        obstacle_speed = max((self.moving.max_speed(i) for i in range(len(self.moving))), default=0.0)
        if self.others is not None:
            obstacle_speed = max(obstacle_speed, self.others.max_speed)
        self.obstacle_speed = obstacle_speed
        # Static obstacles see samples at most SAMPLE_STEP_M apart; moving ones, samples farther apart.
        self.radius_plan = p.radius + collision_margin(p.radius, 0.0)
        # Moving obstacles: a margin for chords, and, near where a track bends, for how far it strays from them.
        self.moving_step = _moving_step(obstacle_speed)
        self.radius_moving = p.radius + collision_margin(p.radius, obstacle_speed)
        bends = np.array([self.moving.track_bend(i, self.moving_step) for i in range(len(self.moving))])
        self.coarse_clearance = self.radius_moving + bends + COARSE / 2 * relative_step(obstacle_speed)
        circles = [self.moving.swept_circle(i) for i in range(len(self.moving))]
        self.moving_circles = (
            np.array([c for c, _ in circles], float).reshape(-1, 2),
            np.array([reach for _, reach in circles], float),
        )
        self.tracks = TrackTable(self.moving) if len(self.moving) else None
        self.moving_speed = np.array([self.moving.max_speed(i) for i in range(len(self.moving))], float)
        self._set_up_wraps()

    def _set_up_wraps(self):
        """Cyclic tracks whose last sample is not their first jump back once a period (the format says
        they should not; a Cycles modifier on keys that do not close makes them). Between two samples
        across that jump the obstacle is anywhere: a child playing across one skips the broad phase and
        the coarse filter for that obstacle, and a sample within a sample spacing of a jump is also tested
        against the poses on both sides of it. Away from the jumps, the obstacle moves no faster than its
        pieces say."""
        m = self.moving
        tracks = [m.obstacles[i].track for i in range(len(m))]
        self.jumps = np.array(
            [
                t.cycle
                and not (
                    np.allclose(t.centers[0], t.centers[-1], rtol=0.0, atol=JUMP_TOLERANCE)
                    and np.isclose(t.angles[0] % 360, t.angles[-1] % 360, rtol=0.0, atol=JUMP_TOLERANCE)
                )
                for t in tracks
            ],
            bool,
        )
        self.wrap_t0 = np.array([t.times[0] for t in tracks], float)
        self.wrap_period = np.array([t.times[-1] - t.times[0] if t.cycle else np.inf for t in tracks], float)
        self.wrap_sides = np.array(  # (obstacles, first / last sample, centre x, y and cos, sin of the angle)
            [
                np.c_[t.centers[[0, -1]], np.cos(np.radians(t.angles[[0, -1]])), np.sin(np.radians(t.angles[[0, -1]]))]
                for t in tracks
            ],
            float,
        ).reshape(-1, 2, 4)

    def _across_a_jump(self, index, t0, t1):
        """Whether obstacles ``index`` jump back (within a sample spacing) between times t0 and t1."""
        if not self.jumps.any():
            return np.zeros(np.shape(index), bool)
        w0, period, step = self.wrap_t0[index], self.wrap_period[index], self.moving_step
        before = np.floor((t0 - step - w0) / period)
        return self.jumps[index] & (np.floor((t1 + step - w0) / period) > before)

    def _near_a_jump(self, index, times):
        """Which of these times (of obstacles ``index``) lie within a sample spacing of a jump back."""
        phase = np.mod(times - self.wrap_t0[index], self.wrap_period[index])
        return self.jumps[index] & ((phase < self.moving_step) | (self.wrap_period[index] - phase < self.moving_step))

    def _hits_across_jumps(self, x, y, index, times, clearance):
        """Hits of these samples against the poses either side of a jump back they lie near."""
        hit = np.zeros(len(x), bool)
        near = np.nonzero(self._near_a_jump(index, times))[0]
        if not len(near):
            return hit
        i = index[near]
        half = self.moving.half[i]
        reach = clearance[near] + self.moving_speed[i] * self.moving_step  # how far it goes in a spacing
        for side in (0, 1):
            cx, cy, cos, sin = self.wrap_sides[:, side][i].T
            hit[near] |= rects_hit(x[near], y[near], cx, cy, cos, sin, half[:, 0], half[:, 1], reach)
        return hit

    def _set_up_behaviour_graph(self):
        """Per motion (index; -1 before the first) the motions that may follow it and at what cost."""
        p = self.problem
        self.names = [m.name for m in p.motions]
        self.successors = {}
        for a in range(len(p.motions)):
            self.successors[a] = [
                (self.names.index(dst), cost)
                for (src, dst), cost in sorted(
                    p.transitions.items(), key=lambda item: (self.names.index(item[0][0]), self.names.index(item[0][1]))
                )
                if src == self.names[a]
            ]
        if p.start_motion is None:
            self.successors[-1] = [(b, 0.0) for b in range(len(p.motions))]
        else:
            self.successors[-1] = self.successors[self.names.index(p.start_motion)]
        self.start_motion = -1 if p.start_motion is None else self.names.index(p.start_motion)
        self.goal_motions = None if p.goal_motions is None else {self.names.index(n) for n in p.goal_motions}

    def _set_up_child_tables(self, prims, shared):
        p, s = self.problem, self.settings

        def table(successors):
            return ChildTable(successors, prims, p.motions, self.static, self.moving, s.time_weight, self.dynamic)

        key = (
            "tables",
            id(p.motions),
            id(p.transitions),
            p.start_motion,
            self.obstacle_speed,
            s.time_weight,
            tuple(self.static.height),
            tuple(self.moving.height),
        )
        self.children = shared(key + ("all",), lambda: table(self.successors))
        # Where obstacles move, samples are dense in time and rows are padded to the longest clip in their
        # table: there one table per motion, each as wide as its own children, is faster than one for all.
        self.tables = (
            shared(key, lambda: {a: table({a: children}) for a, children in self.successors.items()})
            if self.dynamic
            else None
        )

    def _set_up_heuristic(self, prims):
        """The distance bound (obstacles a jump cannot clear block it) and the cost tables over it."""
        p, s = self.problem, self.settings
        max_clearance = max((m.clearance for m in p.motions if m.airborne), default=-1.0)
        self.blocking = ObstacleSet([o for o in self.static.obstacles if o.height > max_clearance])
        base = distance_heuristic(p, self.blocking) if self.others is None else self.others.heuristic(p, self.blocking)
        self.heuristic = RouteHeuristic(p, base, self.blocking, self.route.grid)
        self.low = ObstacleSet([o for o in self.static.obstacles if o.height <= max_clearance])
        self._grid = None
        self._walls_checked = False
        uses = self._cheapest_uses()
        self._set_up_jump_count(uses)
        self.cost_per_metre = min((step / length for _, step, length in uses if length > 0), default=0.0)
        count = len(p.motions)
        graph = dict(
            step_costs=[m.cost + s.time_weight * m.duration / max(m.speeds) for m in p.motions],
            successors=[self.successors[m] for m in range(count)] + [self.successors[-1]],
            goal_motions=self.goal_motions,
        )
        self.dive_step = 0.5 * min(graph["step_costs"])  # see _pop_batch
        lengths = [trajectory.path_length(m) for m in p.motions]
        self.coverage = CoverageCost(lengths=lengths, max_distance=self.heuristic.max_distance, **graph)
        self.legs = None
        if p.waypoints:
            any_end = dict(graph, goal_motions=None)  # a leg between waypoints may end in any motion
            legs = CoverageCost(lengths=lengths, max_distance=self.heuristic.max_distance, **any_end)
            self.legs = WaypointLegs(self.heuristic, legs, self.coverage.least)
        # With a goal heading, the same table over degrees: the cheapest way to turn far enough to face it.
        self.turning = None
        if p.goal_heading is not None:
            self.turning = CoverageCost(
                lengths=[min(180.0, float(np.max(np.abs(prim.end_heading)))) for prim in prims],
                max_distance=180.0,
                resolution=1.0,
                **graph,
            )
        self.deficit = self.free_coverage = self.arrival = None
        self._deficit_inputs = (prims, lengths, graph["step_costs"], graph["successors"])  # see TURNING_BOUND_AFTER
        self._arrival_inputs = None  # the same, until the arrival bound charges per metre of way (WAY_RATE_AFTER)
        shortest_step = min(m.duration / max(m.speeds) for m in p.motions)
        self.directions = LatticeDirections.of(
            np.concatenate([prim.chords for prim in prims]),
            np.concatenate([prim.end_heading for prim in prims]),
            steps=math.ceil(s.horizon / shortest_step) + 1,
        )
        self.start_row = count if self.start_motion == -1 else self.start_motion
        # For the horizon: no motion covers more path per second than the fastest, or more than the longest.
        self.fastest_speed = max(trajectory.path_length(m) * max(m.speeds) / m.duration for m in p.motions)
        self.longest_step = max(trajectory.path_length(m) for m in p.motions)

    def _set_up_heading_deficit(self):
        """With a goal heading: the excess path length that turning to it while moving costs (see
        :class:`HeadingDeficit`), for plans whose motions all move; plans that also stand (an idle that
        turns in place) cost at least the cheapest standing motion plus covering the rest in any order.
        Made once the search has gone on a while: most searches end sooner than it pays."""
        p, s = self.problem, self.settings
        prims, lengths, step_costs, _ = self._deficit_inputs
        if p.goal_heading is None:
            return
        standing = [m for m, length in enumerate(lengths) if length < 0.5 * s.position_resolution]
        moving = [
            (lengths[m], math.hypot(x, y), math.degrees(math.atan2(y, x)), turn)
            for m, prim in enumerate(prims)
            if m not in standing
            for (x, y), turn in zip(prim.chords, prim.end_heading)
        ]
        if not moving:
            return
        self.deficit = HeadingDeficit(moving, p.goal_heading_tolerance)
        if standing:
            count = len(p.motions)
            any_order = [[(b, 0.0) for b in range(count)] for _ in range(count + 1)]
            self.free_coverage = CoverageCost(
                lengths=lengths,
                step_costs=step_costs,
                successors=any_order,
                goal_motions=None,
                max_distance=self.heuristic.max_distance,
                resolution=0.02,  # coarser than the graph's own: cheaper to fill, and a little lower
            )
            self.standing_cost = min(step_costs[m] for m in standing)
            self.standing_length = max(lengths[m] for m in standing)

    def _set_up_arrival(self, *, way_rate):
        """The cost of facing the way and arriving (:class:`ArrivalBound`), for every motion and heading;
        ``way_rate`` only in a search that has gone on a long while, for what it costs to make."""
        p = self.problem
        prims, lengths, step_costs, successors = self._deficit_inputs or self._arrival_inputs
        moves = [(lengths[m], prim.chords, prim.end_heading) for m, prim in enumerate(prims)]
        tolerance = p.goal_heading_tolerance if p.goal_heading is not None else None
        try:
            self.arrival = ArrivalBound(moves, step_costs, successors, self.goal_motions, tolerance, way_rate=way_rate)
        except ArithmeticError:  # rounding made a cycle's sum negative: plan without this bound (or this rate)
            if not way_rate:
                self.arrival = None

    def _set_up_search(self):
        s = self.settings
        self.states = States()
        self.lattice = Lattice()
        self.open: list[int] = []  # queue keys (see KEY_FIELD) of states with f below self._near ...
        self._far: list[tuple[np.ndarray, ...]] = []  # ... the rest as arrays (f, g, distance, id), unsorted
        self._far_count = 0
        self._near = math.inf
        self.expansions = 0
        self._unexpanded = np.zeros(0, np.int64)  # the batch that ended the search (see _bound)
        self._dive_bucket = -1  # the last batch's first bucket, and the deepest g expanded (see _pop_batch)
        self._deepest = -math.inf
        self.horizon_cut = False  # whether the horizon has kept a state from being made or expanded
        self.scout_expansions = 0  # apart: the batches grow with the search's own, and max_expansions holds them
        self.generated = 0
        self.result: dict | None = None
        self.closest = (math.inf, 0)
        self._scout: Planner | None = None
        self.scouts_sent = 0
        self.incumbent: dict | None = None  # the best scout's plan
        self._incumbent_of: Planner = self
        self.upper = math.inf  # its cost: nothing as dear is queued
        self.res_p = s.position_resolution
        self.res_h = s.heading_resolution
        self.res_t = s.time_resolution
        self._set_up_codes()

    def _start(self):
        """The start state: queued, or the search's answer already where the set-up proves one."""
        p = self.problem
        start = self.states.add(
            x=p.start_position[0],
            y=p.start_position[1],
            h=p.start_heading,
            t=0.0,
            motion=self.start_motion,
            g=0.0,
            parent=-1,
            turn=0.0,
            speed=0.0,
            passed=0,
        )
        h0, self.h_start = self.estimate_start()
        if self.others is not None:
            self.h_start = max(self.h_start, float(self.others.wait_cost(np.zeros(1))[0]))
        self.states.estimate[start] = self.h_start
        if self._is_goal(start):
            self.result = self._finish("found", start, "the character already stands in the goal")
        elif self._jumps_fall_short(start, h0):
            self.result = self._finish(
                "no_path",
                start,
                "the goal cannot be reached: low obstacles lie across "
                "every way and no jump's airborne stretch carries the disk over them "
                f"(it must clear the obstacle and {2 * p.radius:g} m of disk); add a longer "
                "jump, or move the goal or the obstacles",
            )
        elif not math.isfinite(self.h_start):
            self.result = self._finish("no_path", start, self._walled_off_message(start))
        elif self._beyond_horizon(0.0, h0):
            self.result = self._finish(
                "no_path",
                start,
                f"the goal is at least {h0:.1f} m away and the fastest "
                f"motion covers {self.fastest_speed:.2f} m/s, so no plan reaches it within the "
                f"horizon of {self.settings.horizon:g} s (settings.horizon); raise the horizon",
            )
        else:
            self.claim(start, self.h_start)
            self._push(start, self.h_start, h0)
            self._near = _near_above(_key_f(self.open[0]))

    # --- set-up ----------------------------------------------------------------------------------

    def _check_start_and_goal(self):
        p = self.problem
        x, y = p.start_position
        for i, obstacle in enumerate(p.obstacles):
            group, index = (
                (self.moving, self.moving.obstacles.index(obstacle))
                if obstacle.track
                else (self.static, self.static.obstacles.index(obstacle))
            )
            cx, cy, angle = group.poses_at(index, [0.0])
            d = float(np.min(rect_distance(x, y, cx, cy, angle, group.half[index, 0], group.half[index, 1])))
            if d < p.radius:
                raise ProblemError(
                    "character.position",
                    f"the character's disk overlaps obstacle \"{obstacle.name}\" "
                    f"(obstacles[{i}]) at the start; move the character or the obstacle",
                )
        if p.bounds is not None and disk_outside_bounds(x, y, p.radius, p.bounds) > 0:
            raise ProblemError("character.position", "the character's disk is not inside the bounds at the start")
        i = buried_in(p.obstacles, *p.goal_position, p.goal_radius, p.radius)
        if i is not None:
            raise ProblemError(
                "goal.position",
                f"the goal lies inside obstacle \"{p.obstacles[i].name}\" "
                f"(obstacles[{i}]): no pose in the goal disk is clear of it; move the goal",
            )

    def _walled_off_message(self, start=None):
        p = self.problem
        if start is not None and self.heuristic.corridor_closed(*p.start_position):
            return (
                f"the corridor (half width {p.corridor.half_width:g} m) does not lead from the start to the goal: "
                "static obstacles close it, or leave no gap in it as wide as the character's disk "
                f"({2 * p.radius:g} m); move the obstacles off the route or widen the corridor"
            )
        return (
            "the goal cannot be reached: static obstacles (or the bounds) wall it off from the start, or leave "
            f"no gap as wide as the character's disk ({2 * self.problem.radius:g} m); move the goal or open a way"
        )

    def _exhausted_message(self):
        p = self.problem
        if p.corridor is not None or p.waypoints:
            return self.route.exhausted_message(self.settings.horizon, self.states)
        boxed_in = self._boxed_in_message()
        if boxed_in is not None:
            return boxed_in
        return (
            f"no path within the horizon of {self.settings.horizon:g} s: every reachable state was explored; "
            "move the goal, remove an obstacle, or allow more motions or turns"
        )

    def _boxed_in_message(self):
        """Where no state the search reached lies more than one motion from the start: the start is boxed
        in (say, facing a wall or the bounds with turns too small to get away). Names what is near it."""
        p, st = self.problem, self.states
        x0, y0 = p.start_position
        reached = np.hypot(st.x[: st.count] - x0, st.y[: st.count] - y0)
        if self.horizon_cut or not st.count or reached.max() > self.longest_step + 1e-6:
            return None
        reach = self.longest_step + p.radius
        static = self.static
        gaps = np.hypot(static.center[:, 0] - x0, static.center[:, 1] - y0) - static.bounding_radius
        near = [f'"{static.obstacles[i].name}"' for i in np.argsort(gaps)[:3] if gaps[i] < reach]
        if p.bounds is not None and self._near_bounds(np.array([x0]), np.array([y0]), reach):
            near.append("the bounds")
        what = " or ".join([", ".join(near[:-1]), near[-1]] if len(near) > 1 else near) or "the obstacles round it"
        turns = max(abs(t) for m in p.motions for t in m.turns)
        return (
            f"the character cannot get away from its start: every motion it can make from there (facing "
            f"{p.start_heading:g} degrees, turning at most {turns:g} degrees a motion) runs into {what} within "
            f"{self.longest_step:.2g} m; turn or move the start, move what is in the way, or add a motion that "
            "turns further (an idle that turns on the spot)"
        )

    def _clearance_grid(self):
        """The grid of what the disk's centre cannot reach, made when first needed (easy problems never are);
        in a bounded scene it depends only on the radius and the static obstacles, so a crowd's characters
        share it."""
        if self._grid is None:
            p = self.problem

            def make():
                return ClearanceGrid(p, [self.blocking, self.low])

            if self.others is None or p.bounds is None:
                self._grid = make()
            else:
                scene = tuple(
                    tuple((tuple(o.center), tuple(o.size), o.angle, o.height) for o in group.obstacles)
                    for group in (self.blocking, self.low)
                )
                self._grid = self.others.shared(("clearance", p.radius, tuple(p.bounds), scene), make)
        return self._grid

    def _jumps_fall_short(self, state, distance):
        """Whether walls alone leave a way to the goal (``distance``: the state's distance bound) but no
        chain of jumps crosses the low obstacles on it."""
        if self.jump_count is None or math.isfinite(self.jump_count.at(self.states.x[state], self.states.y[state])):
            return False
        return math.isfinite(distance) and not walled_off(self.problem, self._clearance_grid())

    def _cheapest_uses(self):
        """(motion, the cheapest one use of it costs with the transition into it, its root path length)
        for every motion the behaviour graph leads into."""
        p = self.problem
        incoming = {b: math.inf for b in range(len(p.motions))}
        for children in self.successors.values():
            for b, cost in children:
                incoming[b] = min(incoming[b], cost)
        return [
            (
                motion,
                incoming[b] + motion.cost + self.settings.time_weight * motion.duration / max(motion.speeds),
                trajectory.path_length(motion),
            )
            for b, motion in enumerate(p.motions)
            if math.isfinite(incoming[b])
        ]

    def _set_up_jump_count(self, uses):
        """Where low obstacles part the scene into regions only a jump leaves: the fewest jumps still
        needed, and what each costs at least beyond covering its length (see :meth:`_cost_to_go`).
        ``uses``: :meth:`_cheapest_uses`."""
        self.jump_count = None
        jumps = [(m, step, length) for m, step, length in uses if m.airborne is not None and m.clearance > 0]
        if not len(self.low) or not jumps:
            return
        hop = max(trajectory.path_length(m, *m.airborne) for m, _, _ in jumps)
        count = JumpCount(self.problem, self._clearance_grid(), hop)
        if not count.useful:
            return
        self.jump_count = count
        self.jump_cost = min(step for _, step, _ in jumps)
        self.jump_length = max(length for _, _, length in jumps)
        rates = [step / length for m, step, length in uses if (m.airborne is None or m.clearance <= 0) and length > 0]
        if self.jump_length > 0:
            rates.append(self.jump_cost / self.jump_length)
        self.jump_rest_per_metre = min(rates, default=0.0)

    # --- states ----------------------------------------------------------------------------------

    def estimate_start(self):
        """Hook: (distance lower bound, cost-to-go lower bound) at the start; inf when walled off."""
        x, y = self.problem.start_position
        distance = float(self.heuristic.lower_bounds([x], [y], [0], exact=True)[0])
        cost = float(
            self._cost_to_go(
                self.start_row,
                np.array([distance]),
                np.array([self.problem.start_heading]),
                np.array([x]),
                np.array([y]),
                np.zeros(1, np.int64),
            )[0]
        )
        return distance, cost

    def _beyond_horizon(self, times, distances):
        """Which states cannot reach the goal without expanding a state later than the horizon: the last
        state expanded lies within one motion of the goal disk, and no motion is faster than the fastest.
        States in the goal disk (distance 0) are never beyond it: they may be goals themselves."""
        distances = np.asarray(distances, float)
        late = times + (distances - self.longest_step) / max(self.fastest_speed, 1e-12) > self.settings.horizon
        return late & (distances > 0)

    def _near_bounds(self, x, y, reach):
        """Whether any of these points lies within ``reach`` of the bounds' edge."""
        xmin, ymin, xmax, ymax = self.problem.bounds
        return bool((np.minimum(np.minimum(x - xmin, y - ymin), np.minimum(xmax - x, ymax - y)) < reach).any())

    def _cost_to_go(self, motion_rows, distances, headings, x=None, y=None, passed=None, arrival=True):
        """Admissible cost-to-go for states in these motions (rows of the coverage tables) at these distances,
        headings and positions (where given), with ``passed`` waypoints behind them (where given): the
        largest of what covering the distance (no less than the heading lattice's zigzag), turning to the
        goal heading, the jumps still needed, facing the way and arriving (unless ``arrival`` is False) and
        the legs between the waypoints still to pass cost.

        A plan with n >= k jumps (k: the fewest still needed) costs at least n J (J: the cheapest jump) plus
        the rest of the distance at the cheapest walking rate; every jump beyond k covers at most the
        longest jump's length at J, so k J + min(walking, J / longest) x (distance - k longest) bounds all.
        """
        distances = np.asarray(distances, float)
        if self.directions is not None and x is not None:
            distances = self._zigzag_length(np.broadcast_to(distances, np.shape(x)), headings, x, y)
        cost = np.maximum(self.coverage.cost(motion_rows, distances), distances * self.cost_per_metre)
        if self.jump_count is not None and x is not None:
            k = self.jump_count.at(x, y)
            known = np.isfinite(k)  # inf: no chain of jumps leads to the goal from there
            k = np.where(known, k, 0.0)
            jumps = k * self.jump_cost + self.jump_rest_per_metre * np.maximum(distances - k * self.jump_length, 0.0)
            cost = np.maximum(cost, np.where(known, jumps, np.inf))
        if self.turning is not None:
            p = self.problem
            off = np.abs((p.goal_heading - np.asarray(headings, float) + 180.0) % 360.0 - 180.0)
            cost = np.maximum(cost, self.turning.cost(motion_rows, np.maximum(off - p.goal_heading_tolerance, 0.0)))
        if self.deficit is not None and x is not None:
            cost = np.maximum(cost, self._turning_on_the_way(motion_rows, distances, headings, x, y))
        if arrival and self.arrival is not None and x is not None:
            cost = self._with_arrival_cost(cost, motion_rows, headings, x, y)
        if self.legs is not None and passed is not None:
            rows = np.broadcast_to(motion_rows, distances.shape)
            cost = np.maximum(cost, self.legs.bounds(rows, np.asarray(x, float), np.asarray(y, float), passed))
        return cost

    def _to_goal(self, x, y):
        """The goal centre less these positions: (dx, dy) arrays."""
        gx, gy = self.problem.goal_position
        return gx - np.asarray(x, float), gy - np.asarray(y, float)

    def _with_arrival_cost(self, cost, motion_rows, headings, x, y):
        """``cost``, or where it is more, the cost of making the way to the goal at the graph's cheapest
        rate, facing it and arriving (:class:`ArrivalBound`), obstacles aside."""
        p, arrival = self.problem, self.arrival
        dx, dy = self._to_goal(x, y)
        straight = np.hypot(dx, dy) - p.goal_radius
        near = arrival.rate * straight + arrival.most > cost  # elsewhere the way round obstacles costs more already
        if not near.any():
            return cost
        straight, rows = straight[near], motion_rows[near] if np.ndim(motion_rows) else motion_rows
        toward = np.degrees(np.arctan2(dy[near], dx[near]))
        headings = np.asarray(headings, float)[near] - toward
        goal = headings if p.goal_heading is None else p.goal_heading - toward
        cost = cost.copy()
        cost[near] = np.maximum(cost[near], arrival.rate * straight + arrival.extra(rows, headings, goal, straight))
        return cost

    def _zigzag_length(self, distances, headings, x, y):
        """``distances``, or where it is more, the path length a heading lattice needs from these states to
        the goal disk, obstacles aside (:class:`LatticeDirections`)."""
        p = self.problem
        dx, dy = self._to_goal(x, y)
        away = np.hypot(dx, dy)
        near = (away - p.goal_radius) * self.directions.most > distances  # elsewhere the way round is longer
        if not near.any():
            return distances
        away, dx, dy = away[near], dx[near], dy[near]
        windows = np.degrees(np.arcsin(np.clip(p.goal_radius / np.maximum(away, 1e-12), 0.0, 1.0)))
        angles = np.degrees(np.arctan2(dy, dx)) - np.asarray(headings, float)[near]
        distances = distances.copy()
        distances[near] = np.maximum(distances[near], (away - p.goal_radius) * self.directions.factors(angles, windows))
        return distances

    def _turning_on_the_way(self, motion_rows, distances, headings, x, y):
        """The cost of a plan that turns to the goal heading as it goes (:class:`HeadingDeficit`), or
        stands to turn."""
        p = self.problem
        dx, dy = self._to_goal(x, y)
        straight = np.hypot(dx, dy) - p.goal_radius
        cost = np.zeros(len(straight))
        near = straight + self.deficit.most > distances  # elsewhere the way round obstacles is longer already
        if not near.any():
            return cost
        toward = np.degrees(np.arctan2(dy[near], dx[near]))
        excess = self.deficit.excess(np.asarray(headings, float)[near] - toward, p.goal_heading - toward)
        rows = motion_rows[near] if np.ndim(motion_rows) else motion_rows
        found = self.coverage.cost(rows, np.maximum(distances[near], straight[near] + excess))
        if self.free_coverage is not None:
            standing = self.free_coverage.least(distances[near] - self.standing_length) + self.standing_cost
            found = np.minimum(found, standing)
        cost[near] = found
        return cost

    def _push(self, state, h, distance):
        """Queue by f's bucket (see BUCKET); within one the deeper state, then the one nearer the goal, then
        the older (state ids count up as states are made).

        (Children are queued in :meth:`_expand` with the same key.)
        """
        g = float(self.states.g[state])
        self._queue(np.array([g + self.settings.weight * h]), np.array([g]), np.array([distance]), np.array([state]))

    def _queue(self, f, g, distance, ids):
        """Queue states: those with f below ``_near`` in the heap, the rest in the far arrays, which cost
        next to nothing to add to (most of them are never expanded) and enter the heap once it nears them."""
        far = ~(f < self._near)  # (a NaN too: it never comes near)
        if far.any():
            self._far.append((f[far], g[far], distance[far], ids[far]))
            self._far_count += int(far.sum())
            near = ~far
            f, g, distance, ids = f[near], g[near], distance[near], ids[near]
        open_, push = self.open, heapq.heappush
        for key in _queue_keys(f, g, distance, ids):
            push(open_, key)

    def _bring_near(self):
        """Move the far states whose f comes within NEAR_SHARE of the least into the heap."""
        f, g, distance, ids = (np.concatenate(parts) for parts in zip(*self._far))
        least = float(f.min())
        if self.open:
            least = min(least, _key_f(self.open[0]))
        self._near = _near_above(least)
        near = f < self._near
        keys = _queue_keys(f[near], g[near], distance[near], ids[near])
        if len(keys) > len(self.open):
            self.open.extend(keys)
            heapq.heapify(self.open)
        else:
            for key in keys:
                heapq.heappush(self.open, key)
        far = ~near
        self._far = [(f[far], g[far], distance[far], ids[far])] if far.any() else []
        self._far_count = int(far.sum())

    def _set_up_codes(self):
        """The numbering of lattice cells: (position cell, heading bin, motion, time bin) as one integer.

        Within two motions' reach of the goal disk, position cells are a quarter the size: there the
        goal test decides between states a few centimetres apart, and the states are few. With a goal
        heading, or where obstacles move, one motion's reach: there the search turns in place or waits
        near the goal, and a wider fine zone multiplies those states (measured: 1.5-2x the expansions,
        no cheaper plan).

        Motions that stand in place (idle: their root travels less than half a position cell) have
        heading bins as wide as their turn step: they differ from their parent by heading alone, in those
        steps, and finer bins only keep near-copies of the same in-place turn (the maze: 26 600 -> 19 000
        expansions, same plans).
        """
        p, s = self.problem, self.settings
        self.motion_res_h = np.array(
            [self.res_h]
            + [
                self.res_h * max(1, round(m.turn_range[2] / self.res_h))
                if trajectory.path_length(m) < 0.5 * self.res_p
                else self.res_h
                for m in p.motions
            ]
        )  # indexed by motion + 1 (the start's "no motion" first)
        longest = max(m.duration / min(m.speeds) for m in p.motions)
        fastest = max(trajectory.path_length(m) * max(m.speeds) / m.duration for m in p.motions)
        if p.bounds is not None:
            xmin, ymin, xmax, ymax = p.bounds
        else:
            reach = (s.horizon + longest) * fastest
            (x, y) = p.start_position
            xmin, ymin, xmax, ymax = x - reach, y - reach, x + reach, y + reach
        # The lattice is laid out in the start's frame (its position a cell's centre, its heading a bin's),
        # so a problem moved or turned as a whole is planned alike.
        self.heading_shift = p.start_heading - self.motion_res_h / 2
        a = math.radians(p.start_heading)
        self.lattice_frame = (p.start_position[0], p.start_position[1], math.cos(a), math.sin(a))
        corners = self._lattice_xy(np.array([xmin, xmax, xmax, xmin]), np.array([ymin, ymin, ymax, ymax]))
        self.cell_origin = tuple(int(np.floor(c.min())) - 2 for c in corners)
        self.cell_counts = tuple(int(np.floor(c.max())) + 3 - o for c, o in zip(corners, self.cell_origin))
        motion_reach = self.children.reach if self.children.count else 0.0
        self.fine_zone = (1 if p.goal_heading is not None or self.dynamic else 2) * motion_reach + p.goal_radius
        self.fine_res = self.res_p / 4.0
        self.fine_count = 2 * math.ceil(self.fine_zone / self.fine_res) + 2
        positions = self.cell_counts[0] * self.cell_counts[1] + self.fine_count**2
        headings = math.floor(360.0 / self.res_h) + 1
        times = math.floor((s.horizon + longest) / self.res_t) + 2 if self.dynamic else 1
        self.radices = (headings, len(p.motions) + 1, times)
        if 2 * positions * headings * (len(p.motions) + 1) * times * (len(p.waypoints) + 1) >= 2**62:
            raise ProblemError(
                "settings.position_resolution",
                "the duplicate-detection lattice is too fine for "
                "the size of this problem; use a coarser position, heading or time resolution",
            )

    def _lattice_xy(self, x, y):
        """Positions in cell units of the start's frame, the start at a cell's centre."""
        x0, y0, c, sn = self.lattice_frame
        dx, dy = np.asarray(x, float) - x0, np.asarray(y, float) - y0
        return (c * dx + sn * dy) / self.res_p + 0.5, (c * dy - sn * dx) / self.res_p + 0.5

    def _codes(self, x, y, h, t, m, to_goal=None, passed=None):
        """Lattice cell codes of states given as arrays (``to_goal``: their distances to the goal centre).

        States that meet the goal get cells of their own: a plan that is complete never gives way to a
        state that merely looks as promising.
        """
        nx, ny = self.cell_counts
        nh, nm, nt = self.radices
        fx, fy = self._lattice_xy(x, y)
        kx = np.clip(np.floor(fx).astype(np.int64) - self.cell_origin[0], 0, nx - 1)
        ky = np.clip(np.floor(fy).astype(np.int64) - self.cell_origin[1], 0, ny - 1)
        cell = kx * ny + ky
        gx, gy = self.problem.goal_position
        to_goal = np.hypot(x - gx, y - gy) if to_goal is None else to_goal
        near = to_goal < self.fine_zone
        if near.any():
            half = self.fine_count // 2
            _, _, c, sn = self.lattice_frame
            dx, dy = x[near] - gx, y[near] - gy
            fx = np.floor((c * dx + sn * dy) / self.fine_res).astype(np.int64) + half
            fy = np.floor((c * dy - sn * dx) / self.fine_res).astype(np.int64) + half
            cell[near] = nx * ny + fx * self.fine_count + fy
        m = np.asarray(m, np.int64)
        kh = np.floor(np.mod(h - self.heading_shift[m + 1], 360.0) / self.motion_res_h[m + 1]).astype(np.int64)
        code = (cell * nh + kh) * nm + (m + 1)
        if self.dynamic:
            code = code * nt + np.clip(np.floor(t / self.res_t).astype(np.int64), 0, nt - 1)
        if self.route.count:  # a state that has passed more waypoints is another state
            code = code * (self.route.count + 1) + passed
        return 2 * code + self._meets_goal(to_goal, h, m, passed)

    def claim(self, state, f):
        """Hook: let the start state ``state`` hold its lattice cell with estimate ``f``."""
        st = self.states
        code = self._codes(
            st.x[state : state + 1],
            st.y[state : state + 1],
            st.h[state : state + 1],
            st.t[state : state + 1],
            st.motion[state : state + 1],
            passed=st.passed[state : state + 1],
        )
        slot = self.lattice.slots(code)
        self.lattice.best_f[slot] = f
        self.lattice.best_id[slot] = state
        st.slot[state] = slot[0]

    def holders(self, ids):
        """Hook: which of these states still hold their lattice cell (a better one may have taken it since)."""
        return self.lattice.best_id[self.states.slot[ids]] == ids

    def _meets_goal(self, to_goal, h, m, passed=None):
        """Whether states at these distances from the goal centre, headings and motions (and counts of
        waypoints passed) meet the goal."""
        p = self.problem
        ok = to_goal <= p.goal_radius
        if self.route.count:
            ok &= (passed if passed is not None else 0) >= self.route.count
        if p.goal_heading is not None:
            ok &= np.abs((h - p.goal_heading + 180.0) % 360.0 - 180.0) <= p.goal_heading_tolerance + 1e-9
        if self.goal_motions is not None:
            ok &= np.isin(m, sorted(self.goal_motions))
        return ok

    def _goals(self, ids):
        """Which of these states meet the goal."""
        p, st = self.problem, self.states
        to_goal = np.hypot(st.x[ids] - p.goal_position[0], st.y[ids] - p.goal_position[1])
        ok = self._meets_goal(to_goal, st.h[ids], st.motion[ids], st.passed[ids])
        if self.others is not None and ok.any():  # a crowd's character stands at its goal for ever
            ok[ok] = self.others.can_stay(self, st.x[ids[ok]], st.y[ids[ok]], st.t[ids[ok]])
        return ok

    def _is_goal(self, state):
        return bool(self._goals(np.array([state]))[0])

    # --- search ----------------------------------------------------------------------------------

    def step(self, max_expansions: int = 1000) -> dict | None:
        """Expand up to ``max_expansions`` states; returns the plan dict when the search has ended.

        States that leave the queue with f within ``BATCH_F_WINDOW`` of the least are expanded together
        (in one pass, or one per motion where obstacles move): one pass of array operations over many is
        far cheaper than many passes over one each, and the cheapest goal of a batch costs at most the
        window more than A*'s. The batch starts at one state, deepest first, which is what finds the
        goal fastest on easy problems, and grows as the search shows it is no easy one.
        """
        if self.result is not None:
            return self.result
        if self._scout is not None:
            return self._step_scout(max_expansions)
        s = self.settings
        deadline = self._clock + s.time_limit
        done = 0
        while done < max_expansions:
            if self._far_count and (not self.open or _key_f(self.open[0]) + BATCH_F_WINDOW >= self._near):
                self._bring_near()
            if self.incumbent is not None and (not self.open or _key_f(self.open[0]) >= self.upper - 1e-9):
                # nothing left that is cheaper than the scout's plan, or (weighted) that the weight's bound
                # would have the search find before it: the queue's least g + w h bounds w x the optimum
                self.result = self._scout_plan(None)
                return self.result
            if not self.open:
                self.result = self._finish("no_path", self.closest[1], self._exhausted_message())
                return self.result
            if self.turning_bound and self._deficit_inputs is not None and self.expansions >= TURNING_BOUND_AFTER:
                self._set_up_heading_deficit()
                self._set_up_arrival(way_rate=False)
                self._arrival_inputs, self._deficit_inputs = self._deficit_inputs, None
            if self._arrival_inputs is not None and self.expansions >= WAY_RATE_AFTER:
                self._set_up_arrival(way_rate=True)
                self._arrival_inputs = None
            if not self._walls_checked and self.expansions >= WALLS_CHECKED_AFTER:
                self._walls_checked = True
                if walled_off(self.problem, self._clearance_grid()):
                    self.result = self._finish("no_path", self.closest[1], self._walled_off_message())
                    return self.result
            batch_size = max(1, min(self.batch_size, self.expansions // BATCH_GROWTH))
            if self.dynamic:
                batch_size = min(batch_size, BATCH // 4)
            ids = self._pop_batch(min(batch_size, max_expansions - done, s.max_expansions - self.expansions))
            ids = ids[self.holders(ids)]  # the others lost their cell to a cheaper state after they were queued
            if self.upper < math.inf:
                ids = ids[self.states.g[ids] + self.states.estimate[ids] < self.upper - 1e-9]
            goal = self._goals(ids)
            if goal.any():  # the cheapest of the batch's goals: within a bucket the deeper go first
                reached = ids[goal]
                self._unexpanded = ids
                self.result = self._finish("found", int(reached[np.argmin(self.states.g[reached])]), None)
                return self.result
            early = self.states.t[ids] <= s.horizon
            if not early.all():
                self.horizon_cut = True
                ids = ids[early]
            if self.tables is None:
                if len(ids):
                    self.expand(ids, self.children)
            else:
                motions = self.states.motion[ids]
                for motion in dict.fromkeys(motions.tolist()):  # in the order they left the queue
                    self.expand(ids[motions == motion], self.tables[motion])
            self.expansions += len(ids)
            done += len(ids)
            if self.expansions >= s.max_expansions:
                self.result = self._out_of_budget(f"{s.max_expansions} expansions (settings.max_expansions)")
                return self.result
            if time.perf_counter() > deadline:
                self.result = self._out_of_budget(f"the time limit of {s.time_limit:g} s (settings.time_limit)")
                return self.result
            if self.cancel is not None and self.cancel():
                self.result = self._finish("cancelled", self.closest[1], "planning was cancelled")
                return self.result
            if self._scout_due():
                self._send_scout()
                return self._step_scout(max_expansions - done)
        if self.progress is not None:
            self.progress(self.status())
        return self.result

    def _pop_batch(self, room):
        """Up to ``room`` states with f within the window of the least, deepest first in each bucket.

        Where the least bucket's deepest state is deeper than any expanded so far, the search dives: the
        bound is exact along the way, each batch's children come back to the same bucket a step deeper,
        and a batch of the bucket's states within half the cheapest step of the deepest is enough;
        siblings a step shallower are what a search that expands one state at a time would never reach.
        Elsewhere (a broad search, whose deepest states are seldom new records) the whole window."""
        open_, pop = self.open, heapq.heappop
        head = open_[0]
        bucket, deepest = _key_bucket(head), float(self.states.g[head & ID_MASK])
        diving = bucket == self._dive_bucket and deepest > self._deepest
        self._dive_bucket = bucket
        if diving:
            last, lowest = bucket, deepest - self.dive_step
        else:  # the head's bucket and the next BUCKETS - 1: f less than the window above the bucket's floor
            last, lowest = bucket + BUCKETS - 1, -math.inf
        g, popped = self.states.g, list[int]()
        while open_ and len(popped) < room and _key_bucket(open_[0]) <= last:
            if g[open_[0] & ID_MASK] < lowest:
                break
            popped.append(pop(open_) & ID_MASK)
        if popped:
            self._deepest = max(self._deepest, float(g[popped].max()))
        return np.array(popped, np.int64)

    def _out_of_budget(self, limit):
        if self.incumbent is not None:
            return self._scout_plan(limit)
        return self._finish("budget", self.closest[1], f"stopped after {limit}; raise it, or raise the weight")

    # --- the scout: a plan to fall back on where the search nears its limits ------------------------

    def _scout_due(self):
        if not self.scouts or self.scouts_sent == len(SCOUTS) or self.others is not None:
            return False
        if self.scouts_sent:  # the next goes out as soon as the one before is back
            return True
        s = self.settings
        elapsed = time.perf_counter() - self._clock
        return elapsed >= SCOUT_AFTER * s.time_limit or self.expansions >= SCOUT_AFTER * s.max_expansions

    def _send_scout(self):
        """The same search at a higher weight, sharing every table made in the set-up, from the start, and
        looking only below the best plan so far."""
        factor, share = SCOUTS[self.scouts_sent]
        self.scouts_sent += 1
        s = self.settings
        scout = copy.copy(self)
        scout.scouts = False
        scout.progress = None
        scout.settings = dataclasses.replace(
            s,
            weight=s.weight * factor,
            time_limit=share * s.time_limit,
            max_expansions=max(1, int(share * s.max_expansions)),
        )
        scout._clock = time.perf_counter()
        scout._set_up_search()
        scout.upper = self.upper  # it prunes by the best plan's cost; the plan stays the search's
        scout._start()
        self._scout = scout

    def _step_scout(self, max_expansions):
        scout = self._scout
        assert scout is not None
        result = scout.step(max(1, max_expansions))
        if result is None:
            if self.progress is not None:
                self.progress(self.status())
            return None
        self._scout = None
        self.scout_expansions += scout.expansions
        self.generated += scout.generated
        if result["status"] == "cancelled":
            self.result = self._finish("cancelled", self.closest[1], "planning was cancelled")
            return self.result
        if result["status"] == "found":  # below the best plan so far: the scout pruned the rest
            self.incumbent, self._incumbent_of = result, scout
            self.upper = float(result["cost"])
        return None

    def _scout_plan(self, limit):
        """The scout's plan as the answer: where the search ran out at ``limit`` (with how much dearer than
        the cheapest it may be), or where the search ruled out every cheaper plan (``limit`` None)."""
        plan = copy.deepcopy(self.incumbent)
        assert plan is not None
        cost = float(plan["cost"])
        bound = self._bound(cost)
        self.states, self.final_state = self._incumbent_of.states, self._incumbent_of.final_state  # the plan's own
        plan["stats"].update(
            expansions=self.expansions + self.scout_expansions,
            generated=self.generated,
            seconds=time.perf_counter() - self._clock,
            heuristic_start=self.h_start,
            bound=bound,
            scout_weight=self._incumbent_of.settings.weight,
        )
        if limit is not None:
            plan["message"] += (
                f"; the search for a cheaper plan stopped at {limit}, with this one at most "
                f"{100.0 * (bound - 1.0):.2f}% dearer than the cheapest (stats.bound): raise the limit to search on"
            )
        return plan

    def status(self) -> dict:
        """Progress of a running search, for a status bar."""
        scouting = self._scout.expansions if self._scout is not None else 0
        return {
            "expansions": self.expansions + self.scout_expansions + scouting,
            "generated": self.generated,
            "open": len(self.open) + self._far_count,
            "seconds": time.perf_counter() - self._clock,
            "closest_m": self.closest[0],
        }

    def run(self) -> dict:
        while (result := self.step(4096)) is None:
            pass
        return result

    def expand(self, states, table):
        """Hook: expand states, all children of all of them in one set of array operations: what the behaviour
        graph allows, less what leaves the bounds, hits an obstacle (static, moving, another character)
        or the corridor's edge, queued where it beats the holder of its lattice cell."""
        if not table.count:
            return
        batch = _Batch(self.states, np.asarray(states), table)
        ok = table.allowed[batch.parent]  # (states, rows): what the behaviour graph allows each
        self._reject_outside_bounds(batch, table, ok)
        self._reject_static_hits(batch, table, ok)
        self.route.reject(ok, batch.px, batch.py, batch.ca, batch.sa, batch.cx, batch.cy, table)
        valid = ok[:, table.var_row]  # (states, variants): each row at each of its playback rates
        self._reject_moving_hits(batch, table, valid)
        if self.others is not None:
            self.others.exclude(self, table, valid, batch.px, batch.py, batch.pt, batch.ca, batch.sa)
        children = self._children(batch, table, valid)
        if children is not None:
            self._queue_best_per_cell(batch, table, children)

    def _samples(self, batch, s, row, table):
        """World positions of the root samples of rows ``row`` from states ``s`` of the batch."""
        c, sn = batch.ca[s, None], batch.sa[s, None]
        return (
            batch.px[s, None] + c * table.x[row] - sn * table.y[row],
            batch.py[s, None] + sn * table.x[row] + c * table.y[row],
        )

    def _reject_outside_bounds(self, batch, table, ok):
        bounds, r = self.problem.bounds, self.radius_plan
        if bounds is None or not self._near_bounds(batch.px, batch.py, table.reach + r):
            return
        s, row = np.nonzero((disk_outside_bounds(batch.cx, batch.cy, table.circle_r + r, bounds) > 0) & ok)
        if len(s):
            out = (disk_outside_bounds(*self._samples(batch, s, row, table), r, bounds) > 0).any(axis=1)
            ok[s[out], row[out]] = False

    def _reject_static_hits(self, batch, table, ok):
        """Broad phase on the exact distance to each rectangle (long walls defeat bounding circles), then
        the row circles of the (state, obstacle) pairs that are near, then the samples of the (state, row,
        obstacle) triples whose circle reaches the obstacle: three array passes."""
        static, r = self.static, self.radius_plan
        if not len(static):
            return
        s, j = self._near_static(batch.px, batch.py, table.reach + r)
        if not len(s):
            return
        pair, row = np.nonzero(static.hits(batch.cx[s], batch.cy[s], j[:, None], table.circle_r + r) & ok[s])
        s, j = s[pair], j[pair]
        hit = static.hits(*self._samples(batch, s, row, table), j[:, None], r)
        if table.any_airborne:
            hit &= ~(table.airborne[row] & table.jump_static[row, j][:, None])
        hit = hit.any(axis=1)
        ok[s[hit], row[hit]] = False

    def _near_static(self, px, py, reach):
        """The (state, static obstacle) index pairs closer than ``reach``, sorted. Testing every pair costs
        states x obstacles; where that is many, a grid of the obstacles (RectCells) picks candidates and
        only those get the same test, so the pairs are the same."""
        static = self.static
        if len(px) * len(static) < STATIC_GRID_PAIRS:
            return np.nonzero(static.hits(px[:, None], py[:, None], slice(None), reach))
        cells = self._static_cells.get(reach)
        if cells is None:
            cells = self._static_cells[reach] = RectCells(static, reach)
        s, j = cells.near(px, py)
        near = static.hits(px[s], py[s], j, reach)
        return s[near], j[near]

    def _reject_moving_hits(self, batch, table, valid):
        """Every sample lies within COARSE/2 sample steps (relative to the obstacle) of its nearest coarse
        one: for each (state, variant, obstacle) whose swept circles meet, only the samples whose coarse
        one comes close are tested. All obstacles at once: one pass per stage, not one per obstacle."""
        if not len(self.moving):
            return
        moving = self.moving
        px, py, pt, ca, sa = batch.px, batch.py, batch.pt, batch.ca, batch.sa
        mx, my, mtau, mair = table.moving
        tracks, speed, size = self.tracks, self.moving_speed, moving.bounding_radius
        # (state, obstacle): the obstacle's swept circle, and where it can be while the longest child plays
        centre, reach = self.moving_circles
        far = table.reach + self.coarse_clearance
        near = np.hypot(centre[:, 0] - px[:, None], centre[:, 1] - py[:, None]) <= far + reach
        ps, pi = np.nonzero(near)
        if not len(ps):
            return
        longest = table.longest_duration
        ox, oy = tracks.centres(pi, pt[ps] + longest / 2)
        keep = np.hypot(ox - px[ps], oy - py[ps]) <= far[pi] + size[pi] + speed[pi] * longest / 2
        keep |= self._across_a_jump(pi, pt[ps], pt[ps] + longest)
        ps, pi = ps[keep], pi[keep]
        pair, vi = np.nonzero(valid[ps])
        if not len(pair):
            return
        si, oi = ps[pair], pi[pair]
        # (state, variant, obstacle): the child's circle against where the obstacle can be while it plays
        duration, row = table.var_duration[vi], table.var_row[vi]
        ox, oy = tracks.centres(oi, pt[si] + duration / 2)
        keep = np.hypot(batch.cx[si, row] - ox, batch.cy[si, row] - oy) <= (
            table.circle_r[row] + self.coarse_clearance[oi] + size[oi] + speed[oi] * duration / 2
        )
        jumping = self._across_a_jump(oi, pt[si], pt[si] + duration)
        keep |= jumping
        si, oi, vi, jumping = si[keep], oi[keep], vi[keep], jumping[keep]
        coarse = table.coarse_columns
        rows = table.var_row[vi]
        rate = table.var_rate[vi]
        c, sn = ca[si, None], sa[si, None]
        kx, ky = mx[rows[:, None], coarse], my[rows[:, None], coarse]
        qx, qy = rect_excess(
            px[si, None] + c * kx - sn * ky,
            py[si, None] + sn * kx + c * ky,
            *self.tracks.poses(oi[:, None], pt[si, None] + mtau[rows[:, None], coarse] / rate[:, None]),
            moving.half[oi, 0, None],
            moving.half[oi, 1, None],
        )
        np.maximum(qx, 0.0, out=qx)
        np.maximum(qy, 0.0, out=qy)
        squared = qx * qx + qy * qy
        # A coarse sample nearer than the radius itself hits whatever the track's bend: no finer look needed.
        hit = squared < self.radius_moving**2
        if table.any_airborne:
            hit &= ~(mair[rows[:, None], coarse] & table.jump_moving[rows, oi][:, None])
        hit = hit.any(axis=1)
        valid[si[hit], vi[hit]] = False
        close = squared < self.coarse_clearance[oi, None] ** 2
        close |= jumping[:, None]  # between samples across a jump the coarse bound does not hold
        close &= valid[si, vi][:, None]
        triple, column = np.nonzero(close[:, table.nearest_coarse])
        if not len(triple):
            return
        s, row, o = si[triple], rows[triple], oi[triple]
        x, y = mx[row, column], my[row, column]
        c, sn = ca[s], sa[s]
        times = pt[s] + mtau[row, column] / rate[triple]
        clearance = np.full(len(triple), self.radius_moving)
        for i in np.unique(o):
            mine = o == i
            clearance[mine] += moving.track_bend(i, self.moving_step, times[mine])
        wx, wy = px[s] + c * x - sn * y, py[s] + sn * x + c * y
        hit = rects_hit(wx, wy, *self.tracks.poses(o, times), moving.half[o, 0], moving.half[o, 1], clearance)
        if self.jumps.any():
            hit |= self._hits_across_jumps(wx, wy, o, times, clearance)
        if table.any_airborne:
            hit &= ~(mair[row, column] & table.jump_moving[row, o])
        valid[s[hit], vi[triple[hit]]] = False

    def _children(self, batch, table, valid):
        """The valid (state, variant) pairs as child states: their poses, costs, waypoints passed and
        cost-to-go bounds, less those the horizon rules out; None when none are left."""
        si, vi = np.nonzero(valid)
        if not len(si):
            return None
        c, sn = batch.ca[si], batch.sa[si]
        child = _Children(
            si=si,
            vi=vi,
            xs=batch.px[si] + c * table.var_end_x[vi] - sn * table.var_end_y[vi],
            ys=batch.py[si] + sn * table.var_end_x[vi] + c * table.var_end_y[vi],
            hs=batch.ph[si] + table.var_end_heading[vi],
            ts=batch.pt[si] + table.var_duration[vi],
            gs=batch.pg[si] + table.var_cost[batch.parent[si], vi],
            motions=table.var_motion[vi],
            passed=self.states.passed[batch.states[si]],
        )
        if self.route.count:
            child.passed = self.route.advance(child.passed, child.xs, child.ys)
        child.distances = self.heuristic.lower_bounds(child.xs, child.ys, child.passed)
        late = self._beyond_horizon(child.ts, child.distances)
        if late.any():
            self.horizon_cut = True
            child = child.where(~late)
            if not len(child.si):
                return None
        child.bounds = self._cost_to_go(
            child.motions, child.distances, child.hs, child.xs, child.ys, child.passed, arrival=False
        )
        if self.others is not None:  # in a crowd, the goal may be taken until others have passed
            child.bounds = np.maximum(child.bounds, self.others.wait_cost(child.ts))
        # Cells go to the least g + (the bound without the arrival's): that bound moves in 5-degree steps of
        # heading, and poses a cell holds as equals would otherwise take it from each other by those steps.
        child.claims = child.bounds
        if self.arrival is not None:
            child.bounds = self._with_arrival_cost(child.bounds, child.motions, child.hs, child.xs, child.ys)
        return child

    def _queue_best_per_cell(self, batch, table, child):
        """The cheapest child per lattice cell (by g + the bound without the arrival part, see
        :meth:`_children`), where it beats the cell's holder, becomes a state, holds the cell and is queued.

        Among equals (rounded to 9 decimals: the same costs summed in another order), the first made keeps
        the cell, but in the fine zone round the goal the one nearer the goal does: there the goal test
        decides between poses centimetres apart, and which of them came first depends on the queue's order.
        """
        st = self.states
        if self.upper < math.inf:  # nothing as dear as the best plan found: before the cells are chosen
            child = child.where(child.gs + child.bounds < self.upper - 1e-9)
            if not len(child.si):
                return
        fs = np.round(child.gs + child.claims, 9)
        gx, gy = self.problem.goal_position
        to_goal = np.hypot(child.xs - gx, child.ys - gy)
        codes = self._codes(child.xs, child.ys, child.hs, child.ts, child.motions, to_goal, child.passed)
        nearer = np.where(to_goal < self.fine_zone, to_goal, np.inf)  # inf: the first made of equals
        order = np.lexsort((np.arange(len(fs)), nearer, fs, codes))
        first = np.ones(len(order), bool)
        first[1:] = codes[order[1:]] != codes[order[:-1]]
        pick = np.sort(order[first])
        slots = self.lattice.slots(codes[pick])
        held_f, holder = self.lattice.best_f[slots], self.lattice.best_id[slots]
        better = fs[pick] < held_f - 1e-12
        tie = ~better & (fs[pick] <= held_f + 1e-12) & np.isfinite(held_f) & np.isfinite(nearer[pick])
        if tie.any():
            rival = holder[tie]
            better[tie] = nearer[pick[tie]] < np.hypot(st.x[rival] - gx, st.y[rival] - gy) - 1e-9
        if self.upper < math.inf:  # a holder as dear as the best plan found holds its cell no more
            held = holder >= 0
            gone = np.zeros(len(slots), bool)
            gone[held] = st.g[holder[held]] + st.estimate[holder[held]] >= self.upper - 1e-9
            better |= gone
        pick, slots = pick[better], slots[better]
        if not len(pick):
            return
        si, vi = child.si[pick], child.vi[pick]
        ids = st.extend(
            x=child.xs[pick],
            y=child.ys[pick],
            h=child.hs[pick],
            t=child.ts[pick],
            g=child.gs[pick],
            motion=child.motions[pick],
            parent=batch.states[si],
            turn=table.var_turn[vi],
            speed=table.var_rate[vi],
            slot=slots,
            estimate=child.bounds[pick],
            passed=child.passed[pick],
        )
        self.lattice.best_f[slots] = fs[pick]
        self.lattice.best_id[slots] = ids
        self.generated += len(ids)
        to_goal = to_goal[pick]
        nearest = int(np.argmin(to_goal))
        if to_goal[nearest] < self.closest[0]:
            self.closest = (float(to_goal[nearest]), int(ids[nearest]))
        g = child.gs[pick]
        self._queue(g + self.settings.weight * child.bounds[pick], g, child.distances[pick], ids)

    def add_child(self, parent, *, x, y, h, t, motion, g, turn, speed, estimate, distance):
        """Make and queue one child of ``parent`` with f = g + ``estimate`` (for a subclass's
        :meth:`expand`; it keeps its own duplicate test); returns its id."""
        child = self.states.add(
            x=x, y=y, h=h, t=t, motion=motion, g=g, parent=parent, turn=turn, speed=speed, estimate=estimate
        )
        self.generated += 1
        to_goal = math.hypot(x - self.problem.goal_position[0], y - self.problem.goal_position[1])
        if to_goal < self.closest[0]:
            self.closest = (to_goal, child)
        self._queue(np.array([g + estimate]), np.array([g]), np.array([distance]), np.array([child]))
        return child

    # --- result ----------------------------------------------------------------------------------

    def segments(self, state):
        st = self.states
        chain = []
        while st.parent[state] >= 0:
            chain.append(int(state))
            state = int(st.parent[state])
        segments = []
        for child in reversed(chain):
            parent = int(st.parent[child])
            motion = self.problem.motions[int(st.motion[child])]
            turn = float(st.turn[child])
            segments.append(
                {
                    "motion": motion.name,
                    "speed": float(st.speed[child]),
                    "start_time": float(st.t[parent]),
                    "position": [float(st.x[parent]), float(st.y[parent])],
                    "heading": trajectory.segment_heading(float(st.h[parent]), motion, turn),
                    "turn": turn,
                }
            )
        return segments

    def _finish(self, status, state, message):
        if self.others is not None and status != "found":  # a partial plan ends where it can stand
            state = self.others.last_standable(self, state)
        seconds = time.perf_counter() - self._clock
        self.final_state = state
        st = self.states
        end_time, end_x, end_y, end_h = (float(v[state]) for v in (st.t, st.x, st.y, st.h))
        segments = self.segments(state)
        passed = None
        if self.problem.waypoints:
            chain = [state]
            while st.parent[chain[-1]] >= 0:
                chain.append(int(st.parent[chain[-1]]))
            passed = self.route.passed_list(st.passed[chain[::-1]])
        stats = {
            "expansions": self.expansions + self.scout_expansions,
            "generated": self.generated,
            "seconds": seconds,
            "heuristic_start": self.h_start if hasattr(self, "h_start") else None,
        }
        if status == "found":
            stats["bound"] = self._bound(float(st.g[state]))
        if status == "found" and message is None:
            count = len(segments)
            message = f"reached the goal in {count} motion{'s' if count != 1 else ''}"
        result = {
            "format": PLAN_FORMAT,
            "status": status,
            "message": message,
            "cost": float(st.g[state]),
            "duration": end_time,
            "segments": segments,
            "end": {"time": end_time, "position": [end_x, end_y], "heading": end_h},
            "stats": stats,
        }
        if passed is not None:
            result["waypoints_passed"] = passed
        return result

    def _least_queued_f(self, most=4096):
        """A lower bound of the least g + h in the heap: the least of its head bucket's states, which are
        the subtree at the root whose keys share the root's bucket (no key orders below its parent's),
        or where more than ``most`` of them are queued (a search that dived leaves its siblings), the
        bucket's floor."""
        open_, st = self.open, self.states
        limit = (_key_bucket(open_[0]) + 1) << 3 * KEY_FIELD  # the keys below it are the head's bucket
        level, ids, size = [0], list[int](), len(open_)
        while level and len(ids) <= most:
            inside = [i for i in level if open_[i] < limit]
            ids += [open_[i] & ID_MASK for i in inside]
            level = [c for i in inside for c in (2 * i + 1, 2 * i + 2) if c < size]
        floor = _key_f(open_[0])
        if level:
            return floor
        states = np.array(ids, np.int64)
        return max(float((st.g[states] + st.estimate[states]).min()), floor)

    def _bound(self, cost):
        """How far from the cheapest plan on this lattice a found plan may be, as a factor: every plan
        the search has not ruled out passes a queued state or one of the batch that ended the search,
        whose g + h bounds its cost from below."""
        st, batch = self.states, self._unexpanded
        lows = [cost, float((st.g[batch] + st.estimate[batch]).min())] if len(batch) else [cost]
        if self.settings.weight == 1.0:  # the heap's least bucket holds the least g + h, or else the far arrays
            lows += [self._least_queued_f()] if self.open else []
            lows += [float(part[0].min()) for part in self._far]
        elif self.open or self._far_count:
            queued = np.fromiter((key & ID_MASK for key in self.open), np.int64, len(self.open))
            queued = np.concatenate([queued, *(part[3] for part in self._far)]).astype(np.int64)
            lows.append(float(np.min(st.g[queued] + st.estimate[queued])))
        lower = min(lows)
        return cost / lower if lower > 0 else 1.0


def _queue_keys(f, g, distance, ids):
    """The queue's keys (see KEY_FIELD) for states with these f, g, distances to the goal and ids."""
    fields = np.empty((len(ids), 4), ">i8")  # big-endian: each row's 32 bytes are its key
    fields[:, 0] = _bucket_index(np.asarray(f, float))
    fields[:, 1] = NEGATE - (np.asarray(g, float) + 0.0).view(np.int64)
    fields[:, 2] = (np.asarray(distance, float) + 0.0).view(np.int64)
    fields[:, 3] = ids
    raw, size, from_bytes = fields.tobytes(), fields.shape[1] * 8, int.from_bytes
    return [from_bytes(raw[i : i + size], "big") for i in range(0, len(raw), size)]


LAST_BUCKET = 1 << 62  # where an f too large for a bucket of its own (inf, NaN) is queued


def _bucket_index(f):
    """The queue's f bucket of each f: buckets are centred on BUCKET's multiples, where costs that are
    sums of round numbers fall, give or take the last bits; the first, at 0, is half as wide."""
    index = np.nan_to_num(np.floor(np.maximum(f, 0.0) / BUCKET + 0.5), nan=LAST_BUCKET, posinf=LAST_BUCKET)
    return np.minimum(index, LAST_BUCKET).astype(np.int64)


def _key_bucket(key):
    """The f bucket a queue key holds."""
    return key >> 3 * KEY_FIELD


def _key_f(key):
    """Where the f bucket a queue key holds begins (its state's f is no less, to the last bit)."""
    return max((_key_bucket(key) - 0.5) * BUCKET, 0.0)


def _near_above(least):
    """Where the far arrays begin when the least queued is ``least`` (the heap's least bucket's floor, or
    a far state's f): beyond the batch window and NEAR_SHARE of it."""
    return least + BATCH_F_WINDOW + NEAR_SHARE * max(abs(least), 1.0)


def invalid_plan(error: ProblemError, seconds: float = 0.0) -> dict:
    """The plan file written for a problem that cannot be planned."""
    return {
        "format": PLAN_FORMAT,
        "status": "invalid_problem",
        "message": str(error),
        "path": getattr(error, "path", ""),
        "cost": 0.0,
        "duration": 0.0,
        "segments": [],
        "end": None,
        "stats": {"expansions": 0, "generated": 0, "seconds": seconds},
    }


def plan(problem: Problem, **kwargs) -> dict:
    """Plan a parsed problem to the end; bad input gives an ``invalid_problem`` plan, never an exception."""
    clock = time.perf_counter()
    try:
        planner = Planner(problem, **kwargs)
    except ProblemError as error:
        return invalid_plan(error, time.perf_counter() - clock)
    return planner.run()
