# SPDX-License-Identifier: GPL-3.0-or-later
"""Settings saved with the .blend: the scene's planning setup and per-object obstacle data.

The names are the scripting contract of ``shared/spec/blender-api.md``.
"""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import summaries

FORWARD_AXES = (
    ('-Y', "-Y", "The character faces its local -Y axis (Blender's usual front view)"),
    ('Y', "Y", "The character faces its local +Y axis"),
    ('X', "X", "The character faces its local +X axis"),
    ('-X', "-X", "The character faces its local -X axis"),
)

MOTION_KINDS = (
    ('IDLE', "Idle", "Standing; also the way to wait"),
    ('WALK', "Walk", "Walking locomotion"),
    ('JOG', "Jog", "Jogging locomotion"),
    ('RUN', "Run", "Running locomotion"),
    ('JUMP', "Jump", "A jump that can clear low obstacles"),
    ('TURN', "Turn", "Turning on the spot or while walking"),
    ('OTHER', "Other", "Any other motion"),
)

TURN_MODES = (
    ('START', "Start", "Apply the extra turn at once at the start of the clip"),
    ('SPREAD', "Spread", "Spread the extra turn over the clip, walking an arc"),
)


EXPORT_TARGETS = (
    ('GENERIC', "Generic", "glTF binary by default (FBX on request); the root motion on the armature node"),
    (
        'UNREAL',
        "Unreal Engine",
        "FBX; the root motion on a root bone, which Unreal takes it from (bone 0), under "
        "an armature node named \"Armature\", which Unreal leaves out",
    ),
    ('UNITY', "Unity", "FBX by default (or glTF); the root motion on the top node, for Apply Root Motion"),
    ('GODOT', "Godot", "glTF binary; the root motion on a root bone, as Godot's root_motion_track needs a bone"),
    ('THREEJS', "three.js", "glTF binary; the root motion on the top node, which GLTFLoader's clip moves"),
)


def _is_armature(_self, obj):
    return obj.type == 'ARMATURE'


def _is_empty(_self, obj):
    return obj.type == 'EMPTY'


def _is_curve(_self, obj):
    return obj.type == 'CURVE'


class MotionPlannerMotion(bpy.types.PropertyGroup):
    """One entry of the motion library."""

    action: PointerProperty(
        name="Action", type=bpy.types.Action, description="The user's action this motion was made from"
    )
    inplace_action: PointerProperty(
        name="In-place Action", type=bpy.types.Action, description="Prepared copy with the root motion removed"
    )
    kind: EnumProperty(name="Kind", items=MOTION_KINDS, default='WALK')
    cost: FloatProperty(name="Cost", default=1.0, min=0.0, description="Cost of one use of the motion")
    speeds: StringProperty(
        name="Speeds", default="1", description="Playback-rate variants, separated by spaces (e.g. \"0.5 1 1.5\")"
    )
    turn_min: FloatProperty(
        name="Turn Min", default=0.0, min=-360.0, max=360.0, description="Smallest extra heading change in degrees"
    )
    turn_max: FloatProperty(
        name="Turn Max", default=0.0, min=-360.0, max=360.0, description="Largest extra heading change in degrees"
    )
    turn_step: FloatProperty(
        name="Turn Step",
        default=0.0,
        min=0.0,
        max=360.0,
        description="Step between tried turns in degrees (0: only Turn Min)",
    )
    turn_mode: EnumProperty(name="Turn Mode", items=TURN_MODES, default='START')
    airborne_start: FloatProperty(
        name="Airborne Start",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Clip time (s) when both feet leave the ground",
    )
    airborne_end: FloatProperty(
        name="Airborne End",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Clip time (s) when the first foot lands (equal to start: never airborne)",
    )
    clearance: FloatProperty(
        name="Clearance", default=0.0, min=0.0, unit='LENGTH', description="Height both feet stay above while airborne"
    )

    # What clip preparation found (read-only in the UI; saved with the .blend).
    frame_start: FloatProperty(name="Start Frame", default=0.0, description="First frame of the motion in the action")
    frame_end: FloatProperty(name="End Frame", default=0.0, description="Last frame of the motion in the action")
    source_fps: FloatProperty(name="Source FPS", default=0.0, min=0.0, description="Frame rate of the action's keys")
    root_bone: StringProperty(name="Root Bone", default="", description="The bone whose motion is the root motion")
    duration: FloatProperty(
        name="Duration",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Length of the motion at playback rate 1",
    )
    height_slope: FloatProperty(
        name="Height Drift",
        default=0.0,
        unit='VELOCITY',
        description="Root height drift per second removed from the in-place copy",
    )
    flight_start: FloatProperty(
        name="Lift-off",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Clip time (s) when the second foot leaves the ground",
    )
    flight_end: FloatProperty(
        name="Touch-down",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Clip time (s) when the first foot lands again",
    )
    body_radius: FloatProperty(
        name="Body Radius",
        default=0.0,
        min=0.0,
        description="90th percentile of the joints' horizontal distance from the root over "
        "the motion (m): what the automatic collision radius is made of",
    )
    root_json: StringProperty(
        name="Root Samples", default="", description="The root trajectory (times, forward, left, turn) as JSON"
    )
    contacts_json: StringProperty(
        name="Foot Contacts", default="", description="Planted intervals per foot bone as JSON (action frames)"
    )


class MotionPlannerTransition(bpy.types.PropertyGroup):
    """An edge of the behaviour graph: ``target`` may follow ``source``."""

    source: StringProperty(name="From", description="Name of the motion that plays first")
    target: StringProperty(name="To", description="Name of the motion that may follow it")
    cost: FloatProperty(name="Cost", default=0.0, min=0.0, description="Extra cost of taking this transition")


class MotionPlannerPlanSummary(bpy.types.PropertyGroup):
    """What ``last_plan`` says, filled when it is set (summaries.fill_plan)."""

    status: StringProperty(name="Status")
    message: StringProperty(name="Message")
    cost: FloatProperty(name="Cost")
    duration: FloatProperty(name="Duration", unit='TIME_ABSOLUTE')
    expansions: IntProperty(name="Expansions")
    seconds: FloatProperty(name="Planning Seconds")
    bound: FloatProperty(name="Cost Bound", description="Proven ratio to the cheapest plan (0: none)")
    waypoints_passed: IntProperty(name="Waypoints Passed")


class MotionPlannerReportSummary(bpy.types.PropertyGroup):
    """What ``last_report`` says, filled when it is set (summaries.fill_report)."""

    valid: BoolProperty(name="Valid")
    strips: IntProperty(name="Strips")
    frames: IntProperty(name="Frames")
    deviation_m: FloatProperty(name="Plan Deviation")
    has_clearance: BoolProperty(name="Has Clearance")
    clearance_m: FloatProperty(name="Clearance")
    foot_skate: FloatProperty(name="Foot Skate")
    clip_skate: FloatProperty(name="Clip Skate")
    worst: StringProperty(name="Transition Figures", description="One line per figure, with its worst strip")


def _summarise_plan(settings, _context):
    summaries.fill_plan(settings.plan_summary, settings.last_plan)
    settings.last_plan_problem = ""  # Plan Path sets it after the plan; a plan set by a script is of no known problem


def _summarise_report(settings, _context):
    summaries.fill_report(settings.report_summary, settings.last_report)


def _summarise_crowd_plan(settings, _context):
    summaries.fill_crowd_plan(settings.crowd_status, settings.last_crowd_plan)


def _summarise_crowd_report(settings, _context):
    summaries.fill_crowd_report(settings.crowd_status, settings.last_crowd_report)


class MotionPlannerCrowdStatus(bpy.types.PropertyGroup):
    """What the panel shows of the last crowd plan and bake (kept apart so that drawing reads no JSON)."""

    plan_status: StringProperty(name="Plan Status", default="")
    plan_message: StringProperty(name="Plan Message", default="")
    characters: IntProperty(name="Characters", default=0)
    found: IntProperty(name="Found", default=0)
    plan_seconds: FloatProperty(name="Planning Time", default=0.0)
    baked: IntProperty(name="Baked", default=0)
    min_separation: FloatProperty(name="Min Separation", default=0.0, description="min_separation_m of the bake (m)")
    worst_deviation: FloatProperty(
        name="Worst Deviation", default=0.0, description="The largest plan_deviation_max_m of a member (m)"
    )
    failed: StringProperty(name="Not Baked", default="", description="Characters the bake left out, with why")
    check: StringProperty(
        name="Checker",
        default="",
        description="What the crowd checker finds wrong with the last crowd plan (empty: nothing)",
    )


class MotionPlannerSceneSettings(bpy.types.PropertyGroup):
    character: PointerProperty(
        name="Character",
        type=bpy.types.Object,
        poll=_is_armature,
        description="The armature to plan for; its pose at the start frame is the start",
    )
    forward_axis: EnumProperty(
        name="Forward Axis",
        items=FORWARD_AXES,
        default='-Y',
        description="Local axis of the character object that faces forward",
    )
    character_radius: FloatProperty(
        name="Radius",
        default=0.0,
        min=0.0,
        unit='LENGTH',
        description="Collision disk radius (0: from the motions' posed bodies)",
    )
    start_motion: StringProperty(
        name="Start Motion", default="", description="Motion the character is in at the start (empty: any)"
    )

    goal: PointerProperty(
        name="Goal", type=bpy.types.Object, poll=_is_empty, description="Empty marking where the character should go"
    )
    goal_radius: FloatProperty(
        name="Goal Radius", default=0.5, min=0.01, unit='LENGTH', description="How close the root must end to the goal"
    )
    goal_use_heading: BoolProperty(
        name="Arrive Facing Goal", default=False, description="Arrive facing the way the goal empty faces"
    )
    goal_heading_tolerance: FloatProperty(
        name="Heading Tolerance",
        default=30.0,
        min=0.0,
        max=180.0,
        description="Allowed difference to the goal heading in degrees",
    )
    goal_end_at_rest: BoolProperty(
        name="End at Rest", default=False, description="The last motion must be an idle motion"
    )

    obstacles: PointerProperty(
        name="Obstacles", type=bpy.types.Collection, description="Every mesh object in this collection is an obstacle"
    )
    bounds: PointerProperty(
        name="Bounds",
        type=bpy.types.Object,
        description="Optional object whose footprint the character must stay inside",
    )

    waypoints: PointerProperty(
        name="Waypoints",
        type=bpy.types.Collection,
        description="Optional: the empties in this collection, in name order, are passed "
        "in turn before the goal (each at the end of a motion)",
    )
    route_curve: PointerProperty(
        name="Route",
        type=bpy.types.Object,
        poll=_is_curve,
        description="Optional: a curve the character's root follows, never farther from it "
        "than the half width (without a goal, its end is the goal)",
    )
    route_half_width: FloatProperty(
        name="Half Width",
        default=1.0,
        soft_min=0.0,
        unit='LENGTH',
        description="How far the root may stray from the route curve on either side",
    )

    motions: CollectionProperty(name="Motions", type=MotionPlannerMotion)
    active_motion_index: IntProperty(name="Active Motion", default=0)
    transitions: CollectionProperty(name="Transitions", type=MotionPlannerTransition)
    active_transition_index: IntProperty(name="Active Transition", default=0)

    weight: FloatProperty(
        name="Weight",
        default=1.0,
        min=1.0,
        max=10.0,
        description="Weighted A*: the plan costs at most this times the optimum, found faster",
    )
    time_limit: FloatProperty(
        name="Time Limit",
        default=10.0,
        min=0.1,
        unit='TIME_ABSOLUTE',
        description="Seconds of planning before giving up",
    )
    max_expansions: IntProperty(
        name="Max Expansions", default=1_000_000, min=1, description="Search states expanded before giving up"
    )
    time_weight: FloatProperty(
        name="Time Weight", default=0.0, min=0.0, description="Extra cost per second of planned motion"
    )
    horizon: FloatProperty(
        name="Horizon",
        default=120.0,
        min=1.0,
        unit='TIME_ABSOLUTE',
        description="Seconds of planned motion beyond which the search does not look",
    )
    lock_feet: BoolProperty(
        name="Lock Feet",
        default=True,
        description="Keep planted feet still in the bake (two-bone IK on the legs) where "
        "turns and transitions would make them slide",
    )
    crossfade_frames: IntProperty(
        name="Blend Frames",
        default=6,
        min=0,
        max=60,
        description="Frames over which the bake blends each transition between motions "
        "(inertialization: the previous pose and its motion ease into the next "
        "clip; 0: hard cuts)",
    )

    export_target: EnumProperty(
        name="Target",
        items=EXPORT_TARGETS,
        default='GENERIC',
        description="The engine the export is for: format, axes, scale and root motion",
    )
    export_animation_name: StringProperty(
        name="Animation Name", default="", description="The exported animation's name (empty: <character>_<scene>)"
    )

    new_motion_action: PointerProperty(
        name="Action",
        type=bpy.types.Action,
        description="The action Add Motion registers (empty: the character's active one)",
    )
    new_motion_kind: EnumProperty(
        name="Kind", items=MOTION_KINDS, default='WALK', description="What kind of motion Add Motion registers"
    )

    last_plan: StringProperty(name="Last Plan", default="", description="The last plan as JSON", update=_summarise_plan)
    last_plan_problem: StringProperty(
        name="Last Plan's Problem",
        default="",
        description="What the last plan was planned for (scene.plan_problem), so that Bake can tell what has "
        "changed since",
    )
    last_report: StringProperty(
        name="Last Report", default="", description="The last bake's quality report as JSON", update=_summarise_report
    )
    plan_summary: PointerProperty(type=MotionPlannerPlanSummary)
    report_summary: PointerProperty(type=MotionPlannerReportSummary)

    crowd: PointerProperty(
        name="Crowd",
        type=bpy.types.Collection,
        description="Every armature in this collection (child collections included) is a crowd "
        "member sharing the scene's motion library",
    )
    last_crowd_plan: StringProperty(
        name="Last Crowd Plan",
        default="",
        description="The last crowd plan as JSON (motion-planner-crowd-plan/1)",
        update=_summarise_crowd_plan,
    )
    last_crowd_report: StringProperty(
        name="Last Crowd Report",
        default="",
        description="The last crowd bake's reports as JSON",
        update=_summarise_crowd_report,
    )
    crowd_status: PointerProperty(type=MotionPlannerCrowdStatus)
    active_crowd_index: IntProperty(name="Active Crowd Member", default=0)


class MotionPlannerObjectSettings(bpy.types.PropertyGroup):
    height_override: FloatProperty(
        name="Height Override",
        default=0.0,
        min=0.0,
        unit='LENGTH',
        description="Obstacle height a jump must clear (0: the object's top)",
    )
    waypoint_radius: FloatProperty(
        name="Waypoint Radius",
        default=0.0,
        min=0.0,
        unit='LENGTH',
        description="How close a motion must end to this waypoint (0: the goal radius)",
    )

    # as a crowd member (scene.motion_planner.crowd)
    goal: PointerProperty(
        name="Goal", type=bpy.types.Object, poll=_is_empty, description="The empty this crowd member should go to"
    )
    start_delay: FloatProperty(
        name="Start Delay",
        default=0.0,
        min=0.0,
        unit='TIME_ABSOLUTE',
        description="Seconds it stands at its start before its first motion",
    )
    speed_scale: FloatProperty(
        name="Speed Scale",
        default=1.0,
        min=0.1,
        max=5.0,
        description="Every playback rate of its motions is multiplied by this (variety)",
    )
    radius: FloatProperty(
        name="Radius",
        default=0.0,
        min=0.0,
        unit='LENGTH',
        description="Its collision disk (0: the scene's Radius rule)",
    )


_classes = (
    MotionPlannerMotion,
    MotionPlannerTransition,
    MotionPlannerPlanSummary,
    MotionPlannerReportSummary,
    MotionPlannerCrowdStatus,
    MotionPlannerSceneSettings,
    MotionPlannerObjectSettings,
)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(_classes)


def register():
    _register_classes()
    bpy.types.Scene.motion_planner = PointerProperty(type=MotionPlannerSceneSettings)
    bpy.types.Object.motion_planner = PointerProperty(type=MotionPlannerObjectSettings)


def unregister():
    del bpy.types.Object.motion_planner
    del bpy.types.Scene.motion_planner
    _unregister_classes()
