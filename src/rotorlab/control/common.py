"""What every controller parameter vector shares: its length and the controller's own model
of the vehicle (mass, gravity, inertia, limits), at fixed slots at its end.

A controller reads the vehicle only from here, never from the plant's parameters, so a batch
can fly perturbed plants under a controller designed for the nominal vehicle (Monte Carlo
robustness) and the controller cannot see what a real one could not.
"""

from __future__ import annotations

import numpy as np

from .. import layout as L
from .._jit import jit_alloc
from ..group import load_rows, store_rows

NC = 96
"""Length of every controller parameter vector."""
CM_MASS, CM_G, CM_IXX, CM_IYY, CM_IZZ, CM_NMAX, CM_TILT_MAX = range(88, 95)
_FROM_P = (L.P_MASS, L.P_G, L.P_IXX, L.P_IYY, L.P_IZZ, L.P_NMAX, L.P_TILT_MAX)


def new_vector(P: np.ndarray) -> np.ndarray:
    """A zeroed controller vector holding the design model taken from parameters ``P``."""
    C = np.zeros(NC)
    C[CM_MASS:CM_TILT_MAX + 1] = np.asarray(P)[list(_FROM_P)]
    return C


W = L.LANES

# a lone vehicle's vectors in a group of one lane (layout.LANES), for the 1-D entry points
# of the control laws: rows of state, reference, parameters, controller vector, command,
# diagnostics and the reference yaw's sine and cosine
OL_X = 0
OL_R = OL_X + L.NX
OL_P = OL_R + L.NR
OL_C = OL_P + L.NP
OL_U = OL_C + NC
OL_AUX = OL_U + L.NU
OL_YAW = OL_AUX + L.NAUX
OL_ROWS = OL_YAW + 2


@jit_alloc
def one_lane(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A group array of one lane holding state ``x``, reference ``r``, parameters ``P`` and
    controller vector ``C`` at the rows ``OL_*``."""
    G = np.zeros(OL_ROWS * W)
    load_rows(G, 0, OL_X, x)
    load_rows(G, 0, OL_R, r)
    load_rows(G, 0, OL_P, P)
    load_rows(G, 0, OL_C, C)
    return G


@jit_alloc
def unload_command(G: np.ndarray, u: np.ndarray, aux: np.ndarray) -> None:
    """Command and diagnostics of ``one_lane``'s vehicle into ``u`` and ``aux``."""
    store_rows(G, 0, OL_U, u)
    store_rows(G, 0, OL_AUX, aux)
