"""What every controller parameter vector shares: its length and the controller's own model
of the vehicle (mass, gravity, inertia, limits), at fixed slots at its end.

A controller reads the vehicle only from here, never from the plant's parameters, so a batch
can fly perturbed plants under a controller designed for the nominal vehicle (Monte Carlo
robustness) and the controller cannot see what a real one could not.
"""

from __future__ import annotations

import numpy as np

from .. import layout as L

NC = 96
"""Length of every controller parameter vector."""
CM_MASS, CM_G, CM_IXX, CM_IYY, CM_IZZ, CM_NMAX, CM_TILT_MAX = range(88, 95)
_FROM_P = (L.P_MASS, L.P_G, L.P_IXX, L.P_IYY, L.P_IZZ, L.P_NMAX, L.P_TILT_MAX)


def new_vector(P: np.ndarray) -> np.ndarray:
    """A zeroed controller vector holding the design model taken from parameters ``P``."""
    C = np.zeros(NC)
    C[CM_MASS:CM_TILT_MAX + 1] = np.asarray(P)[list(_FROM_P)]
    return C
