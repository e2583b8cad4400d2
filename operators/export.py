# SPDX-License-Identifier: GPL-3.0-or-later
"""Export the baked character as one animation (FBX or glTF binary) that a game engine takes as is.

The NLA strips and root-motion track are flattened into a single action first: game engines expect
one clip, and glTF's NLA-track export loses strip placement. The scene is restored afterwards.
"""

import os

import bpy
import numpy as np
from bpy.props import EnumProperty, StringProperty
from bpy_extras import anim_utils

from . import clip_data
from .bake import BAKE_PREFIX, ROOT_TRACK


class ExportError(ValueError):
    pass


def root_bone_of(armature, settings):
    """The parentless bone above the motions' root bone (the hips), where the armature has one."""
    names = {m.root_bone for m in settings.motions if m.root_bone}
    for name in names:
        bone = armature.data.bones.get(name)
        while bone is not None and bone.parent is not None:
            bone = bone.parent
        if bone is not None and bone.name not in names:
            return bone
    return None


def _move_root_motion_to_bone(context, armature, action, bone, frames):
    """Key the object's motion on ``bone`` instead, relative to the object's pose at the first frame."""
    scene = context.scene
    current = scene.frame_current
    try:
        poses = []
        for frame in frames:
            scene.frame_set(frame)
            poses.append(armature.matrix_basis.copy())
    finally:
        scene.frame_set(current)
    rest = bone.matrix_local
    start = poses[0].inverted()
    bases = [np.array(rest.inverted() @ start @ pose @ rest) for pose in poses]
    bag = clip_data.channelbag(action, clip_data.object_slot(action))
    for fcurve in bag.fcurves:  # the object stands still at its start pose
        if fcurve.data_path in ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle", "scale"):
            value = fcurve.evaluate(frames[0])
            clip_data.write_curve(bag, fcurve.data_path, fcurve.array_index, [frames[0], frames[-1]], [value] * 2)
    clip_data.write_bone_keys(bag, armature.pose.bones[bone.name], frames, bases)


def _baked(armature):
    animation = armature.animation_data
    return animation is not None and any(t.name == ROOT_TRACK for t in animation.nla_tracks)


def export_character(context, filepath, file_format, root_motion='OBJECT'):
    """Write the baked result; raises ExportError with what to change.

    ``root_motion``: 'OBJECT' keys it on the armature object; 'BONE' on the root bone above the hips
    (Unreal-style root motion), the object then standing still at its start pose.
    """
    scene = context.scene
    armature = scene.motion_planner.character
    if armature is None:
        raise ExportError("set the character first")
    if not _baked(armature):
        raise ExportError("nothing is baked yet: press Bake to Timeline first")
    if not filepath:
        raise ExportError("choose a file to export to")
    root = None
    if root_motion == 'BONE':
        root = root_bone_of(armature, scene.motion_planner)
        if root is None:
            raise ExportError(f"\"{armature.name}\" has no root bone above the hips to carry the root motion; "
                              "export it on the object instead")
    path = bpy.path.abspath(filepath)
    directory = os.path.dirname(path) or "."
    if not os.path.isdir(directory):
        raise ExportError(f"the folder {directory} does not exist")
    animation = armature.animation_data
    muted = {track.name: track.mute for track in animation.nla_tracks}
    selected = [obj for obj in context.view_layer.objects if obj.select_get()]
    active = context.view_layer.objects.active
    flat = None
    try:
        options = anim_utils.BakeOptions(
            only_selected=False, do_pose=True, do_object=True, do_visual_keying=True, do_constraint_clear=False,
            do_parents_clear=False, do_clean=False, do_location=True, do_rotation=True, do_scale=True,
            do_bbone=False, do_custom_props=False)
        flat = anim_utils.bake_action(armature, action=None, frames=range(scene.frame_start, scene.frame_end + 1),
                                      bake_options=options)
        flat.name = f"{BAKE_PREFIX} {armature.name}"
        if root is not None:
            _move_root_motion_to_bone(context, armature, flat, root,
                                      list(range(scene.frame_start, scene.frame_end + 1)))
        for track in animation.nla_tracks:
            track.mute = True
        for obj in selected:
            obj.select_set(False)
        parts = [armature] + [child for child in armature.children_recursive if child.type == 'MESH']
        for obj in parts:
            obj.select_set(True)
        context.view_layer.objects.active = armature
        if file_format == 'GLTF':
            result = bpy.ops.export_scene.gltf(
                filepath=path, export_format='GLB', use_selection=True, export_animations=True,
                export_animation_mode='ACTIVE_ACTIONS', export_force_sampling=True, export_frame_range=True,
                export_apply=False)
        else:
            result = bpy.ops.export_scene.fbx(
                filepath=path, use_selection=True, object_types={'ARMATURE', 'MESH'}, bake_anim=True,
                bake_anim_use_all_bones=True, bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False,
                bake_anim_force_startend_keying=True, bake_anim_simplify_factor=0.0, add_leaf_bones=False)
        if result != {'FINISHED'}:
            raise ExportError(f"the {file_format} exporter did not finish ({result})")
    finally:
        if flat is not None:
            animation.action = None
            bpy.data.actions.remove(flat)
        for track in animation.nla_tracks:
            track.mute = muted.get(track.name, track.mute)
        for obj in context.view_layer.objects:
            obj.select_set(obj in selected)
        context.view_layer.objects.active = active
    return path


class MOTION_PLANNER_OT_export(bpy.types.Operator):
    """Export the baked character with the whole result as one animation"""

    bl_idname = "motion_planner.export"
    bl_label = "Export"
    bl_options = {'REGISTER'}

    filepath: StringProperty(subtype='FILE_PATH', default="")
    format: EnumProperty(name="Format", items=(('GLTF', "glTF Binary", "A .glb file"),
                                               ('FBX', "FBX", "An .fbx file")), default='GLTF')
    root_motion: EnumProperty(name="Root Motion", default='OBJECT', items=(
        ('OBJECT', "On the Object", "The armature object carries the root motion"),
        ('BONE', "On the Root Bone", "The root bone above the hips carries it (Unreal-style root motion)")))

    @classmethod
    def poll(cls, context):
        armature = context.scene.motion_planner.character
        if armature is None:
            cls.poll_message_set("Set the character first")
            return False
        if not _baked(armature):
            cls.poll_message_set("Bake to the timeline first")
            return False
        return True

    def execute(self, context):
        try:
            path = export_character(context, self.filepath, self.format, self.root_motion)
        except ExportError as error:
            self.report({'ERROR'}, f"Cannot export: {error}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Exported {path}")
        return {'FINISHED'}

    def invoke(self, context, event):
        if not self.filepath:
            extension = ".glb" if self.format == 'GLTF' else ".fbx"
            self.filepath = bpy.path.ensure_ext(bpy.path.display_name_sanitized(
                context.scene.motion_planner.character.name), extension)
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}


_classes = (MOTION_PLANNER_OT_export,)
register, unregister = bpy.utils.register_classes_factory(_classes)
