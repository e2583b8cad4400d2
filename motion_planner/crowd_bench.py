"""Crowd benchmark: ``python -m motion_planner.bench --crowds [--seed N] [--scenario NAME] [--count K]``.

The issue's scenarios, drawn afresh from the seed: a 40 x 40 m plaza with 30 boxes and 100 (and 200)
characters from the edges to random goals on the far side, a swap of 10 + 10 through a 1.5 m door, and
two groups of 10 crossing. Each is planned once (one process, one core, unless ``--workers``) and checked by
:func:`motion_planner.crowd.validate_crowd` (every character against the single-character checker,
every pair every 1/60 s); the table gives found, contacts, the least separation and the time, and
below it the order used and each character's seconds. Numbers, not tests: nothing here asserts a time.
"""

import argparse
import json
import time

import numpy as np

from . import crowd_scenes
from .crowd import min_separation, parse_crowd, plan_crowd, validate_crowd

# The scenarios' planner settings: weighted A* (plans within 2x the cheapest per character) and the
# format's default limits per character.
SETTINGS = {"time_limit": 10.0, "weight": 2.0}
SCENARIOS = {
    "plaza100": lambda seed: crowd_scenes.plaza(seed, count=100, settings=dict(SETTINGS)),
    "plaza200": lambda seed: crowd_scenes.plaza(seed, count=200, settings=dict(SETTINGS)),
    "doorway20": lambda seed: crowd_scenes.doorway(seed, per_side=10, door=1.5, settings=dict(SETTINGS)),
    "crossing20": lambda seed: crowd_scenes.crossing(seed, per_side=10, settings=dict(SETTINGS)),
}


def options(parser):
    group = parser.add_argument_group("--crowds")
    group.add_argument("--crowds", action="store_true", help="run the crowd scenarios")
    group.add_argument("--scenario", action="append", choices=sorted(SCENARIOS), help="only this one (repeatable)")
    group.add_argument("--crowd-seeds", type=int, default=1, metavar="K", help="seeds per scenario, from --seed on")
    group.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="plan each crowd on N processes (0: one per core; default 1: one core)",
    )


def _percentiles(values):
    if not values:
        return "-"
    p = np.percentile(values, [50, 95, 100])
    return "/".join(f"{v:.3f}" for v in p)


def run_scenario(name, seed, workers=1):
    data = SCENARIOS[name](seed)
    clock = time.perf_counter()
    result = plan_crowd(data, workers=workers)
    seconds = time.perf_counter() - clock
    crowd = parse_crowd(data)
    errors = validate_crowd(data, result)
    contacts = [e for e in errors if "touch" in e]
    each = result["stats"].get("character_seconds", {})
    return {
        "scenario": name,
        "seed": seed,
        "status": result["status"],
        "characters": len(crowd),
        "found": sum(e["status"] == "found" for e in result["characters"]),
        "seconds": seconds,
        "contacts": len(contacts),
        "errors": errors[:5],
        "min_separation_m": min_separation(crowd, result),
        "rounds": result["stats"].get("rounds"),
        "workers": result["stats"].get("workers", 1),
        "replanned": result["stats"].get("replanned", 0),
        "order": result["stats"]["order"],
        "character_seconds": each,
    }


def main(args):
    names = args.scenario or list(SCENARIOS)
    rows = []
    header = (
        f"{'scenario':<11} {'seed':>5} {'status':<8} {'found':>8} {'contacts':>8} {'errors':>6} {'min sep m':>9} "
        f"{'rounds':>6} {'s total':>8} {'s/char p50/p95/max':>20}"
    )
    print(header)
    print("-" * len(header))
    for name in names:
        for seed in range(args.seed, args.seed + args.crowd_seeds):
            row = run_scenario(name, seed, args.workers)
            rows.append(row)
            each = list(row["character_seconds"].values())
            print(
                f"{name:<11} {seed:>5} {row['status']:<8} {row['found']:>4}/{row['characters']:<3} "
                f"{row['contacts']:>8} {len(row['errors']):>6} {row['min_separation_m']:>9.4f} {row['rounds']:>6} "
                f"{row['seconds']:>8.2f} {_percentiles(each):>20}",
                flush=True,
            )
            if row["workers"] > 1:
                print(f"  workers: {row['workers']}, plans made ahead and planned again: {row['replanned']}")
            print(f"  order: {' '.join(row['order'])}")
            print("  seconds: " + " ".join(f"{n}={s:.3f}" for n, s in row["character_seconds"].items()))
            for error in row["errors"]:
                print(f"  ERROR: {error}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, indent=1)
    return 1 if any(r["errors"] for r in rows) else 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json")
    options(parser)
    raise SystemExit(main(parser.parse_args()))
