"""Clip preparation on real CMU mocap (../shared/mocap, figures from its PROVENANCE.md)."""

import json
import math

import numpy as np
import pytest
from mocap import bone_heads, import_bvh, play

pytestmark = pytest.mark.blender

FPS = 120.0005  # the CMU files' Frame Time .0083333


def add(bpy, action, kind, **options):
    result = bpy.ops.motion_planner.add_motion(action=action.name, kind=kind, source_fps=FPS, **options)
    assert result == {'FINISHED'}
    return bpy.context.scene.motion_planner.motions[-1]


@pytest.fixture
def character(blender):
    """A scene whose character is the armature of a CMU take; returns a function to import more takes."""
    bpy = blender

    def load(name):
        armature, action = import_bvh(bpy, name)
        if bpy.context.scene.motion_planner.character is None:
            bpy.context.scene.motion_planner.character = armature
        return armature, action

    return load


def root_of(item):
    return json.loads(item.root_json)


@pytest.mark.parametrize(
    "take, kind, measured",
    [
        ("cmu_07_06_walk.bvh", 'WALK', 1.238),
        ("cmu_06_01_walk.bvh", 'WALK', 1.038),
        ("cmu_09_11_run.bvh", 'RUN', 3.496),
    ],
)
def test_speed_and_cycle_of_walks_and_runs(blender, character, take, kind, measured):
    armature, action = character(take)
    item = add(blender, action, kind)
    root = root_of(item)
    speed = math.hypot(root["forward"][-1], root["left"][-1]) / item.duration
    assert speed == pytest.approx(measured, rel=0.10)
    assert abs(root["left"][-1]) < 0.1 * root["forward"][-1], "the clip goes forward along its start heading"
    if kind == 'WALK':
        assert 1.1 <= item.duration <= 1.3, f"a gait cycle, found {item.frame_start:g}-{item.frame_end:g}"
    assert item.inplace_action is not None and item.inplace_action != action
    assert item.root_bone == "Hips"
    assert armature.animation_data.action is None, "the take must not override the NLA later"
    assert action.use_fake_user


def test_user_action_is_left_untouched(blender, character):
    armature, action = character("cmu_07_06_walk.bvh")
    before = {
        (fc.data_path, fc.array_index): [tuple(k.co) for k in fc.keyframe_points]
        for fc in action.layers[0].strips[0].channelbags[0].fcurves
    }
    add(blender, action, 'WALK')
    after = {
        (fc.data_path, fc.array_index): [tuple(k.co) for k in fc.keyframe_points]
        for fc in action.layers[0].strips[0].channelbags[0].fcurves
    }
    assert before == after


# Airborne frames from PROVENANCE.md (both toes more than 4 cm above their standing height).
JUMPS = [
    (229, 271),
    (430, 466),
    (597, 639),
    (785, 832),
    (1289, 1334),
    (1550, 1591),
    (1779, 1824),
    (2217, 2259),
    (2433, 2479),
    (2634, 2680),
]


def test_each_forward_jump_cut_by_frame_range_finds_its_flight(blender, character):
    armature, action = character("cmu_01_01_forward_jumps_turnaround.bvh")
    for a, b in JUMPS:
        item = add(blender, action, 'JUMP', frame_start=a - 60, frame_end=b + 60)
        start = item.frame_start
        lift_off, touch_down = start + item.flight_start * FPS, start + item.flight_end * FPS
        assert abs(lift_off - a) <= 3 and abs(touch_down - b) <= 3, (a, b, lift_off, touch_down)
        # airborne: both feet above the clearance, inside the flight
        t0, t1 = start + item.airborne_start * FPS, start + item.airborne_end * FPS
        assert a - 1 <= t0 < t1 <= b + 1 and t0 - a <= 8 and b - t1 <= 8, (a, b, t0, t1)
        assert 0.05 <= item.clearance <= 0.2


def test_u_turn_heading_change(blender, character):
    armature, action = character("cmu_09_12_navigate_walk_uturn.bvh")
    item = add(blender, action, 'TURN', frame_start=2, frame_end=850)
    turn = root_of(item)["turn"][-1]
    assert turn == pytest.approx(200.0, abs=10.0)


def _object_matrix(x, y, heading, yaw0=-90.0):
    a = math.radians(heading - yaw0)
    m = np.eye(4)
    m[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
    m[:2, 3] = x, y
    return m


def test_inplace_copy_and_replay_reproduce_the_take(blender, character):
    bpy = blender
    armature, action = character("cmu_07_06_walk.bvh")
    item = add(bpy, action, 'WALK')
    frames = np.arange(item.frame_start, item.frame_end + 1, 7)
    armature.animation_data.action = action  # add_motion unassigned the take; evaluate it as imported
    original = bone_heads(bpy, armature, frames)

    armature.animation_data.action = item.inplace_action
    hips = armature.pose.bones.find("Hips")
    inplace = bone_heads(bpy, armature, frames)
    assert np.abs(inplace[:, hips, :2]).max() < 0.01, "the hips stay above the object's origin"

    root = root_of(item)
    x0, y0 = root["start_position"]
    h0 = math.radians(root["start_heading"])
    times = np.asarray(root["times"])
    replayed = []
    for frame in frames:
        t = (frame - item.frame_start) / item.source_fps
        f, l, turn = (np.interp(t, times, root[key]) for key in ("forward", "left", "turn"))
        x = x0 + math.cos(h0) * f - math.sin(h0) * l
        y = y0 + math.sin(h0) * f + math.cos(h0) * l
        armature.matrix_world = _object_matrix(x, y, root["start_heading"] + turn).T.tolist()
        bpy.context.view_layer.update()
        replayed.append(bone_heads(bpy, armature, [frame])[0])
    replayed = np.array(replayed)
    drift = item.height_slope * (frames - item.frame_start) / item.source_fps
    replayed[:, :, 2] += drift[:, None]
    assert np.abs(replayed - original).max() < 0.01


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(kind='WALK', frame_start=2, frame_end=150), "hardly travels"),
        (dict(kind='JUMP', frame_start=5000, frame_end=5100), "outside the action"),
    ],
)
def test_bad_takes_are_refused_with_a_reason(blender, character, change, message):
    bpy = blender
    armature, action = character("cmu_01_01_forward_jumps_turnaround.bvh")
    actions_before = set(bpy.data.actions)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.motion_planner.add_motion(action=action.name, source_fps=FPS, **change)
    assert len(bpy.context.scene.motion_planner.motions) == 0
    assert set(bpy.data.actions) == actions_before


def test_empty_action_and_other_skeleton_are_refused(blender, character):
    bpy = blender
    character("cmu_09_11_run.bvh")
    empty = bpy.data.actions.new("Empty")
    with pytest.raises(RuntimeError, match="no keyframes"):
        bpy.ops.motion_planner.add_motion(action=empty.name, kind='WALK')
    _, daz_action = import_bvh(bpy, "cmu_13_11_standing_long_jump_dazskel.bvh", scale=0.01)
    with pytest.raises(RuntimeError, match="another skeleton"):
        bpy.ops.motion_planner.add_motion(action=daz_action.name, kind='JUMP')
    assert len(bpy.context.scene.motion_planner.motions) == 0


def test_takes_at_the_wrong_scale_are_refused_naming_the_importers_scale(blender):
    bpy = blender
    armature, action = import_bvh(bpy, "cmu_07_06_walk.bvh", scale=1.0)  # CMU units read as metres
    bpy.context.scene.motion_planner.character = armature
    actions = set(bpy.data.actions)
    with pytest.raises(RuntimeError, match="23.* m tall.*BVH importer's Scale option"):
        bpy.ops.motion_planner.add_motion(action=action.name, kind='WALK', source_fps=FPS)
    assert len(bpy.context.scene.motion_planner.motions) == 0 and set(bpy.data.actions) == actions


def test_root_speeds_no_human_has_are_refused(blender, character):
    bpy = blender
    _, action = character("cmu_07_06_walk.bvh")
    with pytest.raises(RuntimeError, match=r"moves its root at 2[01]\.\d m/s, outside the 0.05-15 m/s.*Scale option"):
        bpy.ops.motion_planner.add_motion(action=action.name, kind='WALK', source_fps=2000.0)
    assert len(bpy.context.scene.motion_planner.motions) == 0


def test_source_fps_left_at_zero_reads_the_scene_rate_with_a_warning(blender, character, capfd):
    bpy = blender
    _, action = character("cmu_07_06_walk.bvh")
    assert bpy.ops.motion_planner.add_motion(action=action.name, kind='WALK') == {'FINISHED'}
    assert bpy.context.scene.motion_planner.motions[-1].source_fps == 24.0
    assert "scene's 24 fps" in capfd.readouterr().out


def test_a_cycle_not_found_at_the_scene_rate_names_source_fps(blender, character):
    """A 120 fps take read at a 30 fps scene's rate is four times slower: its steps are too far apart
    for a gait cycle, and the message says where the rate comes from."""
    bpy = blender
    bpy.context.scene.render.fps = 30
    _, action = character("cmu_06_01_walk.bvh")
    with pytest.raises(RuntimeError, match="no gait cycle found.*Source FPS is 0.*30 fps.*set Source FPS"):
        bpy.ops.motion_planner.add_motion(action=action.name, kind='WALK')


def test_automatic_radius_comes_from_the_posed_body_not_the_rest_pose(blender, character, tmp_path):
    """The CMU rest pose is a T-pose, arms out along X: 0.8 m from the root, where the walking body
    reaches some 0.3 m."""
    bpy = blender
    armature, action = character("cmu_07_06_walk.bvh")
    item = add(bpy, action, 'WALK')
    rest_reach = max(math.hypot(p.x, p.y) for b in armature.data.bones for p in (b.head_local, b.tail_local))
    play(armature, action)
    heads = bone_heads(bpy, armature, np.arange(item.frame_start, item.frame_end + 1, 4))
    hips = heads[:, list(armature.pose.bones.keys()).index(item.root_bone)]
    measured = np.percentile(np.hypot(*(heads[..., :2] - hips[:, None, :2]).transpose(2, 0, 1)), 90)
    assert rest_reach > 0.7
    assert item.body_radius == pytest.approx(measured, abs=0.01) and 0.15 < item.body_radius < 0.45
    scene = bpy.context.scene
    scene.motion_planner.character_radius = 0.0
    assert bpy.ops.motion_planner.default_graph() == {'FINISHED'}
    scene.cursor.location = (0.0, -5.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    assert json.loads(path.read_text())["character"]["radius"] == pytest.approx(item.body_radius, abs=1e-6)


def test_the_automatic_range_leaves_out_the_reference_pose_and_the_snap_out_of_it(blender):
    """13_11 (retargeted to a Daz skeleton) starts in a T-pose and eases out of it over five frames,
    joints jumping 10-17 cm a frame where the jump itself moves them 1-2 cm: the range starts after."""
    bpy = blender
    armature, action = import_bvh(bpy, "cmu_13_11_standing_long_jump_dazskel.bvh", scale=0.01)
    bpy.context.scene.motion_planner.character = armature
    jump = add(bpy, action, 'JUMP')
    first = int(round(jump.frame_start))
    heads = bone_heads(bpy, armature, list(range(first, first + 4)))
    steps = np.sqrt(np.mean(np.sum(np.diff(heads, axis=0) ** 2, axis=-1), axis=-1))
    assert first >= 6 and steps.max() < 0.03


def test_a_range_that_starts_in_the_reference_pose_is_added_with_a_warning(blender, capfd):
    """PROVENANCE's standing range of 13_11, 2-95, begins in the ease out of its T-pose."""
    bpy = blender
    armature, action = import_bvh(bpy, "cmu_13_11_standing_long_jump_dazskel.bvh", scale=0.01)
    bpy.context.scene.motion_planner.character = armature
    capfd.readouterr()
    add(bpy, action, 'IDLE', frame_start=2, frame_end=95)
    out = capfd.readouterr().out
    assert "are its reference pose and the snap out of it" in out and "start the range at" in out
    add(bpy, action, 'IDLE', frame_start=12, frame_end=95)
    assert "reference pose" not in capfd.readouterr().out


def test_an_idle_whose_arms_sway_takes_the_lowest_bone_above_both_feet_as_its_root(blender):
    """Root and pelvis still, the spine swaying the forearm 6 cm: the forearm is the top-most bone that
    moves, but not above the feet; the pelvis is taken. A walk moving its root takes the root."""
    import sys

    import blender_env

    library = sys.modules[f"{blender_env.module_name()}.scene.motion_library"]
    names = ["root", "pelvis", "thigh_l", "foot_l", "thigh_r", "foot_r", "spine", "upperarm_l", "lowerarm_l"]
    parents = [-1, 0, 1, 2, 1, 4, 1, 6, 7]
    pose = np.tile(np.eye(4), (len(names), 20, 1, 1))
    pose[8, :, 0, 3] = 0.06 * np.sin(np.linspace(0, 6, 20))  # the forearm sways
    feet = ["foot_l", "foot_r"]
    assert library.find_root_bone(names, parents, pose, feet) == "pelvis"
    pose[0, :, 1, 3] = np.linspace(0.0, 1.2, 20)  # a walk carrying its motion on the root
    assert library.find_root_bone(names, parents, pose, feet) == "root"
    pose[0, :, 1, 3] = 0.0
    assert library.find_root_bone(names, parents, pose) == "lowerarm_l"  # feet unknown: the old rule
    still = np.tile(np.eye(4), (len(names), 20, 1, 1))
    assert library.find_root_bone(names, parents, still) == "root"  # nothing moves: the parentless bone


def test_a_take_that_starts_fast_and_then_stands_keeps_its_first_frames(blender):
    """Three seconds of motion, then standing: its fast first steps are its motion, not a reference pose
    (they are no faster than its other moving steps), so the automatic range keeps them."""
    import sys

    import blender_env

    library = sys.modules[f"{blender_env.module_name()}.scene.motion_library"]
    rng = np.random.default_rng(1)
    joints = np.zeros((100, 20, 3))
    joints[:30, :, 0] = np.arange(30)[:, None] * 0.1
    joints[30:, :, 0] = 2.9
    joints[30:] += rng.normal(0.0, 0.0005, (70, 20, 3))
    assert library.leading_reference_frames(joints) == 0
    joints[0] += 0.5  # a reference pose before it
    assert library.leading_reference_frames(joints) == 1


def test_an_idle_that_travels_is_added_with_a_warning(blender, character, capfd):
    """Subject 7's take only walks: its first frames, registered as an idle, travel 1.2 m/s."""
    bpy = blender
    _, action = character("cmu_07_06_walk.bvh")
    capfd.readouterr()
    add(bpy, action, 'IDLE', frame_start=2, frame_end=60)
    out = capfd.readouterr().out
    assert "an idle should stand" in out and "travels 1.2" in out


def test_a_take_made_on_a_body_of_other_proportions_is_added_with_a_warning(blender, character, capfd):
    """Subject 7's walk on subject 9's rig (the same bone names): its steps do not fit; subject 9's own
    walk, imported on an armature of its own, does."""
    bpy = blender
    character("cmu_09_11_run.bvh")
    walk_7, action_7 = character("cmu_07_06_walk.bvh")
    _, action_9 = character("cmu_09_12_navigate_walk_uturn.bvh")
    capfd.readouterr()
    add(bpy, action_9, 'WALK', frame_start=2, frame_end=180)
    assert "will not fit" not in capfd.readouterr().out
    add(bpy, action_7, 'WALK')
    out = capfd.readouterr().out
    assert f"plays on \"{walk_7.name}\", whose legs are 6% shorter" in out and "will not fit this body" in out
