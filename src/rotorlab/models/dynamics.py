"""The plant: one right-hand side ``dx/dt = f(x, u, P)`` for every vehicle and variant.

World NED, body FRD, SI units; state, command and parameter layouts in ``rotorlab.layout``.

Full variant (paper 2 eq. 1-8, paper 1 eq. 1 corrected)::

    dP/dt   = V
    m dV/dt = m g e3 + R(q) sum_i B_R_Ri T_i                          (NED: gravity +z)
    dq/dt   = 1/2 q (x) [0, omega]
    I domega/dt = M - omega x I omega
    M = sum_i [ O_i x B_R_Ri T_i  +  B_R_Ri Q_i                       (eq. 4, 5)
                - J_alpha d2alpha_i/dt2  B_R_Ri e_x                   (eq. 6, servo reaction)
                + J_p s_i n_i (omega + dalpha_i/dt B_R_Ri e_x) x B_R_Ri e_z ]   (eq. 7, gyro)

The gyroscopic term is the reaction of rotor i's angular momentum ``-J_p s_i n_i B_R_Ri e_z``
(the rotor spins against its drag torque ``Q_i = s_i k_m n_i^2``), carried by the rotor frame
rotating at ``omega + dalpha_i/dt e_x``. Paper 2 prints ``(-1)^f(i)`` with
``f = (0, 0, 1, 1)`` there; it must be ``s_i = (-1)^(i-1)`` of eq. 5 (ERRATA.md), otherwise
total angular momentum is not conserved (``tests/test_physics.py``).

Simplified variant (the papers' eq. 9): the three ``OMEGA`` slots hold the Euler rates and
``d2Theta/dt2 = I^-1 (M - [dTheta x I dTheta])`` (the bracket only with ``rigid_coupling``:
paper 1 eq. 9 keeps it, paper 2 eq. 9 drops it). The attitude quaternion is still what is
integrated, driven by the body rate ``W^-1(Theta) dTheta/dt`` so that the Euler angles follow
``dTheta/dt`` exactly, without gimbal lock in the state.

Actuators (each rotor and servo independently):

* rotor ``ideal``: ``n = n_c`` (set by the simulator when a command is applied);
  ``first_order``: ``dn/dt = (n_c - n) / tau``; ``dc_motor`` (paper 1 eq. 13):
  ``dn/dt = b V - beta0 - beta1 n - beta2 n^2`` with the voltage from steady-state inversion
  plus a proportional speed loop, ``V = (beta0 + beta1 n_c + beta2 n_c^2) / b + k_w (n_c - n)``,
  limited to ``[0, V_max]``.
* servo ``ideal``: ``alpha = alpha_c``; ``first_order``: ``dalpha/dt = (alpha_c - alpha) / tau``
  limited to the rate limit; ``second_order``:
  ``d2alpha/dt2 = wn^2 (alpha_c - alpha) - 2 zeta wn dalpha/dt`` with the rate limited.
"""

from __future__ import annotations

import math

import numpy as np

from .. import layout as L
from .._jit import jit, jit_alloc, jit_inline
from ..frames import (body_rates_from_euler_rates, body_to_world, quat_to_euler,
                      quat_to_euler_trig)
from ..geometry import rotor_wrench


@jit
def _rotor_rate(n: float, n_c: float, P: np.ndarray, model: int) -> float:
    if model == L.ROTOR_FIRST_ORDER:
        return (n_c - n) / P[L.P_ROTOR_TAU]
    if model == L.ROTOR_DC_MOTOR:
        b, b0, b1, b2 = P[L.P_MB], P[L.P_MBETA0], P[L.P_MBETA1], P[L.P_MBETA2]
        v = (b0 + b1 * n_c + b2 * n_c * n_c) / b + P[L.P_MKW] * (n_c - n)
        v = min(max(v, 0.0), P[L.P_VMAX])
        dn = b * v - b0 - b1 * n - b2 * n * n
        if n <= 0.0 and dn < 0.0:
            dn = 0.0
        return dn
    return 0.0


@jit
def servo_motion(a: float, a_dot: float, a_c: float, P: np.ndarray,
                 model: int) -> tuple[float, float, float]:
    """Servo ``i``'s tilt rate, rate-slot derivative and tilt acceleration.

    Returns ``(rate, d rate_slot/dt, d2alpha/dt2)`` in rad/s and rad/s^2. ``d alpha/dt`` is
    ``rate``; the acceleration feeds the servo reaction torque. A first-order servo has no
    rate state: its slot stays at zero.
    """
    rmax = P[L.P_TILT_RATE_MAX]
    if model == L.SERVO_FIRST_ORDER:
        tau = P[L.P_SERVO_TAU]
        rate = (a_c - a) / tau
        if rate > rmax:
            return rmax, 0.0, 0.0
        if rate < -rmax:
            return -rmax, 0.0, 0.0
        return rate, 0.0, -rate / tau
    if model == L.SERVO_SECOND_ORDER:
        wn, zeta = P[L.P_SERVO_WN], P[L.P_SERVO_ZETA]
        acc = wn * wn * (a_c - a) - 2.0 * zeta * wn * a_dot
        if (a_dot >= rmax and acc > 0.0) or (a_dot <= -rmax and acc < 0.0):
            acc = 0.0
        return a_dot, acc, acc
    return 0.0, 0.0, 0.0


@jit
def actuator_wrench(x: np.ndarray, u: np.ndarray, P: np.ndarray,
                    dx: np.ndarray) -> tuple[float, float, float, float, float, float, float,
                                             float, float]:
    """Actuator derivatives into ``dx``; returns the rotors' action on the body ``w``.

    ``w[0:3]``: force (FRD, N); ``w[3:6]``: moment without the body-rate part of the
    gyroscopic term (N m); ``w[6:9]``: ``H = sum_i J_p s_i n_i B_R_Ri e_z`` (N m s), so that the
    total moment is ``w[3:6] + omega x H``. The split is exact: the gyroscopic torque
    ``J_p s_i n_i (omega + dalpha_i/dt e_x,i) x e_z,i`` is linear in ``omega``.
    """
    rotor_model = int(P[L.P_ROTOR_MODEL])
    servo_model = int(P[L.P_SERVO_MODEL])
    gyro = P[L.P_GYRO] != 0.0
    react = P[L.P_SERVO_REACTION] != 0.0
    jr, ja = P[L.P_JR], P[L.P_JA]
    fx = fy = fz = mx = my = mz = hx = hy = hz = 0.0
    for i in range(4):
        dx[L.ROTOR0 + i] = _rotor_rate(x[L.ROTOR0 + i], u[L.CMD_ROTOR0 + i], P, rotor_model)
        rate, dslot, acc = servo_motion(x[L.TILT0 + i], x[L.TILT_RATE0 + i],
                                        u[L.CMD_TILT0 + i], P, servo_model)
        dx[L.TILT0 + i] = rate
        dx[L.TILT_RATE0 + i] = dslot
        n = x[L.ROTOR0 + i]
        al = x[L.TILT0 + i]
        sal, cal = math.sin(al), math.cos(al)
        n2 = n * n
        r = rotor_wrench(P, i, n2 * sal, n2 * cal)
        fx += r[0]
        fy += r[1]
        fz += r[2]
        mx += r[3]
        my += r[4]
        mz += r[5]
        if gyro or react:
            ca, sa = P[L.P_ARM_COS0 + i], P[L.P_ARM_SIN0 + i]
            # rotor-frame axes in the body: e_x = Rz(a) e_x, e_z = Rz(a) Rx(alpha) e_z
            ezx, ezy, ezz = sa * sal, -ca * sal, cal
            if react:
                mx -= ja * acc * ca
                my -= ja * acc * sa
            if gyro:
                h = jr * P[L.P_SPIN0 + i] * n
                # tilt-rate part: h rate (e_x x e_z), e_x = [ca, sa, 0]
                mx += h * rate * (sa * ezz)
                my += h * rate * (-ca * ezz)
                mz += h * rate * (ca * ezy - sa * ezx)
                hx += h * ezx
                hy += h * ezy
                hz += h * ezz
    return fx, fy, fz, mx, my, mz, hx, hy, hz


@jit_alloc
def body_wrench(x: np.ndarray, u: np.ndarray, P: np.ndarray, omega: np.ndarray,
                out: np.ndarray) -> None:
    """Total rotor force and moment on the body (FRD, N and N m) into ``out[0:6]`` at body
    rate ``omega`` (rad/s), gyroscopic and servo reaction terms included as the options say."""
    w = actuator_wrench(x, u, P, np.empty(x.shape[0]))
    out[0], out[1], out[2] = w[0], w[1], w[2]
    out[3] = w[3] + omega[1] * w[8] - omega[2] * w[7]
    out[4] = w[4] + omega[2] * w[6] - omega[0] * w[8]
    out[5] = w[5] + omega[0] * w[7] - omega[1] * w[6]


@jit_inline
def rigid_body_derivative(x: np.ndarray, P: np.ndarray, w: tuple[float, ...],
                          dx: np.ndarray) -> None:
    """Position, velocity, attitude and rate slots of ``dx`` under the rotors' action ``w``
    (see ``actuator_wrench``)."""
    qw, qx, qy, qz = x[L.QW], x[L.QX], x[L.QY], x[L.QZ]
    w0, w1, w2 = x[L.WX], x[L.WY], x[L.WZ]
    if P[L.P_SMALL_ANGLE] != 0.0:
        phi, theta, _psi = quat_to_euler(qw, qx, qy, qz)
        bp, bq, br = body_rates_from_euler_rates(phi, theta, w0, w1, w2)
    else:
        bp, bq, br = w0, w1, w2
    m = P[L.P_MASS]
    ax, ay, az = body_to_world(qw, qx, qy, qz, w[0], w[1], w[2])
    dx[L.PX], dx[L.PY], dx[L.PZ] = x[L.VX], x[L.VY], x[L.VZ]
    dx[L.VX] = ax / m
    dx[L.VY] = ay / m
    dx[L.VZ] = az / m + P[L.P_G]
    ixx, iyy, izz = P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ]
    mx = w[3] + w1 * w[8] - w2 * w[7]
    my = w[4] + w2 * w[6] - w0 * w[8]
    mz = w[5] + w0 * w[7] - w1 * w[6]
    if P[L.P_RIGID_COUPLING] != 0.0:
        mx -= w1 * w2 * (izz - iyy)
        my -= w2 * w0 * (ixx - izz)
        mz -= w0 * w1 * (iyy - ixx)
    dx[L.WX] = mx / ixx
    dx[L.WY] = my / iyy
    dx[L.WZ] = mz / izz
    dx[L.QW] = 0.5 * (-qx * bp - qy * bq - qz * br)
    dx[L.QX] = 0.5 * (qw * bp + qy * br - qz * bq)
    dx[L.QY] = 0.5 * (qw * bq + qz * bp - qx * br)
    dx[L.QZ] = 0.5 * (qw * br + qx * bq - qy * bp)


@jit
def derivative(x: np.ndarray, u: np.ndarray, P: np.ndarray, dx: np.ndarray) -> None:
    """Write ``dx/dt`` of the plant at state ``x`` under the held command ``u`` into ``dx``.

    Time-invariant: the command carries all time dependence.
    """
    rigid_body_derivative(x, P, actuator_wrench(x, u, P, dx), dx)


@jit
def actuators_frozen(P: np.ndarray) -> bool:
    """True when no actuator has dynamics (ideal rotors and servos): their state and so the
    rotors' action ``w`` stay constant over an integration step."""
    return int(P[L.P_ROTOR_MODEL]) == L.ROTOR_IDEAL and int(P[L.P_SERVO_MODEL]) == L.SERVO_IDEAL


@jit_inline
def attitude_state(x: np.ndarray, P: np.ndarray) -> tuple[float, float, float, float, float,
                                                           float]:
    """Euler angles (rad) and Euler rates (rad/s) of state ``x``, as controllers see them.

    Full variant: ``dTheta/dt = W(phi, theta) omega``. Simplified variant: the rate slots
    hold the Euler rates already.
    """
    phi, theta, psi, sf, cf, st, ct = quat_to_euler_trig(x[L.QW], x[L.QX], x[L.QY], x[L.QZ])
    p, q, r = x[L.WX], x[L.WY], x[L.WZ]
    if P[L.P_SMALL_ANGLE] != 0.0:
        return phi, theta, psi, p, q, r
    if abs(ct) < 1e-9:
        ct = 1e-9 if ct >= 0.0 else -1e-9
    tt = st / ct
    return (phi, theta, psi, p + sf * tt * q + cf * tt * r, cf * q - sf * r,
            (sf * q + cf * r) / ct)
