"""Group arrays: the kernels' one layout of a group of vehicles (``layout.LANES``).

Element ``k`` of the vector whose rows start at row ``v``, for the vehicle in lane ``l``, is
``G[at(v + k, l)]``; copying a whole vector in or out is ``load_rows`` / ``store_rows``.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import jit_inline

W = L.LANES


@jit_inline
def at(row: int, l: int) -> np.uint64:
    """Index of row ``row``, lane ``l`` in a group array.

    Unsigned: with a signed index numba emits its negative-index wraparound
    (``i < 0 ? i + n : i``), which LLVM does not fold inside the control laws; with it, a
    loop over the lanes does not vectorise (LLVM: "unsafe indirect dependence", or the
    callee is not inlined). Unsigned, the same loops vectorise."""
    return np.uint64(row * W + l)


@jit_inline
def load_rows(G: np.ndarray, l: int, row: int, v: np.ndarray) -> None:
    """Copy vector ``v`` into lane ``l`` of the rows starting at ``row``."""
    for k in range(v.shape[0]):
        G[at(row + k, l)] = v[k]


@jit_inline
def store_rows(G: np.ndarray, l: int, row: int, v: np.ndarray) -> None:
    """Copy lane ``l`` of the rows starting at ``row`` into vector ``v``."""
    for k in range(v.shape[0]):
        v[k] = G[at(row + k, l)]
