# SPDX-License-Identifier: GPL-3.0-or-later
"""Exporting the baked character as one animation (FBX or glTF binary) that a game engine takes as is.

The evaluated result (NLA strips, root motion, foot locking) is sampled once per frame and keyed on a
temporary copy of the character, which is what gets exported: the copy can carry the root motion on
a root bone, stand at the identity, leave its skinned meshes at the top of a glTF scene and have the
engine's names, while the user's objects, actions and tracks are never touched. Every name the copy
borrows and every scene setting the exporters read is given back afterwards.
"""

import os

import bpy
from mathutils import Matrix

from ..animation import clip_data, export_formats
from ..properties import EXPORT_TARGETS
from .crowds import baked_members
from .owned import ROOT_TRACK
from .reading import SceneError, check_character_bones

ADDED_ROOT = "root"


class ExportError(ValueError):
    pass


def root_bone_of(armature, settings):
    """The parentless bone above the motions' root bone (the hips), where the armature has one; or that
    root bone itself where it stands on the ground, not at the hips (a game rig's ``root``, which its
    clips move and Add Motion took as their root)."""
    names = {m.root_bone for m in settings.motions if m.root_bone}
    for name in names:
        bone = armature.data.bones.get(name)
        while bone is not None and bone.parent is not None:
            bone = bone.parent
        if bone is not None and (bone.name not in names or _on_the_ground(armature, bone)):
            return bone
    return None


def _on_the_ground(armature, bone):
    """Whether ``bone``'s rest head lies no higher than a tenth of the skeleton's height above its lowest
    other bone head (the toes), in world space."""
    heights = {b.name: (armature.matrix_world @ b.head_local).z for b in armature.data.bones}
    others = [z for name, z in heights.items() if name != bone.name]
    if not others:
        return False
    low, high = min(others), max(heights.values())
    return heights[bone.name] - low <= 0.1 * (high - low)


def has_bake(armature):
    animation = armature.animation_data
    return animation is not None and any(t.name == ROOT_TRACK for t in animation.nla_tracks)


def _baked_frames(armature):
    """The frames the bake keyed (its root-motion strip: from the plan's start to its end), whatever
    the scene's frame range has become since."""
    track = armature.animation_data.nla_tracks[ROOT_TRACK]
    strip = track.strips[0]
    return list(range(round(strip.frame_start), round(strip.frame_end) + 1))


def _sample(scene, armature, frames):
    """The armature's world matrix and every bone's visual basis (constraints included) per frame."""
    return _sample_many(scene, [armature], frames)[armature.name]


def _sample_many(scene, armatures, frames):
    """:func:`_sample` for several armatures in one pass over the frames (a crowd's): {name: (world, bases)}."""
    current, subframe = scene.frame_current, scene.frame_subframe
    out = {a.name: ([], {pb.name: [] for pb in a.pose.bones}) for a in armatures}
    try:
        for frame in frames:
            scene.frame_set(frame)
            for armature in armatures:
                world, bases = out[armature.name]
                world.append(armature.matrix_world.copy())
                for pb in armature.pose.bones:
                    bases[pb.name].append(
                        armature.convert_space(pose_bone=pb, matrix=pb.matrix, from_space='POSE', to_space='LOCAL')
                    )
    finally:
        scene.frame_set(current, subframe=subframe)
    return out


def _file_to_write(context, filepath, fmt):
    """The path the exporter will write, once the file, the mode and the units allow it; raises ExportError."""
    scene = context.scene
    if not filepath:
        raise ExportError("choose a file to export to")
    if context.mode != 'OBJECT':
        raise ExportError("switch to Object Mode first")
    if fmt == 'GLTF' and abs(scene.unit_settings.scale_length - 1.0) > 1e-9:
        raise ExportError(
            f"glTF is in metres, and the exporter ignores the scene's Unit Scale "
            f"({scene.unit_settings.scale_length:g}): set it to 1, or export FBX, which keeps it"
        )
    # The file tidied and reported must be the one the exporter writes.
    path = export_formats.file_path(bpy.path.abspath(filepath), fmt)
    directory = os.path.dirname(path) or "."
    if not os.path.isdir(directory):
        raise ExportError(f"the folder {directory} does not exist")
    return path


class _Stage:
    """Temporary objects and borrowed names, all undone by ``close`` in reverse order."""

    def __init__(self):
        self._undo = []

    def later(self, action):
        self._undo.append(action)

    def claim_name(self, block, name, collection):
        """Give ``block`` the name ``name``, moving whatever has it aside until ``close``."""
        holder = collection.get(name)
        if holder is not None and holder != block:
            holder.name = f"{name} (exporting)"

            def give_back():
                block.name = f"{name} (exported)"
                holder.name = name

            self.later(give_back)
        block.name = name

    def keep_selection(self, view_layer):
        """Put the selection and the active object back on ``close`` (after everything else)."""
        selected = [obj for obj in view_layer.objects if obj.select_get()]
        active = view_layer.objects.active

        def give_back():
            for obj in view_layer.objects:
                obj.select_set(obj in selected)
            view_layer.objects.active = active

        self.later(give_back)

    def close(self):
        while self._undo:
            self._undo.pop()()


def _show(obj):
    """A copy is exported (and edited) even where the user has hidden the character."""
    obj.hide_viewport = obj.hide_select = obj.hide_render = False
    obj.hide_set(False)


def _add_root_bone(context, armature, up):
    """Add a root bone at the armature's origin above every parentless bone, pointing along ``up``
    (the file's up axis in Blender's terms), so that its rest in the file is the identity."""
    view_layer = context.view_layer
    view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        bones = armature.data.edit_bones
        tops = [b for b in bones if b.parent is None]
        root = bones.new(ADDED_ROOT)
        root.head, root.tail, root.roll = (0.0, 0.0, 0.0), tuple(0.25 * c for c in up), 0.0
        for bone in tops:
            bone.parent = root
        name = root.name
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    return armature.pose.bones[name]


def _key_object(bag, obj, frames, matrices):
    """Key location, rotation (continuous Euler) and scale of ``obj`` from world matrices."""
    mode = obj.rotation_mode
    values, previous = {"location": [], "rotation_euler": [], "scale": []}, None
    for matrix in matrices:
        location, rotation, scale = matrix.decompose()
        euler = rotation.to_euler(mode, previous) if previous is not None else rotation.to_euler(mode)
        previous = euler
        values["location"].append(tuple(location))
        values["rotation_euler"].append(tuple(euler))
        values["scale"].append(tuple(scale))
    for path, rows in values.items():
        for index in range(3):
            clip_data.write_curve(bag, path, index, frames, [row[index] for row in rows], "Object Transforms")


def _stage_character(context, stage, armature, fmt, where, node_name, name, frames, sampled=None):
    """The copy that gets exported, keyed with the sampled result (``sampled``: what :func:`_sample` gives,
    sampled here where None); returns (armature copy, meshes)."""
    scene = context.scene
    settings = scene.motion_planner
    world, bases = sampled or _sample(scene, armature, frames)
    collection = bpy.data.collections.new("MP Export")
    scene.collection.children.link(collection)
    stage.later(lambda: bpy.data.collections.remove(collection))

    copy = armature.copy()
    copy.data = armature.data.copy()
    stage.later(lambda data=copy.data: bpy.data.armatures.remove(data))
    stage.claim_name(copy.data, armature.data.name, bpy.data.armatures)
    stage.later(lambda: bpy.data.objects.remove(copy))
    copy.animation_data_clear()
    copy.constraints.clear()
    for pb in copy.pose.bones:  # the sampled poses already hold what constraints did
        for constraint in list(pb.constraints):
            pb.constraints.remove(constraint)
    collection.objects.link(copy)
    _show(copy)
    stage.claim_name(copy, node_name or armature.name, bpy.data.objects)

    meshes, exported = [], []  # meshes placed anew and where they are on the character; all of them
    for child in armature.children_recursive:
        if child.type != 'MESH':
            continue
        mesh = child.copy()
        stage.later(lambda mesh=mesh: bpy.data.objects.remove(mesh))
        mesh.animation_data_clear()
        collection.objects.link(mesh)
        _show(mesh)
        for modifier in mesh.modifiers:
            if modifier.type == 'ARMATURE' and modifier.object == armature:
                modifier.object = copy
        stage.claim_name(mesh, child.name, bpy.data.objects)
        skinned = any(m.type == 'ARMATURE' and m.object == copy for m in mesh.modifiers)
        if child.parent == armature and not (skinned and fmt == 'GLTF'):
            mesh.parent = copy  # the same relation: parent type, bone, inverse and basis as the original's
        else:  # at the glTF scene root (a skinned mesh must be: its transform is ignored), or deeper down
            mesh.parent = None
            meshes.append((mesh, armature.matrix_world.inverted() @ child.matrix_world))
        exported.append(mesh)

    action = bpy.data.actions.new(name)
    stage.later(lambda: bpy.data.actions.remove(action))
    slot = action.slots.new('OBJECT', copy.name)
    bag = clip_data.ensure_channelbag(action, slot)
    if where == 'BONE':
        root = root_bone_of(armature, settings)
        if root is None:
            root = _add_root_bone(context, copy, (0.0, 0.0, 1.0) if fmt == 'GLTF' else (0.0, 1.0, 0.0))
            root_bases = [Matrix.Identity(4)] * len(frames)
        else:
            root = copy.pose.bones[root.name]
            root_bases = bases[root.name]
        rest = root.bone.matrix_local
        # the root bone carries the whole world motion; the armature node stays at the identity
        bases[root.name] = [rest.inverted() @ w @ rest @ b for w, b in zip(world, root_bases)]
        copy.matrix_world = Matrix.Identity(4)
    else:
        _key_object(bag, copy, frames, world)
    for mesh, relative in meshes:  # where it is on the character at the start, as in the scene
        mesh.matrix_world = (Matrix.Identity(4) if where == 'BONE' else world[0]) @ relative
    for pb in copy.pose.bones:
        clip_data.write_bone_keys(bag, pb, frames, bases[pb.name], location=True, scale=True)
    animation = copy.animation_data_create()
    if fmt == 'FBX':  # one NLA strip: the FBX exporter names the take after it and starts it at 0
        clip_data.new_strip(animation.nla_tracks.new(), name, action, frames[0])
    else:
        animation.action = action
        if hasattr(animation, "action_slot"):
            animation.action_slot = slot
    return copy, exported


def _write(path, fmt, name, crowd_names=None):
    """Run the exporter; ``crowd_names``: a crowd's animations, one NLA track each (glTF), or (FBX) the
    members' active actions in the one take of the scene, named ``name``."""
    if fmt == 'GLTF':
        result = bpy.ops.export_scene.gltf(
            filepath=path,
            export_format='GLB',
            use_selection=True,
            export_yup=True,
            export_apply=False,
            export_animations=True,
            export_animation_mode='NLA_TRACKS' if crowd_names else 'ACTIVE_ACTIONS',
            export_nla_strips_merged_animation_name=name,
            export_force_sampling=True,
            export_frame_range=False,
            export_anim_slide_to_zero=True,
            export_optimize_animation_size=True,
            export_leaf_bone=False,
            export_bake_animation=False,
        )
    else:
        result = bpy.ops.export_scene.fbx(
            filepath=path,
            use_selection=True,
            object_types={'ARMATURE', 'MESH'},
            bake_anim=True,
            bake_anim_use_all_bones=True,
            bake_anim_use_nla_strips=not crowd_names,
            bake_anim_use_all_actions=False,
            bake_anim_force_startend_keying=True,
            bake_anim_simplify_factor=export_formats.FBX_SIMPLIFY,
            **export_formats.FBX_OPTIONS,
        )
    if result != {'FINISHED'}:
        raise ExportError(f"the {fmt} exporter did not finish ({result})")
    if fmt == 'GLTF':
        try:
            export_formats.tidy_glb_animations(path, crowd_names or [name])
        except ValueError as error:
            raise ExportError(f"the glTF exporter wrote something unexpected: {error}") from error


def _check_top_node(armature, label):
    """An engine takes the top node's transform as the root motion: scale 1 and a heading only."""
    rotation = armature.matrix_basis.to_euler('XYZ')  # the bake keeps the character unparented
    if max(abs(s - 1.0) for s in armature.matrix_basis.to_scale()) > 1e-6:
        raise ExportError(
            f"\"{armature.name}\" is scaled ({armature.matrix_basis.to_scale().x:g}); {label} expects scale 1 "
            "on the top node, which carries the motion for it: export with Root Motion set to Bone (the "
            "motion and the scale then go on a root bone, the top node left at scale 1), or import the "
            "rig and its takes at scale 1. Applying the scale (Ctrl+A) would not rescale the clips' keys"
        )
    if abs(rotation.x) > 1e-6 or abs(rotation.y) > 1e-6:
        raise ExportError(
            f"\"{armature.name}\" is rotated about X or Y; {label} expects no rotation on "
            "the top node but its heading: apply that rotation (Ctrl+A) and bake again"
        )


def export_character(context, filepath, file_format="", target='GENERIC', root_motion='TARGET', animation_name=""):
    """Write the baked result for ``target``; raises ExportError with what to change.

    ``file_format`` "" takes the target's; ``root_motion`` 'TARGET' takes the target's place for it,
    'OBJECT' keys it on the armature node, 'BONE' on a root bone above the hips (one named "root" is
    added in the file where the rig has none). Returns (path, animation name).
    """
    scene = context.scene
    settings = scene.motion_planner
    armature = settings.character
    if target not in export_formats.TARGETS:
        raise ExportError(f"unknown target {target!r}; use one of {', '.join(export_formats.TARGETS)}")
    spec = export_formats.TARGETS[target]
    label = next(text for key, text, _ in EXPORT_TARGETS if key == target)
    fmt = file_format or spec.format
    where = spec.root_motion if root_motion == 'TARGET' else root_motion
    if armature is None:
        raise ExportError("set the character first")
    if not has_bake(armature):
        raise ExportError("nothing is baked yet: press Bake to Timeline first")
    try:  # a bone renamed since the bake is keyed under its old name: it would stand still in the file
        check_character_bones(settings)
    except SceneError as error:
        raise ExportError(f"{error}; then bake again") from None
    if target != 'GENERIC' and where == 'OBJECT':
        _check_top_node(armature, label)
    path = _file_to_write(context, filepath, fmt)
    name = export_formats.animation_name(armature.name, scene.name, animation_name or settings.export_animation_name)
    frames = _baked_frames(armature)

    view_layer = context.view_layer
    stage = _Stage()
    stage.keep_selection(view_layer)
    try:
        # Unreal leaves out a node named "Armature"; with the motion on that node it must stay
        node_name = spec.armature_node if where == 'BONE' else ""
        copy, meshes = _stage_character(context, stage, armature, fmt, where, node_name, name, frames)
        for obj in view_layer.objects:
            obj.select_set(False)
        for obj in [copy] + meshes:
            obj.select_set(True)
        view_layer.objects.active = copy
        _write(path, fmt, name)
    finally:
        view_layer.objects.active = None
        stage.close()
    return path, name


def export_crowd(context, filepath, file_format="", target='GENERIC', root_motion='TARGET'):
    """Write every baked crowd member into one file on the shared clock (all start at the scene's start
    frame): glTF with an animation ``<member>_<scene>`` per member; FBX with one take ``<crowd>_<scene>`` in
    which each member's nodes carry its own curves (FBX takes are whole-scene: a take per member would
    repeat every member in each, N x N curves). Raises ExportError. Returns (path, animation names, members)."""
    scene = context.scene
    settings = scene.motion_planner
    if target not in export_formats.TARGETS:
        raise ExportError(f"unknown target {target!r}; use one of {', '.join(export_formats.TARGETS)}")
    spec = export_formats.TARGETS[target]
    fmt = file_format or spec.format
    where = spec.root_motion if root_motion == 'TARGET' else root_motion
    members = baked_members(settings)
    if not members:
        raise ExportError("no crowd member is baked yet: press Bake Crowd first")
    if target != 'GENERIC' and where == 'OBJECT':
        label = next(text for key, text, _ in EXPORT_TARGETS if key == target)
        for armature in members:
            _check_top_node(armature, label)
    path = _file_to_write(context, filepath, fmt)
    frames = {a.name: _baked_frames(a) for a in members}
    everything = sorted({f for fs in frames.values() for f in fs})
    sampled = _sample_many(scene, members, everything)
    names = [export_formats.animation_name(a.name, scene.name) for a in members]
    take = export_formats.animation_name(settings.crowd.name, scene.name)

    view_layer = context.view_layer
    stage = _Stage()
    stage.keep_selection(view_layer)
    try:
        staged = []
        # FBX: the scene's take keeps the frames' own times, so the copies are keyed from frame 0 (time 0 at
        # the first baked frame, as the character's take, which the exporter starts at 0 itself)
        shift = everything[0] if fmt == 'FBX' else 0
        for armature, name in zip(members, names):  # (the copy borrows the member's name while exporting)
            own_frames = [f - shift for f in frames[armature.name]]
            count = len(own_frames)  # every bake starts at the scene's start frame
            world, bases = sampled[armature.name]
            copy, meshes = _stage_character(
                context,
                stage,
                armature,
                fmt,
                where,
                "",
                name,
                own_frames,
                (world[:count], {b: v[:count] for b, v in bases.items()}),
            )
            animation = copy.animation_data
            if fmt == 'GLTF':  # one NLA track per member: the glTF exporter makes each its own animation
                action, animation.action = animation.action, None
                track = animation.nla_tracks.new()
                track.name = name
                clip_data.new_strip(track, name, action, own_frames[0])
            else:  # one take for all: a take per member would hold every member (the exporter bakes them all)
                action = animation.nla_tracks[0].strips[0].action
                animation.nla_tracks.remove(animation.nla_tracks[0])
                animation.action = action
                if hasattr(animation, "action_slot"):
                    animation.action_slot = clip_data.object_slot(action)
            staged += [copy] + meshes
        for obj in view_layer.objects:
            obj.select_set(False)
        for obj in staged:
            obj.select_set(True)
        view_layer.objects.active = staged[0]
        if fmt == 'FBX':  # the scene's take spans the scene's range and bears its name
            kept = scene.name, scene.frame_start, scene.frame_end
            stage.later(
                lambda: (
                    setattr(scene, "name", kept[0]),
                    setattr(scene, "frame_start", kept[1]),
                    setattr(scene, "frame_end", kept[2]),
                )
            )
            scene.frame_start, scene.frame_end = 0, everything[-1] - shift
            scene.name = take
            names = [take]
        _write(path, fmt, names[0], names)
    finally:
        view_layer.objects.active = None
        stage.close()
    return path, names, len(members)
