"""The ``aero`` disturbance (body and rotor drag in a constant wind with a 1-cosine gust)
against closed forms: the terminal velocity of a free fall, the gust's shape read back from
the flown velocity at every sample, the rotors' H-force and yaw damping over one step, per
vehicle in a batch, and its bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import rotorlab as rl
from rotorlab.errors import ConfigError

V = rl.load_preset("paper2-izz0571")
HOVER = rl.OpenLoop(rotor_speed=(V.hover_rotor_speed,) * 4)
FREE = rl.Limits(max_position_error_m=math.inf, max_speed_m_s=math.inf)


def _fly(aero, controller=HOVER, duration=1.0, **kw):
    return rl.simulate(V, controller, rl.Setpoint(), duration=duration, dt=1e-3,
                       disturbances=(aero,), limits=FREE,
                       output=rl.Output(sample_period=1e-3), **kw)


def test_free_fall_reaches_the_terminal_velocity_of_linear_and_quadratic_drag():
    cl, cq = 0.05, 0.2                           # body z, N/(m/s) and N/(m/s)^2
    res = _fly(rl.Aero(body_linear=(0.0, 0.0, cl), body_quadratic=(0.1, 0.1, cq)),
               rl.OpenLoop(rotor_speed=(0.0,) * 4), duration=10.0)
    assert res.ok
    # m g = cl v + cq v^2 (NED: falling is +z)
    m, g = V.mass, V.g
    vt = (-cl + math.sqrt(cl * cl + 4.0 * cq * m * g)) / (2.0 * cq)
    assert res.velocity[-1, 2] == pytest.approx(vt, rel=1e-6)
    np.testing.assert_allclose(res.velocity[-1, :2], 0.0, atol=1e-12)


def _gust_formula(t, amplitude, t0, duration, mean):
    """MIL-F-8785C's discrete gust in time, written out here on its own."""
    phase = np.where((t >= t0) & (t < t0 + duration), (t - t0) / duration, 0.0)
    shape = np.where(phase > 0.0, 0.5 - 0.5 * np.cos(2.0 * np.pi * phase), 0.0)
    return np.asarray(mean) + np.outer(shape, amplitude)


def test_the_gust_is_exact_at_every_sample():
    # a hovering, level vehicle under linear drag c only: over each step of dt the force
    # c (w(t_k) - v_k) is held, so v_{k+1} = v_k + dt c (w(t_k) - v_k) / m exactly, and the
    # wind the kernel used at t_k is read back from the flown velocity
    c = np.array([0.4, 0.7, 0.5])
    amp, mean, t0, dur = (1.5, -0.8, 0.3), (0.2, 0.0, -0.1), 0.2, 0.5
    res = _fly(rl.Aero(body_linear=tuple(c), wind=mean, gust=amp, gust_start=t0,
                       gust_duration=dur), duration=1.0)
    assert res.ok
    v, t = res.velocity, res.t
    dt = t[1] - t[0]
    w = v[:-1] + V.mass * (v[1:] - v[:-1]) / (c * dt)
    want = _gust_formula(t[:-1], amp, t0, dur, mean)
    np.testing.assert_allclose(w, want, rtol=0, atol=1e-9)
    assert np.abs(want[:, 0] - mean[0]).max() == pytest.approx(1.5, abs=1e-4)  # peak seen
    # and what the config says in Python is the same wind
    a = rl.Aero(wind=mean, gust=amp, gust_start=t0, gust_duration=dur)
    np.testing.assert_allclose([a.wind_at(x) for x in t[:-1]], want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.euler, 0.0, atol=1e-12)     # through the centre: level


def test_rotor_drag_pushes_with_the_wind_in_the_rotor_plane():
    kh, wind = 2e-4, np.array([3.0, -2.0, 1.0])
    res = _fly(rl.Aero(rotor_drag=kh, wind=tuple(wind)), duration=0.002)
    n = V.hover_rotor_speed
    # at rest, level, zero tilt: each hub's air velocity is -wind; its in-plane part (body
    # x, y) is resisted: F = -kh n (-w_xy) per rotor, four rotors, no moment (symmetric)
    f = 4.0 * kh * n * np.array([wind[0], wind[1], 0.0])
    dt = res.t[1] - res.t[0]
    np.testing.assert_allclose(res.velocity[1], f * dt / V.mass, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(res.body_rates[1], 0.0, atol=1e-15)


def test_rotor_drag_damps_a_yaw_rate_by_4_kh_n_l2():
    kh, r0 = 2e-4, 1.5
    res = _fly(rl.Aero(rotor_drag=kh), duration=0.002,
               initial=rl.Initial(body_rates=(0.0, 0.0, r0)))
    n, arm = V.hover_rotor_speed, V.geometry.arm_length
    # each hub moves at r0 x r_j, all in the rotor plane: M_z = -kh n r0 l^2 per rotor
    mz = -4.0 * kh * n * r0 * arm ** 2
    dt = res.t[1] - res.t[0]
    assert res.body_rates[1, 2] == pytest.approx(r0 + mz * dt / V.izz, rel=1e-12)
    np.testing.assert_allclose(res.velocity[1], 0.0, atol=1e-12)


def test_per_vehicle_in_a_batch_and_off_is_untouched():
    sc = rl.Scenario(vehicle=V, controller=rl.LQRConfig(),
                     reference=rl.Setpoint(position=(1.0, 0.0, -1.0)), duration=2.0)
    gusty = rl.Aero(body_linear=(0.3, 0.3, 0.3), gust=(0.0, 3.0, 0.0), gust_start=0.5)
    D = np.stack([sc.disturbance_params,
                  rl.pack_disturbances((gusty,))])
    batch = rl.simulate_batch(sc, disturbances=D, record="full")
    alone = rl.simulate(sc)
    assert np.array_equal(batch.x[0], alone.x)            # vehicle 0 has none: bit for bit
    with_it = rl.simulate(dataclasses.replace(sc, disturbances=(gusty,)))
    assert np.array_equal(batch.x[1], with_it.x)          # vehicle 1: as if flown alone
    assert np.abs(batch.position[1, :, 1] - batch.position[0, :, 1]).max() > 1e-3


def test_from_a_scenario_file(tmp_path):
    f = tmp_path / "gust.toml"
    f.write_text('base = "tilt-stabilize"\nname = "gust"\nduration = 2.0\n'
                 '[[disturbances]]\ntype = "aero"\nbody_linear = [0.2, 0.2, 0.2]\n'
                 'rotor_drag = 1e-4\ngust = [0.0, 2.0, 0.0]\ngust_start = 0.5\n'
                 'gust_duration = 1.0\n')
    sc = rl.load_scenario(str(f))
    (a,) = sc.disturbances
    assert isinstance(a, rl.Aero) and a.gust == (0.0, 2.0, 0.0) and a.rotor_drag == 1e-4
    assert rl.simulate(sc).ok


@pytest.mark.parametrize("kw, key", [
    ({"body_linear": (0.1, -0.2, 0.0)}, "body_linear[1]"),
    ({"body_quadratic": (0.1, 0.2)}, "body_quadratic"),
    ({"rotor_drag": -1e-4}, "rotor_drag"),
    ({"gust_duration": 0.0}, "gust_duration"),
    ({"gust_start": -1.0}, "gust_start"),
    ({"wind": (1.0, float("nan"), 0.0)}, "wind[1]"),
])
def test_bad_input_is_one_config_error(kw, key):
    with pytest.raises(ConfigError) as e:
        rl.Aero(**kw)
    assert e.value.key == key and "\n" not in str(e.value)


def test_bad_input_from_the_cli_is_one_line_and_exit_2(tmp_path, capsys):
    from rotorlab import cli

    f = tmp_path / "bad.toml"
    f.write_text('base = "tilt-stabilize"\nname = "bad"\n[[disturbances]]\ntype = "aero"\n'
                 'rotor_drag = -1.0\n')
    assert cli.main(["run", str(f), "--no-plots", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "disturbances[0].rotor_drag" in err and str(f) in err
