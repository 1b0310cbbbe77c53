"""Sensors (``rotorlab.sensors``) against independent computations: the sample mean and
standard deviation of the measurement errors against the configured bias and noise (bounds
from the sampling distributions, which a wrong scale or a missing channel fails), a bias
seen exactly (the truth plus the bias, bit for bit; the attitude's as the body-frame
rotation computed here with numpy), a delay of k control periods seen exactly (the
measurement of update j is the truth of update j - k), a hover with a position bias b
settling at the reference minus b (the equilibrium of any controller that sees p + b), the
same seed repeating a run bit for bit, a vehicle measuring the same alone and in a batch,
a vehicle without sensors flying bit for bit as before in a group whose other vehicles
measure, the files ``rotorlab run`` writes, and bad input (one line, exit code 2, the same
error from Python)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.errors import ConfigError
from cli_call import call

DT = 1e-3


def _hover(duration: float = 1.0, control_rate: float = 1000.0,
           sample_period: float = DT, **sensors) -> rl.Scenario:
    """paper 1's vehicle under LQR hovering at its setpoint, one sample per update."""
    sc = rl.load_scenario("lqr-waypoint")
    return dataclasses.replace(
        sc, reference=rl.Setpoint(position=(0.0, 0.0, -1.0)),
        initial=rl.Initial(position=(0.0, 0.0, -1.0)), duration=duration,
        control_rate=control_rate, output=rl.Output(sample_period=sample_period),
        sensors=rl.Sensors(**sensors))


def _rotvec(q_true: np.ndarray, q_meas: np.ndarray) -> np.ndarray:
    """``(n, 3)`` body-frame rotation vector of ``q_true^* (x) q_meas``."""
    w0, v0 = q_true[:, :1], q_true[:, 1:]
    w1, v1 = q_meas[:, :1], q_meas[:, 1:]
    w = w0 * w1 + np.sum(v0 * v1, axis=1, keepdims=True)
    v = w0 * v1 - w1 * v0 - np.cross(v0, v1)
    s = np.linalg.norm(v, axis=1, keepdims=True)
    ang = 2.0 * np.arctan2(s, w)
    return np.where(s > 0, v / np.where(s > 0, s, 1.0), 0.0) * ang


def _quat_of_rotvec(d: np.ndarray) -> np.ndarray:
    a = np.linalg.norm(d)
    return np.r_[np.cos(a / 2), np.sin(a / 2) / a * d] if a > 0 else np.r_[1.0, 0, 0, 0]


def _qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    w0, v0, w1, v1 = p[..., 0], p[..., 1:], q[0], q[1:]
    return np.concatenate([(w0 * w1 - v0 @ v1)[..., None],
                           w0[..., None] * v1 + w1 * v0 + np.cross(v0, v1)], axis=-1)


NOISE = dict(position_std=0.02, velocity_std=0.05, attitude_std=0.004, body_rate_std=0.01,
             position_bias=(0.01, -0.02, 0.005), velocity_bias=(0.0, 0.01, -0.01),
             attitude_bias=(0.002, 0.0, -0.001), body_rate_bias=(0.003, 0.0, 0.0), seed=7)


@pytest.fixture(scope="module")
def noisy() -> rl.SimResult:
    return rl.simulate(_hover(2.0, **NOISE), progress=False)


def _updates(r: rl.SimResult) -> tuple[np.ndarray, np.ndarray]:
    """The truth and the measurement of every sample taken at a controller update: all but
    the run's last (its end, after the last update, holds that update's measurement)."""
    assert np.array_equal(r.measured[-1], r.measured[-2])
    truth = np.c_[r.position, r.velocity, r.quaternion, r.body_rates]
    return truth[:-1], r.measured[:-1]


def test_noise_has_the_configured_mean_and_standard_deviation(noisy):
    assert noisy.ok and noisy.measured.shape == (len(noisy.t), L.NMEAS)
    x, m = _updates(noisy)
    errors = {"position": m[:, 0:3] - x[:, 0:3], "velocity": m[:, 3:6] - x[:, 3:6],
              "body_rate": m[:, 10:13] - x[:, 10:13],
              "attitude": _rotvec(x[:, 6:10], m[:, 6:10])}
    n = len(m)
    for ch, e in errors.items():
        std, bias = NOISE[ch + "_std"], np.array(NOISE[ch + "_bias"])
        # 5 standard errors: the mean's sigma / sqrt(n), the std's sigma / sqrt(2 n)
        np.testing.assert_array_less(np.abs(e.mean(axis=0) - bias), 5 * std / np.sqrt(n))
        np.testing.assert_array_less(np.abs(e.std(axis=0) / std - 1), 5 / np.sqrt(2 * n))
        c = np.corrcoef(e.T)[np.triu_indices(3, 1)]     # independent axes
        np.testing.assert_array_less(np.abs(c), 5 / np.sqrt(n))
    # new numbers at every update: no correlation from one update to the next
    e = errors["position"][:, 0] - NOISE["position_bias"][0]
    assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) < 5 / np.sqrt(n)


def test_a_bias_is_seen_exactly_and_the_truth_is_recorded_apart():
    b = dict(position_bias=(0.25, -0.5, 0.125), velocity_bias=(0.1, 0.2, -0.3),
             body_rate_bias=(0.01, -0.02, 0.03), attitude_bias=(0.01, -0.02, 0.015))
    r = rl.simulate(_hover(0.2, **b), progress=False)
    x, m = _updates(r)
    assert np.array_equal(m[:, 0:3], x[:, 0:3] + b["position_bias"])
    assert np.array_equal(m[:, 3:6], x[:, 3:6] + b["velocity_bias"])
    assert np.array_equal(m[:, 10:13], x[:, 10:13] + b["body_rate_bias"])
    dq = _quat_of_rotvec(np.array(b["attitude_bias"]))
    np.testing.assert_allclose(m[:, 6:10], _qmul(x[:, 6:10], dq), rtol=0, atol=4e-16)
    # the truth is not the measurement: the controller flies off to cancel the bias
    assert np.abs(r.position[-1] - r.position[0]).max() > 1e-3


@pytest.mark.parametrize("k", [1, 5, 16])
def test_a_delay_of_k_periods_shows_the_truth_of_k_updates_before(k):
    bias = (0.0, 0.0, 0.05)
    r = rl.simulate(_hover(0.4, control_rate=250.0, sample_period=0.004, delay_steps=k,
                           position_bias=bias), progress=False)
    truth, m = _updates(r)
    truth[:, 0:3] += bias
    assert len(truth) == 100
    assert np.array_equal(m[k:], truth[:-k])
    assert np.array_equal(m[:k], np.repeat(truth[:1], k, axis=0))


def test_a_hover_with_a_position_bias_settles_at_the_reference_minus_the_bias():
    b = np.array([0.3, -0.2, 0.1])
    r = rl.simulate(_hover(8.0, sample_period=0.01, position_bias=tuple(b)),
                    progress=False)
    ref = np.array([0.0, 0.0, -1.0])
    np.testing.assert_allclose(r.position[-1], ref - b, atol=2e-3)
    np.testing.assert_allclose(r.measured[-1, 0:3], ref, atol=2e-3)
    assert np.linalg.norm(r.velocity[-1]) < 1e-2


def test_the_same_seed_repeats_the_run_and_another_seed_does_not():
    sc = _hover(0.3, position_std=0.05, attitude_std=0.01, seed=3)
    a, b = rl.simulate(sc, progress=False), rl.simulate(sc, progress=False)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.measured, b.measured)
    c = rl.simulate(dataclasses.replace(sc, sensors=dataclasses.replace(sc.sensors, seed=4)),
                    progress=False)
    assert not np.array_equal(a.measured[:, 0:3] - a.position, c.measured[:, 0:3] - c.position)


def test_a_vehicle_measures_the_same_alone_and_in_a_batch():
    sc = _hover(0.3, sample_period=0.01, position_std=0.05, velocity_std=0.1,
                body_rate_std=0.02, seed=5, delay_steps=2)
    batch = rl.simulate_batch(sc, 70, record="full")
    assert batch.measured.shape == (70, 31, L.NMEAS)
    for b in (0, 66):       # the first group and the second
        one = rl.simulate(dataclasses.replace(
            sc, sensors=dataclasses.replace(sc.sensors, vehicle=b)), progress=False)
        assert np.array_equal(batch.x[b], one.x)
        assert np.array_equal(batch.measured[b], one.measured)
    assert not np.array_equal(batch.measured[0], batch.measured[1])   # own streams
    # a chunk of a study flies as the whole would
    chunk = rl.simulate_batch(sc, 4, record="full", first_vehicle=66)
    assert np.array_equal(chunk.measured[0], batch.measured[66])


def test_without_sensors_a_vehicle_flies_as_before_beside_vehicles_that_measure():
    sc = _hover(0.3, sample_period=0.01)
    assert not sc.sensors.active and not sc.disturbance_params[L.NDP_PLUGINS:].any()
    plain = rl.simulate(sc, progress=False)
    assert plain.measured is None
    D = np.zeros((2, L.NDP))
    rl.Sensors(position_std=0.1, delay_steps=3).pack(D[1])
    mixed = rl.simulate_batch(sc, 2, record="full", disturbances=D)
    for a in ("x", "u", "aux"):
        assert np.array_equal(getattr(mixed, a)[0], getattr(plain, a))
    assert not np.array_equal(mixed.x[1], plain.x)
    # its measurement is the truth (but for the end's, that of the last update)
    assert np.array_equal(mixed.measured[0][:-1], plain.x[:-1, :L.NMEAS])
    alone = rl.simulate_batch(sc, 1, record="full")
    assert alone.measured is None and np.array_equal(alone.x[0], plain.x)


def test_run_writes_what_the_controller_saw_beside_the_truth(capsys, tmp_path):
    out = tmp_path / "run"
    rc, _, err = call(capsys, "run", "lqr-waypoint", "--duration", "0.2", "--no-plots",
                      "--out", str(out), "--set", "sensors.position_bias=[0.5, 0.0, 0.0]",
                      "--set", "sensors.delay_steps=2")
    assert rc == 0, err
    truth = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    meas = np.genfromtxt(out / "measured.csv", delimiter=",", names=True)
    assert np.array_equal(meas["t"], truth["t"])
    # 5 ms samples, 1 ms updates: the measurement of two updates before each sample
    r = rl.simulate(rl.load_scenario(str(out / "scenario.toml")), progress=False)
    assert np.array_equal(meas["x_meas"], r.measured[:, 0])
    assert np.array_equal(truth["x"], r.position[:, 0])
    assert np.array_equal(meas["qw_meas"], r.measured[:, 6])
    assert r.scenario.sensors == rl.Sensors(position_bias=(0.5, 0.0, 0.0), delay_steps=2)
    rc, _, err = call(capsys, "run", "lqr-waypoint", "--duration", "0.2", "--no-plots",
                      "--out", str(out))
    assert rc == 0, err
    assert not (out / "measured.csv").exists()   # replaced with the rest of the set


@pytest.mark.parametrize("key, value, problem", [
    ("position_std", "-0.1", "must not be negative"),
    ("delay_steps", "17", "from 0 to 16"),
    ("delay_steps", "-1", "from 0 to 16"),
    ("delay_steps", "1.5", "whole number"),
    ("attitude_bias", "[0.1, 0.2]", "3"),
    ("seed", "-3", "from 0"),
    ("bogus", "1", "unknown key"),
])
def test_bad_sensor_input_gives_one_line_and_exit_code_2(capsys, tmp_path, key, value,
                                                         problem):
    rc, _, err = call(capsys, "run", "lqr-waypoint", "--duration", "0.1", "--no-plots",
                      "--out", str(tmp_path / "o"), "--set", f"sensors.{key}={value}")
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"sensors.{key}" in err and problem in err
    assert not (tmp_path / "o").exists()


def test_bad_sensor_input_raises_the_same_error_from_python():
    with pytest.raises(ConfigError, match="position_std.*negative"):
        rl.Sensors(position_std=-0.1)
    with pytest.raises(ConfigError, match="delay_steps.*from 0 to 16"):
        rl.Sensors(delay_steps=17)
    with pytest.raises(TypeError):
        rl.Sensors(bogus=1)          # an unknown keyword, as any config class
    with pytest.raises(ConfigError, match="sensors.*open_loop"):
        rl.simulate(_hover(0.1), controller=rl.OpenLoop(), sensors=rl.Sensors(delay_steps=1))
    with pytest.raises(ConfigError, match=r"disturbances\[0, sensors.delay_steps\]"):
        D = np.zeros((1, L.NDP))
        rl.Sensors(delay_steps=1).pack(D[0])
        D[0, L.SP_DELAY] = 40.0
        rl.simulate_batch(_hover(0.1), 1, disturbances=D)
    with pytest.raises(ConfigError, match="in one place"):
        D = np.zeros((1, L.NDP))
        rl.Sensors(delay_steps=1).pack(D[0])
        rl.simulate_batch(_hover(0.1, delay_steps=2), 1, disturbances=D)


def test_a_python_controller_is_refused_with_sensors():
    sc = _hover(0.1, delay_steps=1)
    with pytest.raises(ConfigError, match="sensors.*external"):
        rl.simulate(sc, controller=lambda t, obs: rl.Actuators(np.full(4, 500.0)))



def test_per_vehicle_sensor_rows_are_refused_with_an_open_loop_controller():
    D = np.zeros((1, L.NDP))
    rl.Sensors(delay_steps=1).pack(D[0])
    sc = dataclasses.replace(_hover(0.1), controller=rl.OpenLoop())
    with pytest.raises(ConfigError, match=r"disturbances\[0, sensors\].*open_loop"):
        rl.simulate_batch(sc, 1, disturbances=D)
