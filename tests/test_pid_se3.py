"""The cascaded PID (``rotorlab.control.pid``) and the geometric controller on SE(3)
(``rotorlab.control.se3``), each claim against a computation that does not go through the
code under test:

* PID: the yaw step of the inner loops against the closed form of their linear second-order
  axis; the closed loop's linearisation (``rotorlab.linearize_closed_loop``, the full
  plant with the compiled law) against per-axis matrices of the cascade written out here
  from the gains; the integrator held while the thrust saturates, and the recovery against
  the same run without anti-windup; the limits on the speed, tilt, thrust and rate
  setpoints against formulas of the gains; zero steady-state error under a +-15 % mass
  error on both vehicles;
* SE(3): the law at a sample state against the paper's equations written here in numpy
  (quaternions through scipy's scalar-last convention); the hover linearisation against
  the PD poles derived by hand; the recovery from 170 deg of roll with the paper's ``Psi``
  falling to below 1 deg;
* bad input, ``rotorlab design``, ``rotorlab compare`` and ``rotorlab bench --controller``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.control import pid, se3
from rotorlab.frames import euler_to_quat

from cli_call import call
from test_bad_input import assert_one_line
from test_linear import mismatch
from test_lqr_lqi import test_bad_conventional_config_exits_2_with_one_line as bad_run_exits_2

P1 = rl.load_preset("paper1")        # conventional
P2 = rl.load_preset("paper2")        # tilt-rotor


# ------------------------------------------------------------------ PID: linear loops

def rate_axis(c: rl.PIDConfig, i: int) -> np.ndarray:
    """``[angle, rate, I_w, z_w]`` of one body axis towards a zero angle: ``d rate/dt =
    kpr (kpa (0 - angle) - rate) + I_w - kdr (rate - z_w) / tau_w``, ``dI_w/dt = kir
    (kpa (0 - angle) - rate)``, ``dz_w/dt = (rate - z_w) / tau_w``."""
    kpa, kpr, kir, kdr = c.kp_attitude[i], c.kp_rate[i], c.ki_rate[i], c.kd_rate[i]
    tw = c.derivative_tau[1]
    return np.array([[0.0, 1.0, 0.0, 0.0],
                     [-kpr * kpa, -kpr - kdr / tw, 1.0, kdr / tw],
                     [-kir * kpa, -kir, 0.0, 0.0],
                     [0.0, 1.0 / tw, 0.0, -1.0 / tw]])


def translation_axis(c: rl.PIDConfig, j: int) -> tuple[np.ndarray, np.ndarray]:
    """``[p, v, I_v, z_v]`` of one world axis (``j``: 0 horizontal, 1 vertical) towards
    ``p = 0``, with ``dv/dt = a_sp``: the 4x4 matrix and the row of ``a_sp``."""
    kpp, kpv, kiv, kdv = (c.kp_position[j], c.kp_velocity[j], c.ki_velocity[j],
                          c.kd_velocity[j])
    tv = c.derivative_tau[0]
    a_sp = np.array([-kpv * kpp, -kpv - kdv / tv, 1.0, kdv / tv])
    A = np.array([[0.0, 1.0, 0.0, 0.0], a_sp, [-kiv * kpp, -kiv, 0.0, 0.0],
                  [0.0, 1.0 / tv, 0.0, -1.0 / tv]])
    return A, a_sp


def hand_poles(c: rl.PIDConfig, v: rl.VehicleParams) -> np.ndarray:
    """The cascade's poles about hover, from per-axis matrices built from the gains."""
    blocks = []
    if v.tilt_max > 0.0:        # the allocation makes the force and the moment exactly
        blocks += [translation_axis(c, j)[0] for j in (0, 0, 1)]
        blocks += [rate_axis(c, i) for i in range(3)]
    else:
        for i, sign in ((1, -1.0), (0, 1.0)):   # x: pitch, ddx = -g theta; y: roll
            At, a_sp = translation_axis(c, 0)
            Ar = rate_axis(c, i)
            A = np.zeros((8, 8))
            A[:4, :4] = At
            A[1] = 0.0
            A[1, 4] = sign * v.g                # dv/dt = -+ g angle
            A[4:, 4:] = Ar
            angle_sp = sign * a_sp / v.g        # theta_sp = -a_x / g, phi_sp = a_y / g
            kpa, kpr, kir = c.kp_attitude[i], c.kp_rate[i], c.ki_rate[i]
            A[5, :4] += kpr * kpa * angle_sp
            A[6, :4] += kir * kpa * angle_sp
            blocks.append(A)
        blocks += [translation_axis(c, 1)[0], rate_axis(c, 2)]
    return np.concatenate([np.linalg.eigvals(A) for A in blocks])


LIN = [("conventional", P1, (1.0, -2.0, -3.0), (0.0, 0.0, 30.0)),
       ("tilt", P2, (1.0, -2.0, -3.0), (0.0, 0.0, 20.0))]
"""Level poses: at a tilted one the tilt-rotor's rotors tilt to keep the force level, their
angular momenta no longer cancel, and the gyroscopic term couples the axes."""


@pytest.mark.parametrize("name, v, pos, att", LIN, ids=[c[0] for c in LIN])
def test_pid_linearisation_poles_are_the_cascade_built_from_its_gains(name, v, pos, att):
    config = rl.PIDConfig()
    sc = rl.Scenario(vehicle=v, controller=config, control_rate=1000.0,
                     reference=rl.Setpoint(position=pos,
                                           attitude=tuple(map(math.radians, att))))
    lm = rl.linearize_closed_loop(sc)
    assert len(lm.state_names) == 12 + 12
    assert lm.state_names[12:15] == ("i_vx", "i_vy", "i_vz")
    want = hand_poles(config, v)
    assert mismatch(lm.poles(), want) <= 1e-5 * np.abs(want).max()
    # rotorlab design reports the same poles, axis by axis
    got = np.concatenate(list(pid.design(config, sc)["closed_loop_poles"].values()))
    assert mismatch(got, want) <= 1e-9 * np.abs(want).max()


def test_pid_yaw_step_is_the_closed_form_of_its_inner_loops():
    """Attitude P and rate P on yaw (no rate integral or derivative): ``psi'' + kpr psi' +
    kpr kpa psi = kpr kpa psi_d``, overdamped with the gains here; the flight's yaw
    follows ``psi_d (1 - (p2 e^(p1 t) - p1 e^(p2 t)) / (p2 - p1))``."""
    kpa, kpr = 2.8, 12.0
    config = rl.PIDConfig(kp_attitude=(6.5, 6.5, kpa), kp_rate=(25.0, 25.0, kpr),
                          ki_rate=(5.0, 5.0, 0.0), kd_rate=(0.02, 0.02, 0.0))
    step = math.radians(5.0)
    sc = rl.Scenario(vehicle=P1, controller=config, duration=2.0,
                     reference=rl.Setpoint(position=(0.0, 0.0, -1.0), attitude=(0, 0, step)),
                     initial=rl.Initial(position=(0.0, 0.0, -1.0)))
    res = rl.simulate(sc)
    assert res.ok
    p1, p2 = np.roots([1.0, kpr, kpr * kpa])
    assert np.isreal(p1) and np.isreal(p2)
    p1, p2 = p1.real, p2.real
    t = res.t
    want = step * (1.0 - (p2 * np.exp(p1 * t) - p1 * np.exp(p2 * t)) / (p2 - p1))
    # the law's error is 2 sin(e / 2), not e: 0.03 % at 5 deg; the hold of 1 ms is less
    assert np.abs(res.euler[:, 2] - want).max() < 2e-3 * step
    assert np.abs(res.position - (0.0, 0.0, -1.0)).max() < 1e-6


# ------------------------------------------------------------------ PID: limits, windup

def _law(v: rl.VehicleParams, config: rl.PIDConfig, x: np.ndarray,
         r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sc = rl.Scenario(vehicle=v, controller=config, reference=rl.Setpoint())
    u, aux, s = np.empty(L.NU), np.empty(L.NAUX), np.zeros(L.NCS)
    pid.pid_control(x, r, sc.params, sc.controller_vector(), s, u, aux)
    return u, aux, s


@pytest.mark.parametrize("v", [P1, P2], ids=["conventional", "tilt"])
def test_pid_output_limits_are_the_configured_ones(v):
    config = rl.PIDConfig()
    x = rl.Scenario(vehicle=v, controller=config, reference=rl.Setpoint()).x0
    # 100 m below the target: the vertical speed setpoint is held at velocity_max[1]
    r = np.zeros(L.NR)
    r[L.R_POS0 + 2] = -100.0
    _, aux, _ = _law(v, config, x, r)
    assert aux[0] == pytest.approx(v.mass * (v.g + config.kp_velocity[1]
                                             * config.velocity_max[1]), rel=1e-12)
    # 100 m north and east: the speed setpoint at velocity_max[0], the force at max_tilt
    r = np.zeros(L.NR)
    r[L.R_POS0:L.R_POS0 + 2] = 100.0
    _, aux, _ = _law(v, config, x, r)
    assert aux[5] == pytest.approx(config.velocity_max[0], rel=1e-12)
    assert aux[4] == pytest.approx(config.max_tilt, rel=1e-12)
    # 60 m above the target: the thrust at the least of thrust_range (up the body)
    r = np.zeros(L.NR)
    r[L.R_POS0 + 2] = 60.0
    _, aux, _ = _law(v, config, x, r)
    t_max = 4.0 * v.k_f * v.rotor_speed_max ** 2
    assert aux[0] == pytest.approx(config.thrust_range[0] * t_max, rel=1e-12)
    # a yaw error of 90 deg: the rate setpoint at rate_max, Mz = Izz kpr rate_max
    r = np.zeros(L.NR)
    r[L.R_ATT0 + 2] = math.pi / 2
    assert config.kp_attitude[2] * 2 * math.sin(math.pi / 4) > config.rate_max[2]
    _, aux, _ = _law(v, config, x, r)
    assert aux[3] == pytest.approx(v.izz * config.kp_rate[2] * config.rate_max[2], rel=1e-12)


def _pushed(anti_windup: bool) -> rl.SimResult:
    """Hover at 5 m, pushed down by 15 N for 1 s from t = 1 s: more than the thrust range
    can hold (0.9 of 19.1 N against 4.8 N of weight and the push)."""
    push = rl.ScheduledWrench(force=(0.0, 0.0, 15.0), t_start=1.0, t_end=2.0)
    sc = rl.Scenario(vehicle=P1, controller=rl.PIDConfig(anti_windup=anti_windup),
                     reference=rl.Setpoint(position=(0.0, 0.0, -5.0)), duration=12.0,
                     initial=rl.Initial(position=(0.0, 0.0, -5.0)), disturbances=(push,))
    return rl.simulate(sc)


def test_pid_anti_windup_holds_the_integrator_while_saturated_and_recovers_sooner():
    config = rl.PIDConfig()
    runs = {aw: _pushed(aw) for aw in (True, False)}
    for res in runs.values():
        assert res.ok
    t = runs[True].t
    push = (t >= 1.0) & (t < 2.0)
    thrust = runs[True].diagnostic("thrust_cmd")
    t_max = config.thrust_range[1] * 4.0 * P1.k_f * P1.rotor_speed_max ** 2
    # the thrust climbs to the top of its range within 0.4 s of the push and stays there
    assert np.all(np.isclose(thrust[(t >= 1.4) & (t < 2.0)], t_max))
    iz = {aw: r.diagnostic("i_vz") for aw, r in runs.items()}
    assert np.abs(iz[True]).max() <= config.velocity_integral_limit[1]
    # saturated, the integral stands still with anti-windup and runs on without
    sat = (t >= 1.4) & (t < 2.0)
    assert np.ptp(iz[True][sat]) < 1e-12
    assert np.ptp(iz[False][sat]) > 5.0
    after = t >= 2.0

    def overshoot(res: rl.SimResult) -> float:      # above the target (z < -5), m
        return float(max(0.0, -5.0 - res.position[after, 2].min()))

    def settled(res: rl.SimResult) -> float:        # last time 5 cm away, s
        off = np.abs(res.position[:, 2] + 5.0) > 0.05
        return float(t[np.nonzero(off)[0][-1]])

    assert overshoot(runs[True]) < 0.5 * overshoot(runs[False])
    assert settled(runs[True]) < settled(runs[False]) - 0.5
    assert abs(runs[True].position[-1, 2] + 5.0) < 1e-3


@pytest.mark.parametrize("v", [P1, P2], ids=["conventional", "tilt"])
def test_pid_integral_action_removes_a_mass_error(v):
    ref = rl.Setpoint(position=(0.0, 0.0, -1.0))
    sc = rl.Scenario(vehicle=v, controller=rl.PIDConfig(), reference=ref, duration=15.0,
                     initial=rl.Initial(position=(0.0, 0.0, -1.0)))
    dm = np.array([-0.15, -0.05, 0.05, 0.15])
    P = np.tile(sc.params, (len(dm), 1))
    P[:, L.P_MASS] = v.mass * (1.0 + dm)
    res = rl.simulate_batch(sc, params=P)
    assert res.ok.all()
    err = res.final_state[:, :3] - np.array(ref.position)
    assert np.abs(err).max() < 1e-3, err
    # without the integrals the vehicle settles where the P loops ask for the weight the
    # nominal model misses: kpv kpp (z_d - z) = -g dm
    no_i = rl.simulate_batch(sc.with_values(**{"controller.ki_velocity": [0.0, 0.0]}),
                             params=P)
    c = rl.PIDConfig()
    want = dm * v.g / (c.kp_velocity[1] * c.kp_position[1])
    np.testing.assert_allclose(no_i.final_state[:, 2] + 1.0, want, rtol=0.02)


# ------------------------------------------------------------------ SE(3)

def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def paper_law(x: np.ndarray, v: np.ndarray, q_wxyz: np.ndarray, Omega: np.ndarray,
              xd: np.ndarray, vd: np.ndarray, ad: np.ndarray, psi_d: float, m: float,
              g: float, J: np.ndarray, kx: float, kv: float, kR: float,
              kW: float) -> tuple[float, np.ndarray, float]:
    """Lee, Leok, McClamroch 2010, the law and its desired attitude with Omega_d = 0, in
    the paper's frames:
    ``e3`` down, ``R`` body to inertial, thrust ``-f R e3``. rotorlab's world NED and body
    FRD are those frames, so the map from rotorlab's vectors to the paper's is the
    identity ``D``; rotorlab's quaternion is scalar first, scipy's scalar last."""
    from scipy.spatial.transform import Rotation

    D = np.eye(3)                                   # NED / FRD -> the paper's axes
    x, v, xd, vd, ad = D @ x, D @ v, D @ xd, D @ vd, D @ ad
    R = D @ Rotation.from_quat(np.roll(q_wxyz, -1)).as_matrix() @ D.T
    Omega = D @ Omega
    e3 = np.array([0.0, 0.0, 1.0])
    ex, ev = x - xd, v - vd
    A = -kx * ex - kv * ev - m * g * e3 + m * ad
    f = -A @ (R @ e3)
    b3d = -A / np.linalg.norm(A)
    b1d = np.array([math.cos(psi_d), math.sin(psi_d), 0.0])
    b2d = np.cross(b3d, b1d)
    b2d /= np.linalg.norm(b2d)
    Rd = np.column_stack([np.cross(b2d, b3d), b2d, b3d])
    eR = 0.5 * _vee(Rd.T @ R - R.T @ Rd)
    M = -kR * eR - kW * Omega + np.cross(Omega, J @ Omega)
    Psi = 0.5 * np.trace(np.eye(3) - Rd.T @ R)
    return f, D.T @ M, Psi


def test_se3_law_at_a_sample_state_is_the_papers_equations():
    rng = np.random.default_rng(11)
    config = rl.SE3Config()
    sc = rl.Scenario(vehicle=P1, controller=config, reference=rl.Setpoint())
    C = sc.controller_vector()
    J = np.diag([P1.ixx, P1.iyy, P1.izz])
    kx, kv, kR, kW = (config.k_x * P1.mass, config.k_v * P1.mass,
                      config.k_r * P1.ixx, config.k_omega * P1.ixx)    # ixx: the least
    for _ in range(5):
        x = sc.x0.copy()
        x[L.PX:L.PX + 3] = rng.uniform(-0.3, 0.3, 3)
        x[L.VX:L.VX + 3] = rng.uniform(-0.3, 0.3, 3)
        yaw = rng.uniform(-3.0, 3.0)           # any heading, the reference's close to it
        q = euler_to_quat(*rng.uniform(-0.12, 0.12, 2), yaw)
        x[L.QW:L.QZ + 1] = 1.7 * q                 # any norm
        # small yaw errors: this vehicle's drag torques give little yaw moment, and a rotor
        # stopped by the mixer would not make the law's moment
        x[L.WX:L.WX + 3] = rng.uniform(-0.4, 0.4, 3) * (1.0, 1.0, 0.05)
        r = np.zeros(L.NR)
        r[L.R_POS0:L.R_POS0 + 3] = rng.uniform(-0.5, 0.5, 3)
        r[L.R_VEL0:L.R_VEL0 + 3] = rng.uniform(-0.3, 0.3, 3)
        r[L.R_ACC0:L.R_ACC0 + 3] = rng.uniform(-0.5, 0.5, 3)
        r[L.R_ATT0 + 2] = yaw + rng.uniform(-0.01, 0.01)
        u, aux = np.empty(L.NU), np.empty(L.NAUX)
        se3.se3_control(x, r, sc.params, C, u, aux)
        f, M, Psi = paper_law(x[L.PX:L.PX + 3], x[L.VX:L.VX + 3], q, x[L.WX:L.WX + 3],
                              r[L.R_POS0:L.R_POS0 + 3], r[L.R_VEL0:L.R_VEL0 + 3],
                              r[L.R_ACC0:L.R_ACC0 + 3], r[L.R_ATT0 + 2], P1.mass, P1.g, J,
                              kx, kv, kR, kW)
        assert aux[0] == pytest.approx(f, rel=1e-12)
        np.testing.assert_allclose(aux[1:4], M, rtol=1e-10, atol=1e-14)
        assert aux[4] == pytest.approx(Psi, rel=1e-10, abs=1e-15)
        # and through this vehicle's mixer: [f, M] = mixer n^2
        mixer = rl.conventional_mixer(sc.params)
        assert int(aux[7]) == 0
        np.testing.assert_allclose(mixer @ u[:4] ** 2, np.concatenate([[f], M]),
                                   rtol=1e-9, atol=1e-12)


def test_se3_hover_linearisation_has_the_hand_derived_pd_poles():
    config = rl.SE3Config()
    sc = rl.Scenario(vehicle=P1, controller=config, control_rate=1000.0,
                     reference=rl.Setpoint(position=(1.0, 2.0, -3.0)))
    lm = rl.linearize_closed_loop(sc)
    m, g = P1.mass, P1.g
    kx, kv, kR, kW = (config.k_x * m, config.k_v * m, config.k_r * P1.ixx,
                      config.k_omega * P1.ixx)
    blocks = [np.array([[0.0, 1.0], [-kx / m, -kv / m]]),                     # z
              np.array([[0.0, 1.0], [-kR / P1.izz, -kW / P1.izz]])]           # yaw
    for J, sign in ((P1.iyy, -1.0), (P1.ixx, 1.0)):
        # [p, v, angle, rate]: dv/dt = -+ g angle, angle_d = -+ (kx p + kv v) / (m g)...
        # x: theta_d = (kx e_x + kv e_v) / (m g); y: phi_d = -(kx e_y + kv e_v) / (m g)
        A = np.zeros((4, 4))
        A[0, 1] = A[2, 3] = 1.0
        A[1, 2] = sign * g
        A[3] = [-sign * kR * kx / (m * g) / J, -sign * kR * kv / (m * g) / J, -kR / J,
                -kW / J]
        blocks.append(A)
    want = np.concatenate([np.linalg.eigvals(A) for A in blocks])
    assert all(w.real < 0 for w in want)
    assert mismatch(lm.poles(), want) <= 1e-5 * np.abs(want).max()
    got = np.concatenate(list(se3.hover_poles(config, P1).values()))
    assert mismatch(got, want) <= 1e-8 * np.abs(want).max()


def _attitude_error_deg(psi: np.ndarray) -> np.ndarray:
    """The angle of ``R_d^T R`` from the paper's ``Psi = 1 - cos(angle)``, deg."""
    return np.degrees(np.arccos(np.clip(1.0 - psi, -1.0, 1.0)))


def test_se3_recovers_from_170_deg_of_roll():
    sc = rl.load_scenario("se3-recovery")
    assert sc.initial.attitude[0] == pytest.approx(math.radians(170.0))
    res = rl.simulate(sc)
    assert res.ok, res.status           # no crash: the ground is at limits.ground_z_m
    assert sc.limits.ground_z_m == 0.0 and res.position[:, 2].max() < 0.0
    psi = res.diagnostic("Psi")
    assert psi[0] == pytest.approx(1.0 - math.cos(math.radians(170.0)), rel=1e-6)
    angle = _attitude_error_deg(psi)
    t = res.t
    first = t[np.argmax(angle < 1.0)]
    assert 0.0 < first < 2.0
    assert angle[t >= sc.duration - 1.0].max() < 1.0
    # the error falls from the start to below 1 deg, a quarter second at a time; in position
    # mode R_d turns with the position loop as the vehicle falls, and Psi rose by 1.3e-4 in
    # the first samples (the attitude mode's test below holds R_d and shows no rise)
    assert psi.max() <= psi[0] + 1e-3
    ends = [psi[(t >= k) & (t < k + 0.25)].max() for k in np.arange(0.0, first, 0.25)]
    assert len(ends) >= 2 and all(b < a for a, b in zip(ends, ends[1:]))
    assert np.linalg.norm(res.position[-1] - res.position_ref[-1]) < 0.05


def test_se3_attitude_mode_lyapunov_function_never_grows_from_170_deg():
    """With ``R_d`` held (attitude mode, a constant reference) the paper's argument gives
    ``dW/dt = -k_Omega |Omega|^2`` for ``W = k_R Psi + Omega . J Omega / 2``: the flight's
    ``W`` never grows (to rounding), and ``Psi`` goes to zero."""
    sc = rl.load_scenario("se3-recovery")
    config = rl.SE3Config(mode="attitude")
    res = rl.simulate(sc.with_values(**{"controller.mode": "attitude"}))
    assert res.ok
    assert not np.any(res.diagnostic("alloc_flags"))        # the moments were made
    J = np.array([P1.ixx, P1.iyy, P1.izz])
    w = res.x[:, L.WX:L.WX + 3]
    W = config.k_r * P1.ixx * res.diagnostic("Psi") + 0.5 * (J * w * w).sum(axis=1)
    assert np.diff(W).max() <= 1e-12 * W[0]
    assert W[-1] < 1e-9 * W[0]
    assert _attitude_error_deg(res.diagnostic("Psi"))[-1] < 1e-3


def test_se3_with_the_papers_gains_flips_on_the_waypoint_step():
    """Why the defaults are not the paper's (``rotorlab.control.se3``): its gains, scaled
    to paper 1's vehicle, leave the attitude loop no faster than the position loop."""
    sc = rl.load_scenario("se3-waypoint")
    paper = sc.with_values(**{f"controller.{k}": v for k, v in se3.PAPER_GAINS.items()})
    assert rl.simulate(paper).status == rl.Status.FLIP
    assert rl.simulate(sc).ok


# ------------------------------------------------------------------ bad input, CLI

@pytest.mark.parametrize("name, setting, key", [
    ("pid-waypoint", "controller.kp_rate=[-1,1,1]", "controller.kp_rate"),
    ("pid-waypoint", "controller.ki_velocity=[0.4,-2]", "controller.ki_velocity"),
    ("pid-waypoint", "controller.thrust_range=[0.9,0.1]", "controller.thrust_range"),
    ("pid-waypoint", "controller.max_tilt_deg=95", "controller.max_tilt"),
    ("pid-waypoint", "controller.kp_nope=1", "kp_nope"),
    ("se3-waypoint", "controller.k_r=-3", "controller.k_r"),
    ("se3-waypoint", "controller.mode=\"upside\"", "controller.mode"),
    ("se3-waypoint", "controller.k_nope=1", "k_nope"),
])
def test_bad_settings_exit_2_with_one_line(capsys, tmp_path, name, setting, key):
    # the LQI's check: exit 2, one line naming the key, no output folder
    bad_run_exits_2(capsys, tmp_path, name, setting, key)


@pytest.mark.parametrize("kw, key", [(dict(kp_position=(-1.0, 1.0)), "kp_position"),
                                     (dict(thrust_range=(0.0, 0.5)), "thrust_range"),
                                     (dict(anti_windup=1), "anti_windup")])
def test_bad_pid_config_from_python_is_the_same_config_error(kw, key):
    with pytest.raises(rl.ConfigError) as e:
        rl.PIDConfig(**kw)
    assert "\n" not in str(e.value) and key in str(e.value)


def test_se3_on_the_tilt_rotor_and_a_weak_thrust_range_are_refused(capsys, tmp_path):
    with pytest.raises(rl.ConfigError) as e:
        rl.simulate(P2, rl.SE3Config(), rl.Setpoint(), duration=0.1)
    assert "se3" in str(e.value) and "tilt-rotor" in str(e.value)
    rc, _, err = call(capsys, "run", "pid-waypoint", "--set",
                      "controller.thrust_range=[0.1,0.2]", "--duration", "0.1",
                      "--out", str(tmp_path / "out"), "--no-plots")
    assert rc == 2
    assert_one_line(err, "thrust_range", "weight")


@pytest.mark.parametrize("name", ["pid-waypoint", "tilt-pid-stabilize", "se3-waypoint"])
def test_design_gives_the_gains_poles_and_operating_point(capsys, name):
    rc, out, err = call(capsys, "design", name, "--json")
    assert rc == 0, err
    d = json.loads(out)
    sc = rl.load_scenario(name)
    # the design's poles are about level hover (the tilt-rotor's tilted pose couples its
    # axes through the rotors' angular momentum: see LIN)
    lm = rl.linearize_closed_loop(sc.with_values(**{"reference.attitude_deg": [0, 0, 20]}))
    poles = [complex(*p) for k in d["closed_loop_poles"] for p in d["closed_loop_poles"][k]]
    assert mismatch(lm.poles(), poles) <= 1e-5 * max(abs(p) for p in poles)
    assert d["operating_point"]["hover_thrust_n"] == pytest.approx(sc.vehicle.mass
                                                                   * sc.vehicle.g)
    rc, text, err = call(capsys, "design", name)
    assert rc == 0 and err == ""
    assert "closed-loop poles" in text


def test_compare_flies_the_new_controllers_and_skips_se3_on_the_tilt_rotor():
    names = "lqr,lqi,pid,smc,se3"
    conv = rl.compare(rl.load_scenario("smc-waypoint").with_values(duration=1.0), names)
    assert set(conv.rows) == {"lqr", "lqi", "pid", "smc", "se3"} and not conv.skipped
    tilt = rl.compare(rl.load_scenario("tilt-stabilize").with_values(duration=1.0), names)
    assert set(tilt.rows) == {"lqr", "lqi", "pid", "smc"}
    assert "conventional" in tilt.skipped["se3"] and "tilt_rotor" in tilt.skipped["se3"]
    # pid and se3 fly with their built-in scenarios' settings
    assert tilt.runs["pid"].ok and conv.runs["se3"].ok and conv.runs["pid"].ok


def test_compare_from_the_command_line_names_why_se3_is_skipped(capsys, tmp_path):
    out = tmp_path / "cmp"
    rc, so, err = call(capsys, "compare", "tilt-stabilize", "--duration", "0.5",
                       "--controllers", "lqr,pid,se3", "--out", str(out))
    assert rc == 0, err
    text = (out / "comparison.md").read_text()
    assert "| pid | ok |" in text and "skipped se3: flies conventional vehicles" in text


@pytest.mark.parametrize("name, kinds", [("pid", ("tilt", "conventional")),
                                         ("se3", ("conventional",))])
def test_bench_controller_reports_the_new_controllers(capsys, monkeypatch, name, kinds):
    from rotorlab import bench

    monkeypatch.setattr(bench, "BATCHES", (64,))
    monkeypatch.setattr(bench, "STEPS", {True: {64: (20, 3)}, False: {64: (20, 3)}})
    rc, out, err = call(capsys, "bench", "--controller", name, "--quick", "--json")
    assert rc == 0, err
    res = json.loads(out)
    assert res["controller"] == name
    assert [k for k in ("tilt", "conventional") if k in res] == list(kinds)
    for kind in kinds:
        r = res[kind]
        assert r["ok"] == 64
        assert r["ratio_to_numpy"] == pytest.approx(
            r["batch_vehicle_steps_per_s"] / r["numpy_batch_vehicle_steps_per_s"])


# ------------------------------------------------------------------ the numpy baseline

def _random_state(rng: np.random.Generator, sc: rl.Scenario,
                  tilt: float) -> tuple[np.ndarray, np.ndarray]:
    """A state off its reference (positions within 3 m, speeds 2 m/s, Euler angles within
    ``tilt`` rad, rates 1.5 rad/s) and a setpoint reference with a yaw."""
    x = sc.x0.copy()
    x[L.PX:L.PX + 3] = rng.uniform(-3.0, 3.0, 3)
    x[L.VX:L.VX + 3] = rng.uniform(-2.0, 2.0, 3)
    x[L.QW:L.QZ + 1] = euler_to_quat(*rng.uniform(-tilt, tilt, 3))
    x[L.WX:L.WX + 3] = rng.uniform(-1.5, 1.5, 3)
    r = np.zeros(L.NR)
    r[L.R_POS0:L.R_POS0 + 3] = rng.uniform(-3.0, 3.0, 3)
    r[L.R_ATT0:L.R_ATT0 + 3] = rng.uniform(-0.3, 0.3, 3)
    r[L.R_ATT0 + 2] = rng.uniform(-3.0, 3.0)
    return x, r


@pytest.mark.parametrize("v", [P1, P2], ids=["conventional", "tilt"])
def test_numpy_baseline_pid_is_the_compiled_law(v):
    """``rotorlab bench --controller pid`` times the numpy baseline's PID against the
    compiled one: the two are the same law (command and state update) at random states."""
    from rotorlab.bench import numpy_baseline as nb

    rng = np.random.default_rng(5)
    config = rl.PIDConfig(thrust_range=(0.1, 0.6))
    sc = rl.Scenario(vehicle=v, controller=config, reference=rl.Setpoint(), control_rate=500.0)
    C = sc.controller_vector()
    params = nb.pid_setup(sc.params, config, 1.0 / 500.0)
    for _ in range(6):
        x, r = _random_state(rng, sc, 0.5)
        s0 = rng.uniform(-0.5, 0.5, L.NCS)
        s0[12:] = 0.0
        s, u, aux = s0.copy(), np.empty(L.NU), np.empty(L.NAUX)
        pid.pid_control(x, r, sc.params, C, s, u, aux)
        S = s0[None, :12].copy()
        pl = nb.Plant(sc.params, 1)
        U, flags = nb._pid(x[None], r[None], pl, pl, params, S)
        np.testing.assert_allclose(U[0], u, rtol=1e-9, atol=1e-9)
        assert int(flags[0]) == int(aux[7])
        np.testing.assert_allclose(S[0], s[:12], rtol=1e-9, atol=1e-12)


def test_numpy_baseline_se3_is_the_compiled_law():
    from rotorlab.bench import numpy_baseline as nb

    rng = np.random.default_rng(6)
    config = rl.SE3Config()
    sc = rl.Scenario(vehicle=P1, controller=config, reference=rl.Setpoint())
    C = sc.controller_vector()
    kw = nb.se3_setup(sc.params, config)
    pl = nb.Plant(sc.params, 1)
    for _ in range(6):
        x, r = _random_state(rng, sc, 2.0)
        u, aux = np.empty(L.NU), np.empty(L.NAUX)
        se3.se3_control(x, r, sc.params, C, u, aux)
        U, flags = nb._se3(x[None], r[None], pl, pl, kw["gains"], kw["thrust"], kw["M_inv"])
        np.testing.assert_allclose(U[0], u, rtol=1e-9, atol=1e-9)
        assert int(flags[0]) == int(aux[7])
