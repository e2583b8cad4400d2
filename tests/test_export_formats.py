"""The .glb handling of animation/export_formats.py (no bpy): renaming the animation and making
rotation keys sign-continuous in the binary, leaving everything else as it was."""

import importlib.util
import json
import struct

import numpy as np
import pytest
from paths import REPO_ROOT

_spec = importlib.util.spec_from_file_location("export_formats", REPO_ROOT / "animation" / "export_formats.py")
export_formats = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(export_formats)


def _glb(path, rotations, translations):
    """A glTF binary with one node and one animation: rotation and translation keys at 0, 1, 2... s."""
    times = np.arange(len(rotations), dtype="<f4")
    blobs = [times.tobytes(), np.asarray(rotations, "<f4").tobytes(), np.asarray(translations, "<f4").tobytes()]
    views, offset = [], 0
    for blob in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob)})
        offset += len(blob)
    gltf = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "n"}],
        "buffers": [{"byteLength": offset}],
        "bufferViews": views,
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(times),
                "type": "SCALAR",
                "min": [0.0],
                "max": [float(times[-1])],
            },
            {"bufferView": 1, "componentType": 5126, "count": len(times), "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": len(times), "type": "VEC3"},
        ],
        "animations": [
            {
                "name": "Animation",
                "samplers": [{"input": 0, "output": 1}, {"input": 0, "output": 2}],
                "channels": [
                    {"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                    {"sampler": 1, "target": {"node": 0, "path": "translation"}},
                ],
            }
        ],
    }
    export_formats.write_glb(path, gltf, b"".join(blobs))


def test_tidy_glb_names_the_animation_and_makes_quaternions_continuous(tmp_path):
    half = np.sqrt(0.5)
    rotations = [(0, 0, 0, 1), (0, 0, -half, -half), (0, 0, -1, 0), (0, 0, half, -half)]  # x, y, z, w
    translations = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)]
    path = tmp_path / "a.glb"
    _glb(path, rotations, translations)
    assert export_formats.tidy_glb(path, "Walker_Scene") == 2
    gltf, binary = export_formats.read_glb(path)
    assert gltf["animations"][0]["name"] == "Walker_Scene"
    q = export_formats.accessor(gltf, binary, 1)
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0)
    assert np.allclose(np.abs(q), np.abs(np.asarray(rotations)))  # the same rotations, signs aside
    assert np.allclose(export_formats.accessor(gltf, binary, 2), translations)
    assert np.allclose(export_formats.accessor(gltf, binary, 0)[:, 0], [0, 1, 2, 3])
    assert export_formats.tidy_glb(path, "Walker_Scene") == 0  # nothing left to flip


def test_tidy_glb_refuses_files_without_exactly_one_animation(tmp_path):
    path = tmp_path / "b.glb"
    _glb(path, [(0, 0, 0, 1)], [(0, 0, 0)])
    gltf, binary = export_formats.read_glb(path)
    gltf["animations"].append(json.loads(json.dumps(gltf["animations"][0])))
    export_formats.write_glb(path, gltf, binary)
    with pytest.raises(ValueError, match="expected one animation"):
        export_formats.tidy_glb(path, "x")
    path.write_bytes(struct.pack("<III", 0, 2, 12))
    with pytest.raises(ValueError, match="not a glTF 2.0 binary"):
        export_formats.read_glb(path)


def test_animation_names():
    assert export_formats.animation_name("MP Demo Character", "Scene") == "MP_Demo_Character_Scene"
    assert export_formats.animation_name("Hero", "Scene", "  Run  to the gate ") == "Run_to_the_gate"


def test_a_crowds_glb_keeps_one_named_animation_per_member_each_made_continuous(tmp_path):
    half = np.sqrt(0.5)
    path = tmp_path / "crowd.glb"
    _glb(path, [(0, 0, 0, 1), (0, 0, -half, -half), (0, 0, -1, 0)], [(0, 0, 0)] * 3)
    gltf, binary = export_formats.read_glb(path)
    gltf["animations"][0]["name"] = "A_Scene"
    second = json.loads(json.dumps(gltf["animations"][0]))
    second["name"] = "B_Scene"
    gltf["animations"].append(second)
    export_formats.write_glb(path, gltf, binary)
    with pytest.raises(ValueError, match="expected the animations"):
        export_formats.tidy_glb_animations(path, ["A_Scene", "C_Scene"])
    with pytest.raises(ValueError, match="expected 3 animations"):
        export_formats.tidy_glb_animations(path, ["A_Scene", "B_Scene", "C_Scene"])
    assert export_formats.tidy_glb_animations(path, ["B_Scene", "A_Scene"]) == 2  # a shared sampler, once
    gltf, binary = export_formats.read_glb(path)
    assert [a["name"] for a in gltf["animations"]] == ["A_Scene", "B_Scene"]
    q = export_formats.accessor(gltf, binary, 1)
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0)
