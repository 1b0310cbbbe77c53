"""One test per erratum of the two papers (docs/errata.md lists them with their tests).

Each test evaluates the printed form and the corrected form (as rotorlab implements it) on
the same numbers: the corrected form must hold and the printed one must not. Paper 1 writes
z up; its formulas are evaluated in its own frame and converted to the library's NED / FRD
by the half turn about x (x same, y and z negated; roll same, pitch and yaw negated), which
``test_erratum_p1_ned_conversion_eq9_in_paper_frame_equals_library_model`` proves.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from plant_states import deriv, held, state

from rotorlab import frames, geometry, params
from rotorlab import layout as L
from rotorlab.control import allocation, lqr, smc
from rotorlab.models import dynamics
from rotorlab.references import NRP, REF_SETPOINT
from rotorlab.sim import closed_loop as CL
from rotorlab.sim.integrate import integrate_open_loop
from rotorlab.sim.simulate import make_limits

RNG_SEED = 1234

# ====================================================================== helpers


def with_command(x, u):
    """Ideal actuators: the plant uses the rotor and tilt slots of the state."""
    x = x.copy()
    x[L.ROTOR0:L.ROTOR0 + 4] = u[:4]
    x[L.TILT0:L.TILT0 + 4] = u[4:]
    return x


def rot(x):
    return frames.quat_to_rotation(*x[L.QW:L.QZ + 1])


# ---------------------------------------------------------------------- paper 1


def paper1_vehicle(asymmetric: bool = True) -> params.VehicleParams:
    """Paper 1 preset; ``asymmetric`` makes Ix, Iy, Iz all differ so that every coupling
    coefficient a1, a3, a5 of eq. 18 is non-zero (the preset has Ix = Iy, a5 = 0)."""
    v = params.load_preset("paper1")
    return dataclasses.replace(v, iyy=4.6e-3) if asymmetric else v


def simplified_plant(v):
    """The papers' eq. 9 design model: small-angle kinematics, coupling kept, no gyro."""
    return params.pack(v, params.ModelOptions(variant="simplified", rigid_coupling=True,
                                              gyroscopic=False))


def eq10_printed(v) -> np.ndarray:
    """Paper 1 eq. 10 typed in as printed (with K_p lift, K_d drag)."""
    Kp, Kd = v.k_f, v.k_m
    return np.array([[Kp, Kp, Kp, Kp], [-Kp, 0, Kp, 0], [0, -Kp, 0, Kp], [Kd, -Kd, Kd, -Kd]])


def to_paper(x, P):
    """Paper 1's state vector X (eq. 16, z up) from a library state (NED / FRD)."""
    phi, theta, psi, dphi, dtheta, dpsi = dynamics.attitude_of(x, P)
    return np.array([phi, dphi, -theta, -dtheta, -psi, -dpsi,
                     x[L.PX], x[L.VX], -x[L.PY], -x[L.VY], -x[L.PZ], -x[L.VZ]])


def eq9_paper(X, U, v):
    """Paper 1 eq. 9 (z up): [phi'', theta'', psi'', x'', y'', z'']."""
    phi, dphi, th, dth, psi, dpsi = X[:6]
    Ix, Iy, Iz, m, g, d = v.ixx, v.iyy, v.izz, v.mass, v.g, v.arm_length
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(th), math.sin(th),
                              math.cos(psi), math.sin(psi))
    return np.array([
        (dth * dpsi * (Iy - Iz) + d * U[1]) / Ix,
        (dphi * dpsi * (Iz - Ix) + d * U[2]) / Iy,
        (dth * dphi * (Ix - Iy) + U[3]) / Iz,
        (cf * st * cp + sf * sp) * U[0] / m,
        (cf * st * sp - sf * cp) * U[0] / m,
        cf * ct * U[0] / m - g,
    ])


def paper_accelerations(dx):
    """The library's [phi'', theta'', psi'', x'', y'', z''] (simplified variant) in paper 1's
    z-up frame."""
    return np.array([dx[L.WX], -dx[L.WY], -dx[L.WZ], dx[L.VX], -dx[L.VY], -dx[L.VZ]])


# Reference in NED: values and (constant) rates of x, y, z, phi, theta, psi at t = 0
REF_POS = np.array([0.5, -0.4, -3.0])
REF_VEL = np.array([0.2, 0.1, -0.3])
REF_ATT = np.array([0.05, -0.08, 0.1])
REF_ATT_RATE = np.array([0.1, 0.05, -0.2])


def ref_vector(t=0.0):
    r = np.zeros(L.NR)
    r[L.R_POS0:L.R_POS0 + 3] = REF_POS + REF_VEL * t
    r[L.R_VEL0:L.R_VEL0 + 3] = REF_VEL
    r[L.R_ATT0:L.R_ATT0 + 3] = REF_ATT + REF_ATT_RATE * t
    r[L.R_ATT_RATE0:L.R_ATT_RATE0 + 3] = REF_ATT_RATE
    return r


def ref_paper(t=0.0):
    """The reference in paper 1's frame: (x_d, dx_d) for x1..x12's odd slots (eq. 20)."""
    r = ref_vector(t)
    val = np.array([r[L.R_ATT0], -r[L.R_ATT0 + 1], -r[L.R_ATT0 + 2],
                    r[L.R_POS0], -r[L.R_POS0 + 1], -r[L.R_POS0 + 2]])
    rate = np.array([r[L.R_ATT_RATE0], -r[L.R_ATT_RATE0 + 1], -r[L.R_ATT_RATE0 + 2],
                     r[L.R_VEL0], -r[L.R_VEL0 + 1], -r[L.R_VEL0 + 2]])
    return val, rate


def sliding_surfaces(X, t=0.0, alpha=3.0):
    """Eq. 22: S = x_{i+1} - dx_{i,d} - alpha (x_{i,d} - x_i) for phi, theta, psi, x, y, z."""
    val, rate = ref_paper(t)
    pos = X[0::2]
    vel = X[1::2]
    return vel - rate - alpha * (val - pos)


GAINS = (5.0, 1.0, 3.0)   # k, q, alpha (paper 1 section 3)


def paper1_laws(X, v, printed=None):
    """Paper 1's control laws (z up) for the reference above: the corrected form, or with
    the printed typos named in the dict ``printed``: ``"u3_a4"`` (value: the number a4 is
    read as), ``"u4_x4"``, ``"eq27_sign_sy"``. Returns U1..U4."""
    printed = printed or {}
    k, q, al = GAINS
    Ix, Iy, Iz, m, g, d = v.ixx, v.iyy, v.izz, v.mass, v.g, v.arm_length
    a1, a3, a5 = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    b1, b2, b3 = d / Ix, d / Iy, 1.0 / Iz
    x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12 = X
    _, rate = ref_paper()
    acc_d = 0.0                     # the reference moves at constant rates
    S_phi, S_th, S_psi, S_x, S_y, S_z = sliding_surfaces(X)
    sgn = np.sign
    a_u3 = printed.get("u3_a4", a3)
    U1 = m / (math.cos(x1) * math.cos(x3)) * (
        -q * sgn(S_y if "eq27_sign_sy" in printed else S_z) - k * S_z + acc_d
        + al * (rate[5] - x12) + g)
    U2 = (-q * sgn(S_phi) - k * S_phi - a1 * x4 * x6 + acc_d + al * (rate[0] - x2)) / b1
    U3 = (-q * sgn(S_th) - k * S_th - a_u3 * x2 * x6 + acc_d + al * (rate[1] - x4)) / b2
    U4 = (-q * sgn(S_psi) - k * S_psi - a5 * x2 * x4 + acc_d
          + al * (rate[2] - (x4 if "u4_x4" in printed else x6))) / b3
    return np.array([U1, U2, U3, U4])


def speeds_from_U(U, v):
    w2 = np.linalg.solve(eq10_printed(v), U)
    assert np.all(w2 > 0) and np.all(w2 < v.rotor_speed_max ** 2), \
        "the test point must need no rotor clipping"
    return np.sqrt(w2)


def smc_test_state():
    """NED state of the simplified plant: Euler angles and Euler rates, position, velocity.
    Chosen so that theta_dot != psi_dot and sign(S_y) != sign(S_z) (paper frame)."""
    return state(euler=(0.1, -0.15, 0.2), omega=(0.3, -0.4, 0.5), pos=(0.2, -0.3, -2.9),
                 vel=(0.1, -2.0, 0.3))


def sliding_rate_numeric(x, P, h=2e-5):
    """dS/dt of eq. 22 by a central difference along the plant (command held)."""
    xp = integrate_open_loop(x, held(x), P, h, 1)[-1]
    xm = integrate_open_loop(x, held(x), P, -h, 1)[-1]
    return (sliding_surfaces(to_paper(xp, P), h) - sliding_surfaces(to_paper(xm, P), -h)) / (
        2 * h)


def sliding_target(S):
    k, q, _ = GAINS
    return -q * np.sign(S) - k * S


def library_smc_command(x, P):
    C = smc.SMCConfig().pack(P)
    u = np.zeros(L.NU)
    aux = np.zeros(L.NAUX)
    smc.smc_control(x, ref_vector(), P, C, u, aux)
    return u, aux


# ---------------------------------------------------------------------- paper 2


def p2():
    v = params.load_preset("paper2")
    return v, params.pack(v, params.ModelOptions())


def allocate(w, P):
    u = np.zeros(L.NU)
    flags = allocation.allocate_tilt(np.asarray(w, float), allocation.allocation_pinv(P),
                                     P[L.P_NMAX], P[L.P_TILT_MAX], u)
    return u, flags


def direct_rotor_wrench(i, n, alpha, l, kf, km):
    """Paper 2 section 1.1 + eq. 2, 4, 5 for rotor i (1..4)."""
    Rz = frames.rot_z((i - 1) * math.pi / 2)
    R = Rz @ frames.rot_x(alpha)
    O = Rz @ np.array([l, 0.0, 0.0])
    F = R @ np.array([0.0, 0.0, -kf * n * n])
    Q = R @ np.array([0.0, 0.0, (-1.0) ** (i - 1) * km * n * n])
    return np.concatenate([F, np.cross(O, F) + Q])


# ====================================================================== paper 1


def test_erratum_p1_eq1_angular_equation_is_driven_by_torque_not_force():
    v = paper1_vehicle()
    P = simplified_plant(v)
    J = v.inertia
    # hover: F_f = [0, 0, sum F_i] (z up) is not zero, the torque is
    nh = v.hover_rotor_speed
    x = state(n=(nh,) * 4)
    Ff = np.array([0.0, 0.0, v.k_f * 4 * nh ** 2])
    printed = np.linalg.solve(J, Ff)                       # J dOmega = 0 + F_f
    lib = paper_accelerations(deriv(x, held(x), P))[:3]
    np.testing.assert_allclose(lib, 0.0, atol=1e-12)
    assert np.abs(printed).max() > 100.0                   # would spin up at 600 rad/s^2
    # anywhere: J dOmega = -Omega x J Omega + tau, tau = [d U2, d U3, U4] (eq. 10)
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(10):
        n = rng.uniform(150.0, 250.0, 4)
        rates = rng.uniform(-2.0, 2.0, 3)
        x = state(euler=rng.uniform(-0.3, 0.3, 3), omega=rates, n=n)
        X = to_paper(x, P)
        Om = X[1:6:2]
        U = eq10_printed(v) @ n ** 2
        tau = np.array([v.arm_length * U[1], v.arm_length * U[2], U[3]])
        lib = paper_accelerations(deriv(x, held(x), P))[:3]
        np.testing.assert_allclose(lib, np.linalg.solve(J, -np.cross(Om, J @ Om) + tau),
                                   rtol=1e-12, atol=1e-12)
        Ff = np.array([0.0, 0.0, U[0]])
        assert not np.allclose(lib, np.linalg.solve(J, -np.cross(Om, J @ Om) + Ff),
                               rtol=1e-3)


def eq5_printed(phi, theta, psi):
    C, S = math.cos, math.sin
    return np.array([
        [C(theta) * C(psi), C(phi) * S(psi) + S(phi) * S(theta) * C(psi),
         S(phi) * S(psi) + C(phi) * S(theta) * C(psi)],
        [C(theta) * S(psi), C(phi) * C(psi) + S(phi) * S(theta) * S(psi),
         S(phi) * C(psi) + C(phi) * S(theta) * S(psi)],
        [S(theta), S(phi) * C(theta), C(phi) * C(theta)],
    ])


def test_erratum_p1_eq5_rotation_printed_not_orthogonal():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        e = rng.uniform(-1.5, 1.5, 3)
        Rp = eq5_printed(*e)
        assert np.abs(Rp.T @ Rp - np.eye(3)).max() > 1e-3
        R = frames.euler_to_rotation(*e)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
        # the correction flips exactly the signs of the terms at (1,2), (2,3), (3,1)
        fix = Rp.copy()
        C, S = math.cos, math.sin
        phi, theta, psi = e
        fix[0, 1] -= 2 * C(phi) * S(psi)
        fix[1, 2] -= 2 * S(phi) * C(psi)
        fix[2, 0] = -Rp[2, 0]
        np.testing.assert_allclose(R, fix, atol=1e-14)


def test_erratum_p1_eq6_skew_printed_row3_fails_cross_product():
    def s_printed(O):
        # row 3 printed [-Omega3, Omega, 0]; read the unsubscripted Omega as Omega1
        return np.array([[0, -O[2], O[1]], [O[2], 0, -O[0]], [-O[2], O[0], 0]])

    a, b = np.array([0.3, -1.2, 2.0]), np.array([1.5, 0.4, -0.7])
    np.testing.assert_allclose(frames.skew(a) @ b, np.cross(a, b), atol=1e-15)
    assert abs((s_printed(a) @ b)[2] - np.cross(a, b)[2]) > 0.1
    np.testing.assert_allclose((s_printed(a) @ b)[:2], np.cross(a, b)[:2], atol=1e-15)


def test_erratum_p1_eq7_thrust_direction_has_third_component_cos_phi_cos_theta():
    v = paper1_vehicle(asymmetric=False)
    P = params.pack(v, params.ModelOptions())
    phi, theta, psi = 0.3, -0.4, 0.8               # paper frame (z up)
    n = np.array([210.0, 190.0, 205.0, 195.0])
    x = state(euler=(phi, -theta, -psi), n=n)      # the same attitude in NED
    dx = deriv(x, held(x), P)
    F_world_up = v.mass * np.array([dx[L.VX], -dx[L.VY], -(dx[L.VZ] - v.g)])
    total = v.k_f * (n ** 2).sum()                 # sum F_i, eq. 8
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    two = np.array([cf * cp * st + sf * sp, cf * st * sp - sf * cp])
    corrected = np.append(two, cf * ct) * total
    np.testing.assert_allclose(F_world_up, corrected, rtol=1e-12)
    printed = two * total
    assert printed.shape != F_world_up.shape
    assert np.linalg.norm(printed) < 0.9 * total    # two components miss most of the lift
    assert np.linalg.norm(corrected) == pytest.approx(total, rel=1e-12)


def test_erratum_p1_eq8_eq10_coefficients_are_kp_lift_and_kd_drag():
    # the printed K_n (eq. 8) and K_4 (eq. 10 text) are undefined; eq. 10 needs the lift
    # coefficient K_p in rows 1-3 and the drag coefficient K_d in row 4
    v = paper1_vehicle(asymmetric=False)
    P = params.pack(v, params.ModelOptions())
    M = geometry.paper1_mixer(P)
    np.testing.assert_allclose(M[0], v.k_f, rtol=1e-14)                     # K_p lift
    np.testing.assert_allclose(np.abs(M[3]), v.k_m, rtol=1e-14)             # K_d drag
    assert (v.k_f, v.k_m) == (2.9842e-5, 3.2320e-7)
    # F_i = K_p w_i^2 carries the weight at the hover speed
    assert 4 * v.k_f * v.hover_rotor_speed ** 2 == pytest.approx(v.mass * v.g, rel=1e-12)
    # a K_p in the yaw row would make the yaw moment ~ K_p/K_d = 92 times too large
    assert v.k_f / v.k_m > 50


def test_erratum_p1_eq10_rotors_1_3_roll_and_2_4_pitch_not_as_text_says():
    v = paper1_vehicle(asymmetric=False)
    P = params.pack(v, params.ModelOptions())
    nh = v.hover_rotor_speed

    def moments(dn):
        # body moment (FRD) = I domega/dt at rest (no coupling, no gyroscopic torque)
        x = state(n=nh + np.asarray(dn))
        return v.inertia @ deriv(x, held(x), P)[L.WX:L.WZ + 1]

    m13 = moments([-5.0, 0.0, 5.0, 0.0])   # (1,3) opposite: eq. 10 says U2, roll
    m24 = moments([0.0, -5.0, 0.0, 5.0])   # (2,4) opposite: eq. 10 says U3, pitch
    assert abs(m13[0]) > 1e-3 and abs(m13[1]) < 1e-12 * abs(m13[0])
    assert abs(m24[1]) > 1e-3 and abs(m24[0]) < 1e-12 * abs(m24[1])
    # the text's claim "(2,4) roll, (1,3) pitch" fails
    assert not (abs(m24[0]) > 1e-3 and abs(m13[1]) > 1e-3)
    # and where each rotor is (FRD): 1 right, 2 front, 3 left, 4 back
    hubs = [(round(math.cos(a), 12), round(math.sin(a), 12)) for a in v.geometry.arm_angles]
    assert hubs == [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)]


def test_erratum_p1_ned_conversion_eq9_in_paper_frame_equals_library_model():
    v = paper1_vehicle()
    P = simplified_plant(v)
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(30):
        e = rng.uniform(-0.8, 0.8, 3)
        rates = rng.uniform(-3.0, 3.0, 3)
        n = rng.uniform(100.0, 350.0, 4)
        x = state(euler=e, omega=rates, n=n, vel=rng.uniform(-3, 3, 3))
        X = to_paper(x, P)
        # the half turn about x: x same, y and z negated; roll same, pitch and yaw negated
        np.testing.assert_allclose(X[[0, 2, 4]], [e[0], -e[1], -e[2]], atol=1e-12)
        U = eq10_printed(v) @ n ** 2
        np.testing.assert_allclose(paper_accelerations(deriv(x, held(x), P)),
                                   eq9_paper(X, U, v), rtol=1e-12, atol=1e-12)
    # without the conversion (reading NED numbers as z-up ones) eq. 9 does not match
    x = state(euler=(0.2, 0.3, 0.4), omega=(0.5, -0.6, 0.7), n=(200.0, 210.0, 190.0, 205.0))
    dx = deriv(x, held(x), P)
    raw = np.array([dx[L.WX], dx[L.WY], dx[L.WZ], dx[L.VX], dx[L.VY], dx[L.VZ]])
    X_raw = np.array([0.2, 0.5, 0.3, -0.6, 0.4, 0.7, 0, 0, 0, 0, 0, 0])
    assert not np.allclose(raw, eq9_paper(X_raw, eq10_printed(v) @ x[L.ROTOR0:L.ROTOR0 + 4]
                                          ** 2, v), rtol=1e-3)


def test_erratum_p1_eq11_corrected_inversion_recovers_angles_printed_does_not():
    v = paper1_vehicle(asymmetric=False)
    P = params.pack(v, params.ModelOptions())
    m, g = v.mass, v.g
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(20):
        e_up = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6),
                         rng.uniform(-2.5, 2.5)])
        vel_up = rng.uniform(-3.0, 3.0, 3)
        n = rng.uniform(180.0, 260.0, 4)
        x = state(euler=(e_up[0], -e_up[1], -e_up[2]), n=n,
                  vel=(vel_up[0], -vel_up[1], -vel_up[2]))
        dx = deriv(x, held(x), P)
        xdd, ydd, zdd = dx[L.VX], -dx[L.VY], -dx[L.VZ]
        phi, theta, psi = e_up
        cp, sp = math.cos(psi), math.sin(psi)
        # corrected (from eq. 9 itself)
        tan_t = (xdd * cp + ydd * sp) / (zdd + g)
        sin_f = (xdd * sp - ydd * cp) / math.sqrt(xdd ** 2 + ydd ** 2 + (zdd + g) ** 2)
        assert math.atan(tan_t) == pytest.approx(theta, abs=1e-10)
        assert math.asin(sin_f) == pytest.approx(phi, abs=1e-10)
        # printed, with its velocity terms
        xv, yv, zv = xdd - vel_up[0] / m, ydd - vel_up[1] / m, zdd + g - vel_up[2] / m
        tan_p = (-xv * cp + yv * sp) / zv
        sin_p = (-xv * sp + yv * cp) / math.sqrt(xv ** 2 + yv ** 2 + zv ** 2)
        err = max(abs(math.atan(tan_p) - theta),
                  abs(math.asin(max(-1.0, min(1.0, sin_p))) - phi))
        assert err > 1e-3


def test_erratum_p1_eq11_printed_fails_even_at_rest():
    # velocity terms aside, the printed numerator signs are wrong too
    phi, theta, psi, U, g = 0.2, 0.3, 0.7, 5.0, 9.81
    X = np.array([phi, 0, theta, 0, psi, 0, 0, 0, 0, 0, 0, 0])
    v = paper1_vehicle(asymmetric=False)
    xdd, ydd, zdd = eq9_paper(X, np.array([U, 0, 0, 0]), v)[3:]
    cp, sp = math.cos(psi), math.sin(psi)
    assert math.atan((xdd * cp + ydd * sp) / (zdd + g)) == pytest.approx(theta, abs=1e-12)
    assert math.atan((-xdd * cp + ydd * sp) / (zdd + g)) != pytest.approx(theta, abs=1e-2)
    nrm = math.sqrt(xdd ** 2 + ydd ** 2 + (zdd + g) ** 2)
    assert math.asin((xdd * sp - ydd * cp) / nrm) == pytest.approx(phi, abs=1e-12)
    assert math.asin((-xdd * sp + ydd * cp) / nrm) != pytest.approx(phi, abs=1e-2)


def test_erratum_p1_eq17_second_line_is_dx2_dt_not_x2():
    v = paper1_vehicle()
    P = simplified_plant(v)
    n = np.array([200.0, 215.0, 185.0, 205.0])
    x = state(euler=(0.1, 0.2, -0.3), omega=(0.4, -0.5, 0.6), n=n)
    X = to_paper(x, P)
    U = eq10_printed(v) @ n ** 2
    a1, b1 = (v.iyy - v.izz) / v.ixx, v.arm_length / v.ixx
    rhs = a1 * X[3] * X[5] + b1 * U[1]
    dX2 = paper_accelerations(deriv(x, held(x), P))[0]
    assert dX2 == pytest.approx(rhs, rel=1e-12)
    assert abs(X[1] - rhs) > 0.1


def test_erratum_p1_eq18_b3_is_one_over_iz_not_kd_over_iz():
    v = paper1_vehicle()
    P = simplified_plant(v)
    n = np.array([200.0, 215.0, 185.0, 205.0])
    x = state(euler=(0.1, 0.2, -0.3), omega=(0.4, -0.5, 0.6), n=n)
    X = to_paper(x, P)
    U4 = (eq10_printed(v) @ n ** 2)[3]
    a5 = (v.ixx - v.iyy) / v.izz
    dX6 = paper_accelerations(deriv(x, held(x), P))[2]
    assert dX6 == pytest.approx(a5 * X[1] * X[3] + U4 / v.izz, rel=1e-12)
    printed = a5 * X[1] * X[3] + v.k_m / v.izz * U4
    assert abs(printed - dX6) > 0.5 * abs(U4 / v.izz)


def test_erratum_p1_eq19_uy_has_sin_psi():
    v = paper1_vehicle(asymmetric=False)
    P = params.pack(v, params.ModelOptions())
    n = np.array([200.0, 215.0, 185.0, 205.0])
    phi, theta, psi = 0.25, -0.35, 0.9                      # paper frame
    x = state(euler=(phi, -theta, -psi), n=n)
    dx = deriv(x, held(x), P)
    U1 = v.k_f * (n ** 2).sum()
    x8dot, x10dot = dx[L.VX], -dx[L.VY]
    c, s = math.cos, math.sin
    Ux = c(phi) * s(theta) * c(psi) + s(phi) * s(psi)
    Uy = c(phi) * s(theta) * s(psi) - s(phi) * c(psi)
    Uy_printed = c(phi) * s(theta) * c(psi) - s(phi) * c(psi)
    assert x8dot == pytest.approx(Ux * U1 / v.mass, rel=1e-12)
    assert x10dot == pytest.approx(Uy * U1 / v.mass, rel=1e-12)
    assert abs(x10dot - Uy_printed * U1 / v.mass) > 0.1


def test_erratum_p1_corrected_laws_are_what_the_library_smc_computes():
    v = paper1_vehicle()
    P = simplified_plant(v)
    x = smc_test_state()
    u, aux = library_smc_command(x, P)
    w_paper = speeds_from_U(paper1_laws(to_paper(x, P), v), v)
    np.testing.assert_allclose(u[:4], w_paper, rtol=1e-10)
    np.testing.assert_array_equal(u[4:], 0.0)
    assert aux[7] == 0
    # the library's sliding surfaces are the paper's (converted: S_theta, S_psi, S_y, S_z
    # change sign with their variables)
    S = sliding_surfaces(to_paper(x, P))
    np.testing.assert_allclose(aux[[0, 1, 2, 5]] * [1, -1, -1, -1], S[[0, 1, 2, 5]],
                               rtol=1e-12)


def test_erratum_p1_library_smc_satisfies_sliding_identity_on_every_axis():
    v = paper1_vehicle()
    P = simplified_plant(v)
    x0 = smc_test_state()
    u, _ = library_smc_command(x0, P)
    x = with_command(x0, u)
    S = sliding_surfaces(to_paper(x, P))
    dS = sliding_rate_numeric(x, P)
    for axis in (0, 1, 2, 5):           # phi, theta, psi, z (attitude mode)
        assert dS[axis] == pytest.approx(sliding_target(S[axis]), abs=1e-6)


@pytest.mark.parametrize("a4_reading", ["absent", "a1", "a5"])
def test_erratum_p1_u3_law_a3_not_a4(a4_reading):
    # a4 is not defined in eq. 18; read it as a missing term or as a neighbouring a_i
    v = paper1_vehicle()
    P = simplified_plant(v)
    Ix, Iy, Iz = v.ixx, v.iyy, v.izz
    a4 = {"absent": 0.0, "a1": (Iy - Iz) / Ix, "a5": (Ix - Iy) / Iz}[a4_reading]
    x0 = smc_test_state()
    X0 = to_paper(x0, P)
    for printed, ok in (({}, True), ({"u3_a4": a4}, False)):
        x = with_command(x0, np.concatenate([speeds_from_U(paper1_laws(X0, v, printed), v),
                                             np.zeros(4)]))
        S = sliding_surfaces(to_paper(x, P))
        err = abs(sliding_rate_numeric(x, P)[1] - sliding_target(S[1]))
        assert (err < 1e-6) if ok else (err > 1e-2), (printed, err)


def test_erratum_p1_u4_law_alpha_term_uses_x6_not_x4():
    v = paper1_vehicle()
    P = simplified_plant(v)
    x0 = smc_test_state()
    X0 = to_paper(x0, P)
    assert abs(X0[3] - X0[5]) > 0.5
    for printed, ok in (({}, True), ({"u4_x4": True}, False)):
        x = with_command(x0, np.concatenate([speeds_from_U(paper1_laws(X0, v, printed), v),
                                             np.zeros(4)]))
        S = sliding_surfaces(to_paper(x, P))
        err = abs(sliding_rate_numeric(x, P)[2] - sliding_target(S[2]))
        assert (err < 1e-6) if ok else (err > 1e-1), (printed, err)


def test_erratum_p1_eq27_u1_uses_sign_sz_not_sign_sy():
    v = paper1_vehicle()
    P = simplified_plant(v)
    x0 = smc_test_state()
    X0 = to_paper(x0, P)
    S0 = sliding_surfaces(X0)
    assert np.sign(S0[4]) != np.sign(S0[5])
    for printed, ok in (({}, True), ({"eq27_sign_sy": True}, False)):
        x = with_command(x0, np.concatenate([speeds_from_U(paper1_laws(X0, v, printed), v),
                                             np.zeros(4)]))
        S = sliding_surfaces(to_paper(x, P))
        err = abs(sliding_rate_numeric(x, P)[5] - sliding_target(S[5]))
        assert (err < 1e-6) if ok else (err > 1.0), (printed, err)


def test_erratum_p1_missing_xy_loops_desired_attitude_inverts_eq19():
    v = paper1_vehicle(asymmetric=False)
    P = simplified_plant(v)
    cfg = smc.SMCConfig(mode="position")
    C = cfg.pack(P)
    x = state(euler=(0.05, -0.03, 0.2), omega=(0.1, 0.05, -0.1), pos=(0.3, -0.2, -2.0),
              vel=(0.2, -0.1, 0.05), n=(v.hover_rotor_speed,) * 4)
    r = ref_vector()
    u = np.zeros(L.NU)
    aux = np.zeros(L.NAUX)
    smc.smc_control(x, r, P, C, u, aux)
    phi, theta, psi, dphi, dtheta, dpsi = dynamics.attitude_of(x, P)
    al_att = cfg.attitude.alpha
    # the desired roll and pitch the x/y loops asked for, read back from S = dx - al (xd - x)
    phi_d = phi + (dphi - aux[0]) / al_att
    theta_d = theta + (dtheta - aux[1]) / al_att
    assert max(abs(phi_d), abs(theta_d)) < cfg.max_tilt    # not saturated
    # x/y sliding-mode accelerations (same form as U1's), NED
    g_xy = cfg.xy
    a_xy = np.array([-g_xy.q * np.sign(aux[3]) - g_xy.k * aux[3]
                     + g_xy.alpha * (r[L.R_VEL0] - x[L.VX]),
                     -g_xy.q * np.sign(aux[4]) - g_xy.k * aux[4]
                     + g_xy.alpha * (r[L.R_VEL0 + 1] - x[L.VY])])
    S_xy = np.array([x[L.VX] - r[L.R_VEL0] - g_xy.alpha * (r[L.R_POS0] - x[L.PX]),
                     x[L.VY] - r[L.R_VEL0 + 1] - g_xy.alpha * (r[L.R_POS0 + 1] - x[L.PY])])
    np.testing.assert_allclose(aux[3:5], S_xy, rtol=1e-12)
    # the thrust U1 at (phi_d, theta_d, psi_d) gives exactly those accelerations (eq. 19)
    a_z = (-cfg.altitude.q * np.sign(aux[5]) - cfg.altitude.k * aux[5]
           + cfg.altitude.alpha * (r[L.R_VEL0 + 2] - x[L.VZ]))
    T = v.mass * (v.g - a_z) / (math.cos(phi) * math.cos(theta))
    Rd = frames.euler_to_rotation(phi_d, theta_d, r[L.R_ATT0 + 2])
    np.testing.assert_allclose(-T / v.mass * Rd[:2, 2], a_xy, rtol=1e-9, atol=1e-12)
    # far away the arcsine argument and the tilt are saturated, the command stays finite
    x_far = x.copy()
    x_far[L.PX:L.PY + 1] = (-500.0, 800.0)
    smc.smc_control(x_far, r, P, C, u, aux)
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(aux))
    phi_d = phi + (dphi - aux[0]) / al_att
    theta_d = theta + (dtheta - aux[1]) / al_att
    assert abs(phi_d) == pytest.approx(cfg.max_tilt, rel=1e-9)
    assert abs(theta_d) <= cfg.max_tilt * (1 + 1e-9)


def test_erratum_p1_missing_parameters_preset_is_the_reference_values():
    v = params.load_preset("paper1")
    assert "references" in v.source.lower()
    assert (v.mass, v.arm_length, v.ixx, v.iyy, v.izz, v.j_rotor, v.k_f, v.k_m) == (
        0.486, 0.25, 3.8278e-3, 3.8278e-3, 7.6566e-3, 2.8385e-5, 2.9842e-5, 3.2320e-7)
    m = v.motor
    assert (m.b, m.beta0, m.beta1, m.beta2) == (280.19, 189.63, 6.0612, 0.0122)


def test_erratum_p1_gains_k5_q1_alpha3_meet_lyapunov_condition():
    cfg = smc.SMCConfig()
    for g in (cfg.attitude, cfg.altitude):
        assert (g.k, g.q, g.alpha) == (5.0, 1.0, 3.0)
        assert 4 * g.alpha * g.k > 1


# ====================================================================== paper 2


def test_erratum_p2_eq12_printed_allocation_matrix_disagrees_with_definitions():
    v, P = p2()
    a = np.array([0.3, -0.5, 0.7, 0.4])
    n = np.array([1.0, 1.0, 1.0, 1.0])
    direct = np.column_stack([direct_rotor_wrench(i + 1, 1.0, a[i], v.arm_length, v.k_f,
                                                  v.k_m) for i in range(4)])
    lk, kf, km = v.arm_length * v.k_f, v.k_f, v.k_m
    s, c = np.sin(a), np.cos(a)
    printed = np.array([
        [0, -kf * s[1], 0, -kf * s[3]],
        [kf * s[0], 0, -kf * s[2], 0],
        -kf * c,
        [0, -lk * c[1] - km * s[1], 0, lk * c[3] + km * s[3]],
        [lk * c[0] + km * s[0], 0, -lk * c[2] + km * s[2], 0],
        [lk * s[0] - km * c[0], lk * s[1] - km * c[1], lk * s[2] + km * c[2],
         lk * s[3] + km * c[3]],
    ])
    computed = geometry.tilt_effectiveness(P, a)
    np.testing.assert_allclose(computed, direct, rtol=1e-12, atol=1e-16)
    wrong = ~np.isclose(printed, direct, rtol=1e-9, atol=1e-16)
    assert wrong.sum() == 4
    assert set(zip(*np.nonzero(wrong))) == {(0, 3), (4, 0), (5, 0), (5, 3)}
    assert not np.allclose(printed @ n, computed @ n)


def test_erratum_p2_kinematics_euler_rates_are_w_omega_not_w_domega():
    v, P = p2()
    x = state(euler=(0.3, -0.4, 0.6), omega=(0.8, -0.5, 0.3), n=(330.0, 350.0, 300.0, 340.0),
              alpha=(0.2, -0.1, 0.3, 0.0))
    dx = deriv(x, held(x), P)
    domega = dx[L.WX:L.WZ + 1]
    assert np.linalg.norm(domega) > 1.0
    h = 1e-5
    ep = np.array(frames.quat_to_euler(*integrate_open_loop(x, held(x), P, h, 1)[-1][6:10]))
    em = np.array(frames.quat_to_euler(*integrate_open_loop(x, held(x), P, -h, 1)[-1][6:10]))
    dtheta = (ep - em) / (2 * h)
    W = frames.euler_rate_matrix(0.3, -0.4)
    np.testing.assert_allclose(dtheta, W @ x[L.WX:L.WZ + 1], rtol=1e-7, atol=1e-8)
    assert np.abs(dtheta - W @ domega).max() > 0.5


def test_erratum_p2_eq10_body_angular_acceleration_is_inverse_inertia_times_body_moment():
    v, _ = p2()
    P = params.pack(v, params.ModelOptions(gyroscopic=False, servo_reaction=False))
    euler = (0.4, -0.3, 0.9)
    R = frames.euler_to_rotation(*euler)
    mg = v.mass * v.g
    UM_B = np.array([0.2, -0.15, 0.1])
    w = np.concatenate([R.T @ np.array([0.0, 0.0, -mg]), UM_B])
    u, flags = allocate(w, P)
    assert flags == 0
    x = with_command(state(euler=euler), u)
    dx = deriv(x, held(x), P)
    I = v.inertia
    np.testing.assert_allclose(dx[L.WX:L.WZ + 1], np.linalg.solve(I, UM_B), rtol=1e-9)
    # the printed U_M^E (the moment in the earth frame) is not what drives Omega^B
    assert np.abs(dx[L.WX:L.WZ + 1] - np.linalg.solve(I, R @ UM_B)).max() > 1.0
    # and the linear part of eq. 10: dV = g e3 + U_F / m is zero at hover
    np.testing.assert_allclose(dx[L.VX:L.VZ + 1], 0.0, atol=1e-9)


@pytest.mark.parametrize("attitude_deg", [(0.0, 0.0, 0.0), (10.0, 15.0, 20.0)])
def test_erratum_p2_eq16_hover_input_is_minus_mg_in_ned(attitude_deg):
    v, P = p2()
    mg = v.mass * v.g
    att = np.radians(attitude_deg)
    # eq. 10: dV = g e3 + U_F / m
    assert np.allclose(np.array([0, 0, v.g]) + np.array([0, 0, -mg]) / v.mass, 0.0)
    assert not np.allclose(np.array([0, 0, v.g]) + np.array([0, 0, mg]) / v.mass, 0.0)
    # the library's LQR at the set point asks for U_F = [0, 0, -m g] and the plant hovers
    C = lqr.LQRConfig().pack(P)
    r = np.zeros(L.NR)
    r[L.R_POS0:L.R_POS0 + 3] = (3.0, 2.0, -4.0)
    r[L.R_ATT0:L.R_ATT0 + 3] = att
    x = state(euler=att, pos=(3.0, 2.0, -4.0))
    u = np.zeros(L.NU)
    aux = np.zeros(L.NAUX)
    lqr.lqr_control(x, r, P, C, u, aux)
    R = rot(x)
    np.testing.assert_allclose(R @ aux[:3], [0.0, 0.0, -mg], atol=1e-9)
    assert aux[6] == 0
    dx = deriv(with_command(x, u), u, P)
    np.testing.assert_allclose(dx[L.VX:L.VZ + 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(dx[L.WX:L.WZ + 1], 0.0, atol=1e-9)
    # the printed +m g: the allocation cannot push down (flag) and the vehicle falls
    u_p, flags = allocate(np.concatenate([R.T @ np.array([0.0, 0.0, mg]), np.zeros(3)]), P)
    assert flags & allocation.FLAG_NO_THRUST
    dx_p = deriv(with_command(x, u_p), u_p, P)
    assert dx_p[L.VZ] > 0.4 * v.g          # tilts clipped at 60 deg: it sinks at g/2


def test_erratum_p2_eq7_eq8_gyro_spin_signs_follow_eq5():
    v, _ = p2()
    v = dataclasses.replace(v, k_f=0.0, k_m=0.0, ixx=0.021, iyy=0.034, izz=0.047)
    P = params.pack(v, params.ModelOptions(gyroscopic=True, rigid_coupling=True))
    I = v.inertia
    x = state(euler=(0.2, 0.1, -0.4), omega=(0.8, -0.6, 0.5),
              n=(3000.0, 4000.0, 2500.0, 3500.0), alpha=(0.3, -0.2, 0.1, 0.4))
    w = x[L.WX:L.WZ + 1]

    def rotor_axes():
        return [frames.rot_z((i) * math.pi / 2) @ frames.rot_x(x[L.TILT0 + i]) @ [0, 0, 1.0]
                for i in range(4)]

    ez = rotor_axes()
    n = x[L.ROTOR0:L.ROTOR0 + 4]
    spins_eq5 = [(-1.0) ** i for i in range(4)]          # (-1)^(i-1), i = 1..4
    spins_printed = [(-1.0) ** f for f in (0, 0, 1, 1)]  # eq. 7's f(i)
    # rotor angular momentum: each rotor turns against its own drag torque (eq. 5)
    H_b = I @ w + sum(-s * v.j_rotor * n[i] * ez[i] for i, s in enumerate(spins_eq5))
    dx = deriv(x, held(x), P)
    lib_rate = rot(x) @ (np.cross(w, H_b) + I @ dx[L.WX:L.WZ + 1])
    assert np.linalg.norm(lib_rate) < 1e-12 * np.linalg.norm(np.cross(w, H_b))
    M_printed = sum(v.j_rotor * np.cross(w, s * n[i] * ez[i])
                    for i, s in enumerate(spins_printed))
    dw_printed = np.linalg.solve(I, -np.cross(w, I @ w) + M_printed)
    printed_rate = rot(x) @ (np.cross(w, H_b) + I @ dw_printed)
    assert np.linalg.norm(printed_rate) > 1e-3 * np.linalg.norm(np.cross(w, H_b))
    # the library's J_p data are paper 2's (J_p = 6e-5 kg m^2)
    assert params.load_preset("paper2").j_rotor == 6.0e-5


def test_erratum_p2_eq23_riccati_residual_of_lqrconfig_solution():
    v = params.load_preset("paper2")
    cfg = lqr.LQRConfig()
    Kp_cfg, Kt_cfg = cfg.gains(v.mass, v.ixx, v.iyy, v.izz)
    for (A, B), q, r, K_cfg in (
            (lqr.position_model(v.mass), cfg.q_position, cfg.r_position, Kp_cfg),
            (lqr.attitude_model(v.ixx, v.iyy, v.izz), cfg.q_attitude, cfg.r_attitude,
             Kt_cfg)):
        Q, R = np.diag(q), np.diag(r)
        K, Pr = lqr.lqr_gain(A, B, Q, R)
        res = A.T @ Pr + Pr @ A - Pr @ B @ np.linalg.solve(R, B.T @ Pr) + Q
        assert np.abs(res).max() < 1e-9 * max(1.0, np.abs(Pr).max())
        np.testing.assert_allclose(Pr, Pr.T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(Pr) > 0)
        np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ Pr), rtol=1e-12)
        np.testing.assert_allclose(K_cfg, K, rtol=1e-12)
        assert np.all(np.linalg.eigvals(A - B @ K).real < 0)
        # printed eq. 23 with K (the gain of eq. 24, 3x6) in place of P: K^T B is not
        # defined (6x3 times 6x3), the printed form cannot even be evaluated
        with pytest.raises(ValueError):
            _ = Q - K.T @ B @ np.linalg.solve(R, B.T) @ K.T + K @ A + A.T @ K.T
    poles = lqr.closed_loop_poles(cfg, v.mass, v.ixx, v.iyy, v.izz)
    assert all(np.all(p.real < 0) for p in poles.values())


def test_erratum_p2_eq15_rotor_speed_right_as_printed():
    v, P = p2()
    w = np.array([1.5, -1.0, -v.mass * v.g, 0.1, -0.2, 0.05])
    u, flags = allocate(w, P)
    assert flags == 0
    N = allocation.allocation_pinv(P) @ w
    Nl, Nv = N[0::2], N[1::2]
    n, a = u[:4], u[4:]
    # printed: n_i^2 = sqrt(N_v^2 + N_l^2), alpha_i = atan2(N_l, N_v)
    np.testing.assert_allclose(n ** 2, np.sqrt(Nv ** 2 + Nl ** 2), rtol=1e-12)
    np.testing.assert_allclose(a, np.arctan2(Nl, Nv), atol=1e-14)
    np.testing.assert_allclose(geometry.tilt_effectiveness(P, a) @ n ** 2, w, atol=1e-9)
    # a misreading n_i = sqrt(N_v^2 + N_l^2) would not reproduce the wrench
    n_wrong = np.sqrt(np.sqrt(Nv ** 2 + Nl ** 2))
    assert not np.allclose(geometry.tilt_effectiveness(P, a) @ n_wrong ** 4, w, rtol=1e-2)


def test_erratum_p2_table1_mass_in_kg_gives_hover_330_rad_s():
    v = params.load_preset("paper2")
    assert v.mass == 1.38
    assert v.hover_rotor_speed == pytest.approx(330.0, abs=1.0)
    n_mg = math.sqrt(1.38e-6 * v.g / (4 * v.k_f))       # 1.38 mg
    assert n_mg < 1.0                                    # 0.33 rad/s: nonsense
    assert params.UNITS["mass"] == "kg"
    assert params.UNITS["k_f"] == "N/(rad/s)^2"
    assert params.UNITS["k_m"] == "N m/(rad/s)^2"
    assert params.UNITS["j_rotor"] == "kg m^2"


def test_erratum_p2_table1_arm_length_is_required_and_025_in_preset():
    v = params.load_preset("paper2")
    assert v.arm_length == 0.25
    data, src = params.preset_dict("paper2")
    del data["vehicle"]["arm_length"]
    with pytest.raises(Exception, match="arm_length"):
        params.vehicle_from_dict(data, src)
    for arm in (0.2, 0.25, 0.3):
        P = params.pack(v.with_values(arm_length=arm), params.ModelOptions())
        assert np.linalg.matrix_rank(geometry.wrench_matrix(P)) == 6


def test_erratum_p2_table1_izz_printed_kept_and_variant_offered():
    v = params.load_preset("paper2")
    assert v.izz == 0.571                      # kept as printed
    assert v.izz / v.ixx > 19
    assert params.inertia_warnings(v)          # 0.0298 + 0.0298 < 0.571: no rigid body
    alt = params.load_preset("paper2-izz0571")
    assert alt.izz == 0.0571
    assert not params.inertia_warnings(alt)
    # and nothing else differs
    assert dataclasses.replace(alt, izz=v.izz, name=v.name, source=v.source) == v


def _lqr_stabilize(att):
    v, P = p2()
    C = lqr.LQRConfig().pack(P)
    x = state()
    Rp = np.zeros(NRP)
    Rp[0:3] = (3.0, 2.0, -4.0)
    Rp[3:6] = att
    dt, n, rec = 1e-3, 4000, 100
    cap = n // rec + 2
    rx, ru = np.zeros((cap, L.NX)), np.zeros((cap, L.NU))
    rr, ra = np.zeros((cap, L.NR)), np.zeros((cap, L.NREC_AUX))
    summary = np.zeros(CL.NSUM)
    limits = make_limits(math.cos(math.radians(80.0)), False, 1)   # summary every step
    status, _, _ = CL.run_closed_loop(x, P, CL.CTRL_LQR, C, REF_SETPOINT, Rp, dt, n, 1, rec,
                                      limits, rx, ru, rr, ra, summary)
    return status, x


def test_erratum_p2_section3_attitude_setpoints_in_radians_inside_controller():
    # paper 2 section 3.1: go to P = [3, 2, -4] m and Theta = [10, 15, 20] deg in about 2 s
    status, x = _lqr_stabilize(np.radians([10.0, 15.0, 20.0]))
    assert status == CL.STATUS_OK
    np.testing.assert_allclose(x[L.PX:L.PZ + 1], [3.0, 2.0, -4.0], atol=2e-3)
    np.testing.assert_allclose(frames.quat_to_euler(*x[L.QW:L.QZ + 1]),
                               np.radians([10.0, 15.0, 20.0]), atol=1e-3)
    # the printed numbers fed in as they are (degrees read as radians): the vehicle flips
    status_deg, _ = _lqr_stabilize(np.array([10.0, 15.0, 20.0]))
    assert status_deg != CL.STATUS_OK
