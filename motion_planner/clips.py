"""Clip preparation from sampled bone positions (no Blender): root motion, contacts, cycles, jumps.

The Blender side samples a take into :class:`ClipSamples`; everything here is arrays in, arrays out,
so it is tested on its own and on real mocap alike.
"""

import math
from dataclasses import dataclass, field

import numpy as np

CYCLIC_KINDS = ("WALK", "JOG", "RUN")
STANDING_KINDS = ("IDLE", "TURN")  # takes that stand, turning on the spot at most
CONTACT_MIN_HOLD_S = 0.05
LIFT_OFF_M = 0.04  # a foot this far above its standing height is off the ground
MIN_TRAVEL_SPEED = 0.15  # m/s: slower than this, a locomotion clip has no root motion


class ClipError(ValueError):
    """A take that cannot become a motion, with a message that says what to change."""


@dataclass
class ClipSamples:
    fps: float  # frames per second of the action's keys
    frames: np.ndarray  # (F,) action frames
    root: np.ndarray  # (F, 4, 4) world matrices of the root bone (the hips)
    joints: np.ndarray  # (F, B, 3) world positions of every bone head, for pose comparison
    feet: dict  # foot name -> (F, 3) world positions of the foot's lowest bone (toe)
    forward_local: np.ndarray  # (3,) the character's forward direction in the root bone's local frame

    @property
    def times(self):
        return (self.frames - self.frames[0]) / self.fps


@dataclass
class PreparedClip:
    start: int  # index into the samples where the motion starts ...
    end: int  # ... and ends (inclusive)
    x: np.ndarray  # (F,) root position and heading over the whole take (world, degrees, unwrapped)
    y: np.ndarray
    heading: np.ndarray
    height_slope: float  # m/s of root height drift removed from the in-place copy
    contacts: dict  # foot name -> (F,) bool
    airborne: tuple[float, float] | None = None  # (t0, t1) clip seconds, or None
    clearance: float = 0.0
    flight: tuple[float, float] | None = (
        None  # (t0, t1) clip seconds while both feet are off the ground (lift-off to touch-down)
    )
    notes: list = field(default_factory=list)

    def root_samples(self, fps):
        """The problem format's ``root``: times, forward, left, turn relative to the start pose."""
        s = slice(self.start, self.end + 1)
        h0 = math.radians(self.heading[self.start])
        dx, dy = self.x[s] - self.x[self.start], self.y[s] - self.y[self.start]
        c, sn = math.cos(h0), math.sin(h0)
        times = np.arange(self.end - self.start + 1) / fps
        return {
            "times": times.tolist(),
            "forward": (c * dx + sn * dy).tolist(),
            "left": (-sn * dx + c * dy).tolist(),
            "turn": (self.heading[s] - self.heading[self.start]).tolist(),
        }


def _runs(mask):
    """(start, stop) index pairs of the True runs of a boolean array (stop exclusive)."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.diff(padded)
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]))


def _moving_average(values, window):
    if window <= 1:
        return values.copy()
    kernel = np.ones(window) / window
    half = window // 2
    padded = np.concatenate((np.full(half, values[0]), values, np.full(window - half - 1, values[-1])))
    return np.convolve(padded, kernel, mode="valid")


def _cycle_average(yaw, first, last):
    """Heading of a gait cycle: the pelvis yaw averaged over exactly one period around each frame.

    The cycle [first, last] is extended periodically (each period turned by the cycle's own net turn),
    so a periodic sway averages out exactly and frames outside the cycle do not leak in.
    """
    n = last - first
    cycle = yaw[first : last + 1]
    turn = cycle[-1] - cycle[0]
    index = np.arange(-n, len(yaw) + n) - first
    periods = np.floor_divide(index, n)
    extended = cycle[np.mod(index, n)] + periods * turn
    weights = np.ones(n + 1)
    weights[0] = weights[-1] = 0.5
    averaged = np.convolve(extended, weights / n, mode="same")
    return averaged[n : n + len(yaw)]


def facing_yaw(samples):
    """Unwrapped yaw (degrees) the pelvis faces, per frame."""
    direction = samples.root[:, :3, :3] @ samples.forward_local
    return np.degrees(np.unwrap(np.arctan2(direction[:, 1], direction[:, 0])))


def root_track(samples, kind, first=0, last=None):
    """Root position (the hips over the ground) and a smoothed heading for every frame of the take.

    The heading is the pelvis facing with the gait's sway averaged out, smoothed only over the motion's
    own frames [first, last] (frames outside it follow on continuously); for locomotion it is lined up
    with the direction of travel where the motion walks straight forward.
    """
    last = len(samples.frames) - 1 if last is None else last
    x, y = samples.root[:, 0, 3].copy(), samples.root[:, 1, 3].copy()
    yaw = facing_yaw(samples)
    locomotion = kind in CYCLIC_KINDS or kind == "TURN"
    if kind in CYCLIC_KINDS and last > first:
        heading = _cycle_average(yaw, first, last)
    else:
        window = max(1, int(round(samples.fps * (1.0 if locomotion else 0.5))))
        heading = _moving_average(yaw, window)
        inside = _moving_average(yaw[first : last + 1], min(window, last - first + 1))
        heading[:first] += inside[0] - heading[first]
        heading[last + 1 :] += inside[-1] - heading[last]
        heading[first : last + 1] = inside
    if locomotion:
        s = slice(first, last + 1)
        vx, vy = np.gradient(x[s]) * samples.fps, np.gradient(y[s]) * samples.fps
        turning = np.abs(np.gradient(heading[s]) * samples.fps)
        steady = (np.hypot(vx, vy) > 0.3) & (turning < 20.0)
        if steady.sum() > samples.fps * 0.3:
            travel = np.degrees(np.arctan2(vy[steady], vx[steady]))
            diff = np.radians(travel - heading[s][steady])
            offset = math.degrees(math.atan2(np.mean(np.sin(diff)), np.mean(np.cos(diff))))
            if abs(offset) < 45.0:  # a larger gap means walking sideways or backwards on purpose
                heading = heading + offset
    return x, y, heading


def detect_contacts(samples, x, y):
    """Per foot, the frames where it is planted: slow and near its standing height."""
    body = np.hypot(np.gradient(x), np.gradient(y)) * samples.fps
    contacts = {}
    hold = max(1, int(round(CONTACT_MIN_HOLD_S * samples.fps)))
    for name, position in samples.feet.items():
        speed = np.hypot(np.gradient(position[:, 0]), np.gradient(position[:, 1])) * samples.fps
        height = position[:, 2] - np.percentile(position[:, 2], 5)
        planted = (speed < 0.25 + 0.1 * body) & (height < 0.08)
        for a, b in _runs(~planted):  # close short gaps
            if 0 < a and b < len(planted) and b - a < hold:
                planted[a:b] = True
        for a, b in _runs(planted):  # drop short touches
            if b - a < hold:
                planted[a:b] = False
        contacts[name] = planted
    return contacts


def _inplace_joints(samples, x, y, heading):
    """Joint positions in the root frame (above the origin, facing +X), for comparing poses."""
    h = np.radians(heading)
    c, s = np.cos(h), np.sin(h)
    dx = samples.joints[:, :, 0] - x[:, None]
    dy = samples.joints[:, :, 1] - y[:, None]
    return np.stack(
        [c[:, None] * dx + s[:, None] * dy, -s[:, None] * dx + c[:, None] * dy, samples.joints[:, :, 2]], axis=-1
    )


def find_cycle(samples, x, y, heading, contacts, first, last):
    """The cleanest gait cycle in [first, last]: from a foot's contact onset to a matching pose near
    that foot's next onset. Returns (start, end) sample indices."""
    poses = _inplace_joints(samples, x, y, heading)
    velocity = np.gradient(poses, axis=0) * samples.fps
    search = max(1, int(round(0.05 * samples.fps)))
    best = None
    for name in sorted(contacts):
        onsets = [a for a, _ in _runs(contacts[name]) if first <= a <= last and a > 0]
        for a, b in zip(onsets, onsets[1:]):
            duration = (b - a) / samples.fps
            if not 0.4 <= duration <= 2.5:
                continue
            window = [e for e in range(b - search, b + search + 1) if first <= e <= last and e > a]
            scores = [
                np.sqrt(np.mean(np.sum((poses[e] - poses[a]) ** 2, axis=-1)))
                + 0.05 * np.sqrt(np.mean(np.sum((velocity[e] - velocity[a]) ** 2, axis=-1)))
                for e in window
            ]
            if not scores:
                continue
            k = int(np.argmin(scores))
            candidate = (scores[k], a, window[k])
            if best is None or candidate[0] < best[0] - 1e-9:
                best = candidate
    if best is None:
        raise ClipError(
            "no gait cycle found: the take needs two contacts of the same foot 0.4-2.5 s apart; "
            "give the cycle's frame range, or register it with another kind"
        )
    return best[1], best[2]


def detect_flight(samples, start, end, clearance=None):
    """For a jump in [start, end]: (airborne (t0, t1), clearance, flight (t0, t1)) in clip seconds.

    Flight runs from lift-off to touch-down (both feet more than 4 cm above their standing height).
    The default clearance is half the highest the lower foot gets during the flight; ``airborne`` is
    the part of the flight during which both feet are above the clearance.
    """
    heights = []
    for position in samples.feet.values():
        z = position[start : end + 1, 2]
        heights.append(z - np.percentile(position[:, 2], 5))
    if len(heights) < 2:
        return None, 0.0, None
    lower = np.min(heights, axis=0)
    runs = [(a, b) for a, b in _runs(lower > LIFT_OFF_M)]
    if not runs:
        return None, 0.0, None
    a, b = max(runs, key=lambda r: lower[r[0] : r[1]].max())
    peak = float(lower[a:b].max())
    if clearance is None or clearance <= 0:
        clearance = peak / 2.0
    flight = (a / samples.fps, (b - 1) / samples.fps)
    above = [(c, d) for c, d in _runs(lower > clearance) if c >= a and d <= b]
    if not above:
        return None, clearance, flight
    c, d = max(above, key=lambda r: r[1] - r[0])
    return (c / samples.fps, (d - 1) / samples.fps), clearance, flight


def prepare(samples, kind, start=None, end=None, clearance=None):
    """Everything clip preparation finds in a take; ``start``/``end`` are sample indices (None = auto)."""
    count = len(samples.frames)
    if count < 2:
        raise ClipError("the take has fewer than two frames")
    x, y, heading = root_track(samples, kind)
    contacts = detect_contacts(samples, x, y)
    first, last = (0 if start is None else start), (count - 1 if end is None else end)
    notes = []
    if kind in CYCLIC_KINDS:
        speed = math.hypot(x[last] - x[first], y[last] - y[first]) / max((last - first) / samples.fps, 1e-9)
        if speed < MIN_TRAVEL_SPEED:
            raise ClipError(
                f"the take hardly travels ({speed:.2f} m/s), so it has no root motion to plan with "
                f"as {kind}; register it as IDLE or TURN, or pick another action or frame range"
            )
        if start is None or end is None:
            first, last = find_cycle(samples, x, y, heading, contacts, first, last)
            notes.append(f"cycle found at frames {samples.frames[first]:g}-{samples.frames[last]:g}")
    if last - first < 1:
        raise ClipError("the motion's frame range must hold at least two frames")
    x, y, heading = root_track(samples, kind, first, last)
    slope = 0.0
    if kind in CYCLIC_KINDS:
        slope = float((samples.root[last, 2, 3] - samples.root[first, 2, 3]) / ((last - first) / samples.fps))
    clip = PreparedClip(first, last, x, y, heading, slope, contacts, notes=notes)
    if kind == "JUMP":
        clip.airborne, clip.clearance, clip.flight = detect_flight(samples, first, last, clearance)
        if clip.airborne is None:
            notes.append("no flight found: both feet never leave the ground together")
    return clip


def inplace_root_matrices(samples, clip, object_matrices):
    """Root bone matrices for the in-place copy, in the armature's space, for every frame.

    ``object_matrices``: (F, 4, 4) where the bake will put the character object at each frame (from the
    root track); the result keeps the root bone's world pose when played under them, less the height
    drift.
    """
    world = samples.root.copy()
    t = (np.arange(len(samples.frames)) - clip.start) / samples.fps
    world[:, 2, 3] -= clip.height_slope * t
    return np.linalg.inv(object_matrices) @ world
