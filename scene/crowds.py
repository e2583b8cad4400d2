# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading the scene's crowd into a ``motion-planner-crowd/1`` dict (shared/spec/formats.md).

Every member shares the scene's motion library, obstacles, bounds and settings; each has its own
start (its world transform at the start frame, as the single character's), goal empty, start delay,
speed scale and radius (``object.motion_planner``). Everything wrong is a :class:`SceneError` that
names the member and says what to change.
"""

import json
import math

import bpy

from ..animation import clip_data, pose_bake
from .owned import ROOT_TRACK, clear_bake, remove_crowd_preview
from .reading import (
    SceneError,
    bounds_entry,
    character_radius,
    character_start,
    goal_entry,
    motion_library,
    planner_settings,
    read_obstacles,
)
from .units import unit_scale

CROWD_FORMAT = "motion-planner-crowd/1"


def crowd_members(settings):
    """The crowd's armatures (child collections included), in name order."""
    if settings.crowd is None:
        return []
    return sorted((o for o in settings.crowd.all_objects if o.type == 'ARMATURE'), key=lambda o: o.name)


def library_bones(settings):
    """The bones the motion library needs on a rig: every bone its clips key, the root bones and the feet."""
    bones = set()
    for item in settings.motions:
        for action in (item.action, item.inplace_action):
            if action is not None:
                bones.update(clip_data.bone_curves(action))
        if item.root_bone:
            bones.add(item.root_bone)
        bones.update(pose_bake.contacts_of(item))
    return bones


def missing_bones(armature, needed):
    return sorted(needed - {b.name for b in armature.data.bones})


def check_skeletons(members, settings):
    """Refuse a member whose rig lacks bones the library's clips animate (it could not play them)."""
    needed = library_bones(settings)
    for armature in members:
        missing = missing_bones(armature, needed)
        if missing:
            shown = ", ".join(missing[:8]) + (f" and {len(missing) - 8} more" if len(missing) > 8 else "")
            raise SceneError(
                f"crowd member \"{armature.name}\" does not have the motion library's skeleton: it "
                f"lacks the bones {shown}; use a copy of the rig the motions were made on"
            )


def check_members(settings):
    """The crowd's members after the checks that need no planning; raises SceneError."""
    if settings.crowd is None:
        raise SceneError("set the crowd (a collection of armatures) in the Crowd panel, or press Add Crowd")
    members = crowd_members(settings)
    if not members:
        raise SceneError(
            f"the crowd collection \"{settings.crowd.name}\" holds no armatures: add characters "
            "to it, or press Add Crowd"
        )
    if not len(settings.motions):
        raise SceneError("the motion library is empty: add motions (or the demo character) first")
    for armature in members:
        if armature.motion_planner.goal is None:
            raise SceneError(
                f"crowd member \"{armature.name}\" has no goal: set its goal (an empty) in the Crowd panel"
            )
    check_skeletons(members, settings)
    return members


def member_radius(settings, armature, scale):
    """A member's disk in metres: its own radius, or the scene's Radius rule on its own rig."""
    own = armature.motion_planner.radius
    return (own if own > 0 else character_radius(settings, scale, armature)) * scale


def check_starts(characters):
    """Starts that touch cannot be planned: name both members and how far apart they stand."""
    for i, a in enumerate(characters):
        for b in characters[i + 1 :]:
            gap = math.dist(a["position"], b["position"]) - a["radius"] - b["radius"]
            if gap < 0:
                raise SceneError(
                    f"crowd members \"{a['name']}\" and \"{b['name']}\" start touching ({-gap:.2f} m "
                    "too close for their radii): move them apart or make their radii smaller"
                )


def build_crowd(context):
    """The scene's crowd problem as a dict; raises SceneError."""
    scene = context.scene
    settings = scene.motion_planner
    scale = unit_scale(scene)
    members = check_members(settings)
    motions, transitions = motion_library(settings, scale)
    characters = []
    for armature in members:
        matrix, heading = character_start(context, settings, armature)
        own = armature.motion_planner
        characters.append(
            {
                "name": armature.name,
                "position": [matrix.translation.x * scale, matrix.translation.y * scale],
                "heading": heading,
                "radius": member_radius(settings, armature, scale),
                "motion": settings.start_motion or None,
                "goal": goal_entry(settings, own.goal, scale, member=armature.name),
                "start_time": own.start_delay,
                "speed_scale": own.speed_scale,
            }
        )
    check_starts(characters)
    crowd = {
        "format": CROWD_FORMAT,
        "motions": motions,
        "transitions": transitions,
        "obstacles": read_obstacles(context, settings, settings.horizon, scale),
        "settings": planner_settings(settings),
        "characters": characters,
    }
    if settings.bounds is not None:
        crowd["bounds"] = bounds_entry(settings, scale)
    return crowd


def crowd_plan_names(settings):
    """The characters of the last crowd plan, by name ([] without one)."""
    if not settings.last_crowd_plan:
        return []
    return [entry.get("name", "") for entry in json.loads(settings.last_crowd_plan).get("characters", [])]


def clear_crowd(settings):
    """Remove the crowd's preview and every member's bake (each put back where it stood before it), and
    forget the crowd plan and report; nothing else."""
    remove_crowd_preview()
    names = {a.name for a in crowd_members(settings)} | set(crowd_plan_names(settings))
    for name in sorted(names):
        armature = bpy.data.objects.get(name)
        if armature is not None and armature.type == 'ARMATURE':
            clear_bake(armature)
    settings.last_crowd_plan = ""  # their updates empty the crowd status
    settings.last_crowd_report = ""


def baked_members(settings):
    """The crowd's members that carry a bake (its root-motion track)."""
    return [
        a
        for a in crowd_members(settings)
        if a.animation_data is not None and any(t.name == ROOT_TRACK for t in a.animation_data.nla_tracks)
    ]
