"""Reference shaping (``[reference.shaping] type = "min_jerk"``): the setpoint's
minimum-jerk segments from the initial position and attitude, and an attitude square
wave's shaped steps, against the quintic written out here.

* the reference the kernels give (``sim.results.reference_at``, the function the closed
  loop calls) equals ``p0 + (p1 - p0) (10 s^3 - 15 s^4 + 6 s^5)`` and its first two
  derivatives at sample times, with ``T`` computed here from the peak-speed and
  peak-acceleration factors 15/8 and 10/sqrt(3);
* on a fine grid the binding limit is met to 1e-9 and the other one is kept;
* the segment joins the start and the held setpoint continuously;
* without shaping every built-in scenario's reference vector, hence its flight, is the
  step it was; with shaping a large step saturates the rotors less, or not at all;
* the attitude square wave's shaped steps are the sum of three quintic steps per axis,
  each with its own duration, and meet the angular limits on a grid;
* bad shaping keys are one-line errors from a file, from ``--set`` and from Python.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.analysis.metrics import compute_metrics
from rotorlab.scenarios import scenario as scn
from rotorlab.sim.results import reference_at

from cli_call import call

SETPOINT = rl.REFERENCES.code("setpoint")
START = np.array([1.0, -2.0, 0.5])
TARGET = np.array([7.0, 2.0, -4.0])


def _quintic(t: np.ndarray, p0: np.ndarray, p1: np.ndarray, T: float):
    s = np.clip(t / T, 0.0, 1.0)[:, None]
    d = p1 - p0
    pos = p0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    acc = d * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return pos, vel, acc


def _duration(D: float, v: float, a: float) -> float:
    # min-jerk: peak speed 15/8 D/T, peak acceleration 10/sqrt(3) D/T^2
    return max(15 / 8 * D / v, math.sqrt(10 / math.sqrt(3) * D / a))


def _scenario(v: float, a: float, start=START, target=TARGET, **kw) -> rl.Scenario:
    ref = rl.Setpoint(position=tuple(target), attitude=(0.0, 0.0, 0.2),
                      shaping=rl.MinJerk(speed_max=v, acceleration_max=a))
    return rl.Scenario(vehicle=rl.load_preset("paper2"), controller=rl.LQRConfig(),
                       reference=ref, initial=rl.Initial(position=tuple(start)), **kw)


def _ref(sc: rl.Scenario, t: np.ndarray) -> np.ndarray:
    return reference_at(SETPOINT, np.tile(sc.reference_params, (len(t), 1)), t)


@pytest.mark.parametrize("v, a", [(1.5, 4.0), (20.0, 0.8)], ids=["speed", "acceleration"])
def test_the_reference_is_the_quintic_with_the_limited_duration(v, a) -> None:
    sc = _scenario(v, a)
    T = _duration(float(np.linalg.norm(TARGET - START)), v, a)
    t = np.linspace(0.0, T + 1.0, 997)
    r = _ref(sc, t)
    pos, vel, acc = _quintic(t, START, TARGET, T)
    np.testing.assert_allclose(r[:, L.R_POS0:L.R_POS0 + 3], pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r[:, L.R_VEL0:L.R_VEL0 + 3], vel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r[:, L.R_ACC0:L.R_ACC0 + 3], acc, rtol=0, atol=1e-12)
    # without the attitude's limits the attitude steps and its derivatives stay zero
    np.testing.assert_array_equal(r[:, L.R_ATT0:L.R_ATT0 + 3], np.tile([0, 0, 0.2], (997, 1)))
    np.testing.assert_array_equal(r[:, L.R_ATT_RATE0:], 0.0)


@pytest.mark.parametrize("v, a, binding", [(1.5, 4.0, "speed"), (20.0, 0.8, "acceleration")])
def test_the_binding_limit_is_met_and_the_other_kept(v, a, binding) -> None:
    sc = _scenario(v, a)
    T = sc.reference_params[L.RP_OWN0 + 3]
    t = np.linspace(0.0, T, 400_001)           # holds T/2, where the speed peaks
    r = _ref(sc, t)
    speed = np.linalg.norm(r[:, L.R_VEL0:L.R_VEL0 + 3], axis=1).max()
    accel = np.linalg.norm(r[:, L.R_ACC0:L.R_ACC0 + 3], axis=1).max()
    if binding == "speed":
        assert abs(speed - v) <= 1e-9 * v and accel < a
    else:
        assert abs(accel - a) <= 1e-9 * a and speed < v


def test_the_segment_joins_the_start_and_the_setpoint_continuously() -> None:
    sc = _scenario(2.0, 3.0)
    T = sc.reference_params[L.RP_OWN0 + 3]
    eps = 1e-6
    r = _ref(sc, np.array([0.0, eps, T - eps, T, T + eps]))
    p, v, a = (r[:, k:k + 3] for k in (L.R_POS0, L.R_VEL0, L.R_ACC0))
    np.testing.assert_allclose(p[0], START, atol=1e-14)
    np.testing.assert_array_equal(v[0], 0.0)
    np.testing.assert_array_equal(a[0], 0.0)
    np.testing.assert_array_equal(p[3:], np.tile(TARGET, (2, 1)))   # held after T
    np.testing.assert_array_equal(v[3:], 0.0)
    for k in (1, 2):   # within eps of a join: position to ~eps^3, speed ~eps^2, accel ~eps
        end = START if k == 1 else TARGET
        assert np.abs(p[k] - end).max() < 1e-13       # D (eps/T)^3 is below rounding
        assert np.abs(v[k]).max() < 1e-10 and np.abs(a[k]).max() < 1e-4


def test_without_shaping_every_builtin_reference_vector_is_the_step() -> None:
    # the vector the kernels read is the pose, t_start and the kind's own slots, zero for
    # a setpoint's shaping: its motion then returns at once and the flight is unchanged
    for name in rl.builtin_names():
        sc = rl.load_scenario(name)
        Rp = sc.reference_params
        spec = sc.reference_spec
        own = np.zeros(L.NRP)
        spec.pack_own(sc.reference, own)
        np.testing.assert_array_equal(Rp[:L.RP_OWN0], np.concatenate(
            [sc.reference.position, sc.reference.attitude, [sc.reference.t_start]]))
        np.testing.assert_array_equal(Rp[L.RP_OWN0:], own[L.RP_OWN0:], err_msg=name)
        if sc.reference_kind == "setpoint":
            assert sc.reference.shaping is None
            np.testing.assert_array_equal(Rp[L.RP_OWN0:], 0.0)


def test_an_unshaped_setpoint_flies_the_step_and_a_shaped_one_its_segment() -> None:
    sc = rl.load_scenario("tilt-stabilize")
    res = rl.simulate(sc, duration=0.2)
    pose = np.concatenate([sc.reference.position, np.zeros(6), sc.reference.attitude,
                           np.zeros(6)])
    np.testing.assert_array_equal(res.r, np.tile(pose, (len(res.t), 1)))
    shaped = rl.simulate(_scenario(2.0, 3.0, duration=0.2))
    T = shaped.scenario.reference_params[L.RP_OWN0 + 3]
    pos, vel, _ = _quintic(shaped.t, START, TARGET, T)
    np.testing.assert_allclose(shaped.position_ref, pos, atol=1e-12)
    np.testing.assert_allclose(shaped.velocity_ref, vel, atol=1e-12)


@pytest.mark.parametrize("name, target", [("tilt-stabilize", (20.0, 10.0, -15.0)),
                                          ("smc-waypoint", (20.0, 10.0, -15.0))])
def test_shaping_a_large_step_saturates_the_rotors_less(name, target) -> None:
    sc = rl.load_scenario(name)
    peak, saturated = [], []
    for shaping in (None, rl.MinJerk(speed_max=6.0, acceleration_max=2.0)):
        ref = dataclasses.replace(sc.reference, position=target, shaping=shaping)
        res = rl.simulate(sc, reference=ref, duration=10.0)
        n = res.rotor_speed_cmd.max(axis=1)
        peak.append(n.max())
        saturated.append(np.mean(n >= sc.vehicle.rotor_speed_max))
        if shaping is not None:
            assert res.ok
    assert peak[0] == sc.vehicle.rotor_speed_max        # the step saturates a rotor
    assert peak[1] < peak[0] and saturated[1] < saturated[0]


def test_random_targets_and_batch_starts_keep_the_segment_from_each_start() -> None:
    sc = _scenario(2.0, 3.0, duration=0.1)
    R = rl.random_targets(sc, 4, np.random.default_rng(1), position_spread=2.0)
    starts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, -1.0], [-2.0, 0.5, 0.0], START])
    for Rp in R:                                  # each moved target, from the start
        r0 = reference_at(SETPOINT, Rp[None], np.array([0.0]))[0]
        np.testing.assert_allclose(r0[L.R_POS0:L.R_POS0 + 3], START, atol=1e-14)
    X0 = np.stack([rl.Initial(position=tuple(p)).state(sc.vehicle) for p in starts])
    b = rl.simulate_batch(sc, x0=X0, record="full")
    np.testing.assert_allclose(b.r[:, 0, L.R_POS0:L.R_POS0 + 3], starts, atol=1e-14)


def _angular(w_deg: float, a_deg: float) -> rl.MinJerk:
    return rl.MinJerk(angular_speed_max=math.radians(w_deg),
                      angular_acceleration_max=math.radians(a_deg))


def test_a_setpoints_attitude_follows_its_own_segment_from_the_initial_attitude() -> None:
    att0, att1 = np.array([0.1, -0.2, 0.3]), np.array([0.0, 0.0, 1.2])
    sh = rl.MinJerk(speed_max=2.0, acceleration_max=3.0, angular_speed_max=0.5,
                    angular_acceleration_max=2.0)
    sc = rl.Scenario(vehicle=rl.load_preset("paper2"), controller=rl.LQRConfig(),
                     reference=rl.Setpoint(position=tuple(TARGET), attitude=tuple(att1),
                                           shaping=sh),
                     initial=rl.Initial(position=tuple(START), attitude=tuple(att0)))
    T = _duration(float(np.linalg.norm(TARGET - START)), 2.0, 3.0)
    Ta = _duration(float(np.linalg.norm(att1 - att0)), 0.5, 2.0)
    assert Ta != T
    t = np.linspace(0.0, max(T, Ta) + 1.0, 1201)
    r = _ref(sc, t)
    pos, vel, acc = _quintic(t, START, TARGET, T)
    np.testing.assert_allclose(r[:, L.R_POS0:L.R_POS0 + 3], pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r[:, L.R_ACC0:L.R_ACC0 + 3], acc, rtol=0, atol=1e-12)
    ang, rate, aacc = _quintic(t, att0, att1, Ta)
    np.testing.assert_allclose(r[:, L.R_ATT0:L.R_ATT0 + 3], ang, rtol=0, atol=1e-13)
    np.testing.assert_allclose(r[:, L.R_ATT_RATE0:L.R_ATT_RATE0 + 3], rate, rtol=0,
                               atol=1e-13)
    np.testing.assert_allclose(r[:, L.R_ATT_ACC0:L.R_ATT_ACC0 + 3], aacc, rtol=0,
                               atol=1e-12)
    # the attitude's limits alone: the position steps, the attitude is shaped
    only = dataclasses.replace(sc.reference, shaping=_angular(30.0, 120.0))
    Rp = sc.reference_spec.pack(only, start=(START, att0))
    r = reference_at(SETPOINT, Rp[None], np.array([0.0]))[0]
    np.testing.assert_array_equal(r[L.R_POS0:L.R_POS0 + 3], TARGET)
    np.testing.assert_allclose(r[L.R_ATT0:L.R_ATT0 + 3], att0, atol=1e-15)


def _square(t: np.ndarray, amp: float, period: float, axes: tuple[int, ...], t1: float,
            t2: float) -> tuple[np.ndarray, ...]:
    # three quintic steps per enabled axis j from t_j = j period: +A over t1 at t_j and
    # at t_j + period, -2A over t2 at t_j + period / 2
    out = [np.zeros((len(t), 3)) for _ in range(3)]
    for j, k in enumerate(axes):
        for t0, d, T in ((j * period, amp, t1), (j * period + period / 2, -2 * amp, t2),
                         ((j + 1) * period, amp, t1)):
            x = np.zeros((len(t), 1))
            p, v, a = _quintic(t - t0, x, x + d, T)
            for o, q in zip(out, (p, v, a)):
                o[:, k] += q[:, 0]
    return tuple(out)


@pytest.mark.parametrize("w, a", [(90.0, 900.0), (400.0, 180.0)],
                         ids=["speed", "acceleration"])
def test_the_attitude_square_waves_shaped_steps_are_quintics(w, a) -> None:
    amp, period = math.radians(40.0), 6.0
    ref = rl.AttitudeSquare(amplitude=amp, period=period, axes=("roll", "yaw"),
                            attitude=(0.0, 0.1, -0.2), t_start=0.5, shaping=_angular(w, a))
    sc = rl.Scenario(vehicle=rl.load_preset("paper2"), controller=rl.LQRConfig(),
                     reference=ref)
    wr, ar = math.radians(w), math.radians(a)
    t1, t2 = _duration(amp, wr, ar), _duration(2 * amp, wr, ar)
    t = np.linspace(0.0, 0.5 + 2 * period + 2.0, 200_001)
    code = rl.REFERENCES.code("attitude_square")
    r = reference_at(code, np.tile(sc.reference_params, (len(t), 1)), t)
    ang, rate, acc = _square(t - 0.5, amp, period, (0, 2), t1, t2)
    np.testing.assert_allclose(r[:, L.R_ATT0:L.R_ATT0 + 3], ang + [0.0, 0.1, -0.2],
                               rtol=0, atol=1e-13)
    np.testing.assert_allclose(r[:, L.R_ATT_RATE0:L.R_ATT_RATE0 + 3], rate, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(r[:, L.R_ATT_ACC0:L.R_ATT_ACC0 + 3], acc, rtol=0,
                               atol=1e-11)
    # the binding limit is met by every segment's peak on the grid, the other one kept
    peak_rate = np.abs(r[:, L.R_ATT_RATE0:L.R_ATT_RATE0 + 3]).max()
    peak_acc = np.abs(r[:, L.R_ATT_ACC0:L.R_ATT_ACC0 + 3]).max()
    if w < 100.0:
        assert abs(peak_rate - wr) <= 1e-6 * wr and peak_acc < ar
    else:
        assert abs(peak_acc - ar) <= 1e-6 * ar and peak_rate < wr
    # the holds between segments are the square wave's levels exactly, on each axis
    for j, k in enumerate((0, 2)):
        base, t0 = (0.0, 0.1, -0.2)[k], 0.5 + j * period
        up = (t > t0 + t1 + 0.01) & (t < t0 + period / 2 - 0.01)
        down = (t > t0 + period / 2 + t2 + 0.01) & (t < t0 + period - 0.01)
        np.testing.assert_array_equal(r[up, L.R_ATT0 + k], base + amp)
        np.testing.assert_array_equal(r[down, L.R_ATT0 + k], base - amp)
    np.testing.assert_array_equal(r[t > 0.5 + 2 * period + t1, L.R_ATT0:L.R_ATT0 + 3],
                                  np.tile([0.0, 0.1, -0.2], ((t > 0.5 + 2 * period + t1)
                                                             .sum(), 1)))


def test_a_shaped_attitude_square_wave_is_flown_close_to_its_reference() -> None:
    # the 60 deg roll step is 60 deg of attitude error at once; its shaped steps are
    # tracked to a fraction of a degree, with the segments' rates as feed-forward
    sc = rl.load_scenario("tilt-attitude-60")
    shaped = scn.scenario_with(sc, {"reference.shaping.angular_speed_max_deg": 60.0,
                                    "reference.shaping.angular_acceleration_max_deg": 60.0})
    step, smooth = (rl.simulate(s, duration=3.0) for s in (sc, shaped))
    assert step.ok and smooth.ok

    def largest_error_deg(res: rl.SimResult) -> float:
        return float(np.degrees(np.abs(res.euler[:, 0] - res.r[:, L.R_ATT0]).max()))
    assert largest_error_deg(step) > 59.0 and largest_error_deg(smooth) < 1.0
    np.testing.assert_array_equal(step.r[:, L.R_ATT_RATE0:], 0.0)
    rate = np.abs(smooth.r[:, L.R_ATT_RATE0]).max()
    assert 0.5 < rate <= math.radians(60.0)


def test_a_shaped_step_is_one_step_in_the_metrics_from_the_start_of_its_motion() -> None:
    # each shaped step of the square wave is one step of metrics.json, of the unshaped
    # step's size and target, whose settling time counts from the start of its motion
    sc = rl.load_scenario("tilt-attitude-square")
    shaped = scn.scenario_with(sc, {"reference.shaping.angular_speed_max_deg": 30.0,
                                    "reference.shaping.angular_acceleration_max_deg": 60.0})
    steps = [compute_metrics(rl.simulate(s))["attitude_steps"] for s in (sc, shaped)]
    assert len(steps[1]) == len(steps[0]) == 3 * len(sc.reference.axes)
    T1 = _duration(sc.reference.amplitude, math.radians(30.0), math.radians(60.0))
    for a, b in zip(*steps):
        assert (a["axis"], a["t_start_s"], a["target"]) == (b["axis"], b["t_start_s"],
                                                             b["target"])
        assert b["step"] == pytest.approx(a["step"], abs=2e-3)
        assert b["settled"] and b["settling_time_s"] > 0.8 * T1


def test_a_setpoints_attitude_segment_turns_the_shorter_way() -> None:
    sh = _angular(90.0, 180.0)
    ref = rl.Setpoint(attitude=(0.0, 0.0, 3.0), shaping=sh)
    sc = rl.Scenario(vehicle=rl.load_preset("paper2"), controller=rl.LQRConfig(),
                     reference=ref, initial=rl.Initial(attitude=(0.0, 0.0, -3.0)))
    Rp = sc.reference_params
    from rotorlab.references.setpoint import RP_ATT_FROM0
    # from -3 to 3 rad of yaw: 2 pi - 6 = 0.28 rad through +-pi, not 6 rad back
    np.testing.assert_allclose(Rp[RP_ATT_FROM0:RP_ATT_FROM0 + 3],
                               [0.0, 0.0, 2 * math.pi - 6.0], atol=1e-15)
    same = sc.reference_spec.pack(ref, start=(np.zeros(3), np.array([0, 0, 3.0 + 1e-15])))
    assert same[RP_ATT_FROM0 + 3] == 0.0          # within rounding: no segment


# ----------------------------------------------------------------------------- input

def _file(tmp_path: Path, shaping: str, extra: str = "") -> str:
    f = tmp_path / "s.toml"
    f.write_text('base = "tilt-stabilize"\nname = "s"\n[reference]\ntype = "setpoint"\n'
                 f'position = [3.0, 2.0, -4.0]\n{extra}[reference.shaping]\n{shaping}\n')
    return str(f)


def test_a_file_with_shaping_loads_and_its_scenario_toml_flies_it_again(tmp_path,
                                                                        capsys) -> None:
    f = _file(tmp_path, 'type = "min_jerk"\nspeed_max = 2.5\nacceleration_max = 1.5')
    sc = rl.load_scenario(f)
    assert sc.reference.shaping == rl.MinJerk(speed_max=2.5, acceleration_max=1.5)
    text = scn.to_toml(scn.resolved_tables(sc))
    again = tmp_path / "again.toml"
    again.write_text(text)
    assert rl.load_scenario(str(again)).reference == sc.reference
    rc, out, err = call(capsys, "keys")
    assert rc == 0 and "`shaping.speed_max`" in out and "`shaping.acceleration_max`" in out


def _square_file(tmp_path: Path, shaping: str) -> str:
    f = tmp_path / "a.toml"
    f.write_text(f'base = "tilt-attitude-60"\nname = "a"\n[reference.shaping]\n{shaping}\n')
    return str(f)


@pytest.mark.parametrize("shaping, key, problem", [
    ('type = "min_jerk"\nspeed_max = 0.0\nacceleration_max = 1.0', "shaping.speed_max",
     "positive"),
    ('type = "min_jerk"\nspeed_max = 1.0\nacceleration_max = -2.0',
     "shaping.acceleration_max", "positive"),
    ('type = "min_jerk"\nspeed_max = inf\nacceleration_max = 1.0', "shaping.speed_max",
     "finite"),
    ('type = "min_jerk"\nspeed_max = 1.0\nacceleration_max = nan', "shaping.acceleration_max",
     "finite"),
    ('type = "min_jerk"\nspeed_max = 1.0', "shaping.acceleration_max", "missing"),
    ('type = "second_order"\nspeed_max = 1.0\nacceleration_max = 1.0', "shaping.type",
     "min_jerk"),
    ('type = "min_jerk"\nspeed_max = 1.0\nacceleration_max = 1.0\njerk_max = 3.0',
     "shaping.jerk_max", "unknown key"),
    # the pairs named as a file spells them
    ('type = "min_jerk"', "shaping.speed_max", "missing: give speed_max and acceleration_max "
     "(the position), or angular_speed_max_deg and angular_acceleration_max_deg (the "
     "attitude)"),
    # an attitude square wave's (tilt-attitude-60: 60 deg steps, 8 s period)
    ('speed_max = 1.0\nacceleration_max = 1.0', "square:shaping.speed_max",
     "holds its position"),
    ('angular_speed_max_deg = 10.0\nangular_acceleration_max_deg = 100.0',
     "square:shaping.angular_speed_max_deg", "too low for the period"),
    ('angular_speed_max_deg = 1000.0\nangular_acceleration_max_deg = 1.0',
     "square:shaping.angular_acceleration_max_deg", "too low for the period"),
    ('angular_speed_max_deg = 10.0', "square:shaping.angular_acceleration_max_deg",
     "missing"),
    ('angular_speed_max_deg = 90.0\nangular_acceleration_max_deg = 0.0',
     "square:shaping.angular_acceleration_max_deg", "positive"),
    # a degree key's value as the file gave it (checked in radians: -0.0524)
    ('angular_speed_max_deg = -3.0\nangular_acceleration_max_deg = 60.0',
     "square:shaping.angular_speed_max_deg", "must be positive, got -3.0"),
])
def test_bad_shaping_is_one_line_from_a_file_and_from_the_command(tmp_path, capsys, shaping,
                                                                  key, problem) -> None:
    square, _, key = key.rpartition(":")
    f = (_square_file if square else _file)(tmp_path, shaping)
    with pytest.raises(rl.ConfigError) as e:
        rl.load_scenario(f)
    assert f"reference.{key}" in str(e.value) and problem in str(e.value)
    rc, out, err = call(capsys, "run", f, "--no-plots", "--out", str(tmp_path / "o"))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and f"reference.{key}" in err


def test_a_bad_degree_value_is_shown_as_given(tmp_path, capsys) -> None:
    # checked in radians by AttitudeSquare, shown in the file's degrees
    f = tmp_path / "a.toml"
    f.write_text('base = "tilt-attitude-60"\nname = "a"\n[reference]\namplitude_deg = -3.0\n')
    with pytest.raises(rl.ConfigError,
                       match=r"reference.amplitude_deg: must be positive, got -3.0$"):
        rl.load_scenario(str(f))
    rc, out, err = call(capsys, "run", "tilt-attitude-60", "--no-plots", "--out",
                        str(tmp_path / "o"), "--set", "reference.amplitude_deg=-3")
    assert rc == 2 and err.strip().endswith("reference.amplitude_deg: must be positive, got -3")
    # from Python the value is radians, and so is the message; the fields keep their names
    with pytest.raises(rl.ConfigError, match=r"amplitude: must be positive, got -0.05$"):
        rl.AttitudeSquare(amplitude=-0.05, period=4.0, axes=("roll",))
    with pytest.raises(rl.ConfigError, match=r"or angular_speed_max and "
                       r"angular_acceleration_max \(the attitude\)"):
        rl.MinJerk()


def test_shaping_with_t_start_and_bad_python_values_are_refused(tmp_path, capsys) -> None:
    f = _file(tmp_path, 'type = "min_jerk"\nspeed_max = 1.0\nacceleration_max = 1.0',
              extra="t_start = 1.0\n")
    with pytest.raises(rl.ConfigError, match="reference.t_start: must be 0 with shaping"):
        rl.load_scenario(f)
    with pytest.raises(rl.ConfigError, match="MinJerk: speed_max: must be positive"):
        rl.MinJerk(speed_max=-1.0, acceleration_max=1.0)
    with pytest.raises(rl.ConfigError, match="MinJerk: acceleration_max: must be finite"):
        rl.MinJerk(speed_max=1.0, acceleration_max=math.inf)
    with pytest.raises(rl.ConfigError, match="Setpoint: shaping: must be a MinJerk"):
        rl.Setpoint(shaping={"speed_max": 1.0})
    with pytest.raises(rl.ConfigError, match="AttitudeSquare: shaping.speed_max: an "
                       "attitude square wave holds its position"):
        rl.AttitudeSquare(amplitude=0.5, period=4.0, axes=("roll",),
                          shaping=rl.MinJerk(speed_max=1.0, acceleration_max=1.0))
    with pytest.raises(rl.ConfigError, match="AttitudeSquare: shaping.angular_speed_max: "
                       "too low for the period"):
        rl.AttitudeSquare(amplitude=0.5, period=1.0, axes=("roll",),
                          shaping=rl.MinJerk(angular_speed_max=0.1,
                                             angular_acceleration_max=1.0))
    rc, out, err = call(capsys, "run", "tilt-stabilize", "--no-plots", "--out",
                        str(tmp_path / "o"), "--set", "reference.shaping.speed_max=0")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "shaping" in err
