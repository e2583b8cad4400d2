"""Crowds in background Blender: Add Crowd, the crowd problem, Plan Crowd, Bake Crowd, the crowd export,
Clear, and the bad input each of them must refuse without changing anything."""

import json
import math
import sys
import threading
import time

import blender_env
import fbx_reader
import numpy as np
import outside_tools
import pytest
from modal_stand_in import assert_nothing_left, end_run, event, is_running, stand_in

from motion_planner import crowd as core_crowd
from motion_planner.validate import check_plan

pytestmark = pytest.mark.blender


def operators_module(bpy, name):
    return sys.modules[f"{blender_env.module_name()}.operators.{name}"]


def scene_module(bpy, name):
    return sys.modules[f"{blender_env.module_name()}.scene.{name}"]


def members_of(bpy):
    settings = bpy.context.scene.motion_planner
    return sorted((o for o in settings.crowd.all_objects if o.type == 'ARMATURE'), key=lambda o: o.name)


def place(member, x, y, heading_deg, gx, gy):
    """Stand a member at (x, y) facing ``heading_deg`` (world yaw of its -Y front) with its goal at (gx, gy)."""
    member.location = (x, y, 0.0)
    member.rotation_euler = (0.0, 0.0, math.radians(heading_deg + 90.0))  # -Y faces +X at yaw 90
    member.motion_planner.goal.location = (gx, gy, 0.0)


def crowd_problem(bpy, tmp_path):
    path = tmp_path / "crowd.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path), crowd=True) == {'FINISHED'}
    return json.loads(path.read_text())


@pytest.fixture
def demo(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    return bpy


@pytest.fixture
def crossing(demo):
    """Four members: two swapping places head-on 1 m apart sideways, two crossing their way at right angles."""
    bpy = demo
    bpy.context.scene.cursor.location = (0.0, 0.0, 0.0)
    assert bpy.ops.motion_planner.add_crowd(count=4, spread=8.0, seed=3) == {'FINISHED'}
    a, b, c, d = members_of(bpy)
    place(a, -5.0, 0.5, 0.0, 5.0, 0.5)
    place(b, 5.0, -0.5, 180.0, -5.0, -0.5)
    place(c, 0.0, -5.0, 90.0, 0.0, 5.0)
    place(d, 2.0, 5.0, -90.0, 2.0, -5.0)
    bpy.context.view_layer.update()
    return bpy


def test_add_crowd_duplicates_the_character_with_shared_clips_and_a_goal_each(demo):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    source = settings.character
    bpy.context.scene.cursor.location = (3.0, -2.0, 0.0)
    assert bpy.ops.motion_planner.add_crowd(count=12, spread=9.0, seed=5) == {'FINISHED'}
    first = settings.crowd
    members = members_of(bpy)
    assert len(members) == 12 and source not in members
    assert all(m.data == source.data for m in members)  # linked: the clips' skeleton is shared
    goals = [m.motion_planner.goal for m in members]
    assert len(set(goals)) == 12 and all(g.type == 'EMPTY' for g in goals)
    positions = np.array([tuple(m.location)[:2] for m in members])
    assert np.all(np.abs(positions - (3.0, -2.0)) <= 4.5 + 1e-6)
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1) + np.eye(12) * 99
    assert gaps.min() >= 2 * settings.character_radius  # no two start touching
    for member in members:
        (body,) = [c for c in member.children if c.type == 'MESH']
        assert body.data == source.children[0].data
        assert [m.object for m in body.modifiers if m.type == 'ARMATURE'] == [member]
        assert not member.animation_data or not len(member.animation_data.nla_tracks)
    assert 'UNDO' in bpy.types.MOTION_PLANNER_OT_add_crowd.bl_options
    # again: a second crowd, the first one left as it was
    assert bpy.ops.motion_planner.add_crowd(count=3, spread=5.0, seed=1) == {'FINISHED'}
    assert settings.crowd != first and len(members_of(bpy)) == 3
    assert len([o for o in first.all_objects if o.type == 'ARMATURE']) == 12


def test_add_crowd_starts_and_goals_keep_clear_of_the_obstacles(demo):
    """Members and goals scattered among boxes keep 20 cm between their disks and every box."""
    bpy = demo
    settings = bpy.context.scene.motion_planner
    for x, y in ((-2.0, -2.0), (0.0, 1.5), (2.0, -1.0), (-1.5, 2.5)):
        bpy.context.scene.cursor.location = (x, y, 0.0)
        assert bpy.ops.motion_planner.add_obstacle(size_x=1.5, size_y=1.5, height=1.0) == {'FINISHED'}
    bpy.context.scene.cursor.location = (0.0, 0.0, 0.0)
    assert bpy.ops.motion_planner.add_crowd(count=10, spread=9.0, seed=7) == {'FINISHED'}
    members = members_of(bpy)
    points = [tuple(m.location)[:2] for m in members] + [tuple(m.motion_planner.goal.location)[:2] for m in members]
    for px, py in points:
        for box in settings.obstacles.objects:
            dx, dy = max(abs(px - box.location.x) - 0.75, 0.0), max(abs(py - box.location.y) - 0.75, 0.0)
            assert math.hypot(dx, dy) >= settings.character_radius + 0.2 - 1e-6


def test_add_crowd_refuses_a_count_that_does_not_fit(demo):
    bpy = demo
    objects = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="do not fit in 1 x 1"):
        bpy.ops.motion_planner.add_crowd(count=30, spread=1.0)
    assert len(bpy.data.objects) == objects and bpy.context.scene.motion_planner.crowd is None


def test_the_crowd_problem_reads_each_members_start_goal_and_variety(crossing, tmp_path):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    a, b, c, d = members_of(bpy)
    b.motion_planner.start_delay = 1.5
    c.motion_planner.speed_scale = 1.2
    d.motion_planner.radius = 0.4
    data = crowd_problem(bpy, tmp_path)
    assert data["format"] == "motion-planner-crowd/1"
    assert [c["name"] for c in data["characters"]] == [m.name for m in (a, b, c, d)]
    entry = {e["name"]: e for e in data["characters"]}
    assert entry[a.name]["position"] == pytest.approx([-5.0, 0.5], abs=1e-5)
    assert entry[a.name]["heading"] == pytest.approx(0.0, abs=1e-4)
    assert entry[b.name]["heading"] % 360 == pytest.approx(180.0, abs=1e-4)
    assert entry[a.name]["goal"]["position"] == pytest.approx([5.0, 0.5], abs=1e-5)
    assert entry[b.name]["start_time"] == pytest.approx(1.5)
    assert entry[c.name]["speed_scale"] == pytest.approx(1.2)
    assert entry[d.name]["radius"] == pytest.approx(0.4) and entry[a.name]["radius"] == pytest.approx(0.3)
    assert {m["name"] for m in data["motions"]} == {m.name for m in settings.motions}
    assert core_crowd.parse_crowd(data) is not None


def test_a_members_goal_follows_the_characters_goal_rules_and_names_the_member(crossing, tmp_path):
    """Arrive Facing Goal and End at Rest read each member's goal as they read the character's."""
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    settings.goal_use_heading, settings.goal_end_at_rest = True, True
    a, b, c, d = members_of(bpy)
    a.motion_planner.goal.rotation_euler = (0.0, 0.0, math.radians(90.0))  # its -Y front faces +X: yaw 0
    goal = {e["name"]: e["goal"] for e in crowd_problem(bpy, tmp_path)["characters"]}[a.name]
    assert goal["heading"] == pytest.approx(0.0, abs=1e-4)
    assert goal["motions"] == [m.name for m in settings.motions if m.kind == 'IDLE'] != []
    assert goal["radius"] == pytest.approx(settings.goal_radius)
    c.motion_planner.goal.rotation_euler = (math.radians(90.0), 0.0, 0.0)  # its -Y front points down
    message = f"the goal \"{c.motion_planner.goal.name}\" of \"{c.name}\" points its forward axis straight up"
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.motion_planner.export_problem(filepath=str(tmp_path / "down.json"), crowd=True)


def _break(bpy, breakage):
    settings = bpy.context.scene.motion_planner
    a, b, c, d = members_of(bpy)
    if breakage == "no goal":
        c.motion_planner.goal = None
        return c.name
    if breakage == "touching starts":  # 7.43 m from c: a disk of 7.2 m reaches c's, no one else's
        a.motion_planner.radius = 7.2
        return f"\"{a.name}\" and \"{c.name}\" start touching"
    if breakage == "skeleton":
        d.data = d.data.copy()
        bpy.context.view_layer.objects.active = d
        bpy.ops.object.mode_set(mode='EDIT')
        for name in ("toe.L", "foot.L"):
            d.data.edit_bones.remove(d.data.edit_bones[name])
        bpy.ops.object.mode_set(mode='OBJECT')
        return f"\"{d.name}\" does not have the motion library's skeleton: it lacks the bones foot.L, toe.L"
    if breakage == "empty crowd":
        empty = bpy.data.collections.new("No one")
        bpy.context.scene.collection.children.link(empty)
        settings.crowd = empty
        return "\"No one\" holds no armatures"
    raise AssertionError(breakage)


@pytest.mark.parametrize("breakage", ["no goal", "touching starts", "skeleton", "empty crowd"])
def test_bad_crowds_are_refused_by_name_and_change_nothing(crossing, breakage):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    plan, report = settings.last_crowd_plan, settings.last_crowd_report
    tracks = {m.name: [t.name for t in m.animation_data.nla_tracks] for m in members_of(bpy)}
    preview = sorted(o.name for o in bpy.data.collections["Motion Planner Crowd Preview"].objects)
    message = _break(bpy, breakage)
    objects = sorted(o.name for o in bpy.data.objects)
    for operator in ("plan_crowd", "bake_crowd"):
        if breakage == "empty crowd" and operator == "bake_crowd":
            continue  # its poll sees the plan of another crowd: checked below
        with pytest.raises(RuntimeError, match=message):
            getattr(bpy.ops.motion_planner, operator)()
        assert settings.last_crowd_plan == plan and settings.last_crowd_report == report
        assert sorted(o.name for o in bpy.data.objects) == objects
        assert sorted(o.name for o in bpy.data.collections["Motion Planner Crowd Preview"].objects) == preview
    for name, names in tracks.items():
        assert [t.name for t in bpy.data.objects[name].animation_data.nla_tracks] == names


def test_the_crowd_operators_are_undoable(blender):
    for name in ("add_crowd", "plan_crowd", "bake_crowd"):
        assert 'UNDO' in getattr(blender.types, f"MOTION_PLANNER_OT_{name}").bl_options, name


def test_a_member_added_since_the_plan_is_not_baked_blind(crossing):
    bpy = crossing
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    newcomer = scene_module(bpy, "crowds").duplicate_character(settings.character, settings.crowd, "Newcomer")
    newcomer.location = (0.0, -12.0, 0.0)
    newcomer.motion_planner.goal = scene_module(bpy, "crowds").add_goal_empty(settings.crowd, "Its goal", 3, -12)
    with pytest.raises(RuntimeError, match=r"members the last crowd plan does not know \(Newcomer\)"):
        bpy.ops.motion_planner.bake_crowd()
    assert settings.last_crowd_report == ""


def test_a_crowd_export_before_the_bake_says_what_to_press(crossing, tmp_path):
    with pytest.raises(RuntimeError, match=r"Bake to the timeline first \(or, for the crowd, Bake Crowd\)"):
        crossing.ops.motion_planner.export(filepath=str(tmp_path / "c.glb"), crowd=True)
    assert not list(tmp_path.iterdir())


def test_plan_crowd_without_a_crowd_says_what_to_set(demo):
    with pytest.raises(RuntimeError, match="Set the crowd"):
        demo.ops.motion_planner.plan_crowd()
    with pytest.raises(RuntimeError, match="Set the crowd first"):
        demo.ops.motion_planner.bake_crowd()


def test_plan_bake_and_clear_a_crossing_crowd(crossing, tmp_path):
    bpy = crossing
    scene = bpy.context.scene
    settings = scene.motion_planner
    members = members_of(bpy)
    starts = {m.name: np.array(m.matrix_world) for m in members}
    data = crowd_problem(bpy, tmp_path)
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    plan = json.loads(settings.last_crowd_plan)
    assert plan["format"] == "motion-planner-crowd-plan/1" and plan["status"] == "found"
    assert core_crowd.validate_crowd(data, plan) == []
    assert (settings.crowd_status.found, settings.crowd_status.characters) == (4, 4)
    preview = bpy.data.collections["Motion Planner Crowd Preview"]
    assert sorted(o.name for o in preview.objects) == sorted(f"MP Crowd Preview {m.name}" for m in members)
    colours = {tuple(round(c, 3) for c in o.data.materials[0].diffuse_color) for o in preview.objects}
    assert len(colours) == 4

    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    report = json.loads(settings.last_crowd_report)
    assert [r["name"] for r in report["characters"]] == [m.name for m in members]
    assert report["not_baked"] == []
    assert report["min_separation_m"] >= -0.01
    for entry, character in zip(plan["characters"], report["characters"]):
        assert character["plan_deviation_max_m"] < 0.001
        assert character["strips"] == len(entry["segments"])
        assert character["foot_skate_ratio"] - character["clip_skate_ratio"] < 0.02
    fps = scene.render.fps / scene.render.fps_base
    assert scene.frame_end == max(math.ceil(scene.frame_start + e["duration"] * fps - 1e-6) for e in plan["characters"])
    # the gap the report gives is the one the evaluated scene has
    radius = {c["name"]: c["radius"] for c in data["characters"]}
    smallest = math.inf
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        for i, m in enumerate(members):
            for n in members[i + 1 :]:
                gap = (m.matrix_world.translation.xy - n.matrix_world.translation.xy).length
                smallest = min(smallest, gap - radius[m.name] - radius[n.name])
    assert smallest == pytest.approx(report["min_separation_m"], abs=1e-6)
    for character in report["characters"]:
        assert {"min_clearance_m", "pose_pop_ratio", "per_strip"} <= set(character)

    assert bpy.ops.motion_planner.clear() == {'FINISHED'}
    assert "Motion Planner Crowd Preview" not in bpy.data.collections
    assert settings.last_crowd_plan == "" and settings.last_crowd_report == ""
    assert not [a.name for a in bpy.data.actions if a.name.startswith("MP Bake")]
    for m in members:
        assert not [t.name for t in m.animation_data.nla_tracks]
        assert np.allclose(np.array(m.matrix_world), starts[m.name], atol=1e-6)


def bake_state(bpy, armature):
    return [
        (t.name, [(s.name, s.action.name, round(s.frame_start, 4), round(s.frame_end, 4)) for s in t.strips])
        for t in armature.animation_data.nla_tracks
    ]


def test_replanning_and_rebaking_replace_only_the_crowds_own_results(crossing):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    bpy.context.scene.cursor.location = (0.0, -9.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    settings.character.location = (-8.0, -9.0, 0.0)
    crowd = settings.crowd
    settings.crowd = None  # the character's own bake first
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    settings.crowd = crowd
    single = bake_state(bpy, settings.character), settings.last_plan, settings.last_report

    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    first = {m.name: bake_state(bpy, m) for m in members_of(bpy)}
    objects = sorted(o.name for o in bpy.data.objects)
    assert settings.crowd_status.baked == len(first)
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    assert settings.crowd_status.baked == 0  # the status no longer shows the old plan's bake under the new plan
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    assert {m.name: bake_state(bpy, m) for m in members_of(bpy)} == first
    assert sorted(o.name for o in bpy.data.objects) == objects
    assert (bake_state(bpy, settings.character), settings.last_plan, settings.last_report) == single
    assert "Motion Planner Preview" in bpy.data.collections  # the character's preview stays


def test_start_delay_and_speed_scale_reach_the_plan_and_the_bake(crossing):
    bpy = crossing
    scene = bpy.context.scene
    settings = scene.motion_planner
    a, b, c, d = members_of(bpy)
    a.motion_planner.start_delay = 1.0
    c.motion_planner.speed_scale = 1.25
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    plan = {e["name"]: e for e in json.loads(settings.last_crowd_plan)["characters"]}
    assert plan[a.name]["segments"][0]["start_time"] == pytest.approx(1.0)
    library = {m.name: [float(v) for v in m.speeds.split()] for m in settings.motions}
    for segment in plan[c.name]["segments"]:
        assert any(math.isclose(segment["speed"], 1.25 * v, rel_tol=1e-9) for v in library[segment["motion"]])
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    fps = scene.render.fps / scene.render.fps_base
    scene.frame_set(scene.frame_start)
    start = a.matrix_world.copy()
    for frame in range(scene.frame_start, scene.frame_start + int(fps) - 1):  # it stands through its delay
        scene.frame_set(frame)
        assert np.allclose(np.array(a.matrix_world), np.array(start), atol=1e-6)
    assert tuple(start.translation.xy) == pytest.approx((-5.0, 0.5), abs=1e-5)


def test_a_partial_crowd_bakes_the_ones_found_and_lists_the_others(crossing):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    a, b, c, d = members_of(bpy)
    settings.time_limit = 2.0
    for x, y, sx, sy in ((0, 6.2, 2.6, 0.2), (0, 3.8, 2.6, 0.2), (-1.2, 5, 0.2, 2.6), (1.2, 5, 0.2, 2.6)):
        bpy.context.scene.cursor.location = (x, y, 0.0)  # walls round c's goal
        assert bpy.ops.motion_planner.add_obstacle(size_x=sx, size_y=sy, height=2.0) == {'FINISHED'}
    c.motion_planner.goal.location = (0.0, 5.0, 0.0)
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    plan = json.loads(settings.last_crowd_plan)
    assert plan["status"] == "partial"
    statuses = {e["name"]: e["status"] for e in plan["characters"]}
    assert statuses[c.name] != "found" and all(statuses[m.name] == "found" for m in (a, b, d))
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    report = json.loads(settings.last_crowd_report)
    assert [r["name"] for r in report["characters"]] == [a.name, b.name, d.name]
    (left_out,) = report["not_baked"]
    assert left_out["name"] == c.name and left_out["status"] == statuses[c.name] and left_out["message"]
    assert not c.animation_data or not [t for t in c.animation_data.nla_tracks if t.name.startswith("MP Bake")]
    assert c.name in settings.crowd_status.failed
    # walled off, c never moves in the plan either, and the others keep clear of where it stands
    assert not next(e for e in plan["characters"] if e["name"] == c.name)["segments"]
    assert report["min_separation_m"] >= -0.01


def test_the_planner_run_off_the_ui_thread_stops_when_cancelled(crossing, tmp_path):
    """What the modal Plan Crowd runs: the core's planner in a thread, which Esc (cancel) stops."""
    bpy = crossing
    run = operators_module(bpy, "crowd")._CrowdRun(crowd_problem(bpy, tmp_path))
    run.cancelled = True
    run.thread.start()
    run.thread.join(60)
    assert run.error is None and run.result["status"] == "cancelled"
    run = operators_module(bpy, "crowd")._CrowdRun(crowd_problem(bpy, tmp_path))
    run.thread.start()
    run.thread.join(120)
    assert run.result["status"] == "found" and (run.done, run.total) == (4, 4)


def test_the_crowd_export_has_one_animation_per_member(crossing, tmp_path):
    bpy = crossing
    scene = bpy.context.scene
    settings = scene.motion_planner
    members = members_of(bpy)
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    export_formats = sys.modules[f"{blender_env.module_name()}.animation.export_formats"]
    names = {m.name: f"{m.name}_{scene.name}".replace(" ", "_") for m in members}
    objects = sorted(o.name for o in bpy.data.objects)

    path = tmp_path / "crowd.glb"
    assert bpy.ops.motion_planner.export(filepath=str(path), format='GLTF', crowd=True) == {'FINISHED'}
    gltf, _ = export_formats.read_glb(path)
    animations = {a["name"]: a for a in gltf["animations"]}
    assert sorted(animations) == sorted(names.values())
    nodes = gltf["nodes"]
    for member in members:  # each animation moves its own member's node and bones, nobody else's
        animated = {nodes[c["target"]["node"]]["name"] for c in animations[names[member.name]]["channels"]}
        assert member.name in animated
        assert not animated & ({m.name for m in members} - {member.name})
    assert sorted(o.name for o in bpy.data.objects) == objects
    report = outside_tools.gltf_validate(path)
    assert (report["issues"]["numErrors"], report["issues"]["numWarnings"]) == (0, 0), report["issues"]["messages"]
    assert report["info"]["animationCount"] == len(members)

    # FBX: one take of the whole crowd (a take is whole-scene), in which every member moves as baked
    path = tmp_path / "crowd.fbx"
    kept = scene.name, scene.frame_start, scene.frame_end
    assert bpy.ops.motion_planner.export(filepath=str(path), format='FBX', crowd=True) == {'FINISHED'}
    assert (scene.name, scene.frame_start, scene.frame_end) == kept
    assert sorted(o.name for o in bpy.data.objects) == objects
    root = fbx_reader.read(path)
    (objects_node,) = root.find("Objects")
    stacks = [n.properties[1].split("\x00")[0] for n in objects_node.children if n.name == "AnimationStack"]
    assert stacks == [f"{settings.crowd.name}_{scene.name}"]
    # the take starts at time 0 on the first baked frame, as the character's FBX and the crowd's glTF do
    ktime = 46186158000  # FBX time units per second
    fps = scene.render.fps / scene.render.fps_base
    times = [np.asarray(n.find("KeyTime")[0].properties[0], np.int64) for n in objects_node.find("AnimationCurve")]
    assert min(int(t[0]) for t in times) == 0
    span_s = (scene.frame_end - scene.frame_start) / fps
    assert max(int(t[-1]) for t in times) == pytest.approx(span_s * ktime, rel=1e-6)
    (stack,) = objects_node.find("AnimationStack")
    span = {p.properties[0]: p.properties[4] for p in stack.find("Properties70")[0].find("P")}
    assert span.get("LocalStart", 0) == 0 and span.get("ReferenceStart", 0) == 0, span
    frames = (scene.frame_start, (scene.frame_start + scene.frame_end) // 2, scene.frame_end)
    baked = {}
    for frame in frames:
        scene.frame_set(frame)
        baked[frame] = {m.name: tuple(m.matrix_world.translation) for m in members}
    before = set(bpy.data.objects)
    assert bpy.ops.import_scene.fbx(filepath=str(path), anim_offset=0.0) == {'FINISHED'}
    imported = {o.name.rsplit(".", 1)[0]: o for o in set(bpy.data.objects) - before if o.type == 'ARMATURE'}
    assert sorted(imported) == sorted(m.name for m in members)
    for frame in frames:
        scene.frame_set(frame - kept[1])  # the file's time 0 is the first baked frame
        for name, obj in imported.items():
            assert tuple(obj.matrix_world.translation) == pytest.approx(baked[frame][name], abs=0.001), (name, frame)


def test_each_members_plan_passes_the_single_character_checks(crossing, tmp_path):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    data = crowd_problem(bpy, tmp_path)
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    plan = json.loads(settings.last_crowd_plan)
    crowd = core_crowd.parse_crowd(data)
    assert [c.name for c in crowd.characters] == [m.name for m in members_of(bpy)]
    for i in range(len(members_of(bpy))):
        assert check_plan(core_crowd.character_problem(crowd, i), core_crowd.character_plan(plan, i)) == []


def modal_plan_crowd(bpy, run):
    """Plan Crowd's modal methods on a stand-in operator, started on ``run`` as invoke starts it (None: not
    started, for its other methods)."""
    op, context = stand_in(bpy, bpy.types.MOTION_PLANNER_OT_plan_crowd, _run=run, _scene=bpy.context.scene)
    if run is not None:
        assert op._begin_modal(context, run.total) == {'RUNNING_MODAL'}
    return op, context


def held_run(bpy, data):
    """A planner run whose progress waits after the first member until released or cancelled."""
    run = operators_module(bpy, "crowd")._CrowdRun(data)
    release = threading.Event()
    original = run._progress

    def progress(done, total, name):
        original(done, total, name)
        while not (release.is_set() or run.cancelled):
            time.sleep(0.005)

    run._progress = progress
    return run, release


def test_the_modal_plan_crowd_shows_progress_then_keeps_the_plan(crossing, tmp_path):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    run, release = held_run(bpy, crowd_problem(bpy, tmp_path))
    op, context = modal_plan_crowd(bpy, run)
    timer, other = event("TIMER"), event("MOUSEMOVE")
    run.thread.start()
    while run.done == 0:
        time.sleep(0.005)
    assert op.modal(context, other) == {'PASS_THROUGH'}
    assert op.modal(context, timer) == {'RUNNING_MODAL'}
    assert context.workspace.status[-1].startswith("Planning the crowd: 1 of 4 characters, last ")
    run.since -= 5.0  # a long search for the next member shows how long it has taken
    assert op.modal(context, timer) == {'RUNNING_MODAL'}
    assert context.workspace.status[-1].endswith("; the next for 5 s (Esc to cancel)")
    assert ("progress", 1) in context.window_manager.calls and settings.last_crowd_plan == ""
    # one run at a time, and no bake of a plan that is still coming
    assert not bpy.ops.motion_planner.plan_crowd.poll() and not bpy.ops.motion_planner.bake_crowd.poll()
    # nor clearing under it: the plan would land on the cleared scene
    with pytest.raises(RuntimeError, match=r"The crowd is being planned \(Esc cancels it\)"):
        bpy.ops.motion_planner.clear()
    release.set()
    run.thread.join(60)
    assert op.modal(context, timer) == {'FINISHED'}
    assert not is_running("motion_planner.plan_crowd") and bpy.ops.motion_planner.plan_crowd.poll()
    assert bpy.ops.motion_planner.clear.poll()
    assert json.loads(settings.last_crowd_plan)["status"] == "found"
    assert "Motion Planner Crowd Preview" in bpy.data.collections
    assert_nothing_left(context)


@pytest.mark.parametrize("how", ["escape", "blender ends it"])
def test_escape_or_cancel_stops_the_planner_and_leaves_the_scene_as_it_was(crossing, tmp_path, how):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    objects = sorted(o.name for o in bpy.data.objects)
    run, _ = held_run(bpy, crowd_problem(bpy, tmp_path))
    op, context = modal_plan_crowd(bpy, run)
    run.thread.start()
    while run.done == 0:
        time.sleep(0.005)
    end_run(op, context, how, "Crowd planning cancelled; the scene is as it was")
    assert not run.thread.is_alive() and run.result["status"] == "cancelled"
    assert settings.last_crowd_plan == "" and "Motion Planner Crowd Preview" not in bpy.data.collections
    assert sorted(o.name for o in bpy.data.objects) == objects
    assert_nothing_left(context)


def test_a_plan_the_crowd_checker_refuses_is_kept_with_a_warning_that_says_why(crossing, tmp_path):
    bpy = crossing
    settings = bpy.context.scene.motion_planner
    data = crowd_problem(bpy, tmp_path)
    plan = core_crowd.plan_crowd(data)
    a, b = plan["characters"][:2]
    b["segments"] = [dict(s) for s in a["segments"]]  # b walks a's way at a's time: they overlap
    b.update({k: a[k] for k in ("cost", "duration", "end")})
    op, context = modal_plan_crowd(bpy, None)
    assert op._end(context, data, plan) == {'FINISHED'}
    ((level, text),) = op.reports
    assert level == {'WARNING'} and "the crowd checker finds" in text and f"\"{b['name']}\"" in text
    assert settings.crowd_status.check.startswith("characters[1]")
    plan = core_crowd.plan_crowd(data)
    op, context = modal_plan_crowd(bpy, None)
    assert op._end(context, data, plan) == {'FINISHED'} and settings.crowd_status.check == ""


def test_a_crowd_plan_or_report_set_by_a_script_updates_what_the_panel_shows(blender):
    settings = blender.context.scene.motion_planner
    plan = {
        "format": "motion-planner-crowd-plan/1",
        "status": "partial",
        "message": "1 of 2 found",
        "characters": [{"name": "A", "status": "found"}, {"name": "B", "status": "no_path"}],
        "stats": {"seconds": 1.5},
    }
    settings.last_crowd_plan = json.dumps(plan)
    status = settings.crowd_status
    assert (status.plan_status, status.characters, status.found) == ("partial", 2, 1)
    assert status.plan_seconds == pytest.approx(1.5)
    settings.last_crowd_report = json.dumps(
        {
            "characters": [{"name": "A"}],
            "min_separation_m": 0.25,
            "plan_deviation_max_m": 1e-6,
            "not_baked": [{"name": "B", "status": "no_path", "message": "boxed"}],
        }
    )
    assert (status.baked, status.failed) == (1, "B (no_path: boxed)")
    assert status.min_separation == pytest.approx(0.25)
    settings.last_crowd_plan = json.dumps(plan)  # a new plan: the old bake's figures go
    assert (status.baked, status.failed) == (0, "")
    settings.last_crowd_plan = ""
    assert (status.plan_status, status.characters) == ("", 0)
