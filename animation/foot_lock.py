# SPDX-License-Identifier: GPL-3.0-or-later
"""Foot locking for the bake: where the playing clip has a foot planted, the baked foot stays put.

Turning along an arc and blending between clips move planted feet; where a foot should be planted
this moves the ankle so the toe stays where it is mid-contact, at the height the clip has it, with
analytic two-bone IK on the leg (thigh and shin), keeping the knee's bend plane and the foot's
orientation. The leg is never pulled straight: the last part of its reach is approached softly.
"""

import math

import numpy as np

RAMP_FRAMES = 3  # frames before touch-down and after lift-off over which a foot eases in and out ...
RAMP_SECONDS = 0.125  # ... at 24 fps: the same time at any frame rate (ramp_frames)
SOFT_REACH = 0.02  # the last 2% of a leg's length is approached softly (soft IK)
SOFT_TAIL = 10.0  # in SOFT_REACH lengths past the soft start: where the exponential hands over to a 1/x tail


def leg_chain(armature, contact):
    """(thigh, shin, foot, contact) bone names for a contact bone, or None if fewer than three bones lie
    above it. The contact is a toe below the foot, or the foot itself on a rig without toe bones (then
    it is named twice): whichever makes thigh and shin the two long bones of the leg (a rig's hip or
    buttock bone above the thigh, or its toe below the foot, is short)."""
    bone = armature.data.bones.get(contact)
    chain = [bone]
    while bone is not None and len(chain) < 4:
        bone = bone.parent
        chain.append(bone)
    if any(b is None for b in chain):
        return None
    toe, foot, shin, thigh = chain
    if min(foot.length, shin.length) > min(shin.length, thigh.length):  # the contact is the foot
        return shin.name, foot.name, toe.name, toe.name
    return thigh.name, shin.name, foot.name, toe.name


def _norm(v):
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _rotate_onto(matrix, new_head, new_tail):
    """``matrix`` turned by the smallest rotation taking its Y axis onto new_tail - new_head, moved there
    (all arrays of frames: (F, 4, 4), (F, 3), (F, 3))."""
    old_y = matrix[:, :3, 1] / _norm(matrix[:, :3, 1])[:, None]
    new_y = (new_tail - new_head) / _norm(new_tail - new_head)[:, None]
    axis = np.cross(old_y, new_y)
    s, c = _norm(axis), _dot(old_y, new_y)
    k = axis / np.where(s < 1e-9, 1.0, s)[:, None]
    kx = np.zeros((len(k), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx[:, 1, 0], kx[:, 2, 0], kx[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    rotation = np.eye(3) + s[:, None, None] * kx + (1 - c)[:, None, None] * (kx @ kx)
    rotation[s < 1e-9] = np.eye(3)
    out = matrix.copy()
    out[:, :3, :3] = rotation @ matrix[:, :3, :3]
    out[:, :3, 3] = new_head
    return out


def soft_reach(dist, length):
    """How far the ankle goes for a target ``dist`` from the hip: the target itself up to 98% of the
    leg's length, then ever slower towards the full length, which it never reaches (numbers or arrays).

    Past SOFT_TAIL the exponential's gap to full length would round away (at about 1.7 leg lengths
    ``1 - exp(-x)`` is 1 and the leg straight), so the gap then shrinks as 1/x from where the exponential
    left it, matching its value and slope; the last float below the length bounds what remains."""
    dist, length = np.asarray(dist, float), np.asarray(length, float)
    soft_start = length * (1.0 - SOFT_REACH)
    x = np.maximum(dist - soft_start, 0.0) / (length * SOFT_REACH)
    gap = np.where(x <= SOFT_TAIL, np.exp(-np.minimum(x, SOFT_TAIL)), math.exp(-SOFT_TAIL) / (1.0 + x - SOFT_TAIL))
    soft = np.minimum(soft_start + length * SOFT_REACH * (1.0 - gap), np.nextafter(length, 0.0))
    out = np.where(dist <= soft_start, dist, soft)
    return float(out) if out.ndim == 0 else out


def solve_legs(thigh, shin, foot, ankle_target, clip_reach=None):
    """New (thigh, shin, foot) armature-space matrices putting the ankle at ``ankle_target`` (or as near
    as soft IK lets it), for arrays of frames: (F, 4, 4) each and (F, 3). ``clip_reach`` (F,): how far
    the clip alone has the ankle from the hip (by default, as far as these matrices have it)."""
    hip, knee, ankle = thigh[:, :3, 3], shin[:, :3, 3], foot[:, :3, 3]
    upper, lower = _norm(knee - hip), _norm(ankle - knee)
    d = ankle_target - hip
    target = _norm(d)
    # Never straight; but where the clip has the leg straighter than soft IK would, no more bent than the
    # clip (a straight leg has no knee direction to bend along: the knee would swing out sideways).
    own = _norm(ankle - hip) if clip_reach is None else clip_reach
    reach = np.where(own > soft_reach(own, upper + lower), np.minimum(target, own), soft_reach(target, upper + lower))
    dist = np.maximum(reach, np.abs(upper - lower) + 1e-6)
    along = d / np.maximum(target, 1e-9)[:, None]
    line = (ankle - hip) / np.maximum(_norm(ankle - hip), 1e-9)[:, None]
    pole = (knee - hip) - _dot(knee - hip, line)[:, None] * line  # keep the way the knee points
    pole = pole - _dot(pole, along)[:, None] * along
    flat = _norm(pole) < 1e-9
    pole[flat] = np.cross(along[flat], [1.0, 0.0, 0.0])
    pole /= _norm(pole)[:, None]
    a = (upper**2 - lower**2 + dist**2) / (2 * dist)
    new_knee = hip + along * a[:, None] + pole * np.sqrt(np.maximum(upper**2 - a**2, 0.0))[:, None]
    new_ankle = hip + along * dist[:, None]
    new_thigh = _rotate_onto(thigh, hip, new_knee)
    new_shin = _rotate_onto(shin, new_knee, new_ankle)
    new_foot = foot.copy()
    new_foot[:, :3, 3] = new_ankle
    return new_thigh, new_shin, new_foot


def solve_leg(thigh, shin, foot, ankle_target):
    """:func:`solve_legs` for one frame: (4, 4) matrices and a 3-vector."""
    solved = solve_legs(thigh[None], shin[None], foot[None], np.asarray(ankle_target, float)[None])
    return tuple(m[0] for m in solved)


def _runs(mask):
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return list(zip(edges[0::2], edges[1::2]))


def ramp_frames(fps):
    """How many frames the ease into and out of a hold takes at ``fps``."""
    return max(1, round(RAMP_SECONDS * fps))


def hold_offsets(world, toe, toe_clip, mask, grounded, ramp=RAMP_FRAMES):
    """(F, 3) world-space moves of the toe that hold it still through each run of ``mask`` (where it is
    mid-contact, at the clip's height) and keep it at the clip's height wherever the clip has it planted
    (``grounded``) but it is not held. world: (F, 4, 4) the object's matrices; toe, toe_clip: (F, 4, 4)
    the toe bone's armature-space matrices as displayed and in the playing clip alone."""
    count = len(mask)
    ones = np.ones((count, 1))
    shown = np.einsum("fij,fj->fi", world, np.c_[toe[:, :3, 3], ones])[:, :3]
    clip = np.einsum("fij,fj->fi", world, np.c_[toe_clip[:, :3, 3], ones])[:, :3]
    delta = np.zeros((count, 3))
    for start, end in _runs(mask):
        # held where the foot is mid-contact, under the body: at lift-off a leg may already be at full stretch
        delta[start:end, :2] = shown[(start + end - 1) // 2, :2] - shown[start:end, :2]
        delta[start:end, 2] = clip[start:end, 2] - shown[start:end, 2]
        for r in range(1, ramp + 1):
            ease = 1.0 - r / (ramp + 1)
            if start - r >= 0 and not mask[start - r]:
                delta[start - r] += delta[start] * ease
            if end - 1 + r < count and not mask[end - 1 + r]:
                delta[end - 1 + r] += delta[end - 1] * ease
    # on the clip's ground wherever it has the foot planted, also while it must move across a transition
    # (eased in there: the foot may come from anywhere)
    for start, end in _runs(grounded & ~mask):
        ease = np.minimum(1.0, np.arange(1, end - start + 1) / (ramp + 1))
        if start == 0 or mask[start - 1]:
            ease[:] = 1.0
        delta[start:end, 2] = delta[start:end, 2] * (1 - ease) + (clip[start:end, 2] - shown[start:end, 2]) * ease
    return delta


def hold(world, toe, toe_clip, leg, mask, grounded, ramp=RAMP_FRAMES, clip_leg=None, offsets=None):
    """Hold the toe as :func:`hold_offsets` says (or ``offsets``, where they are known), moving the ankle
    with two-bone IK on the leg.

    leg: {'thigh', 'shin', 'foot': (F, 4, 4)} armature-space matrices as displayed; clip_leg: the same in
    the playing clip alone (by default ``leg``): the IK bends a leg the clip has straight no more than
    the clip does. Returns the new leg matrices.
    """
    delta = hold_offsets(world, toe, toe_clip, mask, grounded, ramp) if offsets is None else offsets
    new = {name: matrices.copy() for name, matrices in leg.items()}
    f = np.nonzero(np.abs(delta).sum(axis=1) > 1e-7)[0]
    if not len(f):
        return new
    hip, ankle = leg["thigh"][f, :3, 3], leg["foot"][f, :3, 3]
    move = np.einsum("fij,fj->fi", np.linalg.inv(world[f])[:, :3, :3], delta[f])
    # where the clip's own leg is nearly straight the lock gives way rather than pull it straighter
    move *= _within(ankle - hip, move, leg_reach(leg, f))[:, None]
    clip = leg if clip_leg is None else clip_leg
    new["thigh"][f], new["shin"][f], new["foot"][f] = solve_legs(
        leg["thigh"][f],
        leg["shin"][f],
        leg["foot"][f],
        ankle + move,
        _norm(clip["foot"][f, :3, 3] - clip["thigh"][f, :3, 3]),
    )
    return new


def leg_length(leg, frames=slice(None)):
    """(F,) hip to knee plus knee to ankle."""
    hip, knee, ankle = leg["thigh"][frames, :3, 3], leg["shin"][frames, :3, 3], leg["foot"][frames, :3, 3]
    return _norm(knee - hip) + _norm(ankle - knee)


def leg_reach(leg, frames=slice(None)):
    """(F,) how far from the hip the lock may put the ankle: as far as the leg has it, or the soft start."""
    ankle_from_hip = leg["foot"][frames, :3, 3] - leg["thigh"][frames, :3, 3]
    return np.maximum(_norm(ankle_from_hip), leg_length(leg, frames) * (1.0 - SOFT_REACH))


def hip_drop(hip, targets, reach, down):
    """(F,) how far the hips must come down (along the unit ``down``, (3,) or (F, 3), armature space) for the ankle
    ``targets`` (F, 3) to lie within ``reach`` (F,) of the ``hip`` (F, 3): 0 where they do, and where
    no drop brings them within reach (too far to the side: the lock gives way there)."""
    v = targets - hip
    along = _dot(v, down)
    room = along**2 - _dot(v, v) + reach**2
    return np.where(room >= 0.0, np.maximum(along - np.sqrt(np.maximum(room, 0.0)), 0.0), 0.0)


def _within(start, move, reach):
    """The largest share (0-1) of each ``move`` that keeps ``start + share * move`` within ``reach`` of the
    origin (``start`` itself is within it); arrays of frames: (F, 3), (F, 3), (F,)."""
    a, b, c = _dot(move, move), 2.0 * _dot(start, move), _dot(start, start) - reach**2
    root = (-b + np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))) / (2 * np.where(a > 0, a, 1.0))
    return np.where(_norm(start + move) <= reach, 1.0, np.clip(root, 0.0, 1.0))
