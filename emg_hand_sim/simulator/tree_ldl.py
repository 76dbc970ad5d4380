"""Linear solves with the joints' mass matrix that follow the hand's tree.

The mass matrix M of a fixed-base tree has M[i, j] != 0 only where joint i lies on joint
j's way to the base or j on i's: the wrist couples with every joint, a digit's joints
with each other, two digits not at all. Its factorisation ``M = L^T D L`` (Featherstone's
LTDL, *Rigid Body Dynamics Algorithms*, 2008, Sec. 6.5), L unit lower-triangular with the
tree's own sparsity, creates no fill-in when every joint comes after its parent joint:
it costs the sum over the joints of their depth squared, not n^3 / 3, and the solves the
sum of the depths, not n^2.

``parent[k]`` is the joint nearest to joint k on its way to the base, -1 for none, and
always less than k (:func:`joint_parents`). The factorisation works in place on the lower
triangle of the matrix; the upper is not read.
"""
from __future__ import annotations

import numpy as np

from emg_hand_sim.common.jit import kernel


def joint_parents(link_parent: np.ndarray, link_dof: np.ndarray) -> np.ndarray:
    """For each joint (by position), the nearest joint on its way to the base (-1: none),
    from the chain's links' parents and the joint position of each link (-1: fixed).
    Raises ValueError if a joint's parent does not come before it."""
    n = int(link_dof.max()) + 1
    parent = np.full(n, -1, dtype=np.int64)
    for link, k in enumerate(link_dof):
        if k < 0:
            continue
        a = link_parent[link]
        while a >= 0 and link_dof[a] < 0:
            a = link_parent[a]
        parent[k] = -1 if a < 0 else link_dof[a]
        if parent[k] >= k:
            raise ValueError(f"joint {k} comes before its parent joint {parent[k]}")
    return parent


@kernel
def factor(H, parent):
    """Factor the symmetric positive-definite ``H`` (tree-sparse for ``parent``) in place
    into ``L^T D L``: afterwards ``H[k, k]`` is D's and ``H[k, i]`` (i an ancestor of k)
    L's entry."""
    for k in range(H.shape[0] - 1, -1, -1):
        i = parent[k]
        while i >= 0:
            a = H[k, i] / H[k, k]
            j = i
            while j >= 0:
                H[i, j] -= a * H[k, j]
                j = parent[j]
            H[k, i] = a
            i = parent[i]


@kernel
def solve_factored(H, parent, b):
    """Solve ``L^T D L x = b`` in place in ``b``, H factored by :func:`factor`."""
    n = b.size
    for i in range(n - 1, -1, -1):
        j = parent[i]
        while j >= 0:
            b[j] -= H[i, j] * b[i]
            j = parent[j]
    for i in range(n):
        b[i] /= H[i, i]
    for i in range(n):
        j = parent[i]
        while j >= 0:
            b[i] -= H[i, j] * b[j]
            j = parent[j]


@kernel
def inverse_diagonal(H, parent, out, work):
    """The diagonal of the inverse of the matrix H factored by :func:`factor`, into
    ``out``: ``(M^-1)_ii = sum_k (L^-1)_ki^2 / D_k`` from the rows of L^-T; ``work``: n
    floats."""
    n = out.size
    for i in range(n):
        # Column i of L^-T: solve L^T y = e_i, which only touches i's ancestors.
        for k in range(n):
            work[k] = 0.0
        work[i] = 1.0
        total = 0.0
        k = i
        while k >= 0:
            total += work[k] * work[k] / H[k, k]
            j = parent[k]
            while j >= 0:
                work[j] -= H[k, j] * work[k]
                j = parent[j]
            k = parent[k]
        out[i] = total
