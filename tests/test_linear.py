"""Trim and linearisation (``rotorlab.trim``, ``rotorlab.linearize``,
``rotorlab.linearize_closed_loop``, ``rotorlab trim`` and ``rotorlab linearize``).

Each claim is checked against a computation that does not go through the code under test:
the trim by flying it open loop for 10 s and by the weight written out here; the Jacobians
against the hover's analytic Jacobian, derived here from the rotor geometry of
``docs/conventions.md``; the LQR gains against python-control's ``lqr``; the closed-loop
poles against the design model's and the issue's numbers, and SMC's against its
characteristic polynomial.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import cli
from rotorlab.control.lqr import attitude_model, position_model
from rotorlab.sim.integrate import integrate_open_loop

control = pytest.importorskip("control")

P2 = rl.load_preset("paper2-izz0571")
P1 = rl.load_preset("paper1")
STATES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def mismatch(got: np.ndarray, want: np.ndarray) -> float:
    """Largest distance between two sets of poles paired greedily, nearest first
    (repeated poles make any sort order fragile)."""
    left = list(np.asarray(got, dtype=complex))
    assert len(left) == len(want)
    worst = 0.0
    for z in want:
        k = int(np.argmin([abs(g - z) for g in left]))
        worst = max(worst, abs(left.pop(k) - z))
    return worst


# ------------------------------------------------------------------------------ trim

@pytest.mark.parametrize("vehicle, model, attitude_deg", [
    (P2, rl.ModelOptions(), (10.0, 15.0, 20.0)),
    (P2, rl.ModelOptions(), (50.0, 0.0, 0.0)),           # a tilt at its limit
    (P2, rl.ModelOptions(rotor_model="first_order", servo_model="second_order"),
     (-20.0, 10.0, -100.0)),
    (P1, rl.ModelOptions(), (0.0, 0.0, 30.0)),
    (P1, rl.ModelOptions(rotor_model="dc_motor"), (0.0, 0.0, 0.0)),
])
def test_trim_holds_the_state_for_10_s(vehicle, model, attitude_deg):
    att = np.radians(attitude_deg)
    op = rl.trim(vehicle, model, (1.0, 2.0, -3.0), att)
    R = rz(att[2]) @ ry(att[1]) @ rx(att[0])
    weight = vehicle.mass * vehicle.g
    # the rotors carry the weight and give no moment (checked against R written out here)
    assert np.allclose(R @ np.array(op.wrench[:3]), [0.0, 0.0, -weight], atol=1e-12 * weight)
    assert np.allclose(op.wrench[3:], 0.0, atol=1e-12)
    assert np.all(np.array(op.rotor_speed) <= vehicle.rotor_speed_max)
    assert np.all(np.abs(op.tilt) <= vehicle.tilt_max + 1e-15)
    xs = integrate_open_loop(op.x, op.u, rl.pack(vehicle, model), 1e-3, 10_000)
    assert np.abs(xs - op.x).max() <= 1e-9
    assert op.residual < 1e-12


def test_trim_takes_the_allocation_within_the_limits_and_stays_within_them_beyond():
    # level: the four rotors share the weight equally, vertical (by symmetry)
    op = rl.trim(P2)
    n = math.sqrt(P2.mass * P2.g / (4 * P2.k_f))
    assert np.allclose(op.rotor_speed, n, rtol=1e-13)
    assert np.allclose(op.tilt, 0.0, atol=1e-12)
    # roll 50 deg: the least-norm answer needs more than 60 deg on rotors 1 and 3; the trim
    # found within the limits puts one at the limit
    op = rl.trim(P2, attitude=np.radians([50.0, 0.0, 0.0]))
    assert math.isclose(np.max(np.abs(op.tilt)), P2.tilt_max, rel_tol=1e-9)


def test_a_trim_without_solution_says_why_in_one_line(capsys):
    # thrust: 4 rotors at 150 rad/s carry 4 k_f 150^2 of paper 1's weight
    slow = P1.with_values(rotor_speed_max=150.0)
    short = P1.mass * P1.g - 4 * P1.k_f * 150.0 ** 2
    with pytest.raises(rl.ConfigError) as e:
        rl.trim(slow)
    m = re.search(r"needs ([0-9.]+) N more thrust than the rotors can give at this attitude",
                  str(e.value))
    assert m and math.isclose(float(m[1]), short, rel_tol=1e-2), str(e.value)
    # tilt: roll 70 deg needs more than the 60 deg limit
    with pytest.raises(rl.ConfigError, match=r"tilt [0-9.]+ deg .* beyond tilt_max \(60 deg"):
        rl.trim(P2, attitude=np.radians([70.0, 0.0, 0.0]))
    with pytest.raises(rl.ConfigError, match="hovers only level"):
        rl.trim(P1, attitude=np.radians([5.0, 0.0, 0.0]))
    with pytest.raises(rl.ConfigError, match="upside down"):
        rl.trim(P2, attitude=np.radians([180.0, 0.0, 0.0]))
    # the command line: exit 2, one line naming the reason, no traceback
    assert cli.main(["trim", "paper2", "--attitude-deg", "70", "0", "0"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "beyond tilt_max" in err


# ------------------------------------------------------------------------------ linearize

def analytic_hover(v: rl.VehicleParams, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """A (12x12) and B (12x8, columns n1..n4, alpha1..alpha4) of the level hover at yaw
    ``psi``, from docs/conventions.md: thrust ``k_f n^2 Rz(a) [0, sin al, -cos al]``, drag
    torque ``s k_m n^2 Rz(a) [0, -sin al, cos al]`` at hub ``Rz(a) [l, 0, 0]``."""
    g, m, l = v.g, v.mass, v.arm_length
    n = math.sqrt(m * g / (4 * v.k_f))
    A = np.zeros((12, 12))
    A[0:3, 3:6] = np.eye(3)
    Rzp = rz(psi)
    A[3:6, 6] = Rzp @ [0.0, g, 0.0]            # d(R F)/dphi / m, F = [0, 0, -m g]
    A[3:6, 7] = Rzp @ [-g, 0.0, 0.0]           # d(R F)/dtheta / m
    A[6:9, 9:12] = np.eye(3)                   # Euler rates = body rates when level
    B = np.zeros((12, 8))
    inv_i = 1.0 / np.array([v.ixx, v.iyy, v.izz])
    for i, (a, s) in enumerate(zip(v.geometry.arm_angles, v.geometry.spins)):
        hub = rz(a) @ [l, 0.0, 0.0]
        d_n = 2 * n * v.k_f * (rz(a) @ [0.0, 0.0, -1.0])        # d thrust / d n
        q_n = 2 * n * s * v.k_m * (rz(a) @ [0.0, 0.0, 1.0])
        d_a = n * n * v.k_f * (rz(a) @ [0.0, 1.0, 0.0])          # d thrust / d alpha
        q_a = n * n * s * v.k_m * (rz(a) @ [0.0, -1.0, 0.0])
        for col, f, q in ((i, d_n, q_n), (4 + i, d_a, q_a)):
            B[3:6, col] = Rzp @ f / m
            B[9:12, col] = inv_i * (np.cross(hub, f) + q)
    return A, B


def test_the_jacobian_at_hover_is_the_analytic_one_and_b_is_not_zero_with_ideal_actuators():
    psi = math.radians(30.0)
    lm = rl.linearize(P2, rl.ModelOptions(), rl.trim(P2, attitude=(0.0, 0.0, psi)))
    A, B = analytic_hover(P2, psi)
    assert lm.state_names == STATES
    assert lm.input_names == tuple(f"n{i}_cmd" for i in range(1, 5)) + tuple(
        f"alpha{i}_cmd" for i in range(1, 5))
    assert np.abs(lm.A - A).max() <= 1e-9 * np.abs(A).max()
    assert np.abs(lm.B - B).max() <= 1e-9 * np.abs(B).max()
    assert np.abs(B).max() > 1.0                                 # not zero
    assert np.array_equal(lm.C, np.eye(12)) and not lm.D.any()
    assert np.allclose(lm.x_op[6:9], [0.0, 0.0, psi], atol=1e-15)


@pytest.mark.parametrize("vehicle, names", [
    (P2, ("Fx", "Fy", "Fz", "Mx", "My", "Mz")), (P1, ("Fz", "Mx", "My", "Mz"))])
def test_wrench_inputs_act_as_a_body_force_and_moment(vehicle, names):
    # through the allocation, a body wrench is exactly the rotors' (A A^+ = I; the inverse
    # mixer): dv/dF = R / m in the world, domega/dM = I^-1
    psi = math.radians(-40.0)
    lm = rl.linearize(vehicle, rl.ModelOptions(), rl.trim(vehicle, attitude=(0.0, 0.0, psi)),
                      inputs="wrench")
    assert lm.input_names == names and lm.input_units[names.index("Mx")] == "N m"
    B = np.zeros((12, 6))
    B[3:6, 0:3] = rz(psi) / vehicle.mass
    B[9:12, 3:6] = np.diag(1.0 / np.array([vehicle.ixx, vehicle.iyy, vehicle.izz]))
    B = B[:, [("Fx", "Fy", "Fz", "Mx", "My", "Mz").index(n) for n in names]]
    assert np.abs(lm.B - B).max() <= 1e-9 * np.abs(B).max()


def test_the_simplified_variant_names_its_euler_rates_and_integrates_them():
    model = rl.ModelOptions(variant="simplified", rigid_coupling=False, gyroscopic=False,
                            servo_reaction=False)
    lm = rl.linearize(P2, model, rl.trim(P2, model, attitude=np.radians([10.0, 5.0, 0.0])))
    assert lm.state_names[9:12] == ("phi_dot", "theta_dot", "psi_dot")
    assert np.allclose(lm.A[6:9, 9:12], np.eye(3), atol=1e-9)   # dTheta/dt = the slots


def test_to_statespace_without_python_control_says_how_to_install_it(monkeypatch):
    lm = rl.linearize(P2)
    monkeypatch.setitem(__import__("sys").modules, "control", None)
    with pytest.raises(ImportError, match=r"rotorlab\[control\]"):
        lm.to_statespace()


def test_actuator_dynamics_are_states_and_the_actuator_columns_move_to_a():
    model = rl.ModelOptions(rotor_model="first_order", servo_model="first_order")
    lm = rl.linearize(P2, model, rl.trim(P2, model))
    A, B = analytic_hover(P2, 0.0)
    names = STATES + tuple(f"n{i}" for i in range(1, 5)) + tuple(
        f"alpha{i}" for i in range(1, 5))
    assert lm.state_names == names
    tr, ts = P2.rotor_tau, P2.servo_tau
    full = np.zeros((20, 20))
    full[:12, :12], full[:12, 12:] = A, B
    full[12:16, 12:16] = -np.eye(4) / tr
    full[16:, 16:] = -np.eye(4) / ts
    inputs = np.zeros((20, 8))
    inputs[12:16, :4] = np.eye(4) / tr
    inputs[16:, 4:] = np.eye(4) / ts
    # a first-order servo moves at dalpha/dt = (alpha_c - alpha) / tau, d2alpha/dt2 =
    # -(dalpha/dt) / tau: gyroscopic torque J_p s n dalpha/dt (e_x x e_z) and servo reaction
    # -J_alpha d2alpha/dt2 e_x (docs/equations.md), e_x along the arm, e_z the rotor's axis
    n = math.sqrt(P2.mass * P2.g / (4 * P2.k_f))
    inv_i = 1.0 / np.array([P2.ixx, P2.iyy, P2.izz])
    for i, (a, s) in enumerate(zip(P2.geometry.arm_angles, P2.geometry.spins)):
        ex, ez = rz(a) @ [1.0, 0.0, 0.0], rz(a) @ [0.0, 0.0, 1.0]
        per_rate = P2.j_rotor * s * n * np.cross(ex, ez) + P2.j_tilt / ts * ex
        full[9:12, 16 + i] -= inv_i * per_rate / ts
        inputs[9:12, 4 + i] += inv_i * per_rate / ts
    assert np.abs(lm.A - full).max() <= 1e-9 * np.abs(full).max()
    assert np.abs(lm.B - inputs).max() <= 1e-9 * np.abs(inputs).max()


def test_lqr_gains_equal_control_lqr_on_the_linearised_plant():
    cfg = rl.LQRConfig()
    Kp, Kt = cfg.gains(P2.mass, P2.ixx, P2.iyy, P2.izz)
    Kp_c, _, _ = control.lqr(*position_model(P2.mass), np.diag(cfg.q_position),
                             np.diag(cfg.r_position))
    assert np.abs(Kp - Kp_c).max() <= 1e-9 * np.abs(Kp).max()
    # the attitude design model is the linearised plant's attitude block with moment inputs
    lm = rl.linearize(P2, rl.ModelOptions(), rl.trim(P2), inputs="wrench")
    rows = [lm.state_names.index(n) for n in ("phi", "p", "theta", "q", "psi", "r")]
    cols = [lm.input_names.index(n) for n in ("Mx", "My", "Mz")]
    A_att, B_att = lm.A[np.ix_(rows, rows)], lm.B[np.ix_(rows, cols)]
    assert np.allclose(A_att, attitude_model(P2.ixx, P2.iyy, P2.izz)[0], atol=1e-9)
    assert np.allclose(B_att, attitude_model(P2.ixx, P2.iyy, P2.izz)[1], rtol=1e-9)
    Kt_c, _, _ = control.lqr(A_att, B_att, np.diag(cfg.q_attitude), np.diag(cfg.r_attitude))
    assert np.abs(Kt - Kt_c).max() <= 1e-7 * np.abs(Kt).max()


def test_closed_loop_poles_of_the_full_plant_are_the_design_poles():
    sc = rl.Scenario(vehicle=P2, controller=rl.LQRConfig(),
                     reference=rl.Setpoint(position=(3.0, 2.0, -4.0)))
    lm = rl.linearize_closed_loop(sc)
    assert lm.controller == "lqr" and lm.input_names == rl.layout.REFERENCE_NAMES
    design = rl.closed_loop_poles(rl.LQRConfig(), P2.mass, P2.ixx, P2.iyy, P2.izz)
    want = np.concatenate([design["position"], design["attitude"]])
    got = lm.poles()
    assert mismatch(got, want) <= 1e-8 * np.abs(want).max()
    # the numbers given for paper 2 with I_zz = 0.0571, each to the digits given
    given = [(-2.214 + 1.283j, 3), (-2.214 - 1.283j, 3)] * 3 + [
        (-56.1, 1), (-56.1, 1), (-29.2, 1), (-2.322, 3), (-2.317, 3), (-2.317, 3)]
    left = list(got)
    for z, digits in given:
        k = int(np.argmin([abs(g - z) for g in left]))
        g = left.pop(k)
        assert round(g.real, digits) == z.real and round(g.imag, digits) == z.imag, (g, z)
    # python-control sees the same system, with the names
    ss = lm.to_statespace()
    assert mismatch(ss.poles(), got) <= 1e-9 * np.abs(got).max()
    assert tuple(ss.state_labels) == STATES and tuple(ss.input_labels) == lm.input_names


def test_smc_closed_loop_poles_follow_its_characteristic_polynomial():
    # per axis e'' = -(q/eps + k)(e' + alpha e) - alpha e' = -(s + c)(s + alpha), c = q/eps + k
    smc = rl.SMCConfig(boundary_layer=0.1)
    sc = rl.Scenario(vehicle=P1, controller=smc, reference=rl.Setpoint(position=(0, 0, -1)))
    got = np.sort(rl.linearize_closed_loop(sc).poles().real)
    c = smc.attitude.q / 0.1 + smc.attitude.k
    want = np.sort([-c] * 4 + [-smc.attitude.alpha] * 4 + [0.0] * 4)   # x, y left free
    assert np.allclose(got, want, atol=1e-6)
    # the paper's sign(S) has no derivative there: refused in one line
    with pytest.raises(rl.ConfigError, match="not differentiable"):
        rl.linearize_closed_loop(sc.with_values(**{"controller.boundary_layer": 0.0}))


def test_bad_arguments_are_config_errors():
    with pytest.raises(rl.ConfigError, match="inputs: must be one of"):
        rl.linearize(P2, inputs="forces")
    with pytest.raises(rl.ConfigError, match="u_op"):
        rl.linearize(P2, rl.ModelOptions(), np.zeros(rl.layout.NX))
    with pytest.raises(rl.ConfigError, match="position"):
        rl.trim(P2, position=(0.0, math.nan, 0.0))


# ------------------------------------------------------------------------------ CLI

def test_cli_trim_and_linearize_print_and_write_the_named_model(capsys, tmp_path):
    assert cli.main(["trim", "tilt-stabilize", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["attitude_deg"] == pytest.approx([10.0, 15.0, 20.0])
    op = rl.trim(P2.with_values(izz=0.571), attitude=np.radians([10.0, 15.0, 20.0]))
    assert data["rotor_speed_rad_s"] == pytest.approx(op.rotor_speed, rel=1e-12)
    out = tmp_path / "lin"
    assert cli.main(["linearize", "tilt-stabilize", "--set", "vehicle_overrides.izz=0.0571",
                     "--attitude-deg", "0", "0", "0", "--closed-loop", "--out",
                     str(out)]) == 0
    text = capsys.readouterr().out
    assert "closed loop with lqr" in text and "-56.1" in text
    with np.load(out / "linear_model.npz") as z:
        assert tuple(z["state_names"]) == STATES
        assert z["A"].shape == (12, 12) and z["B"].shape == (12, len(z["input_names"]))
        poles = np.linalg.eigvals(z["A"])
    csv = np.loadtxt(out / "poles.csv", delimiter=",", skiprows=1)
    assert np.allclose(np.sort_complex(csv[:, 0] + 1j * csv[:, 1]), np.sort_complex(poles))
    assert "| phi | rad |" in (out / "linear_model.md").read_text()
    assert cli.main(["linearize", "paper1", "--inputs", "wrench", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["input_names"] == ["Fz", "Mx", "My", "Mz"]
    assert cli.main(["linearize", "paper2", "--closed-loop"]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and "needs a scenario" in err
