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
from .._jit import jit
from ..frames import body_rates_from_euler_rates, quat_to_euler, quat_to_rotation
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
def body_wrench(x: np.ndarray, u: np.ndarray, P: np.ndarray, tilt_acc: np.ndarray,
                tilt_rate: np.ndarray, omega: np.ndarray, out: np.ndarray) -> None:
    """Total rotor force and moment on the body (FRD, N and N m) into ``out[0:6]``.

    ``tilt_acc``/``tilt_rate`` are the servos' angular accelerations and rates (rad/s^2,
    rad/s); ``omega`` the body rate used by the gyroscopic term (rad/s).
    """
    out[:] = 0.0
    gyro = P[L.P_GYRO] != 0.0
    react = P[L.P_SERVO_REACTION] != 0.0
    jr, ja = P[L.P_JR], P[L.P_JA]
    for i in range(4):
        n = x[L.ROTOR0 + i]
        al = x[L.TILT0 + i]
        sal, cal = math.sin(al), math.cos(al)
        n2 = n * n
        rotor_wrench(P, i, n2 * sal, n2 * cal, out)
        if gyro or react:
            a = P[L.P_ARM_ANGLE0 + i]
            ca, sa = math.cos(a), math.sin(a)
            # rotor-frame axes in the body: e_x = Rz(a) e_x, e_z = Rz(a) Rx(alpha) e_z
            exx, exy = ca, sa
            ezx, ezy, ezz = sa * sal, -ca * sal, cal
            if react:
                out[3] -= ja * tilt_acc[i] * exx
                out[4] -= ja * tilt_acc[i] * exy
            if gyro:
                wx = omega[0] + tilt_rate[i] * exx
                wy = omega[1] + tilt_rate[i] * exy
                wz = omega[2]
                h = jr * P[L.P_SPIN0 + i] * n
                out[3] += h * (wy * ezz - wz * ezy)
                out[4] += h * (wz * ezx - wx * ezz)
                out[5] += h * (wx * ezy - wy * ezx)


@jit
def derivative(x: np.ndarray, u: np.ndarray, P: np.ndarray, dx: np.ndarray) -> None:
    """Write ``dx/dt`` of the plant at state ``x`` under the held command ``u`` into ``dx``.

    Time-invariant: the command carries all time dependence.
    """
    rotor_model = int(P[L.P_ROTOR_MODEL])
    servo_model = int(P[L.P_SERVO_MODEL])
    tilt_acc = np.empty(4)
    tilt_rate = np.empty(4)
    for i in range(4):
        dx[L.ROTOR0 + i] = _rotor_rate(x[L.ROTOR0 + i], u[L.CMD_ROTOR0 + i], P, rotor_model)
        rate, dslot, acc = servo_motion(x[L.TILT0 + i], x[L.TILT_RATE0 + i],
                                        u[L.CMD_TILT0 + i], P, servo_model)
        tilt_rate[i] = rate
        tilt_acc[i] = acc
        dx[L.TILT0 + i] = rate
        dx[L.TILT_RATE0 + i] = dslot

    qw, qx, qy, qz = x[L.QW], x[L.QX], x[L.QY], x[L.QZ]
    w = x[L.WX:L.WZ + 1]
    small_angle = P[L.P_SMALL_ANGLE] != 0.0
    if small_angle:
        phi, theta, _psi = quat_to_euler(qw, qx, qy, qz)
        bp, bq, br = body_rates_from_euler_rates(phi, theta, w[0], w[1], w[2])
    else:
        bp, bq, br = w[0], w[1], w[2]

    wrench = np.empty(6)
    body_wrench(x, u, P, tilt_acc, tilt_rate, w, wrench)

    R = quat_to_rotation(qw, qx, qy, qz)
    m = P[L.P_MASS]
    for k in range(3):
        dx[L.PX + k] = x[L.VX + k]
        dx[L.VX + k] = (R[k, 0] * wrench[0] + R[k, 1] * wrench[1] + R[k, 2] * wrench[2]) / m
    dx[L.VZ] += P[L.P_G]

    ixx, iyy, izz = P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ]
    mx, my, mz = wrench[3], wrench[4], wrench[5]
    if P[L.P_RIGID_COUPLING] != 0.0:
        mx -= w[1] * w[2] * (izz - iyy)
        my -= w[2] * w[0] * (ixx - izz)
        mz -= w[0] * w[1] * (iyy - ixx)
    dx[L.WX] = mx / ixx
    dx[L.WY] = my / iyy
    dx[L.WZ] = mz / izz

    dx[L.QW] = 0.5 * (-qx * bp - qy * bq - qz * br)
    dx[L.QX] = 0.5 * (qw * bp + qy * br - qz * bq)
    dx[L.QY] = 0.5 * (qw * bq + qz * bp - qx * br)
    dx[L.QZ] = 0.5 * (qw * br + qx * bq - qy * bp)


@jit
def attitude_state(x: np.ndarray, P: np.ndarray) -> tuple[float, float, float, float, float,
                                                           float]:
    """Euler angles (rad) and Euler rates (rad/s) of state ``x``, as controllers see them.

    Full variant: ``dTheta/dt = W(phi, theta) omega``. Simplified variant: the rate slots
    hold the Euler rates already.
    """
    phi, theta, psi = quat_to_euler(x[L.QW], x[L.QX], x[L.QY], x[L.QZ])
    p, q, r = x[L.WX], x[L.WY], x[L.WZ]
    if P[L.P_SMALL_ANGLE] != 0.0:
        return phi, theta, psi, p, q, r
    sf, cf = math.sin(phi), math.cos(phi)
    ct = math.cos(theta)
    if abs(ct) < 1e-9:
        ct = 1e-9 if ct >= 0.0 else -1e-9
    tt = math.sin(theta) / ct
    return (phi, theta, psi, p + sf * tt * q + cf * tt * r, cf * q - sf * r,
            (sf * q + cf * r) / ct)
