"""Reference trajectories: position (world NED, m) and attitude (Euler ZYX, rad), with their
first and second time derivatives (layout ``rotorlab.layout.REFERENCE_NAMES``).

Every reference is a base pose ``(pos0, att0)`` plus a motion. Parameter vector ``Rp``:
``[0:3]`` pos0, ``[3:6]`` att0, ``[6]`` t_start (s), then the kind's own values:

* ``setpoint``: nothing more; the pose is held from t = 0.
* ``helix``: ``[7]`` radius (m), ``[8]`` angular rate (rad/s), ``[9]`` climb rate (m/s, up).
  For ``tau = t - t_start >= 0``: ``x = x0 + r sin(w tau)``, ``y = y0 + r (1 - cos(w tau))``,
  ``z = z0 - c tau``.
* ``circle`` (paper 2 eq. 26): ``[7]`` radius (m), ``[8]`` period (s). For ``tau >= 0``:
  ``x = x0 + r sin(2 pi tau / T)``, ``y = y0 + r cos(2 pi tau / T) - r``.
* ``attitude_square``: ``[7]`` amplitude (rad), ``[8]`` period (s), ``[9:12]`` 1/0 for
  roll, pitch, yaw. For ``tau >= 0`` the enabled axes take turns, one period each: the
  active axis is at ``att0 + A`` for the first half period and ``att0 - A`` for the second;
  after the last axis's period the attitude returns to ``att0`` and stays there.
  Derivatives of the steps are zero.
"""

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from ._jit import jit_inline
from .group import at


REF_SETPOINT, REF_HELIX, REF_CIRCLE, REF_ATTITUDE_SQUARE = 0, 1, 2, 3
REFERENCE_KINDS = {"setpoint": REF_SETPOINT, "helix": REF_HELIX, "circle": REF_CIRCLE,
                   "attitude_square": REF_ATTITUDE_SQUARE}
NRP = 12
"""Length of a reference parameter vector."""


@jit_inline
def reference(t: float, kind: int, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """Evaluate the reference at time ``t`` (s) for lane ``l`` of group array ``G``
    (``layout.LANES``): parameters (``NRP``) in the rows from ``rp``, the reference
    (``NR``) written to the rows from ``out``."""
    for k in range(L.NR):
        G[at(out + k, l)] = 0.0
    for k in range(3):
        G[at(out + L.R_POS0 + k, l)] = G[at(rp + k, l)]
        G[at(out + L.R_ATT0 + k, l)] = G[at(rp + 3 + k, l)]
    tau = t - G[at(rp + 6, l)]
    if tau < 0.0:
        return
    if kind == REF_HELIX:
        r, w, c = G[at(rp + 7, l)], G[at(rp + 8, l)], G[at(rp + 9, l)]
        s, co = math.sin(w * tau), math.cos(w * tau)
        G[at(out + L.R_POS0, l)] += r * s
        G[at(out + L.R_POS0 + 1, l)] += r * (1.0 - co)
        G[at(out + L.R_POS0 + 2, l)] -= c * tau
        G[at(out + L.R_VEL0, l)] = r * w * co
        G[at(out + L.R_VEL0 + 1, l)] = r * w * s
        G[at(out + L.R_VEL0 + 2, l)] = -c
        G[at(out + L.R_ACC0, l)] = -r * w * w * s
        G[at(out + L.R_ACC0 + 1, l)] = r * w * w * co
    elif kind == REF_CIRCLE:
        r, w = G[at(rp + 7, l)], 2.0 * math.pi / G[at(rp + 8, l)]
        s, co = math.sin(w * tau), math.cos(w * tau)
        G[at(out + L.R_POS0, l)] += r * s
        G[at(out + L.R_POS0 + 1, l)] += r * co - r
        G[at(out + L.R_VEL0, l)] = r * w * co
        G[at(out + L.R_VEL0 + 1, l)] = -r * w * s
        G[at(out + L.R_ACC0, l)] = -r * w * w * s
        G[at(out + L.R_ACC0 + 1, l)] = -r * w * w * co
    elif kind == REF_ATTITUDE_SQUARE:
        amp, period = G[at(rp + 7, l)], G[at(rp + 8, l)]
        n_axes = 0
        for k in range(3):
            if G[at(rp + 9 + k, l)] != 0.0:
                n_axes += 1
        if n_axes == 0:
            return
        cycle = int(math.floor(tau / period))
        if cycle >= n_axes:
            return
        active = cycle
        phase = tau - cycle * period
        value = amp if phase < 0.5 * period else -amp
        j = 0
        for k in range(3):
            if G[at(rp + 9 + k, l)] != 0.0:
                if j == active:
                    G[at(out + L.R_ATT0 + k, l)] += value
                j += 1
