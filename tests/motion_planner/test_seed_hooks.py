"""Seed mode uses only the planner's hooks, so the planner's internals can change freely."""

import ast
import inspect

from motion_planner import planner, seed


def _self_attributes(module):
    """Attribute names read or written on ``self`` or ``super()`` anywhere in the module."""
    names = set()
    for node in ast.walk(ast.parse(inspect.getsource(module))):
        if isinstance(node, ast.Attribute):
            base = node.value
            if (isinstance(base, ast.Name) and base.id == "self") or (
                isinstance(base, ast.Call) and isinstance(base.func, ast.Name) and base.func.id == "super"
            ):
                names.add(node.attr)
    return names


def test_seed_mode_touches_no_private_name_of_the_planner():
    own = {name for name in vars(seed.SeedPlanner) if name.startswith("_")}
    private = {name for name in _self_attributes(seed) if name.startswith("_") and not name.startswith("__")}
    assert private <= own, f"seed mode reaches into the planner's internals: {sorted(private - own)}"
    assert not own & {name for name in vars(planner.Planner) if name.startswith("_") and not name.startswith("__")}


def test_the_hooks_seed_mode_overrides_are_the_planners():
    hooks = {"estimate_start", "claim", "holders", "expand"}
    overridden = {name for name in vars(seed.SeedPlanner) if callable(getattr(seed.SeedPlanner, name))}
    assert hooks <= overridden
    assert all(callable(getattr(planner.Planner, name)) for name in hooks | {"add_child"})
