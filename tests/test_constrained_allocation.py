"""The constrained allocation (control/constrained.py) against an off-the-shelf QP solver
(quadprog, Goldfarb-Idnani) on the same polygonal problem, the pseudo-inverse inside the
limits, the priority of the moments, and its bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorlab import layout as L
from rotorlab.control.allocation import allocate_tilt, allocation_pinv, mix_conventional, \
    mixer_inverse
from rotorlab.control.base import set_allocation
from rotorlab.control.allocation import FLAG_ROTOR_LIMIT
from rotorlab.control.constrained import Allocation, allocate
from rotorlab.geometry import wrench_matrix
from rotorlab.errors import ConfigError
from rotorlab.scenarios.scenario import load_scenario, scenario_with

from cli_call import call

quadprog = pytest.importorskip("quadprog")


def _vector(name: str, **alloc):
    sc = load_scenario(name)
    P = sc.params
    C = set_allocation(sc.controller_vector(), Allocation(method="constrained", **alloc), P)
    return sc, P, C


def _polygon(lo, hi, sides, R, rmin):
    """The tilt-rotor's polygon as documented, written out here: rows ``a`` and bounds
    ``b`` of ``a . z >= b`` over z = (N_l1, N_v1, ..., N_l4, N_v4)."""
    rows, b = [], []
    for i in range(4):
        def add(c_l, c_v, bound):
            a = np.zeros(8)
            a[2 * i], a[2 * i + 1] = c_l, c_v
            rows.append(a)
            b.append(bound)
        # angle from the N_v axis towards N_l within [lo, hi]
        add(math.cos(lo[i]), -math.sin(lo[i]), 0.0)
        add(-math.cos(hi[i]), math.sin(hi[i]), 0.0)
        chord = (hi[i] - lo[i]) / sides
        for j in range(sides):
            mid = lo[i] + (j + 0.5) * chord
            add(-math.sin(mid), -math.cos(mid), -R * math.cos(chord / 2))
        if rmin > 0:
            c = 0.5 * (lo[i] + hi[i])
            add(math.sin(c), math.cos(c), rmin)
    return np.array(rows), np.array(b)


def _box(R, rmin):
    rows = np.vstack([np.eye(4), -np.eye(4)])
    return rows, np.r_[np.full(4, rmin), np.full(4, -R)]


def _window(tilt, amax, step):
    lo, hi = np.maximum(-amax, tilt - step), np.minimum(amax, tilt + step)
    return lo, hi


def _problem(P, tilt, weights=Allocation().weights):
    """The documented objective's ``A``, ``W`` and ``H = A^T W A + eps I`` built here from
    the wrench map and the weights (not from the controller vector)."""
    A = wrench_matrix(P) if tilt else wrench_matrix(P)[:, 1::2]
    Wt = np.asarray(weights, dtype=float)
    AtWA = A.T @ (Wt[:, None] * A)
    H = AtWA + 1e-6 * np.trace(AtWA) / A.shape[1] * np.eye(A.shape[1])
    return A, Wt, H


def _objective(problem, w, z):
    A, Wt, H = problem
    e = A @ z - w
    # 1/2 (Az - w)' W (Az - w) + 1/2 eps |z|^2
    return 0.5 * e @ (Wt * e) + 0.5 * z @ (H - A.T @ (Wt[:, None] * A)) @ z


def _cases(rng, n, m_g, tilt_max):
    for k in range(n):
        scale = (0.1, 0.4, 1.0, 2.0)[k % 4]
        w = np.r_[rng.normal(0.0, scale * m_g, 3) + (0.0, 0.0, -m_g),
                  rng.normal(0.0, 2.0 * scale, 3)]
        tilt = rng.uniform(-tilt_max, tilt_max, 4) if k % 3 else np.zeros(4)
        yield w, tilt


@pytest.mark.parametrize("kind", ["tilt_rate", "tilt_free", "tilt_floor", "conventional"])
def test_matches_an_external_qp_solver(kind):
    name = "smc-waypoint" if kind == "conventional" else "tilt-stabilize"
    extra = {"tilt_free": {"tilt_rate_limit": False},
             "tilt_floor": {"rotor_speed_min": 150.0, "polygon_sides": 4}}.get(kind, {})
    sc, P, C = _vector(name, **extra)
    v = sc.vehicle
    R = v.rotor_speed_max ** 2
    rmin = extra.get("rotor_speed_min", 0.0) ** 2
    sides = extra.get("polygon_sides", Allocation().polygon_sides)
    step = v.tilt_rate_max / sc.control_rate if extra.get("tilt_rate_limit", True) else 9.0
    problem = _problem(P, kind != "conventional")
    A, Wt, H = problem
    rng = np.random.default_rng(20261217)
    counts: dict[str, int] = {}
    compared = 0
    n = 2500
    for w, tilt in _cases(rng, n, v.mass * v.g, v.tilt_max):
        r = allocate(w, C, tilt)
        counts[r.status] = counts.get(r.status, 0) + 1
        if kind == "conventional":
            rows, b = _box(R, rmin)
        else:
            rows, b = _polygon(*_window(tilt, v.tilt_max, step), sides, R, rmin)
        if kind != "conventional":
            # every tilt command within its window, also a stopped rotor's
            lo, hi = _window(tilt, v.tilt_max, step)
            assert (r.u[4:] >= lo - 1e-12).all() and (r.u[4:] <= hi + 1e-12).all(), r
        # the constrained allocation never clips, so never says rotor_limit
        assert not r.flags & FLAG_ROTOR_LIMIT
        if r.status == "unconstrained":
            continue
        # the kernel's answer is within the polygon (to round-off of n_max^2)
        assert (rows @ r.z - b).min() >= -1e-9 * R
        if r.status == "iteration_cap":
            continue
        zq = quadprog.solve_qp(H, A.T @ (Wt * w), rows.T, b, 0)[0]
        jk = _objective(problem, w, r.z)
        jq = _objective(problem, w, zq)
        assert abs(jk - jq) <= 1e-8 * abs(jq), (kind, w, tilt, r, jk, jq)
        compared += 1
    # report: how often each status, and the iteration cap
    print(kind, counts)
    assert counts.get("iteration_cap", 0) <= 0.01 * n
    assert compared >= 0.5 * n


def test_a_warm_start_gives_the_cold_answer_in_fewer_iterations():
    """Sequences of slowly changing requests, each update starting from the last one's
    working set as the kernels do (its tilts the last commands, so the rate-limited windows
    move): the same answer as a cold start, quadprog's objective, and fewer iterations."""
    sc, P, C = _vector("tilt-stabilize")
    v = sc.vehicle
    step = v.tilt_rate_max / sc.control_rate
    problem = _problem(P, True)
    A, Wt, H = problem
    m_g = v.mass * v.g
    rng = np.random.default_rng(17)
    warm_it, cold_it = [], []
    for _ in range(50):
        w0 = np.r_[rng.normal(0.0, 1.5 * m_g, 2), -m_g * rng.uniform(0.5, 2.5),
                   rng.normal(0.0, 2.0, 3)]
        dw = np.r_[rng.normal(0.0, 0.05 * m_g, 3), rng.normal(0.0, 0.05, 3)]
        tilt, last = np.zeros(4), None
        for k in range(30):
            w = w0 + k * dw
            cold = allocate(w, C, tilt)
            warm = allocate(w, C, tilt, warm_start=last)
            if cold.status not in ("unconstrained", "iteration_cap") and \
                    warm.status != "iteration_cap":
                assert warm.status == cold.status
                R = v.rotor_speed_max ** 2
                np.testing.assert_allclose(warm.z, cold.z, rtol=0, atol=1e-9 * R)
                rows, b = _polygon(*_window(tilt, v.tilt_max, step), 6, R, 0.0)
                zq = quadprog.solve_qp(H, A.T @ (Wt * w), rows.T, b, 0)[0]
                jq = _objective(problem, w, zq)
                assert abs(_objective(problem, w, warm.z) - jq) <= 1e-8 * abs(jq)
                if last is not None and last.status != "unconstrained":
                    warm_it.append(warm.iterations)
                    cold_it.append(cold.iterations)
            last, tilt = warm, warm.u[4:].copy()
    print("warm iterations median", np.median(warm_it), "cold", np.median(cold_it))
    assert len(warm_it) >= 500
    assert np.median(warm_it) <= 0.5 * np.median(cold_it)


def test_equals_the_pseudo_inverse_inside_the_limits():
    sc, P, C = _vector("tilt-stabilize", tilt_rate_limit=False)
    v = sc.vehicle
    Ap = allocation_pinv(P)
    rng = np.random.default_rng(5)
    inside = 0
    for _ in range(400):
        w = np.r_[rng.normal(0, 0.3 * v.mass * v.g, 3) - (0, 0, v.mass * v.g),
                  rng.normal(0, 0.3, 3)]
        z0 = Ap @ w
        n2 = np.hypot(z0[0::2], z0[1::2])
        ang = np.arctan2(z0[0::2], z0[1::2])
        within = (n2 <= v.rotor_speed_max ** 2).all() and (np.abs(ang) <= v.tilt_max).all()
        r = allocate(w, C)
        assert (r.status == "unconstrained") == bool(within)
        if within:
            u = np.zeros(L.NU)
            allocate_tilt(w, Ap, v.rotor_speed_max, v.tilt_max, u)
            np.testing.assert_allclose(r.u, u, rtol=1e-12, atol=1e-12)
            inside += 1
    assert inside > 100
    # the conventional vehicle: the inverse mixer inside the box
    sc, P, C = _vector("smc-waypoint")
    v = sc.vehicle
    for _ in range(50):
        t = v.mass * v.g * rng.uniform(0.8, 1.2)
        m = rng.normal(0, 0.02, 3)
        r = allocate(np.r_[0.0, 0.0, -t, m], C)
        u = np.zeros(L.NU)
        assert mix_conventional(t, *m, mixer_inverse(P), v.rotor_speed_max, u) == 0
        assert r.status == "unconstrained"
        np.testing.assert_allclose(r.u, u, rtol=1e-12, atol=1e-12)


def test_moments_come_first_when_the_wrench_is_out_of_reach():
    """An infeasible request (too much lateral force and roll moment at once): the
    kernel's moment error is the QP optimum's, far below the pinv_clip command's, and
    weighting the forces first instead trades moment error for force error."""
    sc, P, C = _vector("tilt-stabilize", tilt_rate_limit=False)
    v = sc.vehicle
    m_g = v.mass * v.g
    w = np.array([3.0 * m_g, 0.0, -2.0 * m_g, 4.0, 0.0, 0.5])
    r = allocate(w, C)
    assert r.status == "infeasible"
    rows, b = _polygon(np.full(4, -v.tilt_max), np.full(4, v.tilt_max), 6,
                       v.rotor_speed_max ** 2, 0.0)
    A, Wt, H = _problem(P, True)
    zq = quadprog.solve_qp(H, A.T @ (Wt * w), rows.T, b, 0)[0]
    mq = np.linalg.norm((A @ zq - w)[3:])
    assert r.moment_error == pytest.approx(mq, rel=1e-6, abs=1e-9)
    u = np.zeros(L.NU)
    allocate_tilt(w, allocation_pinv(P), v.rotor_speed_max, v.tilt_max, u)
    z_clip = np.ravel(np.column_stack([u[:4] ** 2 * np.sin(u[4:]), u[:4] ** 2 * np.cos(u[4:])]))
    m_clip = np.linalg.norm((A @ z_clip - w)[3:])
    assert r.moment_error < 0.1 * m_clip
    forces_first = set_allocation(C.copy(), Allocation(
        method="constrained", tilt_rate_limit=False,
        weights=(1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0)), P)
    rf = allocate(w, forces_first)
    assert rf.moment_error > r.moment_error and rf.force_error < r.force_error


@pytest.mark.parametrize("sets, key", [
    ({"allocation.weights": [1.0, 1.0, 0.0, 1.0, 1.0, 1.0]}, "allocation.weights[2]"),
    ({"allocation.weights": [1.0, 1.0, 1.0, float("nan"), 1.0, 1.0]}, "allocation.weights[3]"),
    ({"allocation.method": "qp"}, "allocation.method"),
    ({"allocation.polygon_sides": 0}, "allocation.polygon_sides"),
    ({"allocation.method": "constrained", "vehicle_overrides.rotor_speed_max": 200.0},
     "vehicle.rotor_speed_max"),
    ({"allocation.method": "constrained", "allocation.rotor_speed_min": 400.0},
     "allocation.rotor_speed_min"),
    ({"allocation.method": "constrained", "vehicle_overrides.rotor_speed_max": 345.0,
      "allocation.rotor_speed_min": 325.0, "allocation.polygon_sides": 2},
     "allocation.rotor_speed_min"),
    ({"allocation.max_iterations": 10 ** 6}, "allocation.max_iterations"),
])
def test_bad_limits_and_weights_are_one_line(sets, key, tmp_path, capsys):
    with pytest.raises(ConfigError) as e:
        scenario_with(load_scenario("tilt-stabilize"), sets)
    assert e.value.key.endswith(key)
    args = ["run", "tilt-stabilize", "--no-plots", "--out", str(tmp_path / "o")]
    for k, val in sets.items():
        args += ["--set", f"{k}={val!r}".replace("'", '"')]
    code, out, err = call(capsys, *args)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert key.split("[")[0] in err


def test_conventional_priority_is_roll_and_pitch_then_yaw_then_thrust():
    """A request no rotor set can meet, a strong roll and yaw moment with the hover thrust:
    the roll moment is met, the yaw moment gives way first and the thrust last."""
    sc, P, C = _vector("smc-waypoint")
    v = sc.vehicle
    w = np.array([0.0, 0.0, -v.mass * v.g, 0.6, 0.0, 0.3])
    r = allocate(w, C)
    A, _, _ = _problem(P, False)
    e = A @ r.z - w
    assert r.status == "infeasible"
    # weighted least squares, not a strict order: roll within 1 % of what was asked,
    # pitch kept, the yaw moment's relative error ten times the roll's or more
    assert abs(e[3]) < 0.01 * abs(w[3]) and abs(e[4]) < 0.01 * abs(w[3])
    assert abs(e[5]) / abs(w[5]) > 10 * abs(e[3]) / abs(w[3])
    # relative to what was asked, the thrust gives less than the yaw moment
    assert abs(e[2]) / abs(w[2]) < abs(e[5]) / abs(w[5])


def test_a_20_m_step_flies_with_the_constrained_allocation_and_flips_without():
    from rotorlab.sim.simulate import simulate

    sc = load_scenario("tilt-step-20m")
    clip = simulate(sc)
    con = simulate(scenario_with(sc, {"allocation.method": "constrained"}))
    assert clip.status.label == "flip"
    assert con.status.label == "ok"
    assert np.degrees(con.summary[L.S_ATT_MAX]) < 10.0
    assert np.linalg.norm(con.position[-1] - con.position_ref[-1]) < 1e-3
    # the updates the kernel counts as saturated are those whose recorded status is not 0,
    # where the recording samples every update (the last sample repeats the final update)
    every = simulate(scenario_with(sc, {"allocation.method": "constrained",
                                        "output.sample_period": sc.dt}))
    st = every.aux[:-1, list(every.aux_names).index("alloc_status")]
    assert every.summary[L.S_SATURATED] == np.count_nonzero(st) > 0


@pytest.mark.parametrize("name, sets", [
    ("tilt-stabilize", {"reference.position": [0.3, 0.2, -0.3],
                        "reference.attitude_deg": [0.0, 0.0, 0.0],
                        "allocation.tilt_rate_limit": False}),
    ("lqr-waypoint", {})])
def test_within_the_limits_a_run_is_bit_identical_to_pinv_clip(name, sets):
    """The kernels' fast path: a run that never leaves the limits flies exactly as with the
    paper's allocation."""
    from rotorlab.sim.simulate import simulate

    sc = scenario_with(load_scenario(name), sets) if sets else load_scenario(name)
    clip = simulate(sc)
    con = simulate(scenario_with(sc, {"allocation.method": "constrained"}))
    assert con.summary[L.S_SATURATED] == 0 and clip.summary[L.S_SATURATED] == 0
    assert np.array_equal(con.x, clip.x) and np.array_equal(con.u, clip.u)


def test_one_vehicle_is_bit_identical_alone_and_in_a_batch():
    from rotorlab.sim.batch import prepare_batch, random_targets
    from rotorlab.sim.simulate import simulate

    sc = load_scenario("tilt-step-20m").with_values(duration=1.0)
    con = scenario_with(sc, {"allocation.method": "constrained"})
    R = random_targets(sc, 5, np.random.default_rng(3))
    batch = prepare_batch(sc, 5, references=R)
    Cc = con.controller_vector()
    batch.C[1] = Cc
    batch.C[3] = Cc
    out = batch.run()
    for b in (1, 2, 3):
        one = prepare_batch(con if b in (1, 3) else sc, 1, references=R[b:b + 1]).run()
        assert np.array_equal(out.final_state[b], one.final_state[0])
        assert np.array_equal(out.summary[b], one.summary[0])
    assert out.summary[1, L.S_SATURATED] > 0
