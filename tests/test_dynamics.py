"""The plant (``rotorlab.models.dynamics``) and its integrator (``rotorlab.sim.integrate``):
equilibria, conservation laws, convergence order, model variants and an independent
re-implementation of the conventional quadrotor."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from plant_states import deriv, held, state

from rotorlab import frames, params
from rotorlab import layout as L
from rotorlab.sim.integrate import integrate_open_loop

RNG_SEED = 7


def rot(x: np.ndarray) -> np.ndarray:
    return frames.quat_to_rotation(*x[L.QW:L.QZ + 1])


@pytest.fixture(scope="module", params=["paper1", "paper2"])
def preset(request):
    return params.load_preset(request.param)


# ------------------------------------------------------------------ equilibria


def test_hover_trim_is_an_equilibrium(preset):
    P = params.pack(preset, params.ModelOptions())
    nh = preset.hover_rotor_speed
    x = state(n=(nh,) * 4, pos=(1.0, -2.0, -3.0))
    dx = deriv(x, held(x), P)
    np.testing.assert_allclose(dx, 0.0, atol=1e-12)


def test_hover_trim_at_yaw_is_an_equilibrium(preset):
    P = params.pack(preset, params.ModelOptions())
    nh = preset.hover_rotor_speed
    x = state(euler=(0.0, 0.0, 1.3), n=(nh,) * 4)
    np.testing.assert_allclose(deriv(x, held(x), P), 0.0, atol=1e-12)


def test_free_fall_accelerates_at_g_along_ned_z(preset):
    P = params.pack(preset, params.ModelOptions())
    x = state(euler=(0.4, -0.3, 2.0), omega=(0.5, -1.0, 0.3), alpha=(0.2, 0.1, -0.3, 0.0),
              vel=(1.0, 2.0, -3.0))
    dx = deriv(x, held(x), P)
    np.testing.assert_array_equal(dx[L.VX:L.VZ + 1], [0.0, 0.0, preset.g])
    np.testing.assert_array_equal(dx[L.PX:L.PZ + 1], [1.0, 2.0, -3.0])


def test_free_fall_trajectory_is_g_t_squared_over_two(preset):
    P = params.pack(preset, params.ModelOptions())
    x = state(euler=(0.1, 0.2, 0.3), omega=(0.2, 0.1, -0.4))
    dt, n = 0.01, 200
    traj = integrate_open_loop(x, held(x), P, dt, n)
    t = dt * np.arange(n + 1)
    np.testing.assert_allclose(traj[:, L.PZ], 0.5 * preset.g * t ** 2, rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(traj[:, L.VZ], preset.g * t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(traj[:, L.PX:L.PY + 1], 0.0, atol=0)


# ------------------------------------------------------------------ conservation laws


def _asymmetric(v: params.VehicleParams) -> params.VehicleParams:
    return dataclasses.replace(v, ixx=0.021, iyy=0.034, izz=0.047)


def test_torque_free_rigid_body_conserves_energy_and_world_angular_momentum():
    v = _asymmetric(params.load_preset("paper2"))
    P = params.pack(v, params.ModelOptions(rigid_coupling=True))
    I = v.inertia
    x = state(euler=(0.3, -0.5, 1.0), omega=(1.0, -2.0, 3.0))   # no rotors
    dt, n = 1e-3, 20000                                           # 20 s, ~10 tumbles
    traj = integrate_open_loop(x, held(x), P, dt, n)
    w = traj[:, L.WX:L.WZ + 1]
    energy = 0.5 * np.einsum("ti,ij,tj->t", w, I, w)
    H = np.array([rot(s) @ (I @ s[L.WX:L.WZ + 1]) for s in traj[::100]])
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-9
    assert np.abs(H - H[0]).max() / np.linalg.norm(H[0]) < 1e-9
    # it really tumbles: the body rate changes by order one
    assert np.abs(w - w[0]).max() > 1.0
    # without the coupling term the same run does not conserve angular momentum
    P0 = params.pack(v, params.ModelOptions(rigid_coupling=False))
    traj0 = integrate_open_loop(x, held(x), P0, dt, 2000)
    H0 = np.array([rot(s) @ (I @ s[L.WX:L.WZ + 1]) for s in traj0[::100]])
    assert np.abs(H0 - H0[0]).max() / np.linalg.norm(H0[0]) > 1e-2


def _rotor_momentum(x: np.ndarray, P: np.ndarray, spins) -> np.ndarray:
    """Body-frame angular momentum of the spinning rotors relative to the body."""
    h = np.zeros(3)
    for i in range(4):
        a = P[L.P_ARM_ANGLE0 + i]
        al = x[L.TILT0 + i]
        ez = frames.rot_z(a) @ frames.rot_x(al) @ np.array([0.0, 0.0, 1.0])
        # spin sign s_i: the drag torque on the body is +s_i k_m n^2 e_z, so the rotor
        # turns about -s_i e_z
        h += -spins[i] * P[L.P_JR] * x[L.ROTOR0 + i] * ez
    return h


def _gyro_free_plant(v):
    """Asymmetric body, no thrust and no drag (k_f = k_m = 0), gyroscopic term on."""
    v = dataclasses.replace(_asymmetric(v), k_f=0.0, k_m=0.0)
    return v, params.pack(v, params.ModelOptions(gyroscopic=True, rigid_coupling=True))


def test_total_angular_momentum_with_spinning_rotors_is_conserved():
    v, P = _gyro_free_plant(params.load_preset("paper2"))
    spins = P[L.P_SPIN0:L.P_SPIN0 + 4]
    np.testing.assert_array_equal(spins, [1.0, -1.0, 1.0, -1.0])   # (-1)^(i-1), eq. 5
    I = v.inertia
    x = state(euler=(0.2, 0.1, -0.4), omega=(0.8, -0.6, 0.5),
              n=(3000.0, 4000.0, 2500.0, 3500.0), alpha=(0.3, -0.2, 0.1, 0.4))
    traj = integrate_open_loop(x, held(x), P, 1e-3, 3000)

    def H(s):
        return rot(s) @ (I @ s[L.WX:L.WZ + 1] + _rotor_momentum(s, P, spins))

    Hs = np.array([H(s) for s in traj[::50]])
    assert np.abs(Hs - Hs[0]).max() / np.linalg.norm(Hs[0]) < 1e-9
    # the gyroscopic torque matters here: without it the body alone tumbles differently
    P_off = P.copy()
    P_off[L.P_GYRO] = 0.0
    traj_off = integrate_open_loop(x, held(x), P_off, 1e-3, 3000)
    assert np.abs(traj_off[-1, L.WX:L.WZ + 1] - traj[-1, L.WX:L.WZ + 1]).max() > 0.1


def _printed_gyro_torque(x: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Paper 2 eq. 7 as printed: J_p sum (Omega + R alpha_dot e_x) x (-1)^f(i) R [0,0,n_i],
    f = (0, 0, 1, 1), with the tilt rates zero."""
    w = x[L.WX:L.WZ + 1]
    M = np.zeros(3)
    for i, f in enumerate((0, 0, 1, 1)):
        R = frames.rot_z(P[L.P_ARM_ANGLE0 + i]) @ frames.rot_x(x[L.TILT0 + i])
        M += P[L.P_JR] * np.cross(w, (-1.0) ** f * (R @ np.array([0.0, 0.0,
                                                                   x[L.ROTOR0 + i]])))
    return M


def test_printed_gyro_spin_signs_would_not_conserve_angular_momentum():
    v, P = _gyro_free_plant(params.load_preset("paper2"))
    I = v.inertia
    spins = P[L.P_SPIN0:L.P_SPIN0 + 4]
    x = state(euler=(0.2, 0.1, -0.4), omega=(0.8, -0.6, 0.5),
              n=(3000.0, 4000.0, 2500.0, 3500.0), alpha=(0.3, -0.2, 0.1, 0.4))
    w = x[L.WX:L.WZ + 1]
    Hb = I @ w + _rotor_momentum(x, P, spins)
    dx = deriv(x, held(x), P)
    # library: dH/dt = R (omega x H_b + I domega/dt) vanishes
    lib_rate = rot(x) @ (np.cross(w, Hb) + I @ dx[L.WX:L.WZ + 1])
    assert np.linalg.norm(lib_rate) < 1e-12 * np.linalg.norm(np.cross(w, Hb))
    # the library's gyro term is J_p s_i n_i omega x e_z with s_i = (-1)^(i-1)
    P_nogyro = P.copy()
    P_nogyro[L.P_GYRO] = 0.0
    lib_gyro = I @ (dx[L.WX:L.WZ + 1] - deriv(x, held(x), P_nogyro)[L.WX:L.WZ + 1])
    printed_gyro = _printed_gyro_torque(x, P)
    # printed: I domega/dt = -omega x I omega + M_printed
    printed_domega = np.linalg.solve(I, -np.cross(w, I @ w) + printed_gyro)
    printed_rate = rot(x) @ (np.cross(w, Hb) + I @ printed_domega)
    assert np.linalg.norm(printed_rate) > 1e-3 * np.linalg.norm(np.cross(w, Hb))
    assert not np.allclose(printed_gyro, lib_gyro, rtol=1e-3)
    # rotor 1 has the same sign in both; the printed form flips rotors 2 and 3
    x1 = x.copy()
    x1[L.ROTOR0 + 1:L.ROTOR0 + 4] = 0.0
    np.testing.assert_allclose(
        I @ (deriv(x1, held(x1), P) - deriv(x1, held(x1), P_nogyro))[L.WX:L.WZ + 1],
        _printed_gyro_torque(x1, P), rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------ integrator


def test_rk4_converges_at_order_four():
    v = params.load_preset("paper2")
    P = params.pack(v, params.ModelOptions())
    x = state(euler=(0.2, -0.3, 0.5), omega=(2.0, -1.5, 1.0), n=(300.0, 360.0, 320.0, 380.0),
              alpha=(0.3, -0.2, 0.4, -0.5))
    T = 1.0
    ref = integrate_open_loop(x, held(x), P, T / 6400, 6400)[-1]
    steps = np.array([25, 50, 100, 200])
    err = np.array([np.abs(integrate_open_loop(x, held(x), P, T / k, k)[-1] - ref).max()
                    for k in steps])
    # the motion is not trivial: it moves far from the start
    assert np.abs(ref - x).max() > 1.0
    slope = np.polyfit(np.log(T / steps), np.log(err), 1)[0]
    assert 3.7 < slope < 4.3, (slope, err)


def test_integrator_keeps_the_quaternion_unit():
    v = params.load_preset("paper2")
    P = params.pack(v, params.ModelOptions())
    x = state(euler=(0.2, -0.3, 0.5), omega=(5.0, -4.0, 3.0), n=(300.0, 360.0, 320.0, 380.0),
              alpha=(0.3, -0.2, 0.4, -0.5))
    traj = integrate_open_loop(x, held(x), P, 0.01, 300)
    np.testing.assert_allclose(np.linalg.norm(traj[:, L.QW:L.QZ + 1], axis=1), 1.0,
                               atol=1e-14)


# ------------------------------------------------------------------ variants


def _variant_runs(scale: float):
    v = params.load_preset("paper1")
    Pf = params.pack(v, params.ModelOptions(variant="full", gyroscopic=False,
                                            rigid_coupling=True))
    Ps = params.pack(v, params.ModelOptions(variant="simplified", gyroscopic=False,
                                            rigid_coupling=True))
    eul = np.array([0.3, -0.2, 0.5]) * scale
    deul = np.array([0.5, -0.4, 0.8]) * scale
    nh = v.hover_rotor_speed
    n = nh * np.array([1.0 + 0.02 * scale, 1.0 - 0.01 * scale, 1.0, 1.0])
    xs = state(euler=eul, omega=deul, n=n)           # simplified: slots hold Euler rates
    xf = state(euler=eul, omega=frames.body_rates_from_euler_rates(eul[0], eul[1], *deul),
               n=n)
    a = integrate_open_loop(xf, held(xf), Pf, 1e-3, 200)
    b = integrate_open_loop(xs, held(xs), Ps, 1e-3, 200)
    ea = np.array([frames.quat_to_euler(*s[L.QW:L.QZ + 1]) for s in a])
    eb = np.array([frames.quat_to_euler(*s[L.QW:L.QZ + 1]) for s in b])
    motion = np.abs(ea - ea[0]).max()
    return motion, np.abs(ea - eb).max(), np.abs(a[:, :3] - b[:, :3]).max()


def test_simplified_variant_agrees_with_full_model_at_small_angles():
    motion, d_att, d_pos = _variant_runs(0.01)
    assert motion > 1e-3
    assert d_att < 3e-3 * motion
    assert d_pos < 1e-7


def test_simplified_variant_differs_from_full_model_at_large_angles():
    motion, d_att, d_pos = _variant_runs(2.0)
    assert d_att > 0.05 * motion
    assert d_pos > 1e-4


def test_simplified_variant_rate_slots_are_euler_rates():
    v = params.load_preset("paper1")
    Ps = params.pack(v, params.ModelOptions(variant="simplified", gyroscopic=False))
    eul, deul = (0.4, -0.6, 1.0), (0.3, 0.7, -0.5)
    x = state(euler=eul, omega=deul, n=(200.0, 210.0, 190.0, 205.0))
    h = 1e-6
    xp = integrate_open_loop(x, held(x), Ps, h, 1)[-1]
    xm = integrate_open_loop(x, held(x), Ps, -h, 1)[-1]
    ep = np.array(frames.quat_to_euler(*xp[L.QW:L.QZ + 1]))
    em = np.array(frames.quat_to_euler(*xm[L.QW:L.QZ + 1]))
    np.testing.assert_allclose((ep - em) / (2 * h), deul, rtol=1e-6)


# ------------------------------------------------------------------ pitch 90 deg


def test_plant_is_finite_at_pitch_90_deg(preset):
    P = params.pack(preset, params.ModelOptions())
    nh = preset.hover_rotor_speed
    x = state(euler=(0.3, math.pi / 2, -0.4), omega=(0.5, -0.2, 0.7), n=(nh,) * 4)
    dx = deriv(x, held(x), P)
    assert np.all(np.isfinite(dx))
    q = x[L.QW:L.QZ + 1]
    assert abs(q @ dx[L.QW:L.QZ + 1]) < 1e-14   # the kinematics keep |q| = 1
    # at 90 deg pitch body z lies in the horizontal plane, at heading phi - psi from south
    a = 4 * preset.k_f * nh ** 2 / preset.mass
    np.testing.assert_allclose(dx[L.VX:L.VZ + 1],
                               [-a * math.cos(0.7), -a * math.sin(-0.7), preset.g],
                               rtol=1e-9, atol=1e-9)


def test_rotation_through_90_deg_pitch_is_smooth():
    v = params.load_preset("paper1")
    P = params.pack(v, params.ModelOptions())
    qrate = 1.0
    theta0 = math.radians(80.0)
    x = state(euler=(0.0, theta0, 0.0), omega=(0.0, qrate, 0.0))   # principal axis spin
    dt, n = 1e-3, 400                                                # 80 -> 103 deg
    traj = integrate_open_loop(x, held(x), P, dt, n)
    assert np.all(np.isfinite(traj))
    np.testing.assert_allclose(np.linalg.norm(traj[:, L.QW:L.QZ + 1], axis=1), 1.0,
                               atol=1e-14)
    for k in range(0, n + 1, 20):
        np.testing.assert_allclose(rot(traj[k]), frames.rot_y(theta0 + qrate * k * dt),
                                   atol=1e-10)
    # the quaternion itself moves smoothly (no jump where the Euler split is singular)
    dq = np.diff(traj[:, L.QW:L.QZ + 1], axis=0)
    assert np.abs(dq).max() < 1e-3
    np.testing.assert_allclose(traj[:, L.WX:L.WZ + 1], [[0.0, qrate, 0.0]] * (n + 1),
                               atol=1e-12)


# ------------------------------------------------------------------ independent model


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _euler_R(phi, theta, psi):
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta),
                              math.sin(theta), math.cos(psi), math.sin(psi))
    return np.array([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                     [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
                     [-st, sf * ct, cf * ct]])


def conventional_model(R, v_world, omega, w2, v: params.VehicleParams, layout: str):
    """Paper 1 eq. 1 (corrected) in NED/FRD, written here independently:

        m dv/dt = m g e3 + R [0, 0, -T],   dR/dt = R S(Omega),
        J dOmega/dt = -Omega x J Omega + tau,

    with ``T, tau`` from each layout's own mixer typed in:
    ``paper1_plus`` eq. 10 ([U1..U4] = M w^2; tau = [d U2, -d U3, -U4] in FRD),
    ``tilt_plus`` rotor 1 front, 2 right, 3 back, 4 left, spins +,-,+,-.
    """
    Kp, Kd, d = v.k_f, v.k_m, v.arm_length
    if layout == "paper1_plus":
        M10 = np.array([[Kp, Kp, Kp, Kp], [-Kp, 0, Kp, 0], [0, -Kp, 0, Kp],
                        [Kd, -Kd, Kd, -Kd]])
        U = M10 @ w2
        T = U[0]
        tau = np.array([d * U[1], -d * U[2], -U[3]])
    else:
        T = Kp * w2.sum()
        tau = np.array([d * Kp * (w2[3] - w2[1]), d * Kp * (w2[0] - w2[2]),
                        Kd * (w2[0] - w2[1] + w2[2] - w2[3])])
    J = v.inertia
    dv = np.array([0.0, 0.0, v.g]) + R @ np.array([0.0, 0.0, -T]) / v.mass
    dR = R @ _skew(omega)
    domega = np.linalg.solve(J, -np.cross(omega, J @ omega) + tau)
    return v_world, dv, dR, domega


def _dR_from_quat(q, dq):
    """Exact time derivative of the rotation matrix of a unit quaternion."""
    w, x, y, z = q
    dw, dx, dy, dz = dq
    vq, dvq = np.array([x, y, z]), np.array([dx, dy, dz])
    return (2 * (w * dw - vq @ dvq) * np.eye(3) + 2 * (np.outer(dvq, vq) + np.outer(vq, dvq))
            + 2 * dw * _skew(vq) + 2 * w * _skew(dvq))


@pytest.mark.parametrize("name", ["paper1", "paper2"])
def test_zero_tilt_plant_equals_independent_conventional_model(name):
    v = params.load_preset(name)
    P = params.pack(v, params.ModelOptions(gyroscopic=False, rigid_coupling=True))
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(25):
        eul = rng.uniform(-1.2, 1.2, 3)
        omega = rng.uniform(-3.0, 3.0, 3)
        vel = rng.uniform(-5.0, 5.0, 3)
        n = rng.uniform(50.0, 400.0, 4)
        x = state(euler=eul, omega=omega, n=n, vel=vel)
        dx = deriv(x, held(x), P)
        R = _euler_R(*eul)
        dp, dv, dR, dw = conventional_model(R, vel, omega, n ** 2, v, v.layout)
        np.testing.assert_allclose(dx[L.PX:L.PZ + 1], dp, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dx[L.VX:L.VZ + 1], dv, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dx[L.WX:L.WZ + 1], dw, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(_dR_from_quat(x[L.QW:L.QZ + 1], dx[L.QW:L.QZ + 1]), dR,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(dx[L.ROTOR0:], 0.0)


def test_zero_tilt_trajectory_equals_independent_conventional_model():
    v = params.load_preset("paper1")
    P = params.pack(v, params.ModelOptions(gyroscopic=False, rigid_coupling=True))
    n = np.array([205.0, 195.0, 190.0, 210.0])
    x = state(euler=(0.2, -0.1, 0.4), omega=(0.5, -0.3, 0.8), n=n, vel=(1.0, 0.0, -0.5))
    dt, steps = 1e-3, 500
    lib = integrate_open_loop(x, held(x), P, dt, steps)[-1]
    # the independent model, integrated by its own RK4 on (p, v, R, Omega)
    s = [x[:3].copy(), x[3:6].copy(), _euler_R(0.2, -0.1, 0.4), x[L.WX:L.WZ + 1].copy()]

    def f(s):
        return conventional_model(s[2], s[1], s[3], n ** 2, v, "paper1_plus")

    for _ in range(steps):
        k1 = f(s)
        k2 = f([a + 0.5 * dt * b for a, b in zip(s, k1)])
        k3 = f([a + 0.5 * dt * b for a, b in zip(s, k2)])
        k4 = f([a + dt * b for a, b in zip(s, k3)])
        s = [a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
             for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
    np.testing.assert_allclose(lib[:3], s[0], atol=1e-10)
    np.testing.assert_allclose(lib[3:6], s[1], atol=1e-10)
    np.testing.assert_allclose(rot(lib), s[2], atol=1e-10)
    np.testing.assert_allclose(lib[L.WX:L.WZ + 1], s[3], atol=1e-10)


# ------------------------------------------------------------------ DC motor


@pytest.mark.parametrize("gain", [0.0, 0.05])
def test_dc_motor_rotor_speed_converges_to_command(gain):
    v = params.load_preset("paper1")
    P = params.pack(v, params.ModelOptions(rotor_model="dc_motor", motor_speed_gain=gain))
    nc = np.array([250.0, 180.0, 300.0, 120.0])
    x = state(n=(150.0, 200.0, 100.0, 150.0))
    u = np.concatenate([nc, np.zeros(4)])
    traj = integrate_open_loop(x, u, P, 1e-3, 3000)
    np.testing.assert_allclose(traj[-1, L.ROTOR0:L.ROTOR0 + 4], nc, atol=1e-6)
    # a first-order-like approach: monotone, no overshoot
    d = traj[:, L.ROTOR0:L.ROTOR0 + 4] - nc
    assert np.all(d * np.sign(d[0]) >= -1e-9)


def test_dc_motor_matches_paper1_eq13_at_a_sample_point():
    v = params.load_preset("paper1")
    m = v.motor
    kw = 0.05
    P = params.pack(v, params.ModelOptions(rotor_model="dc_motor", motor_speed_gain=kw))
    n = np.array([180.0, 220.0, 50.0, 390.0])
    nc = np.array([220.0, 180.0, 390.0, 50.0])
    x = state(n=n)
    dx = deriv(x, np.concatenate([nc, np.zeros(4)]), P)
    # steady-state inversion of eq. 13 plus the speed loop, limited to [0, V_max]
    V = np.clip((m.beta0 + m.beta1 * nc + m.beta2 * nc ** 2) / m.b + kw * (nc - n),
                0.0, m.voltage_max)
    eq13 = m.b * V - m.beta0 - m.beta1 * n - m.beta2 * n ** 2
    np.testing.assert_allclose(dx[L.ROTOR0:L.ROTOR0 + 4], eq13, rtol=1e-14)
    # rotor 3 saturates at V_max, rotor 4 at 0 V, rotors 1 and 2 do not
    assert V[2] == m.voltage_max and V[3] == 0.0
    assert np.all((V[:2] > 0.0) & (V[:2] < m.voltage_max))
    # at n = n_c the inversion holds the speed exactly
    x2 = state(n=nc)
    np.testing.assert_allclose(deriv(x2, held(x2), P)[L.ROTOR0:L.ROTOR0 + 4], 0.0,
                               atol=1e-10)


def test_first_order_rotor_model_time_constant():
    v = params.load_preset("paper2")
    P = params.pack(v, params.ModelOptions(rotor_model="first_order"))
    x = state(n=(100.0,) * 4)
    u = np.concatenate([[300.0] * 4, np.zeros(4)])
    dx = deriv(x, u, P)
    np.testing.assert_allclose(dx[L.ROTOR0:L.ROTOR0 + 4], 200.0 / v.rotor_tau)
