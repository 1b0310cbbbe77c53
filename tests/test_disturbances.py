"""The scheduled external wrench: exact where the motion has a closed form (a hovering
vehicle pushed through its centre of mass), the linear closed-loop response under LQR to
first order, per vehicle in a batch, from TOML and from Python, and nothing at all when off."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.errors import ConfigError

PAPER2 = rl.load_preset("paper2-izz0571")
HOVER = rl.OpenLoop(rotor_speed=(PAPER2.hover_rotor_speed,) * 4)


def _hover_run(wrench, attitude=(0.0, 0.0, 0.0), duration=1.0):
    return rl.simulate(PAPER2, HOVER, rl.Setpoint(), duration=duration, dt=1e-3,
                       initial=rl.Initial(attitude=attitude), disturbances=(wrench,),
                       output=rl.Output(sample_period=1e-3))


def test_a_world_force_on_a_hovering_vehicle_gives_the_closed_form_motion():
    F, t0, t1 = np.array([0.6, -0.3, 0.2]), 0.2, 0.5
    res = _hover_run(rl.ScheduledWrench(force=tuple(F), t_start=t0, t_end=t1))
    t = res.t
    # v = F/m (t - t0) in the window, then constant; x its integral (RK4 is exact for these)
    tau = np.clip(t - t0, 0.0, t1 - t0)
    v = np.outer(tau, F / PAPER2.mass)
    x = np.outer(0.5 * tau ** 2, F / PAPER2.mass) + np.outer(np.maximum(t - t1, 0.0),
                                                               F / PAPER2.mass * (t1 - t0))
    np.testing.assert_allclose(res.velocity, v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.position, x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.euler, 0.0, atol=1e-12)   # no torque: level (to rounding)


def test_a_body_force_turns_with_the_vehicle_and_a_world_force_does_not():
    yaw = (0.0, 0.0, math.pi / 2)
    push = dict(force=(1.0, 0.0, 0.0), t_start=0.0, t_end=0.5)
    body = _hover_run(rl.ScheduledWrench(frame="body", **push), yaw, 0.5)
    world = _hover_run(rl.ScheduledWrench(frame="world", **push), yaw, 0.5)
    dv = 0.5 / PAPER2.mass
    np.testing.assert_allclose(body.velocity[-1], (0.0, dv, 0.0), atol=1e-12)  # body x = east
    np.testing.assert_allclose(world.velocity[-1], (dv, 0.0, 0.0), atol=1e-12)


def test_a_yaw_torque_spins_the_vehicle_up_at_m_over_izz():
    M = 0.02
    res = _hover_run(rl.ScheduledWrench(torque=(0.0, 0.0, M), frame="body", t_end=0.4),
                     duration=0.6)
    r = res.body_rates[:, 2]
    want = M / PAPER2.izz * np.minimum(res.t, 0.4)
    np.testing.assert_allclose(r, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.position, 0.0, atol=1e-12)


def test_a_force_pulse_under_lqr_moves_the_vehicle_as_the_linear_closed_loop_predicts():
    F, t0, t1 = 0.2, 1.0, 1.5
    cfg = rl.LQRConfig()
    res = rl.simulate(PAPER2, cfg, rl.Setpoint(), duration=4.0, dt=1e-3,
                      disturbances=(rl.ScheduledWrench(force=(F, 0.0, 0.0), t_start=t0,
                                                       t_end=t1),),
                      output=rl.Output(sample_period=1e-3))
    assert res.ok
    # x axis of eq. 18 closed by K_p: d/dt [e, de] = (A - B K) [e, de] + B F(t)
    Kp, _ = cfg.gains(PAPER2.mass, PAPER2.ixx, PAPER2.iyy, PAPER2.izz)
    A = np.array([[0.0, 1.0], [0.0, 0.0]]) - np.array([[0.0], [1.0 / PAPER2.mass]]) @ Kp[0:1, 0:2]
    B = np.array([0.0, 1.0 / PAPER2.mass])
    dt = 1e-3
    Ad = scipy.linalg.expm(A * dt)
    Bd = np.linalg.solve(A, (Ad - np.eye(2)) @ B)
    z = np.zeros(2)
    want = []
    for t in res.t:
        want.append(z[0])
        z = Ad @ z + Bd * (F if t0 <= t < t1 else 0.0)
    want = np.array(want)
    peak = np.abs(want).max()
    assert peak > 5e-3                                  # the pulse moves it measurably
    err = np.abs(res.position[:, 0] - want).max()
    assert err < 0.02 * peak, (err, peak)               # first order: a 2 % residual
    assert np.abs(res.position[:, 1:]).max() < 0.02 * peak


def test_each_vehicle_of_a_batch_gets_its_own_wrench_and_no_wrench_changes_nothing():
    sc = rl.Scenario(vehicle=PAPER2, controller=HOVER, reference=rl.Setpoint(), duration=0.3)
    D = np.stack([rl.pack_disturbances([rl.ScheduledWrench(force=(f, 0.0, 0.0), t_end=0.2)])
                  for f in (0.0, 0.5, 1.0)])
    out = rl.simulate_batch(sc, disturbances=D, record="full")
    vx = out.final_state[:, L.VX]
    np.testing.assert_allclose(vx, np.array([0.0, 0.5, 1.0]) * 0.2 / PAPER2.mass, atol=1e-12)
    # an all-zero wrench vector (no disturbance) is bit-identical to the run without one
    plain = rl.simulate(sc)
    np.testing.assert_array_equal(out.x[0], plain.x)


def test_the_wrench_from_a_scenario_file_round_trips_and_runs(tmp_path, capsys):
    from rotorlab import cli

    scen = tmp_path / "gust.toml"
    scen.write_text('base = "tilt-stabilize"\nname = "gust"\nduration = 2.0\n'
                    '[[disturbances]]\ntype = "wrench"\nforce = [0.0, 2.0, 0.0]\n'
                    't_start = 0.5\nt_end = 1.0\n')
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(scen), "--out", str(a), "--no-plots"]) == 0
    assert cli.main(["run", str(a / "scenario.toml"), "--out", str(b), "--no-plots"]) == 0
    capsys.readouterr()
    assert (a / "trajectory.csv").read_bytes() == (b / "trajectory.csv").read_bytes()
    assert "[[disturbances]]" in (a / "scenario.toml").read_text()
    base = tmp_path / "c"
    assert cli.main(["run", "tilt-stabilize", "--duration", "2", "--out", str(base),
                     "--no-plots"]) == 0
    capsys.readouterr()
    assert (a / "trajectory.csv").read_bytes() != (base / "trajectory.csv").read_bytes()


@pytest.mark.parametrize("kwargs, key", [
    (dict(frame="north"), "frame"),
    (dict(force=(1.0, 2.0)), "force"),
    (dict(t_start=1.0, t_end=0.5), "t_end"),
    (dict(torque=(0.0, float("nan"), 0.0)), "torque[1]"),
])
def test_bad_wrench_settings_are_one_line_config_errors(kwargs, key):
    with pytest.raises(ConfigError) as e:
        rl.ScheduledWrench(**kwargs)
    assert str(e.value).startswith(f"ScheduledWrench: {key}:") and "\n" not in str(e.value)


def test_two_disturbances_of_one_kind_are_refused():
    w = rl.ScheduledWrench(force=(1.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="one of each kind"):
        rl.Scenario(vehicle=PAPER2, controller=HOVER, reference=rl.Setpoint(),
                    disturbances=(w, w))
