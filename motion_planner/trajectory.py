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


def path_length(motion):
    """Length of the root path (the same for every turn and playback rate)."""
    return float(np.sum(np.hypot(np.diff(motion.root.forward), np.diff(motion.root.left))))


def peak_speed(motion):
    """Fastest root speed of the clip at rate 1 (m/s of clip time)."""
    root = motion.root
    return float(np.max(np.hypot(np.diff(root.forward), np.diff(root.left)) / np.diff(root.times)))


def sample_times(motion, max_step_m, max_step_s=math.inf):
    """Clip times from 0 to duration, evenly spaced, no further apart than either bound allows."""
    speed = peak_speed(motion)
    step = min(max_step_s, max_step_m / speed if speed > 0 else math.inf, motion.duration)
    count = max(1, int(math.ceil(motion.duration / step - 1e-9)))
    return np.linspace(0.0, motion.duration, count + 1)
