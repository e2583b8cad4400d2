"""The README's first command (``make demo``): the main job on the built-in examples.

Today this plans the shipped example problems with the planning core, checks every plan with the
outside checker and draws each one as SVG into demo_output/. The Blender half of the demo (the
built-in character in an example scene: plan, bake, export .glb/.fbx, render) is not built yet; this
script says so at the end rather than pretending.
"""

import json
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT))

from motion_planner import check_plan, load_problem, plan  # noqa: E402
from motion_planner.bench import suite_files  # noqa: E402
from motion_planner.svg import render_svg  # noqa: E402

DEMO_PROBLEMS = ("02_wall_in_front", "04_hurdles", "10_sliding_gate", "12_arrive_at_rest")


def main():
    out = REPO_ROOT / "demo_output"
    out.mkdir(exist_ok=True)
    clock = time.perf_counter()
    failures = 0
    for path in suite_files():
        if path.stem not in DEMO_PROBLEMS:
            continue
        problem = load_problem(path)
        result = plan(problem)
        errors = check_plan(problem, result) if result["status"] == "found" else [result["message"]]
        failures += bool(errors)
        (out / f"{path.stem}.plan.json").write_text(json.dumps(result, indent=1))
        (out / f"{path.stem}.svg").write_text(render_svg(problem, result))
        motions = " ".join(s["motion"] for s in result["segments"])
        print(f"{path.stem:<20} {result['status']:<8} cost {result['cost']:6.2f}  {result['duration']:5.1f} s  "
              f"planned in {result['stats']['seconds'] * 1000:6.1f} ms  {'valid' if not errors else errors[0]}")
        print(f"{'':<20} {motions}")
    print(f"\nwrote plans and SVG pictures to {out} in {time.perf_counter() - clock:.1f} s")
    print("note: the Blender part of the demo (built-in character, bake, export, render) is not built yet.")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
