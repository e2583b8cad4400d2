"""Imports point one way (panels -> operators -> scene -> animation -> motion_planner) and never go round
in a circle; operator modules are imported by the operators package's registration only."""

import ast

from paths import REPO_ROOT

# a module may import from its own layer and below; "" is the extension's own __init__ (registration)
LAYERS = {
    "motion_planner": 0,
    "summaries": 1,
    "properties": 1,
    "animation": 2,
    "scene": 3,
    "modal": 4,
    "operators": 5,
    "panels": 6,
    "": 7,
}


def _modules():
    """Module name (dotted, relative to the extension) -> path, for every Python file that ships."""
    found = {}
    for path in REPO_ROOT.rglob("*.py"):
        parts = list(path.relative_to(REPO_ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if (parts[0] if parts else "") not in LAYERS or path.stem == "__main__":
            continue
        found[".".join(parts)] = path
    return found


def _imports(name, path, modules):
    """The extension's own modules that ``name`` imports, resolved from relative and absolute forms."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".") if package else []
                base = base[: len(base) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            submodules = [f"{stem}.{alias.name}".strip(".") for alias in node.names]
            # ``from package import name`` depends on the package only where a name is not a submodule
            candidates = submodules + ([stem] if any(s not in modules for s in submodules) else [])
        elif isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        else:
            continue
        for candidate in candidates:
            while candidate and candidate not in modules:
                candidate = candidate.rpartition(".")[0]
            if candidate and candidate != name:
                targets.add(candidate)
    return targets


def _graph():
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(name):
    return LAYERS.get(name.split(".")[0])  # "" is the extension's own __init__: registration, on top


def test_imports_point_down_the_layers():
    upward = [
        f"{name} imports {target}"
        for name, targets in _graph().items()
        for target in targets
        if _layer(target) > _layer(name)
    ]
    assert upward == []


def test_no_module_imports_an_operator_module():
    """operators/ holds operators: what others need lives in a library below it, so only the package's
    registration (and the extension's, which imports the package) reaches into it."""
    reaching = [
        f"{name} imports {target}"
        for name, targets in _graph().items()
        for target in targets
        if target.startswith("operators.") and name != "operators"
    ]
    assert reaching == []


def test_the_core_imports_nothing_of_blender_or_the_extension():
    core = {name: path for name, path in _modules().items() if name.split(".")[0] == "motion_planner"}
    for name, path in core.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [alias.name for alias in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                assert not any(n.split(".")[0] in ("bpy", "mathutils", "bmesh", "gpu") for n in names), name


def test_no_import_circles():
    graph = _graph()
    circles, state = [], {}

    def visit(name, trail):
        state[name] = "open"
        for target in sorted(graph.get(name, ())):
            if state.get(target) == "open":
                circles.append(" -> ".join(trail[trail.index(target) :] + [target]))
            elif target not in state:
                visit(target, trail + [target])
        state[name] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    assert circles == []


def test_the_checker_sees_imports_of_each_form():
    """The graph is only worth trusting if it finds the edges that are there."""
    graph = _graph()
    assert "scene.reading" in graph["operators.planning"] and "scene.owned" in graph["scene.reading"]
    assert "operators.planning" in graph["operators"] and "animation.clip_data" in graph["animation.pose_bake"]
    assert "motion_planner.planner" in graph["motion_planner.cli"]
    assert "operators" in graph[""] and "panels" in graph[""] and "summaries" in graph["properties"]
    assert any(target.startswith("motion_planner") for target in graph["scene.baking"])
