"""LQR of the conventional quadrotor and LQI of both vehicles (``rotorlab.control.lqr``,
``rotorlab.control.lqi``).

Each claim is checked against a computation that does not go through the code under test:
the design models against the plant's own linearisation (``rotorlab.linearize``, inputs
the body wrench) and against matrices written out here; the gains against python-control's
``lqr`` on those matrices; the closed-loop poles of the full nonlinear plant with the
compiled law in the loop (``rotorlab.linearize_closed_loop``) against ``eig(A - B K)`` of
the same; the steady state under a mass error against the offset ``dm g / k_z`` worked
out here; the integrator and its anti-windup against one forward-Euler step computed here.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.control import lqr
from rotorlab.control.base import one_lane
from rotorlab.group import G_AUX, G_CS, at

from cli_call import call
from test_linear import mismatch

control = pytest.importorskip("control")

P1 = rl.load_preset("paper1")        # conventional
P2 = rl.load_preset("paper2")        # tilt-rotor
ORDER = ("x", "vx", "y", "vy", "z", "vz", "phi", "p", "theta", "q", "psi", "r")
"""The controllers' error order in ``rotorlab.linearize``'s state names (at hover the body
rates are the Euler rates)."""
CONV_WEIGHTS = dict(q_position=(4.0,) * 6, q_attitude=(15.0, 2.8, 15.0, 2.8, 1.0, 1.0),
                    r_attitude=(100.0,) * 3)


def hover_plant(v: rl.VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """The conventional vehicle's plant at level hover, yaw 0, from ``rl.linearize`` with
    wrench inputs ``Fz, Mx, My, Mz``, in the controllers' state order, inputs
    ``[dT, Mx, My, Mz]`` (``dT = -dFz``)."""
    lm = rl.linearize(v, rl.ModelOptions(), rl.trim(v), inputs="wrench")
    rows = [lm.state_names.index(n) for n in ORDER]
    A = lm.A[np.ix_(rows, rows)]
    B = lm.B[rows][:, [lm.input_names.index(n) for n in ("Fz", "Mx", "My", "Mz")]]
    B[:, 0] *= -1.0
    return A, B


def augment(A: np.ndarray, B: np.ndarray, rows: list[int]) -> tuple[np.ndarray, np.ndarray]:
    n, k = A.shape[0], len(rows)
    Aa = np.block([[A, np.zeros((n, k))], [np.zeros((k, n + k))]])
    for i, r in enumerate(rows):
        Aa[n + i, r] = 1.0
    return Aa, np.vstack([B, np.zeros((k, B.shape[1]))])


def double_integrators(b: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    A = np.zeros((6, 6))
    B = np.zeros((6, 3))
    for i in range(3):
        A[2 * i, 2 * i + 1] = 1.0
        B[2 * i + 1, i] = b[i]
    return A, B


def designs(config: rl.LQRConfig, v: rl.VehicleParams) -> dict[str, tuple[np.ndarray, ...]]:
    """``(A, B, Q, R)`` of every loop, built here; integrals appended for an LQI."""
    qi = getattr(config, "q_integral", None)
    if v.tilt_max == 0.0:
        A, B = hover_plant(v)
        Q = np.diag(config.q_position + config.q_attitude)
        R = np.diag((config.r_position[2],) + config.r_attitude)
        if qi is not None:
            A, B = augment(A, B, [0, 2, 4, 10])
            Q = np.diag(np.diag(Q).tolist() + list(qi))
        return {"hover": (A, B, Q, R)}
    Ap, Bp = double_integrators((1 / v.mass,) * 3)
    At, Bt = double_integrators((1 / v.ixx, 1 / v.iyy, 1 / v.izz))
    Qp, Qt = np.diag(config.q_position), np.diag(config.q_attitude)
    if qi is not None:
        Ap, Bp = augment(Ap, Bp, [0, 2, 4])
        At, Bt = augment(At, Bt, [4])
        Qp, Qt = np.diag(config.q_position + qi[:3]), np.diag(config.q_attitude + qi[3:])
    return {"position": (Ap, Bp, Qp, np.diag(config.r_position)),
            "attitude": (At, Bt, Qt, np.diag(config.r_attitude))}


def packed_gains(C: np.ndarray, conventional: bool, integral: bool) -> dict[str, np.ndarray]:
    """The gains as the compiled law reads them from a controller vector."""
    if conventional:
        K = C[lqr.CONV_SLOTS["k"].slice].reshape(4, 16)
        return {"hover": K if integral else K[:, :12]}
    Kp = C[lqr.SLOTS["k_position"].slice].reshape(3, 6)
    Kt = C[lqr.SLOTS["k_attitude"].slice].reshape(3, 6)
    if integral:
        ki = C[lqr.C_KINT:lqr.C_KINT + 4]
        Kp = np.hstack([Kp, np.diag(ki[:3])])
        Kt = np.hstack([Kt, [[0.0], [0.0], [ki[3]]]])
    return {"position": Kp, "attitude": Kt}


CASES = [("lqr-conventional", P1, rl.LQRConfig(**CONV_WEIGHTS)),
         ("lqr-conventional-paper", P1, rl.LQRConfig()),
         ("lqi-conventional", P1, rl.LQIConfig(**CONV_WEIGHTS)),
         ("lqi-tilt", P2, rl.LQIConfig()),
         ("lqi-tilt-weights", P2, rl.LQIConfig(q_integral=(3.0, 50.0, 7.0, 0.5),
                                                r_position=(2.0, 0.5, 1.0)))]


@pytest.mark.parametrize("name, v, config", CASES, ids=[c[0] for c in CASES])
def test_gains_equal_control_lqr_on_the_same_a_b_q_r(name, v, config):
    sc = rl.Scenario(vehicle=v, controller=config, reference=rl.Setpoint())
    got = packed_gains(sc.controller_vector(), v.tilt_max == 0.0,
                       isinstance(config, rl.LQIConfig))
    mine = designs(config, v)
    assert set(got) == set(mine)
    for loop, (A, B, Q, R) in mine.items():
        K, _, _ = control.lqr(A, B, Q, R)
        assert np.abs(got[loop] - K).max() <= 1e-7 * np.abs(K).max(), loop
        # the library's own design model is the one written out here
        lib = lqr.vehicle_loops(config, v)[loop]
        assert np.abs(lib.A - A).max() <= 1e-9 * max(1.0, np.abs(A).max())
        assert np.abs(lib.B - B).max() <= 1e-9 * np.abs(B).max()


CLOSED = [("lqr-conventional", P1, rl.LQRConfig(**CONV_WEIGHTS)),
          ("lqi-conventional", P1, rl.LQIConfig(**CONV_WEIGHTS)),
          ("lqi-tilt", P2, rl.LQIConfig())]


@pytest.mark.parametrize("name, v, config", CLOSED, ids=[c[0] for c in CLOSED])
def test_closed_loop_poles_of_the_full_plant_are_the_design_poles(name, v, config):
    # a yaw of 40 deg: the conventional law turns the errors into the heading frame
    sc = rl.Scenario(vehicle=v, controller=config, control_rate=500.0,
                     reference=rl.Setpoint(position=(1.0, -2.0, -3.0),
                                           attitude=(0.0, 0.0, math.radians(40.0))))
    lm = rl.linearize_closed_loop(sc)
    integral = isinstance(config, rl.LQIConfig)
    assert len(lm.state_names) == 12 + 4 * integral
    if integral:
        assert lm.state_names[12:] == ("int_ex", "int_ey", "int_ez", "int_epsi")
    want = np.concatenate([np.linalg.eigvals(A - B @ control.lqr(A, B, Q, R)[0])
                           for A, B, Q, R in designs(config, v).values()])
    assert mismatch(lm.poles(), want) <= 1e-6 * np.abs(want).max()


def test_lqi_removes_the_offset_of_a_mass_error_that_lqr_keeps():
    """A batch with the plant's mass drawn within +-15 %, the controller designed for the
    nominal vehicle, holding a hover setpoint it starts at: LQR settles ``dm g / k_z``
    below it (``k_z``: the vertical force per metre of z error), LQI on it."""
    ref = rl.Setpoint(position=(0.0, 0.0, -1.0))
    for v, weights in ((P1, CONV_WEIGHTS), (P2, {})):
        for config in (rl.LQRConfig(**weights), rl.LQIConfig(**weights)):
            sc = rl.Scenario(vehicle=v, controller=config, reference=ref, duration=10.0,
                             initial=rl.Initial(position=(0.0, 0.0, -1.0)))
            P = rl.perturbed_params(sc, 6, np.random.default_rng(7), mass=0.15)
            dm = P[:, L.P_MASS] - v.mass
            assert np.abs(dm).max() > 0.05 * v.mass
            res = rl.simulate_batch(sc, params=P)
            assert res.ok.all()
            err = res.final_state[:, :3] - np.array(ref.position)
            if isinstance(config, rl.LQIConfig):
                assert np.abs(err).max() < 1e-3, (v.name, err)
                continue
            A, B, Q, R = next(iter(designs(config, v).values()))
            K = control.lqr(A, B, Q, R)[0]
            # force up (-z) per metre of z error: conventional -dT; tilt-rotor -Fz
            k_z = -K[0, 4] if v.tilt_max == 0.0 else K[2, 4]
            np.testing.assert_allclose(err[:, 2], dm * v.g / k_z, rtol=2e-3)
            np.testing.assert_allclose(err[:, :2], 0.0, atol=1e-6)


def test_conventional_lqr_step_reaches_the_target():
    sc = rl.load_scenario("lqr-waypoint")
    assert rl.control.vehicle_kind(sc.vehicle) == "conventional"
    res = rl.simulate(sc)
    assert res.ok
    target = np.array(sc.reference.position)
    start = np.array(sc.initial.position)
    assert np.linalg.norm(target - start) > 2.0
    assert np.linalg.norm(res.x[-1, :3] - target) < 0.01
    i = np.searchsorted(res.t, 0.5 * sc.duration)
    assert np.abs(res.x[i:, :3] - target).max() < 0.05         # settled by half-time
    yaw = np.array([lqr_yaw(q) for q in res.x[-1:, L.QW:L.QZ + 1]])
    assert abs(yaw[0] - sc.reference.attitude[2]) < math.radians(0.1)


def lqr_yaw(q: np.ndarray) -> float:
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def test_lqi_waypoint_holds_the_target_against_a_steady_push():
    sc = rl.load_scenario("lqi-waypoint")
    assert sc.disturbances, "the scenario pushes the vehicle"
    target = np.array(sc.reference.position)
    res = rl.simulate(sc)
    assert res.ok and np.linalg.norm(res.x[-1, :3] - target) < 0.01
    lqr_weights = {f.name: getattr(sc.controller, f.name)
                   for f in dataclasses.fields(rl.LQRConfig)}
    plain = rl.simulate(dataclasses.replace(sc, controller=rl.LQRConfig(**lqr_weights)))
    assert plain.ok and np.linalg.norm(plain.x[-1, :3] - target) > 0.05


# --------------------------------------------------------------- the integrator itself

def _law_step(v: rl.VehicleParams, config: rl.LQIConfig, pos: tuple[float, ...],
              s0: np.ndarray) -> tuple[np.ndarray, int]:
    """One update of the compiled law from controller state ``s0``, the vehicle level and
    still at ``pos`` (m, NED) with its rotors at hover, the reference at ``(0, 0, -1)``:
    the new state and the allocation flags."""
    sc = rl.Scenario(vehicle=v, controller=config, reference=rl.Setpoint(
        position=(0.0, 0.0, -1.0)), control_rate=250.0, initial=rl.Initial(position=pos))
    r = np.zeros(L.NR)
    r[L.R_POS0 + 2] = -1.0
    G = one_lane(sc.x0, r, sc.params, sc.controller_vector())
    for k in range(4):
        G[at(G_CS + k, 0)] = s0[k]
    sc.controller_spec.law(G, 1)
    return (np.array([G[at(G_CS + k, 0)] for k in range(4)]),
            int(G[at(G_AUX + lqr.A_FLAGS, 0)]))


@pytest.mark.parametrize("v", [P1, P2], ids=["conventional", "tilt"])
def test_the_integrator_steps_the_errors_holds_while_saturated_and_clamps(v):
    h = 1.0 / 250.0
    s0 = np.array([0.1, -0.2, 0.05, 0.01])
    pos = (0.3, -0.1, -0.8)
    weights = CONV_WEIGHTS if v.tilt_max == 0.0 else {}
    s1, flags = _law_step(v, rl.LQIConfig(**weights), pos, s0)
    assert flags == 0
    np.testing.assert_allclose(s1, s0 + h * np.array([0.3, -0.1, 0.2, 0.0]), rtol=1e-12,
                               atol=1e-15)
    # 60 m below the target: the rotors saturate, and the integrals do not move
    s2, flags = _law_step(v, rl.LQIConfig(**weights), (0.3, -0.1, 59.0), s0)
    assert flags != 0
    np.testing.assert_array_equal(s2, s0)
    # each integral stays within integral_limit
    lim = 0.0101
    s3, flags = _law_step(v, rl.LQIConfig(integral_limit=lim, **weights), pos,
                          np.array([0.01, -0.01, 0.01, 0.0]))
    assert flags == 0
    np.testing.assert_allclose(s3, [lim, -lim, lim, 0.0], rtol=1e-12)
    # the LQR keeps no state
    s4, _ = _law_step(v, rl.LQRConfig(**weights), pos, np.zeros(4))
    np.testing.assert_array_equal(s4, 0.0)


# --------------------------------------------------------------- design and bad input

@pytest.mark.parametrize("name", ["lqr-waypoint", "lqi-waypoint"])
def test_design_prints_the_gains_and_poles_of_the_json(capsys, name):
    rc, out, err = call(capsys, "design", name, "--json")
    assert rc == 0
    d = json.loads(out)
    rc, text, err = call(capsys, "design", name)
    assert rc == 0 and err == ""
    sc = rl.load_scenario(name)
    lines = text.splitlines()
    for loop, K in d["lqr_gains"].items():
        A, B, Q, R = designs(sc.controller, sc.vehicle)[loop]
        np.testing.assert_allclose(K, control.lqr(A, B, Q, R)[0], rtol=1e-6, atol=1e-9)
        i = next(k for k, ln in enumerate(lines) if f"K_{loop}" in ln)
        shown = np.array([[float(x) for x in ln.split()] for ln in lines[i + 1:i + 5]])
        np.testing.assert_allclose(shown, K, atol=1e-4 * np.abs(K).max())
        assert "e_x" in lines[i] and "dT" in lines[i]
        poles = np.linalg.eigvals(A - B @ np.array(K))
        assert mismatch([complex(*p) for p in d["closed_loop_poles"][loop]], poles) < 1e-9
        assert any(f"closed-loop poles ({loop})" in ln for ln in lines)


@pytest.mark.parametrize("kw, key", [
    (dict(q_integral=(0.0, 1.0, 1.0, 1.0)), "q_integral"),
    (dict(q_integral=(1.0, 1.0, 1.0)), "q_integral"),
    (dict(integral_limit=0.0), "integral_limit"),
    (dict(r_attitude=(0.0, 1.0, 1.0)), "r_attitude"),
    (dict(q_position=(-1.0, 1.0, 1.0, 1.0, 1.0, 1.0)), "q_position"),
])
def test_non_positive_weights_are_one_line_config_errors(kw, key):
    with pytest.raises(rl.ConfigError) as e:
        rl.LQIConfig(**kw)
    assert "\n" not in str(e.value) and key in str(e.value)


@pytest.mark.parametrize("name, setting, key", [
    ("lqi-waypoint", "controller.r_attitude=[0,1,1]", "controller.r_attitude"),
    ("lqi-waypoint", "controller.q_integral=[1,-1,1,1]", "controller.q_integral"),
    ("lqi-waypoint", "controller.integral_limit=-1", "controller.integral_limit"),
    ("lqi-waypoint", "controller.r_position=[1,1,0]", "controller.r_position"),
    # no weight on position: no stabilising solution (LQI's integral weights would give one)
    ("lqr-waypoint", "controller.q_position=[0,0,0,0,0,0]", "controller.q_position"),
])
def test_bad_conventional_config_exits_2_with_one_line(capsys, tmp_path, name, setting, key):
    rc, _, err = call(capsys, "run", name, "--set", setting, "--duration", "0.1",
                      "--out", str(tmp_path / "out"), "--no-plots")
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err and key in err, err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------- bench --controller

def test_bench_controller_reports_its_batch_rate_beside_the_baseline(capsys, monkeypatch):
    from rotorlab import bench

    # a small batch instead of 10,000 vehicles: the figures' bookkeeping, not the speed
    monkeypatch.setattr(bench, "BATCHES", (64,))
    monkeypatch.setattr(bench, "STEPS", {True: {64: (20, 3)}, False: {64: (20, 3)}})
    rc, out, err = call(capsys, "bench", "--controller", "lqi", "--quick", "--json")
    assert rc == 0, err
    res = json.loads(out)
    assert res["controller"] == "lqi" and res["vehicles"] == 64
    for kind, baseline in (("tilt", "LQR"), ("conventional", "SMC")):
        r = res[kind]
        assert r["ok"] == 64 and baseline in r["numpy_baseline"]
        assert r["ratio_to_numpy"] == pytest.approx(
            r["batch_vehicle_steps_per_s"] / r["numpy_batch_vehicle_steps_per_s"])
        assert r["ratio_to_paper_controller"] == pytest.approx(
            r["batch_vehicle_steps_per_s"] / r["paper_batch_vehicle_steps_per_s"])
    assert res["conventional"]["scenario"] == "lqi-waypoint without disturbances"
    assert res["tilt"]["scenario"] == "tilt-stabilize with lqi defaults"
    for name in ("nope", "external"):
        rc, out, err = call(capsys, "bench", "--controller", name)
        assert rc == 2 and out == "" and err.count("\n") == 1 and "--controller" in err


def test_conventional_feedforward_tilts_for_the_reference_acceleration():
    """On the reference, tilted as the hover model says a horizontal acceleration needs
    (``ddx = -g theta``, ``ddy = g phi`` in the heading frame), the LQR with feedforward
    asks for no moment and the weight's thrust; without it, it pulls back to level."""
    from rotorlab.frames import euler_to_quat

    a_world, yaw = np.array([0.8, -0.5]), math.radians(30.0)
    c, s = math.cos(yaw), math.sin(yaw)
    a_h = np.array([c * a_world[0] + s * a_world[1], -s * a_world[0] + c * a_world[1]])
    phi, theta = a_h[1] / P1.g, -a_h[0] / P1.g
    aux = {}
    for ff in (True, False):
        sc = rl.Scenario(vehicle=P1, reference=rl.Setpoint(),
                         controller=rl.LQRConfig(feedforward=ff, **CONV_WEIGHTS))
        x = sc.x0
        x[L.QW:L.QZ + 1] = euler_to_quat(phi, theta, yaw)
        r = np.zeros(L.NR)
        r[L.R_ACC0:L.R_ACC0 + 2] = a_world
        r[L.R_ATT0 + 2] = yaw
        u, aux[ff] = np.empty(L.NU), np.empty(L.NAUX)
        lqr.lqr_control(x, r, sc.params, sc.controller_vector(), u, aux[ff])
    np.testing.assert_allclose(aux[True][3:6], 0.0, atol=1e-12)
    assert aux[True][2] == pytest.approx(-P1.mass * P1.g, rel=1e-12)
    assert np.abs(aux[False][3:5]).max() > 1e-3
