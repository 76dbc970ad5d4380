"""Small 3-D geometry on plain floats and on arrays (pure Python, numpy).

The contact model works out its few contacts one by one on tuples of floats (numpy's
per-call cost would dominate for 3-vectors), and the joints' quantities on arrays of
every link at once.
"""
from __future__ import annotations

import numpy as np


def sub3(a, b):
    """Return a - b of two 3-vectors, as a tuple."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add3(a, b):
    """Return a + b of two 3-vectors, as a tuple."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def dot3(a, b):
    """Return a . b of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a, b):
    """Return a x b of two 3-vectors, as a tuple."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def cross_rows(a, b):
    """Row-wise cross product of arrays of 3-vectors (..., 3)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


# Rotation matrices from unit quaternions (x, y, z, w), entry by entry:
# R_rc = c0 + c1 (q_a q_b + sign q_c q_d), e.g. R_00 = 1 - 2 (y y + z z), R_01 = 2 (x y - z w).
_X, _Y, _Z, _W = range(4)
_QUAT_TERMS = [  # (c0, c1, a, b, sign, c, d) for R_00, R_01, ..., R_22
    (1, -2, _Y, _Y, 1, _Z, _Z), (0, 2, _X, _Y, -1, _Z, _W), (0, 2, _X, _Z, 1, _Y, _W),
    (0, 2, _X, _Y, 1, _Z, _W), (1, -2, _X, _X, 1, _Z, _Z), (0, 2, _Y, _Z, -1, _X, _W),
    (0, 2, _X, _Z, -1, _Y, _W), (0, 2, _Y, _Z, 1, _X, _W), (1, -2, _X, _X, 1, _Y, _Y)]
_Q_C0, _Q_C1, _Q_A, _Q_B, _Q_SIGN, _Q_C, _Q_D = (np.array(col) for col in zip(*_QUAT_TERMS))
_Q_AB = 4 * _Q_A + _Q_B
_Q_CD = 4 * _Q_C + _Q_D


def quats_to_matrices(q: np.ndarray) -> np.ndarray:
    """(K, 3, 3) rotation matrices of K unit quaternions (K, 4), PyBullet's x, y, z, w."""
    prod = (q[:, :, None] * q[:, None, :]).reshape(len(q), 16)    # q_a q_b
    R = _Q_C0 + _Q_C1 * (prod[:, _Q_AB] + _Q_SIGN * prod[:, _Q_CD])
    return R.reshape(len(q), 3, 3)


def lowest_point(rows: np.ndarray, radii: np.ndarray) -> float:
    """The height [m] of the lowest point of ellipsoids with semi-axes ``radii`` (K, 3),
    each centred on its link row's (:data:`~emg_hand_sim.simulator.chain.LINK_ROW`)
    centre of mass and turned with it: per ellipsoid, its centre's height less its extent
    along the world's z, the norm of its semi-axes times their axes' z components."""
    vertical = quats_to_matrices(rows[:, 3:7])[:, 2, :]
    return float(np.min(rows[:, 2] - np.linalg.norm(vertical * radii, axis=1)))


def quat_from_matrix(R) -> np.ndarray:
    """The unit quaternion (x, y, z, w: PyBullet's order) of a rotation matrix."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_quat()
