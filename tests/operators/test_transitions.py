"""What a viewer sees of a bake, measured on the evaluated scene by code of the test's own.

For every example scene, the demo and two CMU set-ups: no joint jumps further between frames than
inside the clips themselves (x 1.2), no bone flips that its clip does not, no planted foot floats
above where its clip has it, no leg is pulled straight, planted feet skate no more than in the clips
(contact ends left out), the root follows the plan, and every frame shows a pose (also past the end).
The clips alone are played by Blender itself from the bake's own strips; the report must agree.
"""

import importlib
import json
import math

import blender_env
import numpy as np
import pytest
from exports import reimport
from mocap import import_bvh, play
from paths import REPO_ROOT

from motion_planner import parse_problem, trajectory
from motion_planner.validate import check_plan

pytestmark = pytest.mark.blender

CMU_FPS = 120.0005
SCENES = ["open_field", "obstacle_in_front", "hurdles", "moving_carts", "sliding_gate"]
# where the targets are not met, measured, and why (see the README)
KNOWN_SKATE_MISSES: dict[str, str] = {}


def _goal(bpy, x, y, radius=0.5):
    bpy.context.scene.cursor.location = (x, y, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    bpy.context.scene.motion_planner.goal_radius = radius


def _edges(settings, pairs):
    for source, target in pairs:
        edge = settings.transitions.add()
        edge.source, edge.target, edge.cost = source, target, 0.1


def set_up(bpy, name):
    """Open or build the scene ``name``; the scene is ready for Plan Path."""
    if name in SCENES:
        assert bpy.ops.wm.open_mainfile(filepath=str(REPO_ROOT / "sample_blends" / f"{name}.blend")) == {'FINISHED'}
        return
    settings = bpy.context.scene.motion_planner
    if name == "demo":
        assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
        _goal(bpy, 9.0, 3.0)
        bpy.context.scene.cursor.location = (4.0, 1.0, 0.0)
        assert bpy.ops.motion_planner.add_obstacle(size_x=1.0, size_y=2.0, height=1.2) == {'FINISHED'}
        bpy.context.scene.render.fps = 30  # the clips' own rate; the sample scenes run at 24
    elif name == "cmu_09":  # subject 9: run and walk on one skeleton
        armature, run = import_bvh(bpy, "cmu_09_11_run.bvh")
        _, walk = import_bvh(bpy, "cmu_09_12_navigate_walk_uturn.bvh")
        settings.character = armature
        for action, kind, options, motion in (
            (walk, 'WALK', dict(frame_start=2, frame_end=180), "walk"),
            (run, 'RUN', {}, "run"),
        ):
            assert bpy.ops.motion_planner.add_motion(
                action=action.name, kind=kind, source_fps=CMU_FPS, name=motion, **options
            ) == {'FINISHED'}
        _edges(settings, (("walk", "walk"), ("walk", "run"), ("run", "run"), ("run", "walk")))
        settings.start_motion, settings.character_radius = "walk", 0.3
        start = armature.matrix_world.translation
        _goal(bpy, start.x - 3.0, start.y - 12.0)
        bpy.context.scene.cursor.location = (start.x - 1.0, start.y - 6.0, 0.0)
        assert bpy.ops.motion_planner.add_obstacle(size_x=1.0, size_y=1.0, height=1.2) == {'FINISHED'}
    elif name == "cmu_01_01":  # its forward jumps as JUMP clips, an idle from the standing between them
        armature, take = import_bvh(bpy, "cmu_01_01_forward_jumps_turnaround.bvh")
        settings.character = armature
        for kind, a, b, motion in (
            ('IDLE', 314, 373, "idle"),
            ('JUMP', 150, 314, "jump 1"),
            ('JUMP', 373, 540, "jump 2"),
        ):
            assert bpy.ops.motion_planner.add_motion(
                action=take.name, kind=kind, source_fps=CMU_FPS, frame_start=a, frame_end=b, name=motion
            ) == {'FINISHED'}
        _edges(
            settings, (("idle", "idle"), ("idle", "jump 1"), ("idle", "jump 2"), ("jump 1", "idle"), ("jump 2", "idle"))
        )
        settings.start_motion = "idle"
        start = armature.matrix_world.translation
        _goal(bpy, start.x, start.y - 1.9, radius=0.3)  # two jumps ahead (the take faces -Y)


def _strips(armature):
    """The bake's strips in time order: (start, scale, action frame at start, action, end)."""
    tracks = [t for t in armature.animation_data.nla_tracks if t.name in ("MP Bake A", "MP Bake B")]
    strips = sorted((s for t in tracks for s in t.strips), key=lambda s: s.frame_start)
    return [(s.frame_start, s.scale, s.action_frame_start, s.action, s.frame_end) for s in strips]


def _evaluate(bpy, armature, frames, subframes=None):
    """Per frame: armature-space bone matrices (B, F, 4, 4) and the object's world matrices (F, 4, 4)."""
    scene = bpy.context.scene
    bones = list(armature.pose.bones)
    out, world = np.empty((len(bones), len(frames), 4, 4)), np.empty((len(frames), 4, 4))
    for k, frame in enumerate(frames):
        whole = math.floor(frame + 1e-9)
        scene.frame_set(int(whole), subframe=float(frame - whole))
        world[k] = np.array(armature.matrix_world)
        for b, bone in enumerate(bones):
            out[b, k] = np.array(bone.matrix)
    return out, world


def _turns(matrices):
    rotations = matrices[..., :3, :3] / np.linalg.norm(matrices[..., :3, :3], axis=-2)[..., None, :]
    relative = np.einsum("bfji,bfjk->bfik", rotations[:, :-1], rotations[:, 1:])
    return np.degrees(np.arccos(np.clip((np.trace(relative, axis1=-2, axis2=-1) - 1) / 2, -1, 1)))


def _straight(pose, chain):
    """(F,) whether the leg (thigh, shin, foot indices) has hip and ankle 99.9% of its length apart."""
    hip, knee, ankle = (pose[i, :, :3, 3] for i in chain)
    length = np.linalg.norm(knee - hip, axis=1) + np.linalg.norm(ankle - knee, axis=1)
    return np.linalg.norm(ankle - hip, axis=1) >= 0.999 * length


def _inside(mask):
    """Contact frames but each contact's first and last (touch-down, lift-off)."""
    inner = mask.copy()
    inner[mask & ~np.r_[False, mask[:-1]]] = False
    inner[mask & ~np.r_[mask[1:], False]] = False
    return inner


def _runs_inside(mask):
    inner = _inside(mask)
    return inner[:-1] & inner[1:]


def measure(bpy, problem):
    """The figures of the issue, from Blender's evaluation of the baked scene and of the clips alone."""
    scene = bpy.context.scene
    settings = scene.motion_planner
    armature = settings.character
    fps = scene.render.fps / scene.render.fps_base
    frames = np.arange(scene.frame_start, scene.frame_end + 1, dtype=float)
    names = [b.name for b in armature.pose.bones]
    size = max(abs(v) for v in armature.matrix_world.to_scale())
    baked, world = _evaluate(bpy, armature, frames)
    past, _ = _evaluate(bpy, armature, [scene.frame_end + 1, scene.frame_end + 5])
    rest = np.array([np.array(b.matrix_local) for b in armature.data.bones])[:, None]
    posed = np.abs(np.concatenate([baked, past], axis=1) - rest).max(axis=(0, 2, 3)) > 1e-3

    strips = _strips(armature)
    motions = {m.inplace_action.name: m for m in settings.motions}
    playing = np.searchsorted([s[0] for s in strips], frames + 1e-6, side="right") - 1
    action_frames = np.array([strips[i][2] + (f - strips[i][0]) / strips[i][1] for f, i in zip(frames, playing)])
    # the same frames of the clips alone, strip by strip, and each clip over its own range
    animation = armature.animation_data
    for track in animation.nla_tracks:
        track.mute = track.name.startswith("MP Bake")
    clip = np.empty_like(baked)
    clip_step = 0.0
    clip_flips = np.zeros(baked.shape[:2], bool)
    for i, (start, scale, first, action, end) in enumerate(strips):
        play(armature, action)
        rows = np.nonzero(playing == i)[0]
        pairs = np.r_[rows[0] - 1, rows] if rows[0] > 0 else rows
        here = (
            action_frames[pairs]
            if rows[0] == 0
            else np.r_[first + (frames[rows[0] - 1] - start) / scale, action_frames[rows]]
        )
        alone, _ = _evaluate(bpy, armature, here)
        clip[:, rows] = alone[:, -len(rows) :]
        if len(pairs) > 1:
            clip_flips[:, pairs[1:]] = _turns(alone) > 90.0
        own, _ = _evaluate(bpy, armature, np.arange(first, first + (end - start) / scale + 1e-6, 1.0 / scale))
        clip_step = max(clip_step, np.linalg.norm(np.diff(own[:, :, :3, 3], axis=1), axis=-1).max())
    animation.action = None
    for track in animation.nla_tracks:
        track.mute = False

    steps = np.linalg.norm(np.diff(baked[:, :, :3, 3], axis=1), axis=-1).max(axis=0)
    flips = int(((_turns(baked) > 90.0) & ~clip_flips[:, 1:]).sum())
    float_max, overstretched, skating, planted = 0.0, np.zeros(len(frames), bool), 0, 0
    for foot in sorted({f for m in settings.motions for f in json.loads(m.contacts_json)}):
        mask = np.zeros(len(frames), bool)
        for k, i in enumerate(playing):
            intervals = json.loads(motions[strips[i][3].name].contacts_json).get(foot, [])
            mask[k] = any(a - 1e-6 <= action_frames[k] <= b + 1e-6 for a, b in intervals)
        f = names.index(foot)
        height = (baked[f, :, 2, 3] - clip[f, :, 2, 3]) * size
        float_max = max(float_max, float(np.max(np.where(_inside(mask), height, 0.0))))
        toe = np.einsum("fij,fj->fi", world, np.c_[baked[f, :, :3, 3], np.ones(len(frames))])[:, :2]
        inside = _runs_inside(mask)
        planted += int(inside.sum())
        skating += int((inside & (np.linalg.norm(np.diff(toe, axis=0), axis=1) * fps > 0.3)).sum())
        bone = armature.data.bones[foot]
        chain = [names.index(b.name) for b in (bone.parent.parent.parent, bone.parent.parent, bone.parent)]
        overstretched |= _straight(baked, chain) & ~_straight(clip, chain)

    plan = json.loads(settings.last_plan)
    by_name = {m.name: m for m in problem.motions}
    t = (frames - scene.frame_start) / fps
    deviation = 0.0
    for k in range(len(frames)):
        segment = next(s for s in reversed(plan["segments"]) if s["start_time"] <= t[k] + 1e-9)
        motion = by_name[segment["motion"]]
        tau = min((t[k] - segment["start_time"]) * segment["speed"], motion.duration)
        x, y, _ = trajectory.world_path(motion, segment["turn"], segment["position"], segment["heading"], [tau])
        deviation = max(deviation, math.hypot(world[k, 0, 3] - x[0], world[k, 1, 3] - y[0]))
    assert check_plan(problem, plan) == []
    return {
        "pose_pop_ratio": float(steps.max() / clip_step),
        "rotation_flips": flips,
        "foot_float_max_m": float_max,
        "leg_overstretch_frames": int(overstretched.sum()),
        "foot_skate_ratio": skating / planted if planted else 0.0,
        "plan_deviation_max_m": deviation,
        "unposed_frames": int((~posed).sum()),
    }


@pytest.mark.parametrize("name", ["demo", *SCENES, "cmu_09", "cmu_01_01"])
def test_what_a_viewer_sees_of_the_bake(blender, tmp_path, name):
    bpy = blender
    set_up(bpy, name)
    path = tmp_path / "problem.json"  # before the bake, which keys the character's start pose
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    report = json.loads(bpy.context.scene.motion_planner.last_report)
    got = measure(bpy, parse_problem(json.loads(path.read_text())))
    print(name, {k: round(v, 4) for k, v in got.items()})
    assert got["unposed_frames"] == 0
    assert got["plan_deviation_max_m"] < 0.001
    assert report["plan_deviation_max_m"] < 0.001
    assert report["min_clearance_m"] is None or report["min_clearance_m"] >= -0.01
    assert got["pose_pop_ratio"] <= 1.2
    assert got["rotation_flips"] == 0
    assert got["foot_float_max_m"] <= 0.02
    assert got["leg_overstretch_frames"] == 0
    # the report sees the same
    assert report["pose_pop_ratio"] == pytest.approx(got["pose_pop_ratio"], abs=0.02)
    assert report["foot_float_max_m"] == pytest.approx(got["foot_float_max_m"], abs=0.002)
    assert report["foot_skate_ratio"] == pytest.approx(got["foot_skate_ratio"], abs=1e-6)
    for key in ("rotation_flips", "leg_overstretch_frames"):
        assert report[key] == got[key], key
    added = report["foot_skate_ratio"] - report["clip_skate_ratio"]
    if name in KNOWN_SKATE_MISSES and added >= 0.02:
        pytest.xfail(f"known miss, skate added {added:.3f}: {KNOWN_SKATE_MISSES[name]}")
    assert added < 0.02


def _baked_subject_9_at_24_fps(bpy, tmp_path, blend_frames):
    """Subject 9 planned and baked in a 24 fps scene: (the report, what :func:`measure` sees)."""
    set_up(bpy, "cmu_09")
    bpy.context.scene.render.fps = 24
    bpy.context.scene.motion_planner.crossfade_frames = blend_frames
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    return json.loads(bpy.context.scene.motion_planner.last_report), measure(
        bpy, parse_problem(json.loads(path.read_text()))
    )


def test_the_report_counts_the_flips_of_a_hard_cut(blender, tmp_path):
    """Blend Frames 0 on subject 9: the run -> walk cut turns a foot and a hand over 90 degrees in one
    frame, which neither clip does; the report counts them as the evaluated scene shows them."""
    bpy = blender
    report, got = _baked_subject_9_at_24_fps(bpy, tmp_path, blend_frames=0)
    assert got["rotation_flips"] > 0
    assert report["rotation_flips"] == got["rotation_flips"]


def test_a_cycle_played_from_a_phase_does_not_pop_where_it_wraps_round(blender, tmp_path):
    """Subject 9's walk (frames 2-180) is no closed loop: its feet end 11-13 cm from where they start. A
    phase plays that seam unblended inside a segment, so the phase search judges the wraps too (at 24 fps
    with Blend Frames 12 a chosen phase used to pop 28.7 cm there, pose pop 1.50)."""
    bpy = blender
    _, got = _baked_subject_9_at_24_fps(bpy, tmp_path, blend_frames=12)
    assert got["pose_pop_ratio"] <= 1.2


def test_a_bake_that_pops_at_a_high_frame_rate_says_blend_frames_are_too_short(blender, capfd):
    """At 60 fps the default Blend Frames (6) blend subject 9's run and walk over 0.1 s: the bake pops,
    and Bake's warning names the setting and a length that blends (which then does)."""
    bpy = blender
    set_up(bpy, "cmu_09")
    bpy.context.scene.render.fps = 60
    settings = bpy.context.scene.motion_planner
    start = settings.character.matrix_world.translation
    settings.goal.location = (start.x - 6.0, start.y + 6.0, 0.0)  # behind, round a box: walk, run, walk
    box = settings.obstacles.objects[0]
    box.location.xy = (start.x - 2.0, start.y + 2.0)
    box.scale.xy = (1.5, 1.5)
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    capfd.readouterr()
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert json.loads(settings.last_report)["pose_pop_ratio"] > 1.2
    assert "Blend Frames 6 is 0.10 s at 60 fps; transitions blend better over 15" in capfd.readouterr().out
    settings.crossfade_frames = 15
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert json.loads(settings.last_report)["pose_pop_ratio"] <= 1.2


def test_an_idle_turning_on_the_spot_keeps_its_planted_feet(blender, tmp_path):
    """01_01 with the goal to the side: its idle turns the body 90 degrees over legs the take has all but
    straight, so the feet held where they stand lie beyond the legs' reach; the hips come down a little
    for them instead of the feet sliding 0.5-1 m/s (skate 0.033 over the take's 0)."""
    bpy = blender
    set_up(bpy, "cmu_01_01")
    bpy.context.scene.render.fps = 24
    settings = bpy.context.scene.motion_planner
    start = settings.character.matrix_world.translation
    settings.goal.location = (start.x + 1.9, start.y, 0.0)
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    plan = json.loads(settings.last_plan)
    assert any(s["motion"] == "idle" and abs(s["turn"]) >= 45 for s in plan["segments"])
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    report = json.loads(settings.last_report)
    got = measure(bpy, parse_problem(json.loads(path.read_text())))
    assert report["foot_skate_ratio"] == pytest.approx(got["foot_skate_ratio"], abs=1e-6)
    assert got["foot_skate_ratio"] - report["clip_skate_ratio"] < 0.02
    assert got["pose_pop_ratio"] <= 1.2 and got["foot_float_max_m"] <= 0.02


def test_a_run_cycle_is_left_at_a_phase_the_walk_can_meet(blender):
    """Subject 9's run cycle, cut where the plan cuts it, ends as a foot lands and meets the walk take with
    its feet 36 and 88 cm from the walk's. The bake plays the run's segments from a later phase of the
    cycle, each as two strips back to back (the cycle from that phase to its end, then from its start on),
    so the strips say what each frame plays; the plan and the root are as they were."""
    bpy = blender
    set_up(bpy, "cmu_09")
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    plan = json.loads(settings.last_plan)
    run = settings.motions["run"]
    tracks = [t for t in settings.character.animation_data.nla_tracks if t.name in ("MP Bake A", "MP Bake B")]
    strips = sorted((s for t in tracks for s in t.strips), key=lambda s: s.frame_start)
    runs = [s for s in strips if s.action == run.inplace_action]
    assert [s["motion"] for s in plan["segments"]] == ["run"] * 4 + ["walk"]
    assert len(runs) == 8 and len(strips) == 9
    phase = runs[0].action_frame_start - run.frame_start
    assert 0 < phase < run.frame_end - run.frame_start
    fps = bpy.context.scene.render.fps
    for segment, piece, wrapped in zip(plan["segments"], runs[0::2], runs[1::2]):
        start = bpy.context.scene.frame_start + segment["start_time"] * fps
        assert piece.frame_start == pytest.approx(start, abs=1e-4)
        assert (piece.action_frame_start, piece.action_frame_end) == pytest.approx(
            (run.frame_start + phase, run.frame_end)
        )
        assert wrapped.frame_start == pytest.approx(piece.frame_end, abs=1e-4)
        assert (wrapped.action_frame_start, wrapped.action_frame_end) == pytest.approx(
            (run.frame_start, run.frame_start + phase), abs=1e-3
        )
        assert wrapped.scale == pytest.approx(piece.scale)
    walk = strips[-1]
    assert walk.action_frame_start == settings.motions["walk"].frame_start
    report = json.loads(settings.last_report)
    assert report["plan_deviation_max_m"] < 0.001 and report["strips"] == len(plan["segments"])


def _planned_subject_9(bpy):
    """Subject 9 planned: (the bake and pose-bake modules as Blender loaded them, the scene's settings, the
    plan, its segments each from the cycle's first frame)."""
    set_up(bpy, "cmu_09")
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    package = blender_env.module_name()
    baking = importlib.import_module(f"{package}.scene.baking")
    pose_bake = importlib.import_module(f"{package}.animation.pose_bake")
    settings = bpy.context.scene.motion_planner
    plan = json.loads(settings.last_plan)
    _, problem = baking.prepare(bpy.context)
    return baking, pose_bake, settings, plan, baking.plan_segments(bpy.context, problem, plan)


def test_a_foot_landing_while_a_transition_blends_is_held_where_it_lands(blender):
    """Where subject 9's run, cut where the plan cuts it, meets the walk, the run has its right foot in the
    air and the walk lands it three frames on, 88 cm from where the run has it: the lock holds it from its
    touch-down (else it slides on while the blend eases it over). Its left foot the run has planted 36 cm
    from the walk's stance: that contact does not run on into the walk's, the foot must move."""
    bpy = blender
    baking, pose_bake, settings, plan, segments = _planned_subject_9(bpy)
    fps = bpy.context.scene.render.fps
    t = np.arange(math.ceil(plan["duration"] * fps) + 1) / fps
    index = baking.playing_segments(segments, t)
    pose = pose_bake.BakedPose(settings.character, segments, index, t, fps, settings.crossfade_frames)
    feet = ["LeftToeBase", "RightToeBase"]
    held, planted = pose.planted_masks(feet), pose.playing_masks(feet)
    blend = pose.target == len(segments) - 1
    assert blend.sum() == settings.crossfade_frames
    assert planted["RightToeBase"][blend].sum() >= 2 and not planted["RightToeBase"][np.nonzero(blend)[0][0]]
    assert np.array_equal(held["RightToeBase"][blend], planted["RightToeBase"][blend])
    assert planted["LeftToeBase"][blend].sum() >= 4 and not held["LeftToeBase"][blend].any()


def test_a_cycle_played_from_a_phase_stands_in_its_first_pose_before_a_delayed_start(blender):
    """A crowd member may start late: before its first segment it shows that segment's first pose, also
    where the segment plays its cycle from a phase (whose action frames wrap round), and the frames from
    the start on play the cycle from that phase."""
    bpy = blender
    baking, pose_bake, settings, plan, segments = _planned_subject_9(bpy)
    delay, fps = 0.5, bpy.context.scene.render.fps
    for s in segments:
        s.start_time += delay
        s.phase = 30.0 if s.item.name == "run" else 0.0
    t = np.arange(math.ceil((plan["duration"] + delay) * fps) + 1) / fps
    index = baking.playing_segments(segments, t)
    pose = pose_bake.BakedPose(settings.character, segments, index, t, fps, settings.crossfade_frames)
    first = int(round(delay * fps))
    assert np.allclose(pose.basis[:, :first], pose.basis[:, first : first + 1], atol=1e-6)
    run = segments[0].item
    _, _, _, alone = importlib.import_module(f"{blender_env.module_name()}.animation.clip_data").armature_pose(
        settings.character, run.inplace_action, [run.frame_start + 30.0, run.frame_start + 30.0 + run.source_fps / fps]
    )
    assert np.allclose(pose.pose[:, first : first + 2], alone, atol=1e-5)


@pytest.mark.parametrize("fps, fps_base", [(24, 1.0), (25, 1.0), (30, 1.001), (60, 1.0)])
def test_every_frame_is_posed_at_any_frame_rate(blender, fps, fps_base):
    """The demo's clips are keyed at 30 fps; the bake ends at the plan's end and holds its last pose."""
    bpy = blender
    set_up(bpy, "demo")
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = fps, fps_base
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    plan = json.loads(scene.motion_planner.last_plan)
    assert scene.frame_end == math.ceil(scene.frame_start + plan["duration"] * fps / fps_base - 1e-6)
    armature = scene.motion_planner.character
    frames = list(range(scene.frame_start, scene.frame_end + 4))
    pose, world = _evaluate(bpy, armature, frames)
    rest = np.array([np.array(b.matrix_local) for b in armature.data.bones])[:, None]
    assert (np.abs(pose - rest).max(axis=(0, 2, 3)) > 1e-3).all(), "a frame shows the rest pose"
    end = frames.index(scene.frame_end)
    assert np.allclose(pose[:, end:], pose[:, end : end + 1], atol=1e-5), "the last pose is held"
    assert np.allclose(world[end:], world[end], atol=1e-5)


def _rotation_keys(action, slot):
    """{(bone, property): (K, n) key values} of an action's bone rotation curves."""
    from bpy_extras import anim_utils

    curves = {}
    for fcurve in anim_utils.action_get_channelbag_for_slot(action, slot).fcurves:
        bone, _, prop = fcurve.data_path.rpartition(".")
        if prop in ("rotation_quaternion", "rotation_euler"):
            curves.setdefault((bone, prop), {})[fcurve.array_index] = [k.co[1] for k in fcurve.keyframe_points]
    return {key: np.array([channels[i] for i in sorted(channels)]).T for key, channels in curves.items()}


@pytest.mark.parametrize("fmt, extension", [('GLTF', "glb"), ('FBX', "fbx")])
def test_exported_rotations_are_continuous(blender, tmp_path, fmt, extension):
    """Consecutive quaternion keys in one hemisphere, Euler curves without 180-degree steps, and no bone
    turning by more than 90 degrees from one frame to the next (the demo's clips have none)."""
    bpy = blender
    set_up(bpy, "hurdles")
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    path = tmp_path / f"result.{extension}"
    assert bpy.ops.motion_planner.export(filepath=str(path), format=fmt) == {'FINISHED'}
    imported, _ = reimport(bpy, path)
    keys = _rotation_keys(imported.animation_data.action, imported.animation_data.action_slot)
    quaternions = [k for (_, prop), k in keys.items() if prop == "rotation_quaternion"]
    assert len(quaternions) >= 15
    for (bone, prop), values in keys.items():
        if prop == "rotation_quaternion":
            assert (np.sum(values[1:] * values[:-1], axis=1) >= 0).all(), f"{bone}: a key flips sign"
        else:
            assert (np.abs(np.diff(values, axis=0)) < math.pi).all(), f"{bone}: an Euler curve wraps"
    scene = bpy.context.scene
    pose, _ = _evaluate(bpy, imported, list(range(scene.frame_start, scene.frame_end + 1)))
    assert _turns(pose).max() < 90.0
