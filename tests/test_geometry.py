"""Rotor geometry, effectiveness matrices and allocation (``rotorlab.geometry``,
``rotorlab.control.allocation``) against the papers' definitions.

The direct wrench computation below is written from paper 2 section 1.1 and eq. 2-5 alone:
rotor frame ``B_R_Ri = Rz((i-1) pi/2) Rx(alpha_i)``, hub ``O_i = Rz((i-1) pi/2) [l, 0, 0]``,
thrust ``T_i = [0, 0, -k_f n_i^2]`` and drag torque ``Q_i = [0, 0, (-1)^(i-1) k_m n_i^2]``
in the rotor frame.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_states import rx as _rx
from plant_states import rz as _rz

from rotorlab import geometry, params
from rotorlab import layout as L
from rotorlab.control import allocation
from rotorlab.frames import euler_to_rotation

RNG_SEED = 20240611


def direct_rotor_wrench(i: int, n: float, alpha: float, l: float, kf: float,
                        km: float) -> np.ndarray:
    """Body wrench ``[F; M]`` of rotor ``i`` (1..4) of paper 2, from the definitions."""
    Rz = _rz((i - 1) * math.pi / 2)
    R = Rz @ _rx(alpha)
    O = Rz @ np.array([l, 0.0, 0.0])
    T = np.array([0.0, 0.0, -kf * n * n])
    Q = np.array([0.0, 0.0, (-1.0) ** (i - 1) * km * n * n])
    F = R @ T
    M = np.cross(O, F) + R @ Q
    return np.concatenate([F, M])


def printed_eq12(alpha: np.ndarray, l: float, kf: float, km: float) -> np.ndarray:
    """Paper 2 eq. 12 A(alpha), typed in exactly as printed (with its N_c, N_s)."""
    s = np.sin(alpha)
    c = np.cos(alpha)
    s1, s2, s3, s4 = s
    c1, c2, c3, c4 = c
    Nc1 = l * kf * c1 + km * s1
    Ns1 = l * kf * s1 - km * c1
    Nc2 = -l * kf * c2 - km * s2
    Ns2 = l * kf * s2 - km * c2
    Nc3 = -l * kf * c3 + km * s3
    Ns3 = l * kf * s3 + km * c3
    Nc4 = l * kf * c4 + km * s4
    Ns4 = l * kf * s4 + km * c4
    return np.array([
        [0.0, -kf * s2, 0.0, -kf * s4],
        [kf * s1, 0.0, -kf * s3, 0.0],
        [-kf * c1, -kf * c2, -kf * c3, -kf * c4],
        [0.0, Nc2, 0.0, Nc4],
        [Nc1, 0.0, Nc3, 0.0],
        [Ns1, Ns2, Ns3, Ns4],
    ])


def eq8_body_wrench(n: np.ndarray, alpha: np.ndarray, l: float, kf: float,
                    km: float) -> np.ndarray:
    """Thrust and drag terms of paper 2 eq. 8 (body frame: the force terms of eq. 8a-c are
    ``E_R_B`` times this force), with ``T_i = -k_f n_i^2``, ``Q_i = (-1)^(i-1) k_m n_i^2``."""
    T = -kf * n ** 2
    Q = np.array([1.0, -1.0, 1.0, -1.0]) * km * n ** 2
    s, c = np.sin(alpha), np.cos(alpha)
    fx = T[1] * s[1] - T[3] * s[3]
    fy = -(T[0] * s[0] - T[2] * s[2])
    fz = T @ c
    mx = l * (T[1] * c[1] - T[3] * c[3]) + Q[1] * s[1] - Q[3] * s[3]
    my = l * (-T[0] * c[0] + T[2] * c[2]) - Q[0] * s[0] + Q[2] * s[2]
    mz = l * (-T @ s) + Q @ c
    return np.array([fx, fy, fz, mx, my, mz])


def eq8_world_force(n: np.ndarray, alpha: np.ndarray, phi: float, theta: float, psi: float,
                    kf: float) -> np.ndarray:
    """m (du, dv, dw - g) of paper 2 eq. 8a-c as printed (psi written varphi there)."""
    T = -kf * n ** 2
    s, c = np.sin(alpha), np.cos(alpha)
    sf, cf, st, ct, sp, cp = (math.sin(phi), math.cos(phi), math.sin(theta),
                              math.cos(theta), math.sin(psi), math.cos(psi))
    tc = T @ c
    t13 = T[0] * s[0] - T[2] * s[2]
    t24 = T[1] * s[1] - T[3] * s[3]
    return np.array([
        (sf * sp + cf * cp * st) * tc + (cf * sp - cp * sf * st) * t13 + cp * ct * t24,
        -(cp * sf - cf * sp * st) * tc - (cf * cp + sp * sf * st) * t13 + ct * sp * t24,
        cf * ct * tc - ct * sf * t13 - st * t24,
    ])


@pytest.fixture(scope="module")
def p1():
    v = params.load_preset("paper1")
    return v, params.pack(v, params.ModelOptions())


@pytest.fixture(scope="module")
def p2():
    v = params.load_preset("paper2")
    return v, params.pack(v, params.ModelOptions())


# ------------------------------------------------------------------ paper 1 mixer


def test_paper1_mixer_is_eq10_with_kp_and_kd(p1):
    v, P = p1
    Kp, Kd = v.k_f, v.k_m
    assert (Kp, Kd) == (2.9842e-5, 3.2320e-7)
    eq10 = np.array([
        [Kp, Kp, Kp, Kp],
        [-Kp, 0.0, Kp, 0.0],
        [0.0, -Kp, 0.0, Kp],
        [Kd, -Kd, Kd, -Kd],
    ])
    # cos(90 deg) is 6e-17, not 0: the zeros come out at 1e-21
    np.testing.assert_allclose(geometry.paper1_mixer(P), eq10, rtol=1e-14, atol=1e-20)


def test_paper1_layout_rotor_positions_and_spins(p1):
    # rotor 1 right, 2 front, 3 left, 4 back (FRD); spins -1, +1, -1, +1
    v, P = p1
    d = v.arm_length
    hubs = [d * np.array([math.cos(a), math.sin(a)]) for a in v.geometry.arm_angles]
    np.testing.assert_allclose(hubs, [[0, d], [d, 0], [0, -d], [-d, 0]], atol=1e-15)
    assert v.geometry.spins == (-1.0, 1.0, -1.0, 1.0)


def test_conventional_mixer_is_the_zero_tilt_columns(p2):
    _, P = p2
    M = geometry.conventional_mixer(P)
    A0 = geometry.tilt_effectiveness(P, np.zeros(4))
    np.testing.assert_allclose(M, np.vstack([-A0[2], A0[3], A0[4], A0[5]]), atol=0)


# ------------------------------------------------------------------ wrench matrix


@pytest.mark.parametrize("arm", [0.2, 0.25, 0.3])
def test_every_wrench_matrix_column_matches_direct_wrench(p2, arm):
    v = p2[0].with_values(arm_length=arm)
    P = params.pack(v, params.ModelOptions())
    A = geometry.wrench_matrix(P)
    assert A.shape == (6, 8)
    rng = np.random.default_rng(RNG_SEED)
    for i in range(4):
        for _ in range(20):
            n = rng.uniform(0.0, 700.0)
            a = rng.uniform(-math.pi, math.pi)
            direct = direct_rotor_wrench(i + 1, n, a, arm, v.k_f, v.k_m)
            from_A = A[:, 2 * i] * n * n * math.sin(a) + A[:, 2 * i + 1] * n * n * math.cos(a)
            np.testing.assert_allclose(from_A, direct, rtol=1e-12, atol=1e-12)
        # the columns themselves: N_l = 1 is n^2 = 1 at alpha = 90 deg, N_v = 1 at 0 deg
        np.testing.assert_allclose(
            A[:, 2 * i], direct_rotor_wrench(i + 1, 1.0, math.pi / 2, arm, v.k_f, v.k_m),
            atol=1e-18)
        np.testing.assert_allclose(
            A[:, 2 * i + 1], direct_rotor_wrench(i + 1, 1.0, 0.0, arm, v.k_f, v.k_m),
            atol=1e-18)


def test_tilt_effectiveness_matches_sum_of_direct_wrenches(p2):
    v, P = p2
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(20):
        n = rng.uniform(0.0, 700.0, 4)
        a = rng.uniform(-1.0, 1.0, 4)
        direct = sum(direct_rotor_wrench(i + 1, n[i], a[i], v.arm_length, v.k_f, v.k_m)
                     for i in range(4))
        np.testing.assert_allclose(geometry.tilt_effectiveness(P, a) @ n ** 2, direct,
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("arm", [0.2, 0.25, 0.3])
def test_wrench_matrix_has_rank_6(p2, arm):
    P = params.pack(p2[0].with_values(arm_length=arm), params.ModelOptions())
    A = geometry.wrench_matrix(P)
    assert np.linalg.matrix_rank(A) == 6
    s = np.linalg.svd(A, compute_uv=False)
    assert s[-1] / s[0] > 1e-3   # well conditioned, not rank 6 by round-off


def test_printed_eq12_differs_from_computed_in_exactly_four_entries(p2):
    v, P = p2
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(10):
        a = rng.uniform(0.1, 1.2, 4) * rng.choice([-1.0, 1.0], 4)
        computed = geometry.tilt_effectiveness(P, a)
        printed = printed_eq12(a, v.arm_length, v.k_f, v.k_m)
        wrong = ~np.isclose(printed, computed, rtol=1e-9, atol=1e-15)
        # rows Fx Fy Fz Mx My Mz, columns rotor 1..4 (0-based indices)
        assert sorted(zip(*np.nonzero(wrong))) == [(0, 3), (4, 0), (5, 0), (5, 3)]


def test_computed_effectiveness_agrees_with_eq8_terms(p2):
    v, P = p2
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(20):
        n = rng.uniform(100.0, 600.0, 4)
        a = rng.uniform(-1.0, 1.0, 4)
        w = geometry.tilt_effectiveness(P, a) @ n ** 2
        np.testing.assert_allclose(w, eq8_body_wrench(n, a, v.arm_length, v.k_f, v.k_m),
                                   rtol=1e-12, atol=1e-14)
        # and the world-frame force of eq. 8a-c is E_R_B times the computed body force
        phi, theta, psi = rng.uniform(-1.0, 1.0, 3)
        np.testing.assert_allclose(euler_to_rotation(phi, theta, psi) @ w[:3],
                                   eq8_world_force(n, a, phi, theta, psi, v.k_f),
                                   rtol=1e-12, atol=1e-12)


def test_printed_eq12_disagrees_with_eq8(p2):
    v, _ = p2
    n = np.array([300.0, 320.0, 340.0, 360.0])
    a = np.array([0.3, -0.2, 0.4, 0.5])
    printed = printed_eq12(a, v.arm_length, v.k_f, v.k_m) @ n ** 2
    assert not np.allclose(printed, eq8_body_wrench(n, a, v.arm_length, v.k_f, v.k_m),
                           rtol=1e-6, atol=1e-9)


# ------------------------------------------------------------------ allocation


def allocate(w, Ap, P, u):
    """``allocate_tilt`` within the vehicle's own limits."""
    return allocation.allocate_tilt(np.asarray(w, float), Ap, P[L.P_NMAX], P[L.P_TILT_MAX],
                                    u)


def _feasible_wrenches(v, rng, count):
    mg = v.mass * v.g
    for _ in range(count):
        yield np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), -mg * rng.uniform(0.7, 1.3),
                        rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3),
                        rng.uniform(-0.05, 0.05)])


def test_allocation_round_trip_reproduces_feasible_wrench(p2):
    v, P = p2
    Ap = allocation.allocation_pinv(P)
    u = np.zeros(8)
    rng = np.random.default_rng(RNG_SEED + 4)
    for w in _feasible_wrenches(v, rng, 50):
        flags = allocate(w, Ap, P, u)
        assert flags == 0
        n, a = u[:4], u[4:]
        assert np.all(n > 0) and np.all(np.abs(a) < v.tilt_max)
        back = geometry.tilt_effectiveness(P, a) @ n ** 2
        np.testing.assert_allclose(back, w, rtol=0, atol=1e-9)
        direct = sum(direct_rotor_wrench(i + 1, n[i], a[i], v.arm_length, v.k_f, v.k_m)
                     for i in range(4))
        np.testing.assert_allclose(direct, w, rtol=0, atol=1e-9)


def test_allocation_rotor_speed_fourth_power_is_sum_of_squares_eq15(p2):
    v, P = p2
    Ap = allocation.allocation_pinv(P)
    u = np.zeros(8)
    rng = np.random.default_rng(RNG_SEED + 5)
    for w in _feasible_wrenches(v, rng, 20):
        allocate(w, Ap, P, u)
        N = Ap @ w
        Nl, Nv = N[0::2], N[1::2]
        np.testing.assert_allclose(u[:4] ** 4, Nl ** 2 + Nv ** 2, rtol=1e-12)
        # eq. 15 as printed: n^2 = sqrt(N_v^2 + N_l^2), alpha = atan2(N_l, N_v)
        np.testing.assert_allclose(u[:4] ** 2, np.sqrt(Nv ** 2 + Nl ** 2), rtol=1e-12)
        np.testing.assert_allclose(u[4:], np.arctan2(Nl, Nv), rtol=0, atol=1e-14)


def test_allocation_pinv_is_a_right_inverse(p2):
    _, P = p2
    A = geometry.wrench_matrix(P)
    np.testing.assert_allclose(A @ allocation.allocation_pinv(P), np.eye(6), atol=1e-9)


@pytest.mark.parametrize("w, expected", [
    # zero wrench: no thrust, rotors stop, tilt atan2(0, 0) = 0
    (np.zeros(6), allocation.FLAG_NO_THRUST),
    # downward force (Fz > 0 in FRD): rotors would have to push down: tilt clipped
    (np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]),
     allocation.FLAG_NO_THRUST | allocation.FLAG_TILT_LIMIT),
    # weight carried but a huge roll moment: rotor speed clipped
    (np.array([0.0, 0.0, -13.5, 1e3, 0.0, 0.0]), None),
    # everything wrong at once
    (np.array([50.0, -50.0, 100.0, -1e4, 1e4, 1e4]), None),
])
def test_infeasible_wrench_gives_finite_commands_and_flags(p2, w, expected):
    v, P = p2
    u = np.full(8, np.nan)
    flags = allocate(w, allocation.allocation_pinv(P), P, u)
    assert np.all(np.isfinite(u))
    assert np.all(u[:4] >= 0) and np.all(u[:4] <= v.rotor_speed_max)
    assert np.all(np.abs(u[4:]) <= v.tilt_max + 1e-15)
    if expected is not None:
        assert flags == expected
    else:
        assert flags & allocation.FLAG_ROTOR_LIMIT
        assert bool(flags & allocation.FLAG_NO_THRUST) == (w[2] >= 0)
    if w[2] >= 0:
        assert flags & allocation.FLAG_NO_THRUST


def test_mix_conventional_round_trip_and_flags(p1):
    v, P = p1
    Minv = allocation.mixer_inverse(P)
    M = geometry.conventional_mixer(P)
    u = np.zeros(8)
    cmd = np.array([v.mass * v.g, 0.02, -0.03, 0.005])
    assert allocation.mix_conventional(*cmd, Minv, P[L.P_NMAX], u) == 0
    np.testing.assert_allclose(M @ u[:4] ** 2, cmd, atol=1e-12)
    assert np.all(u[4:] == 0.0)
    flags = allocation.mix_conventional(-1.0, 5.0, 0.0, 0.0, Minv, P[L.P_NMAX], u)
    assert flags & allocation.FLAG_NO_THRUST and flags & allocation.FLAG_ROTOR_LIMIT
    assert np.all(np.isfinite(u)) and np.all(u[:4] >= 0)
