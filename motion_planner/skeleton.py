"""Forward kinematics of an armature from its animation channels, in numpy (no Blender).

Follows Blender's pose evaluation for ordinary bones (inherit rotation and scale, no constraints):
``pose = parent_pose @ inv(parent_rest) @ rest @ basis`` in armature space, where ``rest`` is the
bone's ``matrix_local`` and ``basis`` = translation @ rotation @ scale of its channels.
"""

import numpy as np

_AXES = {"X": 0, "Y": 1, "Z": 2}


def axis_rotation(axis, angles):
    """(n, 3, 3) rotations about one axis by ``angles`` (radians)."""
    c, s = np.cos(angles), np.sin(angles)
    m = np.zeros(np.shape(angles) + (3, 3))
    i = _AXES[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    m[..., i, i] = 1.0
    m[..., j, j] = c
    m[..., k, k] = c
    m[..., j, k] = -s
    m[..., k, j] = s
    return m


def euler_to_matrix(angles, order="XYZ"):
    """Blender's Euler convention: order 'XYZ' rotates about X first, so R = Rz @ Ry @ Rx."""
    angles = np.asarray(angles, float)
    result = None
    for axis in order:
        r = axis_rotation(axis, angles[..., _AXES[axis]])
        result = r if result is None else r @ result
    return result


def quaternion_to_matrix(q):
    """(n, 4) quaternions w, x, y, z (normalised here, as Blender does) to (n, 3, 3)."""
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def compose(location, rotation, scale):
    """(n, 4, 4) = T(location) @ R(rotation 3x3) @ S(scale)."""
    n = rotation.shape[0]
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = rotation * np.asarray(scale, float)[:, None, :]
    m[:, :3, 3] = location
    m[:, 3, 3] = 1.0
    return m


def forward_kinematics(rest, parents, basis):
    """Armature-space pose matrices.

    rest: (B, 4, 4) bones' rest matrices in armature space; parents: B parent indices (-1 = none), each
    parent listed before its children; basis: (B, F, 4, 4). Returns (B, F, 4, 4).
    """
    rest = np.asarray(rest, float)
    pose = np.empty_like(basis)
    for b, p in enumerate(parents):
        if p < 0:
            pose[b] = rest[b] @ basis[b]
        else:
            pose[b] = pose[p] @ (np.linalg.inv(rest[p]) @ rest[b]) @ basis[b]
    return pose
