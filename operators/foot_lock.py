# SPDX-License-Identifier: GPL-3.0-or-later
"""Foot locking for the bake: where the playing clip has a foot planted, the baked foot stays put.

Turning along an arc and crossfading between clips move planted feet; this pass measures the
evaluated bake, and where a foot should be planted it moves the ankle to where the foot lifts off
with analytic two-bone IK on the leg (thigh and shin), keeping the knee's bend plane and the foot's
orientation. The corrected leg rotations go on their own NLA track above the bake.
"""

import math

import bpy
import numpy as np

from . import clip_data

RAMP_FRAMES = 3  # frames of late swing over which a foot eases into where it will be held


def leg_chain(armature, toe):
    """(thigh, shin, foot, toe) bone names for a contact bone, or None if it has no such chain."""
    bone = armature.data.bones.get(toe)
    chain = [bone]
    while bone is not None and len(chain) < 4:
        bone = bone.parent
        chain.append(bone)
    if any(b is None for b in chain):
        return None
    return tuple(b.name for b in reversed(chain))


def _rotate_onto(matrix, new_head, new_tail):
    """``matrix`` turned by the smallest rotation taking its Y axis onto new_tail - new_head, moved there."""
    old_y = matrix[:3, 1] / np.linalg.norm(matrix[:3, 1])
    new_y = (new_tail - new_head) / np.linalg.norm(new_tail - new_head)
    axis = np.cross(old_y, new_y)
    s, c = np.linalg.norm(axis), float(np.dot(old_y, new_y))
    if s < 1e-9:
        rotation = np.eye(3)
    else:
        k = axis / s
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        rotation = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
    out = matrix.copy()
    out[:3, :3] = rotation @ matrix[:3, :3]
    out[:3, 3] = new_head
    return out


def solve_leg(thigh, shin, foot, ankle_target):
    """New (thigh, shin, foot) armature-space matrices putting the ankle at ``ankle_target``."""
    hip, knee, ankle = thigh[:3, 3], shin[:3, 3], foot[:3, 3]
    upper, lower = np.linalg.norm(knee - hip), np.linalg.norm(ankle - knee)
    d = ankle_target - hip
    dist = np.linalg.norm(d)
    dist = min(max(dist, abs(upper - lower) + 1e-6), upper + lower - 1e-6)
    along = d / max(np.linalg.norm(d), 1e-9)
    line = (ankle - hip) / max(np.linalg.norm(ankle - hip), 1e-9)
    pole = (knee - hip) - np.dot(knee - hip, line) * line  # keep the way the knee points
    pole = pole - np.dot(pole, along) * along
    if np.linalg.norm(pole) < 1e-9:
        pole = np.cross(along, [1.0, 0.0, 0.0])
    pole /= np.linalg.norm(pole)
    a = (upper ** 2 - lower ** 2 + dist ** 2) / (2 * dist)
    new_knee = hip + along * a + pole * math.sqrt(max(upper ** 2 - a ** 2, 0.0))
    new_ankle = hip + along * dist
    new_thigh = _rotate_onto(thigh, hip, new_knee)
    new_shin = _rotate_onto(shin, new_knee, new_ankle)
    new_foot = foot.copy()
    new_foot[:3, 3] = new_ankle
    return new_thigh, new_shin, new_foot


def lock_feet(context, armature, frames, planted, action_name, track_name):
    """Add a track that keeps planted feet where they landed.

    ``planted``: {toe bone: (F,) bool} for the baked ``frames``. Returns (action, corrected frame count)
    or (None, 0) when the rig has no leg chains.
    """
    scene = context.scene
    chains = {toe: leg_chain(armature, toe) for toe in planted}
    chains = {toe: chain for toe, chain in chains.items() if chain is not None}
    if not chains:
        return None, 0
    bones = sorted({name for chain in chains.values() for name in chain[:3]} |
                   {armature.data.bones[chain[0]].parent.name for chain in chains.values()
                    if armature.data.bones[chain[0]].parent is not None})
    pose = {name: np.empty((len(frames), 4, 4)) for name in bones + [c[3] for c in chains.values()]}
    world = np.empty((len(frames), 4, 4))
    current = scene.frame_current
    try:
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            world[k] = np.array(armature.matrix_world)
            for name in pose:
                pose[name][k] = np.array(armature.pose.bones[name].matrix)
    finally:
        scene.frame_set(current)

    new_pose = {name: pose[name].copy() for name in bones}
    corrected = 0
    for toe, (thigh, shin, foot, _) in chains.items():
        toe_world = np.einsum("fij,fj->fi", world, np.c_[pose[toe][:, :3, 3], np.ones(len(frames))])[:, :3]
        offset = np.zeros((len(frames), 3))
        mask = planted[toe]
        k = 0
        while k < len(frames):
            if not mask[k]:
                k += 1
                continue
            start = k
            while k < len(frames) and mask[k]:
                k += 1
            # Hold the foot where the clip lifts it off: the next swing then starts where the animation
            # has it, and the late swing before landing eases into the spot instead.
            anchor = toe_world[k - 1, :2]
            offset[start:k, :2] = anchor - toe_world[start:k, :2]
            for r in range(1, RAMP_FRAMES + 1):
                if start - r >= 0 and not mask[start - r]:
                    offset[start - r, :2] = offset[start, :2] * (1 - r / (RAMP_FRAMES + 1))
        for f in np.nonzero(np.abs(offset).sum(axis=1) > 1e-6)[0]:
            to_armature = np.linalg.inv(world[f])[:3, :3]
            target = pose[foot][f][:3, 3] + to_armature @ offset[f]
            t, s, ft = solve_leg(pose[thigh][f], pose[shin][f], pose[foot][f], target)
            new_pose[thigh][f], new_pose[shin][f], new_pose[foot][f] = t, s, ft
            corrected += 1

    action = bpy.data.actions.new(action_name)
    slot = action.slots.new('OBJECT', armature.name)
    bag = clip_data.ensure_channelbag(action, slot)
    for name in (n for n in bones if any(n in chain[:3] for chain in chains.values())):
        bone = armature.data.bones[name]
        rest = np.array(bone.matrix_local)
        if bone.parent is None:
            carried = np.repeat(rest[None], len(frames), axis=0)
        else:
            parent = bone.parent.name
            parent_pose = new_pose[parent] if parent in new_pose else pose[parent]
            carried = parent_pose @ (np.linalg.inv(np.array(bone.parent.matrix_local)) @ rest)
        bases = np.linalg.inv(carried) @ new_pose[name]
        clip_data.write_bone_keys(bag, armature.pose.bones[name], frames, bases, location=not bone.use_connect)

    track = armature.animation_data.nla_tracks.new()
    track.name = track_name
    strip = track.strips.new(action_name, int(frames[0]), action)
    if hasattr(strip, "action_slot"):
        strip.action_slot = slot
    strip.blend_type = 'REPLACE'
    strip.use_auto_blend = False
    strip.extrapolation = 'NOTHING'
    strip.action_frame_start, strip.action_frame_end = frames[0], frames[-1]
    strip.frame_start_ui = frames[0]
    return action, corrected
