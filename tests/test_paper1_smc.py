"""Paper 1's backstepping sliding-mode control (``rotorlab.control.smc``) in closed loop:
finite-time reaching of the sliding surfaces within the bound of ``dS/dt = -q sign(S) - k S``,
the decrease of the Lyapunov function, and the claims of the built-in ``smc-*`` scenarios.

Diagnostics columns of an SMC run (``SimResult.aux``):
``[S_phi, S_theta, S_psi, S_x, S_y, S_z, V, flags]``.

Reaching time: with ``dS/dt = -q sign(S) - k S`` and ``S(0) = S0``,
``|S(t)| = (|S0| + q/k) exp(-k t) - q/k``, which is zero at
``t_r = (1/k) ln(1 + k |S0| / q)``. Sampled at the 1 kHz control rate, ``|S|`` then chatters
within a few ``q dt`` of zero (each update moves ``S`` by about ``q dt``).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from rotorlab.analysis.metrics import compute_metrics
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.simulate import SimResult, simulate

S_PHI, S_THETA, S_PSI, S_X, S_Y, S_Z, V_COL, FLAGS_COL = range(8)
FAST = "output.sample_period=0.001"  # record every control update
WAYPOINT = np.array([2.0, 1.0, -3.0])
PAPER_GAINS_XY = ("controller.xy.k=5.0", "controller.xy.q=1.0", "controller.xy.alpha=3.0")


@functools.lru_cache(maxsize=None)
def run(name: str, *sets: str) -> tuple[SimResult, dict]:
    res = simulate(load_scenario(name, list(sets)))
    return res, compute_metrics(res)


def reaching_bound(s0: float, k: float, q: float) -> float:
    return math.log(1.0 + k * abs(s0) / q) / k


def reach_time(t: np.ndarray, s: np.ndarray, band: float) -> float:
    """Time from which ``|S| <= band`` holds to the end of the run (inf if never)."""
    outside = np.nonzero(np.abs(s) > band)[0]
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(s) - 1:
        return math.inf
    return float(t[outside[-1] + 1])


# ----------------------------------------------------------------------------- reaching

# Initial pose with no actuator limit hit at any time (checked below), so the closed loop is
# the one the reaching-time argument is about: 10/-8/15 deg and 0.2 m below the set-point.
UNSATURATED = ("initial.attitude_deg=[10.0,-8.0,15.0]", "initial.position=[0.0,0.0,-0.8]")


def test_sliding_variables_start_at_minus_alpha_times_the_tracking_error():
    res, _ = run("smc-attitude", FAST, *UNSATURATED)
    alpha = 3.0
    # at rest: S = dx - dx_d - alpha (x_d - x) = alpha (x - x_d)
    expected = {S_PHI: math.radians(10.0), S_THETA: math.radians(-8.0),
                S_PSI: math.radians(15.0), S_Z: -0.8 - (-1.0)}
    for j, err in expected.items():
        assert res.aux[0, j] == pytest.approx(alpha * err, rel=1e-9)


def test_sliding_variables_reach_zero_no_later_than_the_reaching_time_bound():
    res, _ = run("smc-attitude", FAST, *UNSATURATED)
    sc = res.scenario
    assert res.ok
    assert np.all(res.aux[:, FLAGS_COL] == 0)  # no rotor floor or limit: unconstrained loop
    for j, gains in ((S_PHI, sc.controller.attitude), (S_THETA, sc.controller.attitude),
                     (S_PSI, sc.controller.attitude), (S_Z, sc.controller.altitude)):
        s = res.aux[:, j]
        band = 3.0 * gains.q * sc.dt
        bound = reaching_bound(s[0], gains.k, gains.q)
        assert bound > 0.2  # a real reaching phase, not a start on the surface
        t_r = reach_time(res.t, s, band)
        assert t_r <= bound, (j, t_r, bound)
        assert t_r > 0.5 * bound  # and not trivially: |S| is outside the band before
        assert np.max(np.abs(s[res.t >= t_r])) <= band


def test_smc_attitude_as_shipped_reaches_the_surfaces_in_finite_time():
    # smc-attitude starts at 20/-15/30 deg: for the first tens of ms two rotors are asked for
    # negative thrust and are stopped (rotor_floor), and the resulting net rotor speed gives
    # a gyroscopic torque the controller does not model. So the per-axis bound is not a
    # theorem here (S_theta arrives at 0.358 s against its 0.319 s bound); still every S
    # reaches its band in finite time, before the largest bound of the three axes.
    res, _ = run("smc-attitude", FAST)
    sc = res.scenario
    g = sc.controller.attitude
    assert int(res.aux[0, FLAGS_COL]) & 8  # rotor_floor at the start
    bounds = [reaching_bound(res.aux[0, j], g.k, g.q) for j in (S_PHI, S_THETA, S_PSI)]
    for j in (S_PHI, S_THETA, S_PSI, S_Z):
        t_r = reach_time(res.t, res.aux[:, j], 3.0 * g.q * sc.dt)
        assert t_r <= max(bounds), (j, t_r)
    for j, b in zip((S_PHI, S_THETA, S_PSI), bounds):
        assert reach_time(res.t, res.aux[:, j], 3.0 * g.q * sc.dt) <= 1.15 * b


def test_lyapunov_function_never_increases_and_falls_by_orders_of_magnitude():
    res, _ = run("smc-attitude", FAST)
    V = res.aux[:, V_COL]
    # V = sum over phi, theta, psi, z of z1^2/2 + S^2/2: the initial attitude error alone
    a = np.radians([20.0, -15.0, 30.0])
    assert V[0] == pytest.approx(float(np.sum(0.5 * a ** 2 + 0.5 * (3.0 * a) ** 2)), rel=1e-9)
    dV = np.diff(V)
    assert np.max(dV) <= 1e-6 * V[0]  # non-increasing, up to the sign() chattering
    big = V[:-1] > 1e-4 * V[0]
    assert np.all(dV[big] < 0.0)  # strictly decreasing while V is not tiny
    assert V[-1] < 1e-5 * V[0]


# ----------------------------------------------------------------------------- scenarios


@pytest.mark.parametrize("name", ["smc-attitude", "smc-attitude-motor"])
def test_smc_attitude_settles_every_angle_within_1deg_by_2_5s_and_keeps_altitude(name):
    res, m = run(name)
    assert res.ok
    late = res.t >= 2.5
    err = np.degrees(np.abs(res.euler - res.r[:, 9:12]))
    assert np.max(err[0]) > 25.0  # it starts 30 deg off in yaw
    assert np.max(err[late]) < 1.0
    assert np.max(np.abs(res.position[:, 2] - (-1.0))) < 2e-3  # 1 m up, within 2 mm
    for ax in ("phi", "theta", "psi"):
        assert m[ax]["settled"] and m[ax]["settling_time_s"] < 2.5


@pytest.mark.parametrize("name", ["smc-waypoint", "smc-waypoint-motor"])
def test_smc_waypoint_ends_within_1cm_of_the_waypoint_with_yaw_30deg(name):
    res, m = run(name)
    assert res.ok
    assert np.linalg.norm(res.position[0] - WAYPOINT) > 3.0
    assert np.linalg.norm(res.position[-1] - WAYPOINT) < 0.01
    phi, theta, psi = np.degrees(res.euler[-1])
    assert psi == pytest.approx(30.0, abs=0.1)
    assert abs(phi) < 0.5 and abs(theta) < 0.5  # level again once there
    assert np.linalg.norm(res.x[-1, 3:6]) < 0.01


# measured position RMSE over the tracking phase (5-20 s): 0.2145 m (ideal rotors),
# 0.2139 m (DC motors); the slow x/y loop lags the 1 m/s helix
HELIX_RMSE_BOUND_M = 0.25


@pytest.mark.parametrize("name", ["smc-helix", "smc-helix-motor"])
def test_smc_helix_tracking_rmse_stays_below_the_measured_bound(name):
    res, m = run(name)
    assert res.ok
    tr = m["tracking"]
    assert tr["start_s"] == 5.0
    assert 0.1 < tr["position_rmse_m"] < HELIX_RMSE_BOUND_M
    assert tr["position_error_max_m"] < 0.3
    assert m["z"]["rmse"] < 1e-3  # the climb itself is tracked tightly
    # the error is a steady lag, not a divergence: the last 5 s are no worse than 5-10 s
    pe = np.linalg.norm(res.position - res.r[:, 0:3], axis=1)
    assert np.max(pe[res.t >= 15.0]) <= np.max(pe[(res.t >= 5.0) & (res.t < 10.0)]) + 1e-3


def _rotor_command_reversals(res: SimResult, t0: float) -> int:
    d = np.diff(res.u[res.t >= t0, :4], axis=0)
    s = np.sign(d)
    return int(np.sum(s[1:] * s[:-1] < 0))


def test_boundary_layer_removes_chattering_and_still_converges():
    sign, _ = run("smc-attitude", FAST)
    layer, m = run("smc-attitude", FAST, "controller.boundary_layer=0.05")
    assert layer.ok
    n_sign = _rotor_command_reversals(sign, 1.5)
    n_layer = _rotor_command_reversals(layer, 1.5)
    assert n_sign > 5000  # sign(S): the commands zig-zag at the control rate on the surface
    assert n_layer < 0.01 * n_sign
    err = np.degrees(np.abs(layer.euler - layer.r[:, 9:12]))
    assert np.max(err[layer.t >= 2.5]) < 1.0
    assert np.max(np.abs(layer.aux[layer.t >= 3.0, :6])) < 1e-6
    assert all(m[ax]["settling_time_s"] < 2.5 for ax in ("phi", "theta", "psi"))


def test_paper_gains_on_the_xy_loop_make_smc_waypoint_oscillate_instead_of_converge():
    good, m_good = run("smc-waypoint")
    bad, m_bad = run("smc-waypoint", *PAPER_GAINS_XY)
    xy = bad.scenario.controller.xy
    assert (xy.k, xy.q, xy.alpha) == (5.0, 1.0, 3.0)
    late = bad.t >= 10.0
    pe_bad = np.linalg.norm(bad.position - WAYPOINT, axis=1)
    pe_good = np.linalg.norm(good.position - WAYPOINT, axis=1)
    # measured: final error 4.0 m and overshoot 190 % (x) / 350 % (y) against 0.1 mm and
    # 0.01 % with the shipped x/y gains; the roll/pitch demand rides the 30 deg tilt limit
    assert np.max(pe_good[good.t >= 10.0]) < 0.01
    assert np.min(pe_bad[late]) > 0.5 and pe_bad[-1] > 1.0
    assert m_bad["x"]["overshoot_pct"] > 50.0 and m_bad["y"]["overshoot_pct"] > 50.0
    assert not m_bad["x"]["settled"] and not m_bad["y"]["settled"]
    assert np.degrees(np.max(np.abs(bad.euler[:, :2]))) > 25.0
    # altitude is a separate loop and still converges
    assert m_bad["z"]["settled"]
