# SPDX-License-Identifier: GPL-3.0-or-later
"""What the last plan and the last bake report say, in the words the panel and the operators use.

``last_plan`` and ``last_report`` stay JSON strings (the scripting contract); whenever one is set, by an
operator or a script, its update fills a typed summary once, so that no redraw parses JSON.
"""

import json

ROOT_SNAP_DEGREES = 30.0  # a turn of the whole character this large between two frames reads as a snap
POP_LIMIT = 1.2  # a joint stepping further than this times the clips' own largest step pops
REPORT_LINES = (  # figure, how to show it, whether it is bad at all
    ("pose_pop_ratio", "Pose pop {:.2f}x the clips' own", lambda v: v > POP_LIMIT),
    ("rotation_flips", "Rotation flips {:d}", lambda v: v > 0),
    ("foot_float_max_m", "Foot float {:.3f} m", lambda v: v > 0.02),
    ("leg_overstretch_frames", "Overstretched legs {:d} frames", lambda v: v > 0),
    ("route_offset_max_m", "Root {:.2f} m from the route at most", lambda v: False),
    ("root_turn_max_deg", "Root turn {:.0f} deg in one frame", lambda v: v > ROOT_SNAP_DEGREES),
)


BLEND_SECONDS = 0.15  # shorter blends pop: a foot covers its clips' offset (often 20-40 cm) in too few frames


def blend_hint(frames, fps):
    """What to say of Blend Frames too short in time at this frame rate (it counts frames), or None."""
    if frames <= 0 or fps <= 0 or frames / fps >= BLEND_SECONDS:
        return None
    better = max(frames + 1, round(0.25 * fps))
    return f"Blend Frames {frames} is {frames / fps:.2f} s at {fps:g} fps; transitions blend better over {better}"


def _parsed(text):
    try:
        data = json.loads(text) if text else {}
    except ValueError:
        return None
    return data if isinstance(data, dict) else None


def fill_plan(summary, text):
    """Write what a ``motion-planner-plan/1`` string says into a plan summary."""
    plan = _parsed(text)
    if plan is None:
        summary.status, summary.message = "unreadable", "the last plan is not plan JSON; plan again"
        return
    stats = plan.get("stats") or {}
    summary.status = plan.get("status") or ""
    summary.message = plan.get("message") or ""
    summary.cost = plan.get("cost") or 0.0
    summary.duration = plan.get("duration") or 0.0
    summary.expansions = stats.get("expansions") or 0
    summary.seconds = stats.get("seconds") or 0.0
    summary.bound = stats.get("bound") or 0.0
    summary.waypoints_passed = len(plan.get("waypoints_passed") or ())


def bound_text(summary):
    """How close to the cheapest plan a found plan is proven to be ("" where the plan says nothing)."""
    if summary.status != "found" or summary.bound <= 0.0:
        return ""
    if summary.bound <= 1.0005:
        return "the cheapest plan on the lattice"
    return f"within {100 * (summary.bound - 1):.1f}% of the cheapest plan"


def plan_text(summary):
    """The plan in one line, for the operator's message."""
    text = (
        f"{summary.status}: {summary.message} - cost {summary.cost:.2f}, {summary.duration:.2f} s of motion, "
        f"{summary.expansions} expansions in {summary.seconds * 1000:.0f} ms"
    )
    bound = bound_text(summary)
    return f"{text} ({bound})" if bound else text


def plan_lines(summary):
    """The plan as the panel shows it: (text, icon) rows, the message wrapped."""
    if not summary.status:
        return [("Plan again to see its summary", 'INFO')]  # a plan saved before summaries were kept
    found = summary.status == "found"
    rows = [(summary.status.replace("_", " ").title() or "?", 'CHECKMARK' if found else 'ERROR')]
    rows += [(line, 'NONE') for line in wrap(summary.message, 40)]
    if found:
        rows.append((f"Cost {summary.cost:.2f}, {summary.duration:.2f} s of motion", 'NONE'))
        if summary.waypoints_passed:
            rows.append((f"Passed {summary.waypoints_passed} waypoints in order", 'NONE'))
        bound = bound_text(summary)
        if bound:
            rows.append((bound[0].upper() + bound[1:], 'NONE'))
    rows.append((f"{summary.expansions} expansions in {summary.seconds * 1000:.0f} ms", 'NONE'))
    return rows


def fill_report(summary, text):
    """Write what a bake's quality report string says into a report summary."""
    report = _parsed(text)
    summary.valid = bool(report) and "strips" in report
    if not summary.valid:
        return
    summary.strips = report["strips"]
    summary.frames = report["frames"]
    summary.deviation_m = report["plan_deviation_max_m"]
    clearance = report.get("min_clearance_m")
    summary.has_clearance = clearance is not None
    summary.clearance_m = clearance if clearance is not None else 0.0
    summary.foot_skate = report["foot_skate_ratio"]
    summary.clip_skate = report["clip_skate_ratio"]
    summary.worst = "\n".join(report_worst(report))


def report_text(summary):
    """The bake in one line, for the operator's message."""
    clearance = f"{summary.clearance_m:.3f} m" if summary.has_clearance else "(no obstacles)"
    return (
        f"Baked {summary.strips} strips over {summary.frames} frames: deviation "
        f"{summary.deviation_m * 1000:.2f} mm, clearance {clearance}, "
        f"foot skate {summary.foot_skate:.3f} (clips alone {summary.clip_skate:.3f})"
    )


def report_lines(summary):
    """The bake report as the panel shows it, one row each."""
    clearance = f"{summary.clearance_m:.3f} m" if summary.has_clearance else "(no obstacles)"
    return [
        f"Baked {summary.strips} strips, {summary.frames} frames",
        f"Deviation {summary.deviation_m * 1000:.2f} mm",
        ("! " if summary.has_clearance and summary.clearance_m < 0 else "") + f"Clearance {clearance}",
        f"Foot skate {summary.foot_skate:.3f} (clips alone {summary.clip_skate:.3f})",
        *(line for line in summary.worst.split("\n") if line),
    ]


def report_worst(report):
    """Lines for the transition figures of a bake report, each with the strip where it is worst."""
    lines = []
    strips = report.get("per_strip", [])
    for key, text, bad in REPORT_LINES:
        if key not in report:
            continue  # a report from before these figures
        line = text.format(report[key])
        worst = max(range(len(strips)), key=lambda i: strips[i].get(key, 0), default=None)
        if worst is not None and strips[worst].get(key, 0) > 0:
            line += f", worst in strip {worst} ({strips[worst]['motion']})"
        lines.append(("! " if bad(report[key]) else "") + line)
    return lines


def wrap(text, width):
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return lines + ([line] if line else [])


def fill_crowd_plan(status, text):
    """Write what a ``motion-planner-crowd-plan/1`` string says into the crowd status; a new plan also
    clears the figures of the last crowd bake, which was of the plan before."""
    plan = _parsed(text) or {}
    entries = plan.get("characters") or []
    status.plan_status = plan.get("status") or ("unreadable" if text and not plan else "")
    status.plan_message = plan.get("message") or ""
    status.characters = len(entries)
    status.found = sum(e.get("status") == "found" for e in entries)
    status.plan_seconds = (plan.get("stats") or {}).get("seconds") or 0.0
    status.check = ""
    fill_crowd_report(status, "")


def fill_crowd_report(status, text):
    """Write what a crowd bake's report string says into the crowd status."""
    report = _parsed(text) or {}
    gap = report.get("min_separation_m")
    status.baked = len(report.get("characters") or [])
    status.min_separation = gap if gap is not None else 0.0
    status.worst_deviation = report.get("plan_deviation_max_m") or 0.0
    status.failed = "; ".join(f"{s['name']} ({s['status']}: {s['message']})" for s in report.get("not_baked") or [])
