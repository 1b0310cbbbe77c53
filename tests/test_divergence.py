"""A run that loses its vehicle never ends ``ok``: a position error or speed beyond
``limits.max_position_error_m`` / ``limits.max_speed_m_s`` ends it ``diverged``, a vehicle
below ``limits.ground_z_m`` ends it ``crashed``, and non-finite controller diagnostics end it
``nonfinite``; the CLI still writes the files up to the failure and exits 3.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import rotorlab
from rotorlab import cli
from rotorlab import layout as L
from rotorlab.errors import ConfigError
from rotorlab.scenarios.objects import (DEFAULT_MAX_SPEED, DEFAULT_POSITION_ERROR_FLOOR, Limits,
                                        default_position_error)
from rotorlab.sim.results import Status
from rotorlab.sim.simulate import limits_vector

STEP_12 = "reference.position=[12.0,0.0,-4.0]"
TILT_20 = "vehicle_overrides.tilt_max_deg=20.0"
NO_FLIP = "limits.flip_deg=180.0"
"""With the default flip limit (120 deg) both cases end ``flip`` within a second; with the flip
check off they used to end ``ok`` hundreds of metres (the 12 m step: 1.3 km) from the
reference."""


def _run_cli(capsys: pytest.CaptureFixture[str], out: Path, *sets: str) -> tuple[int, str]:
    argv = ["run", "tilt-stabilize", "--out", str(out), "--no-plots"]
    for s in sets:
        argv += ["--set", s]
    rc = cli.main(argv)
    _, err = capsys.readouterr()
    return rc, err


def _trajectory(out: Path) -> tuple[list[str], np.ndarray]:
    lines = (out / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    return header, np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


@pytest.mark.parametrize("sets", [(STEP_12, NO_FLIP), (TILT_20, NO_FLIP)],
                         ids=["step-12m", "tilt-max-20"])
def test_lost_vehicle_ends_diverged_exit_3_with_its_files(capsys, tmp_path, sets):
    rc, err = _run_cli(capsys, tmp_path, *sets)
    assert rc == 3
    assert "position error exceeded" in err and err.count("\n") == 1
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "diverged"
    t_fail = float(re.search(r"at t = ([0-9.]+) s", m["message"]).group(1))
    assert 0.0 < t_fail < m["duration_s"]
    header, data = _trajectory(tmp_path)
    assert data[-1, header.index("t")] == pytest.approx(t_fail, abs=1e-9)
    # the failing (last) row is beyond the limit or the speed limit, every row before within
    sc = rotorlab.load_scenario("tilt-stabilize", list(sets))
    pos = data[:, [header.index(c) for c in ("x", "y", "z")]]
    ref = data[:, [header.index(c) for c in ("x_ref", "y_ref", "z_ref")]]
    vel = data[:, [header.index(c) for c in ("vx", "vy", "vz")]]
    err_m = np.linalg.norm(pos - ref, axis=1)
    speed = np.linalg.norm(vel, axis=1)
    lim = sc.max_position_error
    assert err_m[-1] > lim or speed[-1] > DEFAULT_MAX_SPEED
    assert np.all(err_m[:-1] <= lim) and np.all(speed[:-1] <= DEFAULT_MAX_SPEED)
    assert (tmp_path / "scenario.toml").is_file()


def test_default_position_error_limit():
    sc = rotorlab.load_scenario("tilt-stabilize")        # (3, 2, -4) from the origin
    assert sc.max_position_error == pytest.approx(10.0 * math.sqrt(29.0))
    near = sc.with_values(**{"reference.position": [1.0, 0.0, -1.0]})
    assert near.max_position_error == DEFAULT_POSITION_ERROR_FLOOR
    sc12 = rotorlab.load_scenario("tilt-stabilize", [STEP_12])
    assert sc12.max_position_error == pytest.approx(10.0 * math.hypot(12.0, 4.0))
    # a moving reference: its radius counts
    circle = rotorlab.load_scenario("tilt-circle")
    d = math.dist(circle.initial.position, circle.reference.position)
    assert circle.max_position_error == default_position_error(d + circle.reference.radius)
    # given: as given; inf: no limit
    assert sc.with_values(**{"limits.max_position_error_m": 7.0}).max_position_error == 7.0
    v = limits_vector(sc.with_values(**{"limits.max_position_error_m": math.inf}))
    assert v[L.LIM_POS_ERR_SQ] == math.inf
    assert limits_vector(sc)[L.LIM_SPEED_SQ] == DEFAULT_MAX_SPEED ** 2
    assert limits_vector(sc)[L.LIM_GROUND_Z] == math.inf     # no ground by default


def test_limits_are_validated():
    for kw in ({"max_position_error_m": 0.0}, {"max_speed_m_s": -1.0},
               {"max_position_error_m": math.nan}, {"ground_z_m": math.inf},
               {"max_speed_m_s": "fast"}):
        with pytest.raises(ConfigError):
            Limits(**kw)
    with pytest.raises(ConfigError, match="limits.max_speed_m_s"):
        rotorlab.load_scenario("tilt-stabilize", ["limits.max_speed_m_s=-3.0"])


def test_batch_default_limit_covers_its_farthest_target():
    sc = rotorlab.load_scenario("tilt-stabilize", ["duration=0.01"])
    R = np.tile(sc.reference_params, (2, 1))
    R[1, L.RP_POS0] = 400.0
    from rotorlab.sim.batch import prepare_batch
    lim = prepare_batch(sc, references=R).limits
    assert math.sqrt(lim[L.LIM_POS_ERR_SQ]) >= 10.0 * 400.0


def _free_fall(ground: float, duration: float = 1.0) -> rotorlab.SimResult:
    vehicle = rotorlab.load_preset("paper2")
    return rotorlab.simulate(vehicle, rotorlab.OpenLoop(), rotorlab.Setpoint(),
                             initial=rotorlab.Initial(rotor_speed=0.0), duration=duration,
                             limits=Limits(ground_z_m=ground), progress=False)


def test_free_fall_crashes_into_the_ground_when_the_analytic_fall_says():
    res = _free_fall(0.5)
    assert res.status is Status.CRASHED
    g = res.scenario.vehicle.g
    t_hit = math.sqrt(2.0 * 0.5 / g)
    dt = res.scenario.dt
    assert abs(res.steps * dt - t_hit) <= dt
    assert res.steps == math.ceil(t_hit / dt)       # the first step below the ground
    assert res.x[-1, L.PZ] > 0.5 and np.all(res.x[:-1, L.PZ] <= 0.5)
    assert res.t[-1] == pytest.approx(res.steps * dt)
    # without a ground the same fall is never crashed (and within the speed limit: ok)
    assert _free_fall_no_ground().status is Status.OK


def _free_fall_no_ground() -> rotorlab.SimResult:
    vehicle = rotorlab.load_preset("paper2")
    return rotorlab.simulate(vehicle, rotorlab.OpenLoop(), rotorlab.Setpoint(),
                             initial=rotorlab.Initial(rotor_speed=0.0), duration=1.0,
                             progress=False)


def test_crashed_exits_3_with_files(capsys, tmp_path):
    # from 4 m up to a target 1 m up, through a ground 2 m up (NED: z = -2)
    rc, err = _run_cli(capsys, tmp_path, "limits.ground_z_m=-2.0",
                       "initial.position=[0.0,0.0,-4.0]", "reference.position=[0.0,0.0,-1.0]",
                       "reference.attitude_deg=[0.0,0.0,0.0]")
    assert rc == 3 and "ground plane" in err
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "crashed"
    header, data = _trajectory(tmp_path)
    z = data[:, header.index("z")]
    assert z[-1] > -2.0 and np.all(z[:-1] <= -2.0) and len(z) > 10


def test_speed_limit_ends_diverged():
    # a free fall passes 5 m/s at t = 5 / g, well within the default position error limit
    vehicle = rotorlab.load_preset("paper2")
    res = rotorlab.simulate(vehicle, rotorlab.OpenLoop(), rotorlab.Setpoint(),
                            initial=rotorlab.Initial(rotor_speed=0.0), duration=1.0,
                            limits=Limits(max_speed_m_s=5.0), progress=False)
    assert res.status is Status.DIVERGED
    t_5 = 5.0 / vehicle.g
    assert abs(res.steps * res.scenario.dt - t_5) <= res.scenario.dt


def test_reference_1e308_away_is_never_ok():
    # the attitude controller ignores the position: the error itself (1e308 m) fails it
    sc = rotorlab.load_scenario("smc-attitude", ["reference.position=[1e308,0.0,0.0]",
                                                 "duration=0.5"])
    res = rotorlab.simulate(sc, progress=False)
    assert res.status in (Status.NONFINITE, Status.DIVERGED)
    # the position controllers' diagnostics (lyapunov_V) overflow: nonfinite
    sc = rotorlab.load_scenario("smc-waypoint", ["reference.position=[1e308,0.0,0.0]",
                                                 "duration=0.5"])
    res = rotorlab.simulate(sc, progress=False)
    assert res.status in (Status.NONFINITE, Status.DIVERGED)
    assert res.steps <= 1
    sc = rotorlab.load_scenario("tilt-stabilize", ["reference.position=[1e308,0.0,0.0]",
                                                   "duration=0.5"])
    assert rotorlab.simulate(sc, progress=False).status in (Status.NONFINITE,
                                                           Status.DIVERGED)


def test_a_diverging_vehicle_does_not_change_its_neighbours():
    # with tilt_max 20 deg the paper's target is lost (after about 2.1 s), small level steps
    # are not: lanes that fail amid lanes that fly on
    sc = rotorlab.load_scenario("tilt-stabilize", ["duration=4.0", TILT_20, NO_FLIP])
    n = 6
    R = np.tile(sc.reference_params, (n, 1))
    R[1, L.RP_POS0:L.RP_POS0 + 3] = (12.0, 0.0, -4.0)
    R[2, 0:3] = (0.5, 0.0, -0.5)
    R[3, 0:6] = (0.5, 0.0, -0.5, 0.0, 0.0, 0.0)
    R[4, 0:6] = (1.0, 1.0, -1.0, 0.0, 0.0, 0.3)
    lim = dataclasses.replace(sc.limits, max_position_error_m=30.0)
    batch = rotorlab.simulate_batch(sc, references=R, record="full", limits=lim)
    st = batch.statuses()
    assert [s.name for s in st] == ["DIVERGED", "DIVERGED", "OK", "OK", "OK", "DIVERGED"]
    for b in range(n):
        ref = rotorlab.Setpoint(position=tuple(R[b, 0:3]), attitude=tuple(R[b, 3:6]))
        alone = rotorlab.simulate(sc, reference=ref, limits=lim, progress=False)
        assert alone.status is st[b]
        assert alone.steps == batch.steps[b]
        m = int(batch.n_recorded[b])
        assert np.array_equal(alone.x, batch.x[b, :m])
        assert np.array_equal(alone.aux, batch.aux[b, :m])
        assert np.array_equal(alone.x[-1], batch.final_state[b])
