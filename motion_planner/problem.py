"""Reading and checking ``motion-planner-problem/1`` (see shared/spec/formats.md).

Every check names the JSON path of the offending field, so that a user can fix the problem file or
the scene it came from.
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

PROBLEM_FORMAT = "motion-planner-problem/1"
TURN_MODES = ("start", "spread")
TURN_SLACK = 1e-9


class ProblemError(ValueError):
    """A problem that cannot be planned; ``path`` is the JSON path of the bad field."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path
        self.detail = message


@dataclass
class RootPath:
    times: np.ndarray
    forward: np.ndarray
    left: np.ndarray
    turn: np.ndarray


@dataclass
class Motion:
    name: str
    duration: float
    cost: float
    root: RootPath
    speeds: list[float]
    turns: list[float]  # the distinct extra turns T the planner may choose, in the order the range gives them
    turn_range: tuple[float, float, float]
    turn_mode: str = "start"
    airborne: tuple[float, float] | None = None
    clearance: float = 0.0


@dataclass
class Track:
    times: np.ndarray
    centers: np.ndarray  # (n, 2)
    angles: np.ndarray  # degrees, unwrapped
    cycle: bool


@dataclass
class Obstacle:
    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    angle: float
    height: float
    track: Track | None = None


@dataclass
class Waypoint:
    position: tuple[float, float]
    radius: float
    name: str | None = None  # optional, beyond the contract: what the scene calls it (an empty's name)


@dataclass
class Corridor:
    points: np.ndarray  # (n, 2), n >= 2
    half_width: float


@dataclass
class Settings:
    time_limit: float = 10.0
    max_expansions: int = 1_000_000
    weight: float = 1.0
    time_weight: float = 0.0
    horizon: float = 120.0
    # Optional, beyond the contract: the duplicate-detection lattice.
    position_resolution: float = 0.35
    heading_resolution: float = 15.0
    time_resolution: float = 0.25


@dataclass
class Problem:
    start_position: tuple[float, float]
    start_heading: float
    radius: float
    start_motion: str | None  # None = any first motion
    goal_position: tuple[float, float]
    goal_radius: float
    goal_heading: float | None  # None = any
    goal_heading_tolerance: float
    goal_motions: list[str] | None  # None = any
    bounds: tuple[float, float, float, float] | None  # None or (xmin, ymin, xmax, ymax)
    motions: list[Motion]
    transitions: dict[tuple[str, str], float]  # (from, to) -> cost
    obstacles: list[Obstacle]
    settings: Settings = field(default_factory=Settings)
    waypoints: list[Waypoint] = field(default_factory=list)  # Waypoint, to be passed in order before the goal
    corridor: Corridor | None = None


# --- small typed readers -------------------------------------------------------------------------


def _get(obj, key, path, default=..., kind=dict):
    if not isinstance(obj, kind):
        raise ProblemError(path, f"expected an object, got {type(obj).__name__}")
    if key not in obj:
        if default is ...:
            raise ProblemError(f"{path}.{key}" if path else key, "is missing")
        return default
    return obj[key]


def _number(value, path, *, minimum=None, exclusive=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(path, f"expected a number, got {json.dumps(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise ProblemError(path, "must be a finite number (got NaN or infinity)")
    if minimum is not None:
        if exclusive and value <= minimum:
            raise ProblemError(path, f"must be greater than {minimum:g} (got {value:g})")
        if not exclusive and value < minimum:
            raise ProblemError(path, f"must be at least {minimum:g} (got {value:g})")
    if integer:
        if value != int(value):
            raise ProblemError(path, f"must be a whole number (got {value:g})")
        return int(value)
    return value


def _vector(value, path, length):
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ProblemError(path, f"expected a list of {length} numbers")
    return tuple(_number(v, f"{path}[{i}]") for i, v in enumerate(value))


def _number_list(value, path, *, minimum=None, exclusive=False, min_length=1):
    if not isinstance(value, (list, tuple)) or len(value) < min_length:
        raise ProblemError(path, f"expected a list of at least {min_length} number(s)")
    return [_number(v, f"{path}[{i}]", minimum=minimum, exclusive=exclusive) for i, v in enumerate(value)]


def _string(value, path):
    if not isinstance(value, str) or not value:
        raise ProblemError(path, "expected a non-empty string")
    return value


# --- sections ------------------------------------------------------------------------------------


def turn_values(tmin, tmax, step, mode):
    """The turns a [min, max, step] range allows; for 'start' turns equal modulo 360 count once."""
    if step == 0:
        values = [tmin]
    else:
        count = int(math.floor((tmax - tmin) / step + TURN_SLACK)) + 1
        values = [tmin + i * step for i in range(count)]
    if mode == "start":
        seen, distinct = set(), []
        for value in values:
            key = round(value % 360.0, 9) % 360.0
            if key not in seen:
                seen.add(key)
                distinct.append(value)
        values = distinct
    return values


def _motion(raw, path):
    name = _string(_get(raw, "name", path), f"{path}.name")
    duration = _number(_get(raw, "duration", path), f"{path}.duration", minimum=0.0, exclusive=True)
    cost = _number(_get(raw, "cost", path), f"{path}.cost", minimum=0.0)
    root_raw = _get(raw, "root", path)
    rpath = f"{path}.root"
    times = _number_list(_get(root_raw, "times", rpath), f"{rpath}.times", min_length=2)
    columns = {}
    for key in ("forward", "left", "turn"):
        values = _number_list(_get(root_raw, key, rpath), f"{rpath}.{key}", min_length=2)
        if len(values) != len(times):
            raise ProblemError(f"{rpath}.{key}", f"has {len(values)} values but times has {len(times)}")
        columns[key] = np.asarray(values, dtype=float)
    times = np.asarray(times, dtype=float)
    slack = 1e-9 * max(1.0, duration)
    if abs(times[0]) > slack:
        raise ProblemError(f"{rpath}.times", f"must start at exactly 0 (starts at {times[0]:g})")
    if abs(times[-1] - duration) > slack:
        raise ProblemError(f"{rpath}.times", f"must end at exactly the duration {duration:g} (ends at {times[-1]:g})")
    if np.any(np.diff(times) <= 0):
        raise ProblemError(f"{rpath}.times", "must be strictly increasing")
    times[0], times[-1] = 0.0, duration

    speeds = _number_list(_get(raw, "speeds", path, [1.0]), f"{path}.speeds", minimum=0.0, exclusive=True)
    turn_mode = _get(raw, "turn_mode", path, "start")
    if turn_mode not in TURN_MODES:
        raise ProblemError(f"{path}.turn_mode", f"must be \"start\" or \"spread\" (got {json.dumps(turn_mode)})")
    turns_raw = _get(raw, "turns", path, [0.0, 0.0, 0.0])
    tmin, tmax, step = _vector(turns_raw, f"{path}.turns", 3)
    if step < 0:
        raise ProblemError(f"{path}.turns[2]", "the step must not be negative")
    if tmax < tmin:
        raise ProblemError(f"{path}.turns", f"max {tmax:g} is below min {tmin:g}")
    if step == 0 and tmax != tmin:
        raise ProblemError(f"{path}.turns[2]", "a step of 0 is only allowed when min equals max")

    airborne = _get(raw, "airborne", path, None)
    if airborne is not None:
        t0, t1 = _vector(airborne, f"{path}.airborne", 2)
        if not (0.0 <= t0 < t1 <= duration + slack):
            raise ProblemError(f"{path}.airborne", f"must satisfy 0 <= t0 < t1 <= duration (got [{t0:g}, {t1:g}])")
        airborne = (t0, min(t1, duration))
    clearance = _number(_get(raw, "clearance", path, 0.0), f"{path}.clearance", minimum=0.0)
    return Motion(
        name=name,
        duration=duration,
        cost=cost,
        root=RootPath(times, columns["forward"], columns["left"], columns["turn"]),
        speeds=speeds,
        turns=turn_values(tmin, tmax, step, turn_mode),
        turn_range=(tmin, tmax, step),
        turn_mode=turn_mode,
        airborne=airborne,
        clearance=clearance,
    )


def _track(raw, path):
    times = _number_list(_get(raw, "times", path), f"{path}.times")
    centers_raw = _get(raw, "centers", path)
    angles = _number_list(_get(raw, "angles", path), f"{path}.angles")
    if not isinstance(centers_raw, list) or len(centers_raw) != len(times):
        raise ProblemError(f"{path}.centers", f"expected {len(times)} [x, y] pairs, one per time")
    centers = [_vector(c, f"{path}.centers[{i}]", 2) for i, c in enumerate(centers_raw)]
    if len(angles) != len(times):
        raise ProblemError(f"{path}.angles", f"has {len(angles)} values but times has {len(times)}")
    if np.any(np.diff(times) <= 0):
        raise ProblemError(f"{path}.times", "must be strictly increasing")
    cycle = _get(raw, "cycle", path, False)
    if not isinstance(cycle, bool):
        raise ProblemError(f"{path}.cycle", "expected true or false")
    if cycle and len(times) < 2:
        raise ProblemError(f"{path}.cycle", "a cyclic track needs at least two samples")
    return Track(np.asarray(times, float), np.asarray(centers, float).reshape(-1, 2), np.asarray(angles, float), cycle)


def _obstacle(raw, path, index):
    name = _get(raw, "name", path, f"obstacle {index}")
    if not isinstance(name, str):
        raise ProblemError(f"{path}.name", "expected a string")
    center = _vector(_get(raw, "center", path), f"{path}.center", 2)
    size = _vector(_get(raw, "size", path), f"{path}.size", 2)
    for i, s in enumerate(size):
        if s <= 0:
            raise ProblemError(f"{path}.size[{i}]", f"must be greater than 0 (got {s:g})")
    angle = _number(_get(raw, "angle", path, 0.0), f"{path}.angle")
    height = _number(_get(raw, "height", path), f"{path}.height", minimum=0.0, exclusive=True)
    track = _get(raw, "track", path, None)
    if track is not None:
        track = _track(track, f"{path}.track")
    return Obstacle(name, center, size, angle, height, track)


def _waypoints(raw):
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise ProblemError("waypoints", "expected a list of {\"position\": [x, y], \"radius\": r}")
    out = []
    for i, item in enumerate(raw):
        path = f"waypoints[{i}]"
        position = _vector(_get(item, "position", path), f"{path}.position", 2)
        radius = _number(_get(item, "radius", path, 0.5), f"{path}.radius", minimum=0.0, exclusive=True)
        name = _get(item, "name", path, None)
        if name is not None and not isinstance(name, str):
            raise ProblemError(f"{path}.name", "expected a string")
        out.append(Waypoint(position, radius, name))
    return out


def _corridor(raw):
    if raw is None:
        return None
    points = _get(raw, "points", "corridor")
    if not isinstance(points, list) or len(points) < 2:
        raise ProblemError("corridor.points", "a corridor needs a polyline of at least 2 points")
    points = np.array([_vector(p, f"corridor.points[{i}]", 2) for i, p in enumerate(points)], float)
    if np.all(np.hypot(*(points - points[0]).T) < 1e-9):
        raise ProblemError("corridor.points", "all points of the polyline are the same: it has no length")
    half_width = _number(_get(raw, "half_width", "corridor"), "corridor.half_width", minimum=0.0)
    return Corridor(points, half_width)


def _settings(raw):
    if raw is None:
        return Settings()
    defaults = Settings()
    path = "settings"
    value = lambda key, **kw: _number(_get(raw, key, path, getattr(defaults, key)), f"{path}.{key}", **kw)  # noqa: E731
    settings = Settings(
        time_limit=value("time_limit", minimum=0.0, exclusive=True),
        max_expansions=value("max_expansions", minimum=1, integer=True),
        weight=value("weight", minimum=1.0),
        time_weight=value("time_weight", minimum=0.0),
        horizon=value("horizon", minimum=0.0, exclusive=True),
        position_resolution=value("position_resolution", minimum=0.0, exclusive=True),
        heading_resolution=value("heading_resolution", minimum=0.0, exclusive=True),
        time_resolution=value("time_resolution", minimum=0.0, exclusive=True),
    )
    return settings


def parse_problem(data: Any) -> Problem:
    """Turn decoded JSON into a checked :class:`Problem` (raises :class:`ProblemError`)."""
    if not isinstance(data, dict):
        raise ProblemError("", "the problem must be a JSON object")
    fmt = data.get("format")
    if fmt != PROBLEM_FORMAT:
        raise ProblemError("format", f"must be \"{PROBLEM_FORMAT}\" (got {json.dumps(fmt)})")

    motions_raw = _get(data, "motions", "")
    if not isinstance(motions_raw, list) or not motions_raw:
        raise ProblemError("motions", "the problem needs at least one motion")
    motions = [_motion(m, f"motions[{i}]") for i, m in enumerate(motions_raw)]
    names = set()
    for i, motion in enumerate(motions):
        if motion.name in names:
            raise ProblemError(f"motions[{i}].name", f"the name \"{motion.name}\" is used twice")
        names.add(motion.name)

    character = _get(data, "character", "")
    start_position = _vector(_get(character, "position", "character"), "character.position", 2)
    start_heading = _number(_get(character, "heading", "character"), "character.heading")
    radius = _number(_get(character, "radius", "character"), "character.radius", minimum=0.0, exclusive=True)
    start_motion = _get(character, "motion", "character", None)
    if start_motion is not None and start_motion not in names:
        raise ProblemError("character.motion", f"names no motion (\"{start_motion}\"); known: {sorted(names)}")

    goal = _get(data, "goal", "")
    goal_position = _vector(_get(goal, "position", "goal"), "goal.position", 2)
    goal_radius = _number(_get(goal, "radius", "goal"), "goal.radius", minimum=0.0, exclusive=True)
    goal_heading = _get(goal, "heading", "goal", None)
    if goal_heading is not None:
        goal_heading = _number(goal_heading, "goal.heading")
    tolerance = _number(_get(goal, "heading_tolerance", "goal", 30.0), "goal.heading_tolerance", minimum=0.0)
    goal_motions = _get(goal, "motions", "goal", None)
    if goal_motions is not None:
        if not isinstance(goal_motions, list) or not goal_motions:
            raise ProblemError("goal.motions", "expected null or a non-empty list of motion names")
        for i, name in enumerate(goal_motions):
            if name not in names:
                raise ProblemError(f"goal.motions[{i}]", f"names no motion (\"{name}\")")

    bounds = _get(data, "bounds", "", None)
    if bounds is not None:
        bounds = _vector(bounds, "bounds", 4)
        if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
            raise ProblemError("bounds", "must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax")

    transitions_raw = _get(data, "transitions", "", [])
    if not isinstance(transitions_raw, list):
        raise ProblemError("transitions", "expected a list")
    transitions: dict[tuple[str, str], float] = {}
    for i, t in enumerate(transitions_raw):
        path = f"transitions[{i}]"
        src = _get(t, "from", path)
        dst = _get(t, "to", path)
        for key, value in (("from", src), ("to", dst)):
            if value not in names:
                raise ProblemError(f"{path}.{key}", f"names no motion ({json.dumps(value)}); known: {sorted(names)}")
        cost = _number(_get(t, "cost", path, 0.0), f"{path}.cost", minimum=0.0)
        transitions[(src, dst)] = min(cost, transitions.get((src, dst), math.inf))

    obstacles_raw = _get(data, "obstacles", "", [])
    if not isinstance(obstacles_raw, list):
        raise ProblemError("obstacles", "expected a list")
    obstacles = [_obstacle(o, f"obstacles[{i}]", i) for i, o in enumerate(obstacles_raw)]

    return Problem(
        start_position=start_position,
        start_heading=start_heading,
        radius=radius,
        start_motion=start_motion,
        goal_position=goal_position,
        goal_radius=goal_radius,
        goal_heading=goal_heading,
        goal_heading_tolerance=tolerance,
        goal_motions=goal_motions,
        bounds=bounds,
        motions=motions,
        transitions=transitions,
        obstacles=obstacles,
        settings=_settings(data.get("settings")),
        waypoints=_waypoints(data.get("waypoints")),
        corridor=_corridor(data.get("corridor")),
    )


def load_problem(path: str | Path) -> Problem:
    """Read a problem file; malformed JSON is a :class:`ProblemError` too."""
    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle, parse_constant=_reject_constant)
    except json.JSONDecodeError as error:
        raise ProblemError("", f"not valid JSON: {error}") from None
    return parse_problem(data)


def parse_problem_text(text: str) -> Problem:
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as error:
        raise ProblemError("", f"not valid JSON: {error}") from None
    return parse_problem(data)


def _reject_constant(name):
    """NaN/Infinity literals decode to floats, so the field check can name their path."""
    return float(name.replace("Infinity", "inf"))
