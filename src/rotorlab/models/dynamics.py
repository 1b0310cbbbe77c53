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
``f = (0, 0, 1, 1)`` there; it must be ``s_i = (-1)^(i-1)`` of eq. 5 (docs/errata.md),
otherwise total angular momentum is not conserved (``tests/test_dynamics.py``:
``test_total_angular_momentum_with_spinning_rotors_is_conserved``,
``test_printed_gyro_spin_signs_would_not_conserve_angular_momentum``).

Simplified variant (the papers' eq. 9): the three ``OMEGA`` slots hold the Euler rates and
``d2Theta/dt2 = I^-1 (M - [dTheta x I dTheta])`` (the bracket only with ``rigid_coupling``:
paper 1 eq. 9 keeps it, paper 2 eq. 9 drops it). The attitude quaternion is still what is
integrated, driven by the body rate ``W^-1(Theta) dTheta/dt`` so that the Euler angles follow
``dTheta/dt`` exactly, without gimbal lock in the state.

Exact rotor groups (``model.rotor_group_inertia``; docs/equations.md): with ``H`` the total
angular momentum about the centre of mass in body axes::

    H = I(alpha) omega + sum_i J_alpha dalpha_i/dt e_x,i - sum_i J_p s_i n_i e_z,i
    I(alpha) = diag(ixx, iyy, izz) + sum_i J_p (e_z,i e_z,i^T - e3 e3^T)
    I(alpha) domega/dt = M - omega x H - dI/dt omega - sum_i J_alpha d2alpha_i/dt2 e_x,i
                         + sum_i J_p s_i (dn_i/dt e_z,i + n_i dalpha_i/dt e_x,i x e_z,i)

(``M``: the rotors' forces and drag torques and the external moment; the preset's inertia is
the whole vehicle's with every tilt at zero, so ``I(0) = diag(ixx, iyy, izz)``). On top of
the full variant this adds the tilt groups' gyroscopic term ``-omega x J_alpha dalpha/dt
e_x``, the rotors' acceleration reaction ``J_p s_i dn_i/dt e_z,i``, and the
``J_p (e_z . omega) e_z`` part of each rotor's momentum: the tilt-dependent inertia, its
rate ``dI/dt`` and its share of ``omega x H``. A 3x3 solve replaces the division by the
principal moments. ``rotor_group_action`` writes the terms, ``rigid_body_derivative`` uses
them; the kernels hold the code only when a vehicle of the group has the option.

Actuators (each rotor and servo independently):

* rotor ``ideal``: ``n = n_c`` (set by the simulator when a command is applied);
  ``first_order``: ``dn/dt = (n_c - n) / tau``; ``dc_motor`` (paper 1 eq. 13):
  ``dn/dt = b V - beta0 - beta1 n - beta2 n^2`` with the voltage from steady-state inversion
  plus a proportional speed loop, ``V = (beta0 + beta1 n_c + beta2 n_c^2) / b + k_w (n_c - n)``,
  limited to ``[0, V_max]``.
* servo ``ideal``: ``alpha = alpha_c``; ``first_order``: ``dalpha/dt = (alpha_c - alpha) / tau``
  limited to the rate limit; ``second_order``:
  ``d2alpha/dt2 = wn^2 (alpha_c - alpha) - 2 zeta wn dalpha/dt`` with the rate limited.

Every kernel here works on one lane ``l`` of a group array ``G`` (``layout.LANES``): each
vector argument is the row where that vector starts (``x`` the state, ``u`` the command,
``p`` the parameters, ``d`` the derivative written, ``trig`` the sines and cosines of the
four tilts, ``w`` the rotors' action). The public one-vehicle functions at the end
(``derivative``, ``body_wrench``) pack their arrays into a group of one lane.
"""

from __future__ import annotations

import math

import numpy as np

from .. import layout as L
from .._jit import jit_alloc, jit_inline
from ..group import NACTION, at, load_rows, store_rows
from ..elementary import SINCOS_MAX, sincos
from ..frames import (body_rates_from_euler_rates, body_to_world, quat_to_euler,
                      quat_to_euler_trig)
from ..geometry import rotor_wrench

W = L.LANES


@jit_inline
def _rotor_rate(n: float, n_c: float, G: np.ndarray, l: int, p: int, model: int) -> float:
    if model == L.ROTOR_FIRST_ORDER:
        return (n_c - n) / G[at(p + L.P_ROTOR_TAU, l)]
    if model == L.ROTOR_DC_MOTOR:
        b, b0 = G[at(p + L.P_MB, l)], G[at(p + L.P_MBETA0, l)]
        b1, b2 = G[at(p + L.P_MBETA1, l)], G[at(p + L.P_MBETA2, l)]
        v = (b0 + b1 * n_c + b2 * n_c * n_c) / b + G[at(p + L.P_MKW, l)] * (n_c - n)
        v = min(max(v, 0.0), G[at(p + L.P_VMAX, l)])
        dn = b * v - b0 - b1 * n - b2 * n * n
        if n <= 0.0 and dn < 0.0:
            dn = 0.0
        return dn
    return 0.0


@jit_inline
def servo_motion(a: float, a_dot: float, a_c: float, G: np.ndarray, l: int, p: int,
                 model: int) -> tuple[float, float, float]:
    """Servo ``i``'s tilt rate, rate-slot derivative and tilt acceleration.

    Returns ``(rate, d rate_slot/dt, d2alpha/dt2)`` in rad/s and rad/s^2. ``d alpha/dt`` is
    ``rate``; the acceleration feeds the servo reaction torque. A first-order servo has no
    rate state: its slot stays at zero.
    """
    rmax = G[at(p + L.P_TILT_RATE_MAX, l)]
    if model == L.SERVO_FIRST_ORDER:
        tau = G[at(p + L.P_SERVO_TAU, l)]
        rate = (a_c - a) / tau
        if rate > rmax:
            return rmax, 0.0, 0.0
        if rate < -rmax:
            return -rmax, 0.0, 0.0
        return rate, 0.0, -rate / tau
    if model == L.SERVO_SECOND_ORDER:
        wn, zeta = G[at(p + L.P_SERVO_WN, l)], G[at(p + L.P_SERVO_ZETA, l)]
        acc = wn * wn * (a_c - a) - 2.0 * zeta * wn * a_dot
        if (a_dot >= rmax and acc > 0.0) or (a_dot <= -rmax and acc < 0.0):
            acc = 0.0
        return a_dot, acc, acc
    return 0.0, 0.0, 0.0


@jit_inline
def _tilt_sincos(G: np.ndarray, l: int, x: int, trig: int, i: int) -> None:
    s, c = sincos(G[at(x + L.TILT0 + i, l)])
    G[at(trig + i, l)] = s
    G[at(trig + 4 + i, l)] = c


@jit_inline
def tilt_sincos(G: np.ndarray, l: int, x: int, trig: int) -> None:
    """Sines (rows ``trig + i``) and cosines (rows ``trig + 4 + i``) of the four tilts by
    ``elementary.sincos``; exact to an ulp for ``|alpha| <= SINCOS_MAX``, beyond which
    ``tilt_sincos_fixup`` must follow. No C library call and no inner loop (numba's
    ``range`` loops inside a lane loop keep LLVM from vectorising it), so a loop of it over
    the lanes vectorises."""
    _tilt_sincos(G, l, x, trig, 0)
    _tilt_sincos(G, l, x, trig, 1)
    _tilt_sincos(G, l, x, trig, 2)
    _tilt_sincos(G, l, x, trig, 3)


@jit_inline
def tilt_sincos_fixup(G: np.ndarray, l: int, x: int, trig: int) -> None:
    """The C library's sine and cosine for any tilt beyond ``SINCOS_MAX`` rad (a branch
    almost never taken; kept out of the vectorised loop)."""
    for i in range(4):
        a = G[at(x + L.TILT0 + i, l)]
        if not abs(a) <= SINCOS_MAX:
            G[at(trig + i, l)] = math.sin(a)
            G[at(trig + 4 + i, l)] = math.cos(a)


@jit_inline
def _add_rotor(acc: tuple[float, float, float, float, float, float, float, float, float],
               G: np.ndarray, l: int, x: int, u: int, p: int, d: int, trig: int, i: int,
               rotor_model: int, servo_model: int, gyro: bool, react: bool, jr: float,
               ja: float) -> tuple[float, float, float, float, float, float, float, float,
                                   float]:
    # rotor i's actuator derivatives into d, its action added to acc (unrolled by hand: a
    # loop over the rotors accumulating floats would keep the lane loop from vectorising)
    fx, fy, fz, mx, my, mz, hx, hy, hz = acc
    n = G[at(x + L.ROTOR0 + i, l)]
    G[at(d + L.ROTOR0 + i, l)] = _rotor_rate(n, G[at(u + L.CMD_ROTOR0 + i, l)], G, l,
                                                p, rotor_model)
    rate, dslot, a_acc = servo_motion(G[at(x + L.TILT0 + i, l)],
                                      G[at(x + L.TILT_RATE0 + i, l)],
                                      G[at(u + L.CMD_TILT0 + i, l)], G, l, p, servo_model)
    G[at(d + L.TILT0 + i, l)] = rate
    G[at(d + L.TILT_RATE0 + i, l)] = dslot
    sal, cal = G[at(trig + i, l)], G[at(trig + 4 + i, l)]
    n2 = n * n
    r = rotor_wrench(G, l, p, i, n2 * sal, n2 * cal)
    fx += r[0]
    fy += r[1]
    fz += r[2]
    mx += r[3]
    my += r[4]
    mz += r[5]
    if gyro or react:
        ca, sa = G[at(p + L.P_ARM_COS0 + i, l)], G[at(p + L.P_ARM_SIN0 + i, l)]
        # rotor-frame axes in the body: e_x = Rz(a) e_x, e_z = Rz(a) Rx(alpha) e_z
        ezx, ezy, ezz = sa * sal, -ca * sal, cal
        if react:
            mx -= ja * a_acc * ca
            my -= ja * a_acc * sa
        if gyro:
            h = jr * G[at(p + L.P_SPIN0 + i, l)] * n
            # tilt-rate part: h rate (e_x x e_z), e_x = [ca, sa, 0]
            mx += h * rate * (sa * ezz)
            my += h * rate * (-ca * ezz)
            mz += h * rate * (ca * ezy - sa * ezx)
            hx += h * ezx
            hy += h * ezy
            hz += h * ezz
    return fx, fy, fz, mx, my, mz, hx, hy, hz


@jit_inline
def actuator_wrench(G: np.ndarray, l: int, x: int, u: int, p: int, d: int, trig: int,
                    w: int) -> None:
    """Actuator derivatives into ``d``; the rotors' action on the body into rows ``w``.

    ``w[0:3]``: force (FRD, N); ``w[3:6]``: moment without the body-rate part of the
    gyroscopic term (N m); ``w[6:9]``: ``H = sum_i J_p s_i n_i B_R_Ri e_z`` (N m s), so that the
    total moment is ``w[3:6] + omega x H``. The split is exact: the gyroscopic torque
    ``J_p s_i n_i (omega + dalpha_i/dt e_x,i) x e_z,i`` is linear in ``omega``. The tilts'
    sines and cosines are read from rows ``trig`` (``tilt_sincos``).
    """
    rotor_model = int(G[at(p + L.P_ROTOR_MODEL, l)])
    servo_model = int(G[at(p + L.P_SERVO_MODEL, l)])
    gyro = G[at(p + L.P_GYRO, l)] != 0.0
    react = G[at(p + L.P_SERVO_REACTION, l)] != 0.0
    jr, ja = G[at(p + L.P_JR, l)], G[at(p + L.P_JA, l)]
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    acc = _add_rotor(acc, G, l, x, u, p, d, trig, 0, rotor_model, servo_model, gyro, react,
                     jr, ja)
    acc = _add_rotor(acc, G, l, x, u, p, d, trig, 1, rotor_model, servo_model, gyro, react,
                     jr, ja)
    acc = _add_rotor(acc, G, l, x, u, p, d, trig, 2, rotor_model, servo_model, gyro, react,
                     jr, ja)
    acc = _add_rotor(acc, G, l, x, u, p, d, trig, 3, rotor_model, servo_model, gyro, react,
                     jr, ja)
    G[at(w, l)], G[at(w + 1, l)], G[at(w + 2, l)] = acc[0], acc[1], acc[2]
    G[at(w + 3, l)], G[at(w + 4, l)], G[at(w + 5, l)] = acc[3], acc[4], acc[5]
    G[at(w + 6, l)], G[at(w + 7, l)], G[at(w + 8, l)] = acc[6], acc[7], acc[8]


@jit_inline
def _group_rotor(acc: tuple, G: np.ndarray, l: int, p: int, d: int, trig: int, i: int,
                 jr: float, ja: float) -> tuple:
    # rotor i's share of the exact rotor-group terms (unrolled by hand, as _add_rotor)
    (mx, my, mz, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz,
     dxx, dyy, dzz, dxy, dxz, dyz) = acc
    ca, sa = G[at(p + L.P_ARM_COS0 + i, l)], G[at(p + L.P_ARM_SIN0 + i, l)]
    sal, cal = G[at(trig + i, l)], G[at(trig + 4 + i, l)]
    rate = G[at(d + L.TILT0 + i, l)]
    jn = jr * G[at(p + L.P_SPIN0 + i, l)] * G[at(d + L.ROTOR0 + i, l)]
    ezx, ezy, ezz = sa * sal, -ca * sal, cal
    # c = e_x x e_z, the rate of e_z per unit tilt rate
    cx, cy, cz = sa * cal, -ca * cal, -sal
    jq = jr * rate
    return (mx + jn * ezx, my + jn * ezy, mz + jn * ezz,
            hx - ja * rate * ca, hy - ja * rate * sa, hz,
            ixx + jr * ezx * ezx, iyy + jr * ezy * ezy, izz - jr * sal * sal,
            ixy + jr * ezx * ezy, ixz + jr * ezx * ezz, iyz + jr * ezy * ezz,
            dxx + 2.0 * jq * cx * ezx, dyy + 2.0 * jq * cy * ezy, dzz + 2.0 * jq * cz * ezz,
            dxy + jq * (cx * ezy + ezx * cy), dxz + jq * (cx * ezz + ezx * cz),
            dyz + jq * (cy * ezz + ezy * cz))


@jit_inline
def rotor_group_action(G: np.ndarray, l: int, p: int, d: int, trig: int, w: int) -> None:
    """The exact rotor groups' terms (``model.rotor_group_inertia``) added to the rotors'
    action in rows ``w``, after ``actuator_wrench`` wrote it and the actuator rates in
    ``d``; nothing for a vehicle without the option.

    ``w[3:6] += sum_i J_p s_i dn_i/dt e_z,i``; ``w[6:9] += -sum_i J_alpha dalpha_i/dt
    e_x,i`` (the tilt groups' momentum, so that ``omega x w[6:9]`` carries their
    gyroscopic term); ``w[9:15]``: ``I(alpha) - diag(ixx, iyy, izz) = sum_i J_p (e_z,i
    e_z,i^T - e3 e3^T)``, ``w[15:21]``: ``dI/dt = sum_i J_p dalpha_i/dt (c_i e_z,i^T + e_z,i
    c_i^T)``, ``c_i = e_x,i x e_z,i``, each as ``xx, yy, zz, xy, xz, yz``. Every one of them
    holds over a step in which the actuators are frozen (their rates are zero then)."""
    if G[at(p + L.P_ROTOR_GROUP, l)] == 0.0:
        return
    jr, ja = G[at(p + L.P_JR, l)], G[at(p + L.P_JA, l)]
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
           0.0, 0.0)
    acc = _group_rotor(acc, G, l, p, d, trig, 0, jr, ja)
    acc = _group_rotor(acc, G, l, p, d, trig, 1, jr, ja)
    acc = _group_rotor(acc, G, l, p, d, trig, 2, jr, ja)
    acc = _group_rotor(acc, G, l, p, d, trig, 3, jr, ja)
    G[at(w + 3, l)] += acc[0]
    G[at(w + 4, l)] += acc[1]
    G[at(w + 5, l)] += acc[2]
    G[at(w + 6, l)] += acc[3]
    G[at(w + 7, l)] += acc[4]
    G[at(w + 8, l)] += acc[5]
    G[at(w + 9, l)], G[at(w + 10, l)], G[at(w + 11, l)] = acc[6], acc[7], acc[8]
    G[at(w + 12, l)], G[at(w + 13, l)], G[at(w + 14, l)] = acc[9], acc[10], acc[11]
    G[at(w + 15, l)], G[at(w + 16, l)], G[at(w + 17, l)] = acc[12], acc[13], acc[14]
    G[at(w + 18, l)], G[at(w + 19, l)], G[at(w + 20, l)] = acc[15], acc[16], acc[17]


@jit_inline
def _group_rates(G: np.ndarray, l: int, p: int, w: int, w0: float, w1: float, w2: float,
                 mx: float, my: float, mz: float) -> tuple[float, float, float]:
    # domega/dt = I(alpha)^-1 (M - omega x (I(alpha) - diag) omega - dI/dt omega): M holds
    # the moment with the diagonal inertia's omega x I omega taken off already; the 3x3
    # solve by the adjugate (no loop, no library call)
    a00 = G[at(p + L.P_IXX, l)] + G[at(w + 9, l)]
    a11 = G[at(p + L.P_IYY, l)] + G[at(w + 10, l)]
    a22 = G[at(p + L.P_IZZ, l)] + G[at(w + 11, l)]
    a01, a02, a12 = G[at(w + 12, l)], G[at(w + 13, l)], G[at(w + 14, l)]
    vx = G[at(w + 9, l)] * w0 + a01 * w1 + a02 * w2
    vy = a01 * w0 + G[at(w + 10, l)] * w1 + a12 * w2
    vz = a02 * w0 + a12 * w1 + G[at(w + 11, l)] * w2
    d00, d11, d22 = G[at(w + 15, l)], G[at(w + 16, l)], G[at(w + 17, l)]
    d01, d02, d12 = G[at(w + 18, l)], G[at(w + 19, l)], G[at(w + 20, l)]
    mx -= w1 * vz - w2 * vy + d00 * w0 + d01 * w1 + d02 * w2
    my -= w2 * vx - w0 * vz + d01 * w0 + d11 * w1 + d12 * w2
    mz -= w0 * vy - w1 * vx + d02 * w0 + d12 * w1 + d22 * w2
    c00, c11, c22 = a11 * a22 - a12 * a12, a00 * a22 - a02 * a02, a00 * a11 - a01 * a01
    c01, c02, c12 = a02 * a12 - a01 * a22, a01 * a12 - a02 * a11, a01 * a02 - a00 * a12
    det = a00 * c00 + a01 * c01 + a02 * c02
    return ((c00 * mx + c01 * my + c02 * mz) / det, (c01 * mx + c11 * my + c12 * mz) / det,
            (c02 * mx + c12 * my + c22 * mz) / det)


@jit_inline
def rigid_body_derivative(G: np.ndarray, l: int, x: int, p: int, w: int, ext: int, d: int,
                          rare: bool) -> None:
    """Position, velocity, attitude and rate slots of ``d`` under the rotors' action in rows
    ``w`` (see ``actuator_wrench``, ``rotor_group_action``) and the external wrench in rows
    ``ext`` (``layout.EXTERNAL``: world force, body force, body moment; ``-0.0`` where there
    is none, which leaves every number as it is). ``rare``: a compile-time constant, False
    when no vehicle of the group uses the papers' eq. 9 kinematics (their trig calls would
    keep the lane loop from vectorising) or the exact rotor groups; without them the code
    for either is not compiled in."""
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    w0, w1, w2 = G[at(x + L.WX, l)], G[at(x + L.WY, l)], G[at(x + L.WZ, l)]
    bp, bq, br = w0, w1, w2
    if rare:
        if G[at(p + L.P_SMALL_ANGLE, l)] != 0.0:
            phi, theta, _psi = quat_to_euler(qw, qx, qy, qz)
            bp, bq, br = body_rates_from_euler_rates(phi, theta, w0, w1, w2)
    m = G[at(p + L.P_MASS, l)]
    fb, fw = ext + L.EXT_FORCE_BODY0, ext + L.EXT_FORCE_WORLD0
    ax, ay, az = body_to_world(qw, qx, qy, qz, G[at(w, l)] + G[at(fb, l)],
                               G[at(w + 1, l)] + G[at(fb + 1, l)],
                               G[at(w + 2, l)] + G[at(fb + 2, l)])
    G[at(d + L.PX, l)] = G[at(x + L.VX, l)]
    G[at(d + L.PY, l)] = G[at(x + L.VY, l)]
    G[at(d + L.PZ, l)] = G[at(x + L.VZ, l)]
    G[at(d + L.VX, l)] = (ax + G[at(fw, l)]) / m
    G[at(d + L.VY, l)] = (ay + G[at(fw + 1, l)]) / m
    G[at(d + L.VZ, l)] = (az + G[at(fw + 2, l)]) / m + G[at(p + L.P_G, l)]
    ixx, iyy = G[at(p + L.P_IXX, l)], G[at(p + L.P_IYY, l)]
    izz = G[at(p + L.P_IZZ, l)]
    h0, h1, h2 = G[at(w + 6, l)], G[at(w + 7, l)], G[at(w + 8, l)]
    mb = ext + L.EXT_MOMENT_BODY0
    mx = G[at(w + 3, l)] + G[at(mb, l)] + w1 * h2 - w2 * h1
    my = G[at(w + 4, l)] + G[at(mb + 1, l)] + w2 * h0 - w0 * h2
    mz = G[at(w + 5, l)] + G[at(mb + 2, l)] + w0 * h1 - w1 * h0
    if G[at(p + L.P_RIGID_COUPLING, l)] != 0.0:
        mx -= w1 * w2 * (izz - iyy)
        my -= w2 * w0 * (ixx - izz)
        mz -= w0 * w1 * (iyy - ixx)
    dwx, dwy, dwz = mx / ixx, my / iyy, mz / izz
    if rare:
        if G[at(p + L.P_ROTOR_GROUP, l)] != 0.0:
            dwx, dwy, dwz = _group_rates(G, l, p, w, w0, w1, w2, mx, my, mz)
    G[at(d + L.WX, l)] = dwx
    G[at(d + L.WY, l)] = dwy
    G[at(d + L.WZ, l)] = dwz
    G[at(d + L.QW, l)] = 0.5 * (-qx * bp - qy * bq - qz * br)
    G[at(d + L.QX, l)] = 0.5 * (qw * bp + qy * br - qz * bq)
    G[at(d + L.QY, l)] = 0.5 * (qw * bq + qz * bp - qx * br)
    G[at(d + L.QZ, l)] = 0.5 * (qw * br + qx * bq - qy * bp)


@jit_inline
def actuators_frozen(G: np.ndarray, l: int, p: int) -> bool:
    """True when no actuator has dynamics (ideal rotors and servos): their state and so the
    rotors' action ``w`` stay constant over an integration step."""
    return (int(G[at(p + L.P_ROTOR_MODEL, l)]) == L.ROTOR_IDEAL
            and int(G[at(p + L.P_SERVO_MODEL, l)]) == L.SERVO_IDEAL)


@jit_inline
def attitude_state(G: np.ndarray, l: int, x: int, p: int) -> tuple[float, float, float,
                                                                    float, float, float]:
    """Euler angles (rad) and Euler rates (rad/s) of the state in rows ``x``, as controllers
    see them.

    Full variant: ``dTheta/dt = W(phi, theta) omega``. Simplified variant: the rate slots
    hold the Euler rates already.
    """
    phi, theta, psi, sf, cf, st, ct = quat_to_euler_trig(
        G[at(x + L.QW, l)], G[at(x + L.QX, l)], G[at(x + L.QY, l)],
        G[at(x + L.QZ, l)])
    pr, qr, rr = G[at(x + L.WX, l)], G[at(x + L.WY, l)], G[at(x + L.WZ, l)]
    if G[at(p + L.P_SMALL_ANGLE, l)] != 0.0:
        return phi, theta, psi, pr, qr, rr
    if abs(ct) < 1e-9:
        ct = 1e-9 if ct >= 0.0 else -1e-9
    tt = st / ct
    return (phi, theta, psi, pr + sf * tt * qr + cf * tt * rr, cf * qr - sf * rr,
            (sf * qr + cf * rr) / ct)


# --- one vehicle: 1-D arrays packed into a group of one lane -----------------------------
ONE = L.Layout("one_vehicle")
_X = ONE.add("state", L.NX)
_U = ONE.add("command", L.NU)
_P = ONE.add("params", L.NP)
_EXT = ONE.add("external_wrench", L.NEXT)
_D = ONE.add("derivative", L.NX)
_TRIG = ONE.add("tilt_trig", 2 * L.NROTORS)
_WR = ONE.add("rotor_action", NACTION)
_ROWS = ONE.size
"""Rows of a lone vehicle's group (``one_vehicle_group``); state, command, parameters and
external wrench come first, in this order, for every one-vehicle entry point."""


@jit_alloc
def one_vehicle_group(x: np.ndarray, u: np.ndarray, P: np.ndarray, rows: int) -> np.ndarray:
    """A zeroed group array of ``rows`` rows holding one vehicle's state ``x``, command
    ``u`` and parameters ``P`` in lane 0 at rows ``_X``, ``_U`` and ``_P``, and no external
    wrench (``layout.EXT_NONE``) at rows ``_EXT``."""
    G = np.zeros(rows * W)
    load_rows(G, 0, _X, x)
    load_rows(G, 0, _U, u)
    load_rows(G, 0, _P, P)
    for k in range(L.NEXT):
        G[at(_EXT + k, 0)] = L.EXT_NONE
    return G


@jit_alloc
def _one_vehicle(x: np.ndarray, u: np.ndarray, P: np.ndarray) -> np.ndarray:
    G = one_vehicle_group(x, u, P, _ROWS)
    tilt_sincos(G, 0, _X, _TRIG)
    tilt_sincos_fixup(G, 0, _X, _TRIG)
    actuator_wrench(G, 0, _X, _U, _P, _D, _TRIG, _WR)
    rotor_group_action(G, 0, _P, _D, _TRIG, _WR)
    return G


@jit_alloc
def derivative(x: np.ndarray, u: np.ndarray, P: np.ndarray, dx: np.ndarray) -> None:
    """Write ``dx/dt`` of the plant at state ``x`` under the held command ``u`` into ``dx``.

    Time-invariant: the command carries all time dependence.
    """
    G = _one_vehicle(x, u, P)
    rigid_body_derivative(G, 0, _X, _P, _WR, _EXT, _D, True)
    store_rows(G, 0, _D, dx)


@jit_alloc
def body_wrench(x: np.ndarray, u: np.ndarray, P: np.ndarray, omega: np.ndarray,
                out: np.ndarray) -> None:
    """Total rotor force and moment on the body (FRD, N and N m) into ``out[0:6]`` at body
    rate ``omega`` (rad/s), gyroscopic and servo reaction terms included as the options say.

    With ``model.rotor_group_inertia`` the moment also holds the tilt groups' gyroscopic
    term, the rotors' acceleration reaction and ``-dI/dt omega``, so that
    ``I(alpha) domega/dt = out[3:6] + external - omega x I(alpha) omega``."""
    G = _one_vehicle(x, u, P)
    w = np.empty(NACTION)
    store_rows(G, 0, _WR, w)
    out[0], out[1], out[2] = w[0], w[1], w[2]
    out[3] = w[3] + omega[1] * w[8] - omega[2] * w[7]
    out[4] = w[4] + omega[2] * w[6] - omega[0] * w[8]
    out[5] = w[5] + omega[0] * w[7] - omega[1] * w[6]
    if P[L.P_ROTOR_GROUP] != 0.0:
        out[3] -= w[15] * omega[0] + w[18] * omega[1] + w[19] * omega[2]
        out[4] -= w[18] * omega[0] + w[16] * omega[1] + w[20] * omega[2]
        out[5] -= w[19] * omega[0] + w[20] * omega[1] + w[17] * omega[2]


@jit_alloc
def attitude_of(x: np.ndarray, P: np.ndarray) -> tuple[float, float, float, float,
                                                               float, float]:
    """``attitude_state`` of one vehicle's state ``x`` and parameters ``P`` (1-D)."""
    G = np.zeros((L.NX + L.NU + L.NP) * W)
    load_rows(G, 0, _X, x)
    load_rows(G, 0, _P, P)
    return attitude_state(G, 0, _X, _P)
