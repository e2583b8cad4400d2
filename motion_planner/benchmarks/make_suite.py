"""Writes the benchmark problems next to this file: ``python -m motion_planner.benchmarks.make_suite``.

The JSON files are committed; this script documents how they were made and remakes them.
"""

import json
import math
import random
from pathlib import Path

from ..examples import box, pingpong_track, problem

HERE = Path(__file__).resolve().parent


def suite():
    problems = {}
    problems["01_open_field"] = problem(
        (0, 0), (16, 7), [box("crate", 5, 2, 1, 1), box("shed", 10, 5, 2, 1.5), box("rock", 12, 1, 1.2, 1.2)]
    )
    problems["02_wall_in_front"] = problem((0, 0), (6, 0), [box("wall", 0.8, 0, 0.2, 4.0, height=2.0)])
    problems["03_slalom"] = problem(
        (0, 0),
        (18, 0),
        [box(f"gate{i}", 3 + 3 * i, 1.2 if i % 2 else -1.2, 0.3, 3.6, height=2.0) for i in range(5)],
        bounds=(-2, -4, 21, 4),
    )
    problems["04_hurdles"] = problem(
        (0, 0),
        (18, 0),
        [box(f"hurdle{i}", 5 + 5 * i, 0, 0.2, 3.0, height=0.4) for i in range(3)],
        bounds=(-2, -1.5, 21, 1.5),
    )
    problems["05_carts"] = problem(
        (0, 0),
        (14, 0),
        [
            box("cart1", 4, 0, 1.5, 1.0, track=pingpong_track(4, -4, 0, 8, 4.0)),
            box("cart2", 8, 0, 1.5, 1.0, track=pingpong_track(8, 4, 0, -8, 5.0)),
            box("cart3", 11, 0, 1.5, 1.0, track=pingpong_track(11, -4, 0, 8, 3.0, phase=0.5)),
        ],
        bounds=(-2, -5, 16, 5),
    )
    problems["06_u_trap"] = problem(
        (0, 0),
        (10, 0),
        [
            box("back", 6, 0, 0.3, 6, height=2.0),
            box("top", 4, 3, 4, 0.3, height=2.0),
            box("bottom", 4, -3, 4, 0.3, height=2.0),
        ],
    )
    maze = [
        box("w1", 4, -2, 0.3, 8, height=2.0),
        box("w2", 8, 2, 0.3, 8, height=2.0),
        box("w3", 12, -2, 0.3, 8, height=2.0),
        box("w4", 16, 2, 0.3, 8, height=2.0),
        box("top", 10, 6.15, 24, 0.3, height=2.0),
        box("bottom", 10, -6.15, 24, 0.3, height=2.0),
    ]
    problems["07_maze"] = problem((0, 0), (19, 0), maze, bounds=(-2, -6, 22, 6))
    rng = random.Random(7)
    boxes = []
    while len(boxes) < 60:
        x, y = rng.uniform(-17, 17), rng.uniform(-17, 17)
        if math.hypot(x + 18, y + 18) < 3 or math.hypot(x - 18, y - 18) < 3:
            continue
        boxes.append(
            box(
                f"box{len(boxes)}",
                round(x, 2),
                round(y, 2),
                round(rng.uniform(0.5, 2.0), 2),
                round(rng.uniform(0.5, 2.0), 2),
                height=rng.choice([0.3, 0.45, 1.0, 2.0]),
                angle=round(rng.uniform(0, 90), 1),
            )
        )
    problems["08_field_40m"] = problem((-18, -18), (18, 18), boxes, heading=45.0, bounds=(-20, -20, 20, 20))
    problems["09_doorway"] = problem(
        (0, 0),
        (8, 3),
        [box("wall_left", 5, -3.6, 0.3, 6.0, height=2.5), box("wall_right", 5, 4.6, 0.3, 6.0, height=2.5)],
        bounds=(-2, -6, 12, 7),
    )
    gate_track = {
        "times": [0, 2.5, 3.5, 6.5, 7.5, 10.0],
        "centers": [[6, 0], [6, 0], [6, 2.2], [6, 2.2], [6, 0], [6, 0]],
        "angles": [0] * 6,
        "cycle": True,
    }
    problems["10_sliding_gate"] = problem(
        (0, 0),
        (10, 0),
        [
            box("wall_top", 6, 3.1, 0.3, 3.8, height=2.5),
            box("wall_bottom", 6, -3.1, 0.3, 3.8, height=2.5),
            box("gate", 6, 0, 0.3, 2.4, height=2.5, track=gate_track),
        ],
        bounds=(-2, -5, 13, 5),
    )
    problems["11_spread_turns"] = problem(
        (0, 0), (-5, 5), [box("pillar", -2, 2.5, 1, 1, height=2.0)], motion="walk", heading=0.0
    )
    problems["12_arrive_at_rest"] = problem(
        (0, 0), (9, -4), [box("bench", 5, -2, 2, 0.6, height=0.5)], goal_motions=["idle"], goal_heading=-90.0
    )
    return problems


def main():
    for name, data in suite().items():
        (HERE / f"{name}.json").write_text(json.dumps(data, indent=1) + "\n")
        print(HERE / f"{name}.json")


if __name__ == "__main__":
    main()
