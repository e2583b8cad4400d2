# SPDX-License-Identifier: GPL-3.0-or-later
"""The plan previews drawn in the viewport: the character's planned root path coloured by motion with a
mark at every state (and the route's corridor), and one curve per crowd member in its own colour."""

import colorsys

import bpy
import numpy as np

from ..motion_planner import crowd as core_crowd
from ..motion_planner import trajectory
from .owned import (
    CROWD_PREVIEW_COLLECTION,
    CROWD_PREVIEW_PREFIX,
    PREVIEW_COLLECTION,
    PREVIEW_PREFIX,
    colour_material,
    remove_crowd_preview,
    remove_preview,
)
from .routes import draw_corridor
from .units import unit_scale

PALETTE = [
    (0.12, 0.47, 0.71, 1),
    (0.84, 0.15, 0.16, 1),
    (0.17, 0.63, 0.17, 1),
    (0.58, 0.4, 0.74, 1),
    (1.0, 0.5, 0.05, 1),
    (0.09, 0.75, 0.81, 1),
    (0.55, 0.34, 0.29, 1),
    (0.89, 0.47, 0.76, 1),
]


def _preview_materials(motions):
    return [
        colour_material(f"{PREVIEW_PREFIX} {motion.name}", PALETTE[i % len(PALETTE)])
        for i, motion in enumerate(motions)
    ]


def draw_preview(scene, problem, plan):
    """The planned root path, one curve per segment coloured by motion, and a mark at every state."""
    remove_preview(scene)
    if not plan.get("segments"):
        return None
    collection = _preview_collection(scene)
    scale = unit_scale(scene)
    motions = {m.name: (i, m) for i, m in enumerate(problem.motions)}
    materials = _preview_materials(problem.motions)

    curve = bpy.data.curves.new(f"{PREVIEW_PREFIX} Path", 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = 0.04 / scale
    for material in materials:
        curve.materials.append(material)
    marks, mark_materials = [], []
    for segment in plan["segments"]:
        index, motion = motions[segment["motion"]]
        tau = np.linspace(0.0, motion.duration, max(2, int(motion.duration * 20) + 1))
        x, y, _ = trajectory.world_path(motion, segment["turn"], segment["position"], segment["heading"], tau)
        spline = curve.splines.new('POLY')
        spline.points.add(len(tau) - 1)
        co = np.c_[x / scale, y / scale, np.full(len(tau), 0.03 / scale), np.ones(len(tau))]
        spline.points.foreach_set("co", co.ravel())
        spline.material_index = index
        marks.append((segment["position"][0] / scale, segment["position"][1] / scale))
        mark_materials.append(index)
    end = plan["end"]["position"]
    marks.append((end[0] / scale, end[1] / scale))
    mark_materials.append(mark_materials[-1])
    path = bpy.data.objects.new(f"{PREVIEW_PREFIX} Path", curve)
    collection.objects.link(path)

    half = 0.08 / scale
    verts, faces = [], []
    for x, y in marks:
        base = len(verts)
        verts += [
            (x + dx, y + dy, z)
            for z in (0.0, 2 * half)
            for dx, dy in ((-half, -half), (half, -half), (half, half), (-half, half))
        ]
        faces += [
            (base + a, base + b, base + c, base + d)
            for a, b, c, d in ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))
        ]
    mesh = bpy.data.meshes.new(f"{PREVIEW_PREFIX} States")
    mesh.from_pydata(verts, [], faces)
    for material in materials:
        mesh.materials.append(material)
    mesh.polygons.foreach_set("material_index", np.repeat(mark_materials, 6))
    mesh.update()
    states = bpy.data.objects.new(f"{PREVIEW_PREFIX} States", mesh)
    collection.objects.link(states)
    draw_corridor(collection, problem, scale, _corridor_material())
    return collection


def draw_corridor_preview(scene, problem):
    """The corridor alone (for a plan that failed: it is often what explains why); replaces the preview."""
    remove_preview(scene)
    if problem.corridor is None:
        return None
    collection = _preview_collection(scene)
    draw_corridor(collection, problem, unit_scale(scene), _corridor_material())
    return collection


def _preview_collection(scene):
    collection = bpy.data.collections.new(PREVIEW_COLLECTION)
    scene.collection.children.link(collection)
    return collection


def _corridor_material():
    return colour_material(f"{PREVIEW_PREFIX} Corridor", (0.95, 0.77, 0.06, 1))


def member_colour(index):
    """A colour per member: hues spread by the golden ratio, so neighbours in the list differ."""
    r, g, b = colorsys.hsv_to_rgb((0.61803398875 * index) % 1.0, 0.75, 0.9)
    return (r, g, b, 1.0)


def draw_crowd_preview(scene, crowd_data, plan):
    """One curve per member with segments (its planned root path), in the member's colour; replaces the
    previous crowd preview."""
    remove_crowd_preview()
    entries = [e for e in plan.get("characters", []) if e.get("segments")]
    if not entries:
        return None
    collection = bpy.data.collections.new(CROWD_PREVIEW_COLLECTION)
    scene.collection.children.link(collection)
    scale = unit_scale(scene)
    crowd = core_crowd.parse_crowd(crowd_data)
    order = [c.name for c in crowd.characters]
    for entry in entries:
        index = order.index(entry["name"])
        motions = {m.name: m for m in crowd.characters[index].problem.motions}
        curve = bpy.data.curves.new(f"{CROWD_PREVIEW_PREFIX} {entry['name']}", 'CURVE')
        curve.dimensions = '3D'
        curve.bevel_depth = 0.03 / scale
        curve.materials.append(colour_material(f"{CROWD_PREVIEW_PREFIX} {entry['name']}", member_colour(index)))
        points = []
        for segment in entry["segments"]:
            motion = motions[segment["motion"]]
            tau = np.linspace(0.0, motion.duration, max(2, int(motion.duration * 20) + 1))
            x, y, _ = trajectory.world_path(motion, segment["turn"], segment["position"], segment["heading"], tau)
            points.append(np.c_[x, y])
        xy = np.concatenate(points) / scale
        spline = curve.splines.new('POLY')
        spline.points.add(len(xy) - 1)
        co = np.c_[xy, np.full(len(xy), 0.03 / scale), np.ones(len(xy))]
        spline.points.foreach_set("co", co.ravel())
        obj = bpy.data.objects.new(f"{CROWD_PREVIEW_PREFIX} {entry['name']}", curve)
        obj.hide_select = True
        collection.objects.link(obj)
    return collection
