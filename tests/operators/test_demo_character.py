"""The built-in demo character: rig, skin, clips that obey their own contacts, and the default graph."""

import json
import math

import numpy as np
import pytest
from mocap import bone_heads, play

pytestmark = pytest.mark.blender


@pytest.fixture
def demo(blender):
    assert blender.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    return blender, blender.context.scene.motion_planner


def motion(settings, name):
    return next(m for m in settings.motions if m.name == name)


def test_rig_skin_library_and_graph(demo):
    bpy, settings = demo
    armature = settings.character
    bones = set(armature.data.bones.keys())
    for name in ("hips", "spine", "neck", "head"):
        assert name in bones
    for side in "LR":
        for part in ("upper_arm", "forearm", "hand", "thigh", "shin", "foot", "toe"):
            assert f"{part}.{side}" in bones
    (body,) = [o for o in bpy.data.objects if o.type == 'MESH' and o.parent == armature]
    assert body.modifiers[0].type == 'ARMATURE' and body.modifiers[0].object == armature
    assert {g.name for g in body.vertex_groups} == bones
    assert [m.name for m in settings.motions] == ["idle", "walk", "jog", "jump"]
    assert {(t.source, t.target) for t in settings.transitions} == {
        ("idle", "idle"),
        ("idle", "walk"),
        ("walk", "walk"),
        ("walk", "idle"),
        ("walk", "jog"),
        ("jog", "jog"),
        ("jog", "walk"),
        ("jog", "jump"),
        ("jump", "jog"),
        ("jump", "walk"),
    }
    walk = motion(settings, "walk")
    assert walk.speeds == "0.5 1 1.5" and walk.turn_mode == 'SPREAD' and walk.turn_step > 0
    assert settings.start_motion == "idle" and settings.forward_axis == '-Y'
    for item in settings.motions:
        assert item.inplace_action is not None and item.root_json


@pytest.mark.parametrize("name, speed", [("walk", 1.3), ("jog", 2.5)])
def test_locomotion_speeds(demo, name, speed):
    _, settings = demo
    item = motion(settings, name)
    root = json.loads(item.root_json)
    assert math.hypot(root["forward"][-1], root["left"][-1]) / item.duration == pytest.approx(speed, rel=0.05)
    assert abs(root["turn"][-1]) < 0.5


def test_running_jump_clears_half_a_metre_over_more_than_a_metre(demo):
    _, settings = demo
    jump = motion(settings, "jump")
    root = json.loads(jump.root_json)
    times = np.asarray(root["times"])
    travelled = np.interp(jump.airborne_end, times, root["forward"]) - np.interp(
        jump.airborne_start, times, root["forward"]
    )
    assert travelled >= 1.2
    assert jump.clearance >= 0.5


@pytest.mark.parametrize("name", ["walk", "jog", "jump", "idle"])
def test_planted_feet_stay_planted_while_the_root_moves(demo, name):
    bpy, settings = demo
    item = motion(settings, name)
    armature = settings.character
    play(armature, item.action)
    contacts = json.loads(item.contacts_json)
    frames = np.arange(item.frame_start, item.frame_end + 1)
    heads = bone_heads(bpy, armature, frames)
    names = list(armature.pose.bones.keys())
    checked = 0
    for foot, intervals in contacts.items():
        position = heads[:, names.index(foot)]
        for a, b in intervals:
            # the detector's first and last frames may be the foot just landing or lifting off
            inside = (frames > a) & (frames < b)
            if inside.sum() >= 3:
                drift = np.ptp(position[inside, :2], axis=0).max()
                assert drift < 0.005, f"{foot} slides {drift:.3f} m while planted in {name} frames {a}-{b}"
                checked += 1
    assert checked >= 1


@pytest.mark.parametrize("name", ["walk", "jog", "idle"])
def test_loops_join_without_a_pop(demo, name):
    bpy, settings = demo
    item = motion(settings, name)
    armature = settings.character
    play(armature, item.inplace_action)
    start, end = bone_heads(bpy, armature, [item.frame_start, item.frame_end])
    assert np.abs(end - start).max() < 0.01


def test_arms_swing_in_the_walk(demo):
    bpy, settings = demo
    item = motion(settings, "walk")
    armature = settings.character
    play(armature, item.inplace_action)
    frames = np.arange(item.frame_start, item.frame_end + 1)
    hand = bone_heads(bpy, armature, frames)[:, list(armature.pose.bones.keys()).index("hand.L")]
    assert np.ptp(hand[:, 1]) > 0.15  # forward is -Y: the hand swings back and forth


def test_second_setup_refuses_to_replace_the_library(demo):
    bpy, settings = demo
    objects = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="already has a motion library"):
        bpy.ops.motion_planner.setup_demo_character()
    assert len(bpy.data.objects) == objects and len(settings.motions) == 4


@pytest.mark.parametrize("name", ["walk", "jog", "jump", "idle"])
def test_no_bone_flips_in_the_clips(demo, name):
    """No bone turns by more than 90 degrees between frames (the forearms' roll used to flip by 180 whenever
    they pointed above horizontal), and consecutive quaternion keys stay in one hemisphere."""
    bpy, settings = demo
    item = motion(settings, name)
    armature = settings.character
    play(armature, item.action)
    scene = bpy.context.scene
    frames = np.arange(item.action.frame_range[0], item.action.frame_range[1] + 1)
    rotations = []
    for frame in frames:
        scene.frame_set(int(frame))
        rotations.append([np.array(b.matrix.to_3x3()) for b in armature.pose.bones])
    rotations = np.array(rotations)
    relative = np.einsum("fbji,fbjk->fbik", rotations[:-1], rotations[1:])
    turn = np.degrees(np.arccos(np.clip((np.trace(relative, axis1=-2, axis2=-1) - 1) / 2, -1, 1)))
    assert turn.max() < 90.0, f"{armature.pose.bones[int(turn.max(axis=0).argmax())].name} turns {turn.max():.0f} deg"
    from bpy_extras import anim_utils

    bag = anim_utils.action_get_channelbag_for_slot(item.action, item.action.slots[0])
    for bone in armature.pose.bones:
        curves = [bag.fcurves.find(f'pose.bones["{bone.name}"].rotation_quaternion', index=i) for i in range(4)]
        q = np.array([[k.co[1] for k in c.keyframe_points] for c in curves]).T
        assert (np.sum(q[1:] * q[:-1], axis=1) > 0).all(), bone.name


def test_a_scene_whose_unit_is_not_a_metre_gets_a_message_and_no_demo(blender):
    bpy = blender
    bpy.context.scene.unit_settings.scale_length = 0.01
    objects = set(bpy.data.objects)
    with pytest.raises(RuntimeError, match="built in metres and this scene's Unit Scale is 0.01"):
        bpy.ops.motion_planner.setup_demo_character()
    assert set(bpy.data.objects) == objects and not len(bpy.context.scene.motion_planner.motions)
    bpy.context.scene.unit_settings.scale_length = 1.0
