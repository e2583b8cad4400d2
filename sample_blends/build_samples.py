"""Build the example scenes from the built-in demo character: ``make samples``.

Run with Blender's Python (the project's .venv has bpy): each scene is made from factory settings, set
up with the extension's own operators (demo character, Add Goal, Add Obstacle, Move Back and Forth),
and saved next to this script ready for Plan Path.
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
    for name, x, y, sx, sy in (("Hedge Inner", 4.0, -2.0, 0.8, 7.0), ("Hedge West", -2.2, -3.0, 0.8, 6.0),
                               ("Hedge South", 4.0, -10.0, 9.0, 0.8), ("Hedge Middle", 11.0, -1.0, 0.8, 6.0),
                               ("Hedge East", 16.2, 1.0, 0.8, 6.0)):
        _box(bpy, name, x, y, sx, sy, 1.2)
    _box(bpy, "Step", 8.0, -2.5, 3.0, 0.2, 0.3)


SCENES = {"open_field": open_field, "obstacle_in_front": obstacle_in_front, "hurdles": hurdles,
          "moving_carts": moving_carts, "sliding_gate": sliding_gate, "garden_path": garden_path}


def build(bpy, name, directory=HERE, resources=None):
    resources = resources or tempfile.mkdtemp(prefix="mp_samples_")
    scene = _scene_base(bpy, resources)
    SCENES[name](bpy)
    scene.frame_set(scene.frame_start)
    path = Path(directory) / f"{name}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    return path


def main():
    import bpy
    resources = tempfile.mkdtemp(prefix="mp_samples_")
    for name in SCENES:
        print(build(bpy, name, resources=resources))


if __name__ == "__main__":
    main()
