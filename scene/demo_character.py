# SPDX-License-Identifier: GPL-3.0-or-later
"""The built-in demo character: a procedural humanoid with its own idle, walk, jog and jump clips.

The clips are written as ordinary actions and then registered through the same clip preparation
as a user's mocap, so the demo exercises the real path.
"""

import bpy
import numpy as np
from mathutils import Vector

from ..animation import clip_data, demo_rig
from .motion_library import default_graph, prepare_motion
from .owned import colour_material

DEMO_NAME = "MP Demo Character"
DEMO_ACTION_PREFIX = "MP_demo_"
DEMO_MOTIONS = {  # motion: (kind, cost)
    "idle": ('IDLE', 0.6),
    "walk": ('WALK', 1.0),
    "jog": ('JOG', 1.2),
    "jump": ('JUMP', 2.5),
}


def _build_armature(context, name):
    data = bpy.data.armatures.new(name)
    armature = bpy.data.objects.new(name, data)
    context.collection.objects.link(armature)
    previous_active = context.view_layer.objects.active
    context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        for bone_name, (head, tail, parent, roll) in demo_rig.BONES.items():
            bone = data.edit_bones.new(bone_name)
            bone.head, bone.tail = head, tail
            bone.align_roll(Vector(roll))
            if parent:
                bone.parent = data.edit_bones[parent]
                bone.use_connect = tuple(data.edit_bones[parent].tail) == tuple(bone.head)
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
        context.view_layer.objects.active = previous_active
    for pose_bone in armature.pose.bones:
        pose_bone.rotation_mode = 'QUATERNION'
    data.display_type = 'STICK'
    return armature


def _build_skin(context, armature):
    """One mesh of boxes, each rigidly weighted to its bone, deformed by the armature."""
    verts, faces, groups = [], [], []
    for bone in armature.data.bones:
        width, depth = demo_rig.SKIN[bone.name.split(".")[0]]
        length = bone.length
        base = len(verts)
        for y in (0.0, length):
            for x, z in (
                (-width / 2, -depth / 2),
                (width / 2, -depth / 2),
                (width / 2, depth / 2),
                (-width / 2, depth / 2),
            ):
                verts.append(tuple(bone.matrix_local @ Vector((x, y, z))))
        faces += [
            (base + a, base + b, base + c, base + d)
            for a, b, c, d in ((0, 1, 2, 3), (7, 6, 5, 4), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0))
        ]
        groups.append((bone.name, range(base, base + 8)))
    mesh = bpy.data.meshes.new(f"{armature.name} Body")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    mesh.materials.append(colour_material(f"{armature.name} Skin", (0.85, 0.55, 0.3, 1.0)))
    body = bpy.data.objects.new(f"{armature.name} Body", mesh)
    context.collection.objects.link(body)
    for name, indices in groups:
        body.vertex_groups.new(name=name).add(list(indices), 1.0, 'REPLACE')
    body.parent = armature
    modifier = body.modifiers.new("Armature", 'ARMATURE')
    modifier.object = armature
    return body


def _write_action(armature, name, times, frames):
    """Key a clip given as armature-space pose matrices per frame; returns (action, first frame)."""
    action = bpy.data.actions.new(name)
    slot = action.slots.new('OBJECT', armature.name)
    bag = clip_data.ensure_channelbag(action, slot)
    rest = {b.name: np.array(b.matrix_local) for b in armature.data.bones}
    first = 1.0 - round(times[0] * demo_rig.FPS)
    keys = first + np.round(np.asarray(times) * demo_rig.FPS)
    for bone in armature.data.bones:
        parent = bone.parent.name if bone.parent else None
        if parent is None:
            bases = [np.linalg.inv(rest[bone.name]) @ pose[bone.name] for pose in frames]
        else:
            offset = np.linalg.inv(rest[parent]) @ rest[bone.name]
            bases = [np.linalg.inv(pose[parent] @ offset) @ pose[bone.name] for pose in frames]
        clip_data.write_bone_keys(bag, armature.pose.bones[bone.name], keys, bases, location=parent is None)
    action.use_fake_user = True
    return action, first


def setup_demo_character(context):
    """Add the demo character with its motions and behaviour graph; returns the armature."""
    settings = context.scene.motion_planner
    armature = _build_armature(context, DEMO_NAME)
    _build_skin(context, armature)
    rest = {b.name: np.array(b.matrix_local) for b in armature.data.bones}
    settings.character = armature
    settings.forward_axis = '-Y'
    settings.character_radius = 0.3

    idle_times, idle_frames = demo_rig.idle_clip(rest)
    walk_times, walk_frames, walk_period = demo_rig.walk_clip(rest)
    jog_times, jog_frames, jog_period = demo_rig.jog_clip(rest)
    jump_times, jump_frames = demo_rig.jump_clip(rest)
    made = {
        "idle": (idle_times, idle_frames, idle_times[-1] - idle_times[0]),
        "walk": (walk_times, walk_frames, walk_period),
        "jog": (jog_times, jog_frames, jog_period),
        "jump": (jump_times, jump_frames, jump_times[-1] - jump_times[0]),
    }
    for name, (times, frames, length) in made.items():
        kind, cost = DEMO_MOTIONS[name]
        action, first = _write_action(armature, f"{DEMO_ACTION_PREFIX}{name}", times, frames)
        join = {"walk": demo_rig.WALK_JOIN, "jog": demo_rig.JOG_JOIN}.get(name, 0.0)
        start = first + round(join * demo_rig.FPS)  # where the clips meet in like poses
        item, _, _ = prepare_motion(
            context,
            action,
            kind,
            frame_start=start,
            frame_end=start + round(length * demo_rig.FPS),
            source_fps=demo_rig.FPS,
            root_bone="hips",
            name=name,
        )
        item.cost = cost
    settings.transitions.clear()
    for source, target, cost in default_graph(settings.motions):
        edge = settings.transitions.add()
        edge.source, edge.target, edge.cost = source, target, cost
    settings.start_motion = "idle"
    return armature
