"""A top view of a problem and its plan as SVG: obstacles shaded by height, moving ones with their
tracks, the path coloured by motion with a mark at each state, start and goal."""

import math
from xml.sax.saxutils import escape

import numpy as np

from . import trajectory

PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"]


def _extent(problem, plan, explored):
    points = [problem.start_position, problem.goal_position] + [w.position for w in problem.waypoints]
    if problem.corridor is not None:
        points += (problem.corridor.points + problem.corridor.half_width).tolist()
        points += (problem.corridor.points - problem.corridor.half_width).tolist()
    for o in problem.obstacles:
        r = math.hypot(*o.size) / 2
        centers = o.track.centers.tolist() if o.track is not None else [o.center]
        points += [(cx + dx, cy + dy) for cx, cy in centers for dx in (-r, r) for dy in (-r, r)]
    for segment in (plan or {}).get("segments") or []:
        points.append(segment["position"])
    if plan and plan.get("end"):
        points.append(plan["end"]["position"])
    if explored is not None and len(explored):
        points += np.asarray(explored)[:, :2].tolist()
    if problem.bounds is not None:
        points += [problem.bounds[:2], problem.bounds[2:]]
    pts = np.asarray(points, float)
    lo, hi = pts.min(axis=0) - 1.0, pts.max(axis=0) + 1.0
    return lo, hi


def _route(problem, px, scale):
    """The corridor as a band (its half width either side of the polyline) and the waypoints, numbered."""
    out = []
    corridor = problem.corridor
    if corridor is not None:
        line = " ".join("{:.1f},{:.1f}".format(*px(x, y)) for x, y in corridor.points)
        out.append(
            f'<polyline points="{line}" fill="none" stroke="#f1c40f" stroke-opacity="0.35" '
            f'stroke-width="{2 * corridor.half_width * scale:.1f}" stroke-linecap="round" stroke-linejoin="round">'
            f'<title>corridor, half width {corridor.half_width:g} m</title></polyline>'
        )
        out.append(f'<polyline points="{line}" fill="none" stroke="#b7950b" stroke-dasharray="5 4" stroke-width="1"/>')
    for i, w in enumerate(problem.waypoints):
        cx, cy = px(*w.position)
        out.append(
            f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{w.radius * scale:.1f}" fill="#e67e22" fill-opacity="0.25" '
            f'stroke="#d35400"><title>waypoint {i}{" " + escape(w.name) if w.name else ""}</title></circle>'
        )
        out.append(
            f'<text x="{cx:.1f}" y="{cy + 4:.1f}" text-anchor="middle" font-family="sans-serif" font-size="11" '
            f'fill="#873600">{i + 1}</text>'
        )
    return out


def render_svg(problem, plan=None, explored=None, pixels_per_metre=30.0):
    """The picture as SVG text; ``explored`` is an optional (n, 2) array of state positions."""
    lo, hi = _extent(problem, plan, explored)
    scale = pixels_per_metre
    width, height = (hi - lo) * scale

    def px(x, y):
        return (x - lo[0]) * scale, (hi[1] - y) * scale  # SVG y runs down; the ground's y runs up

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
        f'viewBox="0 0 {width:.1f} {height:.1f}">',
        '<rect width="100%" height="100%" fill="#fafafa"/>',
    ]
    if problem.bounds is not None:
        x0, y0 = px(problem.bounds[0], problem.bounds[3])
        x1, y1 = px(problem.bounds[2], problem.bounds[1])
        out.append(
            f'<rect x="{x0:.1f}" y="{y0:.1f}" width="{x1 - x0:.1f}" height="{y1 - y0:.1f}" fill="none" '
            'stroke="#999" stroke-dasharray="6 4"/>'
        )
    out += _route(problem, px, scale)
    max_height = max([o.height for o in problem.obstacles] + [1.0])
    for o in problem.obstacles:
        shade = int(200 - 150 * min(1.0, o.height / max_height))
        fill = f"rgb({shade},{shade},{shade})"
        if o.track is not None:
            track = " ".join("{:.1f},{:.1f}".format(*px(cx, cy)) for cx, cy in o.track.centers)
            out.append(f'<polyline points="{track}" fill="none" stroke="#e67e22" stroke-dasharray="4 3"/>')
        hx, hy = o.size[0] / 2, o.size[1] / 2
        xs, ys = np.array([-hx, hx, hx, -hx]), np.array([-hy, -hy, hy, hy])
        rx, ry = trajectory.rotate(xs, ys, o.angle)
        corners = " ".join("{:.1f},{:.1f}".format(*px(o.center[0] + a, o.center[1] + b)) for a, b in zip(rx, ry))
        stroke = "#e67e22" if o.track is not None else "#333"
        out.append(
            f'<polygon points="{corners}" fill="{fill}" stroke="{stroke}" fill-opacity="0.85">'
            f'<title>{escape(o.name)} (height {o.height:g} m)</title></polygon>'
        )
    if explored is not None:
        for x, y in np.asarray(explored)[:, :2]:
            cx, cy = px(x, y)
            out.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="1.2" fill="#bbb"/>')
    gx, gy = px(*problem.goal_position)
    out.append(
        f'<circle cx="{gx:.1f}" cy="{gy:.1f}" r="{problem.goal_radius * scale:.1f}" fill="#2ecc71" '
        'fill-opacity="0.3" stroke="#27ae60"><title>goal</title></circle>'
    )
    motions = {m.name: m for m in problem.motions}
    colours = {m.name: PALETTE[i % len(PALETTE)] for i, m in enumerate(problem.motions)}
    for segment in (plan or {}).get("segments") or []:
        motion = motions.get(segment["motion"])
        if motion is None:
            continue
        tau = np.linspace(0.0, motion.duration, 25)
        wx, wy, _ = trajectory.world_path(motion, segment["turn"], segment["position"], segment["heading"], tau)
        line = " ".join("{:.1f},{:.1f}".format(*px(a, b)) for a, b in zip(wx, wy))
        out.append(
            f'<polyline points="{line}" fill="none" stroke="{colours[motion.name]}" stroke-width="2.5">'
            f'<title>{escape(motion.name)} x{segment["speed"]:g} at {segment["start_time"]:.2f} s</title>'
            '</polyline>'
        )
        sx, sy = px(*segment["position"])
        out.append(f'<rect x="{sx - 3:.1f}" y="{sy - 3:.1f}" width="6" height="6" fill="#c0392b"/>')
    sx, sy = px(*problem.start_position)
    a = math.radians(problem.start_heading)
    ex, ey = px(problem.start_position[0] + 0.8 * math.cos(a), problem.start_position[1] + 0.8 * math.sin(a))
    out.append(
        f'<circle cx="{sx:.1f}" cy="{sy:.1f}" r="{problem.radius * scale:.1f}" fill="#3498db" '
        'fill-opacity="0.5" stroke="#2980b9"><title>start</title></circle>'
    )
    out.append(f'<line x1="{sx:.1f}" y1="{sy:.1f}" x2="{ex:.1f}" y2="{ey:.1f}" stroke="#2980b9" stroke-width="2"/>')
    legend_y = 16
    for name, colour in colours.items():
        out.append(
            f'<rect x="8" y="{legend_y - 9}" width="10" height="10" fill="{colour}"/>'
            f'<text x="22" y="{legend_y}" font-family="sans-serif" font-size="12">{escape(name)}</text>'
        )
        legend_y += 15
    if plan is not None:
        text = f"{plan.get('status')}: cost {plan.get('cost', 0):.2f}, {plan.get('duration', 0):.2f} s"
        out.append(f'<text x="8" y="{height - 8:.0f}" font-family="sans-serif" font-size="12">{escape(text)}</text>')
    out.append("</svg>")
    return "\n".join(out)
