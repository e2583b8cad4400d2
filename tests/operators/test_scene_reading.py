"""Reading a scene into motion-planner-problem/1 (operators/scene_problem.py), on small scenes built in code:
each field of the problem against what the scene says, in metres whatever the unit scale, and the
SceneError messages that say what to change."""

import importlib
import json
import math

import blender_env
import numpy as np
import pytest

from motion_planner.geometry import ObstacleSet
from motion_planner.problem import parse_problem

pytestmark = pytest.mark.blender


class Scene:
    """A scene with a character, a goal, an obstacle collection and one registered walk."""

    def __init__(self, bpy, unit=1.0):
        self.bpy = bpy
        self.sp = importlib.import_module(f"{blender_env.module_name()}.scene.reading")
        self.owned = importlib.import_module(f"{blender_env.module_name()}.scene.owned")
        self.scene = bpy.context.scene
        if unit != 1.0:
            self.scene.unit_settings.system = 'METRIC'
            self.scene.unit_settings.scale_length = unit
        self.unit = unit
        self.settings = self.scene.motion_planner
        self.settings.character = self.armature()
        self.goal = bpy.data.objects.new("Goal", None)
        self.scene.collection.objects.link(self.goal)
        self.settings.goal = self.goal
        self.obstacles = bpy.data.collections.new("Obstacles")
        self.scene.collection.children.link(self.obstacles)
        self.settings.obstacles = self.obstacles
        self.motion("walk", 'WALK', forward=[0.0, 0.65, 1.3])
        edge = self.settings.transitions.add()
        edge.source, edge.target, edge.cost = "walk", "walk", 0.25

    def armature(self, name="Hero", reach=(0.4, 0.3)):
        bpy = self.bpy
        data = bpy.data.armatures.new(name)
        obj = bpy.data.objects.new(name, data)
        self.scene.collection.objects.link(obj)
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode='EDIT')
        root = data.edit_bones.new("root")
        root.head, root.tail = (0.0, 0.0, 0.9), (0.0, 0.0, 1.1)
        hand = data.edit_bones.new("hand")
        hand.head, hand.tail = (0.0, 0.0, 1.4), (reach[0], reach[1], 1.4)
        hand.parent = root
        bpy.ops.object.mode_set(mode='OBJECT')
        return obj

    def motion(self, name, kind, forward, prepared_unit=None, **fields):
        item = self.settings.motions.add()
        item.name, item.kind = name, kind
        item.action = self.bpy.data.actions.new(name)
        item.inplace_action = self.bpy.data.actions.new(f"{name}_inplace")
        times = np.linspace(0.0, 1.0, len(forward)).tolist()
        item.root_json = json.dumps(
            {
                "times": times,
                "forward": forward,
                "left": [0.0] * len(forward),
                "turn": [0.0] * len(forward),
                "unit_scale": self.unit if prepared_unit is None else prepared_unit,
            }
        )
        item.speeds, item.cost = "1", 1.0
        item.turn_min, item.turn_max, item.turn_step, item.turn_mode = -30.0, 30.0, 15.0, 'SPREAD'
        for key, value in fields.items():
            setattr(item, key, value)
        return item

    def box(
        self,
        name,
        location,
        lo=(-0.5, -0.5, 0.0),
        hi=(0.5, 0.5, 1.0),
        collection=None,
        rotation=0.0,
        scale=(1.0, 1.0, 1.0),
    ):
        """A box mesh spanning lo..hi in its own space."""
        bpy = self.bpy
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        verts = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
        faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata(verts, [], faces)
        obj = bpy.data.objects.new(name, mesh)
        (collection or self.obstacles).objects.link(obj)
        obj.location = location
        obj.rotation_euler = (0.0, 0.0, math.radians(rotation))
        obj.scale = scale
        self.bpy.context.view_layer.update()
        return obj

    def problem(self):
        data = self.sp.build_problem(self.bpy.context)
        parse_problem(data)  # every problem the scene gives is a valid one
        return data


def by_name(problem):
    return {o["name"]: o for o in problem["obstacles"]}


def test_unit_scale_0_01_gives_every_length_in_metres(blender):
    s = Scene(blender, unit=0.01)  # centimetres: 1 Blender unit = 1 cm
    s.settings.character.location = (300.0, -200.0, 0.0)
    s.settings.character_radius = 30.0
    s.goal.location = (900.0, 400.0, 0.0)
    s.settings.goal_radius = 50.0
    s.box("Crate", (500.0, 0.0, 0.0), lo=(-50.0, -100.0, 0.0), hi=(50.0, 100.0, 120.0))
    bounds = s.box(
        "Bounds", (0.0, 0.0, 0.0), lo=(-1000.0, -800.0, 0.0), hi=(2000.0, 1000.0, 10.0), collection=s.scene.collection
    )
    s.settings.bounds = bounds
    # a jump prepared at this unit scale (its root is metres already, its clearance a length property in
    # scene units, as the panel shows it) and a walk prepared at unit scale 1
    s.motion("jump", 'JUMP', forward=[0.0, 2.5], airborne_start=0.3, airborne_end=0.7, clearance=45.0)
    s.motion("old_walk", 'WALK', forward=[0.0, 1.3], prepared_unit=1.0)
    p = s.problem()
    assert p["character"]["position"] == pytest.approx([3.0, -2.0])
    assert p["character"]["radius"] == pytest.approx(0.3)
    assert p["goal"]["position"] == pytest.approx([9.0, 4.0]) and p["goal"]["radius"] == pytest.approx(0.5)
    crate = by_name(p)["Crate"]
    assert crate["center"] == pytest.approx([5.0, 0.0]) and crate["size"] == pytest.approx([1.0, 2.0])
    assert crate["height"] == pytest.approx(1.2)
    assert p["bounds"] == pytest.approx([-10.0, -8.0, 20.0, 10.0])
    motions = {m["name"]: m for m in p["motions"]}
    assert motions["walk"]["root"]["forward"] == pytest.approx([0.0, 0.65, 1.3])
    assert motions["jump"]["clearance"] == pytest.approx(0.45) and motions["jump"]["airborne"] == pytest.approx(
        [0.3, 0.7]
    )
    # 1.3 m at unit scale 1 was 1.3 Blender units of armature motion: 1.3 cm now
    assert motions["old_walk"]["root"]["forward"] == pytest.approx([0.0, 0.013])


def test_a_clearance_typed_in_the_panel_is_read_in_the_scenes_units(blender):
    s = Scene(blender, unit=0.01)
    s.motion("jump", 'JUMP', forward=[0.0, 2.5], airborne_start=0.3, airborne_end=0.7)
    s.settings.motions["jump"].clearance = 45.0  # what the field holds after typing "45 cm" at unit scale 0.01
    motions = {m["name"]: m for m in s.problem()["motions"]}
    assert motions["jump"]["clearance"] == pytest.approx(0.45)


@pytest.mark.parametrize("axis, heading", [('X', 30.0), ('-Y', -60.0), ('Y', 120.0), ('-X', -150.0)])
def test_start_heading_is_the_yaw_of_the_forward_axis(blender, axis, heading):
    s = Scene(blender)
    s.settings.character.rotation_euler = (0.0, 0.0, math.radians(30.0))
    s.settings.forward_axis = axis
    s.settings.goal_use_heading = True
    s.goal.rotation_euler = (0.0, 0.0, math.radians(-45.0))
    p = s.problem()
    assert p["character"]["heading"] == pytest.approx(heading)
    assert (p["goal"]["heading"] - (heading - 75.0) + 180.0) % 360.0 == pytest.approx(180.0)
    assert p["goal"]["heading_tolerance"] == pytest.approx(30.0)


def test_start_pose_is_read_at_the_start_frame_and_the_current_frame_is_kept(blender):
    s = Scene(blender)
    hero = s.settings.character
    s.settings.forward_axis = 'X'
    for frame, x, yaw in ((1, 1.0, 10.0), (50, 9.0, 80.0)):
        hero.location = (x, 2.0, 0.0)
        hero.rotation_euler = (0.0, 0.0, math.radians(yaw))
        hero.keyframe_insert("location", frame=frame)
        hero.keyframe_insert("rotation_euler", frame=frame)
    s.scene.frame_set(40)
    p = s.problem()
    assert p["character"]["position"] == pytest.approx([1.0, 2.0]) and p["character"]["heading"] == pytest.approx(10.0)
    assert s.scene.frame_current == 40


def test_start_pose_before_a_bake_is_the_saved_one(blender):
    """After a bake the character's transform is the plan's first frame; the start is what was saved."""
    s = Scene(blender)
    hero = s.settings.character
    s.settings.forward_axis = 'X'
    a = math.radians(45.0)
    saved = [[math.cos(a), -math.sin(a), 0.0, 2.0], [math.sin(a), math.cos(a), 0.0, 3.0], [0, 0, 1, 0], [0, 0, 0, 1]]
    hero[s.owned.PRE_BAKE_KEY] = [v for row in saved for v in row]
    hero.location = (7.0, 7.0, 0.0)
    p = s.problem()
    assert p["character"]["position"] == pytest.approx([2.0, 3.0]) and p["character"]["heading"] == pytest.approx(45.0)


def test_a_turned_scaled_obstacle_gives_its_footprint_angle_and_top(blender):
    s = Scene(blender)
    # a box off its own origin: x 0..2, y -0.5..0.5, z 0..1; scaled (1.5, 0.8, 1.3), turned 30 degrees, raised 0.1
    s.box("Wedge", (4.0, -1.0, 0.1), lo=(0.0, -0.5, 0.0), hi=(2.0, 0.5, 1.0), rotation=30.0, scale=(1.5, 0.8, 1.3))
    wedge = by_name(s.problem())["Wedge"]
    a = math.radians(30.0)
    local_centre = np.array([1.0 * 1.5, 0.0])
    centre = np.array([4.0, -1.0]) + [math.cos(a) * local_centre[0], math.sin(a) * local_centre[0]]
    assert wedge["center"] == pytest.approx(centre.tolist())
    assert wedge["size"] == pytest.approx([3.0, 0.8])
    assert wedge["angle"] == pytest.approx(30.0)
    assert wedge["height"] == pytest.approx(0.1 + 1.3)
    assert "track" not in wedge


def test_a_mirrored_obstacle_is_read_like_any_other(blender):
    s = Scene(blender)
    s.box("Mirrored", (3.0, 1.0, 0.0), lo=(-1.0, -0.5, 0.0), hi=(1.0, 0.5, 1.0), scale=(-1.5, 1.0, 1.0))
    mirrored = by_name(s.problem())["Mirrored"]
    assert mirrored["size"] == pytest.approx([3.0, 1.0]) and mirrored["center"] == pytest.approx([3.0, 1.0])
    assert mirrored["height"] == pytest.approx(1.0)


def test_obstacles_come_from_the_collection_and_its_children_by_name_with_height_override(blender):
    s = Scene(blender)
    child = s.bpy.data.collections.new("Hurdles")
    s.obstacles.children.link(child)
    s.box("B crate", (3.0, 0.0, 0.0))
    hurdle = s.box("A hurdle", (6.0, 1.0, 0.0), hi=(0.5, 0.5, 1.2), collection=child)
    hurdle.motion_planner.height_override = 0.4
    s.box("Elsewhere", (1.0, 1.0, 0.0), collection=s.scene.collection)  # not an obstacle
    marker = s.bpy.data.objects.new("C marker", None)  # an empty in the collection: not an obstacle
    s.obstacles.objects.link(marker)
    obstacles = s.problem()["obstacles"]
    assert [o["name"] for o in obstacles] == ["A hurdle", "B crate"]
    assert obstacles[0]["height"] == pytest.approx(0.4) and obstacles[0]["center"] == pytest.approx([6.0, 1.0])
    assert obstacles[1]["height"] == pytest.approx(1.0)


def test_height_override_is_in_scene_units(blender):
    s = Scene(blender, unit=0.01)
    low = s.box("Low", (300.0, 0.0, 0.0), lo=(-50.0, -50.0, 0.0), hi=(50.0, 50.0, 200.0))
    low.motion_planner.height_override = 40.0
    assert by_name(s.problem())["Low"]["height"] == pytest.approx(0.4)


def evaluated_centres(s, obj, frames):
    out = []
    local = np.mean([list(c) for c in obj.bound_box], axis=0)
    for frame in frames:
        s.scene.frame_set(int(frame))
        m = np.array(obj.matrix_world)
        out.append((m @ np.r_[local, 1.0])[:2])
    return np.array(out)


def test_a_keyframed_obstacle_gets_a_track_of_its_evaluated_poses_until_its_last_key(blender):
    s = Scene(blender)
    s.scene.render.fps = 24
    cart = s.box("Cart", (0.0, 0.0, 0.0), lo=(-1.0, -0.5, 0.0), hi=(1.0, 0.5, 1.0))
    for frame, x, yaw in ((1, 0.0, 150.0), (25, 4.8, 210.0)):  # Bezier keys; the yaw crosses 180
        cart.location = (x, 2.0, 0.0)
        cart.rotation_euler = (0.0, 0.0, math.radians(yaw))
        cart.keyframe_insert("location", frame=frame)
        cart.keyframe_insert("rotation_euler", frame=frame)
    s.scene.frame_set(7)
    entry = by_name(s.problem())["Cart"]
    assert s.scene.frame_current == 7
    track = entry["track"]
    assert track["cycle"] is False
    assert track["times"] == pytest.approx((np.arange(25) / 24.0).tolist())  # frame 1 is time 0, to the last key
    assert np.allclose(track["centers"], evaluated_centres(s, cart, range(1, 26)), atol=1e-6)
    assert track["centers"][0] == pytest.approx([0.0, 2.0]) and track["centers"][-1] == pytest.approx([4.8, 2.0])
    angles = np.array(track["angles"])
    assert angles[0] == pytest.approx(150.0) and angles[-1] == pytest.approx(210.0)  # unwrapped, not -150
    assert (np.diff(angles) >= -1e-9).all()
    assert entry["size"] == pytest.approx([2.0, 1.0]) and entry["angle"] == pytest.approx(150.0)


def _pingpong(s, speed, distance):
    cart = s.box("Cart", (2.0, -3.0, 0.0), lo=(-0.75, -0.5, 0.0), hi=(0.75, 0.5, 1.0))
    s.bpy.ops.object.select_all(action='DESELECT')
    cart.select_set(True)
    s.bpy.context.view_layer.objects.active = cart
    assert s.bpy.ops.motion_planner.make_pingpong(axis='GLOBAL_X', speed=speed, distance=distance) == {'FINISHED'}
    return cart


def _planner_vs_blender(s, cart, frames):
    data = s.problem()
    problem = parse_problem(data)
    group = ObstacleSet(problem.obstacles)
    index = [o.name for o in problem.obstacles].index(cart.name)
    times = (np.asarray(frames, float) - s.scene.frame_start) / (s.scene.render.fps / s.scene.render.fps_base)
    x, y, _ = group.poses_at(index, times)
    planned = np.c_[np.broadcast_to(x, times.shape), np.broadcast_to(y, times.shape)]
    return by_name(data)[cart.name]["track"], planned, evaluated_centres(s, cart, frames)


def test_a_cyclic_obstacle_is_one_period_that_repeats_as_blender_plays_it(blender):
    s = Scene(blender)
    s.scene.render.fps = 24
    cart = _pingpong(s, speed=1.5, distance=3.0)  # out and back in 4 s: 96 frames
    frames = [1, 30, 49, 97, 150, 400, 1001, 2000]
    track, planned, shown = _planner_vs_blender(s, cart, frames)
    assert track["cycle"] is True
    assert track["times"][0] == 0.0 and track["times"][-1] == pytest.approx(4.0)
    assert track["centers"][0] == pytest.approx(track["centers"][-1])
    assert max(c[0] for c in track["centers"]) == pytest.approx(5.0)
    assert np.abs(planned - shown).max() < 1e-4


def test_a_cycle_of_a_fractional_number_of_frames_repeats_as_blender_plays_it(blender):
    s = Scene(blender)
    s.scene.render.fps = 24
    cart = _pingpong(s, speed=1.3, distance=4.0)
    _, planned, shown = _planner_vs_blender(s, cart, [100, 400, 1000, 2000, 2800])
    assert np.abs(planned - shown).max() < 0.01


def test_radius_rule_setting_then_posed_bodies_then_rest_reach(blender):
    s = Scene(blender)
    hero = s.settings.character
    hero.scale = (2.0, 2.0, 2.0)
    assert s.problem()["character"]["radius"] == pytest.approx(2.0 * 0.5)  # the hand's reach, 0.5, scaled
    s.motion("jog", 'JOG', forward=[0.0, 2.5], body_radius=0.35)
    s.settings.motions["walk"].body_radius = 0.2
    assert s.problem()["character"]["radius"] == pytest.approx(0.35)  # the widest posed body
    s.settings.motions["jog"].body_radius = 0.05
    assert s.problem()["character"]["radius"] == pytest.approx(0.2)
    s.settings.motions["walk"].body_radius = 0.04
    assert s.problem()["character"]["radius"] == pytest.approx(0.1)  # never below 10 cm
    s.settings.character_radius = 0.45
    assert s.problem()["character"]["radius"] == pytest.approx(0.45)  # the setting wins


def test_posed_body_radius_is_metres_at_any_unit_scale(blender):
    s = Scene(blender, unit=0.01)
    s.settings.motions["walk"].body_radius = 0.32
    assert s.problem()["character"]["radius"] == pytest.approx(0.32)


def test_the_rest_of_the_problem_is_the_panels_settings(blender):
    s = Scene(blender)
    s.settings.start_motion = "walk"
    s.motion("idle", 'IDLE', forward=[0.0, 0.0], speeds="0.5, 1  2", turn_mode='START')
    edge = s.settings.transitions.add()
    edge.source, edge.target = "walk", "idle"
    s.settings.goal_end_at_rest = True
    s.settings.goal_heading_tolerance = 12.0
    s.settings.time_limit, s.settings.max_expansions, s.settings.weight = 3.0, 5000, 1.5
    s.settings.time_weight, s.settings.horizon = 0.2, 40.0
    p = s.problem()
    assert p["format"] == "motion-planner-problem/1"
    assert p["character"]["motion"] == "walk"
    assert p["goal"]["motions"] == ["idle"] and p["goal"]["heading"] is None
    assert p["goal"]["heading_tolerance"] == pytest.approx(12.0)
    assert p["transitions"] == [
        {"from": "walk", "to": "walk", "cost": pytest.approx(0.25)},
        {"from": "walk", "to": "idle", "cost": 0.0},
    ]
    idle = next(m for m in p["motions"] if m["name"] == "idle")
    assert idle["speeds"] == [0.5, 1.0, 2.0] and idle["turn_mode"] == "start" and "airborne" not in idle
    assert idle["turns"] == pytest.approx([-30.0, 30.0, 15.0]) and idle["duration"] == 1.0
    assert p["settings"] == pytest.approx(
        {"time_limit": 3.0, "max_expansions": 5000, "weight": 1.5, "time_weight": 0.2, "horizon": 40.0}
    )
    assert "bounds" not in p
    s.settings.start_motion = ""
    assert s.problem()["character"]["motion"] is None


def _no_goal(s):
    s.settings.goal = None


def _no_character(s):
    s.settings.character = None


def _empty_library(s):
    s.settings.motions.clear()


def _tilted(s):
    s.box("Ramp", (3.0, 0.0, 0.0)).rotation_euler = (math.radians(20.0), 0.0, 0.0)


def _sunken(s):
    s.box("Pit", (3.0, 0.0, -1.5))


def _flat(s):
    s.box("Sheet", (3.0, 0.0, 0.0), lo=(-1.0, 0.0, 0.0), hi=(1.0, 0.0, 1.0))


def _growing(s):
    obj = s.box("Balloon", (3.0, 0.0, 0.0))
    for frame, size in ((1, 1.0), (20, 2.0)):
        obj.scale = (size, size, size)
        obj.keyframe_insert("scale", frame=frame)


def _facing_up(s):
    s.settings.character.rotation_euler = (math.radians(90.0), 0.0, 0.0)  # -Y now points down


def _goal_facing_down(s):
    s.settings.goal_use_heading = True
    s.goal.rotation_euler = (math.radians(-90.0), 0.0, 0.0)


def _rest_without_idle(s):
    s.settings.goal_end_at_rest = True


def _dangling_transition(s):
    edge = s.settings.transitions.add()
    edge.source, edge.target = "walk", "sprint"


def _bad_speeds(s):
    s.settings.motions["walk"].speeds = "fast"


@pytest.mark.parametrize(
    "breakage, message",
    [
        (_no_goal, r"^set the goal \(an empty\), or a route, in the Motion Planner panel$"),
        (_no_character, r"^set the character \(an armature\) in the Motion Planner panel$"),
        (_empty_library, r"motion library is empty: add motions"),
        (_tilted, r"obstacle \"Ramp\" is tilted: obstacles may only be rotated about Z"),
        (_sunken, r"obstacle \"Pit\" does not rise above the ground \(its top is at -0.50 m\).*height override"),
        (_flat, r"obstacle \"Sheet\" has no footprint: it is flat in X or Y"),
        (_growing, r"obstacle \"Balloon\" changes its scale over time"),
        (_facing_up, r"forward axis \(-Y\) points straight up or down; set Forward Axis"),
        (_goal_facing_down, r"goal's forward axis points straight up or down; rotate the goal about Z only"),
        (_rest_without_idle, r"End at Rest needs an idle motion"),
        (_dangling_transition, r"walk -> sprint names no motion \"sprint\" \(to\)"),
        (_bad_speeds, r"motion \"walk\": speeds must be numbers"),
    ],
    ids=lambda v: v.__name__.strip("_") if callable(v) else None,
)
def test_scene_errors_say_what_to_change_and_change_nothing(blender, breakage, message):
    s = Scene(blender)
    s.box("Crate", (3.0, 3.0, 0.0))
    s.problem()  # the scene as built plans
    breakage(s)
    s.scene.frame_set(5)
    names = sorted(o.name for o in s.bpy.data.objects)
    with pytest.raises(s.sp.SceneError, match=message):
        s.sp.build_problem(s.bpy.context)
    assert s.scene.frame_current == 5 and sorted(o.name for o in s.bpy.data.objects) == names
