# SPDX-License-Identifier: GPL-3.0-or-later
"""Character Motion Planner: goal-driven behaviour planning for mocap characters.

Only registration lives here. The planning core is ``motion_planner`` (no bpy),
the Blender side is ``operators`` and the UI is ``panels``.
"""

if "bpy" in locals():
    # Script reload (F3 > Reload Scripts): pick up edited submodules.
    import importlib

    importlib.reload(properties)
    importlib.reload(operators)
    importlib.reload(panels)
else:
    from . import properties, operators, panels

import bpy  # noqa: F401  (kept so the reload test above works)

_modules = (properties, operators, panels)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
