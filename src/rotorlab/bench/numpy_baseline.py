"""Plain-numpy baseline of rotorlab's closed loops, for benchmarks.

Written the way a competent numpy user would write it: every function works on a batch of
vehicles at once (arrays of shape ``(B, ...)``, broadcasting, ``einsum`` and small matrix
products, no Python loop over vehicles); the only Python loop is the one over time steps.
Nothing here calls rotorlab's compiled kernels. rotorlab is imported only by the
``*_setup`` helpers, to get the gain matrices and allocation inverses (LQR gains,
``allocation_pinv``, ``mixer_inverse``, the PID's and SE(3) controller's gains), and by the
``__main__`` benchmark to load the presets.

Ordinary care for speed, nothing exotic: parameters are unpacked once per run; per-rotor
quantities are contiguous ``(B, 4)`` arrays (one column per rotor) rather than ``(B, 4, 3)``
vectors, since numpy is several times slower on short inner axes and on broadcast ``(1, 4)``
operands; sums over the rotors are matrix-vector products; RK4 reuses its buffers.

Same conventions and layouts as rotorlab (world NED, body FRD, SI units; state, command,
parameter and reference layouts of ``rotorlab.layout``, repeated below so that this file
stands alone; ``tests/test_numpy_baseline.py`` checks that they agree). Same equations as
``rotorlab.models.dynamics`` (full Newton-Euler variant with quaternion kinematics and the
simplified small-angle variant; ideal, first-order and DC-motor rotors; ideal, first-order
and second-order servos; rigid-body coupling, gyroscopic torque and servo reaction switchable
by the packed model options), classical RK4 with quaternion renormalisation, the LQR +
pseudo-inverse allocation controller of ``control.lqr``, the backstepping SMC of
``control.smc`` (attitude and position mode), the cascaded PID of ``control.pid`` (both
vehicles) and the geometric controller of ``control.se3`` (position mode).

Rotor ``i`` sits at ``O_i = Rz(a_i) [l, 0, 0]``; its frame is ``B_R_Ri = Rz(a_i) Rx(alpha_i)``;
thrust ``B_R_Ri [0, 0, -k_f n_i^2]``, drag torque ``B_R_Ri [0, 0, s_i k_m n_i^2]``; servo
reaction ``-J_alpha d2alpha_i/dt2 B_R_Ri e_x``; gyroscopic torque
``J_p s_i n_i (omega + dalpha_i/dt B_R_Ri e_x) x B_R_Ri e_z``, summed as
``omega x H + sum_i J_p s_i n_i dalpha_i/dt e_x,i x e_z,i`` with the rotors' total angular
momentum ``H = sum_i J_p s_i n_i e_z,i``.

The controllers read mass, g, inertia and limits from their own design model (``design``,
default the plant's parameters), as rotorlab's controllers read them from their parameter
vector, so a batch of perturbed plants can fly one nominal controller.

Run ``python -m rotorlab.bench.numpy_baseline`` for its own speed figures (``rotorlab bench``
measures it beside the compiled kernels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

# --------------------------------------------------------------------------- layout
NX, NU, NR, NAUX = 25, 8, 18, 8
POS, VEL, QUAT, OMEGA = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13)
ROTOR, TILT, TILT_RATE = slice(13, 17), slice(17, 21), slice(21, 25)
CMD_ROTOR, CMD_TILT = slice(0, 4), slice(4, 8)
R_POS, R_VEL, R_ACC = slice(0, 3), slice(3, 6), slice(6, 9)
R_ATT, R_ATT_RATE, R_ATT_ACC = slice(9, 12), slice(12, 15), slice(15, 18)

NP = 46   # the last 8 are the arm angles' cos/sin, derived by rotorlab.params.derive
(P_MASS, P_G, P_IXX, P_IYY, P_IZZ, P_KF, P_KM, P_ARM, P_JR, P_JA) = range(10)
P_ARM_ANGLE, P_SPIN = slice(10, 14), slice(14, 18)
(P_NMAX, P_TILT_MAX, P_TILT_RATE_MAX, P_MB, P_MBETA0, P_MBETA1, P_MBETA2, P_VMAX, P_MKW,
 P_ROTOR_TAU, P_SERVO_TAU, P_SERVO_WN, P_SERVO_ZETA, P_SMALL_ANGLE, P_RIGID_COUPLING,
 P_GYRO, P_SERVO_REACTION, P_ROTOR_MODEL, P_SERVO_MODEL, P_ROTOR_GROUP) = range(18, 38)
P_OPTIONS = slice(P_SMALL_ANGLE, P_ROTOR_GROUP + 1)

ROTOR_IDEAL, ROTOR_FIRST_ORDER, ROTOR_DC_MOTOR = 0, 1, 2
SERVO_IDEAL, SERVO_FIRST_ORDER, SERVO_SECOND_ORDER = 0, 1, 2

FLAG_NO_THRUST, FLAG_ROTOR_LIMIT, FLAG_TILT_LIMIT, FLAG_ROTOR_FLOOR = 1, 2, 4, 8
STATUS_OK, STATUS_NONFINITE, STATUS_OVERSPEED, STATUS_FLIP = 0, 1, 2, 3
SUMMARY_NAMES = ("pos_sq", "pos_max", "att_sq", "att_max", "rotor_max", "tilt_max",
                 "samples", "flags", "saturated_updates")
(S_POS_SQ, S_POS_MAX, S_ATT_SQ, S_ATT_MAX, S_ROTOR_MAX, S_TILT_MAX, S_SAMPLES,
 S_FLAGS, S_SATURATED) = range(9)
NSUM = 9
SATURATED = 2 | 4 | 8
"""The flags of a clipped command (rotor limit, tilt limit, rotor floor): an update the
pinv-then-clip allocation saturated."""


# --------------------------------------------------------------------------- small helpers


def _rotation_entries(q: np.ndarray) -> tuple[np.ndarray, ...]:
    """The nine entries ``(r00, r01, ..., r22)`` (each ``(B,)``) of the body-to-world rotation
    of quaternions ``q`` ``(B, 4)`` ``[w, x, y, z]``, normalised first."""
    nrm = np.sqrt(np.einsum("bi,bi->b", q, q))
    w, x, y, z = (q[:, i] / nrm for i in range(4))
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
            2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
            2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))


def quat_to_rotation(q: np.ndarray) -> np.ndarray:
    """``(B, 3, 3)`` body-to-world rotations of quaternions ``q`` ``(B, 4)`` ``[w, x, y, z]``
    (normalised first)."""
    q = np.atleast_2d(q)
    return np.stack(_rotation_entries(q), axis=-1).reshape(q.shape[0], 3, 3)


def quat_to_euler(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZYX Euler angles ``(phi, theta, psi)`` (each ``(B,)``) of quaternions ``(B, 4)``.

    At gimbal lock (``|sin theta|`` within 1e-14 of 1) roll is 0 and yaw carries the
    combination, as in ``rotorlab.frames.quat_to_euler``.
    """
    q = q / np.sqrt(np.einsum("bi,bi->b", q, q))[:, None]
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    s = 2.0 * (w * y - x * z)
    r32, r33 = 2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)
    phi = np.arctan2(r32, r33)
    theta = np.arctan2(s, np.sqrt(r32 * r32 + r33 * r33))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    lock = np.abs(s) >= 1.0 - 1e-14
    if lock.any():
        half = 2.0 * np.arctan2(x, w)
        phi = np.where(lock, 0.0, phi)
        theta = np.where(lock, np.copysign(0.5 * np.pi, s), theta)
        psi = np.where(lock, _wrap(np.where(s > 0.0, -half, half)), psi)
    return phi, theta, psi


def euler_to_quat(att: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` of ZYX Euler angles ``(..., 3)`` ``[phi, theta, psi]``."""
    h = 0.5 * np.asarray(att, dtype=np.float64)
    cf, sf = np.cos(h[..., 0]), np.sin(h[..., 0])
    ct, st = np.cos(h[..., 1]), np.sin(h[..., 1])
    cp, sp = np.cos(h[..., 2]), np.sin(h[..., 2])
    return np.stack((cp * ct * cf + sp * st * sf, cp * ct * sf - sp * st * cf,
                     cp * st * cf + sp * ct * sf, sp * ct * cf - cp * st * sf), axis=-1)


def attitude_error_angle(qref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Angle (rad, ``(B,)``) of the rotation from ``qref`` (``(4,)`` or ``(B, 4)``) to
    quaternions ``q`` (``(B, 4)``): ``2 atan2(|e_v|, |e_w|)`` of ``e = qref^* (x) q``."""
    qref = np.broadcast_to(qref, q.shape)
    rw, rv = qref[:, 0], qref[:, 1:]
    qw, qv = q[:, 0], q[:, 1:]
    ew = rw * qw + np.einsum("bi,bi->b", rv, qv)
    ev = rw[:, None] * qv - qw[:, None] * rv - np.cross(rv, qv)
    return 2.0 * np.arctan2(np.sqrt(np.einsum("bi,bi->b", ev, ev)), np.abs(ew))


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


# --------------------------------------------------------------------------- plant


class Plant:
    """A packed parameter array ``P`` ``(NP,)`` or ``(Bp, NP)`` unpacked once into
    broadcastable arrays and the rotor geometry.

    Per-vehicle scalars have shape ``(Bp,)``. Per-rotor arrays (``*4``, one column per rotor)
    have shape ``(batch, 4)``, materialised contiguous when ``batch`` is given (numpy is several
    times faster on contiguous ``(B, 4)`` operands than when broadcasting a ``(1, 4)`` one),
    else ``(Bp, 4)``. The model options (last seven slots) must be the same in every row; the
    exact rotor groups (``model.rotor_group_inertia``) are rotorlab's alone (a
    ``ValueError``).
    """

    def __init__(self, P: np.ndarray, batch: int | None = None):
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        if P.shape[-1] != NP:
            raise ValueError(f"P must have {NP} columns, got shape {P.shape}")
        opts = P[:, P_OPTIONS]
        if not np.all(opts == opts[0]):
            raise ValueError("model options differ between rows of P")
        if batch is not None and P.shape[0] not in (1, batch):
            raise ValueError(f"P has {P.shape[0]} rows for a batch of {batch}")
        self.P = P
        self.batch = batch
        self.batched = P.shape[0] > 1
        c = P.T  # each c[k] has shape (Bp,)
        self.m, self.g = c[P_MASS], c[P_G]
        self.inertia = P[:, P_IXX:P_IZZ + 1]                   # (Bp, 3)
        o = opts[0]
        self.small_angle = o[0] != 0.0
        self.rigid_coupling = o[1] != 0.0
        self.gyroscopic = o[2] != 0.0
        self.servo_reaction = o[3] != 0.0
        self.rotor_model = int(o[4])
        self.servo_model = int(o[5])
        if o[6] != 0.0:
            raise ValueError("the numpy baseline has no exact rotor groups "
                             "(model.rotor_group_inertia)")

        rows = P.shape[0] if batch is None else batch

        def r4(v):  # (Bp, 1) or (Bp, 4) -> contiguous (rows, 4)
            return np.ascontiguousarray(np.broadcast_to(v, (rows, 4)))

        col = lambda k: P[:, k:k + 1]  # noqa: E731
        # arm frames Rz(a_i): first column [ca, sa, 0] (the arm, which Rx(alpha) leaves
        # alone), second [-sa, ca, 0]; hub O_i = l Rz(a_i) e_x.
        a = P[:, P_ARM_ANGLE]
        ca, sa = np.cos(a), np.sin(a)
        self.ca4, self.sa4 = r4(ca), r4(sa)
        self.hub_x4, self.hub_y4 = r4(col(P_ARM) * ca), r4(col(P_ARM) * sa)
        self.kf4, self.ja4 = r4(col(P_KF)), r4(col(P_JA))
        self.spin_km4 = r4(P[:, P_SPIN] * col(P_KM))
        self.spin_jr4 = r4(P[:, P_SPIN] * col(P_JR))
        self.nmax4, self.tilt_max4 = r4(col(P_NMAX)), r4(col(P_TILT_MAX))
        self.rate_max4 = r4(col(P_TILT_RATE_MAX))
        self.rotor_tau4, self.servo_tau4 = r4(col(P_ROTOR_TAU)), r4(col(P_SERVO_TAU))
        self.wn4, self.zeta4 = r4(col(P_SERVO_WN)), r4(col(P_SERVO_ZETA))
        self.mb4, self.mb04 = r4(col(P_MB)), r4(col(P_MBETA0))
        self.mb14, self.mb24 = r4(col(P_MBETA1)), r4(col(P_MBETA2))
        self.vmax4, self.kw4 = r4(col(P_VMAX)), r4(col(P_MKW))

    def take(self, keep: np.ndarray) -> "Plant":
        """The plant of the rows ``keep`` (a boolean mask of the batch)."""
        n = int(np.count_nonzero(keep))
        return Plant(self.P[keep] if self.batched else self.P,
                     None if self.batch is None else n)


def _as_plant(P: Any, batch: int | None = None) -> Plant:
    return P if isinstance(P, Plant) else Plant(P, batch)


def _actuators(X: np.ndarray, U: np.ndarray, pl: Plant, dX: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Rotor and servo slots of ``dX``; returns the servos' tilt rates and accelerations
    (``None`` for ideal servos)."""
    if pl.rotor_model == ROTOR_IDEAL and pl.servo_model == SERVO_IDEAL:
        dX[:, ROTOR.start:] = 0.0
        return None, None
    if pl.rotor_model == ROTOR_FIRST_ORDER:
        dX[:, ROTOR] = (U[:, CMD_ROTOR] - X[:, ROTOR]) / pl.rotor_tau4
    elif pl.rotor_model == ROTOR_DC_MOTOR:
        n, n_c = np.ascontiguousarray(X[:, ROTOR]), np.ascontiguousarray(U[:, CMD_ROTOR])
        b, b0, b1, b2 = pl.mb4, pl.mb04, pl.mb14, pl.mb24
        v = (b0 + b1 * n_c + b2 * n_c * n_c) / b + pl.kw4 * (n_c - n)
        v = np.minimum(np.maximum(v, 0.0), pl.vmax4)
        dn = b * v - b0 - b1 * n - b2 * n * n
        dX[:, ROTOR] = np.where((n <= 0.0) & (dn < 0.0), 0.0, dn)
    else:
        dX[:, ROTOR] = 0.0

    rmax = pl.rate_max4
    if pl.servo_model == SERVO_FIRST_ORDER:
        tau = pl.servo_tau4
        rate = (U[:, CMD_TILT] - X[:, TILT]) / tau
        limited = (rate > rmax) | (rate < -rmax)
        acc = np.where(limited, 0.0, -rate / tau)
        rate = np.minimum(np.maximum(rate, -rmax), rmax)
        dX[:, TILT] = rate
        dX[:, TILT_RATE] = 0.0
    elif pl.servo_model == SERVO_SECOND_ORDER:
        rate = np.ascontiguousarray(X[:, TILT_RATE])
        wn = pl.wn4
        acc = wn * wn * (U[:, CMD_TILT] - X[:, TILT]) - 2.0 * pl.zeta4 * wn * rate
        stop = ((rate >= rmax) & (acc > 0.0)) | ((rate <= -rmax) & (acc < 0.0))
        acc[stop] = 0.0
        dX[:, TILT] = rate
        dX[:, TILT_RATE] = acc
    else:
        rate = acc = None
        dX[:, TILT] = 0.0
        dX[:, TILT_RATE] = 0.0
    return rate, acc


def rotor_action(X: np.ndarray, pl: Plant, tilt_rate: np.ndarray | None,
                 tilt_acc: np.ndarray | None) -> tuple[tuple[np.ndarray, ...], ...]:
    """The rotors' action on the body: force ``F``, moment ``M0`` without the body-rate part
    of the gyroscopic term, and the rotors' angular momentum ``H = sum_i J_p s_i n_i e_z,i``
    (``None`` without gyroscopic term); the moment is ``M0 + omega x H``. Each a tuple of
    three ``(B,)`` components (FRD). ``tilt_rate``/``tilt_acc``: ``(B, 4)`` or ``None``
    (ideal servos).

    Works on ``(B, 4)`` component arrays (one column per rotor) of the rotor frames
    ``B_R_Ri = Rz(a_i) Rx(alpha_i)``.
    """
    n = np.ascontiguousarray(X[:, ROTOR])
    al = np.ascontiguousarray(X[:, TILT])
    sal, cal = np.sin(al), np.cos(al)
    ca, sa = pl.ca4, pl.sa4
    # rotor-frame z axis in the body: Rz(a) Rx(alpha) e_z = Rz(a) [0, -sin alpha, cos alpha]
    #   = -sin(alpha) Rz(a) e_y + cos(alpha) e_z
    ezx, ezy, ezz = sa * sal, -ca * sal, cal
    n2 = n * n
    t = -pl.kf4 * n2                      # thrust T_i = B_R_Ri [0, 0, -k_f n^2] = t e_z
    Tx, Ty, Tz = t * ezx, t * ezy, t * ezz
    d = pl.spin_km4 * n2                  # drag torque Q_i = B_R_Ri [0, 0, s k_m n^2]
    # O_i x T_i with O_i = [hub_x, hub_y, 0], plus Q_i
    Mx = pl.hub_y4 * Tz + d * ezx
    My = d * ezy - pl.hub_x4 * Tz
    Mz = pl.hub_x4 * Ty - pl.hub_y4 * Tx + d * ezz
    if pl.servo_reaction and tilt_acc is not None:   # -J_alpha d2alpha/dt2 B_R_Ri e_x
        ra = pl.ja4 * tilt_acc
        Mx -= ra * ca
        My -= ra * sa
    if pl.gyroscopic and tilt_rate is not None:
        # sum_i J_p s_i n_i (dalpha_i/dt e_x,i) x e_z,i: the tilting part of the gyro term
        hr = pl.spin_jr4 * n * tilt_rate
        Mx += hr * (sa * ezz)
        My -= hr * (ca * ezz)
        Mz += hr * (ca * ezy - sa * ezx)
    one = _ONES4
    F = (Tx @ one, Ty @ one, Tz @ one)
    M0 = (Mx @ one, My @ one, Mz @ one)
    H = None
    if pl.gyroscopic:
        # sum_i J_p s_i n_i omega x e_z,i = omega x H
        h = pl.spin_jr4 * n
        H = ((h * ezx) @ one, (h * ezy) @ one, (h * ezz) @ one)
    return F, M0, H


_ONES4 = np.ones(4)


def body_wrench(X: np.ndarray, pl: Plant, tilt_rate: np.ndarray | None,
                tilt_acc: np.ndarray | None) -> tuple[tuple[np.ndarray, ...],
                                                      tuple[np.ndarray, ...]]:
    """Total rotor force ``(Fx, Fy, Fz)`` and moment ``(Mx, My, Mz)`` on the body (FRD),
    each component ``(B,)``, at the body rate held in ``X``."""
    F, M, H = rotor_action(X, pl, tilt_rate, tilt_acc)
    if H is not None:
        p, q, r = X[:, 10], X[:, 11], X[:, 12]
        M = (M[0] + (q * H[2] - r * H[1]), M[1] + (r * H[0] - p * H[2]),
             M[2] + (p * H[1] - q * H[0]))
    return F, M


def _body_rates_from_euler_rates(phi, theta, de):
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    return np.stack((de[:, 0] - st * de[:, 2],
                     cf * de[:, 1] + sf * ct * de[:, 2],
                     -sf * de[:, 1] + cf * ct * de[:, 2]), axis=-1)


def _rigid_body(X: np.ndarray, pl: Plant, F, M, H, dX: np.ndarray) -> None:
    """Position, velocity, attitude and rate slots of ``dX`` under the rotors' action."""
    q, w = X[:, QUAT], X[:, OMEGA]
    if pl.small_angle:
        phi, theta, _ = quat_to_euler(q)
        b = _body_rates_from_euler_rates(phi, theta, w)
    else:
        b = w
    Fx, Fy, Fz = F
    Mx, My, Mz = M
    p, qq, r = w[:, 0], w[:, 1], w[:, 2]
    if H is not None:                     # gyroscopic, body-rate part: omega x H
        Mx = Mx + (qq * H[2] - r * H[1])
        My = My + (r * H[0] - p * H[2])
        Mz = Mz + (p * H[1] - qq * H[0])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rotation_entries(q)
    dX[:, POS] = X[:, VEL]
    dX[:, 3] = (r00 * Fx + r01 * Fy + r02 * Fz) / pl.m
    dX[:, 4] = (r10 * Fx + r11 * Fy + r12 * Fz) / pl.m
    dX[:, 5] = (r20 * Fx + r21 * Fy + r22 * Fz) / pl.m + pl.g
    ixx, iyy, izz = pl.inertia[:, 0], pl.inertia[:, 1], pl.inertia[:, 2]
    if pl.rigid_coupling:                 # M - omega x I omega
        Mx = Mx - (qq * (izz * r) - r * (iyy * qq))
        My = My - (r * (ixx * p) - p * (izz * r))
        Mz = Mz - (p * (iyy * qq) - qq * (ixx * p))
    dX[:, 10] = Mx / ixx
    dX[:, 11] = My / iyy
    dX[:, 12] = Mz / izz
    # dq/dt = 1/2 q (x) [0, b]
    qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    bp, bq, br = b[:, 0], b[:, 1], b[:, 2]
    dX[:, 6] = -0.5 * (qx * bp + qy * bq + qz * br)
    dX[:, 7] = 0.5 * (qw * bp + qy * br - qz * bq)
    dX[:, 8] = 0.5 * (qw * bq + qz * bp - qx * br)
    dX[:, 9] = 0.5 * (qw * br + qx * bq - qy * bp)


def _derivative(X: np.ndarray, U: np.ndarray, pl: Plant, action=None) -> np.ndarray:
    """``dX/dt``; ``action``: the rotors' action (``rotor_action``) when the actuators are
    frozen (ideal rotors and servos: their slots have zero rate and their action is fixed
    over a step), else computed here."""
    dX = np.empty_like(X)
    if action is None:
        tilt_rate, tilt_acc = _actuators(X, U, pl, dX)
        action = rotor_action(X, pl, tilt_rate, tilt_acc)
    else:
        dX[:, ROTOR.start:] = 0.0
    _rigid_body(X, pl, *action, dX)
    return dX


def derivative(X: np.ndarray, U: np.ndarray, P: np.ndarray | Plant) -> np.ndarray:
    """``dX/dt`` of a batch: ``X`` ``(B, NX)``, ``U`` ``(B, NU)`` or ``(NU,)``, ``P`` ``(NP,)``,
    ``(B, NP)`` or a :class:`Plant`. Rows of ``P`` may use different model options."""
    X = np.asarray(X, dtype=np.float64)
    single = X.ndim == 1
    X = np.atleast_2d(X)
    U = np.broadcast_to(np.asarray(U, dtype=np.float64), (X.shape[0], NU))
    if isinstance(P, Plant):
        dX = _derivative(X, U, P)
    else:
        P = np.atleast_2d(np.asarray(P, dtype=np.float64))
        opts = P[:, P_OPTIONS]
        if P.shape[0] == 1 or np.all(opts == opts[0]):
            dX = _derivative(X, U, Plant(P, X.shape[0]))
        else:
            dX = np.empty_like(X)
            _, group = np.unique(opts, axis=0, return_inverse=True)
            for g in np.unique(group):
                rows = np.flatnonzero(group.ravel() == g)
                dX[rows] = _derivative(X[rows], U[rows], Plant(P[rows], rows.size))
    return dX[0] if single else dX


def rk4_step(X: np.ndarray, U: np.ndarray, P: np.ndarray | Plant, dt: float) -> np.ndarray:
    """One classical RK4 step of ``dt`` s under the held command; quaternion renormalised.
    Returns the new ``(B, NX)`` states (``X`` is not changed)."""
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    pl = _as_plant(P, X.shape[0])
    U = np.broadcast_to(np.asarray(U, dtype=np.float64), (X.shape[0], NU))
    h = 0.5 * dt
    tmp = np.empty_like(X)
    # ideal rotors and servos: the actuator slots do not move within the step, so the rotors'
    # action computed at its start holds at every stage (exact, as in rotorlab's rk4_step)
    frozen = pl.rotor_model == ROTOR_IDEAL and pl.servo_model == SERVO_IDEAL
    action = rotor_action(X, pl, None, None) if frozen else None
    k1 = _derivative(X, U, pl, action)
    np.multiply(k1, h, out=tmp)
    k2 = _derivative(np.add(X, tmp, out=tmp), U, pl, action)
    np.multiply(k2, h, out=tmp)
    k3 = _derivative(np.add(X, tmp, out=tmp), U, pl, action)
    np.multiply(k3, dt, out=tmp)
    k4 = _derivative(np.add(X, tmp, out=tmp), U, pl, action)
    # k1 + 2 k2 + 2 k3 + k4, in place
    k2 += k3
    k2 *= 2.0
    k2 += k1
    k2 += k4
    k2 *= dt / 6.0
    Xn = np.add(X, k2, out=tmp)
    q = Xn[:, QUAT]
    nrm = np.sqrt(np.einsum("bi,bi->b", q, q))
    Xn[:, QUAT] = q / np.where(nrm > 0.0, nrm, 1.0)[:, None]
    return Xn


def apply_command(X: np.ndarray, U: np.ndarray, pl: Plant) -> None:
    """Ideal actuators reach their command at once (in place)."""
    if pl.rotor_model == ROTOR_IDEAL:
        X[:, ROTOR] = U[:, CMD_ROTOR]
    if pl.servo_model == SERVO_IDEAL:
        X[:, TILT] = U[:, CMD_TILT]
        X[:, TILT_RATE] = 0.0


def attitude_state(X: np.ndarray, pl: Plant) -> tuple[np.ndarray, np.ndarray]:
    """Euler angles ``(B, 3)`` and Euler rates ``(B, 3)`` as the controllers see them."""
    phi, theta, psi = quat_to_euler(X[:, QUAT])
    att = np.stack((phi, theta, psi), axis=-1)
    w = X[:, OMEGA]
    if pl.small_angle:
        return att, w
    sf, cf = np.sin(phi), np.cos(phi)
    ct = np.cos(theta)
    ct = np.where(np.abs(ct) < 1e-9, np.where(ct >= 0.0, 1e-9, -1e-9), ct)
    tt = np.sin(theta) / ct
    p, q, r = w[:, 0], w[:, 1], w[:, 2]
    rates = np.stack((p + sf * tt * q + cf * tt * r, cf * q - sf * r, (sf * q + cf * r) / ct),
                     axis=-1)
    return att, rates


# --------------------------------------------------------------------------- LQR


def _matvec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A v`` per row: ``A`` shared ``(n, m)`` or per vehicle ``(B, n, m)``, ``v`` ``(B, m)``."""
    return v @ A.T if A.ndim == 2 else np.einsum("bij,bj->bi", A, v)


def lqr_control(X: np.ndarray, R: np.ndarray, P: np.ndarray | Plant, Kp: np.ndarray,
                Kt: np.ndarray, A_pinv: np.ndarray, feedforward: bool = False,
                design: np.ndarray | Plant | None = None) -> tuple[np.ndarray, np.ndarray]:
    """LQR + pseudo-inverse allocation (``rotorlab.control.lqr.lqr_control``) for a batch.

    ``X`` ``(B, NX)``; reference ``R`` ``(NR,)`` or ``(B, NR)``; ``P`` the plant (its model
    variant decides what the rate slots hold); gains ``Kp``, ``Kt`` ``(3, 6)`` or
    ``(B, 3, 6)``; ``A_pinv`` ``(8, 6)`` or ``(B, 8, 6)``; ``design`` the packed parameters of
    the vehicle the controller was designed for (mass, g, inertia and limits are read from it;
    default: ``P``). Returns the command ``(B, NU)`` and ``aux`` ``(B, NAUX)`` =
    ``[Fx, Fy, Fz, Mx, My, Mz, flags, 0]``.
    """
    X = np.atleast_2d(X)
    pl = _as_plant(P, X.shape[0])
    dz = pl if design is None else _as_plant(design, X.shape[0])
    U, w, flags = _lqr(X, np.atleast_2d(R), pl, dz, Kp, Kt, A_pinv, feedforward)
    aux = np.zeros((U.shape[0], NAUX))
    aux[:, :6] = w
    aux[:, 6] = flags
    return U, aux


def _lqr(X, R, pl, dz, Kp, Kt, A_pinv, feedforward):
    """``pl``: the plant (model variant); ``dz``: the controller's design model."""
    att, rates = attitude_state(X, pl)
    B = X.shape[0]
    ep = np.empty((B, 6))
    ep[:, 0::2] = X[:, POS] - R[:, R_POS]
    ep[:, 1::2] = X[:, VEL] - R[:, R_VEL]
    et = np.empty((B, 6))
    e_att = att - R[:, R_ATT]
    e_att[:, 2] = _wrap(e_att[:, 2])
    et[:, 0::2] = e_att
    et[:, 1::2] = rates - R[:, R_ATT_RATE]
    uf = -_matvec(Kp, ep)
    um = -_matvec(Kt, et)
    if feedforward:
        uf += dz.m[:, None] * R[:, R_ACC]
        um += dz.inertia * R[:, R_ATT_ACC]
    uf[:, 2] -= dz.m * dz.g
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rotation_entries(X[:, QUAT])
    w = np.empty((B, 6))                                     # [R^T U_F; U_M]
    f0, f1, f2 = uf[:, 0], uf[:, 1], uf[:, 2]
    w[:, 0] = r00 * f0 + r10 * f1 + r20 * f2
    w[:, 1] = r01 * f0 + r11 * f1 + r21 * f2
    w[:, 2] = r02 * f0 + r12 * f1 + r22 * f2
    w[:, 3:] = um
    U, flags = allocate_tilt(w, A_pinv, dz)
    return U, w, flags


def allocate_tilt(w: np.ndarray, A_pinv: np.ndarray, dz: Plant
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``N = A^+ w``; ``n_i = (N_l^2 + N_v^2)^(1/4)``, ``alpha_i = atan2(N_l, N_v)``, clipped.
    Returns the command ``(B, NU)`` and the flags ``(B,)`` (int)."""
    N = _matvec(A_pinv, w)
    nl, nv = N[:, 0::2], N[:, 1::2]
    n = np.sqrt(np.sqrt(nl * nl + nv * nv))
    a = np.arctan2(nl, nv)
    nmax, amax = dz.nmax4, dz.tilt_max4
    flags = (np.where(w[:, 2] >= 0.0, FLAG_NO_THRUST, 0)
             | np.where((n > nmax).any(axis=1), FLAG_ROTOR_LIMIT, 0)
             | np.where(((a > amax) | (a < -amax)).any(axis=1), FLAG_TILT_LIMIT, 0))
    U = np.empty((w.shape[0], NU))
    U[:, CMD_ROTOR] = np.minimum(n, nmax)
    U[:, CMD_TILT] = np.minimum(np.maximum(a, -amax), amax)
    return U, flags


# --------------------------------------------------------------------------- SMC


@dataclass(frozen=True)
class SMCParams:
    """Backstepping SMC settings as arrays. Gains ``(k, q, alpha)`` per loop group, shape
    ``(3,)`` (shared) or ``(B, 3)`` (per vehicle); ``M_inv`` ``(4, 4)`` or ``(B, 4, 4)``."""

    M_inv: np.ndarray
    mode: str = "attitude"
    att_gains: Any = (5.0, 1.0, 3.0)
    alt_gains: Any = (5.0, 1.0, 3.0)
    xy_gains: Any = (1.0, 0.1, 0.5)
    boundary_layer: float = 0.0
    max_tilt: float = math.radians(30.0)


def _gain(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = np.asarray(g, dtype=np.float64)
    return (g[0], g[1], g[2]) if g.ndim == 1 else (g[:, 0], g[:, 1], g[:, 2])


def _sliding_axis(x, dx, xd, dxd, ddxd, gains, eps, wrap):
    """One axis of the backstepping SMC, batched: ``(a, S, V)``."""
    k, q, alpha = _gain(gains)
    z1 = xd - x
    if wrap:
        z1 = _wrap(z1)
    s = dx - dxd - alpha * z1
    sat = np.clip(s / eps, -1.0, 1.0) if eps > 0.0 else np.sign(s)
    a = -q * sat - k * s + ddxd + alpha * (dxd - dx)
    return a, s, 0.5 * z1 * z1 + 0.5 * s * s


def smc_control(X: np.ndarray, R: np.ndarray, P: np.ndarray | Plant, C: SMCParams,
                design: np.ndarray | Plant | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Backstepping SMC (``rotorlab.control.smc.smc_control``) for a batch: the command
    ``(B, NU)`` and ``aux`` ``(B, NAUX)`` = ``[S_phi, S_theta, S_psi, S_x, S_y, S_z, V,
    flags]``. ``design``: as in :func:`lqr_control`."""
    X = np.atleast_2d(X)
    pl = _as_plant(P, X.shape[0])
    dz = pl if design is None else _as_plant(design, X.shape[0])
    U, flags, S, V = _smc(X, np.atleast_2d(R), pl, dz, C)
    aux = np.empty((U.shape[0], NAUX))
    aux[:, :6] = S
    aux[:, 6] = V
    aux[:, 7] = flags
    return U, aux


def _smc(X, R, pl, dz, C):
    """``pl``: the plant (model variant); ``dz``: the controller's design model."""
    B = X.shape[0]
    m, g = dz.m, dz.g
    ixx, iyy, izz = dz.inertia[:, 0], dz.inertia[:, 1], dz.inertia[:, 2]
    eps = float(C.boundary_layer)
    att, rates = attitude_state(X, pl)
    zero = np.zeros(B)
    R = np.broadcast_to(R, (B, NR))
    az, sz, vz = _sliding_axis(X[:, 2], X[:, 5], R[:, 2], R[:, 5], R[:, 8], C.alt_gains, eps,
                               False)
    cc = np.maximum(np.cos(att[:, 0]) * np.cos(att[:, 1]), 0.1)
    thrust = m * (g - az) / cc
    phi_d, theta_d, psi_d = R[:, 9], R[:, 10], R[:, 11]
    dphi_d, dtheta_d = R[:, 12], R[:, 13]
    ddphi_d, ddtheta_d = R[:, 15], R[:, 16]
    v_total = vz
    sx = sy = zero
    if C.mode == "position":
        ax, sx, vx = _sliding_axis(X[:, 0], X[:, 3], R[:, 0], R[:, 3], R[:, 6], C.xy_gains,
                                   eps, False)
        ay, sy, vy = _sliding_axis(X[:, 1], X[:, 4], R[:, 1], R[:, 4], R[:, 7], C.xy_gains,
                                   eps, False)
        v_total = v_total + vx + vy
        t_pos = np.where(thrust > 1e-6, thrust, 1e-6)
        ux, uy = -m * ax / t_pos, -m * ay / t_pos
        sp, cp = np.sin(psi_d), np.cos(psi_d)
        phi_d = np.arcsin(np.clip(ux * sp - uy * cp, -1.0, 1.0))
        theta_d = np.arcsin(np.clip((ux * cp + uy * sp) / np.cos(phi_d), -1.0, 1.0))
        lim = C.max_tilt
        phi_d = np.clip(phi_d, -lim, lim)
        theta_d = np.clip(theta_d, -lim, lim)
        dphi_d = dtheta_d = ddphi_d = ddtheta_d = zero
    elif C.mode != "attitude":
        raise ValueError(f"unknown SMC mode {C.mode!r}")
    aphi, sphi, vphi = _sliding_axis(att[:, 0], rates[:, 0], phi_d, dphi_d, ddphi_d,
                                     C.att_gains, eps, False)
    ath, sth, vth = _sliding_axis(att[:, 1], rates[:, 1], theta_d, dtheta_d, ddtheta_d,
                                  C.att_gains, eps, False)
    aps, sps, vps = _sliding_axis(att[:, 2], rates[:, 2], psi_d, R[:, 14], R[:, 17],
                                  C.att_gains, eps, True)
    v_total = v_total + vphi + vth + vps
    dphi, dtheta, dpsi = rates[:, 0], rates[:, 1], rates[:, 2]
    wrench = np.stack((thrust,
                       ixx * aphi - dtheta * dpsi * (iyy - izz),
                       iyy * ath - dphi * dpsi * (izz - ixx),
                       izz * aps - dphi * dtheta * (ixx - iyy)), axis=-1)
    U, flags = mix_conventional(wrench, C.M_inv, dz)
    S = np.stack((sphi, sth, sps, np.broadcast_to(sx, (B,)), np.broadcast_to(sy, (B,)), sz),
                 axis=-1)
    return U, flags, S, v_total


def mix_conventional(wrench: np.ndarray, M_inv: np.ndarray, dz: Plant
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Rotor speeds from ``[T, Mx, My, Mz]`` ``(B, 4)`` by the inverse mixer, ``n^2`` floored
    at 0 and ``n`` clipped to the limit; tilts zero. Returns the command and the flags."""
    n2 = _matvec(np.asarray(M_inv), wrench)
    nmax = dz.nmax4
    n = np.sqrt(np.maximum(n2, 0.0))
    flags = (np.where(wrench[:, 0] <= 0.0, FLAG_NO_THRUST, 0)
             | np.where((n2 < 0.0).any(axis=1), FLAG_ROTOR_FLOOR, 0)
             | np.where((n > nmax).any(axis=1), FLAG_ROTOR_LIMIT, 0))
    U = np.zeros((wrench.shape[0], NU))
    U[:, CMD_ROTOR] = np.minimum(n, nmax)
    return U, flags


# --------------------------------------------------------------------------- PID


@dataclass(frozen=True)
class PIDParams:
    """The cascaded PID of ``rotorlab.control.pid`` as arrays (``pid_setup``): gains per
    world axis ``(3,)`` (x, y, z: the horizontal pair repeated) or per body axis ``(3,)``,
    the limits, the control period ``h`` (s), the allocation (``M_inv`` 4x4 on a
    conventional vehicle, ``A_pinv`` 8x6 on a tilt-rotor)."""

    conventional: bool
    alloc: np.ndarray
    kp_pos: np.ndarray
    vmax: np.ndarray
    kp_vel: np.ndarray
    ki_vel: np.ndarray
    kd_vel: np.ndarray
    vel_ilim: np.ndarray
    tau: np.ndarray
    tan_tilt: float
    thrust: np.ndarray
    kp_att: np.ndarray
    rate_max: np.ndarray
    kp_rate: np.ndarray
    ki_rate: np.ndarray
    kd_rate: np.ndarray
    rate_ilim: np.ndarray
    anti_windup: bool
    h: float


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, av, bw, bv = a[:, 0], a[:, 1:], b[:, 0], b[:, 1:]
    return np.concatenate(((aw * bw - np.einsum("bi,bi->b", av, bv))[:, None],
                           aw[:, None] * bv + bw[:, None] * av + np.cross(av, bv)), axis=1)


def _pid(X, R, pl, dz, C, S):
    """``S`` ``(B, 12)``: the controller state (velocity and rate integral terms, the two
    derivative filters), updated in place after the command, as the compiled law does."""
    m, g = dz.m, dz.g
    pos, v, w = X[:, POS], X[:, VEL], X[:, OMEGA]
    vsp = R[:, R_VEL] + C.kp_pos * (R[:, R_POS] - pos)
    vh = np.hypot(vsp[:, 0], vsp[:, 1])
    vsp[:, :2] *= np.where(vh > C.vmax[0], C.vmax[0] / np.where(vh > 0, vh, 1.0), 1.0)[:, None]
    vsp[:, 2] = np.clip(vsp[:, 2], -C.vmax[1], C.vmax[1])
    ev = vsp - v
    a = R[:, R_ACC] + C.kp_vel * ev + S[:, 0:3] - C.kd_vel * (v - S[:, 6:9]) / C.tau[0]
    F = m[:, None] * a
    F[:, 2] -= m * g
    tmin, tmax = C.thrust
    fzc = np.clip(F[:, 2], -tmax, -tmin)
    hmax = np.minimum(-fzc * C.tan_tilt, np.sqrt(np.maximum(tmax * tmax - fzc * fzc, 0.0)))
    fh = np.hypot(F[:, 0], F[:, 1])
    sat_xy = fh > hmax
    sc = np.where(sat_xy, hmax / np.where(fh > 0, fh, 1.0), 1.0)
    Fc = np.stack((F[:, 0] * sc, F[:, 1] * sc, fzc), axis=-1)
    if C.conventional:      # body z along -F at the reference yaw: q_yaw (x) shortest turn
        zd = -Fc / np.linalg.norm(Fc, axis=1)[:, None]
        psi = R[:, R_ATT][:, 2]
        cp, sp = np.cos(psi), np.sin(psi)
        hx, hy = cp * zd[:, 0] + sp * zd[:, 1], cp * zd[:, 1] - sp * zd[:, 0]
        turn = np.stack((1.0 + zd[:, 2], -hy, hx, np.zeros_like(hx)), axis=-1)
        turn /= np.linalg.norm(turn, axis=1)[:, None]
        yaw = np.stack((np.cos(0.5 * psi), 0 * psi, 0 * psi, np.sin(0.5 * psi)), axis=-1)
        qsp = _quat_mul(yaw, turn)
    else:
        qsp = np.broadcast_to(euler_to_quat(R[:, R_ATT]), (X.shape[0], 4))
    q = X[:, QUAT]
    qe = _quat_mul(q * np.array([1.0, -1.0, -1.0, -1.0]), qsp)
    k = 2.0 / np.linalg.norm(q, axis=1) * np.where(qe[:, 0] >= 0.0, 1.0, -1.0)
    wsp = np.clip(C.kp_att * k[:, None] * qe[:, 1:], -C.rate_max, C.rate_max)
    ew = wsp - w
    M = dz.inertia * (C.kp_rate * ew + S[:, 3:6] - C.kd_rate * (w - S[:, 9:12]) / C.tau[1])
    if C.conventional:
        b3 = quat_to_rotation(q)[:, :, 2]
        T = np.clip(-np.einsum("bi,bi->b", Fc, b3), tmin, tmax)
        U, flags = mix_conventional(np.concatenate((T[:, None], M), axis=1), C.alloc, dz)
    else:
        fb = np.einsum("bji,bj->bi", quat_to_rotation(q), Fc)          # R^T F
        U, flags = allocate_tilt(np.concatenate((fb, M), axis=1), C.alloc, dz)
    aw = C.anti_windup
    hold = aw & (flags != 0)
    hold_xy = hold | (aw & sat_xy & (np.einsum("bi,bi->b", ev[:, :2], F[:, :2]) > 0.0))
    hold_z = hold | (aw & (fzc != F[:, 2]) & ((F[:, 2] - fzc) * ev[:, 2] > 0.0))
    hv = np.stack((np.where(hold_xy, 0.0, C.h),) * 2 + (np.where(hold_z, 0.0, C.h),), axis=-1)
    S[:, 0:3] = np.clip(S[:, 0:3] + C.ki_vel * ev * hv, -C.vel_ilim, C.vel_ilim)
    S[:, 3:6] = np.clip(S[:, 3:6] + C.ki_rate * ew * np.where(hold, 0.0, C.h)[:, None],
                        -C.rate_ilim, C.rate_ilim)
    S[:, 6:9] += min(C.h / C.tau[0], 1.0) * (v - S[:, 6:9])
    S[:, 9:12] += min(C.h / C.tau[1], 1.0) * (w - S[:, 9:12])
    return U, flags


def simulate_pid(X0: np.ndarray, P: np.ndarray, C: PIDParams, pos_ref: np.ndarray,
                 att_ref: np.ndarray, dt: float = 1e-3, n_steps: int = 1000, *,
                 flip_cos: float = -2.0, overspeed_fails: bool = False,
                 design: np.ndarray | None = None) -> SimResult:
    """Cascaded PID closed loop of a batch (either vehicle, ``C.conventional``), setpoint
    reference, controller every step, its state zero at the start; the rest as
    :func:`simulate_tilt_lqr`."""
    S = np.zeros((np.atleast_2d(X0).shape[0], 12))

    def control(X, R, pl, dz, extra):
        return _pid(X, np.broadcast_to(R, (X.shape[0], NR)), pl, dz, C, extra[0])

    return _run(X0, P, design, setpoint_reference(pos_ref, att_ref), control, [(S, True)],
                dt, n_steps, flip_cos, overspeed_fails)


# --------------------------------------------------------------------------- SE(3)


def _se3(X, R, pl, dz, gains, thrust, M_inv):
    """Lee, Leok, McClamroch 2010 in position mode (``rotorlab.control.se3``):
    ``gains = (k_x, k_v, k_R, k_Omega)``, the paper's scalars; ``thrust`` the range (N)."""
    kx, kv, kR, kW = gains
    m, g = dz.m[:, None], dz.g
    A = -kx * (X[:, POS] - R[:, R_POS]) - kv * (X[:, VEL] - R[:, R_VEL]) + m * R[:, R_ACC]
    A[:, 2] -= dz.m * g
    Rm = quat_to_rotation(X[:, QUAT])
    f = np.clip(-np.einsum("bi,bi->b", A, Rm[:, :, 2]), thrust[0], thrust[1])
    b3d = -A / np.linalg.norm(A, axis=1)[:, None]
    psi = R[:, R_ATT][:, 2]
    b1d = np.stack((np.cos(psi), np.sin(psi), np.zeros_like(psi)), axis=-1)
    b2d = np.cross(b3d, b1d)
    b2d /= np.linalg.norm(b2d, axis=1)[:, None]
    Rd = np.stack((np.cross(b2d, b3d), b2d, b3d), axis=-1)
    E = np.einsum("bki,bkj->bij", Rd, Rm)
    E = E - E.transpose(0, 2, 1)
    eR = 0.5 * np.stack((E[:, 2, 1], E[:, 0, 2], E[:, 1, 0]), axis=-1)
    w = X[:, OMEGA]
    M = -kR * eR - kW * w + np.cross(w, dz.inertia * w)
    return mix_conventional(np.concatenate((f[:, None], M), axis=1), M_inv, dz)


def simulate_conventional_se3(X0: np.ndarray, P: np.ndarray, M_inv: np.ndarray,
                              gains: tuple[float, float, float, float],
                              thrust: tuple[float, float], pos_ref: np.ndarray,
                              att_ref: np.ndarray, dt: float = 1e-3, n_steps: int = 1000, *,
                              flip_cos: float = -2.0, overspeed_fails: bool = False,
                              design: np.ndarray | None = None) -> SimResult:
    """Geometric-control closed loop of a batch of conventional vehicles (position mode),
    setpoint reference, controller every step; the rest as :func:`simulate_tilt_lqr`."""
    def control(X, R, pl, dz, extra):
        return _se3(X, np.broadcast_to(R, (X.shape[0], NR)), pl, dz, gains, thrust, M_inv)

    return _run(X0, P, design, setpoint_reference(pos_ref, att_ref), control, [], dt,
                n_steps, flip_cos, overspeed_fails)


# --------------------------------------------------------------------------- closed loop


@dataclass
class SimResult:
    """What a batch run keeps: final states ``(B, NX)``, the running summary ``(B, NSUM)``
    (``SUMMARY_NAMES``, sampled at every controller update), status ``(B,)`` (``STATUS_*``)
    and steps done ``(B,)``."""

    x: np.ndarray
    summary: np.ndarray
    status: np.ndarray
    steps: np.ndarray


def setpoint_reference(pos_ref: np.ndarray, att_ref: np.ndarray) -> np.ndarray:
    """Packed setpoint reference ``(NR,)`` or ``(B, NR)``: pose held, derivatives zero."""
    pos_ref = np.asarray(pos_ref, dtype=np.float64)
    att_ref = np.asarray(att_ref, dtype=np.float64)
    shape = np.broadcast_shapes(pos_ref.shape, att_ref.shape)
    R = np.zeros(shape[:-1] + (NR,))
    R[..., R_POS] = pos_ref
    R[..., R_ATT] = att_ref
    return R


def _run(X0, P, design, R, control, per_vehicle, dt, n_steps, flip_cos, overspeed_fails):
    """Shared time loop. ``control(X, R, pl, dz, extra) -> (U, flags)``; ``per_vehicle`` lists
    the extra arrays with a leading batch axis (compressed with the batch when vehicles
    stop)."""
    X = np.array(np.atleast_2d(X0), dtype=np.float64)
    B = X.shape[0]
    pl = Plant(P, B)
    dz = pl if design is None else Plant(design, B)
    R = np.asarray(R, dtype=np.float64)
    R_batched = R.ndim == 2
    R = np.atleast_2d(R)
    extra = [(np.asarray(e), bool(b)) for e, b in per_vehicle]
    qref = euler_to_quat(R[:, R_ATT])          # attitude error of the summary
    out_x = np.empty_like(X)
    out_sum = np.zeros((B, NSUM))
    out_status = np.zeros(B, dtype=np.int64)
    out_steps = np.full(B, n_steps, dtype=np.int64)
    idx = np.arange(B)                         # rows still running
    summ = np.zeros((B, NSUM))
    flags_acc = np.zeros(B, dtype=np.int64)
    nmax_fail = pl.nmax4 * (1.0 + 1e-6)

    def stop(rows_local, status, k):
        """Record the vehicles ``rows_local`` (of the running set) as stopped after ``k``
        steps and drop them from the running arrays; returns the keep mask."""
        nonlocal X, R, qref, idx, summ, flags_acc, pl, dz, extra, nmax_fail
        g = idx[rows_local]
        out_x[g] = X[rows_local]
        summ[rows_local, S_FLAGS] = flags_acc[rows_local]
        out_sum[g] = summ[rows_local]
        out_status[g] = status[rows_local]
        out_steps[g] = k
        keep = np.ones(idx.size, dtype=bool)
        keep[rows_local] = False
        idx, X, summ, flags_acc = idx[keep], X[keep], summ[keep], flags_acc[keep]
        if R_batched:
            R, qref = R[keep], qref[keep]
        dz = dz.take(keep) if dz is not pl else None
        pl = pl.take(keep)
        dz = pl if dz is None else dz
        nmax_fail = nmax_fail[keep]
        extra = [(e[keep] if b else e, b) for e, b in extra]
        return keep

    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for k in range(n_steps):
            if idx.size == 0:
                break
            U, flags = control(X, R, pl, dz, [e for e, _ in extra])
            apply_command(X, U, pl)
            # summary, sampled after the command is applied (running maxima ignore NaN, as
            # rotorlab's max() does)
            e2 = np.einsum("bi,bi->b", X[:, POS] - R[:, R_POS], X[:, POS] - R[:, R_POS])
            summ[:, S_POS_SQ] += e2
            np.fmax(summ[:, S_POS_MAX], np.sqrt(e2), out=summ[:, S_POS_MAX])
            ang = attitude_error_angle(qref, X[:, QUAT])
            summ[:, S_ATT_SQ] += ang * ang
            np.fmax(summ[:, S_ATT_MAX], ang, out=summ[:, S_ATT_MAX])
            np.fmax(summ[:, S_ROTOR_MAX], np.fmax.reduce(X[:, ROTOR], axis=1),
                    out=summ[:, S_ROTOR_MAX])
            np.fmax(summ[:, S_TILT_MAX], np.fmax.reduce(np.abs(X[:, TILT]), axis=1),
                    out=summ[:, S_TILT_MAX])
            summ[:, S_SAMPLES] += 1.0
            flags_acc |= flags
            summ[:, S_SATURATED] += (flags & SATURATED) != 0
            # stop at the controller: a clipped rotor (with overspeed_fails) or a non-finite
            # command (which wins), after the command is applied and sampled
            over = (flags & FLAG_ROTOR_LIMIT) != 0 if overspeed_fails else None
            finite_u = np.isfinite(U)
            if (over is not None and over.any()) or not finite_u.all():
                status = np.zeros(X.shape[0], dtype=np.int64)
                if over is not None:
                    status[over] = STATUS_OVERSPEED
                status[~finite_u.all(axis=1)] = STATUS_NONFINITE
                U = U[stop(np.flatnonzero(status), status, k)]
                if idx.size == 0:
                    break
            X = rk4_step(X, U, pl, dt)
            # failure checks
            qx, qy = X[:, 7], X[:, 8]
            flip = 1.0 - 2.0 * (qx * qx + qy * qy) < flip_cos
            over = X[:, ROTOR] > nmax_fail
            finite = np.isfinite(X)
            if flip.any() or over.any() or not finite.all():
                status = np.zeros(X.shape[0], dtype=np.int64)
                status[flip] = STATUS_FLIP
                status[over.any(axis=1)] = STATUS_OVERSPEED
                status[~finite.all(axis=1)] = STATUS_NONFINITE
                stop(np.flatnonzero(status), status, k + 1)
    summ[:, S_FLAGS] = flags_acc
    out_x[idx] = X
    out_sum[idx] = summ
    return SimResult(out_x, out_sum, out_status, out_steps)


def simulate_tilt_lqr(X0: np.ndarray, P: np.ndarray, Kp: np.ndarray, Kt: np.ndarray,
                      A_pinv: np.ndarray, pos_ref: np.ndarray, att_ref: np.ndarray,
                      dt: float = 1e-3, n_steps: int = 1000, *, feedforward: bool = False,
                      flip_cos: float = -2.0, overspeed_fails: bool = False,
                      design: np.ndarray | None = None) -> SimResult:
    """Tilt-rotor LQR closed loop of a batch, setpoint reference, controller every step.

    ``X0`` ``(B, NX)``; ``P`` ``(NP,)`` or ``(B, NP)``; ``Kp``, ``Kt`` ``(3, 6)`` or
    ``(B, 3, 6)``; ``A_pinv`` ``(8, 6)`` or ``(B, 8, 6)``; ``pos_ref`` (m, NED) and
    ``att_ref`` (rad, ZYX) ``(3,)`` or ``(B, 3)``. A vehicle stops (final state kept) when
    its state or command is not finite, a rotor exceeds its limit, ``R_33 < flip_cos`` or
    (with ``overspeed_fails``) the allocation clips a rotor, as in rotorlab's closed loop.
    ``design``: packed parameters ``(NP,)`` or ``(B, NP)`` of the vehicle the controller
    was designed for (its mass, g, inertia and limits; default ``P``), so that perturbed
    plants can fly a nominal controller.
    """
    Kp, Kt, A_pinv = (np.asarray(a, dtype=np.float64) for a in (Kp, Kt, A_pinv))
    per_vehicle = [(Kp, Kp.ndim == 3), (Kt, Kt.ndim == 3), (A_pinv, A_pinv.ndim == 3)]

    def control(X, R, pl, dz, extra):
        U, _, flags = _lqr(X, R, pl, dz, extra[0], extra[1], extra[2], feedforward)
        return U, flags

    return _run(X0, P, design, setpoint_reference(pos_ref, att_ref), control, per_vehicle, dt,
                n_steps, flip_cos, overspeed_fails)


def simulate_conventional_smc(X0: np.ndarray, P: np.ndarray, M_inv: np.ndarray,
                              pos_ref: np.ndarray, att_ref: np.ndarray, dt: float = 1e-3,
                              n_steps: int = 1000, *, mode: str = "attitude",
                              att_gains=(5.0, 1.0, 3.0), alt_gains=(5.0, 1.0, 3.0),
                              xy_gains=(1.0, 0.1, 0.5), boundary_layer: float = 0.0,
                              max_tilt: float = math.radians(30.0), flip_cos: float = -2.0,
                              overspeed_fails: bool = False,
                              design: np.ndarray | None = None) -> SimResult:
    """Conventional-quadrotor backstepping SMC closed loop of a batch (``mode`` ``"attitude"``
    or ``"position"``), setpoint reference, controller every step. ``M_inv`` ``(4, 4)`` or
    ``(B, 4, 4)``; gains ``(k, q, alpha)`` ``(3,)`` or ``(B, 3)``; the rest as
    :func:`simulate_tilt_lqr`."""
    arrs = [np.asarray(a, dtype=np.float64) for a in (M_inv, att_gains, alt_gains, xy_gains)]
    per_vehicle = [(arrs[0], arrs[0].ndim == 3)] + [(a, a.ndim == 2) for a in arrs[1:]]

    def control(X, R, pl, dz, extra):
        C = SMCParams(extra[0], mode, extra[1], extra[2], extra[3], boundary_layer, max_tilt)
        U, flags, _, _ = _smc(X, R, pl, dz, C)
        return U, flags

    return _run(X0, P, design, setpoint_reference(pos_ref, att_ref), control, per_vehicle, dt,
                n_steps, flip_cos, overspeed_fails)


# --------------------------------------------------------------------------- setup helpers
# (the only places that use rotorlab: gain matrices and allocation inverses)


def lqr_setup(P: np.ndarray, config: Any = None) -> dict[str, Any]:
    """``Kp``, ``Kt``, ``A_pinv`` and ``feedforward`` for :func:`simulate_tilt_lqr` from
    rotorlab's ``LQRConfig`` (default: the paper's weights) and ``allocation_pinv``."""
    from rotorlab.control.allocation import allocation_pinv
    from rotorlab.control.lqr import LQRConfig
    cfg = config if config is not None else LQRConfig()
    Kp, Kt = cfg.gains(P[P_MASS], P[P_IXX], P[P_IYY], P[P_IZZ])
    return {"Kp": Kp, "Kt": Kt, "A_pinv": allocation_pinv(P), "feedforward": cfg.feedforward}


def smc_setup(P: np.ndarray, config: Any = None) -> dict[str, Any]:
    """Keyword arguments of :func:`simulate_conventional_smc` (and the fields of
    :class:`SMCParams`) from rotorlab's ``SMCConfig`` and ``mixer_inverse``."""
    from rotorlab.control.allocation import mixer_inverse
    from rotorlab.control.smc import SMCConfig
    cfg = config if config is not None else SMCConfig()
    g = lambda s: np.array([s.k, s.q, s.alpha])  # noqa: E731
    return {"M_inv": mixer_inverse(P), "mode": cfg.mode, "att_gains": g(cfg.attitude),
            "alt_gains": g(cfg.altitude), "xy_gains": g(cfg.xy),
            "boundary_layer": cfg.boundary_layer, "max_tilt": cfg.max_tilt}


def pid_setup(P: np.ndarray, config: Any, period: float) -> PIDParams:
    """:class:`PIDParams` from rotorlab's ``PIDConfig`` for parameters ``P`` and the
    control period (s)."""
    from rotorlab.control.allocation import allocation_pinv, mixer_inverse
    from rotorlab.control.pid import max_thrust
    c = config
    xyz = lambda pair: np.array([pair[0], pair[0], pair[1]])  # noqa: E731
    conventional = not P[P_TILT_MAX] > 0.0
    big = np.full(3, 1e300)
    return PIDParams(
        conventional, mixer_inverse(P) if conventional else allocation_pinv(P),
        xyz(c.kp_position), np.array(c.velocity_max), xyz(c.kp_velocity),
        xyz(c.ki_velocity), xyz(c.kd_velocity),
        xyz(c.velocity_integral_limit) if c.anti_windup else big, np.array(c.derivative_tau),
        math.tan(c.max_tilt), np.array(c.thrust_range) * max_thrust(P[P_KF], P[P_NMAX]),
        np.array(c.kp_attitude), np.array(c.rate_max), np.array(c.kp_rate),
        np.array(c.ki_rate), np.array(c.kd_rate),
        np.array(c.rate_integral_limit) if c.anti_windup else big, c.anti_windup, period)


def se3_setup(P: np.ndarray, config: Any) -> dict[str, Any]:
    """Keyword arguments of :func:`simulate_conventional_se3` from rotorlab's
    ``SE3Config`` (position mode) and ``mixer_inverse``."""
    from rotorlab.control.allocation import mixer_inverse
    from rotorlab.control.pid import max_thrust
    gains = config.gains(P[P_MASS], min(P[P_IXX], P[P_IYY], P[P_IZZ]))
    return {"M_inv": mixer_inverse(P), "gains": gains,
            "thrust": tuple(np.array(config.thrust_range) * max_thrust(P[P_KF], P[P_NMAX]))}


def hover_states(P: np.ndarray, B: int, spread: float = 0.0, seed: int = 0) -> np.ndarray:
    """``B`` hover states (rotors at hover speed, tilts zero) with positions, attitudes and
    velocities perturbed uniformly by ``spread`` (m, rad/10, m/s/10)."""
    P = np.asarray(P, dtype=np.float64)
    rng = np.random.default_rng(seed)
    X = np.zeros((B, NX))
    X[:, POS] = rng.uniform(-spread, spread, (B, 3))
    X[:, VEL] = rng.uniform(-spread, spread, (B, 3)) * 0.1
    X[:, QUAT] = euler_to_quat(rng.uniform(-spread, spread, (B, 3)) * 0.1)
    X[:, ROTOR] = math.sqrt(P[P_MASS] * P[P_G] / (4.0 * P[P_KF]))
    return X


# --------------------------------------------------------------------------- benchmark


def _bench() -> None:  # pragma: no cover - manual benchmark
    """Vehicle-steps per second of both closed loops (best of ``repeat`` runs)."""
    import time

    from rotorlab.params import ModelOptions, load_preset, pack

    P2 = pack(load_preset("paper2"), ModelOptions())
    lq = lqr_setup(P2)
    P1 = pack(load_preset("paper1"), ModelOptions())
    sm = smc_setup(P1)

    def lqr_run(B, steps):
        return simulate_tilt_lqr(hover_states(P2, B, 0.2), P2, lq["Kp"], lq["Kt"],
                                 lq["A_pinv"], [0.5, -0.5, -1.0], [0.0, 0.0, 0.3], 1e-3, steps)

    def smc_run(B, steps):
        return simulate_conventional_smc(hover_states(P1, B, 0.2), P1, pos_ref=[0, 0, -1.0],
                                         att_ref=[0.0, 0.0, 0.3], dt=1e-3, n_steps=steps, **sm)

    for name, fn in (("tilt-rotor LQR (paper2)", lqr_run),
                     ("conventional SMC (paper1)", smc_run)):
        fn(1, 10)
        for B, steps, repeat in ((1, 2000, 3), (100, 1000, 3), (10000, 200, 2)):
            best = math.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                res = fn(B, steps)
                best = min(best, time.perf_counter() - t0)
            ok = int((res.status == 0).sum())
            print(f"{name:26s} B={B:6d} steps={steps:5d}: {B * steps / best:10.0f} "
                  f"vehicle-steps/s ({best:.2f} s, {ok}/{B} ok)")


if __name__ == "__main__":  # pragma: no cover
    _bench()
