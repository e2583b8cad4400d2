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
# tests' helpers, the repository root for motion_planner, and tools/ for blender_env
for _path in (TESTS_DIR, TESTS_DIR.parent, TESTS_DIR.parent / "tools"):
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))

import blender_env  # noqa: E402

# Keep Blender away from the developer's own preferences and extensions. This must happen before
# bpy is first imported (it reads the variable once); inside a real Blender it is too late and harmless.
_user_resources = tempfile.mkdtemp(prefix="mp_blender_user_")
os.environ.setdefault("BLENDER_USER_RESOURCES", _user_resources)


def factory_reset(bpy):
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture
def bpy_factory():
    """bpy after a factory reset, without the extension."""
    if os.environ.get("CI") == "true":
        import bpy  # in CI a bpy that does not import (a missing system library) fails the run, not skips it
    else:
        bpy = pytest.importorskip("bpy")
    factory_reset(bpy)
    yield bpy
    factory_reset(bpy)


@pytest.fixture
def blender(bpy_factory):
    """bpy with factory settings and the extension enabled from a development repository."""
    bpy = bpy_factory
    module = blender_env.enable_extension(bpy, _user_resources)
    yield bpy
    bpy.ops.preferences.addon_disable(module=module)


def pytest_collection_modifyitems(items):
    """The repository root is the extension package: pytest collects it as a package of tests and, before
    the first test, imports its ``__init__.py`` under the clone directory's name, which fails for a name
    like ``character-motion-planner`` (and imports Blender for any other). Nothing there is a test."""
    root = TESTS_DIR.parent
    for item in items:
        for node in item.listchain():
            if isinstance(node, pytest.Package) and Path(node.path).resolve() == root:
                node.setup = lambda: None


_exit_status = 0


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Everything is reported by now. bpy 4.5's own exit can deadlock in its static destructors (its
    file-closing thread waits on a condition variable that its GlobalState destroys), so where Blender
    was loaded, leave with the run's status without running them."""
    if "bpy" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_exit_status)
