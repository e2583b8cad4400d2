"""Foot locking on a leg built in Blender: the chain it finds, the analytic two-bone IK (reach, knee side,
bone lengths, the pose Blender evaluates from its matrices), soft reach, and the hold over planted runs."""

import importlib
import math

import blender_env
import numpy as np
import pytest

pytestmark = pytest.mark.blender

# armature space, the character facing -Y: the knee bends forward (towards -Y)
BONES = [
    ("hips", (0.0, 0.0, 1.0), (0.0, 0.0, 1.1), None),
    ("thigh", (0.1, 0.0, 0.95), (0.1, -0.15, 0.55), "hips"),
    ("shin", (0.1, -0.15, 0.55), (0.1, 0.0, 0.12), "thigh"),
    ("foot", (0.1, 0.0, 0.12), (0.1, -0.12, 0.02), "shin"),
    ("toe", (0.1, -0.12, 0.02), (0.1, -0.2, 0.02), "foot"),
    ("tail", (0.0, 0.1, 1.0), (0.0, 0.3, 1.0), "hips"),
    ("tail_tip", (0.0, 0.3, 1.0), (0.0, 0.4, 1.0), "tail"),
]


@pytest.fixture
def leg(blender):
    """(bpy, the foot_lock module as Blender loaded it, an armature object with one bent leg)."""
    bpy = blender
    foot_lock = importlib.import_module(f"{blender_env.module_name()}.animation.foot_lock")
    data = bpy.data.armatures.new("Leg")
    armature = bpy.data.objects.new("Leg", data)
    bpy.context.scene.collection.objects.link(armature)
    bpy.context.view_layer.objects.active = armature
    armature.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    for name, head, tail, parent in BONES:
        bone = data.edit_bones.new(name)
        bone.head, bone.tail = head, tail
        if parent is not None:
            bone.parent = data.edit_bones[parent]
            bone.use_connect = parent != "hips"
    bpy.ops.object.mode_set(mode='OBJECT')
    return bpy, foot_lock, armature


def pose_matrices(armature):
    return {b.name: np.array(b.matrix, dtype=float) for b in armature.pose.bones}


def test_leg_chain_is_thigh_shin_foot_toe_or_none(leg):
    """A toe contact hangs below the foot; a foot contact (a rig without toes: Daz's lFoot under lShin,
    lThigh and a short lButtock) is the foot itself, the two long bones above it thigh and shin."""
    _, foot_lock, armature = leg
    assert foot_lock.leg_chain(armature, "toe") == ("thigh", "shin", "foot", "toe")
    assert foot_lock.leg_chain(armature, "foot") == ("thigh", "shin", "foot", "foot")
    assert foot_lock.leg_chain(armature, "tail_tip") is None  # only two bones above it
    assert foot_lock.leg_chain(armature, "no such bone") is None


def test_soft_reach_is_the_target_up_to_98_percent_then_eases_short_of_full_length(leg):
    _, foot_lock, _ = leg
    length = 0.88
    below = np.linspace(0.0, 0.98 * length, 50)
    assert [foot_lock.soft_reach(d, length) for d in below] == pytest.approx(below.tolist())
    beyond = np.linspace(0.98 * length, 1.5 * length, 400)
    reach = np.array([foot_lock.soft_reach(d, length) for d in beyond])
    assert (reach < length).all(), "the full length is never reached"
    assert (np.diff(reach) > 0).all(), "farther targets still reach farther"
    assert (reach <= beyond + 1e-15).all(), "never past the target"
    soft_start, h = 0.98 * length, 1e-7
    slope_in = (foot_lock.soft_reach(soft_start + h, length) - foot_lock.soft_reach(soft_start, length)) / h
    assert slope_in == pytest.approx(1.0, abs=1e-4), "no kink where the soft part begins"
    slope = np.diff(reach) / np.diff(beyond)
    assert (np.diff(slope) < 0).all() and slope[-1] < 1e-3  # ever slower
    assert foot_lock.soft_reach(1.1 * length, length) > 0.9995 * length  # it does come close


def test_soft_reach_stays_short_of_full_length_for_far_targets_too(leg):
    """Far targets (where ``1 - exp(-x)`` rounds to 1) still leave the leg short of straight, and farther
    never reaches less far."""
    _, foot_lock, _ = leg
    for length in (0.5, 0.882, 1.0, 1.7):
        assert foot_lock.soft_reach(2.0 * length, length) < length, length
        far = np.concatenate([np.linspace(1.0, 3.0, 2000), np.geomspace(3.0, 1e30, 2000)]) * length
        reach = np.array([foot_lock.soft_reach(d, length) for d in far])
        assert (reach < length).all() and (np.diff(reach) >= 0).all(), length
        assert reach[0] > 0.99 * length and reach[-1] > (1.0 - 1e-12) * length, "and it comes ever closer"
    # up to where the exponential hands over, it is the exponential (what the bake's reports were made with)
    length, x = 0.88, foot_lock.SOFT_TAIL
    soft_start = 0.98 * length
    assert foot_lock.soft_reach(soft_start + x * 0.02 * length, length) == pytest.approx(
        soft_start + 0.02 * length * (1.0 - math.exp(-x)), abs=1e-15
    )


def test_solve_leg_keeps_the_knee_bent_for_a_target_two_leg_lengths_away(leg):
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    hip = m["thigh"][:3, 3]
    length = np.linalg.norm(m["shin"][:3, 3] - hip) + np.linalg.norm(m["foot"][:3, 3] - m["shin"][:3, 3])
    target = hip + np.array([0.0, -0.2, -1.0]) / math.hypot(0.2, 1.0) * 2.0 * length
    thigh, shin, foot = foot_lock.solve_leg(m["thigh"], m["shin"], m["foot"], target)
    assert np.linalg.norm(foot[:3, 3] - hip) < length
    assert np.linalg.norm(np.cross(shin[:3, 3] - hip, foot[:3, 3] - hip)) > 1e-6, "the knee is off the line"


def random_targets(rng, hip, length, count, low=0.35, high=0.97):
    """Points in a cone of 50 degrees about straight down from the hip, at low..high of the leg's length."""
    direction = rng.normal(size=(count, 3))
    direction[:, 2] = -np.abs(direction[:, 2]) - 1.2
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    keep = direction[:, 2] < -math.cos(math.radians(50))
    return hip + direction[keep] * (rng.uniform(low, high, keep.sum()) * length)[:, None]


def test_solve_leg_reaches_reachable_targets_keeping_bone_lengths_knee_side_and_foot(leg):
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    hip, knee, ankle = m["thigh"][:3, 3], m["shin"][:3, 3], m["foot"][:3, 3]
    upper, lower = np.linalg.norm(knee - hip), np.linalg.norm(ankle - knee)
    line = (ankle - hip) / np.linalg.norm(ankle - hip)
    old_pole = (knee - hip) - np.dot(knee - hip, line) * line
    targets = random_targets(np.random.default_rng(3), hip, upper + lower, 300)
    assert len(targets) > 150
    for target in targets:
        thigh, shin, foot = foot_lock.solve_leg(m["thigh"], m["shin"], m["foot"], target)
        new_hip, new_knee, new_ankle = thigh[:3, 3], shin[:3, 3], foot[:3, 3]
        assert np.linalg.norm(new_ankle - target) < 1e-3
        assert np.allclose(new_hip, hip, atol=1e-12)
        assert np.linalg.norm(new_knee - new_hip) == pytest.approx(upper, abs=1e-9)
        assert np.linalg.norm(new_ankle - new_knee) == pytest.approx(lower, abs=1e-9)
        # each bone's Y axis runs along it (its tail is where the next bone starts), rotations stay rotations
        assert np.allclose(thigh[:3, 1] * upper, new_knee - new_hip, atol=1e-9)
        assert np.allclose(shin[:3, 1] * lower, new_ankle - new_knee, atol=1e-9)
        for matrix, old in ((thigh, m["thigh"]), (shin, m["shin"])):  # turned by a pure rotation
            assert np.allclose(matrix[:3, :3].T @ matrix[:3, :3], old[:3, :3].T @ old[:3, :3], atol=1e-9)
            assert np.linalg.det(matrix[:3, :3]) == pytest.approx(np.linalg.det(old[:3, :3]), abs=1e-9)
        assert np.array_equal(foot[:3, :3], m["foot"][:3, :3]), "the foot keeps its orientation"
        along = (target - hip) / np.linalg.norm(target - hip)
        new_pole = (new_knee - hip) - np.dot(new_knee - hip, along) * along
        assert np.dot(new_pole, old_pole) > 0, "the knee bends the way it did"
        assert np.linalg.norm(new_pole) > 1e-3, "the leg is bent, not straight"


def test_solve_leg_targets_out_of_reach_stop_short_of_a_straight_leg(leg):
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    hip = m["thigh"][:3, 3]
    length = np.linalg.norm(m["shin"][:3, 3] - hip) + np.linalg.norm(m["foot"][:3, 3] - m["shin"][:3, 3])
    for k in (0.99, 1.0, 1.05, 1.2, 1.5):
        target = hip + np.array([0.0, -0.2, -1.0]) / math.hypot(0.2, 1.0) * k * length
        thigh, shin, foot = foot_lock.solve_leg(m["thigh"], m["shin"], m["foot"], target)
        reach = np.linalg.norm(foot[:3, 3] - hip)
        assert reach == pytest.approx(foot_lock.soft_reach(k * length, length), abs=1e-9)
        assert 0.98 * length < reach < length
        # on the way to the target, and the knee off the hip-ankle line
        assert np.allclose(np.cross(foot[:3, 3] - hip, target - hip), 0.0, atol=1e-9)
        assert np.linalg.norm(np.cross(shin[:3, 3] - hip, foot[:3, 3] - hip)) > 0


def _bone_matrix(head, tail):
    """An armature-space bone matrix at ``head`` whose Y axis runs to ``tail``."""
    y = (tail - head) / np.linalg.norm(tail - head)
    x = np.cross(y, [0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.cross(y, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, np.cross(x, y), head
    return m


def test_solve_leg_bends_a_leg_the_clip_has_straight_no_more_than_the_clip(leg):
    """A clip's leg all but straight (its knee 0.1 mm off the line: no knee direction to speak of) with the
    ankle moved 6 mm: the knee stays where the clip has it, not swung out by the never-straight rule."""
    _, foot_lock, _ = leg
    hip, knee, ankle = np.zeros(3), np.array([0.0, 1e-4, -0.45]), np.array([0.0, 0.0, -0.9])
    thigh, shin, foot = _bone_matrix(hip, knee), _bone_matrix(knee, ankle), _bone_matrix(ankle, ankle + [0, 0.1, 0])
    for move in ([0.006, 0.0, 0.0], [0.0, 0.0, -0.006], [0.0, 0.004, -0.002]):  # none nearer the hip
        new_thigh, new_shin, new_foot = foot_lock.solve_leg(thigh, shin, foot, ankle + np.array(move))
        assert np.linalg.norm(new_shin[:3, 3] - knee) < 0.007, move  # as far as the ankle moved, not 5 cm
        assert np.linalg.norm(new_foot[:3, 3] - hip) <= np.linalg.norm(ankle - hip) + 1e-12, "no straighter"
    # lifting the foot must bend the knee: the way the clip's points, however slightly
    _, new_shin, _ = foot_lock.solve_leg(thigh, shin, foot, ankle + np.array([0.0, 0.0, 0.01]))
    assert new_shin[1, 3] > 0.05 and abs(new_shin[0, 3]) < 1e-9


def test_blender_evaluates_the_solved_leg_where_solve_leg_puts_it(leg):
    """The matrices are a pose Blender can hold: set on the pose bones, the connected shin, foot and toe
    land where solve_leg says (the toe carried rigidly by the foot)."""
    bpy, foot_lock, armature = leg
    m = pose_matrices(armature)
    target = m["foot"][:3, 3] + np.array([0.03, -0.12, 0.1])
    thigh, shin, foot = foot_lock.solve_leg(m["thigh"], m["shin"], m["foot"], target)
    toe = foot @ np.linalg.inv(m["foot"]) @ m["toe"]
    from mathutils import Matrix

    for name, matrix in (("thigh", thigh), ("shin", shin), ("foot", foot)):
        armature.pose.bones[name].matrix = Matrix(matrix.tolist())
        bpy.context.view_layer.update()
    shown = pose_matrices(armature)
    assert np.linalg.norm(shown["foot"][:3, 3] - target) < 1e-3
    assert np.linalg.norm(shown["toe"][:3, 3] - toe[:3, 3]) < 1e-3
    assert np.allclose(
        shown["shin"][:3, 3],
        thigh[:3, 3] + thigh[:3, 1] * np.linalg.norm(m["shin"][:3, 3] - m["thigh"][:3, 3]),
        atol=1e-5,
    )


def _turning_walk(count):
    """Object matrices of a character stepping forward (-Y) 1.5 cm a frame while turning 1.5 degrees a frame."""
    world = np.repeat(np.eye(4)[None], count, axis=0)
    for f in range(count):
        a = math.radians(1.5 * f)
        world[f, :3, :3] = [[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]
        world[f, :3, 3] = [0.0, -0.015 * f, 0.0]
    return world


def _toe_world(world, foot_before, foot_after, toe):
    carried = foot_after @ np.linalg.inv(foot_before) @ toe
    return np.einsum("fij,fj->fi", world, carried[:, :, 3])[:, :3]


def test_hold_keeps_a_planted_toe_still_and_leaves_other_frames_alone(leg):
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    count, start, end = 30, 10, 20
    world = _turning_walk(count)
    legs = {name: np.repeat(m[name][None], count, axis=0) for name in ("thigh", "shin", "foot")}
    toe = np.repeat(m["toe"][None], count, axis=0)
    mask = np.zeros(count, bool)
    mask[start:end] = True
    new = foot_lock.hold(world, toe, toe, legs, mask, mask.copy())

    loose = _toe_world(world, legs["foot"], legs["foot"], toe)
    held = _toe_world(world, legs["foot"], new["foot"], toe)
    assert np.ptp(loose[start:end, :2], axis=0).max() > 0.1, "unheld, the toe slides over the run"
    middle = (start + end - 1) // 2
    assert np.abs(held[start:end, :2] - loose[middle, :2]).max() < 1e-3, "held where it is mid-contact"
    assert np.abs(held[start:end, 2] - loose[start:end, 2]).max() < 1e-3, "at the clip's height"
    ramp = foot_lock.RAMP_FRAMES
    untouched = np.r_[0 : start - ramp, end + ramp : count]
    for name in ("thigh", "shin", "foot"):
        assert np.array_equal(new[name][untouched], legs[name][untouched]), name
    # the ramps ease from the hold towards the loose foot: moved, but less than at the run's edge
    before = np.linalg.norm(held[start - ramp : start] - loose[start - ramp : start], axis=1)
    edge = np.linalg.norm(held[start] - loose[start])
    assert (before > 1e-4).all() and (np.diff(before) > 0).all() and before[-1] < edge
    after = np.linalg.norm(held[end : end + ramp] - loose[end : end + ramp], axis=1)
    assert (
        (after > 1e-4).all()
        and (np.diff(after) < 0).all()
        and after[0] < np.linalg.norm(held[end - 1] - loose[end - 1])
    )
    # the leg is never pulled straight while it holds
    hip = new["thigh"][:, :3, 3]
    reach = np.linalg.norm(new["foot"][:, :3, 3] - hip, axis=1)
    length = np.linalg.norm(m["shin"][:3, 3] - m["thigh"][:3, 3]) + np.linalg.norm(m["foot"][:3, 3] - m["shin"][:3, 3])
    assert reach.max() <= 0.98 * length + 1e-9


def test_hold_puts_a_grounded_unheld_toe_on_the_clips_ground(leg):
    """Planted in the clip but not held (a transition moves it): its height eases onto the clip's over the
    ramp, its path over the ground is the displayed one."""
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    count = 16
    world = _turning_walk(count)
    legs = {name: np.repeat(m[name][None], count, axis=0) for name in ("thigh", "shin", "foot")}
    shown = np.repeat(m["toe"][None], count, axis=0)
    clip = shown.copy()
    clip[:, 2, 3] += 0.04  # the playing clip has the toe 4 cm higher: on its ground
    mask = np.zeros(count, bool)
    grounded = np.zeros(count, bool)
    grounded[4:12] = True
    new = foot_lock.hold(world, shown, clip, legs, mask, grounded)
    loose = _toe_world(world, legs["foot"], legs["foot"], shown)
    held = _toe_world(world, legs["foot"], new["foot"], shown)
    ramp = foot_lock.RAMP_FRAMES
    assert np.abs(held[4 + ramp : 12, 2] - (loose[4 + ramp : 12, 2] + 0.04)).max() < 1e-3
    rise = held[4 : 4 + ramp, 2] - loose[4 : 4 + ramp, 2]
    assert (np.diff(rise) > 0).all() and rise[0] > 0.005 and rise[-1] < 0.04 - 0.005
    assert np.abs(held[4:12, :2] - loose[4:12, :2]).max() < 1e-6, "only the height changes"
    for name in ("thigh", "shin", "foot"):
        assert np.array_equal(new[name][np.r_[0:4, 12:count]], legs[name][np.r_[0:4, 12:count]]), name


def test_hold_gives_way_rather_than_pull_the_leg_past_98_percent(leg):
    """A clip ground 10 cm below the displayed toe is out of the bent leg's soft reach: the ankle goes
    straight down as far as 98% of the leg allows, and no farther."""
    _, foot_lock, armature = leg
    m = pose_matrices(armature)
    count = 12
    world = _turning_walk(count)
    legs = {name: np.repeat(m[name][None], count, axis=0) for name in ("thigh", "shin", "foot")}
    shown = np.repeat(m["toe"][None], count, axis=0)
    clip = shown.copy()
    clip[:, 2, 3] -= 0.10
    grounded = np.ones(count, bool)
    new = foot_lock.hold(world, shown, clip, legs, np.zeros(count, bool), grounded)
    hip, ankle = m["thigh"][:3, 3], m["foot"][:3, 3]
    length = np.linalg.norm(m["shin"][:3, 3] - hip) + np.linalg.norm(ankle - m["shin"][:3, 3])
    reach = np.linalg.norm(new["foot"][:, :3, 3] - hip, axis=1)
    assert np.allclose(reach, 0.98 * length, atol=1e-9)
    down = new["foot"][:, :3, 3] - ankle
    assert np.allclose(down[:, :2], 0.0, atol=1e-12) and (down[:, 2] < -0.02).all()


def test_hip_drop_brings_a_held_ankle_within_reach_or_gives_way(leg):
    """A target 2 cm beyond reach straight below: the hips come down 2 cm; beside the hip: nothing to
    gain by coming down, so none; within reach: none."""
    _, foot_lock, _ = leg
    down = np.array([0.0, 0.0, -1.0])
    hip = np.zeros((4, 3))
    targets = np.array([[0.0, 0.0, -0.92], [0.1, 0.0, -0.9], [0.95, 0.0, 0.0], [0.0, 0.0, -0.5]])
    reach = np.full(4, 0.9)
    drop = foot_lock.hip_drop(hip, targets, reach, down)
    assert drop[0] == pytest.approx(0.02)
    assert np.linalg.norm(targets[1] - (hip[1] + drop[1] * down)) == pytest.approx(0.9)  # just within reach
    assert drop[2] == 0.0 and drop[3] == 0.0
