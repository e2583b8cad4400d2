"""Build the extension zip into dist/ and validate it with Blender's own extension tool.

Usage: python tools/build_extension.py [--output-dir DIR]

Uses ``bl_pkg/cli/blender_ext.py`` from the installed ``bpy`` wheel (found without importing bpy) and
checks tags against the bundled ``_bpy_internal/extensions/tags.py``. Prints the zip's path last.
"""

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def blender_scripts_dir():
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        sys.exit("error: the bpy module is not installed in this Python; run 'make venv' first")
    package_dir = Path(list(spec.submodule_search_locations)[0])
    candidates = sorted(package_dir.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    if not candidates:
        sys.exit(f"error: no bl_pkg/cli/blender_ext.py under {package_dir}")
    return candidates[-1].parents[3]


def run(args):
    print("+", " ".join(str(a) for a in args), flush=True)
    completed = subprocess.run([sys.executable, *map(str, args)])
    if completed.returncode != 0:
        sys.exit(f"error: '{args[1]}' failed with exit code {completed.returncode}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", default=str(REPO_ROOT / "dist"))
    options = parser.parse_args()

    scripts = blender_scripts_dir()
    tool = scripts / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    tags = scripts / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    output_dir = Path(options.output_dir).resolve()
    output_dir.mkdir(parents=True, exist_ok=True)
    for old in output_dir.glob("*.zip"):
        old.unlink()

    run([tool, "validate", "--valid-tags", tags, REPO_ROOT])
    run([tool, "build", "--source-dir", REPO_ROOT, "--output-dir", output_dir, "--valid-tags", tags])
    built = sorted(output_dir.glob("*.zip"))
    if len(built) != 1:
        sys.exit(f"error: expected one zip in {output_dir}, found {len(built)}")
    run([tool, "validate", "--valid-tags", tags, built[0]])
    print(built[0])


if __name__ == "__main__":
    main()
