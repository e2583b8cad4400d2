# SPDX-License-Identifier: GPL-3.0-or-later
"""Character Motion Planner: goal-driven behaviour planning for mocap characters.

Only registration lives here. The planning core is ``motion_planner`` (no bpy); the Blender side is
``animation`` and ``scene`` (libraries), ``operators`` (the operators only) and the UI is ``panels``.
"""

if "bpy" in locals():
    # Reload Scripts re-runs this file only. Forget every submodule (the core's too), so that the
    # imports below run the edited files afresh and in their own dependency order; a module-by-module
    # importlib.reload would leave names bound by ``from .x import y`` pointing at the old code.
    import sys

    for _name in [name for name in sys.modules if name.startswith(__name__ + ".")]:
        del sys.modules[_name]
    del properties, operators, panels  # noqa: F821 (bound below, on the first load)

import bpy  # noqa: E402,F401  (its presence in locals() marks a reload)

from . import operators, panels, properties  # noqa: E402

_modules = (properties, operators, panels)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
