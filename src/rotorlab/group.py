"""Group arrays: the kernels' one layout of a group of vehicles (``layout.LANES``).

Element ``k`` of the vector whose rows start at row ``v``, for the vehicle in lane ``l``, is
``G[at(v + k, l)]``; copying a whole vector in or out is ``load_rows`` / ``store_rows``.

``GROUP`` declares the rows of the closed loop's group array, one region per vector of
each vehicle and the step's scratch; the ``G_*`` integers are their first rows (numba
reads them as compile-time constants, which the lane loops need to vectorise). Control
laws, references and disturbances read and write their vehicle's vectors at these rows.
"""

from __future__ import annotations

import numpy as np

from . import layout as L
from ._jit import jit_inline

W = L.LANES

NACTION = 21
"""Length of the rotors' action ``w`` (``models.dynamics.actuator_wrench``): body force,
moment without the body-rate part of the gyroscopic term, and the rotors' angular
momentum (9); then, written only with ``model.rotor_group_inertia``
(``models.dynamics.rotor_group_action``), the tilt-dependent part of the inertia and its
rate of change (6 each, symmetric)."""

GROUP = L.Layout("group")
G_X = GROUP.add("state", L.NX)
G_U = GROUP.add("command", L.NU, doc="command held over the control period")
G_P = GROUP.add("params", L.NP)
G_C = GROUP.add("controller", L.NC, doc="controller parameters")
G_CS = GROUP.add("controller_state", L.NCS, doc="integrators and filters, zero at start")
G_CIN = GROUP.add("controller_input", L.NCIN,
                  doc="what a controller outside the kernel asks: commands or a wrench")
G_RP = GROUP.add("reference_params", L.NRP)
G_R = GROUP.add("reference", L.NR, doc="reference at the last evaluation")
G_AUX = GROUP.add("aux", L.NAUX, doc="controller diagnostics")
G_ALLOC = GROUP.add("allocation", L.NALLOC, doc="layout.ALLOC_NAMES of the last update "
                    "(right after G_AUX: the two are recorded as one)")
G_WREQ = GROUP.add("wrench_request", 6, doc="the body wrench the last update asked the "
                   "allocation for (FRD, N and N m)")
G_CFLAGS = GROUP.add("control_flags", doc="allocation flags of the last update")
G_DP = GROUP.add("disturbance_params", L.NDP)
G_DS = GROUP.add("disturbance_state", L.NDS)
G_EXT = GROUP.add("external_wrench", L.NEXT, doc="held over the plant step")
G_K1 = GROUP.add("rk4_k1", L.NX)
G_K2 = GROUP.add("rk4_k2", L.NX)
G_K3 = GROUP.add("rk4_k3", L.NX)
G_K4 = GROUP.add("rk4_k4", L.NX)
G_T = GROUP.add("rk4_stage_state", L.NX)
G_TRIG = GROUP.add("tilt_trig", 2 * L.NROTORS, doc="sines, then cosines of the tilts")
G_W = GROUP.add("rotor_action", NACTION)
G_SUM = GROUP.add("summary", L.NSUM)
G_CACHE = GROUP.add("summary_cache", 7,
                    doc="last reference attitude and its quaternion (qw = 0: none)")
G_SCRATCH = GROUP.add("control_scratch", 4, doc="a control law's scratch (SMC: yaw trig)")
G_ASCR = GROUP.add("allocation_scratch", 8,
                   doc="the constrained allocation's scratch, flat over the lanes")
G_ASOLVE = GROUP.add("allocation_solve",
                     doc="1 where this update's constrained allocation goes on to "
                         "constrained_lane (the control law's command did not show A^+ w "
                         "within the limits), else 0: written and read within "
                         "control.constrained.allocation_pass")
G_AWARM = GROUP.add("allocation_warm", 2 * L.NROTORS + 1,
                    doc="the last saturated constrained update's working set (its "
                        "limits' indices), then their count (0: start cold)")
G_OBS = GROUP.add("observation", L.NOBS, doc="layout.OBSERVATION, for observers")
G_MTRUE = GROUP.add("sensor_truth", L.NMEAS, doc="the true rigid-body state, kept while "
                    "the controller sees the measurement (rotorlab.sensors)")
G_MEAS = GROUP.add("measurement", L.NMEAS, doc="what the controller saw at the last update")
G_MRING = GROUP.add("measurement_ring", (L.SENSOR_DELAY_MAX + 1) * L.NMEAS,
                    doc="the last SENSOR_DELAY_MAX + 1 measurements, update j in slot "
                    "j mod (SENSOR_DELAY_MAX + 1)")
G_CHK = GROUP.add("check", doc="status code of the last check")
G_LIVE = GROUP.add("live", doc="1 while the lane's vehicle flies, 0 once retired")
G_STATUS = GROUP.add("status", doc="the vehicle's status code at this step")
G_ROWS = GROUP.size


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


def rows_view(Gs: np.ndarray, region: str) -> np.ndarray:
    """``(vehicles_in_groups, size)`` view... of region ``region`` of group arrays ``Gs``
    (shape ``(n_groups, G_ROWS * LANES)``) as ``(n_groups * LANES, size)`` (a copy; the
    lanes past the last vehicle come too)."""
    r = GROUP[region]
    g = Gs.reshape(Gs.shape[0], G_ROWS, W)[:, r.start:r.stop, :]
    return np.ascontiguousarray(g.transpose(0, 2, 1)).reshape(-1, r.size)
