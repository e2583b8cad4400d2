"""The planning core must import and run with numpy alone, never Blender."""

import subprocess
import sys
import textwrap

from paths import REPO_ROOT


def test_motion_planner_imports_without_bpy():
    script = textwrap.dedent(
        """
        import sys

        class _BlockBlender:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("bpy", "bmesh", "mathutils", "bpy_extras", "gpu"):
                    raise ImportError(f"Blender module {name} is blocked in this test")
                return None

        sys.meta_path.insert(0, _BlockBlender())
        import importlib
        import pkgutil

        import motion_planner

        for module in pkgutil.walk_packages(motion_planner.__path__, "motion_planner."):
            if not module.name.endswith("__main__"):  # every module: the CLI, the benchmark, the generators
                importlib.import_module(module.name)
        print("ok", [m for m in sys.modules if m.split(".")[0] in ("bpy", "mathutils")])
        """
    )
    result = subprocess.run([sys.executable, "-c", script], cwd=REPO_ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok []"
