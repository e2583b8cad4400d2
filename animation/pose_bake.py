# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake's pose track: every baked frame's pose, keyed on one track above the strips.

Each frame plays the segment the plan has there. Transitions are blended by inertialization: at the
first frame of a segment the pose is exactly the previous one continued, and the difference (with
its velocity) decays to nothing over the blend frames, so it needs no overlap of the clips and works
into and out of jumps alike. Planted feet are then held with two-bone IK (:mod:`.foot_lock`). The
root motion stays on its own track, so none of this moves the character off the plan.
"""

import json

import bpy
import numpy as np
from mathutils import Euler, Matrix

from ..motion_planner import clips, skeleton
from . import clip_data, foot_lock

CONTACT_MATCH_M = 0.15  # a contact runs on through a transition where both clips have the foot this close
MAX_HIP_DROP = 0.05  # of a leg's length: the most the hips come down for feet held beyond reach ...
HIP_DROP_SPEED = 0.15  # ... and the fastest, m/s


def rotation_vectors(rotations):
    """(..., 3, 3) rotations to axis * angle (..., 3)."""
    trace = np.clip((np.trace(rotations, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(trace)
    skew = np.stack(
        [
            rotations[..., 2, 1] - rotations[..., 1, 2],
            rotations[..., 0, 2] - rotations[..., 2, 0],
            rotations[..., 1, 0] - rotations[..., 0, 1],
        ],
        axis=-1,
    )
    sin = np.sin(angle)
    small = sin < 1e-6
    factor = np.where(small, 0.5, angle / (2.0 * np.where(small, 1.0, sin)))
    out = skew * factor[..., None]
    near_pi = small & (angle > 3.0)  # the skew part vanishes there: take the axis from R + I
    if near_pi.any():
        sym = (rotations[near_pi] + np.eye(3)) / 2.0
        axis = sym[np.arange(len(sym)), :, np.argmax(np.diagonal(sym, axis1=1, axis2=2), axis=1)]
        out[near_pi] = axis / np.linalg.norm(axis, axis=-1, keepdims=True) * angle[near_pi][:, None]
    return out


def rotation_matrices(vectors):
    """Axis * angle (..., 3) to rotations (..., 3, 3) (Rodrigues)."""
    angle = np.linalg.norm(vectors, axis=-1)
    axis = vectors / np.where(angle > 1e-12, angle, 1.0)[..., None]
    k = np.zeros(vectors.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = axis[..., 2], -axis[..., 1], axis[..., 0]
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def decay(x0, v0, length, steps):
    """Offsets at ``steps`` frames after a transition: x0 with velocity v0 (per frame) at step 0, eased
    to zero with zero velocity at ``length`` frames (cubic Hermite); x0, v0: (B, 3) -> (B, S, 3)."""
    if length <= 0:
        return np.zeros((x0.shape[0], len(steps), 3))
    u = np.minimum(np.asarray(steps, float) / length, 1.0)[None, :, None]
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    return x0[:, None] * h00 + v0[:, None] * length * h10


def _eased(values, ramp):
    """``values`` (F,) held at their largest within ``ramp`` frames, then averaged over as many either
    side: never below the values, and eased in and out over the ramp."""
    padded = np.pad(values, ramp, mode="edge")
    held = np.max(np.lib.stride_tricks.sliding_window_view(padded, 2 * ramp + 1), axis=1)
    return np.convolve(np.pad(held, ramp, mode="edge"), np.ones(2 * ramp + 1) / (2 * ramp + 1), mode="valid")


def _rate_limited(values, step):
    """``values`` (F,) raised where needed so that they change by at most ``step`` between frames."""
    out = values.copy()
    for k in range(1, len(out)):
        out[k] = max(out[k], out[k - 1] - step)
    for k in range(len(out) - 2, -1, -1):
        out[k] = max(out[k], out[k + 1] - step)
    return out


def _split(basis):
    scale = np.linalg.norm(basis[..., :3, :3], axis=-2)
    return basis[..., :3, 3], basis[..., :3, :3] / scale[..., None, :], scale


def _join(location, rotation, scale):
    out = np.zeros(location.shape[:-1] + (4, 4))
    out[..., :3, :3] = rotation * scale[..., None, :]
    out[..., :3, 3] = location
    out[..., 3, 3] = 1.0
    return out


def contacts_of(item):
    contacts = json.loads(item.contacts_json) if item.contacts_json else {}
    return {foot: np.asarray(intervals, float).reshape(-1, 2) for foot, intervals in contacts.items()}


def planted(intervals, action_frames):
    action_frames = np.asarray(action_frames, float)
    if not len(intervals):
        return np.zeros(action_frames.shape, bool)
    return (
        (action_frames[:, None] >= intervals[None, :, 0] - 1e-6)
        & (action_frames[:, None] <= intervals[None, :, 1] + 1e-6)
    ).any(1)


class BakedPose:
    """The pose bake of one plan: per baked frame, the bones' bases as keyed and the armature-space pose
    shown (``pose``) and of the playing clip alone (``raw``)."""

    def __init__(self, armature, segments, index, t, fps, blend_frames, unit=1.0):
        self.armature, self.segments, self.index, self.t = armature, segments, index, t
        self.unit = unit  # metres per scene unit
        self.fps = fps
        self.size = max(abs(v) for v in armature.matrix_world.to_scale())
        self.blend_frames = blend_frames
        count = len(t)
        self.order = [n for n in range(len(segments)) if (index == n).any()]
        basis = raw = None
        previous = None  # (first frame, x0, v0 of rotation and location, continued basis one frame on)
        self.source = np.full(count, -1)  # per frame, while a blend runs: the segment blended out of ...
        self.target = np.full(count, -1)  # ... and the one blended into
        for n in self.order:
            rows = np.nonzero(index == n)[0]
            k0, k1 = int(rows[0]), int(rows[-1])
            s = segments[n]
            times = t[k0] + np.arange(-1, k1 - k0 + 2) / fps  # a frame either side: for blending into and out of it
            # past the plan's end the last pose; before a delayed start (a crowd member's) the first (also of a
            # cycle played from a phase, whose action frames wrap round)
            times[1:-1] = np.clip(times[1:-1], s.start_time, s.start_time + s.duration)
            frames = self.action_frames(n, times)
            frames[1:-1] = np.clip(frames[1:-1], s.item.frame_start, s.item.frame_end)
            names, parents, rest, ext = clip_data.bone_bases(armature, s.item.inplace_action, frames)
            if basis is None:
                self.names, self.parents, self.rest = names, parents, rest
                basis = np.empty((len(names), count, 4, 4))
                raw = np.empty_like(basis)
            raw[:, k0 : k1 + 1] = ext[:, 1:-1]
            location, rotation, scale = _split(ext)
            steps = np.arange(k1 - k0 + 1)
            if previous is None or blend_frames <= 0:
                basis[:, k0 : k1 + 1] = ext[:, 1:-1]
            else:
                source_now = self._continued(previous, k0)
                source_loc, source_rot, _ = _split(np.stack([basis[:, k0 - 1], source_now], axis=1))
                # the new clip one frame before its start, extrapolated from its first two frames (what the
                # take has before them may be anything: a T-pose, another move)
                first, second = rotation[:, 1], rotation[:, 2]
                before = first @ np.swapaxes(second, -1, -2) @ first
                x0_rot = rotation_vectors(source_rot[:, 1] @ np.swapaxes(first, -1, -2))
                v0_rot = x0_rot - rotation_vectors(source_rot[:, 0] @ np.swapaxes(before, -1, -2))
                x0_loc = source_loc[:, 1] - location[:, 1]
                v0_loc = x0_loc - (source_loc[:, 0] - (2 * location[:, 1] - location[:, 2]))
                d_rot = decay(x0_rot, v0_rot, blend_frames, steps)
                d_loc = decay(x0_loc, v0_loc, blend_frames, steps)
                basis[:, k0 : k1 + 1] = _join(
                    location[:, 1:-1] + d_loc, rotation_matrices(d_rot) @ rotation[:, 1:-1], scale[:, 1:-1]
                )
                self.source[k0 : min(k1 + 1, k0 + blend_frames)] = previous[-1]
                self.target[k0 : min(k1 + 1, k0 + blend_frames)] = n
            if previous is None or blend_frames <= 0:
                previous = (k0, None, None, None, None, ext[:, -1], n)
            else:
                previous = (k0, x0_rot, v0_rot, x0_loc, v0_loc, ext[:, -1], n)
        self.basis = basis
        self.pose = skeleton.forward_kinematics(rest, parents, basis)
        self.raw = skeleton.forward_kinematics(rest, parents, raw)

    def action_frames(self, n, t):
        """Action frames segment ``n`` poses the character with at times ``t``."""
        return self.segments[n].action_frame(t)

    def _continued(self, previous, k):
        """The previous segment's displayed basis one frame past its last (its blend decaying on)."""
        k0, x0_rot, v0_rot, x0_loc, v0_loc, ext_next, _ = previous
        location, rotation, scale = _split(ext_next)
        if x0_rot is None:
            return ext_next
        step = [k - k0]
        d_rot = decay(x0_rot, v0_rot, self.blend_frames, step)[:, 0]
        d_loc = decay(x0_loc, v0_loc, self.blend_frames, step)[:, 0]
        return _join(location + d_loc, rotation_matrices(d_rot) @ rotation, scale)

    def playing_masks(self, feet):
        """{foot: (F,) bool}: the playing clip has the foot planted."""
        masks = {}
        for foot in feet:
            mask = np.zeros(len(self.t), bool)
            for n in self.order:
                rows = self.index == n
                mask[rows] = self._planted_in(n, foot, rows)
            masks[foot] = mask
        return masks

    def _planted_in(self, n, foot, rows=None, times=None):
        """Whether segment ``n``'s clip has ``foot`` planted at the frames ``rows`` (or at ``times``)."""
        times = self.t[rows] if times is None else times
        return planted(contacts_of(self.segments[n].item).get(foot, np.zeros((0, 2))), self.action_frames(n, times))

    def planted_masks(self, feet):
        """{foot: (F,) bool}: the playing clip has the foot planted, but while a transition blends a contact
        the clip blended out of has where it starts runs on only if that clip has the foot where the new
        one does (else it must move); a foot the old clip has off the ground is held where the new one
        plants it."""
        masks = self.playing_masks(feet)
        for n in set(self.target[self.target >= 0].tolist()):
            rows = self.target == n
            m = self.source[rows][0]
            joined = [self.segments[n].start_time]
            names, _, _, old = clip_data.armature_pose(
                self.armature, self.segments[m].item.inplace_action, self.action_frames(m, joined)
            )
            _, _, _, new = clip_data.armature_pose(
                self.armature, self.segments[n].item.inplace_action, self.action_frames(n, joined)
            )
            for foot, mask in masks.items():
                i = names.index(foot)
                carried = self._planted_in(m, foot, times=joined)[0]
                if (
                    carried
                    and np.linalg.norm(new[i, 0, :3, 3] - old[i, 0, :3, 3]) * self.size * self.unit > CONTACT_MATCH_M
                ):
                    mask[rows] = False
        return masks

    def lock_feet(self, world, feet):
        """Hold planted feet (two-bone IK on the legs), changing the displayed pose and basis. Where a
        standing take (an idle, a turn) turns the body on the spot over straight legs and a held foot lies
        beyond its leg's reach, the hips come down first, eased over the hold's ramp, no faster than
        HIP_DROP_SPEED and never more than MAX_HIP_DROP of a leg."""
        index = {name: i for i, name in enumerate(self.names)}
        masks, grounded = self.planted_masks(feet), self.playing_masks(feet)
        ramp = foot_lock.ramp_frames(self.fps)
        legs = {}  # contact -> (its (thigh, shin, foot) indices, its hold offsets)
        for toe, mask in masks.items():
            chain = foot_lock.leg_chain(self.armature, toe)
            if chain is not None:
                bones = tuple(index[name] for name in chain[:3])
                offsets = foot_lock.hold_offsets(
                    world, self.pose[index[toe]], self.raw[index[toe]], mask, grounded[toe], ramp
                )
                legs[toe] = (bones, offsets)
        lowered = self._lower_hips(world, legs, ramp)
        for toe, (bones, offsets) in legs.items():
            thigh, shin, foot = bones
            toe_i = index[toe]
            leg = {k: self.pose[i] for k, i in zip(("thigh", "shin", "foot"), bones)}
            clip_leg = {k: self.raw[i] for k, i in zip(("thigh", "shin", "foot"), bones)}
            new = foot_lock.hold(
                world,
                self.pose[toe_i],
                self.raw[toe_i],
                leg,
                masks[toe],
                grounded[toe],
                ramp,
                clip_leg,
                offsets=None if lowered else offsets,  # the toes have moved with the hips: hold them anew
            )
            for name, i in zip(("thigh", "shin", "foot"), bones):
                self.pose[i] = new[name]
            for i in bones:  # the toe is carried by the foot: its basis stays
                self._rebase(i)
        self._carry_children()

    def _lower_hips(self, world, legs, ramp):
        """Bring the bone the legs hang from down as far as the held feet need (see :meth:`lock_feet`);
        whether it moved."""
        standing = np.array([self.segments[n].item.kind in clips.STANDING_KINDS for n in self.index])
        if not legs or not standing.any():
            return False
        thighs = [bones[0] for bones, _ in legs.values()]
        hips = self._common_ancestor(thighs)
        if hips is None or self.armature.data.bones[self.names[hips]].use_connect:
            return False  # (Blender ignores a connected bone's location)
        to_local = np.linalg.inv(world[:, :3, :3])
        down = to_local @ np.array([0.0, 0.0, -1.0])  # (F, 3) the world's down
        down /= np.linalg.norm(down, axis=1, keepdims=True)
        drop = np.zeros(len(self.t))
        longest = 0.0
        for (thigh, shin, foot), offsets in legs.values():
            leg = {"thigh": self.pose[thigh], "shin": self.pose[shin], "foot": self.pose[foot]}
            move = np.einsum("fij,fj->fi", to_local, offsets)
            hip, ankle = leg["thigh"][:, :3, 3], leg["foot"][:, :3, 3]
            need = foot_lock.hip_drop(hip, ankle + move, foot_lock.leg_reach(leg), down)
            drop = np.maximum(drop, need)
            longest = max(longest, float(np.max(foot_lock.leg_length(leg))))
        drop *= standing  # a gait's legs reach on their own; a turn on the spot over straight legs cannot
        if not drop.any():
            return False
        drop = np.minimum(drop, MAX_HIP_DROP * longest)
        drop = _rate_limited(_eased(drop, ramp), HIP_DROP_SPEED / (self.size * self.unit * self.fps))
        self.pose[hips][:, :3, 3] += drop[:, None] * down
        self._rebase(hips)
        self._carry_children()
        return True

    def _common_ancestor(self, bones):
        """The nearest bone above all of ``bones``, or None."""

        def chain(i):
            out = []
            while self.parents[i] >= 0:
                i = self.parents[i]
                out.append(i)
            return out

        above = [chain(b) for b in bones]
        return next((i for i in above[0] if all(i in others for others in above[1:])), None)

    def _carry_children(self):
        for i in range(len(self.names)):  # children of moved bones follow their new parents
            p = self.parents[i]
            if p >= 0:
                carried = self.pose[p] @ (np.linalg.inv(self.rest[p]) @ self.rest[i])
                self.pose[i] = carried @ self.basis[i]

    def _rebase(self, i):
        p = self.parents[i]
        carried = self.rest[i] if p < 0 else self.pose[p] @ (np.linalg.inv(self.rest[p]) @ self.rest[i])
        self.basis[i] = np.linalg.inv(carried) @ self.pose[i]

    def write(self, action_name, frames):
        """A new action keying every bone's basis at ``frames``."""
        action = bpy.data.actions.new(action_name)
        slot = action.slots.new('OBJECT', self.armature.name)
        bag = clip_data.ensure_channelbag(action, slot)
        keyed = {}
        for s in self.segments:
            for name, channels in clip_data.bone_curves(s.item.inplace_action).items():
                keyed.setdefault(name, set()).update(channels)
        for i, name in enumerate(self.names):
            bone = self.armature.data.bones[name]
            channels = keyed.get(name, set())
            clip_data.write_bone_keys(
                bag,
                self.armature.pose.bones[name],
                frames,
                self.basis[i],
                location=not bone.use_connect,
                scale="scale" in channels,
            )
        return action


def object_matrices(armature, x, y, yaw):
    """(F, 4, 4) world matrices of the character object keyed at (x, y) (scene units) turned by ``yaw``
    (radians) about Z from its own rotation, as the root track keys it."""
    base = armature.rotation_euler
    scale = Matrix.Diagonal(tuple(armature.scale)).to_4x4()
    out = np.empty((len(x), 4, 4))
    for k in range(len(x)):
        rotation = Euler((base.x, base.y, base.z + yaw[k]), armature.rotation_mode).to_matrix().to_4x4()
        out[k] = np.array(Matrix.Translation((x[k], y[k], armature.location.z)) @ rotation @ scale)
    return out
