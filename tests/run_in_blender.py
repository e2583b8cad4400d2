"""Run the test suite inside a real Blender:

    blender -b --factory-startup --python-exit-code 1 --python tests/run_in_blender.py [-- PYTEST_ARGS]

Blender's bundled Python has no pytest: when it cannot import it, this script borrows the one in the
project's .venv (made by 'make venv'), appended to the end of sys.path so that Blender's own bpy and
numpy still win. Exits non-zero when any test fails.
"""

import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def _borrow_pytest():
    try:
        import pytest  # noqa: F401

        return
    except ImportError:
        pass
    for site in sorted(REPO_ROOT.glob(".venv/lib/python3*/site-packages")):
        sys.path.append(str(site))
    try:
        import pytest  # noqa: F401
    except ImportError:
        sys.exit("error: pytest is not available; run 'make venv' first, or install pytest into Blender's Python")


def main():
    _borrow_pytest()
    import pytest

    args = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    code = pytest.main(
        ["-c", str(REPO_ROOT / "pytest.ini"), "--rootdir", str(REPO_ROOT), str(REPO_ROOT / "tests"), *args]
    )
    if code != 0:
        raise SystemExit(int(code))


main()
