# SPDX-License-Identifier: GPL-3.0-or-later
"""What each game engine's importer expects of an export, and the glTF binary container.

No bpy here: the targets are plain data the Blender side turns into exporter options, and the .glb
reading and tidying is byte work that tests and tools can use without Blender.
"""

import json
import os
import re
import struct
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Target:
    """One engine's conventions (the names and why are in ``properties.EXPORT_TARGETS``).

    ``root_motion`` is where the motion goes: 'OBJECT' keys the armature node (the file's top node),
    'BONE' a root bone at the top of the skeleton with the armature node left at the identity;
    ``armature_node`` names that node where it stands still ("" = the character's name)."""

    format: str
    root_motion: str
    armature_node: str = ""


TARGETS = {
    'GENERIC': Target('GLTF', 'OBJECT'),
    'UNREAL': Target('FBX', 'BONE', "Armature"),
    'UNITY': Target('FBX', 'OBJECT'),
    'GODOT': Target('GLTF', 'BONE'),
    'THREEJS': Target('GLTF', 'OBJECT'),
}

# FBX: the file keeps Blender's own axes (Z up; forward 'Y' is the exporter's "no conversion"), so no
# rotation is added to any node, and every scaling goes into the file's unit (UnitScaleFactor 100:
# 1 unit = 1 m), so every node has scale 1. Unreal (Z up) reads that as it is; Unity converts the
# axes on import.
FBX_OPTIONS = dict(
    axis_forward='Y',
    axis_up='Z',
    apply_scale_options='FBX_SCALE_ALL',
    apply_unit_scale=True,
    global_scale=1.0,
    bake_space_transform=False,
    add_leaf_bones=False,
    armature_nodetype='NULL',
    primary_bone_axis='Y',
    secondary_bone_axis='X',
)
# The FBX exporter drops a sampled key that differs from its neighbours and from the last kept key by
# less than FBX_SIMPLIFY * 1e-3 of the values' size (or FBX_SIMPLIFY * 1e-4 near zero). Its default,
# 1.0, allows 0.1%: centimetres over a 10 m path. 0.01 allows 1e-5 (0.2 mm there, far less on bones)
# and is above the sampling noise (1e-7), so channels that never change keep just their two end keys.
FBX_SIMPLIFY = 0.01


def animation_name(character, scene, custom=""):
    """The animation's name: the user's, or ``<character>_<scene>`` with spaces made underscores."""
    name = custom.strip() or f"{character}_{scene}"
    return re.sub(r"\s+", "_", name)


_GLB_MAGIC, _JSON, _BIN = 0x46546C67, 0x4E4F534A, 0x004E4942


def file_path(path, fmt):
    """The file the exporter writes for ``path``: Blender's glTF exporter turns name.gltf into name.glb
    and adds .glb to any other name, as ours adds .fbx."""
    stem, ext = os.path.splitext(path)
    wanted = ".glb" if fmt == 'GLTF' else ".fbx"
    if ext.lower() == wanted:
        return path
    if fmt == 'GLTF' and ext.lower() == ".gltf":
        return stem + wanted
    return path + wanted


def read_glb(path):
    """(glTF JSON dict, binary chunk bytes) of a .glb file."""
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != _GLB_MAGIC or version != 2:
        raise ValueError(f"{path} is not a glTF 2.0 binary")
    offset, gltf, binary = 12, None, b""
    while offset < length:
        size, kind = struct.unpack_from("<II", data, offset)
        chunk = data[offset + 8 : offset + 8 + size]
        if kind == _JSON:
            gltf = json.loads(chunk.decode("utf-8"))
        elif kind == _BIN:
            binary = chunk
        offset += 8 + size
    return gltf, binary


def write_glb(path, gltf, binary):
    """Write a .glb: the JSON chunk padded with spaces, the binary chunk with zeros (as the spec asks)."""
    text = json.dumps(gltf, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(text), _JSON) + text
    if binary:
        chunks += struct.pack("<II", len(binary), _BIN) + binary
    with open(path, "wb") as out:
        out.write(struct.pack("<III", _GLB_MAGIC, 2, 12 + len(chunks)) + chunks)


_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def _float_view(gltf, binary, index):
    """The float32 accessor ``index`` as an (count, components) array view into ``binary``."""
    accessor = gltf["accessors"][index]
    if accessor["componentType"] != 5126:
        return None  # quantized data: not written by this project's exports
    view = gltf["bufferViews"][accessor["bufferView"]]
    width = _COMPONENTS[accessor["type"]]
    stride = view.get("byteStride", 4 * width) // 4
    start = (view.get("byteOffset", 0) + accessor.get("byteOffset", 0)) // 4
    flat = np.frombuffer(binary, dtype="<f4")
    rows = flat[start : start + stride * accessor["count"]].reshape(accessor["count"], stride)
    return rows[:, :width]


def accessor(gltf, binary, index):
    """An accessor's float values as a new (count, components) array."""
    view = _float_view(gltf, bytes(binary), index)
    return None if view is None else np.array(view)


def continuous_quaternions(values):
    """Quaternion keys with signs flipped where needed so consecutive keys never differ in sign
    (q and -q are one rotation, but engines interpolating between them turn the long way round)."""
    values = np.array(values, dtype=float)
    for i in range(1, len(values)):
        if np.dot(values[i - 1], values[i]) < 0.0:
            values[i] = -values[i]
    return values


def tidy_glb(path, name):
    """Give the file's single animation ``name`` and make its rotation keys sign-continuous; returns
    how many keys were flipped. Raises ValueError where the file has not exactly one animation."""
    return tidy_glb_animations(path, [name])


def tidy_glb_animations(path, names):
    """Check the file has one animation per name in ``names`` (a crowd's: the exporter writes them in any
    order, each named already) and make every rotation key sign-continuous; returns the keys flipped.
    A single expected animation is given its name. Raises ValueError where the animations differ."""
    gltf, binary = read_glb(path)
    animations = gltf.get("animations", [])
    if len(animations) != len(names):
        expected = "one animation" if len(names) == 1 else f"{len(names)} animations"
        raise ValueError(f"expected {expected} in {path}, found {len(animations)}")
    if len(names) == 1:
        animations[0]["name"] = names[0]
    elif sorted(a.get("name", "") for a in animations) != sorted(names):
        raise ValueError(
            f"expected the animations {sorted(names)} in {path}, found {sorted(a.get('name', '') for a in animations)}"
        )
    buffer = bytearray(binary)
    flipped, done = 0, set()
    for animation in animations:
        for channel in animation["channels"]:
            output = animation["samplers"][channel["sampler"]]["output"]
            if channel["target"]["path"] != "rotation" or output in done:
                continue
            done.add(output)
            view = _float_view(gltf, buffer, output)
            if view is None:
                continue
            fixed = continuous_quaternions(view)
            flipped += int(np.sum(np.any(fixed != view, axis=1)))
            view[:] = fixed  # a view into the bytearray: written in place
    write_glb(path, gltf, buffer)
    return flipped
