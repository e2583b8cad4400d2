"""Benchmark: ``python -m motion_planner.bench [--no-seed] [--only NAME] [--repeat N] [--json FILE]``.

``--families [--seed N] [--count K] [--family NAME] [--reference K] [--write DIR]`` runs the generated
families of :mod:`motion_planner.families` instead (see :func:`families_main`); ``--crowds [--seed N]
[--scenario NAME] [--crowd-seeds K]`` the crowd scenarios (:mod:`motion_planner.crowd_bench`).

Runs the shipped suite (motion_planner/benchmarks/*.json) with the planner and, in the same run, with
seed mode (the original project's search), checks every plan with the validator and prints a table.
Each search runs ``--repeat`` times (default 5; seed mode once where it hits its cap) and the fastest
run counts, as timeit does: the others measure the machine's other work. Numbers, not tests: nothing
here asserts a time.
"""

import argparse
import gc
import json
import math
import multiprocessing
import os
import statistics
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from . import crowd_bench, examples, families
from .crowd_workers import ONE_THREAD
from .planner import invalid_plan, plan
from .problem import ProblemError, load_problem, parse_problem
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
    return {
        "status": result["status"],
        "valid": not errors,
        "cost": result["cost"],
        "duration": duration,
        "expansions": result["stats"]["expansions"],
        "seconds": seconds,
        "ms_per_s": 1000.0 * seconds / duration if duration > 0 else float("nan"),
        "errors": errors[:1],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m motion_planner.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--families", action="store_true", help="run the generated problem families, not the suite")
    family_options(parser)
    crowd_bench.options(parser)
    parser.add_argument("--no-seed", action="store_true", help="skip seed mode")
    parser.add_argument("--only", help="run only problems whose name contains this")
    parser.add_argument("--repeat", type=int, default=5, help="runs per search; the fastest counts (default 5)")
    parser.add_argument("--json", help="also write the numbers as JSON here")
    parser.add_argument("--routes", action="store_true", help="the route targets of issue #15 (with --seed, --count)")
    parser.add_argument("--weight", type=float, default=None, help="--routes: plan with this settings.weight")
    parser.add_argument(
        "--distances",
        action="store_true",
        help="open fields 25-400 m away (with --seed, --count): time against distance",
    )
    args = parser.parse_args(argv)
    if args.distances:
        return distances_main(args)
    if args.families:
        return families_main(args)
    if args.routes:
        return routes_main(args)
    if args.crowds:
        return crowd_bench.main(args)

    rows = []
    header = (
        f"{'problem':<22} {'status':<8} {'ok':<3} {'cost':>7} {'dur s':>6} {'exp':>7} {'ms':>8} {'ms/s':>7}"
        f" | {'seed':<8} {'ok':<3} {'cost':>7} {'ms':>8} {'speed-up':>8}"
    )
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
        line = (
            f"{name:<22} {ours['status']:<8} {'yes' if ours['valid'] else 'NO':<3} {ours['cost']:>7.2f} "
            f"{ours['duration']:>6.1f} {ours['expansions']:>7} {ours['seconds'] * 1000:>8.1f} "
            f"{ours['ms_per_s']:>7.2f}"
        )
        if seed is not None:
            speedup = seed["seconds"] / ours["seconds"] if ours["seconds"] > 0 else float("inf")
            line += (
                f" | {seed['status']:<8} {'yes' if seed['valid'] else 'no':<3} {seed['cost']:>7.2f} "
                f"{seed['seconds'] * 1000:>8.1f} {speedup:>7.1f}x"
            )
        print(line, flush=True)

    ours = [r["planner"] for r in rows]
    if ours:
        print()
        print(f"solved and valid: {sum(r['valid'] for r in ours)}/{len(ours)}")
        print(
            f"median ms of planning per s of planned motion: "
            f"{statistics.median(r['ms_per_s'] for r in ours if r['duration'] > 0):.2f}"
        )
        print(f"slowest problem: {max(r['seconds'] for r in ours) * 1000:.1f} ms")
        seeds = [r["seed"] for r in rows if r["seed"] is not None]
        if seeds:
            total_ours = sum(r["seconds"] for r in ours)
            total_seed = sum(r["seconds"] for r in seeds)
            print(f"whole suite: {total_ours:.3f} s vs seed mode {total_seed:.3f} s ({total_seed / total_ours:.1f}x)")
            capped = [r for r in rows if r["seed"]["seconds"] >= SEED_TIME_CAP * 0.99]
            for r in capped:
                print(
                    f"  seed mode hit its {SEED_TIME_CAP:g} s cap on {r['problem']}: "
                    f"{r['seed']['seconds'] / r['planner']['seconds']:.0f}x"
                )
            worse = [
                r["problem"]
                for r in rows
                if r["seed"]["valid"] and r["planner"]["valid"] and r["planner"]["cost"] > r["seed"]["cost"] + 1e-9
            ]
            print(f"problems where a valid seed plan is cheaper: {worse or 'none'}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0 if all(r["valid"] for r in ours) else 1


# --- the generated families ----------------------------------------------------------------------

DEFAULT_COUNT = 6
REFERENCE_SETTINGS = {"position_resolution": 0.125, "heading_resolution": 7.5, "time_limit": 60.0}


def family_options(parser):
    group = parser.add_argument_group("--families")
    group.add_argument("--seed", type=int, default=1, help="the families' seed (default 1); use a new one per report")
    group.add_argument("--count", type=int, default=None, help=f"valid problems per family (default {DEFAULT_COUNT})")
    group.add_argument(
        "--invalid",
        type=int,
        default=families.INVALID_PER_FAMILY,
        help=f"invalid-by-construction problems per family (default {families.INVALID_PER_FAMILY})",
    )
    group.add_argument("--family", action="append", choices=families.FAMILIES, help="only this family (repeatable)")
    group.add_argument("--case", action="append", help="only this case, by name (e.g. clutter-s7-003; repeatable)")
    group.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help=f"settings.time_limit of every problem (default {families.TIME_LIMIT:g} s)",
    )
    group.add_argument(
        "--reference",
        type=int,
        default=0,
        metavar="K",
        help="re-plan the first K of each family on a finer lattice and compare costs",
    )
    group.add_argument("--quick", action="store_true", help="2 per family, 1 invalid, a 2 s time limit")
    group.add_argument("--write", metavar="DIR", help="write every generated problem to DIR/NAME.json")
    group.add_argument(
        "--found", metavar="DIR", help="write problem and plan of every invalid plan, wrong answer or crash to DIR"
    )
    group.add_argument("--in-process", action="store_true", help="plan in this process (no hard time-out)")


def run_case(data):
    """Plan one problem's JSON and check a found plan: a row of results (bad input gives invalid_problem)."""
    try:
        problem = parse_problem(data)
    except ProblemError as error:
        result, problem = invalid_plan(error), None
    else:
        result = plan(problem)
    errors = check_plan(problem, result) if result["status"] == "found" else []
    duration = result["duration"] or 0.0
    seconds = result["stats"]["seconds"]
    return {
        "status": result["status"],
        "message": result["message"],
        "path": result.get("path"),
        "cost": result["cost"],
        "duration": duration,
        "seconds": seconds,
        "expansions": result["stats"]["expansions"],
        "ms_per_s": 1000.0 * seconds / duration if result["status"] == "found" and duration > 0 else None,
        "errors": errors[:3],
        "plan": result if errors else None,
    }


def _run_or_crash(data):
    try:
        return run_case(data)
    except Exception as error:  # a crash is a result to report, not the end of the run
        return {
            "status": "crash",
            "message": f"{type(error).__name__}: {error}",
            "trace": traceback.format_exc(limit=-4),
        }


def _serve(connection):
    while True:
        connection.send(_run_or_crash(connection.recv()))


class Worker:
    """Plans in a child process, so that one problem that runs past every limit can be stopped."""

    def __init__(self):
        self.process = None

    def _start(self):
        context = multiprocessing.get_context("fork")
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()

    def run(self, data, timeout):
        if self.process is None or not self.process.is_alive():
            self._start()
        self.connection.send(data)
        try:
            if self.connection.poll(timeout):
                return self.connection.recv()
            message = f"no answer within {timeout:g} s (the planner ignored its time limit)"
            status = "timeout"
        except EOFError:
            message, status = f"the planning process died (exit code {self.process.exitcode})", "crash"
        self.stop()
        return {"status": status, "message": message}

    def stop(self):
        if self.process is not None:
            self.process.kill()
            self.process.join()
            self.process = None


def _percentiles(values):
    values = [v for v in values if v is not None]
    if not values:
        return None
    a = np.asarray(values, float)
    return float(np.percentile(a, 50)), float(np.percentile(a, 95)), float(a.max())


def _fmt(p, scale=1.0, digits=2):
    return "-" if p is None else "/".join(f"{v * scale:.{digits}f}" for v in p)


def _summary(rows):
    """Counts and percentiles of one family's (or all) rows."""
    valid = [r for r in rows if r["expect"] != "invalid"]
    bad = [r for r in rows if r["expect"] == "invalid"]
    hopeful = [r for r in valid if r["expect"] != "unsolvable"]
    statuses = {}
    for r in valid:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    ratios = [r["reference_ratio"] for r in valid if r.get("reference_ratio") is not None]
    return {
        "count": len(valid),
        "found": sum(r["status"] == "found" for r in valid),
        "expected_unsolvable": len(valid) - len(hopeful),
        "found_unsolvable": sum(r["status"] == "found" for r in valid if r["expect"] == "unsolvable"),
        "hopeful": len(hopeful),
        "found_hopeful": sum(r["status"] == "found" for r in hopeful),
        "statuses": statuses,
        "invalid_plans": sum(bool(r.get("errors")) for r in valid),
        "crashes": sum(r["status"] in ("crash", "timeout") for r in rows),
        "invalid_inputs": len(bad),
        "invalid_right": sum(r["right"] for r in bad),
        "seconds": _percentiles([r.get("seconds") for r in valid]),
        "ms_per_s": _percentiles([r.get("ms_per_s") for r in valid]),
        "reference": _percentiles(ratios),
        "reference_pairs": len(ratios),
    }


def _table(summaries):
    header = (
        f"{'family':<8} {'n':>3} {'found':>7} {'unsolv.':>7} {'statuses':<28} {'bad plan':>8} "
        f"{'seconds p50/p95/max':>20} {'ms/s p50/p95/max':>20} {'bad input':>9} {'ref cost-1 p50/p95/max':>24}"
    )
    lines = [header, "-" * len(header)]
    for name, s in summaries.items():
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(s["statuses"].items()))
        reference = "-" if s["reference"] is None else f"{_fmt(s['reference'], 100, 1)}% ({s['reference_pairs']})"
        lines.append(
            f"{name:<8} {s['count']:>3} {s['found_hopeful']:>3}/{s['hopeful']:<3} "
            f"{s['found_unsolvable']:>3}/{s['expected_unsolvable']:<3} {statuses:<28} {s['invalid_plans']:>8} "
            f"{_fmt(s['seconds']):>20} {_fmt(s['ms_per_s'], 1, 1):>20} "
            f"{s['invalid_right']:>4}/{s['invalid_inputs']:<4} {reference:>24}"
        )
    return lines


def _write_found(directory, case, row, tag):
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / f"{case.name}.json").write_text(json.dumps(case.data, indent=1) + "\n")
    if row.get("plan") is not None:
        (directory / f"{case.name}.{tag}.plan.json").write_text(json.dumps(row["plan"], indent=1) + "\n")


def families_main(args):
    """Generate the families from the seed, plan each problem once (a distribution, not a timing), check
    every found plan, print per-family and overall figures. Exit 1 on any invalid plan, crash, time-out or
    wrong answer to an invalid problem, 2 on a bad case name."""
    count = args.count if args.count is not None else (2 if args.quick else DEFAULT_COUNT)
    invalid = 1 if args.quick and args.invalid == families.INVALID_PER_FAMILY else args.invalid
    time_limit = args.time_limit if args.time_limit is not None else (2.0 if args.quick else None)
    if args.case:
        try:
            todo = [families.from_name(name) for name in args.case]
        except ValueError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
    else:
        todo = families.cases(args.seed, count, args.family or families.FAMILIES, invalid)
    if time_limit is not None:
        for case in todo:
            case.data["settings"]["time_limit"] = time_limit
    if args.write:
        out = Path(args.write)
        out.mkdir(parents=True, exist_ok=True)
        for case in todo:
            (out / f"{case.name}.json").write_text(json.dumps(case.data, indent=1) + "\n")
        print(f"wrote {len(todo)} problems to {out}")
    worker = None if args.in_process else Worker()
    hard = lambda limit: 3.0 * limit + 30.0  # noqa: E731  (set-up time is not covered by the limit)

    def solve(data):
        limit = data.get("settings", {}).get("time_limit", families.TIME_LIMIT)
        return _run_or_crash(data) if worker is None else worker.run(data, hard(limit))

    rows, clock = [], time.perf_counter()
    seeds = ", ".join(str(s) for s in sorted({case.seed for case in todo}))
    print(f"families, seed {seeds}: {len(todo)} problems", flush=True)
    try:
        for case in todo:
            gc.collect()
            row = solve(case.data)
            row.update(name=case.name, family=case.family, expect=case.expect, why=case.why)
            if case.expect == "invalid":
                row["want_path"] = case.path
                row["right"] = row["status"] == "invalid_problem" and row.get("path") == case.path
            elif args.reference and case.index < args.reference and row["status"] == "found":
                fine = json.loads(json.dumps(case.data))
                fine["settings"].update(REFERENCE_SETTINGS)
                ref = solve(fine)
                row["reference_status"], row["reference_message"] = ref["status"], ref["message"]
                if ref.get("errors"):  # the finer lattice's plans must pass the checker too
                    row["reference_errors"], row["plan"] = ref["errors"], ref["plan"]
                elif ref["status"] == "found" and ref["cost"] > 0:
                    row["reference_cost"] = ref["cost"]
                    row["reference_ratio"] = row["cost"] / ref["cost"] - 1.0
            _report(case, row, args)
            rows.append(row)
    finally:
        if worker is not None:
            worker.stop()

    summaries = {f: _summary([r for r in rows if r["family"] == f]) for f in dict.fromkeys(r["family"] for r in rows)}
    summaries["all"] = _summary(rows)
    print()
    print(
        f"seed {seeds}, {time.strftime('%Y-%m-%d', time.gmtime())}, {time.perf_counter() - clock:.0f} s in all. "
        "found: of the problems not expected unsolvable; unsolv.: found / expected unsolvable; bad plan: found plans "
        "that fail check_plan; seconds over all valid problems, ms/s over found ones; bad input: answered "
        "invalid_problem with the right path; ref: cost / finer-lattice cost - 1 (pairs)"
    )
    for line in _table(summaries):
        print(line)
    failures = [
        r
        for r in rows
        if r.get("errors")
        or r.get("reference_errors")
        or r["status"] in ("crash", "timeout")
        or r.get("reference_status") in ("crash", "timeout")
        or (r["expect"] == "invalid" and not r["right"])
    ]
    for r in failures:
        why = (r.get("errors") or r.get("reference_errors") or [r.get("message")])[0]
        print(f"FAIL {r['name']}: {r['status']}: {why}")
    if args.json:
        for r in rows:
            r.pop("plan", None)
        Path(args.json).write_text(json.dumps({"seed": seeds, "summaries": summaries, "rows": rows}, indent=1))
    return 1 if failures else 0


DISTANCES = (25.0, 50.0, 100.0, 200.0, 400.0)
LIBRARIES = {
    "demo": (examples.demo_motions, examples.demo_transitions),
    "report": (examples.report_motions, examples.report_transitions),
}


def distances_main(args):
    """Issue #11's open-field target: for each library, ``--count`` goals (default 6) at each distance in
    random directions from ``--seed``, from a random start heading, no obstacles, no bounds, the horizon
    long enough; the fastest of ``--repeat`` runs counts. Exit 1 when a problem is not found or its plan
    fails the checker."""
    count = args.count if args.count is not None else 6
    rng = np.random.default_rng(args.seed)
    failures = []
    print(f"open fields, seed {args.seed}, {count} per distance, fastest of {max(1, args.repeat)} runs", flush=True)
    print(f"{'library':<8} {'m':>5} {'found':>6} {'seconds p50/max':>17} {'expansions p50/max':>20} {'ms/s p50':>9}")
    for name, (motions, transitions) in LIBRARIES.items():
        for distance in DISTANCES:
            seconds, expansions, rates, found = [], [], [], 0
            for _ in range(count):
                toward, heading = rng.uniform(-math.pi, math.pi), float(rng.uniform(-180.0, 180.0))
                goal = (distance * math.cos(toward), distance * math.sin(toward))
                settings = {"horizon": max(120.0, 4.0 * distance)}
                data = examples.problem(
                    (0.0, 0.0), goal, heading=heading, motions=motions(), transitions=transitions(), settings=settings
                )
                problem = parse_problem(data)
                result = _fastest(plan, problem, max(1, args.repeat))
                seconds.append(result["stats"]["seconds"])
                expansions.append(result["stats"]["expansions"])
                errors = check_plan(problem, result) if result["status"] == "found" else [result["message"]]
                if errors:
                    failures.append(f"{name} {distance:g} m: {errors[0]}")
                else:
                    found += 1
                    rates.append(1000.0 * seconds[-1] / result["duration"])
            print(
                f"{name:<8} {distance:>5g} {found:>3}/{count:<2} {np.median(seconds):8.3f}/{max(seconds):<8.3f}"
                f" {np.median(expansions):>10.0f}/{max(expansions):<9} {np.median(rates) if rates else math.nan:9.1f}",
                flush=True,
            )
    for failure in failures:
        print("FAIL", failure)
    return 1 if failures else 0


def routes_main(args):
    """The route targets, ``--count`` cases each (default 10) from ``--seed``: each planned ``--repeat``
    times, the fastest run counting (as for the suite); percentiles of the seconds, found plans checked,
    the tight corners' answers checked for no_path naming the corridor. Exit 1 on any wrong answer."""
    count = args.count if args.count is not None else 10
    failures, lines = [], []
    print(
        f"route targets, seed {args.seed}, {count} each, fastest of {max(1, args.repeat)} runs"
        + (f", weight {args.weight:g}" if args.weight is not None else ""),
        flush=True,
    )
    for target in families.ROUTE_TARGETS:
        seconds, expansions, costs = [], [], []
        for index in range(count):
            data, expect = families.route_target(target, args.seed, index)
            if args.weight is not None:
                data["settings"]["weight"] = args.weight
            problem = parse_problem(data)
            result = _fastest(plan, problem, max(1, args.repeat))
            seconds.append(result["stats"]["seconds"])
            costs.append(result["cost"])
            expansions.append(result["stats"]["expansions"])
            if expect == "route":
                errors = check_plan(problem, result) if result["status"] == "found" else [result["message"]]
                if problem.waypoints and not errors and len(result["waypoints_passed"]) != len(problem.waypoints):
                    errors = ["not every waypoint passed"]
            else:
                errors = (
                    []
                    if result["status"] == "no_path"
                    and "corridor" in result["message"]
                    and ("obstacle" not in result["message"])
                    else [f"{result['status']}: {result['message']}"]
                )
            if errors:
                failures.append(f"{target} {index}: {errors[0]}")
            print(
                f"  {target:<13} {index:>3} {result['status']:<8} {result['stats']['seconds']:7.3f} s "
                f"{result['stats']['expansions']:>7} expansions",
                flush=True,
            )
        p = _percentiles(seconds)
        lines.append(
            f"{target:<13} n={count:<3} wrong {sum(f.startswith(target) for f in failures):<3} seconds "
            f"p50/p95/max {_fmt(p, 1, 3)}  expansions p50 {int(np.median(expansions))}  cost sum {sum(costs):.1f}"
        )
    print()
    for line in lines:
        print(line)
    for failure in failures:
        print(f"FAIL {failure}")
    return 1 if failures else 0


def _report(case, row, args):
    """One line per problem as it finishes; failures also written out when asked."""
    status = row["status"]
    line = f"{case.name:<20} {case.expect:<10} {status:<15}"
    if "seconds" in row:
        line += f" {row['seconds']:7.2f} s"
    if row.get("ms_per_s") is not None:
        line += f" {row['ms_per_s']:8.1f} ms/s  cost {row['cost']:.2f}"
    if "reference_status" in row:
        line += f"  ref {row['reference_status']}" + (
            f" {row['reference_ratio'] * 100:+.1f}%" if "reference_ratio" in row else ""
        )
    problem = None
    if row.get("errors"):
        line += f"  INVALID PLAN: {row['errors'][0]}"
        problem = "invalid-plan"
    elif row.get("reference_errors"):
        line += f"  INVALID REFERENCE PLAN: {row['reference_errors'][0]}"
        problem = "invalid-reference-plan"
    elif status in ("crash", "timeout"):
        line += f"  {status.upper()}: {row['message']}"
        problem = status
    elif row.get("reference_status") in ("crash", "timeout"):
        line += f"  REFERENCE {row['reference_status'].upper()}: {row['reference_message']}"
        problem = f"reference-{row['reference_status']}"
    elif case.expect == "invalid" and not row["right"]:
        line += f"  WRONG: wanted invalid_problem at {case.path}, got {status} {row.get('path')!r}"
        problem = "wrong"
    print(line, flush=True)
    if problem and args.found:
        _write_found(args.found, case, row, problem)


def one_core_restart(command, environ):
    """The command line (the interpreter's own, as in sys.orig_argv: options and wrappers such as
    ``-m cProfile`` kept) and environment to start the bench again with numpy's BLAS held to one
    thread, or None where it already is. The targets are for one core: BLAS (the visibility heuristic's
    products) would otherwise run a second thread on the other core, and its pool is fixed once numpy
    is imported."""
    if all(environ.get(name) == value for name, value in ONE_THREAD.items()):
        return None
    return [sys.executable, *command[1:]], {**environ, **ONE_THREAD}


if __name__ == "__main__":
    if restart := one_core_restart(sys.orig_argv, os.environ):
        os.execve(sys.executable, *restart)
    sys.exit(main())
