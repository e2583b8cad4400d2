"""The ecosystems' own checkers, for tests: the Khronos glTF-Validator (npm) and Assimp.

``make tools`` installs them (Node and Assimp from Debian where missing, the validator under
.venv/node_modules). Where one is missing its tests skip with the reason, except under CI=true,
where they fail.
"""

import json
import os
import shutil
import subprocess

import fbx_reader
import numpy as np
import pytest
from paths import REPO_ROOT

from motion_planner import trajectory

VALIDATOR_SCRIPT = REPO_ROOT / "tools" / "gltf_validate.mjs"
VALIDATOR_PACKAGE = REPO_ROOT / ".venv" / "node_modules" / "gltf-validator"
MM = 0.001
# Blender (x, y, z) in the file's axes: glTF is Y up; the FBX exports keep Blender's axes.
TO_FILE = {'GLTF': np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]), 'FBX': np.eye(3)}


def _missing(what):
    reason = f"{what} is not installed: run 'make tools'"
    if os.environ.get("CI") == "true":
        pytest.fail(reason)
    pytest.skip(reason)


def gltf_validate(path):
    """The validator's report (dict) for one file."""
    if shutil.which("node") is None:
        _missing("Node.js (Debian package nodejs)")
    if not VALIDATOR_PACKAGE.is_dir():
        _missing("the npm package gltf-validator")
    out = subprocess.run(["node", str(VALIDATOR_SCRIPT), str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)[0]


def assimp_scene(path, tmp_path):
    """The file as Assimp reads it, through ``assimp export -fassjson`` (its JSON dump of the scene)."""
    if shutil.which("assimp") is None:
        _missing("Assimp (Debian package assimp-utils)")
    dump = tmp_path / f"{path.name}.assimp.json"
    dump.unlink(missing_ok=True)  # never read an earlier file's dump
    out = subprocess.run(
        ["assimp", "export", str(path), str(dump), "-fassjson"], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0 and dump.is_file(), out.stdout + out.stderr
    return json.loads(dump.read_text())


def nodes(scene):
    """{name: (node, parent name)} for Assimp's node tree."""
    found = {}

    def walk(node, parent):
        found[node["name"]] = (node, parent)
        for child in node.get("children", []):
            walk(child, node["name"])

    walk(scene["rootnode"], None)
    return found


def below(tree, name):
    """The names of every node under ``name`` in ``nodes``' tree."""
    out = []
    for child, (_, parent) in tree.items():
        at = parent
        while at is not None and at != name:
            at = tree[at][1]
        if at == name:
            out.append(child)
    return out


def node_matrix(node):
    """Assimp's node transformation (row-major 4x4)."""
    return np.array(node["transformation"], float).reshape(4, 4)


def quaternion_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _interpolate(keys, times):
    """Values of Assimp keys ``[[tick, value], ...]`` at ``times``, linear between keys (quaternions:
    normalised, which is all a check needs where keys are dense or equal)."""
    ticks = np.array([k[0] for k in keys], float)
    values = np.array([k[1] for k in keys], float)
    out = np.stack([np.interp(times, ticks, values[:, i]) for i in range(values.shape[1])], axis=1)
    return out


def channel_matrices(channel):
    """(times in ticks, local 4x4 matrices) of an animation channel at every tick any of its keys has
    (glTF files drop repeated keys channel by channel)."""
    keys = (channel["positionkeys"], channel["rotationkeys"], channel["scalingkeys"])
    times = np.unique(np.concatenate([[k[0] for k in part] for part in keys]))
    position, rotation, scale = (_interpolate(part, times) for part in keys)
    rotation /= np.linalg.norm(rotation, axis=1, keepdims=True)
    out = np.tile(np.eye(4), (len(times), 1, 1))
    for m, t, q, s in zip(out, position, rotation, scale):
        m[:3, :3] = quaternion_matrix(q) * s
        m[:3, 3] = t
    return times, out


def planned_root(problem, plan, times):
    """The plan's root (x, y) at ``times`` (s), the way the bake keys it."""
    motions = {m.name: m for m in problem.motions}
    segments = plan["segments"]
    out = np.empty((len(times), 2))
    for k, t in enumerate(times):
        s = next(s for i, s in reversed(list(enumerate(segments))) if i == 0 or t >= s["start_time"] - 1e-9)
        motion = motions[s["motion"]]
        tau = min(max((t - s["start_time"]) * s["speed"], 0.0), motion.duration)
        x, y, _ = trajectory.world_path(motion, s["turn"], s["position"], s["heading"], np.array([tau]))
        out[k] = float(np.ravel(x)[0]), float(np.ravel(y)[0])
    return out


def check_export(path, tmp_path, problem, plan, *, name, node_name, carrier, duration, bones=None, skinned=None):
    """Assert what an engine needs of an exported file, read by the ecosystems' own tools; returns
    the measured figures. glTF-Validator (.glb): no errors, no warnings. Assimp: one animation named
    ``name``, from 0 to ``duration`` s; the skeleton under ``node_name`` is ``bones`` and the meshes
    skin at least ``skinned``; scale 1 on every node; nothing but the identity above ``carrier``, the
    node with the root motion, which turns about the up axis only and whose path is within 1 mm of
    the plan at every key. The file's own keys: glTF quaternions never change sign from one key to
    the next; FBX Euler angles step by at most half a turn; a channel that never changes has at most
    two keys. FBX: Z up and 1 unit = 1 m in GlobalSettings."""
    fmt = 'GLTF' if path.suffix == ".glb" else 'FBX'
    figures = {}
    if fmt == 'GLTF':
        report = gltf_validate(path)
        issues = report["issues"]
        figures["validator"] = (issues["numErrors"], issues["numWarnings"], issues["numInfos"])
        assert figures["validator"][:2] == (0, 0), issues["messages"]
        assert report["info"]["animationCount"] == 1
    data = assimp_scene(path, tmp_path)
    (animation,) = data["animations"]
    assert animation["name"] == name
    ticks = animation["tickspersecond"]
    assert animation["duration"] / ticks == pytest.approx(duration, abs=1e-4)  # Assimp writes 6 digits
    tree = nodes(data)
    if bones is not None:
        assert set(below(tree, node_name)) == bones, fmt
    for mesh in data["meshes"]:  # glTF skins every joint, FBX the bones that have weights
        assert (skinned or set()) <= {b["name"] for b in mesh["bones"]} <= set(below(tree, node_name)), fmt
    figures["bones"] = len(below(tree, node_name))
    for node, _ in tree.values():
        columns = np.linalg.norm(node_matrix(node)[:3, :3], axis=0)
        assert columns == pytest.approx(1.0, abs=1e-5), (fmt, node["name"])
    channels = {c["name"]: c for c in animation["channels"]}
    if fmt == 'GLTF':
        for channel in channels.values():
            q = np.array([k[1] for k in channel["rotationkeys"]])
            assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0.0), (fmt, channel["name"])
        # Assimp keeps glTF's keys as the file has them, channel by channel
        series = [
            np.array([k[1] for k in c[part]])
            for c in channels.values()
            for part in ("positionkeys", "rotationkeys", "scalingkeys")
        ]
    else:
        fbx = fbx_reader.read(path)
        settings = fbx_reader.global_settings(fbx)
        assert (settings["UpAxis"], settings["UnitScaleFactor"]) == (2, 100.0), settings  # Z up, 1 unit = 1 m
        rotations = fbx_reader.rotation_curves(fbx)
        figures["euler_step_max"] = max(np.abs(np.diff(v)).max(initial=0.0) for v in rotations.values())
        assert rotations and figures["euler_step_max"] <= 180.0 + 1e-3
        series = list(fbx_reader.curves(fbx).values())
    constant = [v for v in series if np.ptp(v, axis=0).max() < 1e-6]
    figures["constant_channels"] = (len(constant), len(series))
    assert constant and max(len(v) for v in constant) <= 2, fmt  # a channel that never changes: one or two keys
    times, local = channel_matrices(channels[carrier])
    assert times[0] == 0.0 and times[-1] / ticks == pytest.approx(duration, abs=1e-4)
    chain, parent = np.eye(4), tree[carrier][1]
    while parent is not None:
        chain = node_matrix(tree[parent][0]) @ chain
        parent = tree[parent][1]
    assert chain == pytest.approx(np.eye(4), abs=1e-6), fmt
    if carrier != node_name and node_name in channels:  # glTF leaves a still node unanimated
        _, node_local = channel_matrices(channels[node_name])
        assert node_local == pytest.approx(np.broadcast_to(np.eye(4), node_local.shape), abs=1e-6)
    up = TO_FILE[fmt] @ np.array([0.0, 0.0, 1.0])
    for m in local:
        assert m[:3, :3] @ up == pytest.approx(up, abs=1e-5), fmt
    position = local[:, :3, 3] @ TO_FILE[fmt]  # back in Blender's axes (TO_FILE is orthogonal)
    expected = planned_root(problem, plan, times / ticks)
    figures["root_error_mm"] = float(np.hypot(*(position[:, :2] - expected).T).max()) * 1000
    figures["keys"] = len(times)
    assert figures["root_error_mm"] < MM * 1000, (fmt, figures)
    return figures
