"""The compiled closed loop: reference, controller at its own rate (command held between
updates), plant integrated by RK4, failure checks, recording. One kernel serves one vehicle
(``run_closed_loop``) and a batch (``run_batch``, which calls it for each vehicle in
parallel; ``run_batch_serial`` on the calling thread), so a vehicle gives bit-for-bit the
same trajectory alone or in a batch.

The per-step kernels run without numba's runtime (``_jit.jit``): they allocate nothing and
do no reference counting; ``run_closed_loop`` allocates their scratch and checks the arrays'
shapes, since the kernels do no bounds checking.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .. import layout as L
from .._jit import jit, jit_alloc, jit_inline
from ..control.allocation import FLAG_ROTOR_LIMIT
from ..control.common import NC  # noqa: F401  (re-exported: the controller vector length)
from ..control.lqr import lqr_control
from ..control.smc import smc_control
from ..elementary import atan2
from ..frames import euler_quat_components
from ..references import reference
from .integrate import rk4_advance

CTRL_OPEN_LOOP, CTRL_SMC, CTRL_LQR = 0, 1, 2
CONTROLLER_KINDS = {"open_loop": CTRL_OPEN_LOOP, "smc": CTRL_SMC, "lqr": CTRL_LQR}

STATUS_OK, STATUS_NONFINITE, STATUS_OVERSPEED, STATUS_FLIP = 0, 1, 2, 3

# limits vector: cosine of the flip limit, 1 if a clipped rotor command ends the run,
# plant steps between summary samples
LIM_FLIP_COS, LIM_OVERSPEED_FAILS, LIM_SUMMARY_EVERY = 0, 1, 2
NLIM = 3

# summary vector: errors and actuator peaks sampled every LIM_SUMMARY_EVERY steps (at a
# controller update), allocation flags gathered at every controller update
(S_POS_SQ, S_POS_MAX, S_ATT_SQ, S_ATT_MAX, S_ROTOR_MAX, S_TILT_MAX, S_SAMPLES,
 S_FLAGS) = range(8)
NSUM = 8


@jit_inline
def control_step(kind: int, x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray,
                 u: np.ndarray, aux: np.ndarray) -> None:
    """Run controller ``kind`` once: write command ``u`` and diagnostics ``aux``."""
    if kind == CTRL_SMC:
        smc_control(x, r, P, C, u, aux)
    elif kind == CTRL_LQR:
        lqr_control(x, r, P, C, u, aux)
    else:
        for i in range(L.NU):
            u[i] = C[i]
        for i in range(L.NAUX):
            aux[i] = 0.0


@jit_inline
def apply_command(x: np.ndarray, u: np.ndarray, P: np.ndarray) -> None:
    """Ideal actuators reach their command at once: write it into the state."""
    if int(P[L.P_ROTOR_MODEL]) == L.ROTOR_IDEAL:
        for i in range(4):
            x[L.ROTOR0 + i] = u[L.CMD_ROTOR0 + i]
    if int(P[L.P_SERVO_MODEL]) == L.SERVO_IDEAL:
        for i in range(4):
            x[L.TILT0 + i] = u[L.CMD_TILT0 + i]
            x[L.TILT_RATE0 + i] = 0.0


NWORK = 6
"""Rows of the closed loop's scratch array ``work`` (``(NWORK, NX)``): RK4 stages 0-3, the
RK4 stage state 4, and row 5 caching the reference attitude's quaternion for the summary
(``[phi, theta, psi, qw, qx, qy, qz]`` of the last reference attitude seen; ``qw = 0``
marks it empty)."""


@jit_inline
def _summarise(x: np.ndarray, r: np.ndarray, summary: np.ndarray, cache: np.ndarray) -> None:
    e2 = 0.0
    for k in range(3):
        e2 += (x[L.PX + k] - r[L.R_POS0 + k]) ** 2
    summary[S_POS_SQ] += e2
    summary[S_POS_MAX] = max(summary[S_POS_MAX], math.sqrt(e2))
    qw, qx, qy, qz = x[L.QW], x[L.QX], x[L.QY], x[L.QZ]
    # attitude error: angle of R_ref^T R (rad), independent of the Euler split; the
    # reference's quaternion is recomputed only when its attitude changes
    a0, a1, a2 = r[L.R_ATT0], r[L.R_ATT0 + 1], r[L.R_ATT0 + 2]
    if cache[3] == 0.0 or cache[0] != a0 or cache[1] != a1 or cache[2] != a2:
        cache[0], cache[1], cache[2] = a0, a1, a2
        cache[3], cache[4], cache[5], cache[6] = euler_quat_components(a0, a1, a2)
    rw, rx, ry, rz = cache[3], cache[4], cache[5], cache[6]
    # q_ref^* (x) q = [ew, ev]; angle 2 atan2(|ev|, |ew|): accurate to about 1e-16 rad for
    # small errors, where 2 acos(ew) loses half the digits, and for a quaternion of any norm
    ew = rw * qw + rx * qx + ry * qy + rz * qz
    ex = rw * qx - qw * rx - (ry * qz - rz * qy)
    ey = rw * qy - qw * ry - (rz * qx - rx * qz)
    ez = rw * qz - qw * rz - (rx * qy - ry * qx)
    ang = 2.0 * atan2(math.sqrt(ex * ex + ey * ey + ez * ez), abs(ew))
    summary[S_ATT_SQ] += ang * ang
    summary[S_ATT_MAX] = max(summary[S_ATT_MAX], ang)
    for i in range(4):
        summary[S_ROTOR_MAX] = max(summary[S_ROTOR_MAX], x[L.ROTOR0 + i])
        summary[S_TILT_MAX] = max(summary[S_TILT_MAX], abs(x[L.TILT0 + i]))
    summary[S_SAMPLES] += 1.0


@jit_inline
def _flags(kind: int, aux: np.ndarray) -> int:
    if kind == CTRL_LQR:
        return int(aux[6])
    if kind == CTRL_SMC:
        return int(aux[7])
    return 0


@jit_inline
def _check(x: np.ndarray, P: np.ndarray, limits: np.ndarray) -> int:
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return STATUS_NONFINITE
    for i in range(4):
        if x[L.ROTOR0 + i] > P[L.P_NMAX] * (1.0 + 1e-6):
            return STATUS_OVERSPEED
    qx, qy = x[L.QX], x[L.QY]
    r33 = 1.0 - 2.0 * (qx * qx + qy * qy)   # cosine of the tilt of body z from world z
    if r33 < limits[LIM_FLIP_COS]:
        return STATUS_FLIP
    return STATUS_OK


@jit_alloc
def run_closed_loop(x: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray,
                    ref_kind: int, Rp: np.ndarray, dt: float, n_steps: int,
                    ctrl_every: int, rec_every: int, limits: np.ndarray,
                    rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                    rec_aux: np.ndarray, summary: np.ndarray) -> tuple[int, int, int]:
    """Simulate one vehicle from state ``x`` (changed in place to the final state).

    Samples ``k = 0, rec_every, 2 rec_every, ...`` (time ``k dt``) go into ``rec_*``
    (``rec_every = 0``: record nothing); at a failure the failing state is recorded too.
    ``summary`` is zeroed first. Returns ``(status, steps_done, samples_recorded)``.
    """
    if limits.shape[0] != NLIM:
        raise ValueError("limits must have NLIM entries")
    if (x.shape[0] != L.NX or rec_x.shape[1] != L.NX or rec_u.shape[1] != L.NU
            or rec_r.shape[1] != L.NR or rec_aux.shape[1] != L.NAUX or summary.shape[0] != NSUM
            or rec_u.shape[0] < rec_x.shape[0] or rec_r.shape[0] < rec_x.shape[0]
            or rec_aux.shape[0] < rec_x.shape[0]):
        raise ValueError("state, recording or summary array of the wrong shape")
    u = np.zeros(L.NU)
    aux = np.zeros(L.NAUX)
    r = np.zeros(L.NR)
    work = np.zeros((NWORK, L.NX))
    summary[:] = 0.0
    return run_segment(x, P, ctrl_kind, C, ref_kind, Rp, dt, 0, n_steps, True, ctrl_every,
                       rec_every, limits, rec_x, rec_u, rec_r, rec_aux, 0, summary, u, aux,
                       r, work)


@jit_inline
def _record(n: int, x: np.ndarray, u: np.ndarray, r: np.ndarray, aux: np.ndarray,
            rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
            rec_aux: np.ndarray) -> None:
    for i in range(L.NX):
        rec_x[n, i] = x[i]
    for i in range(L.NU):
        rec_u[n, i] = u[i]
    for i in range(L.NR):
        rec_r[n, i] = r[i]
    for i in range(L.NAUX):
        rec_aux[n, i] = aux[i]


@jit
def run_segment(x: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray,
                ref_kind: int, Rp: np.ndarray, dt: float, k0: int, n_steps: int,
                last: bool, ctrl_every: int, rec_every: int, limits: np.ndarray,
                rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                rec_aux: np.ndarray, n_rec: int, summary: np.ndarray, u: np.ndarray,
                aux: np.ndarray, r: np.ndarray, work: np.ndarray) -> tuple[int, int, int]:
    """Steps ``k0 .. n_steps`` of ``run_closed_loop``, resumable: ``u``/``aux`` hold the
    command between calls, ``n_rec`` counts samples already in ``rec_*``. A sample is taken
    after the controller update of its step, so the sample at a segment's end ``n_steps`` is
    taken by the next segment, at its ``k0``; only the run's ``last`` segment records its
    end. The arrays' shapes are not checked here (``run_closed_loop`` does). ``r`` (``NR``)
    and ``work``
    (``(NWORK, NX)``, zeroed before the first segment) are scratch: this kernel allocates
    nothing."""
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    cap = rec_x.shape[0]
    summary_every = max(int(limits[LIM_SUMMARY_EVERY]), 1)
    status = STATUS_OK
    k = k0
    while True:
        t = k * dt
        do_ctrl = (k % ctrl_every == 0) and k < n_steps
        do_rec = (rec_every > 0 and k % rec_every == 0 and n_rec < cap
                  and (k < n_steps or last))
        if do_ctrl or do_rec:
            reference(t, ref_kind, Rp, r)
        if do_ctrl:
            control_step(ctrl_kind, x, r, P, C, u, aux)
            if limits[LIM_OVERSPEED_FAILS] != 0.0 and (_flags(ctrl_kind, aux)
                                                       & FLAG_ROTOR_LIMIT):
                status = STATUS_OVERSPEED
            for i in range(L.NU):
                if not math.isfinite(u[i]):
                    status = STATUS_NONFINITE
            apply_command(x, u, P)
            summary[S_FLAGS] = float(int(summary[S_FLAGS]) | _flags(ctrl_kind, aux))
            if k % summary_every == 0:
                _summarise(x, r, summary, work[5])
        if do_rec or (status != STATUS_OK and n_rec < cap):
            _record(n_rec, x, u, r, aux, rec_x, rec_u, rec_r, rec_aux)
            n_rec += 1
        if status != STATUS_OK or k >= n_steps:
            break
        rk4_advance(x, u, P, dt, k1, k2, k3, k4, tmp)
        k += 1
        status = _check(x, P, limits)
        if status != STATUS_OK:
            if n_rec < cap:
                reference(k * dt, ref_kind, Rp, r)
                _record(n_rec, x, u, r, aux, rec_x, rec_u, rec_r, rec_aux)
                n_rec += 1
            break
    return status, k, n_rec


@jit_alloc
def _run_vehicle(b: int, X: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray,
                 ref_kind: int, Rp: np.ndarray, dt: float, n_steps: int, ctrl_every: int,
                 rec_every: int, limits: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray,
                 rec_r: np.ndarray, rec_aux: np.ndarray, summary: np.ndarray,
                 status: np.ndarray, steps: np.ndarray, n_rec: np.ndarray) -> None:
    s, k, n = run_closed_loop(X[b], P[b], ctrl_kind, C[b], ref_kind, Rp[b], dt, n_steps,
                              ctrl_every, rec_every, limits, rec_x[b], rec_u[b], rec_r[b],
                              rec_aux[b], summary[b])
    status[b] = s
    steps[b] = k
    n_rec[b] = n


@numba.njit(cache=True, parallel=True, nogil=True)
def run_batch(X: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray, ref_kind: int,
              Rp: np.ndarray, dt: float, n_steps: int, ctrl_every: int, rec_every: int,
              limits: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
              rec_aux: np.ndarray, summary: np.ndarray, status: np.ndarray,
              steps: np.ndarray, n_rec: np.ndarray) -> None:
    """``run_closed_loop`` for every row of ``X`` (changed in place), in parallel threads.

    Per-vehicle arrays have a leading batch axis; ``rec_*`` may have a zero-length sample
    axis to keep only ``summary`` and the final states.
    """
    for b in numba.prange(X.shape[0]):
        _run_vehicle(b, X, P, ctrl_kind, C, ref_kind, Rp, dt, n_steps, ctrl_every, rec_every,
                     limits, rec_x, rec_u, rec_r, rec_aux, summary, status, steps, n_rec)


@jit_alloc
def run_batch_serial(X: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray,
                     ref_kind: int, Rp: np.ndarray, dt: float, n_steps: int,
                     ctrl_every: int, rec_every: int, limits: np.ndarray,
                     rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                     rec_aux: np.ndarray, summary: np.ndarray, status: np.ndarray,
                     steps: np.ndarray, n_rec: np.ndarray) -> None:
    """``run_batch`` on the calling thread. For a single vehicle, handing the work to a
    worker thread costs more than it saves: through the parallel kernel a 2,000-step run
    took anywhere from 1.3 to 5.6 ms here (waking the thread), on this thread 1.3 ms."""
    for b in range(X.shape[0]):
        _run_vehicle(b, X, P, ctrl_kind, C, ref_kind, Rp, dt, n_steps, ctrl_every, rec_every,
                     limits, rec_x, rec_u, rec_r, rec_aux, summary, status, steps, n_rec)
