"""Rotation matrices of many quaternions at once, in plain numpy (outside the compiled
kernels: a Python controller, an environment's observation). Conventions as
``rotorlab.frames``: quaternions ``[w, x, y, z]`` rotate body FRD vectors into world NED."""

from __future__ import annotations

import numpy as np


def rotation_matrices(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``(..., 3, 3)`` rotation matrices body to world of quaternions ``(..., 4)``
    (``[w, x, y, z]``, of any non-zero norm: each is normalised), written into ``out``
    when given (any array of that shape, a view included)."""
    q = np.asarray(q, dtype=np.float64)
    # one contiguous copy of each component: arithmetic on strided columns costs more
    w, x, y, z = np.ascontiguousarray(np.moveaxis(q, -1, 0))
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    s = 1.0 / (ww + xx + yy + zz)
    s2 = 2.0 * s
    R = np.empty(q.shape[:-1] + (3, 3)) if out is None else out
    R[..., 0, 0] = (ww + xx - yy - zz) * s
    R[..., 0, 1] = (x * y - w * z) * s2
    R[..., 0, 2] = (x * z + w * y) * s2
    R[..., 1, 0] = (x * y + w * z) * s2
    R[..., 1, 1] = (ww - xx + yy - zz) * s
    R[..., 1, 2] = (y * z - w * x) * s2
    R[..., 2, 0] = (x * z - w * y) * s2
    R[..., 2, 1] = (y * z + w * x) * s2
    R[..., 2, 2] = (ww - xx - yy + zz) * s
    return R
