# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading an action's bone channels into arrays, and writing arrays back as keyframes.

Actions are slotted (layers, strips, channelbags): F-curves are reached through the channelbag of
the slot that animates an object, never through ``Action.fcurves`` (gone in Blender 5.0).
"""

import math
import re

import bpy
import numpy as np
from bpy_extras import anim_utils
from mathutils import Matrix

from ..motion_planner import skeleton

_BONE_PATH = re.compile(
    r'^pose\.bones\["((?:[^"\\]|\\.)*)"\]\.(location|rotation_quaternion|rotation_euler|'
    r'rotation_axis_angle|scale)$'
)


def object_slot(action):
    """The action's slot for objects (the first one), or None."""
    for slot in action.slots:
        if slot.target_id_type in {'OBJECT', 'UNSPECIFIED'}:
            return slot
    return None


def new_strip(track, name, action, start):
    """An NLA strip of ``action`` in its object slot, with blend, extrapolation and sync set explicitly."""
    strip = track.strips.new(name, int(math.floor(start)), action)
    slot = object_slot(action)
    if slot is not None:
        strip.action_slot = slot
    strip.name = name
    strip.blend_type = 'REPLACE'
    strip.use_auto_blend = False
    strip.extrapolation = 'NOTHING'
    strip.use_sync_length = False
    return strip


def channelbag(action, slot=None):
    slot = slot or object_slot(action)
    if slot is None:
        return None
    return anim_utils.action_get_channelbag_for_slot(action, slot)


def ensure_channelbag(action, slot):
    bag = channelbag(action, slot)
    if bag is not None:
        return bag
    if not action.layers:
        action.layers.new("Layer")
    layer = action.layers[0]
    if not layer.strips:
        layer.strips.new(type='KEYFRAME')
    return layer.strips[0].channelbag(slot, ensure=True)


def bone_curves(action):
    """{bone name: {property: {index: fcurve}}} for the action's pose-bone F-curves."""
    bag = channelbag(action)
    curves = {}
    if bag is None:
        return curves
    for fcurve in bag.fcurves:
        match = _BONE_PATH.match(fcurve.data_path)
        if match and len(fcurve.keyframe_points):
            name = bpy.utils.unescape_identifier(match.group(1))
            curves.setdefault(name, {}).setdefault(match.group(2), {})[fcurve.array_index] = fcurve
    return curves


def key_range(action):
    """(first, last) keyed frame over the action's F-curves, or None for an action without keys."""
    bag = channelbag(action)
    if bag is None:
        return None
    ranges = [fc.range() for fc in bag.fcurves if len(fc.keyframe_points)]
    if not ranges:
        return None
    return min(r[0] for r in ranges), max(r[1] for r in ranges)


def _evaluate(channels, prop, size, default, frames):
    values = np.tile(np.asarray(default, float), (len(frames), 1))
    for index, fcurve in channels.get(prop, {}).items():
        if index < size:
            values[:, index] = [fcurve.evaluate(f) for f in frames]
    return values


def armature_pose(armature, action, frames):
    """Bone names, parent indices, rest matrices and armature-space pose matrices (B, F, 4, 4) of the
    armature played with ``action`` at ``frames`` (action frames), without touching the scene."""
    names, parents, rest, basis = bone_bases(armature, action, frames)
    return names, parents, rest, skeleton.forward_kinematics(rest, parents, basis)


def bone_bases(armature, action, frames):
    """Bone names, parent indices, rest matrices and the bones' basis (local) matrices (B, F, 4, 4) as
    ``action`` keys them at ``frames`` (action frames); unkeyed channels are at rest (not at whatever
    the pose bone was last evaluated to, which after a bake is the bake's own pose)."""
    bones = list(armature.data.bones)
    names = [b.name for b in bones]
    index = {n: i for i, n in enumerate(names)}
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    rest = np.array([np.array(b.matrix_local) for b in bones])
    curves = bone_curves(action)
    frames = np.asarray(frames, float)
    count = len(frames)
    location = np.zeros((len(bones), count, 3))
    scale = np.ones((len(bones), count, 3))
    rotation = np.empty((len(bones), count, 3, 3))
    quaternions, quaternion_bones = [], []  # converted together: one array operation for all such bones
    eulers = {}  # {rotation mode: ([angles], [bones])}, likewise
    for i, bone in enumerate(bones):
        mode = armature.pose.bones[bone.name].rotation_mode
        channels = curves.get(bone.name, {})
        if not bone.use_connect:  # Blender ignores a connected bone's location
            location[i] = _evaluate(channels, "location", 3, (0.0, 0.0, 0.0), frames)
        scale[i] = _evaluate(channels, "scale", 3, (1.0, 1.0, 1.0), frames)
        if mode == 'QUATERNION':
            quaternions.append(_evaluate(channels, "rotation_quaternion", 4, (1.0, 0.0, 0.0, 0.0), frames))
            quaternion_bones.append(i)
        elif mode == 'AXIS_ANGLE':
            aa = _evaluate(channels, "rotation_axis_angle", 4, (0.0, 0.0, 1.0, 0.0), frames)
            half = aa[:, 0] / 2.0
            axis = aa[:, 1:] / np.maximum(np.linalg.norm(aa[:, 1:], axis=1, keepdims=True), 1e-12)
            quaternions.append(np.c_[np.cos(half), axis * np.sin(half)[:, None]])
            quaternion_bones.append(i)
        else:
            rotation[i] = skeleton.euler_to_matrix(
                _evaluate(channels, "rotation_euler", 3, (0.0, 0.0, 0.0), frames), mode
            )
    if quaternion_bones:
        rotation[quaternion_bones] = skeleton.quaternion_to_matrix(np.concatenate(quaternions)).reshape(
            len(quaternion_bones), count, 3, 3
        )
    for mode, (angles, indices) in eulers.items():
        rotation[indices] = skeleton.euler_to_matrix(np.concatenate(angles), mode).reshape(len(indices), count, 3, 3)
    basis = skeleton.compose(location.reshape(-1, 3), rotation.reshape(-1, 3, 3), scale.reshape(-1, 3)).reshape(
        len(bones), count, 4, 4
    )
    return names, parents, rest, basis


def write_curve(bag, data_path, index, frames, values, group=None):
    """Replace (or create) one F-curve with linear keys at ``frames``."""
    fcurve = bag.fcurves.find(data_path, index=index)
    if fcurve is None:
        fcurve = bag.fcurves.new(data_path, index=index)  # 4.5 takes no group name here
        if group:
            fcurve.group = bag.groups.get(group) or bag.groups.new(group)
    points = fcurve.keyframe_points
    points.clear()
    points.add(len(frames))
    co = np.empty(2 * len(frames))
    co[0::2] = frames
    co[1::2] = values
    points.foreach_set("co", co)
    points.foreach_set(
        "interpolation",
        [bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value] * len(frames),
    )
    fcurve.update()
    return fcurve


def write_bone_keys(bag, pose_bone, frames, bases, location=True, scale=False):
    """Key a pose bone from basis matrices (one per frame), in the bone's own rotation mode, keeping
    quaternion signs and Euler angles continuous from frame to frame."""
    mode = pose_bone.rotation_mode
    locations, rotations, scales, previous = [], [], [], None
    for basis in bases:
        loc, quat, scl = Matrix(np.asarray(basis).tolist()).decompose()
        locations.append(tuple(loc))
        scales.append(tuple(scl))
        if mode in {'QUATERNION', 'AXIS_ANGLE'}:
            if previous is not None and previous.dot(quat) < 0:
                quat.negate()
            previous = quat
            if mode == 'QUATERNION':
                rotations.append(tuple(quat))
            else:
                axis, angle = quat.to_axis_angle()
                rotations.append((angle, *axis))
        else:
            euler = quat.to_euler(mode, previous) if previous is not None else quat.to_euler(mode)
            previous = euler
            rotations.append(tuple(euler))
    prop = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(mode, "rotation_euler")
    channels = [(prop, rotations)]
    if location:
        channels.append(("location", locations))
    if scale:
        channels.append(("scale", scales))
    path = f'pose.bones["{bpy.utils.escape_identifier(pose_bone.name)}"]'
    for name, values in channels:
        values = np.asarray(values)
        for index in range(values.shape[1]):
            write_curve(bag, f"{path}.{name}", index, frames, values[:, index], pose_bone.name)
