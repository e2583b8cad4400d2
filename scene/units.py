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
