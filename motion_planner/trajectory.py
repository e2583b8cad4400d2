"""Root paths of motions as the planner, the checker and the bake all see them.

One implementation of the contract's root-path rules (formats.md, "motions"), so that what is
planned, what is checked and what is baked are the same curve.
"""

import math

import numpy as np


def rotate(x, y, degrees):
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return c * x - s * y, s * x + c * y


def segment_heading(previous_heading, motion, turn):
    """The segment's recorded ``heading``: start turns pivot first, spread turns do not."""
    return previous_heading + turn if motion.turn_mode == "start" else previous_heading


def local_path(motion, turn, clip_times):
    """Root pose at ``clip_times`` relative to the segment's start pose and recorded heading.

    Returns (forward, left, heading change) arrays. Clip times are clamped to [0, duration].
    """
    root = motion.root
    tau = np.clip(np.asarray(clip_times, dtype=float), 0.0, motion.duration)
    heading = np.interp(tau, root.times, root.turn)
    if motion.turn_mode == "start" or turn == 0.0:
        return np.interp(tau, root.times, root.forward), np.interp(tau, root.times, root.left), heading
    mid = turn * (root.times[:-1] + root.times[1:]) / (2.0 * motion.duration)
    dx, dy = rotate(np.diff(root.forward), np.diff(root.left), mid)
    vx = np.concatenate(([0.0], np.cumsum(dx)))
    vy = np.concatenate(([0.0], np.cumsum(dy)))
    return np.interp(tau, root.times, vx), np.interp(tau, root.times, vy), heading + turn * tau / motion.duration


def world_path(motion, turn, position, heading, clip_times):
    """World root (x, y, heading) of a segment that starts at ``position`` with recorded ``heading``."""
    f, l, dh = local_path(motion, turn, clip_times)
    x, y = rotate(f, l, heading)
    return x + position[0], y + position[1], dh + heading


def path_length(motion, start=None, end=None):
    """Length of the root path, or of its part between clip times ``start`` and ``end`` (the same for
    every turn and playback rate)."""
    root = motion.root
    start, end = max(0.0, start or 0.0), min(motion.duration, motion.duration if end is None else end)
    tau = np.union1d(root.times[(root.times > start) & (root.times < end)], [start, end])
    f, l = np.interp(tau, root.times, root.forward), np.interp(tau, root.times, root.left)
    return float(np.sum(np.hypot(np.diff(f), np.diff(l))))


def peak_speed(motion):
    """Fastest root speed of the clip at rate 1 (m/s of clip time)."""
    root = motion.root
    return float(np.max(np.hypot(np.diff(root.forward), np.diff(root.left)) / np.diff(root.times)))


def sample_times(motion, max_step_m, max_step_s=math.inf, bend_tolerance=None):
    """Clip times from 0 to duration, no further apart than either bound allows.

    The airborne window's ends are always samples: there the obstacles a jump clears count again, and a
    checker tests those instants. With ``bend_tolerance`` (m), the clip's own root samples are added
    wherever the root path bends farther than that from the straight line between two neighbouring
    samples, so clear samples and a margin for chords alone prove the path between them clear.
    """
    speed = peak_speed(motion)
    step = min(max_step_s, max_step_m / speed if speed > 0 else math.inf, motion.duration)
    count = max(1, int(math.ceil(motion.duration / step - 1e-9)))
    tau = np.linspace(0.0, motion.duration, count + 1)
    if motion.airborne is not None:
        tau = np.union1d(tau, np.clip(motion.airborne, 0.0, motion.duration))
    if bend_tolerance is not None:
        tau = _with_bends(motion, tau, bend_tolerance)
    return tau


def _with_bends(motion, tau, tolerance):
    """``tau`` plus the clip's root sample times that lie farther than ``tolerance`` off the chord of
    the two samples around them, for any of the motion's turns (spread turns bend the path further)."""
    inner = motion.root.times[(motion.root.times > 0.0) & (motion.root.times < motion.duration)]
    for _ in range(len(inner) + 1):
        inner = inner[~np.isin(inner, tau)]
        if not len(inner):
            break
        after = np.searchsorted(tau, inner)
        worst = np.zeros(len(inner))
        for turn in motion.turns if motion.turn_mode == "spread" else [0.0]:  # a start turn only rotates the path
            f, l, _ = local_path(motion, turn, tau)
            fi, li, _ = local_path(motion, turn, inner)
            ax, ay, bx, by = f[after - 1], l[after - 1], f[after], l[after]
            dx, dy = bx - ax, by - ay
            span = dx * dx + dy * dy
            u = np.clip(((fi - ax) * dx + (li - ay) * dy) / np.where(span > 0, span, 1.0), 0.0, 1.0)
            worst = np.maximum(worst, np.hypot(fi - ax - u * dx, li - ay - u * dy))
        bent = inner[worst > tolerance]
        if not len(bent):
            break
        tau = np.union1d(tau, bent)
    return tau
