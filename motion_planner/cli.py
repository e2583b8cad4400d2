"""Command line: ``python -m motion_planner plan|validate ...``.

Exit codes for ``plan``: 0 found, 3 no_path / budget / cancelled, 4 invalid problem, 2 usage error,
1 internal error. For ``validate``: 0 valid, 1 invalid, 2 usage. One human line goes to stderr.
"""

import argparse
import json
import sys
import time

from . import crowd
from .planner import Planner, invalid_plan
from .problem import ProblemError, load_problem
from .route import check_route
from .svg import render_svg
from .validate import check_plan

EXIT_FOUND, EXIT_INTERNAL, EXIT_USAGE, EXIT_NOT_FOUND, EXIT_INVALID = 0, 1, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _write_json(path: str, data: dict) -> None:
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(data, handle, indent=1)
        handle.write("\n")


def _read_crowd(path: str) -> dict | None:
    """The decoded file when it is a crowd (``format`` says so), else None (a problem, or unreadable:
    the single-problem path reports that)."""
    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
    except (OSError, ValueError):
        return None
    return data if crowd.is_crowd(data) else None


def _plan_crowd(args: argparse.Namespace, data: dict) -> int:
    try:
        status, line = crowd.cli_plan(data, args.output, _write_json, workers=args.workers)
    except OSError as error:
        print(f"error: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return EXIT_USAGE
    if args.svg:
        line += " (no SVG for crowds)"
    print(line, file=sys.stderr)
    return EXIT_FOUND if status == "found" else EXIT_INVALID if status == "invalid_problem" else EXIT_NOT_FOUND


def _workers(text: str) -> int:
    try:
        count = int(text)
    except ValueError:
        count = -1
    if count < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number of processes, 0 or more (got {text!r})")
    return count


def _plan(args: argparse.Namespace) -> int:
    data = _read_crowd(args.problem)
    if data is not None:
        return _plan_crowd(args, data)
    clock = time.perf_counter()
    problem = None
    try:
        problem = load_problem(args.problem)
        planner = Planner(problem)
        result = planner.run()
    except ProblemError as error:
        result = invalid_plan(error, time.perf_counter() - clock)
    except OSError as error:
        print(f"error: cannot read {args.problem}: {error.strerror}", file=sys.stderr)
        return EXIT_USAGE
    try:
        _write_json(args.output, result)
        if args.svg and problem is not None:
            explored = None
            if args.explored and result["status"] != "invalid_problem":
                explored = list(
                    zip(
                        planner.states.x[: planner.states.count].tolist(),
                        planner.states.y[: planner.states.count].tolist(),
                    )
                )
            with open(args.svg, "w", encoding="utf-8") as handle:
                handle.write(render_svg(problem, result, explored))
    except OSError as error:
        print(f"error: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return EXIT_USAGE
    status = result["status"]
    if status == "found":
        stats = result["stats"]
        print(
            f"found: {result['message']}, cost {result['cost']:.3f}, {result['duration']:.2f} s of motion, "
            f"{stats['expansions']} expansions in {stats['seconds'] * 1000:.1f} ms",
            file=sys.stderr,
        )
        return EXIT_FOUND
    print(f"{status}: {result['message']}", file=sys.stderr)
    return EXIT_INVALID if status == "invalid_problem" else EXIT_NOT_FOUND


def _validate(args: argparse.Namespace) -> int:
    data = _read_crowd(args.problem)
    if data is not None:
        return _validate_crowd(args, data)
    try:
        problem = load_problem(args.problem)
        check_route(problem)  # route input no plan satisfies, as ``plan`` refuses it
    except ProblemError as error:
        print(f"invalid problem: {error}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:
        print(f"error: cannot read {args.problem}: {error.strerror}", file=sys.stderr)
        return EXIT_USAGE
    try:
        with open(args.plan, encoding="utf-8") as handle:
            plan = json.load(handle)
    except (OSError, json.JSONDecodeError) as error:
        print(f"error: cannot read the plan {args.plan}: {error}", file=sys.stderr)
        return EXIT_USAGE
    errors = check_plan(problem, plan)
    if errors:
        for line in errors:
            print(line)
        print(f"invalid: {len(errors)} problem(s), the first: {errors[0]}", file=sys.stderr)
        return 1
    print(f"valid: {len(plan.get('segments') or [])} segments, cost {plan['cost']:.3f}", file=sys.stderr)
    return 0


def _validate_crowd(args: argparse.Namespace, data: dict) -> int:
    try:
        with open(args.plan, encoding="utf-8") as handle:
            plan = json.load(handle)
    except (OSError, json.JSONDecodeError) as error:
        print(f"error: cannot read the plan {args.plan}: {error}", file=sys.stderr)
        return EXIT_USAGE
    try:
        errors = crowd.cli_validate(data, plan)
    except ProblemError as error:
        print(f"invalid crowd: {error}", file=sys.stderr)
        return EXIT_USAGE
    if errors:
        for line in errors:
            print(line)
        print(f"invalid: {len(errors)} problem(s), the first: {errors[0]}", file=sys.stderr)
        return 1
    print(f"valid: {len(plan.get('characters') or [])} characters, none touching another", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _Parser(prog="python -m motion_planner", description="Behaviour planning for character animation.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    plan = commands.add_parser("plan", help="plan a problem file and write the plan file")
    plan.add_argument("problem", help="motion-planner-problem/1 JSON")
    plan.add_argument("-o", "--output", required=True, help="where to write the motion-planner-plan/1 JSON")
    plan.add_argument("--svg", help="also draw the problem and plan as SVG")
    plan.add_argument("--explored", action="store_true", help="draw every generated state in the SVG")
    plan.add_argument(
        "--workers",
        type=_workers,
        default="1",
        metavar="N",
        help="crowds: plan characters ahead on N processes (0: one per core, at most 8); "
        "default 1, one process, the same plans every run",
    )
    check = commands.add_parser("validate", help="check a plan against its problem")
    check.add_argument("problem")
    check.add_argument("plan")
    args = parser.parse_args(argv)
    try:
        return _plan(args) if args.command == "plan" else _validate(args)
    except Exception as error:  # the promise is an exit code, not a traceback
        print(f"internal error: {type(error).__name__}: {error}", file=sys.stderr)
        return EXIT_INTERNAL
