# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's units and axes: metres per Blender unit, frames per second, the forward axes a character
may face. Everything the add-on hands the core is in metres and seconds; these convert."""

import math

FORWARD_VECTORS = {'-Y': (0.0, -1.0, 0.0), 'Y': (0.0, 1.0, 0.0), 'X': (1.0, 0.0, 0.0), '-X': (-1.0, 0.0, 0.0)}


def forward_yaw(axis):
    x, y, _ = FORWARD_VECTORS[axis]
    return math.degrees(math.atan2(y, x))


def scene_fps(scene):
    return scene.render.fps / scene.render.fps_base


def unit_scale(scene):
    """Metres per Blender unit in this scene."""
    return scene.unit_settings.scale_length if scene.unit_settings.system != 'NONE' else 1.0


# Length settings whose defaults are meant in metres: (property, label, metres).
METRE_DEFAULTS = (("goal_radius", "Goal Radius", 0.5), ("route_half_width", "Half Width", 1.0))


def lengths_at_unit_default(settings, scale):
    """The METRE_DEFAULTS still at their default in scene units where a unit is not a metre (a 0.5 m
    goal radius reads 0.5 cm at a unit scale of 0.01): (property, label, metres)."""
    if abs(scale - 1.0) < 1e-9:
        return []
    properties = settings.bl_rna.properties
    return [
        (name, label, metres)
        for name, label, metres in METRE_DEFAULTS
        if abs(getattr(settings, name) - properties[name].default) < 1e-9
    ]


def apply_metre_defaults(settings, scale):
    """Set the lengths still at their scene-unit default to their metre default; returns their labels."""
    changed = lengths_at_unit_default(settings, scale)
    for name, _, metres in changed:
        setattr(settings, name, metres / scale)
    return [label for _, label, _ in changed]
