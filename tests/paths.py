"""Where things are, for tests (importable because conftest puts this folder on sys.path)."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SHARED_DIR = REPO_ROOT.parent / "shared"
MOCAP_DIR = SHARED_DIR / "mocap"
EXTENSION_ID = "character_motion_planner"
