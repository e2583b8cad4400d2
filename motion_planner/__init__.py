"""The planning core: behaviour planning for character animation, with no Blender dependency.

Reads ``motion-planner-problem/1`` and writes ``motion-planner-plan/1`` (shared/spec/formats.md).
"""

from .planner import PLAN_FORMAT, Planner, plan
from .problem import PROBLEM_FORMAT, Problem, ProblemError, load_problem, parse_problem, parse_problem_text
from .validate import check_plan

__all__ = [
    "PLAN_FORMAT",
    "PROBLEM_FORMAT",
    "Planner",
    "Problem",
    "ProblemError",
    "check_plan",
    "load_problem",
    "parse_problem",
    "parse_problem_text",
    "plan",
]
