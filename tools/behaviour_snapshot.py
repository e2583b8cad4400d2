"""Write what the product does on every benchmark problem and sample scene, to compare before and after a refactor.

Usage: python tools/behaviour_snapshot.py OUT.json [--no-blender]
then:  python tools/behaviour_snapshot.py --compare BEFORE.json AFTER.json

Each benchmark problem gives its plan (segments, cost, duration) and expansion count; each sample scene,
opened in bpy, gives its plan and the bake's quality report. Timings are left out: they are not behaviour.
"""

import argparse
import json
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT))
sys.path.insert(0, str(REPO_ROOT / "tools"))

from motion_planner import parse_problem  # noqa: E402
from motion_planner.bench import suite_files  # noqa: E402
from motion_planner.planner import Planner  # noqa: E402

SAMPLE_SCENES = sorted(p.stem for p in (REPO_ROOT / "sample_blends").glob("*.blend"))


def _plan_record(plan):
    stats = dict(plan.get("stats", {}))
    stats.pop("seconds", None)
    return {key: plan.get(key) for key in ("status", "message", "cost", "duration", "segments", "end")} | {
        "stats": stats
    }


def core_records():
    records = {}
    for path in suite_files():
        problem = parse_problem(json.loads(Path(path).read_text()))
        records[Path(path).stem] = _plan_record(Planner(problem).run())
    return records


def scene_records():
    import tempfile

    import blender_env
    import bpy

    records = {}
    blender_env.enable_extension(bpy, tempfile.mkdtemp(prefix="mp_snapshot_"))
    for name in SAMPLE_SCENES:
        bpy.ops.wm.open_mainfile(filepath=str(REPO_ROOT / "sample_blends" / f"{name}.blend"))
        settings = bpy.context.scene.motion_planner
        if not bpy.ops.motion_planner.plan_path.poll():
            continue  # a crowd scene: its single character has nothing to do (Plan Crowd takes a minute)
        planned = bpy.ops.motion_planner.plan_path() == {'FINISHED'}
        record = {"plan": _plan_record(json.loads(settings.last_plan)) if planned else None}
        if planned:
            bpy.ops.motion_planner.bake()
            record["report"] = json.loads(settings.last_report or "{}")
        records[name] = record
    return records


def compare(before, after):
    differences = 0
    for section in sorted(set(before) | set(after)):
        old, new = before.get(section, {}), after.get(section, {})
        for name in sorted(set(old) | set(new)):
            if old.get(name) != new.get(name):
                differences += 1
                print(f"differs: {section}/{name}")
    print(f"{differences} differences")
    return 1 if differences else 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+")
    parser.add_argument("--compare", action="store_true")
    parser.add_argument("--no-blender", action="store_true")
    args = parser.parse_args(argv)
    if args.compare:
        if len(args.paths) != 2:
            parser.error("--compare takes BEFORE.json AFTER.json")
        return compare(*(json.loads(Path(p).read_text()) for p in args.paths))
    snapshot = {"core": core_records()}
    if not args.no_blender:
        snapshot["scenes"] = scene_records()
    Path(args.paths[0]).write_text(json.dumps(snapshot, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
