"""A small reader of binary FBX, for tests: the node tree, and the rotation curves as the file stores
them (Euler degrees), which Assimp and the engines turn into quaternions each their own way."""

import struct
import zlib

import numpy as np

_ARRAYS = {b"f": "<f4", b"d": "<f8", b"l": "<i8", b"i": "<i4", b"b": "<u1"}
_SCALARS = {b"Y": "<h", b"C": "<?", b"I": "<i", b"F": "<f", b"D": "<d", b"L": "<q"}


class Node:
    def __init__(self, name, properties, children):
        self.name, self.properties, self.children = name, properties, children

    def find(self, name):
        return [c for c in self.children if c.name == name]


def _property(data, at):
    kind = data[at : at + 1]
    at += 1
    if kind in _SCALARS:
        value = struct.unpack_from(_SCALARS[kind], data, at)[0]
        return value, at + struct.calcsize(_SCALARS[kind])
    if kind in _ARRAYS:
        count, encoding, size = struct.unpack_from("<III", data, at)
        raw = data[at + 12 : at + 12 + size]
        if encoding == 1:
            raw = zlib.decompress(raw)
        return np.frombuffer(raw, dtype=_ARRAYS[kind], count=count), at + 12 + size
    if kind in (b"S", b"R"):
        (size,) = struct.unpack_from("<I", data, at)
        raw = data[at + 4 : at + 4 + size]
        return (raw.decode("utf-8", "replace") if kind == b"S" else raw), at + 4 + size
    raise ValueError(f"unknown FBX property type {kind!r} at {at}")


def _node(data, at, wide):
    head = "<QQQB" if wide else "<IIIB"
    end, count, _, name_length = struct.unpack_from(head, data, at)
    at += struct.calcsize(head)
    if end == 0:
        return None, at
    name = data[at : at + name_length].decode("ascii")
    at += name_length
    properties = []
    for _ in range(count):
        value, at = _property(data, at)
        properties.append(value)
    children = []
    while at < end:
        child, at = _node(data, at, wide)
        if child is None:
            break
        children.append(child)
    return Node(name, properties, children), end


def read(path):
    """The file's top-level nodes (a Node whose children they are)."""
    data = open(path, "rb").read()
    if not data.startswith(b"Kaydara FBX Binary  \x00"):
        raise ValueError(f"{path} is not a binary FBX file")
    (version,) = struct.unpack_from("<I", data, 23)
    at, top = 27, []
    while at < len(data):
        node, at = _node(data, at, version >= 7500)
        if node is None:
            break
        top.append(node)
    return Node("", [], top)


def global_settings(root):
    """{name: value} of the file's GlobalSettings (UpAxis, UnitScaleFactor, ...)."""
    properties = root.find("GlobalSettings")[0].find("Properties70")[0].find("P")
    return {p.properties[0]: p.properties[4] for p in properties if len(p.properties) > 4}


def curves(root):
    """Every AnimationCurve's key values, by curve id."""
    objects = root.find("Objects")[0]
    return {
        n.properties[0]: np.asarray(n.find("KeyValueFloat")[0].properties[0], float)
        for n in objects.find("AnimationCurve")
    }


def rotation_curves(root):
    """{(model name, axis): Euler degrees per key} of every animated Lcl Rotation."""
    objects = root.find("Objects")[0]
    names = {n.properties[0]: n.properties[1].split("\x00")[0] for n in objects.children}
    values = curves(root)
    links = [c.properties for c in root.find("Connections")[0].find("C")]
    rotation_nodes = {p[1]: names[p[2]] for p in links if p[0] == "OP" and len(p) > 3 and p[3] == "Lcl Rotation"}
    return {
        (rotation_nodes[p[2]], p[3]): values[p[1]]
        for p in links
        if p[0] == "OP" and p[2] in rotation_nodes and p[1] in values
    }
