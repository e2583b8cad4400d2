# SPDX-License-Identifier: GPL-3.0-or-later
"""Routes in the scene (shared/spec/blender-api.md, "Routes"): the waypoint empties and the route curve
read into the problem's ``waypoints`` and ``corridor``, and the corridor drawn in the plan preview.

The curve is read from its evaluated geometry (Bezier, NURBS and poly splines, modifiers and all), in
world space and metres, with at most MAX_CHORD_ERROR between the curve and its polyline.
"""

import re

import bpy
import numpy as np

from ..motion_planner.route import polyline_distance
from .owned import CORRIDOR_PREVIEW

MAX_CHORD_ERROR = 0.1  # m, the contract's
MAX_RESOLUTION = 1024


class RouteError(ValueError):
    """The route in the scene cannot be read; the message names the object and what to change."""


def natural_key(name):
    """Name order as the outliner shows it: "WP 2" before "WP 10"."""
    return [
        (0, int(part), "") if part.isdigit() else (1, 0, part.casefold()) for part in re.split(r"(\d+)", name) if part
    ]


def waypoint_objects(settings):
    """The waypoint empties, in name order (numbers in names counted as numbers, as the outliner does)."""
    if settings.waypoints is None:
        return []
    return sorted((o for o in settings.waypoints.all_objects if o.type == 'EMPTY'), key=lambda o: natural_key(o.name))


def has_route(settings):
    return settings.route_curve is not None or bool(waypoint_objects(settings))


def _chain(vertices, edges, name):
    """The vertex order along the curve's one piece of edges (closed pieces start at their first vertex)."""
    count = len(vertices)
    if count < 2 or not len(edges):
        raise RouteError(
            f"route curve \"{name}\" has only {count} point{'s' if count != 1 else ''}: a route "
            "needs a curve of at least two points"
        )
    neighbours = [[] for _ in range(count)]
    for a, b in edges:
        neighbours[a].append(b)
        neighbours[b].append(a)
    used = [i for i in range(count) if neighbours[i]]
    ends = [i for i in used if len(neighbours[i]) == 1]
    if any(len(neighbours[i]) > 2 for i in used):
        raise RouteError(f"route curve \"{name}\" branches: use a curve of one spline")
    first = ends[0] if ends else used[0]
    order, previous, current = [first], -1, first
    while True:
        step = [n for n in neighbours[current] if n != previous]
        if not step or (step[0] == first):
            if step:
                order.append(first)  # a closed curve ends where it starts
            break
        previous, current = current, step[0]
        order.append(current)
    if len(set(order)) != len(used):
        raise RouteError(
            f"route curve \"{name}\" has {2 if len(ends) > 2 else 'several'} separate pieces: join its "
            "splines into one (or use one spline)"
        )
    return order


def _evaluated_points(context, obj, name):
    """World-space points of the evaluated curve, in scene units, in spline order (``name``: the user's
    curve, for messages)."""
    depsgraph = context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    if mesh is None:  # a curve with no splines left
        raise RouteError(f"route curve \"{name}\" has no points: draw the route in it, or pick another curve")
    try:
        vertices = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", vertices)
        vertices = vertices.reshape(-1, 3)
        edges = np.empty(len(mesh.edges) * 2, np.int64)
        mesh.edges.foreach_get("vertices", edges)
        edges = edges.reshape(-1, 2)
        matrix = np.array(evaluated.matrix_world)
    finally:
        evaluated.to_mesh_clear()
    order = _chain(vertices, edges.tolist(), name)
    world = vertices[order] @ matrix[:3, :3].T + matrix[:3, 3]
    return world[:, :2]


def _chord_error(coarse, fine):
    """How far the finer polyline strays from the coarser one (an estimate of the coarser one's error)."""
    return float(polyline_distance(coarse, fine[:, 0], fine[:, 1]).max())


def curve_points(context, obj, scale):
    """The route curve as an (n, 2) polyline in metres, with at most MAX_CHORD_ERROR of chord error: the
    curve's resolution is raised for the read until doubling it moves the polyline by less than half that
    (the chord error of a smooth curve quarters when its resolution doubles). A bevel or extrusion is left
    out for the read: the route is the curve's centre line. The read is of a temporary copy, so the user's
    curve (also one linked from a library, which cannot be written) is never touched."""
    if obj.type != 'CURVE':
        raise RouteError(
            f"route curve \"{obj.name}\" is a {obj.type.lower()}, not a curve: pick a curve object "
            "(Bezier, NURBS or poly)"
        )
    curve = obj.data.copy()
    copy = obj.copy()
    copy.data = curve
    context.scene.collection.objects.link(copy)
    try:
        curve.bevel_depth, curve.extrude, curve.bevel_object, curve.taper_object = 0.0, 0.0, None, None
        if curve.bevel_mode == 'OBJECT':
            curve.bevel_mode = 'ROUND'
        resolution = max(1, curve.resolution_u)
        points = _evaluated_points(context, copy, obj.name) * scale
        straight = all(s.type == 'POLY' for s in curve.splines)
        while not straight and resolution < MAX_RESOLUTION:
            resolution *= 2
            curve.resolution_u = resolution
            finer = _evaluated_points(context, copy, obj.name) * scale
            error = _chord_error(points, finer)
            points = finer
            if error < MAX_CHORD_ERROR / 2:
                break
    finally:
        bpy.data.objects.remove(copy)
        bpy.data.curves.remove(curve)
    keep = np.concatenate(([True], np.hypot(*np.diff(points, axis=0).T) > 1e-6))
    points = points[keep]
    if len(points) < 2:
        raise RouteError(f"route curve \"{obj.name}\" has no length: a route needs a curve of at least two points")
    return points


def read_route(context, settings, scale):
    """The problem's route fields (``waypoints``, ``corridor``) from the scene, and where the route ends (for a
    scene without a goal empty), in metres; raises RouteError."""
    fields, end = {}, None
    waypoints = []
    for obj in waypoint_objects(settings):
        own = obj.motion_planner.waypoint_radius
        at = obj.matrix_world.translation
        waypoints.append(
            {
                "position": [at.x * scale, at.y * scale],
                "radius": (own if own > 0 else settings.goal_radius) * scale,
                "name": obj.name,
            }
        )
    if waypoints:
        fields["waypoints"] = waypoints
        end = waypoints[-1]["position"]
    if settings.route_curve is not None:
        curve = settings.route_curve
        if curve.name not in context.scene.objects:
            raise RouteError(
                f"route curve \"{curve.name}\" is not in this scene (deleted?): pick a curve of the "
                "scene as Route, or clear it"
            )
        if settings.route_half_width <= 0:
            raise RouteError(
                f"the route's half width is {settings.route_half_width:g} (route curve "
                f"\"{curve.name}\"): the root must have room to move; set Half Width above 0"
            )
        points = curve_points(context, settings.route_curve, scale)
        fields["corridor"] = {"points": points.tolist(), "half_width": settings.route_half_width * scale}
        end = points[-1].tolist()
    return fields, end


def name_objects(settings, path):
    """The scene object a problem path of the route stands for ("" where none)."""
    if path.startswith("corridor") and settings.route_curve is not None:
        return f"route curve \"{settings.route_curve.name}\""
    if path.startswith("waypoints["):
        index = int(path[len("waypoints[") : path.index("]")])
        objects = waypoint_objects(settings)
        if index < len(objects):
            return f"waypoint \"{objects[index].name}\""
    return ""


def draw_corridor(collection, problem, scale, material):
    """The corridor as a flat ribbon (its half width either side of the route) on the ground, in the preview."""
    corridor = problem.corridor
    if corridor is None or corridor.half_width <= 0:
        return None
    points = corridor.points
    tangent = np.gradient(points, axis=0)
    tangent /= np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]), 1e-12)[:, None]
    normal = np.c_[-tangent[:, 1], tangent[:, 0]] * corridor.half_width
    left, right = (points + normal) / scale, (points - normal) / scale
    z = 0.01 / scale
    verts = [(x, y, z) for x, y in left] + [(x, y, z) for x, y in right]
    n = len(points)
    faces = [(i, i + 1, n + i + 1, n + i) for i in range(n - 1)]
    mesh = bpy.data.meshes.new(CORRIDOR_PREVIEW)
    mesh.from_pydata(verts, [], faces)
    mesh.materials.append(material)
    mesh.update()
    obj = bpy.data.objects.new(CORRIDOR_PREVIEW, mesh)
    obj.display_type = 'SOLID'
    obj.hide_select = True
    collection.objects.link(obj)
    return obj


def route_figures(problem, plan, planned, frame_start, fps):
    """What the bake report says of a route: the farthest the baked root strays from the route curve
    (m) and the frame at which each waypoint is passed (the end of the motion that reaches it)."""
    figures = {}
    _, px, py, _ = planned
    if problem.corridor is not None:
        figures["route_offset_max_m"] = float(np.max(polyline_distance(problem.corridor.points, px, py)))
    passed = plan.get("waypoints_passed")
    if problem.waypoints and passed:
        segments = plan["segments"]
        ends = [s["start_time"] for s in segments[1:]] + [plan["duration"]]
        figures["waypoint_frames"] = [round(frame_start + ends[i] * fps, 2) for i in passed]
    return figures
