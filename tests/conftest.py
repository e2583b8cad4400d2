"""Shared test set-up.

Core tests (tests/motion_planner) need only numpy. Blender tests use the ``blender`` fixture, which
starts each test from factory settings and loads the extension the way Blender does: as an extension
package in a repository directory, imported as ``bl_ext.<repo>.<id>``.
"""

import os
import sys
import tempfile
from pathlib import Path

import pytest

TESTS_DIR = Path(__file__).resolve().parent
for _path in (TESTS_DIR, TESTS_DIR.parent):  # tests' helpers, and the repository root for motion_planner
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))

from paths import DEV_REPO_MODULE, EXTENSION_ID, REPO_ROOT  # noqa: E402

# Keep Blender away from the developer's own preferences and extensions. This must happen before
# bpy is first imported (it reads the variable once); inside a real Blender it is too late and harmless.
_user_resources = tempfile.mkdtemp(prefix="mp_blender_user_")
os.environ.setdefault("BLENDER_USER_RESOURCES", _user_resources)


def _dev_repository_dir():
    """A repository directory holding the working tree as the extension's package directory."""
    repo_dir = Path(_user_resources) / "dev_repository"
    link = repo_dir / EXTENSION_ID
    if not link.exists():
        repo_dir.mkdir(parents=True, exist_ok=True)
        link.symlink_to(REPO_ROOT, target_is_directory=True)
    return repo_dir


def extension_module_name(repo_module=DEV_REPO_MODULE):
    return f"bl_ext.{repo_module}.{EXTENSION_ID}"


def factory_reset(bpy):
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture
def bpy_factory():
    """bpy after a factory reset, without the extension."""
    bpy = pytest.importorskip("bpy")
    factory_reset(bpy)
    yield bpy
    factory_reset(bpy)


@pytest.fixture
def blender(bpy_factory):
    """bpy with factory settings and the extension enabled from a development repository."""
    bpy = bpy_factory
    repos = bpy.context.preferences.extensions.repos
    repos.new(name="Motion Planner Dev", module=DEV_REPO_MODULE,
              custom_directory=str(_dev_repository_dir()), source='USER')
    module = extension_module_name()
    result = bpy.ops.preferences.addon_enable(module=module)
    assert result == {'FINISHED'}, f"enabling {module} returned {result}"
    yield bpy
    bpy.ops.preferences.addon_disable(module=module)
