"""Where things are, for tests (importable because conftest puts this folder on sys.path)."""

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SHARED_DIR = REPO_ROOT.parent / "shared"
# The CMU clips: ../shared/mocap beside the clone, or wherever MOTION_PLANNER_MOCAP points.
MOCAP_DIR = Path(os.environ.get("MOTION_PLANNER_MOCAP") or SHARED_DIR / "mocap")
EXTENSION_ID = "character_motion_planner"
