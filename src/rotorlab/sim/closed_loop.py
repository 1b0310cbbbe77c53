"""The compiled closed loop: reference, controller at its own rate (command held between
updates), plant integrated by RK4, failure checks, recording.

One kernel, ``run_group``, flies a group of up to ``layout.LANES`` vehicles in lock step:
every vector of every vehicle is a row of one flat array (``G_*`` below), and each part of a
step (reference, controller, command, RK4 stages, checks) is a loop over the group's lanes
that LLVM compiles to SIMD instructions, several vehicles per instruction. Vehicles fail
alone: a failing vehicle is retired (its final state, summary, status and step count written
out) and its lane goes on computing from a harmless state whose results nobody reads. A
single run is a group of one lane (``run_closed_loop``, ``simulate``); a batch is split into
groups shared out among threads (``run_batch``; with ``parallel=False`` on the calling
thread).
The arithmetic of a lane does not depend on the others or on the lane's position, so a
vehicle gives bit-for-bit the same trajectory alone or in a batch.

The per-step kernels run without numba's runtime (``_jit.jit``): they allocate nothing and
do no reference counting; the batch drivers allocate the group arrays and check the arrays'
shapes, since the kernels do no bounds checking.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .. import layout as L
from .._jit import jit, jit_alloc, jit_inline
from ..control.allocation import FLAG_ROTOR_LIMIT
from ..control.base import CONTROLLERS
from ..elementary import atan2
from ..frames import euler_quat_components
from ..group import (G_ALLOC, G_AUX, G_C, G_CACHE, G_CFLAGS, G_CHK, G_CIN, G_CS, G_DP, G_DS, G_EXT,
                     G_K1, G_K2, G_K3, G_K4, G_LIVE, G_MEAS, G_OBS, G_P, G_R, G_ROWS, G_RP,
                     G_STATUS, G_SUM, G_T, G_TRIG, G_U, G_W, G_X, at, load_rows, store_rows)
from ..layout import (LIM_FLIP_COS, LIM_GROUND_Z, LIM_OVERSPEED_FAILS, LIM_POS_ERR_SQ,
                      LIM_SPEED_SQ, LIM_SUMMARY_EVERY, NLIM, NSUM,
                      S_ATT_MAX, S_ATT_SQ, S_FLAGS, S_POS_MAX, S_POS_SQ, S_ROTOR_MAX,
                      S_SAMPLES, S_SATURATED, S_TILT_MAX)
from ..models.dynamics import attitude_state
from ..references import REFERENCES
from ..sensors import measure, restore, sensors_on
from .dispatch import (call_keyed, control_step, disturbance_step, kernel_key,
                       reference_step)
from .integrate import group_flags, rk4_group

CONTROLLER_KINDS = {name: CONTROLLERS.code(name) for name in CONTROLLERS.names()}
"""Kernel code of each registered built-in controller (its registration index)."""
CTRL_OPEN_LOOP, CTRL_SMC, CTRL_LQR = (CONTROLLER_KINDS["open_loop"], CONTROLLER_KINDS["smc"],
                                      CONTROLLER_KINDS["lqr"])
REFERENCE_KINDS = {name: REFERENCES.code(name) for name in REFERENCES.names()}

STATUS_OK, STATUS_NONFINITE, STATUS_OVERSPEED, STATUS_FLIP = 0, 1, 2, 3
STATUS_DIVERGED, STATUS_CRASHED = 4, 5
"""Kernel status codes (``results.Status`` by ``results._STATUS_CODES``)."""

W = L.LANES


@jit_inline
def _apply_rotor(G: np.ndarray, l: int, i: int, rotor_ideal: bool, servo_ideal: bool) -> None:
    n = G[at(G_X + L.ROTOR0 + i, l)]
    a = G[at(G_X + L.TILT0 + i, l)]
    rate = G[at(G_X + L.TILT_RATE0 + i, l)]
    G[at(G_X + L.ROTOR0 + i, l)] = (G[at(G_U + L.CMD_ROTOR0 + i, l)]
                                             if rotor_ideal else n)
    G[at(G_X + L.TILT0 + i, l)] = (G[at(G_U + L.CMD_TILT0 + i, l)]
                                            if servo_ideal else a)
    G[at(G_X + L.TILT_RATE0 + i, l)] = 0.0 if servo_ideal else rate


@jit_inline
def apply_command(G: np.ndarray, l: int) -> None:
    """Ideal actuators reach their command at once: write it into the state (the rotors
    unrolled by hand, so that a loop of it over the lanes vectorises)."""
    rotor_ideal = int(G[at(G_P + L.P_ROTOR_MODEL, l)]) == L.ROTOR_IDEAL
    servo_ideal = int(G[at(G_P + L.P_SERVO_MODEL, l)]) == L.SERVO_IDEAL
    _apply_rotor(G, l, 0, rotor_ideal, servo_ideal)
    _apply_rotor(G, l, 1, rotor_ideal, servo_ideal)
    _apply_rotor(G, l, 2, rotor_ideal, servo_ideal)
    _apply_rotor(G, l, 3, rotor_ideal, servo_ideal)


@jit_inline
def _summarise(G: np.ndarray, l: int) -> None:
    x, r, sm, cache = G_X, G_R, G_SUM, G_CACHE
    e2 = 0.0
    for k in range(3):
        e2 += (G[at(x + L.PX + k, l)] - G[at(r + L.R_POS0 + k, l)]) ** 2
    G[at(sm + S_POS_SQ, l)] += e2
    G[at(sm + S_POS_MAX, l)] = max(G[at(sm + S_POS_MAX, l)], math.sqrt(e2))
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    # attitude error: angle of R_ref^T R (rad), independent of the Euler split; the
    # reference's quaternion is recomputed only when its attitude changes
    a0, a1 = G[at(r + L.R_ATT0, l)], G[at(r + L.R_ATT0 + 1, l)]
    a2 = G[at(r + L.R_ATT0 + 2, l)]
    if (G[at(cache + 3, l)] == 0.0 or G[at(cache, l)] != a0
            or G[at(cache + 1, l)] != a1 or G[at(cache + 2, l)] != a2):
        G[at(cache, l)], G[at(cache + 1, l)], G[at(cache + 2, l)] = a0, a1, a2
        c = euler_quat_components(a0, a1, a2)
        for k in range(4):
            G[at(cache + 3 + k, l)] = c[k]
    rw, rx = G[at(cache + 3, l)], G[at(cache + 4, l)]
    ry, rz = G[at(cache + 5, l)], G[at(cache + 6, l)]
    # q_ref^* (x) q = [ew, ev]; angle 2 atan2(|ev|, |ew|): accurate to about 1e-16 rad for
    # small errors, where 2 acos(ew) loses half the digits, and for a quaternion of any norm
    ew = rw * qw + rx * qx + ry * qy + rz * qz
    ex = rw * qx - qw * rx - (ry * qz - rz * qy)
    ey = rw * qy - qw * ry - (rz * qx - rx * qz)
    ez = rw * qz - qw * rz - (rx * qy - ry * qx)
    ang = 2.0 * atan2(math.sqrt(ex * ex + ey * ey + ez * ez), abs(ew))
    G[at(sm + S_ATT_SQ, l)] += ang * ang
    G[at(sm + S_ATT_MAX, l)] = max(G[at(sm + S_ATT_MAX, l)], ang)
    for i in range(4):
        G[at(sm + S_ROTOR_MAX, l)] = max(G[at(sm + S_ROTOR_MAX, l)],
                                            G[at(x + L.ROTOR0 + i, l)])
        G[at(sm + S_TILT_MAX, l)] = max(G[at(sm + S_TILT_MAX, l)],
                                           abs(G[at(x + L.TILT0 + i, l)]))
    G[at(sm + S_SAMPLES, l)] += 1.0


@jit_alloc
def summary_sample(x: np.ndarray, r: np.ndarray, summary: np.ndarray) -> None:
    """Add one sample of state ``x`` against reference ``r`` to ``summary`` (``S_*``), as the
    closed loop does at each summary step."""
    G = np.zeros(G_ROWS * W)
    load_rows(G, 0, G_X, x)
    load_rows(G, 0, G_R, r)
    load_rows(G, 0, G_SUM, summary)
    _summarise(G, 0)
    store_rows(G, 0, G_SUM, summary)


@jit_inline
def _check(G: np.ndarray, nl: int, flip_cos: float, pos_err_sq: float, speed_sq: float,
           ground_z: float) -> None:
    """Status code of each lane's state into row ``G_CHK`` (``STATUS_*``), after a plant
    step: ``NONFINITE`` (any state non-finite), else ``ROTOR_OVERSPEED`` (a rotor above its
    maximum speed), else ``CRASHED`` (below the ground plane, ``z > ground_z``), else
    ``FLIP`` (body z tilted past the flip limit, cosine ``flip_cos``), else ``DIVERGED``
    (squared position error above ``pos_err_sq`` or squared speed above ``speed_sq``),
    else ``OK``. A limit of ``inf`` never fails; NaN fails as ``NONFINITE`` (every
    comparison with it is false).

    The position error is measured against the reference in rows ``G_R``, which hold the
    reference of the last controller update (the command's): between updates, a moving
    reference is compared where it was then, at most one controller period old, which a
    limit of tens of metres does not notice.

    The loops run over the lanes innermost and every lane computes every test (selects,
    no early exit), so that they vectorise."""
    for l in range(nl):
        G[at(G_CHK, l)] = 0.0
    for i in range(L.NX):
        for l in range(nl):
            bad = not math.isfinite(G[at(G_X + i, l)])
            G[at(G_CHK, l)] = 1.0 if bad else G[at(G_CHK, l)]
    for l in range(nl):
        nmax = G[at(G_P + L.P_NMAX, l)] * (1.0 + 1e-6)
        over = ((G[at(G_X + L.ROTOR0, l)] > nmax) | (G[at(G_X + L.ROTOR0 + 1, l)] > nmax)
                | (G[at(G_X + L.ROTOR0 + 2, l)] > nmax)
                | (G[at(G_X + L.ROTOR0 + 3, l)] > nmax))
        qx, qy = G[at(G_X + L.QX, l)], G[at(G_X + L.QY, l)]
        r33 = 1.0 - 2.0 * (qx * qx + qy * qy)   # cosine of the tilt of body z from world z
        ex = G[at(G_X + L.PX, l)] - G[at(G_R + L.R_POS0, l)]
        ey = G[at(G_X + L.PY, l)] - G[at(G_R + L.R_POS0 + 1, l)]
        ez = G[at(G_X + L.PZ, l)] - G[at(G_R + L.R_POS0 + 2, l)]
        vx, vy, vz = G[at(G_X + L.VX, l)], G[at(G_X + L.VY, l)], G[at(G_X + L.VZ, l)]
        lost = ((ex * ex + ey * ey + ez * ez > pos_err_sq)
                | (vx * vx + vy * vy + vz * vz > speed_sq))
        code = STATUS_DIVERGED if lost else STATUS_OK
        code = STATUS_FLIP if r33 < flip_cos else code
        code = STATUS_CRASHED if G[at(G_X + L.PZ, l)] > ground_z else code
        code = STATUS_OVERSPEED if over else code
        G[at(G_CHK, l)] = STATUS_NONFINITE if G[at(G_CHK, l)] != 0.0 else code


@jit_inline
def _check_command(G: np.ndarray, nl: int) -> None:
    """Row ``G_CHK`` of each lane: 0 when its command and its controller's diagnostics
    (``G_AUX``: ``lyapunov_V``, ...) are all finite, else NaN, after a controller update
    (``x * 0`` is 0 for a finite ``x`` and NaN for inf or NaN; the loops run over the lanes
    innermost, with no branch, so that they vectorise)."""
    for l in range(nl):
        G[at(G_CHK, l)] = 0.0
    for i in range(L.NU):
        for l in range(nl):
            G[at(G_CHK, l)] += G[at(G_U + i, l)] * 0.0
    for i in range(L.NAUX):
        for l in range(nl):
            G[at(G_CHK, l)] += G[at(G_AUX + i, l)] * 0.0


@jit_inline
def _record(G: np.ndarray, l: int, b: int, n: int, rec_x: np.ndarray, rec_u: np.ndarray,
            rec_r: np.ndarray, rec_aux: np.ndarray, rec_m: np.ndarray) -> None:
    for i in range(L.NX):
        rec_x[b, n, i] = G[at(G_X + i, l)]
    for i in range(L.NU):
        rec_u[b, n, i] = G[at(G_U + i, l)]
    for i in range(L.NR):
        rec_r[b, n, i] = G[at(G_R + i, l)]
    for i in range(L.NREC_AUX):             # G_AUX, then G_ALLOC
        rec_aux[b, n, i] = G[at(G_AUX + i, l)]
    if rec_m.shape[1] > 0:                  # what the controller saw (sensors)
        for i in range(L.NMEAS):
            rec_m[b, n, i] = G[at(G_MEAS + i, l)]


@jit_inline
def _retire(G: np.ndarray, l: int, b: int, k: int, X: np.ndarray, summary: np.ndarray,
            status: np.ndarray, steps: np.ndarray, failed: bool) -> None:
    # the vehicle in lane l is done at step k: write out what it leaves; a failed one's
    # lane flies on from rest at the origin (finite numbers, read by nobody)
    for i in range(L.NX):
        X[b, i] = G[at(G_X + i, l)]
    for i in range(NSUM):
        summary[b, i] = G[at(G_SUM + i, l)]
    status[b] = int(G[at(G_STATUS, l)])
    steps[b] = k
    G[at(G_LIVE, l)] = 0.0
    if failed:
        for i in range(L.NX):
            G[at(G_X + i, l)] = 0.0
        G[at(G_X + L.QW, l)] = 1.0


@jit
def run_group(G: np.ndarray, nl: int, b0: int, key: str, ctrl_kind: int, ref_kind: int,
              dt: float,
              k0: int, n_steps: int, last: bool, ctrl_every: int, rec_every: int,
              limits: np.ndarray, X: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray,
              rec_r: np.ndarray, rec_aux: np.ndarray, rec_m: np.ndarray,
              summary: np.ndarray, status: np.ndarray, steps: np.ndarray,
              n_rec: np.ndarray) -> int:
    """Steps ``k0 .. n_steps`` of the vehicles ``b0 .. b0 + nl`` in lanes ``0:nl`` of group
    array ``G`` (``new_group``); returns the step reached. ``key`` is
    ``dispatch.kernel_key()`` (the registered plug-ins); ``ctrl_kind`` and ``ref_kind`` the
    controller's and the reference's registration index.

    Samples ``k = 0, rec_every, 2 rec_every, ...`` (time ``k dt``) go into ``rec_*[b]``
    (``rec_every = 0``: record nothing; at most ``rec_x.shape[1]`` per vehicle, counted in
    ``n_rec[b]``); at a failure the failing state is recorded too. ``rec_m[b]`` receives
    what the controller saw at the last update (``sensors``), unless its sample axis is
    empty. A sample is taken after the controller update of its step. Resumable: ``G``
    keeps everything between calls, so a run may be cut into segments; the sample at a
    segment's end ``n_steps`` is taken by the next segment, at its ``k0``, and only the
    run's ``last`` segment records its end and retires the vehicles still flying
    (``X[b]``, ``summary[b]``, ``status[b]``, ``steps[b]`` are written when a vehicle is
    retired). The arrays' shapes are not checked here (``run_batch`` does)."""
    numba.literally(key)
    cap = rec_x.shape[1]
    summary_every = max(int(limits[LIM_SUMMARY_EVERY]), 1)
    flip_cos = limits[LIM_FLIP_COS]
    overspeed_fails = limits[LIM_OVERSPEED_FAILS] != 0.0
    pos_err_sq, speed_sq = limits[LIM_POS_ERR_SQ], limits[LIM_SPEED_SQ]
    ground_z = limits[LIM_GROUND_Z]
    frozen, small = group_flags(G, nl, G_P)
    sensing = sensors_on(G, nl)
    live = 0
    for l in range(nl):
        live += int(G[at(G_LIVE, l)])
    k = k0
    while live > 0:
        t = k * dt
        do_ctrl = (k % ctrl_every == 0) and k < n_steps
        do_rec = rec_every > 0 and k % rec_every == 0 and (k < n_steps or last)
        if do_ctrl or do_rec:
            for l in range(nl):
                reference_step(key, ref_kind, t, G, l, G_RP, G_R)
        failing = False
        if do_ctrl:
            if sensing:
                measure(G, nl, k, ctrl_every)
            control_step(key, ctrl_kind, G, nl)
            if sensing:
                restore(G, nl)
            _check_command(G, nl)
            for l in range(nl):
                code = STATUS_OK
                fl = int(G[at(G_CFLAGS, l)])
                if overspeed_fails and (fl & FLAG_ROTOR_LIMIT):
                    code = STATUS_OVERSPEED
                if G[at(G_CHK, l)] != 0.0:
                    code = STATUS_NONFINITE
                G[at(G_STATUS, l)] = code
                failing = failing or (code != STATUS_OK and G[at(G_LIVE, l)] != 0.0)
                s = G_SUM + S_FLAGS
                G[at(s, l)] = float(int(G[at(s, l)]) | fl)
                G[at(G_SUM + S_SATURATED, l)] += 1.0 if G[at(G_ALLOC, l)] != 0.0 else 0.0
            for l in range(nl):
                apply_command(G, l)
            if k % summary_every == 0:
                for l in range(nl):
                    _summarise(G, l)
        if do_rec or failing:
            for l in range(nl):
                b = b0 + l
                if G[at(G_LIVE, l)] != 0.0 and n_rec[b] < cap and (
                        do_rec or G[at(G_STATUS, l)] != STATUS_OK):
                    _record(G, l, b, n_rec[b], rec_x, rec_u, rec_r, rec_aux, rec_m)
                    n_rec[b] += 1
        if failing:
            for l in range(nl):
                if G[at(G_LIVE, l)] != 0.0 and G[at(G_STATUS, l)] != STATUS_OK:
                    _retire(G, l, b0 + l, k, X, summary, status, steps, True)
                    live -= 1
        if live == 0 or k >= n_steps:
            break
        disturbance_step(key, t, G, nl)
        rk4_group(G, nl, dt, G_X, G_U, G_P, G_EXT, G_K1, G_K2, G_K3, G_K4, G_T, G_TRIG, G_W,
                  frozen, small)
        k += 1
        _check(G, nl, flip_cos, pos_err_sq, speed_sq, ground_z)
        for l in range(nl):
            if G[at(G_CHK, l)] != STATUS_OK and G[at(G_LIVE, l)] != 0.0:
                b = b0 + l
                G[at(G_STATUS, l)] = G[at(G_CHK, l)]
                if n_rec[b] < cap:
                    reference_step(key, ref_kind, k * dt, G, l, G_RP, G_R)
                    _record(G, l, b, n_rec[b], rec_x, rec_u, rec_r, rec_aux, rec_m)
                    n_rec[b] += 1
                _retire(G, l, b, k, X, summary, status, steps, True)
                live -= 1
    if last and k >= n_steps:
        for l in range(nl):
            if G[at(G_LIVE, l)] != 0.0:
                _retire(G, l, b0 + l, k, X, summary, status, steps, False)
    return k


@jit
def fill_group(G: np.ndarray, X: np.ndarray, P: np.ndarray, C: np.ndarray, Rp: np.ndarray,
               D: np.ndarray, b0: int, nl: int) -> None:
    """Reset group array ``G`` (``G_ROWS * LANES``) to the vehicles ``b0 .. b0 + nl`` of the
    batch arrays ``X`` (states), ``P`` (plant parameters), ``C`` (controller vectors), ``Rp``
    (reference parameters) and ``D`` (disturbance parameters) in lanes ``0:nl``, all flying,
    controller and disturbance states and summaries zero, no external wrench."""
    for i in range(G.shape[0]):
        G[i] = 0.0
    for l in range(nl):
        b = b0 + l
        load_rows(G, l, G_X, X[b])
        load_rows(G, l, G_P, P[b])
        load_rows(G, l, G_C, C[b])
        load_rows(G, l, G_RP, Rp[b])
        load_rows(G, l, G_DP, D[b])
        G[at(G_LIVE, l)] = 1.0
    for k in range(L.NEXT):
        for l in range(W):
            G[at(G_EXT + k, l)] = L.EXT_NONE


def new_group(X: np.ndarray, P: np.ndarray, C: np.ndarray, Rp: np.ndarray, D: np.ndarray,
              b0: int, nl: int) -> np.ndarray:
    """A group array (``group.GROUP``) filled by ``fill_group``."""
    G = np.empty(G_ROWS * W)
    fill_group(G, X, P, C, Rp, D, b0, nl)
    return G


@jit
def _run_group_of(g: int, G: np.ndarray, X: np.ndarray, P: np.ndarray, key: str,
                  ctrl_kind: int, C: np.ndarray, ref_kind: int, Rp: np.ndarray,
                  D: np.ndarray, dt: float, n_steps: int, ctrl_every: int, rec_every: int,
                  limits: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray,
                  rec_r: np.ndarray, rec_aux: np.ndarray, rec_m: np.ndarray,
                  summary: np.ndarray, status: np.ndarray, steps: np.ndarray,
                  n_rec: np.ndarray) -> None:
    # group g of the batch, flown in the thread's own group array G
    b0 = g * W
    nl = min(W, X.shape[0] - b0)
    fill_group(G, X, P, C, Rp, D, b0, nl)
    for l in range(nl):
        n_rec[b0 + l] = 0
    run_group(G, nl, b0, key, ctrl_kind, ref_kind, dt, 0, n_steps, True, ctrl_every,
              rec_every, limits, X, rec_x, rec_u, rec_r, rec_aux, rec_m, summary, status,
              steps, n_rec)


def check_batch_arrays(X: np.ndarray, P: np.ndarray, C: np.ndarray, Rp: np.ndarray,
                       D: np.ndarray, limits: np.ndarray, rec_x: np.ndarray,
                       rec_u: np.ndarray, rec_r: np.ndarray, rec_aux: np.ndarray,
                       summary: np.ndarray, status: np.ndarray, steps: np.ndarray,
                       n_rec: np.ndarray, rec_m: np.ndarray | None = None) -> None:
    """Raise ``ValueError`` unless the batch arrays have the shapes and types the kernels
    assume (they do no bounds checking); ``rec_m`` (the measurements, ``(B, cap, NMEAS)``)
    may have an empty sample axis."""
    n = X.shape[0]
    want = {"X": (X, (n, L.NX)), "P": (P, (n, L.NP)), "C": (C, (n, L.NC)),
            "Rp": (Rp, (n, L.NRP)), "D": (D, (n, L.NDP)), "limits": (limits, (NLIM,)),
            "summary": (summary, (n, NSUM))}
    cap = rec_x.shape[1] if rec_x.ndim == 3 else -1
    want.update({"rec_x": (rec_x, (n, cap, L.NX)), "rec_u": (rec_u, (n, cap, L.NU)),
                 "rec_r": (rec_r, (n, cap, L.NR)), "rec_aux": (rec_aux, (n, cap, L.NREC_AUX))})
    if rec_m is not None:
        want["rec_m"] = (rec_m, (n, cap if rec_m.ndim == 3 and rec_m.shape[1] else 0,
                                 L.NMEAS))
    for name, (a, shape) in want.items():
        if a.shape != shape or a.dtype != np.float64 or not a.flags.c_contiguous:
            raise ValueError(f"{name} must be a C-contiguous float64 array of shape {shape}, "
                             f"got {a.dtype} {a.shape}")
    for name, a in (("status", status), ("steps", steps), ("n_rec", n_rec)):
        if a.shape != (n,) or a.dtype != np.int64:
            raise ValueError(f"{name} must be an int64 array of shape ({n},)")


@numba.njit(cache=True, parallel=True, nogil=True)
def _run_batch_parallel(X: np.ndarray, P: np.ndarray, key: str, ctrl_kind: int,
                        C: np.ndarray, ref_kind: int, Rp: np.ndarray, D: np.ndarray,
                        dt: float, n_steps: int, ctrl_every: int, rec_every: int,
                        limits: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray,
                        rec_r: np.ndarray, rec_aux: np.ndarray, rec_m: np.ndarray,
                        summary: np.ndarray, status: np.ndarray, steps: np.ndarray,
                        n_rec: np.ndarray, n_workers: int) -> None:
    # worker t flies groups t, t + n_workers, ... in one group array of its own (memory
    # stays bounded whatever the batch size)
    numba.literally(key)
    n_groups = (X.shape[0] + W - 1) // W
    for t in numba.prange(n_workers):
        G = np.empty(G_ROWS * W)
        for g in range(t, n_groups, n_workers):
            _run_group_of(g, G, X, P, key, ctrl_kind, C, ref_kind, Rp, D, dt, n_steps,
                          ctrl_every, rec_every, limits, rec_x, rec_u, rec_r, rec_aux,
                          rec_m, summary, status, steps, n_rec)


@jit_alloc
def _run_batch_serial(X: np.ndarray, P: np.ndarray, key: str, ctrl_kind: int, C: np.ndarray,
                      ref_kind: int, Rp: np.ndarray, D: np.ndarray, dt: float, n_steps: int,
                      ctrl_every: int, rec_every: int, limits: np.ndarray,
                      rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                      rec_aux: np.ndarray, rec_m: np.ndarray, summary: np.ndarray,
                      status: np.ndarray, steps: np.ndarray, n_rec: np.ndarray) -> None:
    numba.literally(key)
    G = np.empty(G_ROWS * W)
    for g in range((X.shape[0] + W - 1) // W):
        _run_group_of(g, G, X, P, key, ctrl_kind, C, ref_kind, Rp, D, dt, n_steps,
                      ctrl_every, rec_every, limits, rec_x, rec_u, rec_r, rec_aux, rec_m,
                      summary, status, steps, n_rec)


def run_batch(X: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray, ref_kind: int,
              Rp: np.ndarray, dt: float, n_steps: int, ctrl_every: int, rec_every: int,
              limits: np.ndarray, rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
              rec_aux: np.ndarray, summary: np.ndarray, status: np.ndarray,
              steps: np.ndarray, n_rec: np.ndarray, parallel: bool = True,
              D: np.ndarray | None = None, rec_m: np.ndarray | None = None) -> None:
    """Simulate every row of ``X`` (changed in place to the final states), groups of
    ``layout.LANES`` vehicles shared out among numba's threads (``parallel=False``, or a
    single group: on the calling thread; for a single group, handing the work to a worker
    thread costs more than it saves: through the parallel kernel a 2,000-step run of one
    vehicle took anywhere from 1.3 to 5.6 ms here, on this thread 1.3 ms).

    Per-vehicle arrays have a leading batch axis; ``rec_*`` may have a zero-length sample
    axis to keep only ``summary`` and the final states. ``D``: disturbance parameters
    ``(B, NDP)`` (default: none). ``rec_m``: ``(B, cap, NMEAS)`` samples of what the
    controller saw (``sensors``; default: not recorded). ``summary`` is accumulated from
    zero; ``status``, ``steps`` and ``n_rec`` are written.
    """
    if D is None:
        D = np.zeros((X.shape[0], L.NDP))
    if rec_m is None:
        rec_m = np.zeros((X.shape[0], 0, L.NMEAS))
    check_batch_arrays(X, P, C, Rp, D, limits, rec_x, rec_u, rec_r, rec_aux, summary,
                       status, steps, n_rec, rec_m)
    if ctrl_every < 1 or rec_every < 0 or n_steps < 0:
        raise ValueError("ctrl_every must be >= 1, rec_every >= 0 and n_steps >= 0")
    summary[:] = 0.0
    key = kernel_key()
    n_workers = min(numba.get_num_threads(), (X.shape[0] + W - 1) // W)
    if parallel and n_workers > 1:
        call_keyed(_run_batch_parallel, key, X, P, key, ctrl_kind, C, ref_kind, Rp, D, dt,
                   n_steps, ctrl_every, rec_every, limits, rec_x, rec_u, rec_r, rec_aux,
                   rec_m, summary, status, steps, n_rec, n_workers)
    else:
        call_keyed(_run_batch_serial, key, X, P, key, ctrl_kind, C, ref_kind, Rp, D, dt,
                   n_steps, ctrl_every, rec_every, limits, rec_x, rec_u, rec_r, rec_aux,
                   rec_m, summary, status, steps, n_rec)


def run_closed_loop(x: np.ndarray, P: np.ndarray, ctrl_kind: int, C: np.ndarray,
                    ref_kind: int, Rp: np.ndarray, dt: float, n_steps: int,
                    ctrl_every: int, rec_every: int, limits: np.ndarray,
                    rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                    rec_aux: np.ndarray, summary: np.ndarray,
                    D: np.ndarray | None = None) -> tuple[int, int, int]:
    """Simulate one vehicle from state ``x`` (changed in place to the final state): a batch
    of one (``run_batch``) on 1-D arrays (of any layout; ``rec_u``, ``rec_r``, ``rec_aux`` at
    least as long as ``rec_x``).

    Samples ``k = 0, rec_every, 2 rec_every, ...`` (time ``k dt``) go into ``rec_*``
    (``rec_every = 0``: record nothing); at a failure the failing state is recorded too.
    ``summary`` is zeroed first. Returns ``(status, steps_done, samples_recorded)``.
    """
    status = np.zeros(1, dtype=np.int64)
    steps = np.zeros(1, dtype=np.int64)
    n_rec = np.zeros(1, dtype=np.int64)
    X = np.array(x, dtype=np.float64)[None]
    S = np.zeros((1, NSUM))

    def rows(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=np.float64)[None]

    cap = rec_x.shape[0]
    rec = [rows(a[:cap]) for a in (rec_x, rec_u, rec_r, rec_aux)]

    run_batch(X, rows(P), ctrl_kind, rows(C), ref_kind, rows(Rp), dt, n_steps, ctrl_every,
              rec_every, np.ascontiguousarray(limits, dtype=np.float64), *rec, S, status,
              steps, n_rec, D=None if D is None else rows(D))
    x[:] = X[0]
    summary[:] = S[0]
    for a, r in zip((rec_x, rec_u, rec_r, rec_aux), rec):
        if not np.shares_memory(a, r):
            a[:cap] = r[0]
    return int(status[0]), int(steps[0]), int(n_rec[0])


# --- stepping groups from outside: controllers in Python, environments -------------------

@numba.njit(cache=True, parallel=True, nogil=True)
def advance_groups(Gs: np.ndarray, nls: np.ndarray, key: str, ctrl_kind: int,
                   ref_kind: int, dt: float, k0: int, k1: int, last: bool, ctrl_every: int,
                   rec_every: int, limits: np.ndarray, X: np.ndarray, rec_x: np.ndarray,
                   rec_u: np.ndarray, rec_r: np.ndarray, rec_aux: np.ndarray,
                   rec_m: np.ndarray, summary: np.ndarray, status: np.ndarray,
                   steps: np.ndarray, n_rec: np.ndarray) -> None:
    """Steps ``k0 .. k1`` of every group array ``Gs[g]`` (``nls[g]`` vehicles, batch
    indices from ``g * LANES``), the groups shared out among numba's threads; each group
    as ``run_group`` (``last``: ``k1`` ends the run). ``advance_groups_serial`` is the same
    on the calling thread: for a short segment, waking the workers can cost more than the
    segment (on this 2-core machine under load, 5 ms a call against 0.1 ms of work)."""
    numba.literally(key)
    for g in numba.prange(Gs.shape[0]):
        run_group(Gs[g], nls[g], g * W, key, ctrl_kind, ref_kind, dt, k0, k1, last,
                  ctrl_every, rec_every, limits, X, rec_x, rec_u, rec_r, rec_aux, rec_m,
                  summary, status, steps, n_rec)


@jit
def advance_groups_serial(Gs: np.ndarray, nls: np.ndarray, key: str, ctrl_kind: int,
                          ref_kind: int, dt: float, k0: int, k1: int, last: bool,
                          ctrl_every: int, rec_every: int, limits: np.ndarray, X: np.ndarray,
                          rec_x: np.ndarray, rec_u: np.ndarray, rec_r: np.ndarray,
                          rec_aux: np.ndarray, rec_m: np.ndarray, summary: np.ndarray,
                          status: np.ndarray, steps: np.ndarray, n_rec: np.ndarray) -> None:
    """``advance_groups`` on the calling thread."""
    numba.literally(key)
    for g in range(Gs.shape[0]):
        run_group(Gs[g], nls[g], g * W, key, ctrl_kind, ref_kind, dt, k0, k1, last,
                  ctrl_every, rec_every, limits, X, rec_x, rec_u, rec_r, rec_aux, rec_m,
                  summary, status, steps, n_rec)


@jit
def observe_groups(Gs: np.ndarray, nls: np.ndarray, key: str, ref_kind: int,
                   t: float) -> None:
    """For every vehicle of group arrays ``Gs``: its reference at time ``t`` (s) into rows
    ``G_R`` and its Euler angles and Euler rates (``attitude_state``) into rows ``G_OBS``,
    what a controller outside the kernel observes."""
    numba.literally(key)
    for g in range(Gs.shape[0]):
        G = Gs[g]
        for l in range(nls[g]):
            reference_step(key, ref_kind, t, G, l, G_RP, G_R)
            phi, theta, psi, dphi, dtheta, dpsi = attitude_state(G, l, G_X, G_P)
            e, r = G_OBS + L.OBS_EULER0, G_OBS + L.OBS_EULER_RATE0
            G[at(e, l)], G[at(e + 1, l)], G[at(e + 2, l)] = phi, theta, psi
            G[at(r, l)], G[at(r + 1, l)], G[at(r + 2, l)] = dphi, dtheta, dpsi
