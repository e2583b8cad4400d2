# SPDX-License-Identifier: GPL-3.0-or-later
"""What the add-on owns in a scene, by name: the plan previews and their materials, the bake's NLA
tracks and actions and the character's transform from before a bake; and their removal, which
touches nothing else. Every other module finds these objects through the names here."""

import bpy
from mathutils import Matrix

PREVIEW_COLLECTION = "Motion Planner Preview"
PREVIEW_PREFIX = "MP Preview"
CORRIDOR_PREVIEW = "MP Preview Corridor"
CROWD_PREVIEW_COLLECTION = "Motion Planner Crowd Preview"
CROWD_PREVIEW_PREFIX = "MP Crowd Preview"


def remove_preview(scene):
    """Delete the preview collection with everything in it and the materials only it used (all ours)."""
    _remove_collection(PREVIEW_COLLECTION, PREVIEW_PREFIX)


def _remove_collection(name, prefix):
    """Delete our collection ``name``, its objects, their data and the ``prefix`` materials left unused."""
    collection = bpy.data.collections.get(name)
    if collection is None:
        return
    materials = set()
    for obj in list(collection.objects):
        data = obj.data
        if data is not None:
            materials.update(m for m in data.materials if m is not None)
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            (bpy.data.curves if isinstance(data, bpy.types.Curve) else bpy.data.meshes).remove(data)
    bpy.data.collections.remove(collection)
    for material in materials:
        if material.users == 0 and material.name.startswith(prefix):
            bpy.data.materials.remove(material)


def colour_material(name, rgba):
    """A material of one colour in the viewport and in renders (its Principled BSDF's base colour)."""
    material = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    material.diffuse_color = rgba
    if material.node_tree is None:
        material.use_nodes = True
    for node in material.node_tree.nodes:
        if node.type == 'BSDF_PRINCIPLED':
            node.inputs["Base Color"].default_value = rgba
    return material


def remove_crowd_preview():
    """Delete the crowd's preview collection with its curves and their materials (all of it is ours)."""
    _remove_collection(CROWD_PREVIEW_COLLECTION, CROWD_PREVIEW_PREFIX)


BAKE_PREFIX = "MP Bake"
TRACK_NAMES = (f"{BAKE_PREFIX} A", f"{BAKE_PREFIX} B")
ROOT_TRACK = f"{BAKE_PREFIX} Root"
POSE_TRACK = f"{BAKE_PREFIX} Pose"
PRE_BAKE_KEY = "motion_planner_pre_bake"  # the character's own transform before a bake, kept on the object


def root_action_name(armature):
    return f"{BAKE_PREFIX} Root {armature.name}"


def pose_action_name(armature):
    return f"{BAKE_PREFIX} Pose {armature.name}"


def clear_bake(armature):
    """Remove our NLA tracks and actions from the character and put it back where it stood before the
    bake (not wherever the current frame, or the plan's first turn, had put it); nothing else."""
    animation = armature.animation_data
    ours = [t for t in animation.nla_tracks if t.name.startswith(BAKE_PREFIX)] if animation is not None else []
    actions = {strip.action for track in ours for strip in track.strips if strip.action is not None}
    for track in ours:
        animation.nla_tracks.remove(track)
    actions |= {bpy.data.actions.get(name) for name in (root_action_name(armature), pose_action_name(armature))}
    for action in actions - {None}:
        if action.name.startswith(BAKE_PREFIX):
            bpy.data.actions.remove(action)
    basis = pre_bake_basis(armature)
    if basis is not None:
        armature.matrix_basis = basis
        del armature[PRE_BAKE_KEY]


def pre_bake_basis(armature):
    """The character's own ``matrix_basis`` from before a bake, or None where there is no bake."""
    saved = armature.get(PRE_BAKE_KEY)
    return None if saved is None else Matrix([list(saved[i : i + 4]) for i in range(0, 16, 4)])


PRE_BAKE_FRAME_END = "motion_planner_pre_bake_frame_end"  # the scene's own end frame, kept on the scene


def set_baked_frame_end(scene, frame_end):
    """Let the scene's range end where the bake does, keeping the scene's own end for Clear (the first
    bake's: a re-bake does not take the previous bake's end for the user's)."""
    if PRE_BAKE_FRAME_END not in scene:
        scene[PRE_BAKE_FRAME_END] = scene.frame_end
    scene.frame_end = frame_end


def restore_frame_end(scene):
    """Put back the scene's own end frame from before the first bake, once nothing is baked."""
    if PRE_BAKE_FRAME_END in scene:
        scene.frame_end = int(scene[PRE_BAKE_FRAME_END])
        del scene[PRE_BAKE_FRAME_END]
