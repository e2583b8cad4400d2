"""The extension registers, unregisters and installs the way Blender handles extensions."""

import subprocess
import sys

import pytest
from paths import EXTENSION_ID, REPO_ROOT

pytestmark = pytest.mark.blender

OPERATORS = ("add_goal", "add_obstacle")
PANELS = (
    "MOTION_PLANNER_PT_main",
    "MOTION_PLANNER_PT_character",
    "MOTION_PLANNER_PT_goal",
    "MOTION_PLANNER_PT_obstacles",
    "MOTION_PLANNER_PT_settings",
)


def _registered(bpy):
    """What the extension adds to Blender, as a comparable snapshot."""
    return {
        "scene_prop": hasattr(bpy.types.Scene, "motion_planner"),
        "object_prop": hasattr(bpy.types.Object, "motion_planner"),
        "operators": tuple(hasattr(bpy.types, f"MOTION_PLANNER_OT_{name}") for name in OPERATORS),
        "panels": tuple(hasattr(bpy.types, name) for name in PANELS),
        "handlers": {
            name: len(getattr(bpy.app.handlers, name))
            for name in dir(bpy.app.handlers)
            if not name.startswith("_") and isinstance(getattr(bpy.app.handlers, name), list)
        },
    }


def test_enabled_extension_provides_operators_panels_and_settings(blender):
    bpy = blender
    for name in OPERATORS:
        assert hasattr(bpy.ops.motion_planner, name)
    for name in PANELS:
        assert getattr(bpy.types, name).bl_category == "Motion Planner"
    settings = bpy.context.scene.motion_planner
    assert settings.forward_axis == '-Y'
    assert settings.goal_radius == pytest.approx(0.5)
    assert settings.crossfade_frames == 6
    assert settings.last_plan == ""


def test_register_unregister_register_leaves_nothing_behind(blender):
    import addon_utils
    import blender_env

    bpy = blender
    module = blender_env.module_name()
    enabled = _registered(bpy)
    assert enabled["scene_prop"] and all(enabled["operators"]) and all(enabled["panels"])

    addon_utils.disable(module, default_set=True)
    disabled = _registered(bpy)
    assert not disabled["scene_prop"] and not disabled["object_prop"]
    assert not any(disabled["operators"]) and not any(disabled["panels"])

    addon_utils.enable(module, default_set=True)
    assert _registered(bpy) == enabled
    classes = _extension_classes(bpy, module)
    assert len(classes) > 20 and all(cls.is_registered for cls in classes)
    addon_utils.disable(module, default_set=True)
    assert _registered(bpy) == disabled
    assert [cls.__name__ for cls in classes if cls.is_registered] == []
    addon_utils.enable(module, default_set=True)


def _extension_classes(bpy, module):
    """Every Blender type (operator, panel, property group, ...) that a module of the extension defines."""
    classes = set()
    for name, loaded in list(sys.modules.items()):
        if name == module or name.startswith(module + "."):
            for value in vars(loaded).values():
                if isinstance(value, type) and issubclass(value, bpy.types.bpy_struct) and value.__module__ == name:
                    classes.add(value)
    return sorted(classes, key=lambda cls: cls.__name__)


def test_add_goal_and_obstacle_from_the_3d_cursor(blender):
    bpy = blender
    scene = bpy.context.scene
    scene.cursor.location = (3.0, -2.0, 1.0)
    assert bpy.ops.motion_planner.add_goal() == {'FINISHED'}
    goal = scene.motion_planner.goal
    assert goal is not None and goal.type == 'EMPTY'
    assert tuple(goal.location) == pytest.approx((3.0, -2.0, 0.0))

    assert bpy.ops.motion_planner.add_obstacle(size_x=2.0, size_y=0.5, height=1.5) == {'FINISHED'}
    collection = scene.motion_planner.obstacles
    assert collection is not None and collection.name in scene.collection.children
    (obstacle,) = collection.objects
    xs, ys, zs = zip(*(v.co for v in obstacle.data.vertices))
    assert (max(xs) - min(xs), max(ys) - min(ys), min(zs), max(zs)) == pytest.approx((2.0, 0.5, 0.0, 1.5))

    # A second obstacle goes into the same collection.
    assert bpy.ops.motion_planner.add_obstacle() == {'FINISHED'}
    assert len(collection.objects) == 2


def test_built_zip_installs_with_blenders_operator(bpy_factory, tmp_path):
    """Build and validate the zip, then install it into a fresh user repository as a user would."""
    bpy = bpy_factory
    build = subprocess.run(
        [sys.executable, str(REPO_ROOT / "tools" / "build_extension.py"), "--output-dir", str(tmp_path / "dist")],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    zip_path = build.stdout.strip().splitlines()[-1]
    _check_zip_contents(zip_path, tmp_path / "unpacked")

    repo_dir = tmp_path / "user_repo"
    repo_dir.mkdir()
    bpy.context.preferences.extensions.repos.new(
        name="Installed", module="installed_repo", custom_directory=str(repo_dir), source='USER'
    )
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="installed_repo", enable_on_install=True)
    assert result == {'FINISHED'}
    assert (repo_dir / EXTENSION_ID / "blender_manifest.toml").is_file()
    assert not (repo_dir / EXTENSION_ID / "tests").exists()
    module = f"bl_ext.installed_repo.{EXTENSION_ID}"
    assert module in bpy.context.preferences.addons
    assert hasattr(bpy.ops.motion_planner, "add_goal")
    assert hasattr(bpy.types, "MOTION_PLANNER_PT_main")
    assert bpy.ops.preferences.addon_disable(module=module) == {'FINISHED'}
    assert not hasattr(bpy.types.Scene, "motion_planner")


def test_reload_scripts_runs_every_edited_submodule(bpy_factory, tmp_path):
    """F3 > Reload Scripts picks up edits anywhere in the package, the core and helper modules included."""
    import shutil

    bpy = bpy_factory
    package = tmp_path / "reload_repo" / EXTENSION_ID
    shutil.copytree(
        REPO_ROOT,
        package,
        ignore=shutil.ignore_patterns(
            ".git", ".venv*", "tests", "dist", "demo_output", "sample_blends", "docs", "__pycache__"
        ),
    )
    bpy.context.preferences.extensions.repos.new(
        name="Reload", module="reload_repo", custom_directory=str(package.parent), source='USER'
    )
    module = f"bl_ext.reload_repo.{EXTENSION_ID}"
    assert bpy.ops.preferences.addon_enable(module=module) == {'FINISHED'}
    edited = ("motion_planner/geometry.py", "scene/reading.py", "panels/__init__.py")
    for relative in edited:
        with open(package / relative, "a", encoding="utf-8") as handle:
            handle.write("\nRELOAD_MARKER = 'edited'\n")
    planning_before = sys.modules[f"{module}.operators.planning"]
    try:
        bpy.utils.load_scripts(reload_scripts=True)
        for relative in edited:
            name = f"{module}." + relative.removesuffix(".py").removesuffix("/__init__").replace("/", ".")
            assert getattr(sys.modules[name], "RELOAD_MARKER", None) == "edited", name
        # a module that imports from an edited one runs again too, so it binds the new code
        assert sys.modules[f"{module}.operators.planning"] is not planning_before
        assert hasattr(bpy.ops.motion_planner, "plan_path") and hasattr(bpy.types, "MOTION_PLANNER_PT_main")
    finally:
        bpy.ops.preferences.addon_disable(module=module)


DEVELOPER_MODULES = ("bench", "crowd_bench", "crowd_scenes", "examples", "families", "fuzz", "seed")


def _check_zip_contents(zip_path, unpack_dir):
    """The zip holds the extension's code and manifest only, and its core runs without the developer tools."""
    import zipfile

    with zipfile.ZipFile(zip_path) as archive:
        names = archive.namelist()
        archive.extractall(unpack_dir)
    assert "blender_manifest.toml" in names and "motion_planner/planner.py" in names
    assert [n for n in names if not (n.endswith(".py") or n == "blender_manifest.toml")] == []
    packages = ("motion_planner", "animation", "scene", "operators", "panels")
    assert [n for n in names if n.split("/")[0] not in packages and "/" in n] == []
    assert {n.split("/")[0] for n in names if "/" in n} == set(packages)
    assert [n for n in names if n.removeprefix("motion_planner/").removesuffix(".py") in DEVELOPER_MODULES] == []
    script = (
        "import importlib, pkgutil, motion_planner\n"
        "for m in pkgutil.walk_packages(motion_planner.__path__, 'motion_planner.'):\n"
        "    m.name.endswith('__main__') or importlib.import_module(m.name)\n"
    )
    result = subprocess.run([sys.executable, "-c", script], cwd=unpack_dir, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
