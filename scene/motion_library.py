# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's motion library: registering actions as motions (clip preparation on the Blender side) and
the default behaviour graph between their kinds.

Reads the take through :mod:`..animation.clip_data`, analyses it with the bpy-free ``motion_planner.clips``, then
writes an in-place copy of the action (root translation and yaw removed) and fills a motion item.
The user's own action is never modified.
"""

import json
import math
import re

import bpy
import numpy as np
from mathutils import Matrix

from ..animation import clip_data, foot_lock
from ..motion_planner import clips
from .units import FORWARD_VECTORS, forward_yaw, scene_fps, unit_scale

# Defaults per kind: cost of one use, playback rates, turns [min, max, step] and how they are applied.
KIND_DEFAULTS = {
    'IDLE': (0.6, "1", (-90.0, 90.0, 45.0), 'SPREAD'),  # turning on the spot over the clip, not at once
    'WALK': (1.0, "0.5 1 1.5", (-45.0, 45.0, 15.0), 'SPREAD'),
    'JOG': (1.2, "1", (-30.0, 30.0, 15.0), 'SPREAD'),
    'RUN': (1.4, "1", (-20.0, 20.0, 10.0), 'SPREAD'),
    'JUMP': (2.5, "1", (0.0, 0.0, 0.0), 'START'),
    'TURN': (1.5, "1", (0.0, 0.0, 0.0), 'START'),
    'OTHER': (1.0, "1", (0.0, 0.0, 0.0), 'START'),
}


def _side(name):
    lower = name.lower()
    if "left" in lower or re.match(r"^l[A-Z_.]", name) or re.search(r"[._ ]l$", lower) or lower.startswith("l_"):
        return "L"
    if "right" in lower or re.match(r"^r[A-Z_.]", name) or re.search(r"[._ ]r$", lower) or lower.startswith("r_"):
        return "R"
    return None


def find_feet(armature):
    """The lowest bone of each foot: a toe bone per side, else a foot bone."""
    bones = armature.data.bones
    for pattern in (r"toe|ball", r"foot|ankle"):
        found = {}
        for bone in bones:
            side = _side(bone.name)
            if side and re.search(pattern, bone.name, re.IGNORECASE) and side not in found:
                found[side] = bone.name
        if len(found) == 2:
            return [found["L"], found["R"]]
    leaves = sorted((b for b in bones if not b.children), key=lambda b: b.head_local.z)[:2]
    return [b.name for b in leaves]


def find_root_bone(names, parents, pose, feet=()):
    """The top-most bone that moves: the hips of a mocap skeleton (a static bone above them is skipped).
    Where the feet are known, only a bone above both feet qualifies, and where none of those moves (an
    idle whose arms sway) the lowest of them: an arm is never the root."""
    depth = []
    for i in range(len(names)):
        d, p = 0, parents[i]
        while p >= 0:
            d, p = d + 1, parents[p]
        depth.append(d)
    above_feet = []
    if feet and all(f in names for f in feet):
        chains = []
        for foot in feet:
            chain, p = set(), names.index(foot)
            while p >= 0:
                chain.add(p)
                p = parents[p]
            chains.append(chain)
        above_feet = sorted(set.intersection(*chains))
    heads = pose[:, :, :3, 3]
    for i in sorted(above_feet or range(len(names)), key=lambda i: (depth[i], i)):
        travel = np.ptp(heads[i], axis=0)
        if max(travel[0], travel[1]) > 0.05 or travel[2] > 0.02:
            return names[i]
    if above_feet:
        return names[max(above_feet, key=lambda i: depth[i])]
    return names[next(i for i in range(len(names)) if parents[i] < 0)]


def leading_reference_frames(joints):
    """How many first frames are a reference pose (a T-pose) and the snap out of it, not motion: a first
    step of the joints over 1.5 times all but the take's fastest twentieth of steps (and over 1 cm), and
    after it the steps that still ease out of it, each shorter than the one before, over five times the
    take's median and over all but its fastest twentieth (CMU takes: frame 1; a take retargeted to another
    skeleton eases out over several). A take that starts fast and then stands is not cut: its first step
    is no faster than its others."""
    if len(joints) < 4:
        return 0
    steps = np.sqrt(np.mean(np.sum(np.diff(joints, axis=0) ** 2, axis=-1), axis=-1))
    fast = float(np.percentile(steps, 95))
    if steps[0] <= max(1.5 * fast, 0.01):
        return 0
    easing = max(5.0 * float(np.median(steps)), fast)
    count = 1
    while count < min(len(steps) // 10 + 1, len(steps)) and easing < steps[count] < steps[count - 1]:
        count += 1
    return count


def _object_matrices(armature, x, y, heading, axis, unit):
    """Where the character object stands at each frame when it follows the root track (in metres)."""
    location, rotation, scale = armature.matrix_world.decompose()
    location = location * unit
    yaw0 = forward_yaw(axis)
    out = np.empty((len(x), 4, 4))
    for i in range(len(x)):
        out[i] = np.array(
            Matrix.LocRotScale(
                (x[i], y[i], location.z), Matrix.Rotation(math.radians(heading[i] - yaw0), 3, 'Z'), scale
            )
        )
    return out


def _write_root_channels(action, armature, bone_name, frames, root_space):
    """Key the root bone of the in-place copy so that its armature-space matrices are ``root_space``."""
    bone = armature.data.bones[bone_name]
    parent_space = Matrix.Identity(4)
    if bone.parent is not None:  # static by construction: the root bone is the top-most that moves
        parent_space = armature.pose.bones[bone.parent.name].matrix @ bone.parent.matrix_local.inverted()
    to_basis = np.array((parent_space @ bone.matrix_local).inverted())
    bag = clip_data.ensure_channelbag(action, clip_data.object_slot(action))
    clip_data.write_bone_keys(bag, armature.pose.bones[bone_name], frames, to_basis[None] @ root_space, scale=True)


SPEED_RANGE = (0.05, 15.0)  # m/s of root travel a human take can have
SCALE_HINT = (
    "was it imported at the wrong scale? Import it again with the BVH importer's Scale option set so "
    "that 1 unit is 1 m (CMU takes: 0.056444; centimetre takes: 0.01), or scale the armature"
)


def _check_scale(samples, root, first, last, name, kind, low=0.0):
    """Refuse takes whose body size or root speed (from ``low`` m/s) no human has: a wrong import scale,
    most often."""
    span = np.ptp(samples.joints[first], axis=0)[2]
    if not 0.3 <= span <= 5.0:
        raise clips.ClipError(f"\"{name}\" is {span:.2f} m tall; {SCALE_HINT}")
    step = max(1, min(int(round(0.25 * samples.fps)), (last - first) // 4))  # quarter seconds: no hip sway
    path = root[first : last + 1 : step, :2]
    seconds = (len(path) - 1) * step / samples.fps
    if seconds <= 0:
        return
    speed = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)) / seconds)
    if not low <= speed <= SPEED_RANGE[1]:
        raise clips.ClipError(
            f"\"{name}\" moves its root at {speed:.3g} m/s, outside the {SPEED_RANGE[0]:g}-"
            f"{SPEED_RANGE[1]:g} m/s a {kind.lower()} motion can have (is Source FPS right?); {SCALE_HINT}"
        )


def body_radius(joints, root):
    """90th percentile over the frames of the joints' horizontal distance from the root (m): the body's
    reach as it moves, not as the rest pose lies (a rest pose along X would give a radius twice too big)."""
    return float(np.percentile(np.hypot(joints[..., 0] - root[:, None, 0], joints[..., 1] - root[:, None, 1]), 90))


def _unique_name(existing, base):
    name, n = base, 1
    while name in existing:
        n += 1
        name = f"{base}.{n:03d}"
    return name


def prepare_motion(context, action, kind, frame_start=0.0, frame_end=0.0, source_fps=0.0, root_bone="", name=""):
    """Register ``action`` as a motion of the scene's character; raises ClipError with what to change."""
    scene = context.scene
    settings = scene.motion_planner
    armature = settings.character
    if armature is None or armature.type != 'ARMATURE':
        raise clips.ClipError("set the character (an armature) first")
    if action is None:
        raise clips.ClipError("choose an action")
    keys = clip_data.key_range(action)
    if keys is None:
        raise clips.ClipError(f"action \"{action.name}\" has no keyframes")
    curves = clip_data.bone_curves(action)
    missing = sorted(set(curves) - set(armature.data.bones.keys()))
    if not curves:
        raise clips.ClipError(f"action \"{action.name}\" animates no bones: it is not an armature action")
    if missing:
        raise clips.ClipError(
            f"action \"{action.name}\" is for another skeleton: \"{armature.name}\" has no "
            f"bone{'s' if len(missing) > 1 else ''} {', '.join(missing[:4])}"
            f"{' ...' if len(missing) > 4 else ''}"
        )
    fps = source_fps if source_fps > 0 else scene_fps(scene)
    first, last = int(math.floor(keys[0] + 1e-6)), int(math.ceil(keys[1] - 1e-6))
    if frame_start or frame_end:
        if not (keys[0] - 1e-6 <= frame_start < frame_end <= keys[1] + 1e-6):
            raise clips.ClipError(
                f"the frame range {frame_start:g}-{frame_end:g} is outside the action's keys "
                f"{keys[0]:g}-{keys[1]:g} (or empty)"
            )
    frames = np.arange(first, last + 1, dtype=float)
    names, parents, rest, pose = clip_data.armature_pose(armature, action, frames)
    world = np.asarray(armature.matrix_world)[None, None] @ pose
    unit = unit_scale(scene)
    world[..., :3, 3] *= unit  # the analysis works in metres
    joints = np.transpose(world[:, :, :3, 3], (1, 0, 2))
    reference = leading_reference_frames(joints)
    skip = reference if not (frame_start or frame_end) else 0
    frames, world, joints = frames[skip:], world[:, skip:], joints[skip:]
    feet = find_feet(armature)
    root_bone = root_bone or find_root_bone(names, parents, world, feet)
    if root_bone not in names:
        raise clips.ClipError(f"the armature has no bone \"{root_bone}\"")
    root_index = names.index(root_bone)
    axis = np.asarray(FORWARD_VECTORS[settings.forward_axis])
    forward_local = rest[root_index][:3, :3].T @ axis
    samples = clips.ClipSamples(
        fps=fps,
        frames=frames,
        root=world[root_index],
        joints=joints,
        feet={f: world[names.index(f)][:, :3, 3] for f in feet},
        forward_local=forward_local,
    )
    start = end = None
    if frame_start or frame_end:
        start = int(np.argmin(np.abs(frames - frame_start)))
        end = int(np.argmin(np.abs(frames - frame_end)))
    root_path = world[root_index][:, :3, 3]
    _check_scale(
        samples, root_path, 0 if start is None else start, len(frames) - 1 if end is None else end, action.name, kind
    )  # before the analysis, whose thresholds are in metres
    clip = clips.prepare(samples, kind, start, end)
    if kind in ('WALK', 'JOG', 'RUN', 'JUMP'):
        _check_scale(samples, root_path, clip.start, clip.end, action.name, kind, SPEED_RANGE[0])

    warnings = _doubts(armature, action, kind, root_path[clip.start : clip.end + 1], fps)
    if reference and (frame_start or frame_end) and frame_start < first + reference:
        warnings.append(
            f"frames {first:g}-{first + reference - 1:g} of \"{action.name}\" are its reference pose and the "
            f"snap out of it, not motion: start the range at {first + reference:g} or later (the bake would "
            "show the snap, and the report measure every pop against it)"
        )

    # All checks passed: from here on the scene is changed.
    inplace = action.copy()
    inplace.name = _unique_name(bpy.data.actions.keys(), f"{action.name}_inplace")
    inplace.use_fake_user = True
    objects = _object_matrices(armature, clip.x, clip.y, clip.heading, settings.forward_axis, unit)
    root_space = clips.inplace_root_matrices(samples, clip, objects)
    root_space[:, :3, 3] /= unit  # back to the scene's units
    _write_root_channels(inplace, armature, root_bone, frames, root_space)

    item = settings.motions.add()
    item.name = name or _unique_name([m.name for m in settings.motions if m != item], kind.lower())
    item.action = action
    item.inplace_action = inplace
    item.kind = kind
    cost, speeds, (tmin, tmax, tstep), mode = KIND_DEFAULTS[kind]
    item.cost, item.speeds, item.turn_mode = cost, speeds, mode
    item.turn_min, item.turn_max, item.turn_step = tmin, tmax, tstep
    item.frame_start, item.frame_end = float(frames[clip.start]), float(frames[clip.end])
    item.source_fps = fps
    item.root_bone = root_bone
    item.duration = (clip.end - clip.start) / fps
    item.height_slope = clip.height_slope
    item.body_radius = body_radius(
        joints[clip.start : clip.end + 1], world[root_index][clip.start : clip.end + 1, :3, 3]
    )
    root = clip.root_samples(fps)
    root["start_position"] = [float(clip.x[clip.start]), float(clip.y[clip.start])]
    root["start_heading"] = float(clip.heading[clip.start])
    root["unit_scale"] = unit  # lengths above are metres at this unit scale
    item.root_json = json.dumps(root)
    item.contacts_json = json.dumps(
        {
            foot: [[float(frames[a]), float(frames[b - 1])] for a, b in clips._runs(mask)]
            for foot, mask in clip.contacts.items()
        }
    )
    if clip.airborne is not None:
        item.airborne_start, item.airborne_end = clip.airborne
        item.clearance = clip.clearance / unit  # a length property: scene units, as the panel shows it
    if clip.flight is not None:
        item.flight_start, item.flight_end = clip.flight
    settings.active_motion_index = len(settings.motions) - 1

    action.use_fake_user = True  # the user's take stays in the file even when nothing uses it
    animation = armature.animation_data
    if animation is not None and animation.action == action:
        animation.action = None  # an active action would override the NLA strips of the bake
        clip.notes.append(f"unassigned \"{action.name}\" from \"{armature.name}\" so it will not override the bake")
    return item, clip.notes, warnings


IDLE_SPEED = 0.3  # m/s: an idle whose root travels faster than this is no standing take
PROPORTION_TOLERANCE = 0.05  # legs this much longer or shorter than the character's: another body


def _leg_length(armature):
    """Mean hip-to-ankle distance of the armature's legs in its rest pose (m of its world scale), or 0."""
    lengths = []
    for contact in find_feet(armature):
        chain = foot_lock.leg_chain(armature, contact)
        if chain is not None:
            bones = armature.data.bones
            lengths.append((bones[chain[2]].head_local - bones[chain[0]].head_local).length)
    size = max(abs(v) for v in armature.matrix_world.to_scale())
    return float(np.mean(lengths)) * size if lengths else 0.0


def _doubts(armature, action, kind, root, fps):
    """What may be wrong with a take the checks let through, as warnings: an idle that travels, and a
    take made on a skeleton of other proportions (an armature other than the character that plays it,
    such as the BVH importer's, whose legs differ in length: the steps will not fit this body)."""
    warnings = []
    seconds = (len(root) - 1) / fps
    if kind == 'IDLE' and seconds > 0:
        speed = float(np.linalg.norm(root[-1, :2] - root[0, :2]) / seconds)
        if speed > IDLE_SPEED:
            warnings.append(
                f"\"{action.name}\" travels {speed:.2f} m/s over its range: an idle should stand (the planner "
                "turns on the spot with it); choose a standing stretch, or register it as a walk"
            )
    legs = _leg_length(armature)
    for other in bpy.data.objects:
        animation = other.animation_data
        if other == armature or other.type != 'ARMATURE' or animation is None or animation.action != action:
            continue
        theirs = _leg_length(other)
        ratio = theirs / legs if legs and theirs else 1.0
        if abs(ratio - 1.0) > PROPORTION_TOLERANCE:
            warnings.append(
                f"\"{action.name}\" plays on \"{other.name}\", whose legs are {abs(ratio - 1.0) * 100:.0f}% "
                f"{'longer' if ratio > 1 else 'shorter'} than \"{armature.name}\"'s: its steps will not fit "
                f"this body and its feet will slide; make \"{other.name}\" the character, or retarget the take"
            )
        break
    return warnings


# Which kinds may follow which in the one-click default graph, with the transition's cost.
DEFAULT_EDGES = {
    ('IDLE', 'IDLE'): 0.0,
    ('IDLE', 'WALK'): 0.1,
    ('WALK', 'IDLE'): 0.1,
    ('WALK', 'WALK'): 0.0,
    ('WALK', 'JOG'): 0.1,
    ('JOG', 'WALK'): 0.1,
    ('JOG', 'JOG'): 0.0,
    ('WALK', 'RUN'): 0.1,
    ('RUN', 'WALK'): 0.1,
    ('RUN', 'RUN'): 0.0,
    ('JOG', 'RUN'): 0.1,
    ('RUN', 'JOG'): 0.1,
    ('JOG', 'JUMP'): 0.2,
    ('RUN', 'JUMP'): 0.2,
    ('JUMP', 'JOG'): 0.1,
    ('JUMP', 'RUN'): 0.1,
    ('JUMP', 'WALK'): 0.2,
    ('WALK', 'TURN'): 0.1,
    ('TURN', 'WALK'): 0.1,
    ('IDLE', 'TURN'): 0.1,
    ('TURN', 'IDLE'): 0.1,
    ('IDLE', 'OTHER'): 0.1,
    ('OTHER', 'IDLE'): 0.1,
}


# A library with jumps but no jog or run jumps from a walk or from standing, and lands into either.
STANDING_JUMP_EDGES = {
    ('WALK', 'JUMP'): 0.2,
    ('IDLE', 'JUMP'): 0.2,
    ('JUMP', 'IDLE'): 0.1,
}


def default_graph(motions):
    """(source, target, cost) for every pair of library motions whose kinds the default graph links."""
    kinds = {m.kind for m in motions}
    edges = DEFAULT_EDGES if kinds & {'JOG', 'RUN'} else DEFAULT_EDGES | STANDING_JUMP_EDGES
    return [(a.name, b.name, edges[(a.kind, b.kind)]) for a in motions for b in motions if (a.kind, b.kind) in edges]
