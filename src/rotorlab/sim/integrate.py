"""Fixed-step classical Runge-Kutta (RK4) for the plant, with the command held (zero-order
hold) over the step. The quaternion is renormalised after each step (a projection onto the
unit sphere that leaves the order of the method unchanged).

The integrator advances a whole group of vehicles (``layout.LANES``) at once, stage by
stage: each stage is a loop over the lanes, which LLVM compiles to SIMD instructions
(several vehicles per instruction). ``rk4_step`` and ``integrate_open_loop`` are the
one-vehicle entry points: a group of one lane, through the same code.
"""

from __future__ import annotations

import math

import numpy as np

from .. import layout as L
from .._jit import jit_alloc, jit_inline
from ..group import at, store_rows
from ..group import NACTION
from ..models.dynamics import (ONE, actuator_wrench, actuators_frozen, one_vehicle_group,
                               rigid_body_derivative, rotor_group_action, tilt_sincos,
                               tilt_sincos_fixup)



@jit_inline
def _action(G: np.ndarray, nl: int, x: int, u: int, p: int, d: int, trig: int,
            w: int, rare: bool) -> None:
    # the rotors' action of the state in rows x into rows w, actuator rates into rows d
    for l in range(nl):
        tilt_sincos(G, l, x, trig)
    for l in range(nl):
        tilt_sincos_fixup(G, l, x, trig)
    for l in range(nl):
        actuator_wrench(G, l, x, u, p, d, trig, w)
    if rare:
        for l in range(nl):
            rotor_group_action(G, l, p, d, trig, w)


@jit_inline
def _stage_state(G: np.ndarray, nl: int, x: int, k: int, h: float, tmp: int,
                 n: int) -> None:
    # tmp = x + h k on slots 0:n
    for i in range(n):
        for l in range(nl):
            G[at(tmp + i, l)] = G[at(x + i, l)] + h * G[at(k + i, l)]


@jit_inline
def rk4_lanes(G: np.ndarray, nl: int, dt: float, x: int, u: int, p: int, ext: int, k1: int,
              k2: int, k3: int, k4: int, tmp: int, trig: int, w: int, frozen: bool,
              rare: bool) -> None:
    """Advance lanes ``0:nl`` of group array ``G`` by ``dt`` seconds: state rows ``x`` (in
    place), command ``u``, parameters ``p``, external wrench ``ext`` (held over the step;
    ``layout.EXTERNAL``); ``k1..k4``, ``tmp`` (``NX`` rows each),
    ``trig`` (8) and ``w`` (``NACTION``) are scratch.

    ``frozen`` and ``rare`` are compile-time constants (``rk4_group`` chooses; ``rare``:
    some vehicle of the group uses the eq. 9 kinematics or the exact rotor groups, see
    ``rigid_body_derivative``). ``frozen``: no vehicle of the group has actuator dynamics, so the rotors'
    action on the body and the (zero) actuator rates are constant over the step: they are
    computed once, at its start, and reused in every stage, and the actuator slots are left
    as they are. The plant's derivative is ``models.dynamics.derivative``.
    """
    n = L.RIGID_END if frozen else L.NX
    _action(G, nl, x, u, p, k1, trig, w, rare)
    for l in range(nl):
        rigid_body_derivative(G, l, x, p, w, ext, k1, rare)
    _stage_state(G, nl, x, k1, 0.5 * dt, tmp, n)
    if not frozen:
        _action(G, nl, tmp, u, p, k2, trig, w, rare)
    for l in range(nl):
        rigid_body_derivative(G, l, tmp, p, w, ext, k2, rare)
    _stage_state(G, nl, x, k2, 0.5 * dt, tmp, n)
    if not frozen:
        _action(G, nl, tmp, u, p, k3, trig, w, rare)
    for l in range(nl):
        rigid_body_derivative(G, l, tmp, p, w, ext, k3, rare)
    _stage_state(G, nl, x, k3, dt, tmp, n)
    if not frozen:
        _action(G, nl, tmp, u, p, k4, trig, w, rare)
    for l in range(nl):
        rigid_body_derivative(G, l, tmp, p, w, ext, k4, rare)
    for i in range(n):
        for l in range(nl):
            G[at(x + i, l)] += dt / 6.0 * (G[at(k1 + i, l)] + 2.0 * G[at(k2 + i, l)]
                                              + 2.0 * G[at(k3 + i, l)]
                                              + G[at(k4 + i, l)])
    for l in range(nl):
        qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
        qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
        nrm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        nrm = nrm if nrm > 0.0 else 1.0
        G[at(x + L.QW, l)] = qw / nrm
        G[at(x + L.QX, l)] = qx / nrm
        G[at(x + L.QY, l)] = qy / nrm
        G[at(x + L.QZ, l)] = qz / nrm


@jit_inline
def group_flags(G: np.ndarray, nl: int, p: int) -> tuple[bool, bool]:
    """``(frozen, rare)`` of ``rk4_lanes`` for lanes ``0:nl``."""
    frozen = True
    rare = False
    for l in range(nl):
        frozen = frozen and actuators_frozen(G, l, p)
        rare = (rare or G[at(p + L.P_SMALL_ANGLE, l)] != 0.0
                or G[at(p + L.P_ROTOR_GROUP, l)] != 0.0)
    return frozen, rare


@jit_inline
def rk4_group(G: np.ndarray, nl: int, dt: float, x: int, u: int, p: int, ext: int, k1: int,
              k2: int, k3: int, k4: int, tmp: int, trig: int, w: int, frozen: bool,
              small: bool) -> None:
    """``rk4_lanes`` with its compile-time options chosen from the runtime ``frozen`` and
    ``small`` (``group_flags``'s ``rare``)."""
    if frozen:
        if small:
            rk4_lanes(G, nl, dt, x, u, p, ext, k1, k2, k3, k4, tmp, trig, w, True, True)
        else:
            rk4_lanes(G, nl, dt, x, u, p, ext, k1, k2, k3, k4, tmp, trig, w, True, False)
    elif small:
        rk4_lanes(G, nl, dt, x, u, p, ext, k1, k2, k3, k4, tmp, trig, w, False, True)
    else:
        rk4_lanes(G, nl, dt, x, u, p, ext, k1, k2, k3, k4, tmp, trig, w, False, False)


# a lone vehicle in a group of one lane: the rows of models.dynamics.ONE (state, command,
# parameters, external wrench), then the RK4 scratch
_ONE = ONE.regions
_X, _U, _P, _EXT = (_ONE["state"].start, _ONE["command"].start, _ONE["params"].start,
                    _ONE["external_wrench"].start)
STEP = L.Layout("rk4_one_vehicle", start=_ONE["external_wrench"].stop)
_K1 = STEP.add("k1", L.NX)
_K2 = STEP.add("k2", L.NX)
_K3 = STEP.add("k3", L.NX)
_K4 = STEP.add("k4", L.NX)
_T = STEP.add("stage_state", L.NX)
_TRIG = STEP.add("tilt_trig", 2 * L.NROTORS)
_WR = STEP.add("rotor_action", NACTION)
_ROWS = STEP.size


@jit_alloc
def rk4_step(x: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float) -> None:
    """Advance one vehicle's state ``x`` in place by ``dt`` seconds under command ``u``
    (see ``rk4_lanes``)."""
    G = one_vehicle_group(x, u, P, _ROWS)
    frozen, small = group_flags(G, 1, _P)
    rk4_group(G, 1, dt, _X, _U, _P, _EXT, _K1, _K2, _K3, _K4, _T, _TRIG, _WR, frozen, small)
    store_rows(G, 0, _X, x)


@jit_alloc
def _integrate(x: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float,
               out: np.ndarray) -> None:
    G = one_vehicle_group(x, u, P, _ROWS)
    frozen, small = group_flags(G, 1, _P)
    out[0] = x
    for k in range(1, out.shape[0]):
        rk4_group(G, 1, dt, _X, _U, _P, _EXT, _K1, _K2, _K3, _K4, _T, _TRIG, _WR, frozen, small)
        store_rows(G, 0, _X, out[k])


def integrate_open_loop(x0: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float,
                        n_steps: int) -> np.ndarray:
    """States ``(n_steps + 1, NX)`` under a constant command (for tests and analysis)."""
    x = np.array(x0, dtype=np.float64)
    out = np.empty((n_steps + 1, x.shape[0]))
    _integrate(x, np.asarray(u, dtype=np.float64), np.asarray(P, dtype=np.float64), dt, out)
    return out
