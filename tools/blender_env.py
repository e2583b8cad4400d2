"""Loading this working tree into Blender as an extension, the way Blender loads installed ones.

Used by the tests, the demo and the sample-scene builder (all run with ``bpy`` from PyPI or a real
Blender). The tree is linked into a repository directory and enabled as ``bl_ext.<repo>.<id>``.
"""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
EXTENSION_ID = "character_motion_planner"
DEV_REPO_MODULE = "motion_planner_dev"


def repository_dir(base):
    """A repository directory under ``base`` holding the working tree as the extension's package."""
    repo_dir = Path(base) / "dev_repository"
    link = repo_dir / EXTENSION_ID
    if not link.exists():
        repo_dir.mkdir(parents=True, exist_ok=True)
        link.symlink_to(REPO_ROOT, target_is_directory=True)
    return repo_dir


def module_name(repo_module=DEV_REPO_MODULE):
    return f"bl_ext.{repo_module}.{EXTENSION_ID}"


def enable_extension(bpy, base):
    """Register the development repository (again, after a factory reset) and enable the extension."""
    repos = bpy.context.preferences.extensions.repos
    if not any(repo.module == DEV_REPO_MODULE for repo in repos):
        repos.new(
            name="Motion Planner Dev", module=DEV_REPO_MODULE, custom_directory=str(repository_dir(base)), source='USER'
        )
    result = bpy.ops.preferences.addon_enable(module=module_name())
    if result != {'FINISHED'}:
        raise RuntimeError(f"enabling {module_name()} returned {result}")
    return module_name()
