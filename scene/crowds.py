# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's crowd: adding one (copies of the character with goals of their own), reading it into a
``motion-planner-crowd/1`` dict (shared/spec/formats.md), its members and the removal of their bakes.

Every member shares the scene's motion library, obstacles, bounds and settings; each has its own
start (its world transform at the start frame, as the single character's), goal empty, start delay,
speed scale and radius (``object.motion_planner``). Everything wrong is a :class:`SceneError` that
names the member and says what to change.
"""

import json
import math
import random

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..motion_planner.geometry import rect_distance
from .owned import PRE_BAKE_KEY, ROOT_TRACK, clear_bake, pre_bake_basis, remove_crowd_preview
from .reading import (
    SceneError,
    bones_text,
    bounds_entry,
    character_radius,
    character_start,
    goal_entry,
    library_bones,
    missing_bones,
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


def check_skeletons(members, settings):
    """Refuse a member whose rig lacks bones the library's clips animate (it could not play them)."""
    needed = library_bones(settings)
    for armature in members:
        missing = missing_bones(armature, needed)
        if missing:
            raise SceneError(
                f"crowd member \"{armature.name}\" does not have the motion library's skeleton: it "
                f"lacks the bones {bones_text(missing)}; use a copy of the rig the motions were made on"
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


CROWD_COLLECTION = "Crowd"


def _scatter(rng, count, centre, half, spacing, clear, tries=4000):
    """``count`` points in the square of half-size ``half`` round ``centre``, each ``spacing`` from the
    others and ``clear(p)`` (rejection sampling), or None where they do not fit."""
    points = []
    for _ in range(tries):
        if len(points) == count:
            break
        p = (centre[0] + rng.uniform(-half, half), centre[1] + rng.uniform(-half, half))
        if all(math.dist(p, q) >= spacing for q in points) and clear(p):
            points.append(p)
    return points if len(points) == count else None


def duplicate_character(source, collection, name):
    """A copy of the character object sharing its armature data and clips (linked), with copies of its
    meshes bound to it; without the source's bake (tracks, actions, pre-bake transform)."""
    copy = source.copy()
    copy.name = name
    copy.animation_data_clear()
    if PRE_BAKE_KEY in copy:
        copy.matrix_basis = pre_bake_basis(source)
        del copy[PRE_BAKE_KEY]
    collection.objects.link(copy)
    for child in source.children:
        if child.type != 'MESH':
            continue
        mesh = child.copy()  # linked mesh data
        mesh.name = f"{name} {child.name.removeprefix(source.name).strip() or 'Body'}"
        mesh.animation_data_clear()
        mesh.parent = copy
        mesh.matrix_parent_inverse = child.matrix_parent_inverse.copy()
        for modifier in mesh.modifiers:
            if modifier.type == 'ARMATURE' and modifier.object == source:
                modifier.object = copy
        collection.objects.link(mesh)
    return copy


def add_goal_empty(collection, name, x, y):
    goal = bpy.data.objects.new(name, None)
    goal.empty_display_type = 'SINGLE_ARROW'
    goal.empty_display_size = 0.4
    goal.location = (x, y, 0.0)
    collection.objects.link(goal)
    return goal


def add_crowd(context, count, spread, seed):
    """A new crowd collection of ``count`` copies of the character scattered round the 3D cursor, each with
    a goal of its own in the same area; returns the collection. Raises SceneError."""
    scene = context.scene
    settings = scene.motion_planner
    source = settings.character
    scale = unit_scale(scene)
    radius = character_radius(settings, scale)  # scene units
    spacing = 2.0 * radius + 0.2 / scale
    centre = tuple(scene.cursor.location)[:2]
    rng = random.Random(seed)
    boxes = read_obstacles(context, settings, 0.0, scale)  # metres; a moving one where it starts
    centres = np.array([b["center"] for b in boxes]).reshape(-1, 2)
    halves = np.array([b["size"] for b in boxes]).reshape(-1, 2) / 2.0
    angles = np.array([b["angle"] for b in boxes])

    def clear(p):  # a member's disk (and a goal's) keeps 20 cm from every obstacle
        gaps = rect_distance(
            p[0] * scale, p[1] * scale, centres[:, 0], centres[:, 1], angles, halves[:, 0], halves[:, 1]
        )
        return bool(np.all(gaps >= radius * scale + 0.2))

    starts = _scatter(rng, count, centre, spread / 2.0, spacing, clear)
    goals = _scatter(rng, count, centre, spread / 2.0, spacing, clear)
    if starts is None or goals is None:
        raise SceneError(
            f"{count} characters of radius {radius * scale:.2f} m do not fit in {spread:g} x {spread:g} "
            "clear of each other and of the obstacles: make the spread larger or the count smaller"
        )
    collection = bpy.data.collections.new(CROWD_COLLECTION)
    scene.collection.children.link(collection)
    goal_collection = bpy.data.collections.new(f"{collection.name} Goals")
    collection.children.link(goal_collection)
    basis = pre_bake_basis(source)  # where the character stood before a bake of its own
    basis = source.matrix_basis.copy() if basis is None else basis
    for i, ((x, y), (gx, gy)) in enumerate(zip(starts, goals)):
        member = duplicate_character(source, collection, f"{source.name} {i + 1:02d}")
        yaw = Matrix.Rotation(rng.uniform(-math.pi, math.pi), 4, 'Z')
        member.matrix_basis = (
            Matrix.Translation(Vector((x, y, basis.translation.z)))
            @ yaw
            @ Matrix.LocRotScale(None, basis.to_quaternion(), basis.to_scale())
        )
        member.motion_planner.goal = add_goal_empty(goal_collection, f"{member.name} Goal", gx, gy)
    settings.crowd = collection
    return collection
