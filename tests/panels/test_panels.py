"""Every panel draws for empty and fully set-up scenes, and every button that cannot run says why."""

import json
import types
from unittest import mock

import pytest

pytestmark = pytest.mark.blender

PANELS = (
    "MOTION_PLANNER_PT_main",
    "MOTION_PLANNER_PT_character",
    "MOTION_PLANNER_PT_goal",
    "MOTION_PLANNER_PT_route",
    "MOTION_PLANNER_PT_obstacles",
    "MOTION_PLANNER_PT_motions",
    "MOTION_PLANNER_PT_graph",
    "MOTION_PLANNER_PT_settings",
    "MOTION_PLANNER_PT_status",
    "MOTION_PLANNER_PT_crowd",
)


class RecordingLayout:
    """Stands in for UILayout (background Blender has no regions): checks every path it is given."""

    def __init__(self, bpy, record):
        self._bpy, self.record = bpy, record

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)

    def _sub(self, *args, **kwargs):
        return RecordingLayout(self._bpy, self.record)

    row = column = box = split = column_flow = grid_flow = _sub

    def _check(self, data, prop):
        assert data is not None, f"drawing a property of None: {prop}"
        assert prop in data.bl_rna.properties, f"{data.bl_rna.identifier} has no property {prop}"
        self.record.append(("prop", data.bl_rna.identifier, prop))

    def prop(self, data, prop, **kwargs):
        self._check(data, prop)

    def prop_search(self, data, prop, search_data, search_prop, **kwargs):
        self._check(data, prop)
        self._check(search_data, search_prop)

    def label(self, **kwargs):
        assert isinstance(kwargs.get("text", ""), str)
        self.record.append(("label", kwargs.get("text", "")))

    def separator(self, **kwargs):
        pass

    def template_list(self, list_type, list_id, data, prop, active_data, active_prop, **kwargs):
        assert hasattr(self._bpy.types, list_type), list_type
        self._check(data, prop)
        self._check(active_data, active_prop)

    def operator(self, idname, **kwargs):
        module, name = idname.split(".")
        op = getattr(getattr(self._bpy.ops, module), name)
        rna = op.get_rna_type()
        self.record.append(("operator", idname))

        class Properties:
            def __setattr__(self, key, value):
                assert key in rna.properties, f"{idname} has no property {key}"

        return Properties()


def draw_all(bpy):
    record = []
    for name in PANELS:
        panel = getattr(bpy.types, name)
        if hasattr(panel, "poll") and not panel.poll(bpy.context):
            continue
        panel.draw(types.SimpleNamespace(layout=RecordingLayout(bpy, record)), bpy.context)
    return record


def test_panels_draw_for_an_empty_scene(blender):
    record = draw_all(blender)
    assert ("operator", "motion_planner.plan_path") in record
    assert ("operator", "motion_planner.setup_demo_character") in record
    assert ("label", "No plan yet") in record


def test_panels_draw_for_a_set_up_scene(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    bpy.context.scene.cursor.location = (6, 2, 0)
    bpy.ops.motion_planner.add_goal()
    bpy.context.scene.cursor.location = (3, 0.5, 0)
    bpy.ops.motion_planner.add_obstacle()
    obstacle = bpy.context.scene.motion_planner.obstacles.objects[0]
    bpy.context.view_layer.objects.active = obstacle
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake() == {'FINISHED'}
    record = draw_all(bpy)
    props = {(kind, owner, prop) for kind, owner, prop in (r for r in record if r[0] == "prop")}
    assert ("prop", "MotionPlannerMotion", "turn_mode") in props  # the active motion's details
    assert ("prop", "MotionPlannerObjectSettings", "height_override") in props  # the active obstacle
    assert ("operator", "motion_planner.make_pingpong") in record
    labels = [r[1] for r in record if r[0] == "label"]
    assert "Found" in labels and any(label.startswith("Baked") for label in labels)
    assert "The cheapest plan on the lattice" in labels  # the default weight 1: the search's bound
    report = json.loads(bpy.context.scene.motion_planner.last_report)
    assert f"Pose pop {report['pose_pop_ratio']:.2f}x the clips' own" in " ".join(labels)
    for start in ("Pose pop", "Rotation flips 0", "Foot float", "Overstretched legs 0 frames"):
        assert any(label.startswith(start) for label in labels), start
    worst = max(range(report["strips"]), key=lambda i: report["per_strip"][i]["pose_pop_ratio"])
    assert any(f"worst in strip {worst} " in label for label in labels if label.startswith("Pose pop"))
    settings = bpy.context.scene.motion_planner
    with mock.patch.object(json, "loads", side_effect=AssertionError("a panel parsed JSON in draw")):
        assert [r[1] for r in draw_all(bpy) if r[0] == "label"] == labels
    settings.last_plan = '{"status": "no_path", "message": "set by a script", "stats": {"expansions": 7}}'
    settings.last_report = ""
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert labels[labels.index("No Path") :][:3] == ["No Path", "set by a script", "7 expansions in 0 ms"]
    assert not any(label.startswith("Baked") for label in labels)
    settings.character_radius = 0.0
    radius = max(m.body_radius for m in settings.motions)
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert f"Automatic radius: {radius:.2f} m (posed motions)" in labels


def test_the_status_shows_how_close_a_weighted_plan_is_to_the_cheapest(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    bpy.context.scene.cursor.location = (30, 8, 0)
    bpy.ops.motion_planner.add_goal()
    bpy.context.scene.motion_planner.weight = 1.5
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    bound = json.loads(bpy.context.scene.motion_planner.last_plan)["stats"]["bound"]
    assert 1.0005 < bound <= 1.5  # weighted: the proof stops short of the cheapest plan
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert f"Within {100 * (bound - 1):.1f}% of the cheapest plan" in labels


def test_a_plan_the_scout_found_before_the_limit_is_kept_and_its_bound_shown(blender, capfd):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    bpy.context.scene.cursor.location = (40, 12, 0)
    bpy.ops.motion_planner.add_goal()
    settings = bpy.context.scene.motion_planner
    settings.max_expansions = 2000  # too few to prove the cheapest plan, enough for the scout to find one
    assert bpy.ops.motion_planner.plan_path() == {'FINISHED'}
    plan = json.loads(settings.last_plan)
    assert plan["status"] == "found" and "scout_weight" in plan["stats"]
    assert "Warning: found: reached the goal" in capfd.readouterr().out  # not proved within the weight
    assert "settings.max_expansions" in plan["message"]
    bound = plan["stats"]["bound"]
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert bound > 1.0005 and f"Within {100 * (bound - 1):.1f}% of the cheapest plan" in labels


@pytest.mark.parametrize(
    "operator, message",
    [
        ("plan_path", "Set the character (an armature) first"),
        ("bake", "Set the character first"),
        ("export", "Set the character first"),
        ("add_motion", "Set the character (an armature) first"),
        ("remove_motion", "The motion library is empty"),
        ("add_transition", "Add motions to the library first"),
        ("remove_transition", "The behaviour graph has no transitions"),
        ("default_graph", "Add motions to the library first"),
        ("clear", "There is no plan or bake to clear"),
        ("make_pingpong", "Select the obstacles (mesh objects) to move"),
        ("export_problem", "Set the character and the goal (or a route) first"),
        ("add_crowd", "Set the character (an armature) first"),
        ("plan_crowd", "Set the crowd (a collection of armatures) first"),
        ("bake_crowd", "Set the crowd first"),
    ],
)
def test_poll_messages_on_an_empty_scene(blender, operator, message):
    with pytest.raises(RuntimeError) as error:
        getattr(blender.ops.motion_planner, operator)()
    assert message in str(error.value)


def test_poll_messages_step_by_step(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}

    def message(operator):
        with pytest.raises(RuntimeError) as error:
            getattr(bpy.ops.motion_planner, operator)()
        return str(error.value)

    assert "Set the goal (an empty) or a route first" in message("plan_path")
    assert "Plan a path first" in message("bake")
    assert "Bake to the timeline first" in message("export")
    bpy.context.scene.cursor.location = (5, 0, 0)
    bpy.ops.motion_planner.add_goal()
    bpy.context.scene.motion_planner.last_plan = '{"status": "no_path"}'
    assert "The last plan did not reach the goal" in message("bake")


def test_settings_are_saved_with_the_blend_and_restored(blender, tmp_path):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    settings.weight, settings.crossfade_frames, settings.goal_radius = 1.5, 9, 0.75
    settings.motions["walk"].speeds = "1 1.25"
    path = tmp_path / "saved.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(bpy.context.scene.motion_planner.motions) == 0
    bpy.ops.wm.open_mainfile(filepath=str(path))
    settings = bpy.context.scene.motion_planner
    assert (settings.weight, settings.crossfade_frames, settings.goal_radius) == (1.5, 9, 0.75)
    assert settings.motions["walk"].speeds == "1 1.25" and settings.character.name == "MP Demo Character"
    assert [t.source for t in settings.transitions][:2] == ["idle", "idle"]


def test_the_crowd_section_lists_the_members_and_the_active_ones_settings(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert ("operator", "motion_planner.add_crowd") in draw_all(bpy)
    assert not any(label.endswith("characters") for label in labels)
    assert bpy.ops.motion_planner.add_crowd(count=5, spread=6.0) == {'FINISHED'}
    settings = bpy.context.scene.motion_planner
    members = sorted(o.name for o in settings.crowd.all_objects if o.type == 'ARMATURE')
    settings.active_crowd_index = list(settings.crowd.all_objects).index(bpy.data.objects[members[2]])
    record = draw_all(bpy)
    assert ("label", "5 characters") in record and ("label", members[2]) in record
    for prop in ("goal", "start_delay", "speed_scale", "radius"):
        assert ("prop", "MotionPlannerObjectSettings", prop) in record
    for operator in ("plan_crowd", "bake_crowd", "export", "export_problem"):
        assert ("operator", f"motion_planner.{operator}") in record
    uilist = bpy.types.MOTION_PLANNER_UL_crowd
    shown_flag = 1 << 30  # UIList.bitflag_filter_item, which an instance has
    flags, order = uilist.filter_items(
        types.SimpleNamespace(bitflag_filter_item=shown_flag), bpy.context, settings.crowd, "all_objects"
    )
    shown = [o.name for o, flag in zip(settings.crowd.all_objects, flags) if flag]
    assert sorted(shown) == members  # the bodies and goals are left out of the list
    assert sorted(order) == list(range(len(settings.crowd.all_objects)))


def test_the_crowd_section_shows_the_last_plan_and_bake(blender):
    bpy = blender
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    assert bpy.ops.motion_planner.add_crowd(count=3, spread=8.0, seed=2) == {'FINISHED'}
    assert bpy.ops.motion_planner.plan_crowd() == {'FINISHED'}
    assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
    report = json.loads(bpy.context.scene.motion_planner.last_crowd_report)
    labels = [r[1] for r in draw_all(bpy) if r[0] == "label"]
    assert any(label.startswith("Found: 3 of 3 found in") for label in labels)
    assert "Baked 3 characters" in labels
    assert f"Closest two: {report['min_separation_m']:.3f} m apart" in labels


def test_the_settings_say_when_blend_frames_are_too_short_for_the_frame_rate(blender):
    """Blend Frames counts frames: the default 6 is 0.25 s at 24 fps but 0.1 s at 60, where blends pop."""
    bpy = blender
    settings, render = bpy.context.scene.motion_planner, bpy.context.scene.render
    render.fps, render.fps_base, settings.crossfade_frames = 24, 1.0, 6
    assert not any(r[1].startswith("Blend Frames") for r in draw_all(bpy) if r[0] == "label")
    render.fps = 60
    hints = [r[1] for r in draw_all(bpy) if r[0] == "label" and r[1].startswith("Blend Frames")]
    assert hints == ["Blend Frames 6 is 0.10 s at 60 fps; transitions blend better over 15"]
    settings.crossfade_frames = 15
    assert not any(r[1].startswith("Blend Frames") for r in draw_all(bpy) if r[0] == "label")
