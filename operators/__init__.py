# SPDX-License-Identifier: GPL-3.0-or-later
"""The operators and nothing else: each reads the scene, runs the planner or writes results back through
the libraries in ``scene`` and ``animation``. Nothing imports these modules but this registration."""

from . import bake, crowd, demo_character, export, library, motions, planning, scene_edit

_modules = (scene_edit, motions, library, demo_character, planning, bake, export, crowd)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
