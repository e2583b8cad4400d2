"""The crowd example scenes open ready for Plan Crowd, plan every member validly and bake without two
members' disks overlapping (crowd_plaza, 40 members, takes most of a minute; crowd_doorway is run by the
demo's test, tests/sample_blends/test_demo_exports.py)."""

import json

import pytest
from paths import REPO_ROOT

from motion_planner import crowd as core_crowd

pytestmark = pytest.mark.blender


@pytest.mark.parametrize("name, count", [("crowd_crossing", 20), ("crowd_plaza", 40)])
def test_crowd_scene_plans_and_bakes_apart(blender, tmp_path, name, count):
    bpy = blender
    assert bpy.ops.wm.open_mainfile(filepath=str(REPO_ROOT / "sample_blends" / f"{name}.blend")) == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    assert settings.crowd is not None and len(settings.motions) == 4
    problem_file = tmp_path / "crowd.json"
    assert bpy.ops.motion_planner.export_problem(filepath=str(problem_file), crowd=True) == {'FINISHED'}
    data = json.loads(problem_file.read_text())
    assert len(data["characters"]) == count
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    plan = json.loads(settings.last_crowd_plan)
    assert plan["status"] == "found", plan["message"]
    assert core_crowd.validate_crowd(data, plan) == []
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    report = json.loads(settings.last_crowd_report)
    assert len(report["characters"]) == count and report["not_baked"] == []
    assert report["min_separation_m"] >= -0.01
    assert report["plan_deviation_max_m"] < 0.001
    if name == "crowd_plaza":  # the two carts move, the benches and planters stand
        assert sorted(o["name"] for o in data["obstacles"] if "track" in o) == ["Cart 1", "Cart 2"]
