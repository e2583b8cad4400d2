"""Editing the motion library and the behaviour graph from the panel's buttons."""

import pytest

pytestmark = pytest.mark.blender


@pytest.fixture
def demo(blender):
    assert blender.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    return blender, blender.context.scene.motion_planner


def test_default_graph_links_the_kinds(demo):
    bpy, settings = demo
    settings.transitions.clear()
    assert bpy.ops.motion_planner.default_graph() == {'FINISHED'}
    edges = {(t.source, t.target): t.cost for t in settings.transitions}
    assert edges[("jog", "jump")] == pytest.approx(0.2) and edges[("walk", "walk")] == 0.0
    assert ("idle", "jump") not in edges and ("jump", "idle") not in edges


def test_default_graph_jumps_from_a_walk_or_standing_where_nothing_runs(demo):
    """Without a jog or run, a jump is reached from the walk and from idle, and lands into idle too."""
    bpy, settings = demo
    settings.motions.remove(settings.motions.find("jog"))
    settings.transitions.clear()
    assert bpy.ops.motion_planner.default_graph() == {'FINISHED'}
    edges = {(t.source, t.target) for t in settings.transitions}
    assert {("walk", "jump"), ("idle", "jump"), ("jump", "idle"), ("jump", "walk")} <= edges


def test_add_and_remove_transitions(demo):
    bpy, settings = demo
    count = len(settings.transitions)
    settings.active_motion_index = 3  # jump
    assert bpy.ops.motion_planner.add_transition() == {'FINISHED'}
    edge = settings.transitions[-1]
    assert (edge.source, edge.target) == ("jump", "jump")
    assert settings.active_transition_index == count
    assert bpy.ops.motion_planner.remove_transition() == {'FINISHED'}
    assert len(settings.transitions) == count


def test_remove_motion_takes_its_transitions_and_keeps_its_actions(demo):
    bpy, settings = demo
    jump = settings.motions["jump"]
    action, inplace = jump.action.name, jump.inplace_action.name
    settings.active_motion_index = 3
    assert bpy.ops.motion_planner.remove_motion() == {'FINISHED'}
    assert "jump" not in settings.motions
    assert all("jump" not in (t.source, t.target) for t in settings.transitions)
    assert action in bpy.data.actions and inplace in bpy.data.actions
    assert settings.active_motion_index == 2


def test_bad_speeds_text_is_reported_when_planning(demo):
    bpy, settings = demo
    bpy.context.scene.cursor.location = (4, 0, 0)
    bpy.ops.motion_planner.add_goal()
    settings.motions["walk"].speeds = "fast"
    with pytest.raises(RuntimeError, match="speeds must be numbers"):
        bpy.ops.motion_planner.plan_path()
