"""Build the example scenes from the built-in demo character: ``make samples``.

Run with Blender's Python (the project's .venv has bpy): each scene is made from factory settings, set
up with the extension's own operators (demo character, Add Goal, Add Obstacle, Move Back and Forth,
Add Crowd), and saved next to this script ready for Plan Path (the crowd_* scenes: Plan Crowd).
``python sample_blends/build_samples.py NAME ...`` builds only the scenes named.
"""

import math
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tools"))

import blender_env  # noqa: E402


def _scene_base(bpy, resources):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    blender_env.enable_extension(bpy, resources)
    scene = bpy.context.scene
    scene.render.fps = 24
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    ground = bpy.data.meshes.new("Ground")
    ground.from_pydata([(-30, -30, 0), (30, -30, 0), (30, 30, 0), (-30, 30, 0)], [], [(0, 1, 2, 3)])
    floor = bpy.data.objects.new("Ground", ground)
    scene.collection.objects.link(floor)
    return scene


def _goal(bpy, x, y):
    bpy.context.scene.cursor.location = (x, y, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}


def _box(bpy, name, x, y, sx, sy, height, angle=0.0):
    bpy.context.scene.cursor.location = (x, y, 0.0)
    assert bpy.ops.motion_planner.add_obstacle(size_x=sx, size_y=sy, height=height) == {'FINISHED'}
    obj = bpy.context.scene.motion_planner.obstacles.objects[-1]
    obj.name = name
    obj.rotation_euler.z = math.radians(angle)
    return obj


def _bounds(bpy, xmin, ymin, xmax, ymax):
    mesh = bpy.data.meshes.new("Bounds")
    mesh.from_pydata([(xmin, ymin, 0), (xmax, ymin, 0), (xmax, ymax, 0), (xmin, ymax, 0)], [], [(0, 1, 2, 3)])
    obj = bpy.data.objects.new("Bounds", mesh)
    obj.display_type = 'WIRE'
    obj.hide_render = True
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.scene.motion_planner.bounds = obj


def open_field(bpy):
    """A few crates and a low bench between the character and the goal."""
    _goal(bpy, 5.0, -12.0)
    _box(bpy, "Crate", 0.5, -4.0, 1.2, 1.2, 1.2, 20)
    _box(bpy, "Shed", 4.0, -7.5, 2.5, 1.5, 2.2, -10)
    _box(bpy, "Barrel", -1.5, -8.0, 0.8, 0.8, 1.0)
    _box(bpy, "Bench", 3.0, -3.0, 2.0, 0.5, 0.4)


def obstacle_in_front(bpy):
    """A wall right in front of the character (the original project could not get around it)."""
    _goal(bpy, 0.0, -7.0)
    _box(bpy, "Wall", 0.0, -0.85, 4.0, 0.3, 2.0)


def hurdles(bpy):
    """Low hurdles across a corridor: the character has to jump them."""
    _goal(bpy, 0.0, -19.0)
    for i in range(3):
        _box(bpy, f"Hurdle {i + 1}", 0.0, -5.0 - 5.0 * i, 3.0, 0.2, 0.4)
    _bounds(bpy, -1.5, -22.0, 1.5, 2.0)


def moving_carts(bpy):
    """Carts rolling back and forth across the path."""
    _goal(bpy, 0.0, -14.0)
    carts = [_box(bpy, f"Cart {i + 1}", -4.0 + 2.0 * i, -4.0 - 4.0 * i, 1.5, 1.0, 1.0) for i in range(3)]
    for cart, speed in zip(carts, (1.5, 2.0, 1.2)):
        bpy.ops.object.select_all(action='DESELECT')
        cart.select_set(True)
        assert bpy.ops.motion_planner.make_pingpong(axis='GLOBAL_X', speed=speed, distance=6.0) == {'FINISHED'}
    _bounds(bpy, -6.0, -17.0, 6.0, 2.0)


def sliding_gate(bpy):
    """A gate in a wall that slides open only now and then."""
    _goal(bpy, 0.0, -10.0)
    _box(bpy, "Wall Left", -3.1, -6.0, 3.8, 0.3, 2.5)
    _box(bpy, "Wall Right", 3.1, -6.0, 3.8, 0.3, 2.5)
    gate = _box(bpy, "Gate", 0.0, -6.0, 2.4, 0.3, 2.5)
    fps = bpy.context.scene.render.fps
    for seconds, x in ((0, 0.0), (4.0, 0.0), (5.0, 2.4), (7.0, 2.4), (8.0, 0.0), (12.0, 0.0)):
        gate.location.x = x
        gate.keyframe_insert("location", index=0, frame=1 + seconds * fps)
    gate.location.x = 0.0
    from bpy_extras import anim_utils

    animation = gate.animation_data
    bag = anim_utils.action_get_channelbag_for_slot(animation.action, animation.action_slot)
    for fcurve in bag.fcurves:
        for point in fcurve.keyframe_points:
            point.interpolation = 'LINEAR'
        fcurve.modifiers.new('CYCLES')
    _bounds(bpy, -5.0, -12.0, 5.0, 2.0)


def garden_path(bpy):
    """A winding gravel path through hedges, drawn as a Bezier curve, with a low step across it to jump: the
    character follows the path (its corridor, 1.2 m either side) to its end, which is the goal."""
    data = bpy.data.curves.new("Garden Path", 'CURVE')
    data.dimensions = '3D'
    spline = data.splines.new('BEZIER')
    points = [(0, 0), (0, -4), (2.5, -7.5), (6, -7.5), (8, -4), (8, -1), (8, 2), (11, 4.5), (14, 2), (14, -2)]
    spline.bezier_points.add(len(points) - 1)
    for point, (x, y) in zip(spline.bezier_points, points):
        point.co = (x, y, 0.0)
        point.handle_left_type = point.handle_right_type = 'AUTO'
    path = bpy.data.objects.new("Garden Path", data)
    bpy.context.scene.collection.objects.link(path)
    settings = bpy.context.scene.motion_planner
    settings.route_curve, settings.route_half_width = path, 1.2
    for name, x, y, sx, sy in (
        ("Hedge Inner", 4.0, -2.0, 0.8, 7.0),
        ("Hedge West", -2.2, -3.0, 0.8, 6.0),
        ("Hedge South", 4.0, -10.0, 9.0, 0.8),
        ("Hedge Middle", 11.0, -1.0, 0.8, 6.0),
        ("Hedge East", 16.2, 1.0, 0.8, 6.0),
    ):
        _box(bpy, name, x, y, sx, sy, 1.2)
    _box(bpy, "Step", 8.0, -2.5, 3.0, 0.2, 0.3)


def _crowd(bpy, count, layout):
    """A crowd of ``count`` copies of the demo character (Add Crowd), each then put where ``layout``
    says: [(x, y, heading in degrees, goal x, goal y)]. The character itself waits aside."""
    scene = bpy.context.scene
    settings = scene.motion_planner
    settings.character.location = (0.0, -40.0, 0.0)  # off the plaza: the crowd is what plans here
    scene.cursor.location = (0.0, 0.0, 0.0)
    assert bpy.ops.motion_planner.add_crowd(count=count, spread=max(20.0, count), seed=0) == {'FINISHED'}
    members = sorted((o for o in settings.crowd.all_objects if o.type == 'ARMATURE'), key=lambda o: o.name)
    for member, (x, y, heading, gx, gy) in zip(members, layout):
        member.location = (x, y, 0.0)
        member.rotation_euler = (0.0, 0.0, math.radians(heading + 90.0))  # the demo faces -Y: yaw 90 faces +X
        member.motion_planner.goal.location = (gx, gy, 0.0)
    return members


def crowd_crossing(bpy):
    """Two groups of 10 walking through each other head-on, in lanes 0.6 m apart (disks 0.6 m wide)."""
    west = [(-8.0, -5.4 + 1.2 * i, 0.0, 10.0, -5.4 + 1.2 * i) for i in range(10)]
    east = [(8.0, -4.8 + 1.2 * i, 180.0, -10.0, -4.8 + 1.2 * i) for i in range(10)]
    _crowd(bpy, 20, west + east)
    _bounds(bpy, -13.0, -8.5, 13.0, 8.5)


def crowd_doorway(bpy):
    """12 characters through a 1.5 m door in a wall, 6 each way."""
    _box(bpy, "Wall North", 0.0, 4.375, 0.3, 7.25, 2.5)
    _box(bpy, "Wall South", 0.0, -4.375, 0.3, 7.25, 2.5)
    west = [
        (-4.0 - 1.2 * (i // 3), -1.2 + 1.2 * (i % 3), 0.0, 4.5 + 1.2 * (i // 3), -1.8 + 1.8 * (i % 3)) for i in range(6)
    ]
    east = [
        (4.0 + 1.2 * (i // 3), -1.2 + 1.2 * (i % 3), 180.0, -4.5 - 1.2 * (i // 3), -1.8 + 1.8 * (i % 3))
        for i in range(6)
    ]
    _crowd(bpy, 12, west + east)
    _bounds(bpy, -9.0, -8.0, 9.0, 8.0)


def _clear_of(point, boxes, margin):
    x, y = point
    return all(abs(x - bx) > sx / 2 + margin or abs(y - by) > sy / 2 + margin for bx, by, sx, sy in boxes)


def crowd_plaza(bpy):
    """40 characters from the plaza's edges to random goals among benches, two carts rolling across."""
    import random

    rng = random.Random(14)
    benches = [
        (-6.0, -6.0, 2.0, 0.5),
        (6.0, -6.0, 2.0, 0.5),
        (-6.0, 6.0, 2.0, 0.5),
        (6.0, 6.0, 2.0, 0.5),
        (0.0, -9.0, 0.5, 2.0),
        (0.0, 9.0, 0.5, 2.0),
        (-10.0, 0.0, 0.5, 2.0),
        (10.0, 0.0, 0.5, 2.0),
    ]
    for i, (x, y, sx, sy) in enumerate(benches):
        _box(bpy, f"Bench {i + 1}", x, y, sx, sy, 0.45)
    planters = [(-3.0, 0.0, 1.2, 1.2), (3.0, 0.0, 1.2, 1.2)]
    for i, (x, y, sx, sy) in enumerate(planters):
        _box(bpy, f"Planter {i + 1}", x, y, sx, sy, 1.0)
    carts = [_box(bpy, "Cart 1", -4.0, 3.0, 1.5, 1.0, 1.0), _box(bpy, "Cart 2", 4.0, -3.0, 1.5, 1.0, 1.0)]
    for cart, speed in zip(carts, (1.0, 1.3)):
        bpy.ops.object.select_all(action='DESELECT')
        cart.select_set(True)
        assert bpy.ops.motion_planner.make_pingpong(axis='GLOBAL_X', speed=speed, distance=6.0) == {'FINISHED'}
    keep_out = benches + planters + [(-1.0, 3.0, 9.0, 1.0), (7.0, -3.0, 9.0, 1.0)]  # and the carts' lanes
    layout, starts, goals = [], [], []
    while len(layout) < 40:
        side = rng.randrange(4)
        along = rng.uniform(-13.0, 13.0)
        start = [(along, -14.0), (along, 14.0), (-14.0, along), (14.0, along)][side]
        goal = (rng.uniform(-11.0, 11.0), rng.uniform(-11.0, 11.0))
        if not (
            _clear_of(goal, keep_out, 0.6)
            and all(math.dist(start, p) > 1.0 for p in starts)
            and all(math.dist(goal, p) > 1.2 for p in goals)
        ):
            continue
        starts.append(start)
        goals.append(goal)
        heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
        layout.append((*start, heading, *goal))
    _crowd(bpy, 40, layout)
    _bounds(bpy, -15.0, -15.0, 15.0, 15.0)


SCENES = {
    "open_field": open_field,
    "obstacle_in_front": obstacle_in_front,
    "hurdles": hurdles,
    "moving_carts": moving_carts,
    "sliding_gate": sliding_gate,
    "garden_path": garden_path,
    "crowd_crossing": crowd_crossing,
    "crowd_doorway": crowd_doorway,
    "crowd_plaza": crowd_plaza,
}


def build(bpy, name, directory=HERE, resources=None):
    resources = resources or tempfile.mkdtemp(prefix="mp_samples_")
    scene = _scene_base(bpy, resources)
    SCENES[name](bpy)
    scene.frame_set(scene.frame_start)
    path = Path(directory) / f"{name}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    return path


def main():
    """Build every scene, or those named on the command line."""
    import bpy

    resources = tempfile.mkdtemp(prefix="mp_samples_")
    names = [arg for arg in sys.argv[1:] if arg in SCENES] or list(SCENES)
    for name in names:
        print(build(bpy, name, resources=resources))


if __name__ == "__main__":
    main()
