# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading the scene into a ``motion-planner-problem/1`` dict (shared/spec/formats.md).

Time 0 is the scene's start frame; positions are in metres whatever the scene's unit scale.
Everything that is wrong is a :class:`SceneError` that says what to change.
"""

import json
import math

import numpy as np
from mathutils import Vector

from ..animation import clip_data, pose_bake
from ..motion_planner.problem import PROBLEM_FORMAT, ProblemError, parse_problem
from ..motion_planner.route import check_route
from .owned import pre_bake_basis
from .routes import RouteError, has_route, name_objects, read_route, waypoint_objects
from .units import FORWARD_VECTORS, scene_fps, unit_scale


class SceneError(ValueError):
    """The scene cannot be planned as it is; the message says what to change."""


def heading_of(matrix, axis):
    """World yaw in degrees of an object's forward axis."""
    direction = matrix.to_3x3() @ Vector(FORWARD_VECTORS[axis])
    if math.hypot(direction.x, direction.y) < 1e-6:
        return None
    return math.degrees(math.atan2(direction.y, direction.x))


def character_radius(settings, unit=1.0, armature=None):
    """The collision disk in scene units: the setting, or the widest of the motions' posed bodies (their
    ``body_radius``, metres; ``unit``: metres per scene unit), or the armature's reach at rest without them
    (``armature``: a crowd member; default the character)."""
    if settings.character_radius > 0:
        return settings.character_radius
    posed = [m.body_radius for m in settings.motions if m.body_radius > 0]
    if posed:
        return max(0.1, max(posed)) / unit
    armature = armature or settings.character
    scale = max(abs(v) for v in armature.matrix_world.to_scale()[:2])
    reach = max(math.hypot(p.x, p.y) for b in armature.data.bones for p in (b.head_local, b.tail_local))
    return max(0.1, reach * scale)


def parse_speeds(text, name):
    try:
        speeds = [float(part) for part in text.replace(",", " ").split()]
    except ValueError:
        raise SceneError(f"motion \"{name}\": speeds must be numbers separated by spaces (got \"{text}\")") from None
    if not speeds or any(not math.isfinite(s) or s <= 0 for s in speeds):
        raise SceneError(f"motion \"{name}\": speeds must be positive numbers (got \"{text}\")")
    return speeds


def motion_entry(item, scale):
    if item.action is None:
        raise SceneError(
            f"motion \"{item.name}\" has no action (it was deleted, or unset): set its action again, or "
            "import the take and register it with Add Motion, or remove the motion"
        )
    if item.inplace_action is None or not item.root_json:
        raise SceneError(f"motion \"{item.name}\" was not prepared: register it again with Add Motion")
    root = json.loads(item.root_json)
    if item.turn_step == 0 and item.turn_min != item.turn_max:
        raise SceneError(f"motion \"{item.name}\": a turn step of 0 needs Turn Min equal to Turn Max")
    if item.turn_max < item.turn_min:
        raise SceneError(f"motion \"{item.name}\": Turn Max is below Turn Min")
    # the duration is the last root time (a FloatProperty is single precision)
    # prepared in metres at the unit scale of the day; the clip's length in scene units is what it is
    factor = scale / root.get("unit_scale", 1.0)
    entry = {
        "name": item.name,
        "duration": root["times"][-1],
        "cost": item.cost,
        "root": {
            "times": root["times"],
            "forward": [v * factor for v in root["forward"]],
            "left": [v * factor for v in root["left"]],
            "turn": root["turn"],
        },
        "speeds": parse_speeds(item.speeds, item.name),
        "turns": [item.turn_min, item.turn_max, item.turn_step],
        "turn_mode": item.turn_mode.lower(),
    }
    if item.airborne_end > item.airborne_start:
        entry["airborne"] = [item.airborne_start, item.airborne_end]
        entry["clearance"] = item.clearance * scale  # scene units, as typed
    return entry


def motion_bones(item):
    """The bones a motion needs on a rig: every bone its clips key, its root bone and its feet."""
    bones = set()
    for action in (item.action, item.inplace_action):
        if action is not None:
            bones.update(clip_data.bone_curves(action))
    if item.root_bone:
        bones.add(item.root_bone)
    bones.update(pose_bake.contacts_of(item))
    return bones


def library_bones(settings):
    """The bones the motion library needs on a rig (every motion's :func:`motion_bones`)."""
    return set().union(*(motion_bones(item) for item in settings.motions))


def missing_bones(armature, needed):
    return sorted(needed - {b.name for b in armature.data.bones})


def bones_text(names):
    return ", ".join(names[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")


def check_character_bones(settings):
    """Refuse a character that lacks bones its motions animate (a bone renamed or removed since Add
    Motion): it could not play them, and that part of it would stand in its rest pose."""
    armature = settings.character
    lacking = {item.name: missing_bones(armature, motion_bones(item)) for item in settings.motions}
    lacking = {name: bones for name, bones in lacking.items() if bones}
    if lacking:
        motions = ", ".join(f"\"{name}\"" for name in lacking)
        missing = sorted(set().union(*lacking.values()))
        raise SceneError(
            f"the character \"{armature.name}\" does not have the skeleton of motion{'s' * (len(lacking) > 1)} "
            f"{motions}: it lacks the bones {bones_text(missing)}; rename them back on the rig, or register "
            "motions whose clips animate the rig's bones as they are now"
        )


def _matrix_tilted(matrix):
    z = matrix.to_3x3().normalized() @ Vector((0.0, 0.0, 1.0))
    return abs(z.z) < 1.0 - 1e-4


def _footprint(obj, matrix, scale):
    """Centre, size, angle and top of an object's bounding box standing on the ground."""
    corners = [Vector(c) for c in obj.bound_box]
    lo = Vector((min(c.x for c in corners), min(c.y for c in corners), min(c.z for c in corners)))
    hi = Vector((max(c.x for c in corners), max(c.y for c in corners), max(c.z for c in corners)))
    # the axes' lengths: to_scale() negates all three for a mirroring matrix
    sx, sy = ((matrix.to_3x3() @ Vector(axis)).length for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)))
    centre = matrix @ ((lo + hi) / 2.0)
    axis_x = matrix.to_3x3() @ Vector((1.0, 0.0, 0.0))
    top = max((matrix @ c).z for c in corners)
    return (
        [centre.x * scale, centre.y * scale],
        [abs(hi.x - lo.x) * sx * scale, abs(hi.y - lo.y) * sy * scale],
        math.degrees(math.atan2(axis_x.y, axis_x.x)),
        top * scale,
    )


BOX_FILL_SAMPLES = 24  # per side of the top view of an obstacle's bounding box
BOX_FILL_MAX_TRIANGLES = 50_000  # larger meshes are not looked at (a few hundred ms at this size)


def bounding_box_fill(obj, depsgraph):
    """The share of an obstacle's bounding box, seen from above, that its evaluated mesh covers: obstacles
    are planned as their boxes, which a cylinder fills to 79% and an L-shaped wall to about half."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        if not len(mesh.loop_triangles) or not len(mesh.vertices) or len(mesh.loop_triangles) > BOX_FILL_MAX_TRIANGLES:
            return 1.0  # nothing to see, or a scan too big to look at on every Plan Path
        co = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", co)
        xy = co.reshape(-1, 3)[:, :2]
        tris = np.empty(len(mesh.loop_triangles) * 3, np.int64)
        mesh.loop_triangles.foreach_get("vertices", tris)
        a, b, c = (xy[tris.reshape(-1, 3)[:, k]] for k in range(3))
    finally:
        evaluated.to_mesh_clear()
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(area) > 1e-12  # a triangle seen edge-on covers nothing (and would pass every sign test)
    a, b, c = a[keep], b[keep], c[keep]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    if np.any(hi - lo <= 1e-9):
        return 1.0
    u = (np.arange(BOX_FILL_SAMPLES) + 0.5) / BOX_FILL_SAMPLES
    px, py = (g.ravel() for g in np.meshgrid(lo[0] + u * (hi[0] - lo[0]), lo[1] + u * (hi[1] - lo[1])))

    def side(p, q):  # which side of edge p -> q each sample lies on, for every triangle
        return (q[:, 0, None] - p[:, 0, None]) * (py[None] - p[:, 1, None]) - (q[:, 1, None] - p[:, 1, None]) * (
            px[None] - p[:, 0, None]
        )

    covered = np.zeros(len(px), bool)
    for start in range(0, len(a), 2048):
        part = slice(start, start + 2048)
        s1, s2, s3 = side(a[part], b[part]), side(b[part], c[part]), side(c[part], a[part])
        inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
        covered |= inside.any(axis=0)
        if covered.all():
            break
    return float(covered.mean())


def _is_animated(obj):
    while obj is not None:
        animation = obj.animation_data
        if animation is not None and (
            animation.action is not None
            or len(animation.drivers)
            or any(not track.mute and len(track.strips) for track in animation.nla_tracks)
        ):
            return True
        if len(obj.constraints):
            return True
        obj = obj.parent
    return False


def _cycle_period(obj):
    """Frames in one period when every transform F-curve of the object cycles, else None."""
    animation = obj.animation_data
    if (
        obj.parent is not None
        or len(obj.constraints)
        or animation is None
        or animation.action is None
        or len(animation.drivers)
    ):
        return None
    bag = clip_data.channelbag(animation.action, getattr(animation, "action_slot", None))
    if bag is None:
        return None
    curves = [
        fc
        for fc in bag.fcurves
        if fc.data_path
        in ("location", "rotation_euler", "rotation_quaternion", "scale", "delta_location", "delta_rotation_euler")
    ]
    if not curves or not all(any(m.type == 'CYCLES' for m in fc.modifiers) for fc in curves):
        return None
    ranges = {tuple(round(v, 6) for v in fc.range()) for fc in curves if len(fc.keyframe_points) > 1}
    if len(ranges) != 1:
        return None
    start, end = next(iter(ranges))
    return (start, end) if end > start else None


def _last_key(obj):
    animation = obj.animation_data
    if obj.parent is not None or len(obj.constraints) or animation is None or len(animation.drivers):
        return None
    if animation.action is None or any(len(t.strips) for t in animation.nla_tracks):
        return None
    keys = clip_data.key_range(animation.action)
    return keys[1] if keys else None


def read_obstacles(context, settings, horizon, scale):
    """Obstacle entries; moving ones get a track sampled at the scene's frame rate."""
    scene = context.scene
    if settings.obstacles is None:
        return []
    fps = scene_fps(scene)
    start = scene.frame_start
    meshes = sorted((o for o in settings.obstacles.all_objects if o.type == 'MESH'), key=lambda o: o.name)
    static, moving = [], []
    for obj in meshes:
        (moving if _is_animated(obj) else static).append(obj)
    entries = {}
    depsgraph = context.evaluated_depsgraph_get()
    for obj in static:
        evaluated = obj.evaluated_get(depsgraph)
        if _matrix_tilted(evaluated.matrix_world):
            raise SceneError(f"obstacle \"{obj.name}\" is tilted: obstacles may only be rotated about Z")
        centre, size, angle, top = _footprint(evaluated, evaluated.matrix_world, scale)
        entries[obj.name] = (obj, centre, size, angle, top, None)

    if moving:
        plans = {}
        for obj in moving:
            period = _cycle_period(obj)
            if period is not None:
                first, last = period  # keys may sit between frames: the track spans exactly one period
                inner = np.arange(math.floor(first) + 1, math.ceil(last), dtype=float)
                plans[obj.name] = (np.unique(np.concatenate([[first], inner, [last]])), True)
            else:
                last_key = _last_key(obj)
                end = start + horizon * fps
                if last_key is not None:
                    end = min(end, max(start, last_key))
                plans[obj.name] = (np.arange(start, math.ceil(end) + 1, dtype=float), False)
        wanted = sorted({f for frames, _ in plans.values() for f in frames})
        poses = {obj.name: {} for obj in moving}
        current = scene.frame_current, scene.frame_subframe
        try:
            for frame in wanted:
                whole = math.floor(frame)
                scene.frame_set(whole, subframe=frame - whole)
                for obj in moving:
                    if frame in plans[obj.name][0]:
                        poses[obj.name][frame] = obj.matrix_world.copy()
        finally:
            scene.frame_set(current[0], subframe=current[1])
        for obj in moving:
            frames, cyclic = plans[obj.name]
            matrices = [poses[obj.name][f] for f in frames]
            scales = np.array([tuple(m.to_scale()) for m in matrices])
            if np.ptp(scales, axis=0).max() > 1e-4:
                raise SceneError(
                    f"obstacle \"{obj.name}\" changes its scale over time: only moving and turning "
                    "obstacles are supported"
                )
            if any(_matrix_tilted(m) for m in matrices):
                raise SceneError(f"obstacle \"{obj.name}\" tilts while it moves: obstacles may only turn about Z")
            prints = [_footprint(obj, m, scale) for m in matrices]
            centre, size, angle, top = prints[0]
            angles = np.degrees(np.unwrap(np.radians([p[2] for p in prints])))
            # times count from the scene's start frame, also for a cycle keyed elsewhere (that is its phase)
            track = {
                "times": ((frames - start) / fps).tolist(),
                "centers": [p[0] for p in prints],
                "angles": angles.tolist(),
                "cycle": bool(cyclic),
            }
            entries[obj.name] = (obj, centre, size, float(angles[0]), max(p[3] for p in prints), track)

    obstacles = []
    for name in sorted(entries):
        obj, centre, size, angle, top, track = entries[name]
        height = obj.motion_planner.height_override * scale if obj.motion_planner.height_override > 0 else top
        if height <= 0:
            raise SceneError(
                f"obstacle \"{obj.name}\" does not rise above the ground (its top is at "
                f"{top:.2f} m): move it up or set its height override"
            )
        if min(size) <= 0:
            raise SceneError(f"obstacle \"{obj.name}\" has no footprint: it is flat in X or Y")
        entry = {"name": obj.name, "center": centre, "size": size, "angle": angle, "height": height}
        if track is not None:
            entry["track"] = track
        obstacles.append(entry)
    return obstacles


def character_start(context, settings, armature=None):
    """Root position (m) and heading (degrees) of the character (or of ``armature``, a crowd member) at the
    scene's start frame: where it stood before a bake, if there is one (the bake's first frame has the
    plan's first turn in it already)."""
    scene = context.scene
    armature = armature or settings.character
    basis = pre_bake_basis(armature)
    if basis is not None:
        parent = armature.parent
        matrix = parent.matrix_world @ armature.matrix_parent_inverse @ basis if parent is not None else basis
    else:
        current = scene.frame_current, scene.frame_subframe
        try:
            scene.frame_set(scene.frame_start)
            matrix = armature.matrix_world.copy()
        finally:
            scene.frame_set(current[0], subframe=current[1])
    heading = heading_of(matrix, settings.forward_axis)
    if heading is None:
        raise SceneError(
            f"the character's forward axis ({settings.forward_axis}) points straight up or down; "
            "set Forward Axis to the axis the character faces"
        )
    return matrix, heading


def build_problem(context):
    """The scene's planning problem as a dict; raises SceneError."""
    scene = context.scene
    settings = scene.motion_planner
    scale = unit_scale(scene)
    if settings.character is None or settings.character.type != 'ARMATURE':
        raise SceneError("set the character (an armature) in the Motion Planner panel")
    if settings.goal is None and not has_route(settings):
        raise SceneError("set the goal (an empty), or a route, in the Motion Planner panel")
    if not len(settings.motions):
        raise SceneError("the motion library is empty: add motions (or the demo character) first")
    check_character_bones(settings)
    matrix, heading = character_start(context, settings)
    motions, transitions = motion_library(settings, scale)
    try:
        route, route_end = read_route(context, settings, scale)
    except RouteError as error:
        raise SceneError(str(error)) from None
    if settings.goal is None and settings.goal_use_heading:
        raise SceneError("Arrive Facing Goal needs a goal empty to face like; set the goal or turn it off")
    start = matrix.translation * scale
    if (
        settings.goal is None
        and math.hypot(route_end[0] - start.x, route_end[1] - start.y) <= settings.goal_radius * scale
    ):
        route = (
            f"route curve \"{settings.route_curve.name}\" ends"
            if settings.route_curve is not None
            else f"the last waypoint, \"{waypoint_objects(settings)[-1].name}\", is"
        )
        raise SceneError(
            f"{route} where the character stands, and without a goal empty the route's end is the "
            "goal: draw the route away from the character (for a curve: Curve > Switch Direction), or "
            "set a goal empty (for a loop)"
        )
    goal = goal_entry(settings, settings.goal, scale, route_end)
    problem = {
        "format": PROBLEM_FORMAT,
        "character": {
            "position": [matrix.translation.x * scale, matrix.translation.y * scale],
            "heading": heading,
            "radius": character_radius(settings, scale) * scale,
            "motion": settings.start_motion or None,
        },
        "goal": goal,
        "motions": motions,
        "transitions": transitions,
        "obstacles": read_obstacles(context, settings, settings.horizon, scale),
        "settings": planner_settings(settings),
        **route,
    }
    if settings.bounds is not None:
        problem["bounds"] = bounds_entry(settings, scale)
    return problem


def goal_entry(settings, empty, scale, route_end=None, member=""):
    """The problem's goal block, the same for the character and every crowd member: at the goal empty
    (None: at ``route_end``, a route's end), with the scene's radius, heading and End at Rest rules;
    ``member`` names a crowd member in the messages. Raises SceneError."""
    entry = {
        "position": route_end
        if empty is None
        else [empty.matrix_world.translation.x * scale, empty.matrix_world.translation.y * scale],
        "radius": settings.goal_radius * scale,
        "heading": None,
        "heading_tolerance": settings.goal_heading_tolerance,
        "motions": None,
    }
    if settings.goal_use_heading:
        entry["heading"] = heading_of(empty.matrix_world, settings.forward_axis)
        if entry["heading"] is None:
            raise SceneError(
                f"the goal \"{empty.name}\" of \"{member}\" points its forward axis straight up or down; "
                "rotate it about Z only"
                if member
                else "the goal's forward axis points straight up or down; rotate the goal about Z only"
            )
    if settings.goal_end_at_rest:
        idle = [item.name for item in settings.motions if item.kind == 'IDLE']
        if not idle:
            raise SceneError("End at Rest needs an idle motion in the library")
        entry["motions"] = idle
    return entry


def motion_library(settings, scale):
    """(motions, transitions) of the scene's library and behaviour graph as problem entries, shared by
    the character and every crowd member; raises SceneError."""
    motions = [motion_entry(item, scale) for item in settings.motions]
    names = {m["name"] for m in motions}
    transitions = []
    for edge in settings.transitions:
        for label, name in (("from", edge.source), ("to", edge.target)):
            if name not in names:
                raise SceneError(
                    f"a transition {edge.source or '?'} -> {edge.target or '?'} names no motion "
                    f"\"{name}\" ({label}); fix or remove it in the behaviour graph"
                )
        transitions.append({"from": edge.source, "to": edge.target, "cost": edge.cost})
    if settings.start_motion and settings.start_motion not in names:
        raise SceneError(f"the start motion \"{settings.start_motion}\" is not in the motion library")
    graph = graph_problem(settings)
    if graph:
        raise SceneError(graph)
    return motions, transitions


def planner_settings(settings):
    return {
        "time_limit": settings.time_limit,
        "max_expansions": settings.max_expansions,
        "weight": settings.weight,
        "time_weight": settings.time_weight,
        "horizon": settings.horizon,
    }


def bounds_entry(settings, scale):
    """[xmin, ymin, xmax, ymax] (m) of the bounds object's footprint."""
    corners = [settings.bounds.matrix_world @ Vector(c) for c in settings.bounds.bound_box]
    return [
        min(c.x for c in corners) * scale,
        min(c.y for c in corners) * scale,
        max(c.x for c in corners) * scale,
        max(c.y for c in corners) * scale,
    ]


def reachable_motions(settings):
    """Motions the behaviour graph reaches from the start motion (from every motion when it is "any")."""
    edges = {}
    for edge in settings.transitions:
        edges.setdefault(edge.source, set()).add(edge.target)
    seen = {settings.start_motion} if settings.start_motion else {m.name for m in settings.motions}
    todo = list(seen)
    while todo:
        for target in edges.get(todo.pop(), ()):
            if target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def graph_problem(settings):
    """Why the behaviour graph cannot take the character anywhere, or "" when it can."""
    if not len(settings.transitions):
        return "the behaviour graph is empty: no motion may follow another; press Default Graph or add transitions"
    start = settings.start_motion
    if start and not any(edge.source == start for edge in settings.transitions):
        return (
            f"the behaviour graph is disconnected: no transition leads out of the start motion \"{start}\"; "
            "add one or change the start motion"
        )
    kinds = {m.name: m.kind for m in settings.motions}
    if start and all(kinds.get(name) in ('IDLE', 'TURN') for name in reachable_motions(settings)):
        return (
            f"the behaviour graph is disconnected: from the start motion \"{start}\" it reaches only "
            f"{', '.join(sorted(reachable_motions(settings)))}, none of which travels; add transitions to "
            "a walk or run"
        )
    return ""


def prepare(context):
    """(problem dict, parsed problem) for the scene; raises SceneError / ProblemError."""
    data = build_problem(context)
    try:
        problem = parse_problem(data)
        check_route(problem)
    except ProblemError as error:
        where = name_objects(context.scene.motion_planner, error.path)
        if where and where in error.detail:
            raise SceneError(error.detail) from None
        if where:
            raise SceneError(f"{where}: {error.detail}") from None
        if error.path.startswith("goal") and context.scene.motion_planner.goal is not None:
            raise SceneError(f"goal \"{context.scene.motion_planner.goal.name}\": {error.detail}") from None
        raise SceneError(f"the scene gives an invalid problem at {error.path}: {error.detail}") from None
    return data, problem
