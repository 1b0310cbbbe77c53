"""Paper 2's LQR pose control of the tilt-rotor (``rotorlab.control.lqr``): the gains against
scipy's CARE solution and against the closed form of a double integrator, the closed-loop
poles, and the claims of the built-in ``tilt-*`` scenarios.

Closed form. One axis of eq. 17-21 is ``x1' = x2, x2' = b u`` with ``Q = diag(q1, q2)``,
``R = r``. Writing ``P = [[p1, p2], [p2, p3]]``, the Riccati equation
``A'P + PA - P B R^-1 B' P + Q = 0`` reads, entry by entry,

    (1,1):  q1 - b^2 p2^2 / r = 0                 ->  p2 = sqrt(q1 r) / b
    (1,2):  p1 - b^2 p2 p3 / r = 0                ->  p1 = b^2 p2 p3 / r
    (2,2):  2 p2 + q2 - b^2 p3^2 / r = 0          ->  p3 = sqrt(r (2 p2 + q2)) / b

(the positive roots make ``P`` positive definite), and ``K = R^-1 B' P = (b / r) [p2, p3]``:

    K = [sqrt(q1 / r),  sqrt(q2 / r + 2 sqrt(q1 / r) / b)].

The closed loop ``s^2 + b K2 s + b K1`` has both roots in the left half plane for any
positive ``b, K1, K2``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import scipy.linalg

from rotorlab.analysis.metrics import compute_metrics
from rotorlab.control.design import design_report
from rotorlab.control.lqr import (PAPER_Q_ATT, PAPER_Q_POS, PAPER_R, LQRConfig,
                                  attitude_model, closed_loop_poles, lqr_gain, position_model)
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.simulate import SimResult, simulate

AXES = ("x", "y", "z", "phi", "theta", "psi")
MASS, IXX, IZZ = 1.38, 0.0298, 0.571


@functools.lru_cache(maxsize=None)
def run(name: str, *sets: str) -> tuple[SimResult, dict]:
    res = simulate(load_scenario(name, list(sets)))
    return res, compute_metrics(res)


def closed_form_gain(q1: float, q2: float, r: float, b: float) -> np.ndarray:
    k1 = math.sqrt(q1 / r)
    return np.array([k1, math.sqrt(q2 / r + 2.0 * k1 / b)])


# ----------------------------------------------------------------------------- design

WEIGHTS = [
    (PAPER_Q_POS, PAPER_R, "position"),
    (PAPER_Q_ATT, PAPER_R, "attitude"),
    ((4.0, 0.5, 100.0, 3.0, 0.2, 7.0), (0.3, 2.0, 10.0), "position"),
    ((1.0, 1e-3, 50.0, 9.0, 2.0, 0.0), (5.0, 0.01, 1.0), "attitude"),
]


@pytest.mark.parametrize("q, r, loop", WEIGHTS)
def test_lqr_gain_equals_scipy_care_solution_and_the_double_integrator_closed_form(q, r, loop):
    A, B = position_model(MASS) if loop == "position" else attitude_model(IXX, 0.031, IZZ)
    Q, R = np.diag(q), np.diag(r)
    K, P = lqr_gain(A, B, Q, R)
    assert K.shape == (3, 6)
    # the CARE of eq. 23 (corrected) holds for the library's P, which is symmetric pos. def.
    residual = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    assert np.max(np.abs(residual)) < 1e-8 * max(1.0, np.max(np.abs(P)))
    np.testing.assert_allclose(P, P.T, atol=1e-10 * np.max(np.abs(P)))
    assert np.all(np.linalg.eigvalsh(0.5 * (P + P.T)) > 0.0)
    # scipy's own CARE solution gives the same gain
    P_ref = scipy.linalg.solve_continuous_are(A, B, Q, R)
    np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ P_ref), rtol=1e-9, atol=1e-12)
    # each axis is decoupled and equals the closed form of the double integrator
    for i in range(3):
        b = B[2 * i + 1, i]
        expected = np.zeros(6)
        expected[2 * i:2 * i + 2] = closed_form_gain(q[2 * i], q[2 * i + 1], r[i], b)
        np.testing.assert_allclose(K[i], expected, rtol=1e-8, atol=1e-10)


def test_paper_weights_give_the_printed_gain_values():
    Kp, Kt = LQRConfig().gains(MASS, IXX, IXX, IZZ)
    # eq. 25 weights: sqrt(81.7) = 9.0388, sqrt(12.4 + 2 * 9.0388 * 1.38) = 6.1112
    np.testing.assert_allclose(Kp[0, :2], [9.0388, 6.1112], atol=1e-4)
    np.testing.assert_allclose(Kt[0, :2], [3.8730, 1.7409], atol=1e-4)
    np.testing.assert_allclose(Kt[2, 4:], [3.8730, 2.6876], atol=1e-4)  # I_zz = 0.571


@pytest.mark.parametrize("izz", [IZZ, 0.0571])
def test_closed_loop_poles_are_in_the_left_half_plane_and_match_the_characteristic_polynomial(
        izz):
    cfg = LQRConfig()
    poles = closed_loop_poles(cfg, MASS, IXX, IXX, izz)
    Kp, Kt = cfg.gains(MASS, IXX, IXX, izz)
    for key, K, bs in (("position", Kp, (1 / MASS,) * 3),
                       ("attitude", Kt, (1 / IXX, 1 / IXX, 1 / izz))):
        p = np.asarray(poles[key])
        assert p.shape == (6,) and np.all(p.real < 0.0)
        expected = np.concatenate([np.roots([1.0, b * K[i, 2 * i + 1], b * K[i, 2 * i]])
                                   for i, b in enumerate(bs)])
        # same roots: the same monic polynomial
        np.testing.assert_allclose(np.poly(p).real, np.poly(expected).real, rtol=1e-8)
        assert np.max(np.abs(np.poly(p).imag)) < 1e-8 * np.max(np.abs(np.poly(p)))


def test_design_report_of_tilt_stabilize_uses_the_scenario_weights_and_stable_poles():
    rep = design_report(load_scenario("tilt-stabilize"))
    Kp, Kt = LQRConfig().gains(MASS, IXX, IXX, IZZ)
    np.testing.assert_allclose(rep["lqr_gains"]["position"], Kp, rtol=1e-12)
    np.testing.assert_allclose(rep["lqr_gains"]["attitude"], Kt, rtol=1e-12)
    for poles in rep["closed_loop_poles"].values():
        assert all(re < 0.0 for re, _ in poles)


# ----------------------------------------------------------------------------- tilt-stabilize


def _check_settles(res: SimResult, m: dict, by: float = 2.5) -> None:
    """Every axis inside its 2 % band by ``by`` s and stays there; overshoot < 5 %;
    final error < 1e-3 (m or rad)."""
    assert res.ok
    values = np.column_stack([res.position, res.euler])
    targets = res.r[-1, [0, 1, 2, 9, 10, 11]]
    late = res.t >= by
    for j, ax in enumerate(AXES):
        step = targets[j] - values[0, j]
        assert abs(step) > 0.1, ax  # every axis really moves
        err = values[:, j] - targets[j]
        assert np.max(np.abs(err[late])) <= 0.02 * abs(step), ax
        overshoot = max(0.0, float(np.max(err * math.copysign(1.0, step)))) / abs(step)
        assert overshoot < 0.05, ax
        assert abs(err[-1]) < 1e-3, ax
        assert m[ax]["settling_time_s"] < by and m[ax]["overshoot_pct"] < 5.0


def test_tilt_stabilize_settles_every_axis_within_2pct_by_2_5s_without_overshoot():
    res, m = run("tilt-stabilize")
    _check_settles(res, m)


def test_tilt_stabilize_hovers_still_at_a_non_zero_attitude_on_tilted_rotors():
    res, _ = run("tilt-stabilize")
    np.testing.assert_allclose(np.degrees(res.euler[-1]), [10.0, 15.0, 20.0], atol=1e-4)
    np.testing.assert_allclose(res.position[-1], [3.0, 2.0, -4.0], atol=1e-6)
    assert np.linalg.norm(res.x[-1, 3:6]) < 1e-6  # world velocity
    assert np.linalg.norm(res.x[-1, 10:13]) < 1e-6  # body rates
    tilts = np.degrees(res.x[-1, 17:21])
    assert np.all(np.abs(tilts) > 5.0)  # the rotors, not the body, hold it up at an angle
    # still for the last 2 s: rotor speeds and tilts constant
    hold = res.t >= 8.0
    assert np.ptp(res.x[hold, 13:21], axis=0).max() < 1e-4


@pytest.mark.parametrize("override", ["vehicle_overrides.arm_length=0.2",
                                      "vehicle_overrides.arm_length=0.3",
                                      "vehicle_overrides.izz=0.0571"])
def test_tilt_stabilize_converges_for_arm_length_0_2_to_0_3_m_and_izz_0_0571(override):
    res, m = run("tilt-stabilize", override)
    key, value = override.split("=")
    v = res.scenario.vehicle
    assert getattr(v, key.split(".")[1]) == float(value)
    _check_settles(res, m)


# ----------------------------------------------------------------------------- tilt-circle


def _position_error(res: SimResult) -> np.ndarray:
    return np.linalg.norm(res.position - res.r[:, 0:3], axis=1)


def test_tilt_circle_position_error_after_8s_below_0_1m_without_feedforward():
    res, _ = run("tilt-circle")
    assert res.ok
    pe = _position_error(res)
    late = res.t >= 8.0
    assert np.max(pe[late]) < 0.1
    # measured 0.075 m: the paper's law lags the circle, which feed-forward removes
    assert np.max(pe[res.t >= 15.0]) > 0.05


def test_tilt_circle_ff_position_error_after_8s_below_1cm():
    res, _ = run("tilt-circle-ff")
    assert res.ok
    pe = _position_error(res)
    assert np.max(pe[res.t >= 8.0]) < 0.01
    assert np.max(pe[res.t >= 15.0]) < 1e-3


@pytest.mark.parametrize("name", ["tilt-circle", "tilt-circle-ff"])
def test_tilt_circle_holds_attitude_10_5_0_deg_within_half_a_degree_after_3s(name):
    res, _ = run(name)
    late = res.t >= 3.0
    # the reference circles from t = 5 s (r 5 m, period 20 s)
    ref = res.r[:, 0:3]
    assert np.ptp(ref[:, 0]) > 9.0 and np.ptp(ref[:, 1]) > 9.0
    err = np.degrees(res.euler[late]) - np.array([10.0, 5.0, 0.0])
    assert np.max(np.abs(err)) < 0.5


# ----------------------------------------------------------------------------- square wave


def test_tilt_attitude_square_holds_position_within_5cm_after_3s():
    res, _ = run("tilt-attitude-square")
    assert res.ok
    pe = _position_error(res)
    assert np.max(pe[res.t >= 3.0]) < 0.05
    # while the attitude swings by 20 deg at a time
    assert np.degrees(np.ptp(res.euler[res.t >= 3.0], axis=0)).min() > 19.0


def test_tilt_attitude_square_every_attitude_step_settles_within_2_5s():
    res, m = run("tilt-attitude-square")
    steps = m["attitude_steps"]
    # roll, pitch, yaw in turn: +A at the start of each period, -A at half, 0 at the end
    assert [s["axis"] for s in steps] == ["phi"] * 3 + ["theta"] * 3 + ["psi"] * 3
    np.testing.assert_allclose([s["t_start_s"] for s in steps],
                               [2, 6, 10, 10, 14, 18, 18, 22, 26], atol=1e-9)
    for s in steps:
        assert s["settled"] and s["settling_time_s"] < 2.5, s
        assert abs(s["step"]) > math.radians(9.0)
    # checked from the trajectory too: inside 2 % of each step 2.5 s after its edge
    eul = res.euler
    j = {"phi": 0, "theta": 1, "psi": 2}
    for s in steps:
        a, b = s["t_start_s"] + 2.5, s["t_start_s"] + 4.0  # the next edge is 4 s later
        sel = (res.t >= a) & (res.t < b - 1e-9)
        err = eul[sel, j[s["axis"]]] - s["target"]
        assert np.max(np.abs(err)) <= 0.02 * abs(s["step"])
