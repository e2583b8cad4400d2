# SPDX-License-Identifier: GPL-3.0-or-later
"""The problem the last plan was made for, kept beside it (``last_plan_problem``), and what of it the
scene has changed since: a bake plays the plan only for the scene it was made for.

The kept problem is the ``motion-planner-problem/1`` dict that scene.reading builds, each motion's
entry (its root curves are long) replaced by a digest. Numbers compare within a tenth of a millimetre
or of a ten-thousandth of a degree, so that reading the same scene again (after a bake: from the transform
kept before it) is the same problem.
"""

import hashlib
import json
import math

TOLERANCE = 1e-4  # metres and degrees: far below anything a user moves, far above float rounding


def _digest(entry):
    return hashlib.sha256(json.dumps(entry, sort_keys=True).encode()).hexdigest()


def fingerprint(data):
    """The text kept with a plan made for the problem ``data`` (a scene.reading dict)."""
    kept = {key: value for key, value in data.items() if key != "motions"}
    kept["motions"] = {m["name"]: _digest(m) for m in data["motions"]}
    return json.dumps(kept)


def _same(a, b):
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        if isinstance(a, dict) and isinstance(b, dict):
            return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
        return a == b
    return math.isclose(a, b, rel_tol=TOLERANCE, abs_tol=TOLERANCE)


def _by_name(old, new, what, changed="changed"):
    """What was added, removed or changed among named entries ({name: entry} each)."""
    out = [f"{what} \"{name}\" was added" for name in new if name not in old]
    out += [f"{what} \"{name}\" was removed" for name in old if name not in new]
    out += [f"{what} \"{name}\" {changed}" for name in old if name in new and not _same(old[name], new[name])]
    return out


def _moved(old, new, who):
    """How ``who`` (a character or goal entry) moved or turned, if it did."""
    out = []
    distance = math.dist(old["position"], new["position"])
    if distance > TOLERANCE:
        out.append(f"{who} moved {distance:.2f} m")
    headings = old.get("heading"), new.get("heading")
    if (
        None not in headings and abs((headings[0] - headings[1] + 180.0) % 360.0 - 180.0) > TOLERANCE
    ):  # one of them None: the goal's settings changed
        out.append(f"{who} turned")
    return out


def _common_span(a, b):
    """Cut two tracks of a moving obstacle that does not loop to the times both have: it is sampled over
    the horizon (a planner setting), so another horizon gives a longer or shorter track of the same motion."""
    if not a or not b or a.get("cycle") or b.get("cycle"):
        return
    count = min(len(a["times"]), len(b["times"]))
    for track in (a, b):
        for key in ("times", "centers", "angles"):
            track[key] = track[key][:count]


def changes(saved, data):
    """What differs between the kept text ``saved`` (from :func:`fingerprint`) and the problem ``data``
    read from the scene now, in words, the character first: [] when nothing does. The planner's settings
    (time limit, weights) are left out: a plan found under others still fits the scene."""
    old, new = json.loads(saved), json.loads(fingerprint(data))
    out = _moved(old["character"], new["character"], "the character")
    if not _same(old["character"]["radius"], new["character"]["radius"]):
        out.append("the character's radius changed")
    if old["character"]["motion"] != new["character"]["motion"]:
        out.append("the start motion changed")
    out += _moved(old["goal"], new["goal"], "the goal")
    rest = ("radius", "heading_tolerance", "motions")
    if not all(_same(old["goal"].get(k), new["goal"].get(k)) for k in rest) or (
        (old["goal"].get("heading") is None) != (new["goal"].get("heading") is None)
    ):
        out.append("the goal's settings changed")
    obstacles = ({o["name"]: o for o in old["obstacles"]}, {o["name"]: o for o in new["obstacles"]})
    for name in obstacles[0].keys() & obstacles[1].keys():
        _common_span(obstacles[0][name].get("track"), obstacles[1][name].get("track"))
    out += _by_name(*obstacles, "obstacle", "moved or changed")
    out += _by_name(old["motions"], new["motions"], "motion")
    if not _same(old["transitions"], new["transitions"]):
        out.append("the behaviour graph changed")
    if not _same(old.get("bounds"), new.get("bounds")):
        out.append("the bounds changed")
    known = {"format", "character", "goal", "obstacles", "motions", "transitions", "settings", "bounds"}
    others = sorted((old.keys() | new.keys()) - known)
    if any(not _same(old.get(k), new.get(k)) for k in others):
        out.append("the route changed")
    return out
