# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender side: operators that read the scene, run the planner and write results back."""

from . import bake, crowd, demo_character, export, library, motions, planning, scene_edit

_modules = (scene_edit, motions, library, demo_character, planning, bake, export, crowd)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
