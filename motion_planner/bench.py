"""Benchmark: ``python -m motion_planner.bench [--no-seed] [--only NAME] [--repeat N] [--json FILE]``.

Runs the shipped suite (motion_planner/benchmarks/*.json) with the planner and, in the same run, with
seed mode (the original project's search), checks every plan with the validator and prints a table.
Each search runs ``--repeat`` times (default 5; seed mode once where it hits its cap) and the fastest
run counts, as timeit does: the others measure the machine's other work. Numbers, not tests: nothing
here asserts a time.
"""

import argparse
import gc
import json
import statistics
import sys
from pathlib import Path

from .planner import plan
from .problem import load_problem
from .seed import SEED_TIME_CAP, seed_plan
from .validate import check_plan

SUITE_DIR = Path(__file__).resolve().parent / "benchmarks"


def suite_files():
    return sorted(SUITE_DIR.glob("*.json"))


def _fastest(search, problem, repeat):
    """The result of the fastest of ``repeat`` runs (each after a garbage collection, so that one
    search's leftovers are not timed in the next); every run must plan the same."""
    gc.collect()
    best = search(problem)
    for _ in range(repeat - 1):
        if best["stats"]["seconds"] >= SEED_TIME_CAP * 0.99:
            break
        gc.collect()
        result = search(problem)
        if (result["status"], result["cost"], result["segments"]) != (best["status"], best["cost"], best["segments"]):
            raise RuntimeError("two runs of one problem planned differently: the search is not deterministic")
        if result["stats"]["seconds"] < best["stats"]["seconds"]:
            best = result
    return best


def _row(result, problem):
    errors = check_plan(problem, result) if result["status"] == "found" else ["not found"]
    seconds = result["stats"]["seconds"]
    duration = result["duration"] or 0.0
    return {"status": result["status"], "valid": not errors, "cost": result["cost"], "duration": duration,
            "expansions": result["stats"]["expansions"], "seconds": seconds,
            "ms_per_s": 1000.0 * seconds / duration if duration > 0 else float("nan"),
            "errors": errors[:1]}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m motion_planner.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--no-seed", action="store_true", help="skip seed mode")
    parser.add_argument("--only", help="run only problems whose name contains this")
    parser.add_argument("--repeat", type=int, default=5, help="runs per search; the fastest counts (default 5)")
    parser.add_argument("--json", help="also write the numbers as JSON here")
    args = parser.parse_args(argv)

    rows = []
    header = (f"{'problem':<22} {'status':<8} {'ok':<3} {'cost':>7} {'dur s':>6} {'exp':>7} {'ms':>8} {'ms/s':>7}"
              f" | {'seed':<8} {'ok':<3} {'cost':>7} {'ms':>8} {'speed-up':>8}")
    print(header)
    print("-" * len(header))
    for path in suite_files():
        name = path.stem
        if args.only and args.only not in name:
            continue
        problem = load_problem(path)
        ours = _row(_fastest(plan, problem, max(1, args.repeat)), problem)
        seed = None if args.no_seed else _row(_fastest(seed_plan, problem, max(1, args.repeat)), problem)
        rows.append({"problem": name, "planner": ours, "seed": seed})
        line = (f"{name:<22} {ours['status']:<8} {'yes' if ours['valid'] else 'NO':<3} {ours['cost']:>7.2f} "
                f"{ours['duration']:>6.1f} {ours['expansions']:>7} {ours['seconds'] * 1000:>8.1f} "
                f"{ours['ms_per_s']:>7.2f}")
        if seed is not None:
            speedup = seed["seconds"] / ours["seconds"] if ours["seconds"] > 0 else float("inf")
            line += (f" | {seed['status']:<8} {'yes' if seed['valid'] else 'no':<3} {seed['cost']:>7.2f} "
                     f"{seed['seconds'] * 1000:>8.1f} {speedup:>7.1f}x")
        print(line, flush=True)

    ours = [r["planner"] for r in rows]
    if ours:
        print()
        print(f"solved and valid: {sum(r['valid'] for r in ours)}/{len(ours)}")
        print(f"median ms of planning per s of planned motion: "
              f"{statistics.median(r['ms_per_s'] for r in ours if r['duration'] > 0):.2f}")
        print(f"slowest problem: {max(r['seconds'] for r in ours) * 1000:.1f} ms")
        seeds = [r["seed"] for r in rows if r["seed"] is not None]
        if seeds:
            total_ours = sum(r["seconds"] for r in ours)
            total_seed = sum(r["seconds"] for r in seeds)
            print(f"whole suite: {total_ours:.3f} s vs seed mode {total_seed:.3f} s ({total_seed / total_ours:.1f}x)")
            capped = [r for r in rows if r["seed"]["seconds"] >= SEED_TIME_CAP * 0.99]
            for r in capped:
                print(f"  seed mode hit its {SEED_TIME_CAP:g} s cap on {r['problem']}: "
                      f"{r['seed']['seconds'] / r['planner']['seconds']:.0f}x")
            worse = [r["problem"] for r in rows if r["seed"]["valid"] and r["planner"]["valid"]
                     and r["planner"]["cost"] > r["seed"]["cost"] + 1e-9]
            print(f"problems where a valid seed plan is cheaper: {worse or 'none'}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0 if all(r["valid"] for r in ours) else 1


if __name__ == "__main__":
    sys.exit(main())
