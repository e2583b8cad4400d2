"""``make demo`` writes one file per engine target, and each passes the outside checks."""

import json
import sys

import blender_env
import outside_tools
import pytest
from paths import REPO_ROOT

from motion_planner import crowd, parse_problem

pytestmark = pytest.mark.blender


def test_demo_writes_one_checked_file_per_target(blender, tmp_path, monkeypatch):
    bpy = blender
    sys.path.insert(0, str(REPO_ROOT / "tools"))
    import demo

    monkeypatch.setattr(sys, "argv", ["demo.py", "--no-render", "--output", str(tmp_path)])
    demo.main()
    scene = bpy.context.scene
    armature = scene.motion_planner.character
    problem = parse_problem(json.loads((tmp_path / "problem.json").read_text()))
    plan = json.loads((tmp_path / "plan.json").read_text())
    fps = scene.render.fps / scene.render.fps_base
    targets = sys.modules[f"{blender_env.module_name()}.animation.export_formats"].TARGETS
    written = sorted(p.name for p in tmp_path.glob("hurdles_*.*") if p.suffix in (".glb", ".fbx"))
    assert written == sorted(
        f"hurdles_{t.lower()}.{'glb' if s.format == 'GLTF' else 'fbx'}" for t, s in targets.items()
    )
    for target, spec in targets.items():
        path = tmp_path / f"hurdles_{target.lower()}.{'glb' if spec.format == 'GLTF' else 'fbx'}"
        node = spec.armature_node or armature.name
        figures = outside_tools.check_export(
            path,
            tmp_path,
            problem,
            plan,
            name=f"{armature.name}_{scene.name}".replace(" ", "_"),
            node_name=node,
            carrier="root" if spec.root_motion == 'BONE' else node,
            duration=(scene.frame_end - scene.frame_start) / fps,
        )
        print(path.name, figures)


def test_demo_runs_a_crowd_scene_as_a_crowd(blender, tmp_path, monkeypatch):
    bpy = blender
    sys.path.insert(0, str(REPO_ROOT / "tools"))
    import demo

    monkeypatch.setattr(sys, "argv", ["demo.py", "--scene", "crowd_doorway", "--no-render", "--output", str(tmp_path)])
    demo.main()
    settings = bpy.context.scene.motion_planner
    data = json.loads((tmp_path / "crowd_problem.json").read_text())
    plan = json.loads((tmp_path / "crowd_plan.json").read_text())
    assert plan["status"] == "found" and len(plan["characters"]) == 12
    assert crowd.validate_crowd(data, plan) == []
    for c in data["characters"]:  # 6 each way through the door: from one side of the wall to the other
        assert c["position"][0] * c["goal"]["position"][0] < 0
    report = json.loads(settings.last_crowd_report)
    assert report["min_separation_m"] >= -0.01 and report["plan_deviation_max_m"] < 0.001
    for name in ("crowd_doorway.glb", "crowd_doorway.fbx", "crowd_doorway_baked.blend", "crowd_problem.json"):
        assert (tmp_path / name).stat().st_size > 0, name
