"""Fixed-step classical Runge-Kutta (RK4) for the plant, with the command held (zero-order
hold) over the step. The quaternion is renormalised after each step (a projection onto the
unit sphere that leaves the order of the method unchanged)."""

from __future__ import annotations

import math

import numpy as np

from .. import layout as L
from .._jit import jit, jit_inline
from ..models.dynamics import actuator_wrench, actuators_frozen, rigid_body_derivative


@jit
def rk4_step(x: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float, work: np.ndarray) -> None:
    """Advance ``x`` in place by ``dt`` seconds. ``work`` is scratch of shape ``(5, NX)``.

    The plant's derivative is ``models.dynamics.derivative``. With ideal actuators (no
    actuator dynamics) the rotors' action on the body and the (zero) actuator rates are
    constant over the step: they are computed once, at its start, and reused in every stage,
    and the actuator slots (zero derivative) are left as they are.
    """
    rk4_advance(x, u, P, dt, work[0], work[1], work[2], work[3], work[4])


@jit_inline
def rk4_advance(x: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float, k1: np.ndarray,
                k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, tmp: np.ndarray) -> None:
    """``rk4_step`` for the kernels, with five scratch arrays of length ``NX`` (the hot
    loop allocates them once and makes no views)."""
    w = actuator_wrench(x, u, P, k1)
    if actuators_frozen(P):
        _stages(x, P, w, dt, k1, k2, k3, k4, tmp, L.RIGID_END, False, u)
    else:
        _stages(x, P, w, dt, k1, k2, k3, k4, tmp, L.NX, True, u)
    nrm = math.sqrt(x[L.QW] ** 2 + x[L.QX] ** 2 + x[L.QY] ** 2 + x[L.QZ] ** 2)
    if nrm > 0.0:
        for i in range(L.QW, L.QZ + 1):
            x[i] /= nrm


@jit_inline
def _stages(x: np.ndarray, P: np.ndarray, w: tuple[float, ...], dt: float, k1: np.ndarray,
            k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, tmp: np.ndarray, n: int,
            actuated: bool, u: np.ndarray) -> None:
    # slots 0:n are integrated; inlined at both call sites in rk4_advance, so n is a constant
    # there (loops of known length compile far better: no vector loads of just-stored
    # scalars)
    rigid_body_derivative(x, P, w, k1)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * dt * k1[i]
    if actuated:
        w = actuator_wrench(tmp, u, P, k2)
    rigid_body_derivative(tmp, P, w, k2)
    for i in range(n):
        tmp[i] = x[i] + 0.5 * dt * k2[i]
    if actuated:
        w = actuator_wrench(tmp, u, P, k3)
    rigid_body_derivative(tmp, P, w, k3)
    for i in range(n):
        tmp[i] = x[i] + dt * k3[i]
    if actuated:
        w = actuator_wrench(tmp, u, P, k4)
    rigid_body_derivative(tmp, P, w, k4)
    for i in range(n):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def integrate_open_loop(x0: np.ndarray, u: np.ndarray, P: np.ndarray, dt: float,
                        n_steps: int) -> np.ndarray:
    """States ``(n_steps + 1, NX)`` under a constant command (for tests and analysis)."""
    x = np.array(x0, dtype=np.float64)
    out = np.empty((n_steps + 1, x.shape[0]))
    out[0] = x
    work = np.empty((5, x.shape[0]))
    u = np.asarray(u, dtype=np.float64)
    for k in range(n_steps):
        rk4_step(x, u, P, dt, work)
        out[k + 1] = x
    return out
