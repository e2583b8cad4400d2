"""The whole loop in background Blender: scene -> problem -> plan -> bake -> report -> export -> re-import."""

import json
import math
import sys

import blender_env
import numpy as np
import pytest
from modal_stand_in import assert_nothing_left, end_run, event, is_running, stand_in

from motion_planner import parse_problem
from motion_planner.validate import check_plan

pytestmark = pytest.mark.blender


def box(bpy, x, y, sx=1.0, sy=1.0, height=1.2):
    bpy.context.scene.cursor.location = (x, y, 0.0)
    assert bpy.ops.motion_planner.add_obstacle(size_x=sx, size_y=sy, height=height) == {'FINISHED'}
    return bpy.context.scene.motion_planner.obstacles.objects[-1]


def goal_at(bpy, x, y):
    bpy.context.scene.cursor.location = (x, y, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    return bpy.context.scene.motion_planner.goal


@pytest.fixture
def demo_scene(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    goal_at(bpy, 9.0, 3.0)
    box(bpy, 4.0, 1.0, 1.0, 2.0)
    return bpy


def problem_of(bpy, tmp_path):
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    return parse_problem(json.loads(path.read_text()))


def plan_and_bake(bpy):
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    return json.loads(settings.last_plan), json.loads(settings.last_report)


def bake_state(bpy):
    armature = bpy.context.scene.motion_planner.character
    tracks = [
        (
            t.name,
            [
                (s.name, s.action.name, round(s.frame_start, 4), round(s.frame_end, 4), s.blend_in, s.blend_out)
                for s in t.strips
            ],
        )
        for t in armature.animation_data.nla_tracks
    ]
    return tracks, sorted(a.name for a in bpy.data.actions)


def test_plan_bake_report_on_the_demo_character_with_a_moving_obstacle(demo_scene, tmp_path):
    bpy = demo_scene
    cart = box(bpy, 6.5, -3.0, 1.5, 1.0, height=1.0)
    bpy.ops.object.select_all(action='DESELECT')
    cart.select_set(True)
    assert bpy.ops.motion_planner.make_pingpong(axis='GLOBAL_X', speed=1.5, distance=3.0) == {'FINISHED'}
    cart.location.y = -1.0
    cart.keyframe_insert("location", index=1, frame=1)  # a user's own key: the cart sits in the way
    problem = problem_of(bpy, tmp_path)
    moving = [o for o in problem.obstacles if o.track is not None]
    assert [o.name for o in moving] == [cart.name]

    plan, report = plan_and_bake(bpy)
    assert plan["status"] == "found"
    assert check_plan(problem, plan) == []
    preview = bpy.data.collections["Motion Planner Preview"]
    assert {o.type for o in preview.objects} == {'CURVE', 'MESH'}
    assert len(preview.objects["MP Preview Path"].data.splines) == len(plan["segments"])

    assert report["strips"] == len(plan["segments"])
    assert report["plan_deviation_max_m"] < 0.001
    assert report["min_clearance_m"] >= -0.01
    assert len(report["per_strip"]) == report["strips"]
    assert report["foot_skate_ratio"] - report["clip_skate_ratio"] < 0.02
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    assert scene.frame_end == math.ceil(scene.frame_start + plan["duration"] * fps - 1e-6)

    armature = scene.motion_planner.character
    strips = [s for t in armature.animation_data.nla_tracks if t.name in ("MP Bake A", "MP Bake B") for s in t.strips]
    assert len(strips) == len(plan["segments"])
    for strip in strips:
        assert strip.blend_type == 'REPLACE' and strip.extrapolation == 'NOTHING' and not strip.use_auto_blend
        if hasattr(strip, "action_slot"):
            assert strip.action_slot is not None
        assert strip.action.name.endswith("_inplace")


def test_foot_locking_holds_planted_feet(demo_scene):
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    settings.lock_feet = False
    _, loose = plan_and_bake(bpy)
    settings.lock_feet = True
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    locked = json.loads(settings.last_report)
    assert locked["foot_skate_ratio"] < loose["foot_skate_ratio"]
    assert locked["foot_skate_ratio"] - locked["clip_skate_ratio"] < 0.02
    assert locked["plan_deviation_max_m"] < 0.001
    tracks = [t.name for t in settings.character.animation_data.nla_tracks]
    assert tracks == ["MP Bake A", "MP Bake B", "MP Bake Root", "MP Bake Pose"]


def test_rebake_replaces_only_the_bake_and_clear_removes_it(demo_scene):
    bpy = demo_scene
    armature = bpy.context.scene.motion_planner.character
    mine = bpy.data.actions.new("My own take")
    mine.use_fake_user = True
    track = armature.animation_data_create().nla_tracks.new()
    track.name = "My track"
    track.mute = True
    track.strips.new("mine", 500, bpy.context.scene.motion_planner.motions["idle"].action)

    plan_and_bake(bpy)
    first = bake_state(bpy)
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert bake_state(bpy) == first
    assert bpy.ops.motion_planner.clear() == {'FINISHED'}
    tracks = [t.name for t in armature.animation_data.nla_tracks]
    assert tracks == ["My track"] and len(armature.animation_data.nla_tracks["My track"].strips) == 1
    assert "My own take" in bpy.data.actions
    assert "Motion Planner Preview" not in bpy.data.collections
    assert bpy.context.scene.motion_planner.last_plan == ""


def _root_path(bpy, frames):
    armature = bpy.context.scene.motion_planner.character
    out = []
    for frame in frames:
        bpy.context.scene.frame_set(frame)
        out.append(np.array(armature.matrix_world))
    return np.array(out)


def test_a_rebake_from_another_frame_keys_the_same_root_and_clear_leaves_the_start_pose(demo_scene):
    """The bake's base pose is the start pose, not wherever the current frame left the character."""
    bpy = demo_scene
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    start = np.array(armature.matrix_world)
    plan_and_bake(bpy)
    frames = list(range(scene.frame_start, scene.frame_end + 1, 7))
    first = _root_path(bpy, frames)
    scene.frame_set((scene.frame_start + scene.frame_end) // 2)
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert np.allclose(_root_path(bpy, frames), first, atol=1e-6)
    scene.frame_set(scene.frame_end)
    current = scene.frame_current
    assert bpy.ops.motion_planner.clear() == {'FINISHED'}
    assert scene.frame_current == current  # the user's frame is kept
    assert np.allclose(np.array(armature.matrix_world), start, atol=1e-6)
    assert not [a.name for a in bpy.data.actions if a.name.startswith("MP Bake")]


def test_a_bone_renamed_before_planning_is_refused_by_name_and_nothing_is_made(demo_scene):
    """A leg bone renamed since Add Motion: its clips could not play on it (the leg would stand in its
    rest pose all along), so Plan Path says which motions need which bones and makes nothing."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    settings.character.data.bones["thigh.L"].name = "L_Thigh"
    objects = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match="skeleton of motions \"idle\", .*\"walk\".*lacks the bones thigh.L;"):
        bpy.ops.motion_planner.plan_path()
    assert settings.last_plan == "" and sorted(o.name for o in bpy.data.objects) == objects
    assert "Motion Planner Preview" not in bpy.data.collections


def test_a_bone_renamed_since_the_bake_stops_plan_path_and_bake_and_keeps_the_bake(demo_scene):
    """A foot bone renamed after a bake: Plan Path and Bake refuse, naming it, and the bake there is stays."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    plan_and_bake(bpy)
    kept = bake_state(bpy), settings.last_plan, settings.last_report, bpy.context.scene.frame_end
    settings.character.data.bones["toe.R"].name = "toe.R.renamed"
    for operator in ("bake", "plan_path"):
        with pytest.raises(RuntimeError, match="does not have the skeleton of motions .* lacks the bones toe.R;"):
            getattr(bpy.ops.motion_planner, operator)()
        assert (bake_state(bpy), settings.last_plan, settings.last_report, bpy.context.scene.frame_end) == kept


def _whole_scene(bpy):
    """What a bake could change: the character's tracks and transform, the actions, objects, frame range."""
    scene = bpy.context.scene
    settings = scene.motion_planner
    armature = settings.character
    matrix = tuple(round(v, 6) for row in armature.matrix_basis for v in row)
    tracks = [t.name for t in armature.animation_data.nla_tracks] if armature.animation_data else []
    objects = sorted((o.name, tuple(round(v, 6) for v in o.location)) for o in bpy.data.objects)
    return (
        tracks,
        matrix,
        objects,
        sorted(a.name for a in bpy.data.actions),
        (scene.frame_start, scene.frame_end),
        settings.last_plan,
        settings.last_report,
    )


@pytest.mark.parametrize(
    "change, message",
    [
        ("character moved", "the character moved 2.00 m"),
        ("character turned", "the character turned"),
        ("goal moved", "the goal moved 1.41 m"),
        ("crate on the path", "obstacle \"Crate\" was added"),
        ("obstacle moved", "obstacle \"Obstacle\" moved or changed"),
        ("motion changed", "motion \"walk\" changed"),
        ("graph changed", "the behaviour graph changed"),
    ],
)
def test_a_bake_of_a_plan_the_scene_has_moved_on_from_is_refused_and_changes_nothing(demo_scene, change, message):
    """Between Plan Path and Bake the user changed what the plan was made for: Bake says what, and to plan
    again, and changes nothing; planned again, it bakes."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    if change == "character moved":
        settings.character.location.x += 2.0
    elif change == "character turned":
        settings.character.rotation_euler.z += 0.5
    elif change == "goal moved":
        settings.goal.location.x -= 1.0
        settings.goal.location.y -= 1.0
    elif change == "crate on the path":
        box(bpy, 2.0, 1.5, 1.2, 0.8).name = "Crate"
    elif change == "obstacle moved":
        settings.obstacles.objects[0].name = "Obstacle"
        assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
        settings.obstacles.objects[0].location.y += 0.5
    elif change == "motion changed":
        settings.motions["walk"].speeds = "0.9"
    else:
        settings.transitions.remove(len(settings.transitions) - 1)
    bpy.context.view_layer.update()
    before = _whole_scene(bpy)
    with pytest.raises(
        RuntimeError, match=f"Cannot bake: the scene has changed since Plan Path \\(.*{message}.*\\).*Plan Path again"
    ):
        bpy.ops.motion_planner.bake()
    assert _whole_scene(bpy) == before
    plan_and_bake(bpy)


def test_a_plan_still_bakes_after_only_the_horizon_changed_with_a_moving_obstacle(demo_scene):
    """A keyed obstacle that does not loop is read over the horizon: another horizon reads more or less of
    the same motion, which is no change of the scene."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    cart = box(bpy, 6.0, -4.0, 0.8, 0.8)
    cart.keyframe_insert("location", frame=1)
    cart.location.x = 9.0
    cart.keyframe_insert("location", frame=2000)
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    settings.horizon = 30.0
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    cart.location.y = -3.0  # a change of the track itself is still seen
    cart.keyframe_insert("location", frame=2000)
    with pytest.raises(RuntimeError, match=f'obstacle "{cart.name}" moved or changed'):
        bpy.ops.motion_planner.bake()


def test_a_bake_made_after_a_bake_changes_nothing_of_what_the_plan_was_made_for(demo_scene):
    """Once baked, the character is keyed by the bake: re-baking reads its start from before the bake, so
    the plan still fits; after the goal moves, it no longer does, and the bake there is stays."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    plan_and_bake(bpy)
    bpy.context.scene.frame_set(bpy.context.scene.frame_end)
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    settings.goal.location.x += 1.0
    before = _whole_scene(bpy)
    with pytest.raises(RuntimeError, match="the goal moved 1.00 m"):
        bpy.ops.motion_planner.bake()
    assert _whole_scene(bpy) == before


def test_a_plan_set_by_a_script_bakes_and_a_bake_into_an_obstacle_warns(demo_scene, capfd):
    """A plan a script sets is of no known problem: it bakes as it is, and where it walks into an obstacle
    (here a crate put on it) the bake says so as a warning, not as plain information."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    plan, report = plan_and_bake(bpy)
    assert report["min_clearance_m"] > 0
    capfd.readouterr()
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert "Warning" not in capfd.readouterr().out
    segment = plan["segments"][len(plan["segments"]) // 2]
    x, y = segment["position"]
    box(bpy, x, y, 0.8, 0.8).name = "Crate"
    settings.last_plan = json.dumps(plan)
    assert settings.last_plan_problem == ""
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    assert json.loads(settings.last_report)["min_clearance_m"] < 0
    out = capfd.readouterr().out
    assert "Warning: Baked" in out and "cuts" in out and "into an obstacle" in out, out
    summaries = sys.modules[f"{blender_env.module_name()}.summaries"]
    assert "! Clearance -" in summaries.report_lines(settings.report_summary)[2]  # the panel marks it too


def test_scene_changing_operators_are_undoable(blender):
    """Undo needs a window, which background Blender lacks: check that every operator that edits the
    scene registers an undo step."""
    bpy = blender
    for name in (
        "add_goal",
        "add_obstacle",
        "add_motion",
        "setup_demo_character",
        "make_pingpong",
        "plan_path",
        "bake",
        "clear",
    ):
        cls = getattr(bpy.types, f"MOTION_PLANNER_OT_{name}")
        assert 'UNDO' in cls.bl_options, name


@pytest.mark.parametrize(
    "breakage, message",
    [
        ("empty graph", "behaviour graph is empty"),
        ("dead end", "disconnected: no transition leads out of the start motion \"idle\""),
        ("idle only", "disconnected: from the start motion \"idle\" it reaches only idle"),
        ("unreached", "disconnected: it never reaches jog, jump from the start motion \"idle\""),
        ("not entered", "no transition leads into jump, so the plan can only start with it"),
        ("no character", "(?i)set the character"),
        ("no goal", "(?i)set the goal"),
        ("motion without action", "has no action"),
        ("goal unreachable", "wall"),
        ("tilted obstacle", "tilted"),
    ],
)
def test_error_paths_report_and_change_nothing(demo_scene, breakage, message):
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    graph = {(t.source, t.target) for t in settings.transitions}
    keep = {
        "empty graph": set(),
        "dead end": graph - {e for e in graph if e[0] == "idle"},
        "idle only": {("idle", "idle")},
        "unreached": {("idle", "idle"), ("idle", "walk"), ("walk", "walk")},
        "not entered": {e for e in graph if e[1] != "jump"},
    }
    if breakage in keep:
        for i in reversed(range(len(settings.transitions))):
            if (settings.transitions[i].source, settings.transitions[i].target) not in keep[breakage]:
                settings.transitions.remove(i)
        if breakage == "not entered":
            settings.start_motion = ""
        if breakage in ("unreached", "not entered"):  # walls round the goal that only a jump could clear
            settings.time_limit = 1.0
            for x, y, sx, sy in ((9, 4.2, 2.6, 0.2), (9, 1.8, 2.6, 0.2), (7.8, 3, 0.2, 2.6), (10.2, 3, 0.2, 2.6)):
                box(bpy, x, y, sx, sy, height=0.3)
    if breakage == "no character":
        settings.character = None
    elif breakage == "no goal":
        settings.goal = None
    elif breakage == "motion without action":
        settings.motions["jog"].action = None
    elif breakage == "goal unreachable":
        for x, y, sx, sy in ((9, 4.2, 2.6, 0.2), (9, 1.8, 2.6, 0.2), (7.8, 3, 0.2, 2.6), (10.2, 3, 0.2, 2.6)):
            box(bpy, x, y, sx, sy, height=2.0)
    elif breakage == "tilted obstacle":
        settings.obstacles.objects[0].rotation_euler.x = 0.3
    objects = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.motion_planner.plan_path()
    assert sorted(o.name for o in bpy.data.objects) == objects
    assert "Motion Planner Preview" not in bpy.data.collections
    with pytest.raises(RuntimeError):
        bpy.ops.motion_planner.bake()


def test_empty_obstacle_collection_is_fine(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    goal_at(bpy, 5.0, 0.0)
    collection = bpy.data.collections.new("Nothing here")
    bpy.context.scene.collection.children.link(collection)
    bpy.context.scene.motion_planner.obstacles = collection
    plan, report = plan_and_bake(bpy)
    assert plan["status"] == "found" and report["min_clearance_m"] is None


@pytest.mark.parametrize("fmt", ['GLTF', 'FBX'])
@pytest.mark.parametrize("motions_root", ["hips", "Base"])
def test_root_motion_on_the_rigs_own_root_bone(demo_scene, tmp_path, fmt, motions_root):
    """A rig with a root bone above the hips keeps it: that bone carries the motion, no bone is added
    (test_export_targets covers rigs without one, which get a "root" bone in the file). Also where the
    motions themselves were registered on that root (a game rig whose clips move its ``root``)."""
    bpy = demo_scene
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    plan_and_bake(bpy)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='EDIT')
    root = armature.data.edit_bones.new("Base")
    root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.3, 0.0)
    armature.data.edit_bones["hips"].parent = root
    bpy.ops.object.mode_set(mode='OBJECT')
    for motion in scene.motion_planner.motions:
        motion.root_bone = motions_root
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    baked = []
    for frame in frames:
        scene.frame_set(frame)
        baked.append(tuple(armature.matrix_world @ armature.pose.bones["hips"].head))
    path = tmp_path / f"rooted.{'glb' if fmt == 'GLTF' else 'fbx'}"
    assert bpy.ops.motion_planner.export(filepath=str(path), format=fmt, root_motion='BONE') == {'FINISHED'}
    before = set(bpy.data.objects)
    if fmt == 'GLTF':
        assert bpy.ops.import_scene.gltf(filepath=str(path)) == {'FINISHED'}
    else:
        assert bpy.ops.import_scene.fbx(filepath=str(path), anim_offset=0.0) == {'FINISHED'}
    (imported,) = [o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE']
    assert sorted(b.name for b in imported.data.bones) == sorted(b.name for b in armature.data.bones)
    for frame, expected in zip(frames, baked):
        scene.frame_set(frame - scene.frame_start)
        assert tuple(imported.matrix_world.translation) == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
        got = imported.matrix_world @ imported.pose.bones["hips"].head
        assert np.allclose(tuple(got), expected, atol=0.001), (frame, tuple(got), expected)
    moved = imported.matrix_world @ imported.pose.bones["Base"].head
    assert math.hypot(moved.x, moved.y) > 1.0, "the root bone carries the motion"


def test_scene_unit_scale_is_honoured(demo_scene, tmp_path):
    """With 1 Blender unit = 2 m the problem is in metres and the bake lands back in scene units."""
    bpy = demo_scene
    scene = bpy.context.scene
    scene.unit_settings.system = 'METRIC'
    scene.unit_settings.scale_length = 2.0
    problem = problem_of(bpy, tmp_path)
    assert problem.goal_position == pytest.approx((18.0, 6.0))
    assert problem.radius == pytest.approx(0.6)
    walk = next(m for m in problem.motions if m.name == "walk")
    assert walk.root.forward[-1] == pytest.approx(2.6, rel=0.01)
    plan, report = plan_and_bake(bpy)
    assert check_plan(problem, plan) == []
    assert report["plan_deviation_max_m"] < 0.001 and report["min_clearance_m"] >= -0.01
    scene.frame_set(scene.frame_end)
    end = scene.motion_planner.character.matrix_world.translation
    assert (end.x * 2.0, end.y * 2.0) == pytest.approx(tuple(plan["end"]["position"]), abs=0.002)


@pytest.mark.parametrize(
    "breakage, message",
    [
        ("parented", "is parented to"),
        ("quaternion", "rotation mode to XYZ Euler"),
        ("active action", "active action"),
    ],
)
def test_bake_refuses_what_it_cannot_key_and_changes_nothing(demo_scene, breakage, message):
    bpy = demo_scene
    armature = bpy.context.scene.motion_planner.character
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    if breakage == "parented":
        holder = bpy.data.objects.new("Holder", None)
        bpy.context.scene.collection.objects.link(holder)
        armature.parent = holder
    elif breakage == "quaternion":
        armature.rotation_mode = 'QUATERNION'
    else:
        armature.animation_data_create().action = bpy.context.scene.motion_planner.motions["idle"].action
    tracks = [t.name for t in armature.animation_data.nla_tracks] if armature.animation_data else []
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.motion_planner.bake()
    assert ([t.name for t in armature.animation_data.nla_tracks] if armature.animation_data else []) == tracks
    assert bpy.context.scene.motion_planner.last_report == ""


def modal_plan_path(bpy, monkeypatch):
    """Plan Path's modal methods on a stand-in operator, started as invoke starts it, with steps short
    enough that the plan takes several of them."""
    planning = sys.modules[f"{blender_env.module_name()}.operators.planning"]
    monkeypatch.setattr(planning, "STEP_SECONDS", 0.0005)
    op, context = stand_in(bpy, bpy.types.MOTION_PLANNER_OT_plan_path)
    op._problem, op._planner = op._start(bpy.context)
    assert op._planner is not None and op._planner.result is None
    assert op._begin_modal(context, 100) == {'RUNNING_MODAL'}
    return op, context


def test_the_modal_plan_path_shows_progress_then_keeps_and_draws_the_plan(demo_scene, monkeypatch):
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    op, context = modal_plan_path(bpy, monkeypatch)
    assert op.modal(context, event("MOUSEMOVE")) == {'PASS_THROUGH'}
    results = [op.modal(context, event("TIMER")) for _ in range(2000)]
    results = results[: results.index({'FINISHED'}) + 1]
    assert results[:-1] and all(r == {'RUNNING_MODAL'} for r in results[:-1]), "several steps, then done"
    assert is_running("motion_planner.plan_path") is False
    shown = [s for s in context.workspace.status if s is not None]
    assert shown and all(
        s.startswith("Planning: ") and s.endswith(" m from the goal at best (Esc to cancel)") for s in shown
    )
    assert [c[1] for c in context.window_manager.calls if c[0] == "progress"] == sorted(
        c[1] for c in context.window_manager.calls if c[0] == "progress"
    )
    assert json.loads(settings.last_plan)["status"] == "found" and "Motion Planner Preview" in bpy.data.collections
    assert op.reports and op.reports[-1][0] == {'INFO'} and op.reports[-1][1].startswith("found")
    assert_nothing_left(context)


@pytest.mark.parametrize("how", ["escape", "blender ends it"])
def test_escape_or_cancel_ends_plan_path_and_leaves_the_scene_as_it_was(demo_scene, monkeypatch, how):
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    op, context = modal_plan_path(bpy, monkeypatch)
    assert op.modal(context, event("TIMER")) == {'RUNNING_MODAL'}
    assert is_running("motion_planner.plan_path")
    end_run(op, context, how, "Planning cancelled; the scene is as it was")
    assert not is_running("motion_planner.plan_path")
    assert settings.last_plan == "" and "Motion Planner Preview" not in bpy.data.collections
    assert_nothing_left(context)


@pytest.mark.parametrize("turn_mode", ['START', 'SPREAD'])
def test_the_report_sees_the_root_snap_of_a_turn_at_once(blender, turn_mode):
    """A goal behind the character: the plan turns on the spot first. An idle that turns at its start
    snaps the whole character round in one frame, and root_turn_max_deg says by how much (measured
    here from the evaluated object); spread over the idle (the default) the turn is gradual."""
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    assert settings.motions["idle"].turn_mode == 'SPREAD'  # what Add Motion gives an idle
    settings.motions["idle"].turn_mode = turn_mode
    armature = settings.character
    from mathutils import Vector

    forward = armature.matrix_world.to_3x3() @ Vector((0.0, -1.0, 0.0))  # the demo faces -Y
    start = armature.matrix_world.translation
    goal_at(bpy, start.x - 4.0 * forward.x, start.y - 4.0 * forward.y)
    plan, report = plan_and_bake(bpy)
    assert any(s["motion"] == "idle" and abs(s["turn"]) >= 45.0 for s in plan["segments"])
    scene = bpy.context.scene
    yaws = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        m = armature.matrix_world
        yaws.append(math.degrees(math.atan2(m[1][0], m[0][0])))
    measured = float(np.max(np.abs((np.diff(yaws) + 180.0) % 360.0 - 180.0)))
    assert report["root_turn_max_deg"] == pytest.approx(measured, abs=0.01)
    if turn_mode == 'START':
        assert measured >= 44.0
    else:
        assert measured < 30.0


def test_in_a_centimetre_scene_the_metre_defaults_are_kept_and_plan_path_warns_of_any_left(blender, capfd):
    """Goal Radius and Half Width default to 0.5 and 1 scene units: 5 mm and 1 cm at a unit scale of
    0.01. Add Goal sets them to 0.5 m and 1 m in scene units; a radius left at 0.5 units gets a warning."""
    bpy = blender
    scene = bpy.context.scene
    scene.unit_settings.scale_length = 0.01
    settings = scene.motion_planner
    bpy.context.scene.cursor.location = (300.0, 0.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    assert settings.goal_radius == pytest.approx(50.0) and settings.route_half_width == pytest.approx(100.0)
    settings.goal_radius = 12.0  # the user's own value stays
    assert bpy.ops.motion_planner.add_waypoint() == {'FINISHED'}
    assert settings.goal_radius == pytest.approx(12.0)
    settings.goal_radius = 0.5
    capfd.readouterr()
    scene.unit_settings.scale_length = 1.0
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    scene.unit_settings.scale_length = 0.01
    try:
        bpy.ops.motion_planner.plan_path()  # whether the demo's clips plan at this scale is not the point
    except RuntimeError:
        pass
    out = "".join(capfd.readouterr())
    assert "Goal Radius is 0.5 scene units, 0.005 m at this scene's unit scale 0.01; for 0.5 m set it to 50" in out
    scene.unit_settings.scale_length = 1.0


def test_plan_path_warns_of_an_obstacle_its_bounding_box_fits_loosely(demo_scene, capfd):
    """Obstacles are planned as their bounding boxes: an L-shaped wall (half its box) and a cylinder
    (79%) are named, with the share, and a box is not."""
    bpy = demo_scene
    settings = bpy.context.scene.motion_planner
    mesh = bpy.data.meshes.new("L")
    corners = [(0, 0), (2, 0), (2, 0.4), (0.4, 0.4), (0.4, 2), (0, 2)]
    mesh.from_pydata([(x, y, z) for z in (0.0, 1.0) for x, y in corners], [], [list(range(6)), list(range(6, 12))])
    wall = bpy.data.objects.new("Lwall", mesh)
    wall.location = (5.0, -4.0, 0.0)
    settings.obstacles.objects.link(wall)
    bpy.ops.mesh.primitive_cylinder_add(radius=0.5, depth=1.0, location=(2.0, -3.0, 0.5))
    post = bpy.context.object
    for collection in post.users_collection:
        collection.objects.unlink(post)
    settings.obstacles.objects.link(post)
    capfd.readouterr()
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    out = "".join(capfd.readouterr())
    assert f'Obstacle "{post.name}" is planned as its bounding box, of which its mesh covers 7' in out
    assert 'Obstacle "Lwall" is planned as its bounding box, of which its mesh covers 3' in out
    assert out.count("is planned as its bounding box") == 2  # the demo's box is not named


def test_while_plan_path_runs_clear_and_bake_refuse(demo_scene, monkeypatch):
    """The plan under way would land on what Clear removed, and replace the plan Bake would bake: both
    wait, and say why."""
    bpy = demo_scene
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}  # something to clear, and to bake
    op, context = modal_plan_path(bpy, monkeypatch)
    assert op.modal(context, event("TIMER")) == {'RUNNING_MODAL'}
    for name in ("clear", "bake"):
        with pytest.raises(RuntimeError, match=r"A path is being planned \(Esc cancels it\)"):
            getattr(bpy.ops.motion_planner, name)()
    end_run(op, context, "escape", "Planning cancelled; the scene is as it was")
    assert bpy.ops.motion_planner.clear() == {'FINISHED'}


def test_plan_path_says_at_once_what_would_stop_the_bake(demo_scene, capfd):
    """A character parented to another object plans (the preview is useful), with a warning that Bake
    will refuse it and why; Bake then refuses with the same reason."""
    bpy = demo_scene
    holder = bpy.data.objects.new("Holder", None)
    bpy.context.scene.collection.objects.link(holder)
    bpy.context.scene.motion_planner.character.parent = holder
    capfd.readouterr()
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert 'Bake will refuse this character: the character "' in "".join(capfd.readouterr())
    with pytest.raises(RuntimeError, match='is parented to "Holder"'):
        bpy.ops.motion_planner.bake()


def test_clear_puts_back_the_scenes_own_end_frame(demo_scene):
    """Bake sets the scene's range to end with the plan; Clear restores the user's end frame, also after
    bakes of different lengths."""
    bpy = demo_scene
    scene = bpy.context.scene
    scene.frame_end = 2753
    plan_and_bake(bpy)
    assert scene.frame_end != 2753
    bpy.context.scene.motion_planner.goal.location.x += 2.0
    plan_and_bake(bpy)  # a re-bake keeps the user's end, not the first bake's
    assert bpy.ops.motion_planner.clear() == {'FINISHED'}
    assert scene.frame_end == 2753
