"""Exports for each engine target: faithful when Blender reads them back, clean as the engines'
ecosystems' own tools (Khronos glTF-Validator, Assimp) read them, and without a trace in the scene."""

import json

import numpy as np
import outside_tools
import pytest
from exports import reimport
from mocap import import_bvh

from motion_planner import parse_problem

pytestmark = pytest.mark.blender

TARGETS = ('GENERIC', 'UNREAL', 'UNITY', 'GODOT', 'THREEJS')
EXTENSIONS = {'GLTF': "glb", 'FBX': "fbx"}
DEFAULT_FORMAT = {'GENERIC': 'GLTF', 'UNREAL': 'FBX', 'UNITY': 'FBX', 'GODOT': 'GLTF', 'THREEJS': 'GLTF'}
ROOT_MOTION = {'GENERIC': 'OBJECT', 'UNREAL': 'BONE', 'UNITY': 'OBJECT', 'GODOT': 'BONE', 'THREEJS': 'OBJECT'}
MM = 0.001


@pytest.fixture
def baked(blender, tmp_path):
    """The demo character baked round a box; returns (bpy, problem, plan)."""
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    scene = bpy.context.scene
    scene.cursor.location = (8.0, 3.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    scene.cursor.location = (4.0, 1.0, 0.0)
    assert bpy.ops.motion_planner.add_obstacle(size_x=1.0, size_y=2.0, height=1.2) == {'FINISHED'}
    path = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(path)) == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    scene.frame_set(scene.frame_start + 3)  # export from some frame other than the first
    return bpy, parse_problem(json.loads(path.read_text())), json.loads(scene.motion_planner.last_plan)


def joints(bpy, armature, frames, names=None):
    """World positions (F, B, 3) of the named bones' heads (the joints: glTF keeps no tails), of the
    skinned meshes' vertices (F, V, 3), which show the leaf bones' turns too, and of the origin (F, 3)."""
    scene = bpy.context.scene
    names = names or [b.name for b in armature.pose.bones]
    meshes = [
        o
        for o in bpy.data.objects
        if o.type == 'MESH' and any(m.type == 'ARMATURE' and m.object == armature for m in o.modifiers)
    ]
    heads, vertices, origin = [], [], []
    for frame in frames:
        scene.frame_set(frame)
        world = np.array(armature.matrix_world)
        heads.append([(world @ np.r_[np.array(armature.pose.bones[n].head), 1.0])[:3] for n in names])
        origin.append(world[:3, 3])
        depsgraph = bpy.context.evaluated_depsgraph_get()
        points = []
        for mesh in meshes:
            evaluated = mesh.evaluated_get(depsgraph)
            data = evaluated.to_mesh()
            co = np.empty(len(data.vertices) * 3)
            data.vertices.foreach_get("co", co)
            m = np.array(evaluated.matrix_world)
            points.append(co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3])
            evaluated.to_mesh_clear()
        vertices.append(np.concatenate(points) if points else np.empty((0, 3)))
    return np.array(heads), np.array(vertices), np.array(origin)


def _export(bpy, path, target, fmt=None, root_motion='TARGET'):
    kwargs = {"root_motion": root_motion} if fmt is None else {"format": fmt, "root_motion": root_motion}
    assert bpy.ops.motion_planner.export(filepath=str(path), target=target, **kwargs) == {'FINISHED'}
    return path


@pytest.mark.parametrize("fmt", ['GLTF', 'FBX'])
def test_every_target_reimports_to_the_baked_pose_within_a_millimetre(baked, tmp_path, fmt):
    """Every joint (bone head), every skinned vertex and the root, at every frame, read back by
    Blender's own importers."""
    bpy, _, _ = baked
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    names = [b.name for b in armature.pose.bones]
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    expected, skin, origin = joints(bpy, armature, frames)
    errors = {}
    for target in TARGETS:
        path = _export(bpy, tmp_path / f"{target}.{EXTENSIONS[fmt]}", target, fmt)
        imported, new = reimport(bpy, path)
        local = [f - scene.frame_start for f in frames]  # the file's time 0 is the first baked frame
        got, got_skin, got_origin = joints(bpy, imported, local, names)
        if ROOT_MOTION[target] == 'BONE':
            assert "root" in imported.pose.bones, target
            root, _, _ = joints(bpy, imported, local, ["root"])
            root = root[:, 0]
            # the node stands at the identity, the root bone carries the whole path
            assert np.abs(got_origin).max() < 1e-6, target
        else:
            root = got_origin
        joint_error = float(np.linalg.norm(got - expected, axis=2).max())
        # the file may split vertices (glTF: one per face corner); match them at the first frame
        nearest = np.argmin(np.linalg.norm(got_skin[0][:, None] - skin[0][None], axis=2), axis=1)
        skin_error = float(np.linalg.norm(got_skin - skin[:, nearest], axis=2).max())
        root_error = float(np.linalg.norm(root - origin, axis=1).max())
        action = imported.animation_data.action
        errors[target] = (joint_error, skin_error, root_error, tuple(round(f) for f in action.frame_range))
        for obj in new:
            bpy.data.objects.remove(obj)
    print(fmt, errors)
    for target, (joint_error, skin_error, root_error, keyed) in errors.items():
        assert joint_error < MM and skin_error < MM and root_error < MM, (target, errors[target])
        assert keyed == (0, scene.frame_end - scene.frame_start), (target, keyed)


def _snapshot(bpy):
    """Everything an export might touch, comparable."""
    scene = bpy.context.scene
    view_layer = bpy.context.view_layer
    view_layer.update()
    objects = {}
    for obj in bpy.data.objects:
        animation = obj.animation_data
        objects[obj.name] = (
            obj.type,
            obj.data.name if obj.data else None,
            obj.parent.name if obj.parent else None,
            tuple(round(v, 6) for row in obj.matrix_world for v in row),
            obj.select_get(view_layer=view_layer),
            obj.hide_get(view_layer=view_layer),
            obj.hide_viewport,
            tuple(m.object.name for m in obj.modifiers if m.type == 'ARMATURE' and m.object),
            None
            if animation is None
            else (
                animation.action.name if animation.action else None,
                tuple(
                    (
                        t.name,
                        t.mute,
                        tuple((s.name, s.action.name, s.frame_start, s.frame_end, s.mute) for s in t.strips),
                    )
                    for t in animation.nla_tracks
                ),
            ),
            tuple((pb.name, tuple(c.type for c in pb.constraints)) for pb in obj.pose.bones) if obj.pose else (),
        )
    return {
        "objects": objects,
        "active": view_layer.objects.active.name if view_layer.objects.active else None,
        "frame": (scene.frame_current, scene.frame_start, scene.frame_end, scene.name),
        "blocks": {
            kind: sorted((b.name, b.users) for b in getattr(bpy.data, kind))
            for kind in ("objects", "meshes", "armatures", "actions", "collections", "materials")
        },
        "bones": {a.name: sorted(b.name for b in a.bones) for a in bpy.data.armatures},
        "collections": sorted((c.name, tuple(sorted(o.name for o in c.objects))) for c in bpy.data.collections),
    }


def test_exports_leave_the_scene_exactly_as_it_was(baked, tmp_path):
    bpy, _, _ = baked
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    # a user's object named as the Unreal target names its armature node, which the export borrows
    user = bpy.data.objects.new("Armature", None)
    scene.collection.objects.link(user)
    bpy.context.view_layer.objects.active = armature
    armature.select_set(True)
    body = armature.children[0]
    body.hide_viewport = True  # disabled in the viewport: still exported
    prop = bpy.data.objects.new("Prop", bpy.data.meshes.new("Prop"))  # a prop held in the right hand
    prop.data.from_pydata([(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0)], [], [(0, 1, 2)])
    scene.collection.objects.link(prop)
    prop.parent, prop.parent_type, prop.parent_bone = armature, 'BONE', "hand.R"
    before = _snapshot(bpy)
    for target in TARGETS:
        for fmt, extension in EXTENSIONS.items():
            path = _export(bpy, tmp_path / f"{target}.{extension}", target, fmt)
            assert _snapshot(bpy) == before, (target, fmt)
            tree = outside_tools.nodes(outside_tools.assimp_scene(path, tmp_path))
            assert "Prop" in outside_tools.below(tree, "hand.R"), (target, fmt)
            assert body.name in tree, (target, fmt)


def test_bad_exports_report_and_change_nothing(baked, tmp_path):
    bpy, _, _ = baked
    armature = bpy.context.scene.motion_planner.character
    before = _snapshot(bpy)
    with pytest.raises(RuntimeError, match="does not exist"):
        bpy.ops.motion_planner.export(filepath=str(tmp_path / "nowhere" / "x.glb"), target='GODOT')
    armature.scale = (2.0, 2.0, 2.0)
    with pytest.raises(RuntimeError, match=r"scale 1 on the top node.*Root Motion set to Bone.*not rescale"):
        bpy.ops.motion_planner.export(filepath=str(tmp_path / "x.fbx"), target='UNITY')
    # what the message offers works: the motion and the scale on a root bone, the top node at scale 1
    assert bpy.ops.motion_planner.export(filepath=str(tmp_path / "bone.fbx"), target='UNITY', root_motion='BONE') == {
        'FINISHED'
    }
    armature.scale = (1.0, 1.0, 1.0)
    bpy.context.scene.unit_settings.scale_length = 2.0
    with pytest.raises(RuntimeError, match="set it to 1, or export FBX"):
        bpy.ops.motion_planner.export(filepath=str(tmp_path / "x.glb"), target='THREEJS')
    bpy.context.scene.unit_settings.scale_length = 1.0
    active = bpy.context.view_layer.objects.active
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='POSE')
    with pytest.raises(RuntimeError, match="switch to Object Mode"):
        bpy.ops.motion_planner.export(filepath=str(tmp_path / "x.glb"), target='GENERIC')
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.objects.active = active
    assert _snapshot(bpy) == before
    assert not (tmp_path / "x.fbx").exists() and not (tmp_path / "x.glb").exists()


def test_export_refuses_a_bake_whose_rig_has_lost_a_bone_since(baked, tmp_path):
    """A bone renamed after the bake is keyed under its old name and would stand still in the file: Export
    names it and writes nothing; named back, the export goes through."""
    bpy, _, _ = baked
    bone = bpy.context.scene.motion_planner.character.data.bones["thigh.L"]
    bone.name = "Thigh_L"
    with pytest.raises(RuntimeError, match=r"lacks the bones thigh\.L.*then bake again"):
        bpy.ops.motion_planner.export(filepath=str(tmp_path / "x.glb"), target='GENERIC')
    assert not (tmp_path / "x.glb").exists()
    bone.name = "thigh.L"
    assert bpy.ops.motion_planner.export(filepath=str(tmp_path / "x.glb"), target='GENERIC') == {'FINISHED'}


def test_the_target_chooses_the_format_an_override_moves_the_root_motion_and_the_name_is_the_users(baked, tmp_path):
    bpy, _, _ = baked
    settings = bpy.context.scene.motion_planner
    armature = settings.character
    path = _export(bpy, tmp_path / "unreal.fbx", 'UNREAL')  # no format given: the target's (FBX)
    assert path.read_bytes()[:18] == b"Kaydara FBX Binary"
    data = outside_tools.assimp_scene(_export(bpy, tmp_path / "moving.fbx", 'UNREAL', 'FBX', 'OBJECT'), tmp_path)
    assert "root" not in outside_tools.nodes(data)  # the motion on the node, which keeps the character's name
    assert armature.name in [c["name"] for c in data["animations"][0]["channels"]]
    settings.export_animation_name = "Hurdles Run"
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    duration = (scene.frame_end - scene.frame_start) / fps
    scene.frame_end += 40  # the scene's range changed after the bake: the export keeps the bake's
    for fmt in ('GLTF', 'FBX'):
        path = _export(bpy, tmp_path / f"godot.{EXTENSIONS[fmt]}", 'GODOT', fmt)
        assert path.read_bytes()[:4] == (b"glTF" if fmt == 'GLTF' else b"Kayd")
        (animation,) = outside_tools.assimp_scene(path, tmp_path)["animations"]
        assert animation["name"] == "Hurdles_Run"
        assert animation["duration"] / animation["tickspersecond"] == pytest.approx(duration, abs=1e-4)


@pytest.mark.parametrize("target", TARGETS)
def test_outside_tools_read_one_clean_animation(baked, tmp_path, target):
    """Both formats of every target pass outside_tools.check_export (the validator, Assimp, the
    file's own rotation keys), with a key for every baked frame on the root."""
    bpy, problem, plan = baked
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    fps = scene.render.fps / scene.render.fps_base
    duration = (scene.frame_end - scene.frame_start) / fps
    assert duration == pytest.approx(plan["duration"], abs=1.0 / fps)  # the last frame is the plan's end
    skinned = {g.name for mesh in armature.children for g in mesh.vertex_groups} & set(armature.data.bones.keys())
    name = f"{armature.name}_{scene.name}".replace(" ", "_")
    node_name = "Armature" if target == 'UNREAL' else armature.name
    for fmt in (DEFAULT_FORMAT[target], 'FBX' if DEFAULT_FORMAT[target] == 'GLTF' else 'GLTF'):
        path = _export(bpy, tmp_path / f"{target}.{EXTENSIONS[fmt]}", target, fmt)
        bones = set(armature.data.bones.keys()) | ({"root"} if ROOT_MOTION[target] == 'BONE' else set())
        figures = outside_tools.check_export(
            path,
            tmp_path,
            problem,
            plan,
            name=name,
            node_name=node_name,
            carrier="root" if ROOT_MOTION[target] == 'BONE' else node_name,
            duration=duration,
            bones=bones,
            skinned=skinned,
        )
        print(target, fmt, figures)
        assert figures["keys"] == scene.frame_end - scene.frame_start + 1


def test_a_cmu_mocap_rig_exports_faithfully(blender, tmp_path):
    """A real mocap skeleton (CMU subject 9, from BVH: Euler bones, no mesh, the hips at the top and
    no root bone) re-imports within 1 mm at every frame for the targets that key a root bone."""
    bpy = blender
    armature, run = import_bvh(bpy, "cmu_09_11_run.bvh")
    settings = bpy.context.scene.motion_planner
    settings.character = armature
    assert bpy.ops.motion_planner.add_motion(action=run.name, kind='RUN', source_fps=120.0005, name="run") == {
        'FINISHED'
    }
    edge = settings.transitions.add()
    edge.source, edge.target, edge.cost = "run", "run", 0.1
    settings.character_radius = 0.3
    start = armature.matrix_world.translation
    bpy.context.scene.cursor.location = (start.x + 4.0, start.y - 6.0, 0.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    scene = bpy.context.scene
    names = [b.name for b in armature.pose.bones]
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    expected, _, origin = joints(bpy, armature, frames)
    for target, fmt in (('UNREAL', 'FBX'), ('GODOT', 'GLTF'), ('UNITY', 'FBX')):
        path = _export(bpy, tmp_path / f"{target}.{EXTENSIONS[fmt]}", target, fmt)
        imported, new = reimport(bpy, path)
        local = [f - scene.frame_start for f in frames]
        got, _, got_origin = joints(bpy, imported, local, names)
        root = joints(bpy, imported, local, ["root"])[0][:, 0] if ROOT_MOTION[target] == 'BONE' else got_origin
        joint_error = float(np.linalg.norm(got - expected, axis=2).max())
        root_error = float(np.linalg.norm(root - origin, axis=1).max())
        print(target, fmt, f"CMU joints {joint_error * 1000:.4f} mm, root {root_error * 1000:.4f} mm")
        assert joint_error < MM and root_error < MM, (target, joint_error, root_error)
        for obj in new:
            bpy.data.objects.remove(obj)


def test_a_path_without_the_formats_extension_gets_it_and_the_file_is_tidied(baked, tmp_path):
    """The glTF exporter writes name.glb for name.gltf or name: that file is the one named and reported."""
    import sys

    bpy, _, _ = baked
    export_formats = next(m for n, m in sys.modules.items() if n.endswith(".animation.export_formats"))
    for given in ("run.gltf", "run_plain"):
        assert bpy.ops.motion_planner.export(filepath=str(tmp_path / given), format='GLTF') == {'FINISHED'}
        written = tmp_path / (given.rsplit(".", 1)[0] + ".glb")
        gltf, _ = export_formats.read_glb(written)
        assert [a["name"] for a in gltf["animations"]] == [
            export_formats.animation_name(bpy.context.scene.motion_planner.character.name, bpy.context.scene.name)
        ]
