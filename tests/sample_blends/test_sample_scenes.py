"""Each example scene opens ready to press Plan Path, plans, bakes and gives a sound report."""

import json

import pytest
from paths import REPO_ROOT

from motion_planner import parse_problem
from motion_planner.validate import check_plan

pytestmark = pytest.mark.blender

SCENES = ["open_field", "obstacle_in_front", "hurdles", "moving_carts", "sliding_gate", "garden_path"]


@pytest.mark.parametrize("name", SCENES)
def test_sample_scene_plans_and_bakes(blender, tmp_path, name):
    bpy = blender
    path = REPO_ROOT / "sample_blends" / f"{name}.blend"
    assert bpy.ops.wm.open_mainfile(filepath=str(path)) == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    assert settings.character is not None and len(settings.motions) == 4
    assert (settings.goal is not None) != (name == "garden_path")  # the garden path's end is its goal
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    problem_file = tmp_path / "problem.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(problem_file)) == {'FINISHED'}
    problem = parse_problem(json.loads(problem_file.read_text()))
    plan = json.loads(settings.last_plan)
    assert check_plan(problem, plan) == []
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    report = json.loads(settings.last_report)
    assert report["plan_deviation_max_m"] < 0.001
    assert report["min_clearance_m"] is None or report["min_clearance_m"] >= -0.01
    assert report["foot_skate_ratio"] - report["clip_skate_ratio"] < 0.02
    motions = [s["motion"] for s in plan["segments"]]
    if name == "hurdles":
        assert motions.count("jump") == 3
    if name == "garden_path":
        assert problem.corridor is not None and "jump" in motions  # the low step
        assert problem.goal_position == pytest.approx(problem.corridor.points[-1].tolist())
    if name in ("moving_carts", "sliding_gate"):
        assert any(o.track is not None for o in problem.obstacles)
