"""The exact rotor groups (``model.rotor_group_inertia``).

The plant with the option against a nine-body Newton-Euler computation written here from
scratch (a base, four tilt groups, four rotors, each with its own mass, centre and inertia
tensor in its own frame); the total angular momentum of those nine bodies conserved while
rotors and servos move inside the vehicle; with the option off, every number as it was
before the option existed; and the option from a scenario's ``[model]`` table and ``--set``.

Conventions of the nine bodies, as the plant states them: body FRD axes; tilt group ``i``
turns about its arm ``e_x,i = Rz(a_i) e_x`` at ``dalpha_i/dt``, its frame is
``Rz(a_i) Rx(alpha_i)``; rotor ``i`` spins about that frame's z axis ``e_z,i`` at
``-s_i n_i`` relative to its group (``s_i = +1``: about ``-z``), so the air's drag torque on
it is ``+s_i k_m n_i^2 e_z,i``; thrust ``-k_f n_i^2 e_z,i`` at the hub. The preset's
``ixx, iyy, izz`` are the whole vehicle's with every tilt at zero.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from plant_states import rx, rz

from rotorlab import layout as L
from rotorlab import params
from rotorlab.errors import ConfigError
from rotorlab.geometry import RotorGeometry
from rotorlab.models import dynamics
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.integrate import integrate_open_loop

E3 = np.eye(3)


def quat_rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def parallel_axis(m: float, r: np.ndarray) -> np.ndarray:
    return m * (r @ r * E3 - np.outer(r, r))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


M_GROUP, M_ROTOR = 0.04, 0.03   # kg: tilt group and rotor masses (their centres at the hub)


def bodies(v: params.VehicleParams, x: np.ndarray, rates: dict[str, np.ndarray]) -> list:
    """The nine bodies at state ``x``: ``(mass, centre r, inertia in body axes, angular
    velocity omega_k, the part of domega_k/dt not proportional to the base's domega/dt)``,
    body axes, about each body's own centre; the vehicle's centre of mass at the origin."""
    g = v.geometry
    w = x[L.WX:L.WZ + 1]
    hubs = [rz(a) @ np.array([g.arm_length, 0.0, 0.0]) for a in g.arm_angles]
    m_base = v.mass - 4 * (M_GROUP + M_ROTOR)
    r_base = -sum((M_GROUP + M_ROTOR) * h for h in hubs) / m_base
    # the base: what the whole vehicle at zero tilt leaves
    i_base = (np.diag([v.ixx, v.iyy, v.izz]) - parallel_axis(m_base, r_base)
              - sum(parallel_axis(M_GROUP + M_ROTOR, h) for h in hubs)
              - sum(rz(a) @ np.diag([v.j_tilt, 0.0, 0.0]) @ rz(a).T for a in g.arm_angles)
              - sum(np.diag([0.0, 0.0, v.j_rotor]) for _ in hubs))
    assert np.linalg.eigvalsh(i_base).min() > 0.0
    out = [(m_base, r_base, i_base, w, np.zeros(3))]
    for i, a in enumerate(g.arm_angles):
        R = rz(a) @ rx(x[L.TILT0 + i])
        ex, ez = R[:, 0], R[:, 2]
        da, dda = rates["tilt_rate"][i], rates["tilt_acc"][i]
        n, dn, s = x[L.ROTOR0 + i], rates["rotor_acc"][i], g.spins[i]
        w_g = w + da * ex
        b_g = dda * ex + da * cross(w, ex)            # e_x turns with the base
        w_r = w_g - s * n * ez
        b_r = b_g - s * dn * ez - s * n * cross(w_g, ez)   # e_z turns with the group
        out.append((M_GROUP, hubs[i], R @ np.diag([v.j_tilt, 0.0, 0.0]) @ R.T, w_g, b_g))
        out.append((M_ROTOR, hubs[i], R @ np.diag([0.0, 0.0, v.j_rotor]) @ R.T, w_r, b_r))
    return out


def external(v: params.VehicleParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force and moment about the centre of mass of the air on the four rotors."""
    g = v.geometry
    F, M = np.zeros(3), np.zeros(3)
    for i, a in enumerate(g.arm_angles):
        R = rz(a) @ rx(x[L.TILT0 + i])
        n2 = x[L.ROTOR0 + i] ** 2
        f = -v.k_f * n2 * R[:, 2]
        F += f
        M += cross(rz(a) @ np.array([g.arm_length, 0.0, 0.0]), f)
        M += g.spins[i] * v.k_m * n2 * R[:, 2]
    return F, M


def newton_euler(v: params.VehicleParams, x: np.ndarray,
                 rates: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(domega/dt, body-axes acceleration of the centre of mass)`` of the nine bodies:
    ``sum_k [I_k domega_k + omega_k x I_k omega_k + r_k x m_k a_k] = M`` about the centre of
    mass, ``a_k = a + domega x r_k + omega x (omega x r_k)``, ``sum_k m_k a_k = F``."""
    w = x[L.WX:L.WZ + 1]
    F, M = external(v, x)
    A, b = np.zeros((3, 3)), M.copy()
    for m, r, I, wk, bk in bodies(v, x, rates):
        A += I + parallel_axis(m, r)                     # r x m (domega x r)
        b -= I @ bk + cross(wk, I @ wk) + m * cross(r, cross(w, cross(w, r)))
    return np.linalg.solve(A, b), F / v.mass


def momentum(v: params.VehicleParams, x: np.ndarray, rates: dict[str, np.ndarray]
             ) -> np.ndarray:
    """World-axes angular momentum of the nine bodies about the centre of mass."""
    w = x[L.WX:L.WZ + 1]
    H = sum(I @ wk + m * cross(r, cross(w, r)) for m, r, I, wk, _ in bodies(v, x, rates))
    return quat_rotation(x[L.QW:L.QZ + 1]) @ H


def actuator_rates(v: params.VehicleParams, model: params.ModelOptions, x: np.ndarray,
                   u: np.ndarray) -> dict[str, np.ndarray]:
    """The rotors' and servos' own models, written out (ideal, first order, second order
    with its rate limit)."""
    n, a, da = (x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4],
                x[L.TILT_RATE0:L.TILT_RATE0 + 4])
    nc, ac = u[L.CMD_ROTOR0:L.CMD_ROTOR0 + 4], u[L.CMD_TILT0:L.CMD_TILT0 + 4]
    z = np.zeros(4)
    dn = (nc - n) / v.rotor_tau if model.rotor_model == "first_order" else z
    rmax = v.tilt_rate_max
    if model.servo_model == "second_order":
        rate, acc = da, v.servo_wn ** 2 * (ac - a) - 2 * v.servo_zeta * v.servo_wn * da
        acc = np.where(((da >= rmax) & (acc > 0)) | ((da <= -rmax) & (acc < 0)), 0.0, acc)
    elif model.servo_model == "first_order":
        rate = (ac - a) / v.servo_tau
        acc = np.where(np.abs(rate) > rmax, 0.0, -rate / v.servo_tau)
        rate = np.clip(rate, -rmax, rmax)
    else:
        rate, acc = z, z
    return {"rotor_acc": dn, "tilt_rate": rate, "tilt_acc": acc}


def plant(x: np.ndarray, u: np.ndarray, P: np.ndarray) -> np.ndarray:
    dx = np.zeros(L.NX)
    dynamics.derivative(x, u, P, dx)
    return dx


def random_state(rng: np.random.Generator, v: params.VehicleParams
                 ) -> tuple[np.ndarray, np.ndarray]:
    x = np.zeros(L.NX)
    q = rng.normal(size=4)
    x[L.QW:L.QZ + 1] = q / np.linalg.norm(q)
    x[L.VX:L.VZ + 1] = rng.normal(0.0, 2.0, 3)
    x[L.WX:L.WZ + 1] = rng.normal(0.0, 2.0, 3)
    x[L.ROTOR0:L.ROTOR0 + 4] = rng.uniform(200.0, 650.0, 4)
    x[L.TILT0:L.TILT0 + 4] = rng.uniform(-v.tilt_max, v.tilt_max, 4)
    x[L.TILT_RATE0:L.TILT_RATE0 + 4] = rng.uniform(-0.8, 0.8, 4) * v.tilt_rate_max
    u = np.concatenate([rng.uniform(200.0, 650.0, 4),
                        x[L.TILT0:L.TILT0 + 4] + rng.uniform(-0.15, 0.15, 4)])
    return x, u


PAPER2 = params.load_preset("paper2")
SKEWED = PAPER2.with_values(  # heavy rotor groups, arms at no symmetry: off-diagonal I_b
    j_rotor=30 * PAPER2.j_rotor, j_tilt=30 * PAPER2.j_tilt,
    geometry=RotorGeometry(0.25, (0.1, 1.7, 3.0, 4.9), (1.0, -1.0, 1.0, -1.0)))
ACTUATORS = [("ideal", "ideal"), ("first_order", "first_order"),
             ("first_order", "second_order")]


@pytest.mark.parametrize("vehicle", [PAPER2, SKEWED], ids=["paper2", "skewed-heavy"])
@pytest.mark.parametrize("rotor, servo", ACTUATORS)
def test_plant_equals_nine_body_newton_euler(vehicle, rotor, servo):
    model = params.ModelOptions(rotor_model=rotor, servo_model=servo,
                                rotor_group_inertia=True)
    P = params.pack(vehicle, model)
    rng = np.random.default_rng(12)
    for _ in range(40):
        x, u = random_state(rng, vehicle)
        if rotor == "ideal":
            x[L.TILT_RATE0:L.TILT_RATE0 + 4] = 0.0
            u = np.concatenate([x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4]])
        rates = actuator_rates(vehicle, model, x, u)
        dx = plant(x, u, P)
        # the plant's actuators are the ones written out above
        np.testing.assert_allclose(dx[L.ROTOR0:L.ROTOR0 + 4], rates["rotor_acc"], rtol=1e-12)
        np.testing.assert_allclose(dx[L.TILT0:L.TILT0 + 4], rates["tilt_rate"], rtol=1e-12)
        dw, acc = newton_euler(vehicle, x, rates)
        err = np.linalg.norm(dx[L.WX:L.WZ + 1] - dw) / np.linalg.norm(dw)
        assert err < 1e-9, err
        np.testing.assert_allclose(
            dx[L.VX:L.VZ + 1],
            quat_rotation(x[L.QW:L.QZ + 1]) @ acc + [0.0, 0.0, vehicle.g], rtol=1e-12,
            atol=1e-12)


def momentum_drift(v: params.VehicleParams, x: np.ndarray, u: np.ndarray,
                   model: params.ModelOptions, dt: float) -> float:
    """Largest change of the nine bodies' angular momentum over 1 s from ``x`` under the
    held command ``u``, relative to its start."""
    steps = round(1.0 / dt)
    traj = integrate_open_loop(x, u, params.pack(v, model), dt, steps)
    Hs = np.array([momentum(v, s, actuator_rates(v, model, s, u))
                   for s in traj[::steps // 40]])
    return float(np.abs(Hs - Hs[0]).max() / np.linalg.norm(Hs[0]))


@pytest.mark.parametrize("servo", ["first_order", "second_order"])
def test_nine_body_angular_momentum_is_conserved_with_actuators_moving(servo):
    # no air (k_f = k_m = 0): rotors spin up and down and servos swing, torques internal
    v = SKEWED.with_values(k_f=0.0, k_m=0.0)
    model = params.ModelOptions(rotor_model="first_order", servo_model=servo,
                                rotor_group_inertia=True)
    x = np.zeros(L.NX)
    x[L.QW:L.QZ + 1] = [0.9, 0.1, -0.3, 0.2]
    x[L.QW:L.QZ + 1] /= np.linalg.norm(x[L.QW:L.QZ + 1])
    x[L.WX:L.WZ + 1] = [1.5, -0.8, 0.6]
    x[L.ROTOR0:L.ROTOR0 + 4] = [300.0, 600.0, 450.0, 200.0]
    x[L.TILT0:L.TILT0 + 4] = [0.3, -0.2, 0.0, 0.5]
    # tilt steps small enough that no servo reaches its rate limit (a kink RK4 steps over)
    u = np.array([600.0, 250.0, 500.0, 650.0, 0.12, -0.05, 0.17, 0.38])

    # conserved to the integrator's accuracy: small, and of RK4's fourth order in dt
    fine, coarse = momentum_drift(v, x, u, model, 5e-4), momentum_drift(v, x, u, model, 1e-3)
    assert fine < 1e-8 and coarse / fine > 10.0, (fine, coarse)
    # without the option the same motion does not keep it (the test has teeth)
    off = params.ModelOptions(rotor_model="first_order", servo_model=servo)
    assert momentum_drift(v, x, u, off, 5e-4) > 1e-4


def test_nine_body_angular_momentum_is_conserved_with_ideal_actuators():
    # ideal rotors and servos: the integrator computes the rotors' action once per step
    # (the frozen path); spinning rotors at fixed tilts on a tumbling body, no air
    v = SKEWED.with_values(k_f=0.0, k_m=0.0)
    x = np.zeros(L.NX)
    x[L.QW:L.QZ + 1] = [0.8, -0.2, 0.4, 0.1]
    x[L.QW:L.QZ + 1] /= np.linalg.norm(x[L.QW:L.QZ + 1])
    x[L.WX:L.WZ + 1] = [-1.1, 0.9, 1.4]
    u = np.array([500.0, 350.0, 620.0, 280.0, 0.4, -0.3, 0.1, -0.5])
    x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4] = u[:4], u[4:]

    on = params.ModelOptions(rotor_group_inertia=True)
    assert momentum_drift(v, x, u, on, 1e-3) < 1e-9
    assert momentum_drift(v, x, u, params.ModelOptions(), 1e-3) > 1e-4


def test_zero_tilt_and_still_actuators_change_nothing_but_the_rounding():
    # I(0) = diag(ixx, iyy, izz): at zero tilt with the actuators still, only the rounding
    # of the 3x3 solve differs
    x, u = random_state(np.random.default_rng(5), PAPER2)
    x[L.TILT0:L.TILT0 + 4] = x[L.TILT_RATE0:L.TILT_RATE0 + 4] = 0.0
    u = np.concatenate([x[L.ROTOR0:L.ROTOR0 + 4], np.zeros(4)])
    off = plant(x, u, params.pack(PAPER2, params.ModelOptions()))
    on = plant(x, u, params.pack(PAPER2, params.ModelOptions(rotor_group_inertia=True)))
    np.testing.assert_allclose(on, off, rtol=1e-13, atol=1e-13)


# the option off: the bytes of these trajectories, as the plant gave them before the option
# existed (every model term of the full variant, the three actuator pairs)
BEFORE = {("ideal", "ideal"): "80978cdc40f7fe2d",
          ("first_order", "second_order"): "d3a67aab27e71154",
          ("first_order", "first_order"): "0287dee9cb98eadc"}


def test_option_off_trajectories_are_bit_identical_to_before():
    rng = np.random.default_rng(3)
    for (rotor, servo), digest in BEFORE.items():
        P = params.pack(PAPER2, params.ModelOptions(rotor_model=rotor, servo_model=servo))
        x = np.zeros(L.NX)
        x[L.QW] = 1.0
        x[L.WX:L.WZ + 1] = rng.normal(0, 1, 3)
        x[L.ROTOR0:L.ROTOR0 + 4] = rng.uniform(300, 600, 4)
        x[L.TILT0:L.TILT0 + 4] = rng.uniform(-0.5, 0.5, 4)
        x[L.TILT_RATE0:L.TILT_RATE0 + 4] = rng.uniform(-2, 2, 4)
        u = np.concatenate([rng.uniform(300, 600, 4), rng.uniform(-0.5, 0.5, 4)])
        traj = integrate_open_loop(x, u, P, 1e-3, 500)
        assert hashlib.sha256(traj.tobytes()).hexdigest()[:16] == digest, (rotor, servo)


def test_option_off_lanes_are_bit_identical_beside_a_lane_with_it():
    # a group with one vehicle with the option compiles its terms in; the others' numbers
    # stay exactly those of a group without it
    from rotorlab.sim.batch import simulate_batch

    sc = load_scenario("tilt-stabilize", ["duration=0.3", "model.servo_model=second_order",
                                          "model.rotor_model=first_order"])
    P = np.tile(params.pack(sc.vehicle, sc.model), (5, 1))
    alone = simulate_batch(sc, 5, params=P, progress=False)
    P[2, L.P_ROTOR_GROUP] = 1.0
    mixed = simulate_batch(sc, 5, params=P, progress=False)
    keep = [0, 1, 3, 4]
    assert mixed.final_state[keep].tobytes() == alone.final_state[keep].tobytes()
    assert mixed.summary[keep].tobytes() == alone.summary[keep].tobytes()
    assert not np.array_equal(mixed.final_state[2], alone.final_state[2])


def test_option_size_against_the_plant_without_it():
    """What the option changes: ``|domega_on - domega_off| / |domega_on|`` on random states
    with moving actuators, and with still actuators (the inertia's tilt dependence and the
    tilt groups' and rotors' momentum, not the rotor acceleration reaction)."""
    rng = np.random.default_rng(4)
    on_m = params.ModelOptions(rotor_model="first_order", servo_model="second_order",
                               rotor_group_inertia=True)
    P_on = params.pack(PAPER2, on_m)
    P_off = params.pack(PAPER2, params.ModelOptions(rotor_model="first_order",
                                                    servo_model="second_order"))
    moving, still = [], []
    for _ in range(200):
        x, u = random_state(rng, PAPER2)
        for out, uu in ((moving, u), (still, None)):
            if uu is None:
                uu = np.concatenate([x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4]])
                x = x.copy()
                x[L.TILT_RATE0:L.TILT_RATE0 + 4] = 0.0
            a, b = plant(x, uu, P_on)[L.WX:L.WZ + 1], plant(x, uu, P_off)[L.WX:L.WZ + 1]
            out.append(np.linalg.norm(a - b) / np.linalg.norm(a))
    moving_med, still_med = np.median(moving), np.median(still)
    print(f"rotor-group residual: moving actuators median {moving_med:.2e} "
          f"max {np.max(moving):.2e}; still actuators median {still_med:.2e} "
          f"max {np.max(still):.2e}")
    # measured: still median 1.4e-3, max 3.4e-3 (the "about 4e-3"); moving median
    # 0.2, the rotors' acceleration reaction after the random speed steps dominating
    assert 5e-4 < still_med < np.max(still) < 1e-2 < moving_med


# ------------------------------------------------------------------ options and input


def test_option_from_a_scenario_model_table_and_from_set(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "tilt-stabilize"\n[model]\nrotor_group_inertia = true\n')
    for sc in (load_scenario(str(f)),
               load_scenario("tilt-stabilize", ["model.rotor_group_inertia=true"])):
        assert sc.model.rotor_group_inertia is True
        assert params.pack(sc.vehicle, sc.model)[L.P_ROTOR_GROUP] == 1.0
    assert params.pack(PAPER2, params.ModelOptions())[L.P_ROTOR_GROUP] == 0.0


@pytest.mark.parametrize("changes, named", [
    ({"variant": "simplified"}, "variant 'full'"),
    ({"gyroscopic": False}, "gyroscopic"),
    ({"servo_reaction": False, "rigid_coupling": False}, "rigid_coupling and servo_reaction"),
    ({"rotor_group_inertia": 1}, "True or False")])
def test_option_refuses_what_it_cannot_be_exact_with(changes, named):
    kw = {"rotor_group_inertia": True, **changes}
    with pytest.raises(ConfigError, match="rotor_group_inertia") as e:
        params.ModelOptions(**kw)
    assert named in str(e.value) and "\n" not in str(e.value)


def test_option_refuses_an_inertia_that_leaves_no_base():
    v = PAPER2.with_values(j_rotor=0.2)
    with pytest.raises(ConfigError, match="rotor_group_inertia.*no inertia"):
        params.pack(v, params.ModelOptions(rotor_group_inertia=True))
