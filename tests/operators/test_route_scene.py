"""Routes in Blender (issue #15): waypoint empties and a route curve of any kind read into the problem,
planned, previewed and baked with the baked root inside the corridor; bad input named and refused."""

import importlib.util
import json
import math
import types

import numpy as np
import pytest
from paths import REPO_ROOT

from motion_planner import parse_problem
from motion_planner.route import polyline_distance
from motion_planner.validate import check_plan

pytestmark = pytest.mark.blender

WINDING = [(0, 0, 0), (0, -6, 0), (4, -9, 0), (8, -6, 0), (8, 0, 0), (12, 3, 0)]  # the demo faces -Y


def route_curve(bpy, points=WINDING, kind='BEZIER', name="Path"):
    data = bpy.data.curves.new(name, 'CURVE')
    data.dimensions = '3D'
    spline = data.splines.new(kind)
    if kind == 'BEZIER':
        spline.bezier_points.add(len(points) - 1)
        for point, co in zip(spline.bezier_points, points):
            point.co = co
            point.handle_left_type = point.handle_right_type = 'AUTO'
    else:
        spline.points.add(len(points) - 1)
        for point, co in zip(spline.points, points):
            point.co = (*co, 1.0)
        if kind == 'NURBS':
            spline.use_endpoint_u = True
            spline.order_u = 4
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def exported(bpy, tmp_path):
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    data = json.loads(path.read_text())
    return data, parse_problem(data)


@pytest.fixture
def demo(blender):
    assert blender.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    return blender


def dense_curve(bpy, obj):
    """The curve's own points at a resolution far finer than the route reader uses, in world space."""
    data = obj.data
    saved = data.resolution_u, data.bevel_depth
    data.resolution_u, data.bevel_depth = 256, 0.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    co = np.array([evaluated.matrix_world @ v.co for v in mesh.vertices])[:, :2]
    evaluated.to_mesh_clear()
    data.resolution_u, data.bevel_depth = saved
    return co


def test_a_route_curve_is_planned_previewed_baked_and_the_baked_root_stays_in_the_corridor(demo, tmp_path):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    curve = route_curve(bpy)
    settings.route_curve, settings.route_half_width = curve, 1.0
    assert settings.goal is None
    data, problem = exported(bpy, tmp_path)
    assert data["corridor"]["half_width"] == 1.0
    assert data["goal"]["position"] == pytest.approx([12.0, 3.0], abs=1e-6)  # no goal empty: the curve's end
    assert curve.data.resolution_u == 12  # put back after the read
    # at most 10 cm of chord error against the curve itself
    assert polyline_distance(problem.corridor.points, *dense_curve(bpy, curve).T).max() <= 0.1

    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    plan = json.loads(settings.last_plan)
    assert check_plan(problem, plan) == []
    preview = bpy.data.collections["Motion Planner Preview"]
    assert "MP Preview Corridor" in preview.objects
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}  # re-planning replaces the preview
    assert [o.name for o in bpy.data.collections["Motion Planner Preview"].objects].count("MP Preview Corridor") == 1

    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    report = json.loads(settings.last_report)
    assert report["foot_skate_ratio"] - report["clip_skate_ratio"] < 0.02
    scene, armature = bpy.context.scene, settings.character
    roots = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        roots.append(tuple(armature.matrix_world.translation)[:2])
    roots = np.array(roots)
    assert len(roots) > 200
    offsets = polyline_distance(problem.corridor.points, roots[:, 0], roots[:, 1])
    assert offsets.max() <= 1.0 + 0.01
    assert report["route_offset_max_m"] == pytest.approx(offsets.max(), abs=1e-3)  # the report says how far
    assert np.hypot(*(roots[-1] - [12.0, 3.0])) <= settings.goal_radius + 0.01

    assert bpy.ops.motion_planner.clear() == {'FINISHED'}
    assert "MP Preview Corridor" not in bpy.data.objects
    assert not [m.name for m in bpy.data.materials if m.name.startswith("MP Preview")]  # no orphans left
    assert "Path" in bpy.data.objects and settings.route_curve == curve


def test_the_issue_target_a_50_m_route_with_3_m_hairpins_bakes_inside_its_1_m_corridor_without_added_skate(demo):
    """The serpentine of the core tests (6 m straights, U-turns of 3 m radius), turned to start along the
    demo character's -Y: planned, baked, and the baked root read back every frame."""
    from motion_planner.families import winding_route

    bpy = demo
    pieces, side = [], 1
    for _ in range(4):
        pieces += [("straight", 6.0), ("arc", 3.0, side * 180.0)]
        side = -side
    points = np.array(winding_route(pieces))
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    points = points[arc <= 50.0] @ np.array([[0.0, -1.0], [1.0, 0.0]])  # +X -> -Y
    settings = bpy.context.scene.motion_planner
    settings.route_curve = route_curve(bpy, [(x, y, 0.0) for x, y in points], 'POLY', name="Serpentine")
    settings.route_half_width = 1.0
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    plan = json.loads(settings.last_plan)
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    report = json.loads(settings.last_report)
    assert report["plan_deviation_max_m"] < 0.001
    assert report["foot_skate_ratio"] - report["clip_skate_ratio"] < 0.02
    scene, armature = bpy.context.scene, settings.character
    roots = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        roots.append(tuple(armature.matrix_world.translation)[:2])
    roots = np.array(roots)
    assert len(roots) >= plan["duration"] * 24 - 2
    assert polyline_distance(points, roots[:, 0], roots[:, 1]).max() <= 1.0 + 0.01


@pytest.mark.parametrize("kind", ['NURBS', 'POLY'])
def test_nurbs_and_poly_curves_with_a_transform_and_a_modifier_are_read_in_world_space(demo, tmp_path, kind):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    curve = route_curve(bpy, [(0, 0, 0), (0, -4, 0), (3, -6, 0), (6, -4, 0)], kind)
    curve.location = (0.0, 0.0, 0.0)
    curve.scale = (1.5, 1.5, 1.0)
    modifier = curve.modifiers.new("Bend", 'SIMPLE_DEFORM')
    modifier.deform_method, modifier.angle, modifier.deform_axis = 'BEND', math.radians(20), 'Z'
    curve.data.bevel_depth = 0.3  # a thick curve: the route is still its centre line
    settings.route_curve, settings.route_half_width = curve, 1.5
    data, problem = exported(bpy, tmp_path)
    assert curve.data.bevel_depth == pytest.approx(0.3)
    evaluated = dense_curve(bpy, curve) if kind == 'NURBS' else None
    if evaluated is not None:
        assert polyline_distance(problem.corridor.points, *evaluated.T).max() <= 0.1
    assert abs(data["corridor"]["points"][-1][1]) > 4.0  # scaled and bent, not the raw control points
    assert data["corridor"]["points"][-1] != pytest.approx([6.0 * 1.5, -4.0 * 1.5], abs=1e-3)
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert check_plan(problem, json.loads(settings.last_plan)) == []


def test_waypoints_are_added_at_the_cursor_taken_in_name_order_and_passed_in_order(demo, tmp_path):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    bpy.context.scene.cursor.location = (9.0, -3.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    for x, y in ((0.0, -4.0), (5.0, -6.0), (5.0, 0.0)):
        bpy.context.scene.cursor.location = (x, y, 0.0)
        assert bpy.ops.motion_planner.add_waypoint() == {'FINISHED'}
    assert settings.waypoints.name == "Waypoints"
    assert bpy.types.MOTION_PLANNER_OT_add_waypoint.bl_options >= {'REGISTER', 'UNDO'}
    names = [o.name for o in settings.waypoints.objects]
    assert names == sorted(names) and len(names) == 3
    settings.waypoints.objects[names[1]].motion_planner.waypoint_radius = 0.8
    data, problem = exported(bpy, tmp_path)
    assert [w["name"] for w in data["waypoints"]] == names
    assert [w["radius"] for w in data["waypoints"]] == pytest.approx([0.5, 0.8, 0.5])
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    plan = json.loads(settings.last_plan)
    assert check_plan(problem, plan) == [] and plan["waypoints_passed"] == sorted(plan["waypoints_passed"])
    assert len(plan["waypoints_passed"]) == 3
    record = []
    bpy.types.MOTION_PLANNER_PT_status.draw(types.SimpleNamespace(layout=_recording_layout()(bpy, record)), bpy.context)
    assert ("label", "Passed 3 waypoints in order") in record
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    frames = json.loads(settings.last_report)["waypoint_frames"]
    assert len(frames) == 3 and frames == sorted(frames)
    scene, armature = bpy.context.scene, settings.character
    for frame, waypoint in zip(frames, problem.waypoints):  # the root is in each waypoint at its frame
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=frame - whole)
        root = armature.matrix_world.translation
        assert math.hypot(root.x - waypoint.position[0], root.y - waypoint.position[1]) <= waypoint.radius + 1e-3


def test_the_scene_unit_scale_is_honoured(demo, tmp_path):
    bpy = demo
    scene = bpy.context.scene
    scene.unit_settings.system, scene.unit_settings.scale_length = 'METRIC', 2.0
    settings = scene.motion_planner
    settings.route_curve, settings.route_half_width = route_curve(bpy, [(0, 0, 0), (0, -5, 0)], 'POLY'), 0.5
    data, _ = exported(bpy, tmp_path)
    assert data["corridor"]["points"][-1] == pytest.approx([0.0, -10.0])
    assert data["corridor"]["half_width"] == pytest.approx(1.0)


def _refused(bpy, words):
    settings = bpy.context.scene.motion_planner
    before = settings.last_plan
    with pytest.raises(RuntimeError) as error:  # a CANCELLED operator's ERROR report raises in background
        bpy.ops.motion_planner.plan_path()
    for word in words:
        assert word in str(error.value)
    assert settings.last_plan == before and "Motion Planner Preview" not in bpy.data.collections


def test_bad_routes_are_refused_naming_the_object(demo):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    one = route_curve(bpy, [(0, -3, 0)], 'POLY', name="Stub")
    settings.route_curve = one
    _refused(bpy, ['"Stub"', "only 1 point"])

    mesh = bpy.data.objects.new("Lawn", bpy.data.meshes.new("Lawn"))
    bpy.context.scene.collection.objects.link(mesh)
    settings.route_curve = mesh
    _refused(bpy, ['"Lawn"', "not a curve"])

    settings.route_curve = route_curve(bpy, name="Track")
    for width in (-0.5, 0.0):
        settings.route_half_width = width
        _refused(bpy, ['"Track"', "set Half Width above 0"])

    settings.route_half_width = 1.0
    settings.route_curve = route_curve(bpy, [(5, 0, 0), (5, -6, 0)], 'POLY', name="Away")
    _refused(bpy, ['route curve "Away"', "does not contain the start"])

    settings.route_curve = None
    bpy.context.scene.cursor.location = (0.0, -4.0, 0.0)
    assert bpy.ops.motion_planner.add_waypoint() == {'FINISHED'}
    bpy.context.scene.cursor.location = (0.0, -8.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    bpy.context.scene.cursor.location = (0.0, -4.0, 0.0)
    assert bpy.ops.motion_planner.add_obstacle(size_x=2.0, size_y=2.0, height=1.0) == {'FINISHED'}
    obstacle = settings.obstacles.objects[-1]
    obstacle.name = "Fountain"
    _refused(bpy, ['waypoint "Waypoint 001"', 'obstacle "Fountain"'])
    with pytest.raises(RuntimeError) as error:
        bpy.ops.motion_planner.plan_path()
    assert str(error.value).count('"Waypoint 001"') == 1  # named once, not once by the scene and once by the core


def test_routes_that_cannot_be_read_or_end_at_the_start_are_refused_naming_the_curve(demo):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    empty = route_curve(bpy, [(0, -3, 0), (0, -6, 0)], 'POLY', name="Emptied")
    empty.data.splines.clear()
    settings.route_curve = empty
    _refused(bpy, ['"Emptied"', "has no points"])

    gone = route_curve(bpy, name="Gone")
    settings.route_curve = gone
    bpy.context.scene.collection.objects.unlink(gone)  # deleted in the viewport: the field still holds it
    _refused(bpy, ['"Gone"', "not in this scene"])

    back = route_curve(bpy, [(6, -6, 0), (0, -6, 0), (0, 0, 0)], 'POLY', name="Backwards")
    settings.route_curve = back  # drawn from the far end to the character, no goal empty
    _refused(bpy, ['route curve "Backwards" ends where the character stands', "Switch Direction"])


def test_waypoints_are_taken_in_the_outliners_name_order_and_added_after_the_last(demo, tmp_path):
    bpy = demo
    settings = bpy.context.scene.motion_planner
    for y in (-2.0, -4.0, -6.0):
        bpy.context.scene.cursor.location = (0.0, y, 0.0)
        assert bpy.ops.motion_planner.add_waypoint() == {'FINISHED'}
    first, second, third = (settings.waypoints.objects[f"Waypoint 00{i}"] for i in (1, 2, 3))
    bpy.data.objects.remove(first)
    bpy.data.objects.remove(second)
    bpy.context.scene.cursor.location = (0.0, -8.0, 0.0)
    assert bpy.ops.motion_planner.add_waypoint() == {'FINISHED'}
    data, _ = exported(bpy, tmp_path)
    assert [w["name"] for w in data["waypoints"]] == ["Waypoint 003", "Waypoint 004"]  # the new one comes last
    for obj, name in ((third, "WP 10"), (settings.waypoints.objects["Waypoint 004"], "WP 2")):
        obj.name = name
    data, _ = exported(bpy, tmp_path)
    assert [w["name"] for w in data["waypoints"]] == ["WP 2", "WP 10"]  # numbers as numbers


def _recording_layout():
    """The panel tests' stand-in for UILayout (tests/panels/test_panels.py)."""
    spec = importlib.util.spec_from_file_location("panel_tests", REPO_ROOT / "tests" / "panels" / "test_panels.py")
    panel_tests = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(panel_tests)
    return panel_tests.RecordingLayout


def test_the_route_panel_draws_its_rows(demo):
    RecordingLayout = _recording_layout()
    bpy = demo
    settings = bpy.context.scene.motion_planner
    settings.route_curve = route_curve(bpy)
    bpy.ops.motion_planner.add_waypoint()
    bpy.context.view_layer.objects.active = settings.waypoints.objects[0]
    record = []
    bpy.types.MOTION_PLANNER_PT_route.draw(types.SimpleNamespace(layout=RecordingLayout(bpy, record)), bpy.context)
    props = {r[2] for r in record if r[0] == "prop"}
    assert {"route_curve", "route_half_width", "waypoints", "waypoint_radius"} <= props
    assert ("operator", "motion_planner.add_waypoint") in record
    assert ("label", "No goal: the route's end is the goal") in record


def test_a_plan_that_fails_keeps_the_corridor_in_the_preview_and_no_path(demo):
    """A corridor too narrow for the character: Plan Path fails, and the preview shows the corridor
    (often the reason), without a path; the next plan that is found replaces it."""
    bpy = demo
    settings = bpy.context.scene.motion_planner
    armature = settings.character
    start = armature.matrix_world.translation
    curve = route_curve(
        bpy, [(start.x, start.y, 0.0), (start.x + 3.0, start.y, 0.0), (start.x + 3.0, start.y + 6.0, 0.0)], kind='POLY'
    )
    settings.route_curve = curve
    settings.route_half_width = 0.05
    with pytest.raises(RuntimeError):
        bpy.ops.motion_planner.plan_path()
    preview = bpy.data.collections["Motion Planner Preview"]
    assert [o.name for o in preview.objects] == ["MP Preview Corridor"]
    settings.route_half_width = 1.5
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    names = [o.name for o in bpy.data.collections["Motion Planner Preview"].objects]
    assert names.count("MP Preview Corridor") == 1 and "MP Preview Path" in names


def test_a_route_curve_linked_from_a_library_is_read_and_left_untouched(demo, tmp_path):
    """A linked curve cannot be written: the read works on a copy and leaves nothing behind."""
    bpy = demo
    settings = bpy.context.scene.motion_planner
    own = route_curve(bpy, name="Library Path")
    library = tmp_path / "paths.blend"
    bpy.data.libraries.write(str(library), {own})
    settings.route_curve = own
    expected = exported(bpy, tmp_path)[1].corridor.points
    bpy.data.objects.remove(own)
    with bpy.data.libraries.load(str(library), link=True) as (source, target):
        target.objects = ["Library Path"]
    (linked,) = target.objects
    bpy.context.scene.collection.objects.link(linked)
    assert linked.library is not None and linked.data.library is not None
    objects, curves = set(bpy.data.objects), set(bpy.data.curves)
    settings.route_curve = linked
    data, problem = exported(bpy, tmp_path)
    assert np.allclose(problem.corridor.points, expected, atol=1e-6)
    assert set(bpy.data.objects) == objects and set(bpy.data.curves) == curves
