"""Benchmark of the crowd bake (issue #14's target: 50 characters baked in under 60 s).

For each seed: the demo character, Add Crowd of COUNT copies scattered over SPREAD x SPREAD m with
their goals, Plan Crowd, then Bake Crowd timed (the planning is the core's and timed apart). Prints per
seed the plan's status and seconds, the bake's seconds, frames and min_separation_m, then the bake
seconds' percentiles.

Usage: python tools/crowd_bake_bench.py [--count 50] [--spread 24] [--seeds 101 102 103]
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT / "tools"))

import blender_env  # noqa: E402


def run(bpy, resources, count, spread, seed):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    blender_env.enable_extension(bpy, resources)
    assert bpy.ops.motion_planner.setup_demo_character() == {'FINISHED'}
    scene = bpy.context.scene
    settings = scene.motion_planner
    settings.character.location = (0.0, -spread, 0.0)
    assert bpy.ops.motion_planner.add_crowd(count=count, spread=spread, seed=seed) == {'FINISHED'}
    started = time.perf_counter()
    bpy.ops.motion_planner.plan_crowd()
    plan_seconds = time.perf_counter() - started
    plan = json.loads(settings.last_crowd_plan)
    found = sum(e["status"] == "found" for e in plan["characters"])
    row = {"seed": seed, "status": plan["status"], "found": found, "plan_s": plan_seconds}
    if plan["status"] in ("found", "partial"):
        started = time.perf_counter()
        assert bpy.ops.motion_planner.bake_crowd() == {'FINISHED'}
        row["bake_s"] = time.perf_counter() - started
        report = json.loads(settings.last_crowd_report)
        row.update(
            baked=len(report["characters"]),
            frames=report["frames"],
            min_separation_m=report["min_separation_m"],
            deviation_mm=1000 * report["plan_deviation_max_m"],
        )
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=50)
    parser.add_argument("--spread", type=float, default=24.0)
    parser.add_argument("--seeds", type=int, nargs="+", default=[101, 102, 103])
    args = parser.parse_args()
    import bpy
    import numpy as np

    resources = tempfile.mkdtemp(prefix="mp_crowd_bench_")
    rows = []
    for seed in args.seeds:
        row = run(bpy, resources, args.count, args.spread, seed)
        rows.append(row)
        print(json.dumps(row), flush=True)
    bakes = [r["bake_s"] for r in rows if "bake_s" in r]
    if bakes:
        p50, p95 = np.percentile(bakes, [50, 95])
        print(
            f"bake of {args.count} characters: p50 {p50:.1f} s, p95 {p95:.1f} s, max {max(bakes):.1f} s "
            f"over {len(bakes)} seeds (target: under 60 s)"
        )


if __name__ == "__main__":
    main()
