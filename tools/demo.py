"""The README's first command (``make demo``): the whole job on an example scene, headless.

Opens sample_blends/<scene>.blend with the built-in demo character, plans, bakes, exports one file
per engine target (<scene>_<target>.glb or .fbx, in the target's format), writes the problem, the
plan and its SVG, renders a top view with the path and a strip of frames of the character moving
(Cycles on the CPU: no GPU or OpenGL driver needed), and prints a summary. Everything goes to
demo_output/. A crowd scene (crowd_crossing, crowd_doorway, crowd_plaza) is planned and baked as a
crowd, exported as one .glb and one .fbx with an animation per member, and shown from the top.

Usage: python tools/demo.py [--scene NAME] [--output DIR] [--no-render]
"""

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT))
sys.path.insert(0, str(REPO_ROOT / "tools"))

import blender_env  # noqa: E402


def _camera(bpy, name, location, target, ortho_scale=None, lens=35.0):
    scene = bpy.context.scene
    camera = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    scene.collection.objects.link(camera)
    camera.location = location
    if ortho_scale:
        camera.data.type = 'ORTHO'
        camera.data.ortho_scale = ortho_scale
    camera.data.lens = lens
    aim = bpy.data.objects.new(f"{name} Target", None)
    scene.collection.objects.link(aim)
    aim.location = target
    constraint = camera.constraints.new('TRACK_TO')
    constraint.target = aim
    constraint.track_axis, constraint.up_axis = 'TRACK_NEGATIVE_Z', 'UP_Y'
    return camera


def _render(bpy, camera, frame, path, size=(640, 480)):
    scene = bpy.context.scene
    scene.camera = camera
    scene.frame_set(frame)
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return path


def _pixels(bpy, path):
    import numpy as np

    image = bpy.data.images.load(str(path))
    width, height = image.size
    pixels = np.empty(width * height * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)


def render_pictures(bpy, problem, plan, out):
    """A top view with the path and a strip of frames of the character moving; returns the files."""
    import numpy as np

    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 12
    scene.cycles.use_denoising = False
    scene.render.film_transparent = False
    world = bpy.data.worlds.new("Demo World")
    world.color = (0.55, 0.6, 0.65)
    if hasattr(world, "use_nodes"):
        world.use_nodes = False
    scene.world = world
    sun = bpy.data.objects.new("Demo Sun", bpy.data.lights.new("Demo Sun", 'SUN'))
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(35), math.radians(15), math.radians(30))
    scene.collection.objects.link(sun)

    colour = sys.modules[f"{blender_env.module_name()}.scene.owned"].colour_material
    tallest = max([o["height"] for o in problem["obstacles"]] + [1.0])
    for obj in scene.motion_planner.obstacles.all_objects if scene.motion_planner.obstacles else []:
        shade = 0.75 - 0.5 * min(1.0, obj.dimensions.z / tallest)
        obj.data.materials.clear()
        obj.data.materials.append(colour(f"Demo Obstacle {obj.name}", (shade, shade * 0.9, shade * 0.8, 1.0)))
    goal = problem["goal"]
    bpy.ops.mesh.primitive_cylinder_add(radius=goal["radius"], depth=0.02, location=(*goal["position"], 0.01))
    bpy.context.active_object.data.materials.append(colour("Demo Goal", (0.2, 0.8, 0.35, 1.0)))
    points = [problem["character"]["position"], problem["goal"]["position"]]
    points += [s["position"] for s in plan["segments"]] + [o["center"] for o in problem["obstacles"]]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    extent = max(max(xs) - min(xs), (max(ys) - min(ys)) * 4 / 3) + 4.0
    top = _camera(bpy, "Demo Top", (cx, cy, 40.0), (cx, cy, 0.0), ortho_scale=extent)
    files = [_render(bpy, top, scene.frame_start, out / "top_view.png", (800, 600))]

    frames = [round(scene.frame_start + k * (scene.frame_end - scene.frame_start) / 3) for k in range(4)]
    character = scene.motion_planner.character
    shots = []
    for f in frames:  # a camera beside the character at each frame
        scene.frame_set(f)
        at = character.matrix_world.translation
        camera = _camera(bpy, f"Demo Side {f}", (at.x + 5.0, at.y + 2.0, 1.8), (at.x, at.y, 0.8), lens=40.0)
        shots.append(_render(bpy, camera, f, out / f"frame_{f:04d}.png", (480, 360)))
    strip = np.concatenate([_pixels(bpy, p) for p in shots], axis=1)
    image = bpy.data.images.new("Demo Strip", strip.shape[1], strip.shape[0], alpha=True)
    image.pixels.foreach_set(strip.ravel())
    image.filepath_raw = str(out / "frames_strip.png")
    image.file_format = 'PNG'
    image.save()
    for p in shots:
        p.unlink()
    return files + [out / "frames_strip.png"]


def crowd_demo(bpy, scene_name, out, render):
    """The crowd scenes' demo: plan and bake the crowd, one .glb and one .fbx with an animation per member;
    returns the files written."""
    settings = bpy.context.scene.motion_planner
    written = [out / "crowd_problem.json"]
    bpy.ops.motion_planner.export_problem(filepath=str(written[0]), crowd=True)
    if bpy.ops.motion_planner.plan_crowd() != {'FINISHED'}:
        sys.exit(f"error: crowd planning failed: {json.loads(settings.last_crowd_plan)['message']}")
    plan = json.loads(settings.last_crowd_plan)
    (out / "crowd_plan.json").write_text(json.dumps(plan, indent=1))
    bpy.ops.motion_planner.bake_crowd()
    report = json.loads(settings.last_crowd_report)
    written.append(out / "crowd_plan.json")
    for fmt, ext in (('GLTF', "glb"), ('FBX', "fbx")):
        path = out / f"{scene_name}.{ext}"
        if bpy.ops.motion_planner.export(filepath=str(path), format=fmt, crowd=True) != {'FINISHED'}:
            sys.exit(f"error: the crowd's {fmt} export failed")
        written.append(path)
    baked_blend = out / f"{scene_name}_baked.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(baked_blend), compress=True, copy=True)
    written.append(baked_blend)
    if render:
        scene = bpy.context.scene
        scene.render.engine = 'CYCLES'
        scene.cycles.device, scene.cycles.samples, scene.cycles.use_denoising = 'CPU', 12, False
        x0, y0, x1, y1 = json.loads(written[0].read_text()).get("bounds", (-15, -15, 15, 15))
        top = _camera(
            bpy,
            "Demo Top",
            ((x0 + x1) / 2, (y0 + y1) / 2, 40.0),
            ((x0 + x1) / 2, (y0 + y1) / 2, 0.0),
            ortho_scale=max(x1 - x0, (y1 - y0) * 4 / 3) + 2.0,
        )
        middle = (scene.frame_start + scene.frame_end) // 2
        written.append(_render(bpy, top, middle, out / "crowd_top_view.png", (800, 600)))
    print("\n== Motion Planner crowd demo:", scene_name, "==")
    print(f"plan: {plan['status']} - {plan['message']} ({plan['stats']['seconds']:.1f} s)")
    gap = report["min_separation_m"]
    print(
        f"bake: {len(report['characters'])} members, {report['frames']} frames; deviation from the plans at most "
        f"{report['plan_deviation_max_m'] * 1000:.3f} mm; closest two "
        f"{'n/a' if gap is None else f'{gap:.3f} m'} apart"
    )
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="hurdles", help="an example scene in sample_blends/ (default hurdles)")
    parser.add_argument("--output", default=str(REPO_ROOT / "demo_output"))
    parser.add_argument("--no-render", action="store_true", help="skip the pictures")
    args = parser.parse_args()
    clock = time.perf_counter()
    out = Path(args.output).resolve()
    out.mkdir(parents=True, exist_ok=True)
    blend = REPO_ROOT / "sample_blends" / f"{args.scene}.blend"
    if not blend.is_file():
        sys.exit(
            f"error: no example scene {blend}; choose one of "
            f"{sorted(p.stem for p in (REPO_ROOT / 'sample_blends').glob('*.blend'))}"
        )

    import bpy

    from motion_planner import parse_problem
    from motion_planner.svg import render_svg

    blender_env.enable_extension(bpy, tempfile.mkdtemp(prefix="mp_demo_"))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    settings = bpy.context.scene.motion_planner
    if settings.crowd is not None and settings.goal is None:
        for path in crowd_demo(bpy, args.scene, out, not args.no_render):
            print(f"  {path}")
        print(f"done in {time.perf_counter() - clock:.1f} s")
        return
    written = []
    problem_path = out / "problem.json"
    bpy.ops.motion_planner.export_problem(filepath=str(problem_path))
    written.append(problem_path)
    if bpy.ops.motion_planner.plan_path() != {'FINISHED'}:
        sys.exit(f"error: planning failed: {json.loads(settings.last_plan)['message']}")
    plan = json.loads(settings.last_plan)
    (out / "plan.json").write_text(json.dumps(plan, indent=1))
    problem_data = json.loads(problem_path.read_text())
    (out / "plan.svg").write_text(render_svg(parse_problem(problem_data), plan))
    written += [out / "plan.json", out / "plan.svg"]
    bpy.ops.motion_planner.bake()
    report = json.loads(settings.last_report)
    targets = sys.modules[f"{blender_env.module_name()}.animation.export_formats"].TARGETS
    for target, spec in targets.items():  # one file per engine, in that engine's format
        path = out / f"{args.scene}_{target.lower()}.{'glb' if spec.format == 'GLTF' else 'fbx'}"
        if bpy.ops.motion_planner.export(filepath=str(path), target=target) != {'FINISHED'}:
            sys.exit(f"error: the {target} export failed")
        written.append(path)
    baked_blend = out / f"{args.scene}_baked.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(baked_blend), compress=True, copy=True)
    written.append(baked_blend)
    if not args.no_render:
        written += render_pictures(bpy, problem_data, plan, out)

    stats = plan["stats"]
    print("\n== Motion Planner demo:", args.scene, "==")
    print(f"plan: {plan['status']} - {plan['message']}")
    print(
        f"  cost {plan['cost']:.2f}, {plan['duration']:.2f} s of motion, motions: "
        f"{' '.join(s['motion'] for s in plan['segments'])}"
    )
    print(f"  planned in {stats['seconds'] * 1000:.0f} ms ({stats['expansions']} expansions)")
    clearance = report["min_clearance_m"]
    print(
        f"bake: {report['strips']} strips, {report['frames']} frames; deviation from the plan "
        f"{report['plan_deviation_max_m'] * 1000:.3f} mm; min clearance "
        f"{'n/a' if clearance is None else f'{clearance:.3f} m'}; foot skate {report['foot_skate_ratio']:.3f} "
        f"(the clips alone {report['clip_skate_ratio']:.3f})"
    )
    print("files:")
    for path in written:
        print(f"  {path}")
    print(f"done in {time.perf_counter() - clock:.1f} s")


if __name__ == "__main__":
    main()
