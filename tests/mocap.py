"""Helpers for tests on the CMU clips in ../shared/mocap (see PROVENANCE.md there)."""

import os

import numpy as np
import pytest
from paths import MOCAP_DIR

CMU_SCALE = 0.056444


def mocap_path(name):
    """The path of a shared clip; skips the test where the clips are missing, except in CI."""
    path = MOCAP_DIR / name
    if not path.is_file():
        reason = (
            f"CMU clip {name} not found in {MOCAP_DIR}: put ../shared/mocap beside the clone "
            "or point MOTION_PLANNER_MOCAP at a folder with the clips"
        )
        if os.environ.get("CI") == "true":
            pytest.fail(reason)
        pytest.skip(reason)
    return path


def import_bvh(bpy, name, scale=CMU_SCALE):
    """Import a shared BVH take; returns (armature object, action)."""
    path = mocap_path(name)
    before = set(bpy.data.objects)
    result = bpy.ops.import_anim.bvh(
        filepath=str(path), global_scale=scale, update_scene_fps=False, update_scene_duration=False
    )
    assert result == {'FINISHED'}
    (armature,) = [o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE']
    return armature, armature.animation_data.action


def bone_heads(bpy, armature, frames):
    """World positions (F, B, 3) of every bone head as Blender evaluates them."""
    scene = bpy.context.scene
    out = []
    for frame in frames:
        scene.frame_set(int(frame))
        world = np.array(armature.matrix_world)
        out.append([(world @ np.r_[np.array(pb.head), 1.0])[:3] for pb in armature.pose.bones])
    return np.array(out)


def play(armature, action):
    """Make ``action`` the armature's active action, in its slot."""
    armature.animation_data_create().action = action
    if hasattr(armature.animation_data, "action_slot"):
        armature.animation_data.action_slot = action.slots[0]
