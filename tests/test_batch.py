"""Batched simulation: one kernel for one vehicle and for many."""

import math

import numpy as np
import pytest

from rotorlab import frames
from rotorlab import layout as L
from rotorlab.models.dynamics import derivative
from rotorlab.params import ModelOptions, load_preset, pack
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.batch import perturbed_params, prepare_batch, random_targets, simulate_batch
from rotorlab.sim.closed_loop import NSUM, S_ATT_MAX, summary_sample
from rotorlab.sim.integrate import rk4_step
from rotorlab.sim.simulate import simulate


@pytest.mark.parametrize("name", ["tilt-stabilize", "smc-waypoint"])
def test_vehicle_in_a_batch_gives_the_same_trajectory_as_alone(name):
    sc = load_scenario(name, duration=2.0)
    rng = np.random.default_rng(7)
    R = random_targets(sc, 5, rng, position_spread=1.0)
    P = perturbed_params(sc, 5, rng, mass=0.1, inertia=0.1)
    batch = simulate_batch(sc, x0=None, params=P, references=R, record="full")
    for b in (0, 3):
        # perturbed plants under the nominal design: row b of the batch equals a batch of one
        one = simulate_batch(sc, 1, params=P[b:b + 1], references=R[b:b + 1], record="full")
        np.testing.assert_allclose(batch.x[b], one.x[0], rtol=0, atol=1e-12)
    nominal = simulate(sc, progress=False)
    same = simulate_batch(sc, 3, record="full")
    np.testing.assert_allclose(same.x[1], nominal.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(same.final_state[2], nominal.x[-1], rtol=0, atol=1e-12)


def test_batch_redesign_equals_single_runs_of_each_vehicle():
    sc = load_scenario("tilt-stabilize", duration=1.0)
    P = perturbed_params(sc, 3, np.random.default_rng(3), mass=0.2)
    batch = simulate_batch(sc, params=P, redesign=True, record="full")
    for b in range(3):
        alone = simulate(sc.with_values(**{"vehicle_overrides.mass": float(P[b, L.P_MASS])}),
                         progress=False)
        np.testing.assert_allclose(batch.x[b], alone.x, rtol=0, atol=1e-12)


def test_batch_refreshes_derived_parameters_without_touching_the_callers_array():
    """Per-vehicle parameters with changed arm angles: the batch fills the derived slots
    (arm cosines and sines) from them, and the caller's array stays as given."""
    sc = load_scenario("tilt-stabilize", duration=0.2)
    P = np.tile(sc.params, (2, 1))
    P[1, L.P_ARM_ANGLE0:L.P_ARM_ANGLE0 + 4] += np.radians(45.0)
    given = P.copy()
    job = prepare_batch(sc, params=P)
    np.testing.assert_array_equal(P, given)
    for b in range(2):
        a = P[b, L.P_ARM_ANGLE0:L.P_ARM_ANGLE0 + 4]
        np.testing.assert_allclose(job.P[b, L.P_ARM_COS0:L.P_ARM_COS0 + 4], np.cos(a),
                                   atol=1e-15)
        np.testing.assert_allclose(job.P[b, L.P_ARM_SIN0:L.P_ARM_SIN0 + 4], np.sin(a),
                                   atol=1e-15)
    # the rotated vehicle flies its own geometry: under the plus-layout design it differs
    res = job.run()
    assert np.abs(res.final_state[0] - res.final_state[1]).max() > 1e-6


def test_summary_batch_keeps_no_trajectory_and_bounded_memory():
    sc = load_scenario("tilt-stabilize", duration=0.5)
    res = simulate_batch(sc, 50, references=random_targets(sc, 50, np.random.default_rng(0)))
    assert res.x is None and res.t is None
    assert res.final_state.shape == (50, L.NX)
    assert res.ok.all()
    assert np.all(res.position_error_max > 0)


def test_rk4_with_frozen_ideal_actuators_equals_generic_rk4_on_the_derivative():
    v = load_preset("paper2")
    P = pack(v, ModelOptions())
    rng = np.random.default_rng(1)
    x = np.zeros(L.NX)
    q = rng.normal(size=4)
    x[L.QW:L.QZ + 1] = q / np.linalg.norm(q)
    x[L.WX:L.WZ + 1] = rng.normal(size=3)
    x[L.VX:L.VZ + 1] = rng.normal(size=3)
    x[L.ROTOR0:L.ROTOR0 + 4] = rng.uniform(200, 500, 4)
    x[L.TILT0:L.TILT0 + 4] = rng.uniform(-0.5, 0.5, 4)
    u = np.concatenate([x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4]])
    dt = 1e-3

    def f(y):
        d = np.zeros(L.NX)
        derivative(y, u, P, d)
        return d
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    ref = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    ref[L.QW:L.QZ + 1] /= np.linalg.norm(ref[L.QW:L.QZ + 1])
    y = x.copy()
    rk4_step(y, u, P, dt)
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-13)
    # and a tilt-rate that changes within the step would not be frozen
    assert np.any(k1[L.WX:L.WZ + 1] != k4[L.WX:L.WZ + 1])


@pytest.mark.parametrize("name", ["tilt-stabilize", "smc-waypoint-motor"])
def test_run_in_segments_records_the_same_trajectory_as_in_one_go(name, capsys):
    """``simulate(progress=True)`` runs the kernel in segments to draw its bar; every sample,
    at segment boundaries too, is taken after that step's controller update, as in one go."""
    sc = load_scenario(name, duration=2.0)
    whole = simulate(sc, progress=False)
    parts = simulate(sc, progress=True)
    capsys.readouterr()
    np.testing.assert_array_equal(parts.t, whole.t)
    for a, b in ((parts.x, whole.x), (parts.u, whole.u), (parts.r, whole.r),
                 (parts.aux, whole.aux)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(parts.summary, whole.summary)


def test_closed_loop_kernel_rejects_arrays_of_the_wrong_shape():
    """The kernels do no bounds checking; their entry point checks what it is given."""
    from rotorlab.sim import closed_loop as CL

    sc = load_scenario("tilt-stabilize", duration=0.01)
    job = prepare_batch(sc, 1)
    x, P, C, R = job.X0[0].copy(), job.P[0], job.C[0], job.R[0]

    def run(limits, rec_width=L.NX):
        return CL.run_closed_loop(x, P, job.ctrl_kind, C, job.ref_kind, R, sc.dt, 5, 1, 1,
                                  limits, np.zeros((8, rec_width)), np.zeros((8, L.NU)),
                                  np.zeros((8, L.NR)), np.zeros((8, L.NREC_AUX)),
                                  np.zeros(CL.NSUM))

    assert run(job.limits)[0] == CL.STATUS_OK
    with pytest.raises(ValueError, match="limits"):
        run(job.limits[:2])
    with pytest.raises(ValueError, match="shape"):
        run(job.limits, rec_width=L.NX - 1)


def _hamilton(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, av, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def _summary_attitude_error(q: np.ndarray, att_ref: tuple[float, float, float]) -> float:
    x = np.zeros(L.NX)
    x[L.QW:L.QZ + 1] = q
    r = np.zeros(L.NR)
    r[L.R_ATT0:L.R_ATT0 + 3] = att_ref
    summary = np.zeros(NSUM)
    summary_sample(x, r, summary)
    return summary[S_ATT_MAX]


@pytest.mark.parametrize("att_ref", [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0)])
def test_summary_attitude_error_is_the_rotation_angle_down_to_tiny_errors(att_ref):
    axis = np.array([1.0, 2.0, -3.0]) / math.sqrt(14.0)
    q_ref = frames.euler_to_quat(*att_ref)
    for angle in (1e-9, 1e-6, 0.7, 2.5):
        dq = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
        q = _hamilton(q_ref, dq)
        # to 1e-15 rad (q itself is rounded) also for small errors, where 2 acos(q_ref . q)
        # gives 0 (1e-9) or 4e-11 rad too much (1e-6)
        assert _summary_attitude_error(q, att_ref) == pytest.approx(angle, rel=1e-9, abs=1e-15)
        # any norm; against the rotation matrices' angle where that is well conditioned
        assert _summary_attitude_error(1.7 * q, att_ref) == pytest.approx(angle, rel=1e-9,
                                                                          abs=1e-15)
        if angle > 0.1:
            Rr, R = frames.quat_to_rotation(*q_ref), frames.quat_to_rotation(*q)
            c = (np.trace(Rr.T @ R) - 1.0) / 2.0
            assert (_summary_attitude_error(q, att_ref)
                    == pytest.approx(math.acos(c), rel=1e-12))


def test_failing_vehicles_leave_their_group_and_each_vehicle_matches_its_own_run():
    # 70 vehicles: a full group of LANES and a partial one; in each, vehicles that fail at
    # once (non-finite state: at the first control step; upside down: at the first check)
    # among healthy ones. Every vehicle's status, step count, final state and summary must
    # be exactly those of its run alone (lanes do not see each other, retired lanes are
    # not read)
    sc = load_scenario("tilt-stabilize", duration=0.3)
    n = L.LANES + 6
    rng = np.random.default_rng(11)
    R = random_targets(sc, n, rng, position_spread=1.0)
    X0 = np.tile(sc.x0, (n, 1))
    for b in (3, L.LANES + 2):
        X0[b, L.PX] = np.nan
    for b in (5, L.LANES + 4):
        X0[b, L.QW:L.QZ + 1] = [math.cos(math.radians(85)), math.sin(math.radians(85)), 0, 0]

    def simulate_batch(sc, n=None, *, x0, **kw):
        # simulate_batch refuses a NaN initial state; the kernel is handed one here to
        # fail those vehicles at once
        job = prepare_batch(sc, len(x0), **kw)
        job.X0[:] = x0
        return job.run()

    batch = simulate_batch(sc, x0=X0, references=R, record="full")
    assert set(batch.status[[3, L.LANES + 2]]) == {1} and set(batch.status[[5, L.LANES + 4]]) == {3}
    assert np.sum(batch.ok) == n - 4
    for b in (2, 3, 4, 5, L.LANES - 1, L.LANES, L.LANES + 2, L.LANES + 4, n - 1):
        one = simulate_batch(sc, 1, x0=X0[b:b + 1], references=R[b:b + 1], record="full")
        assert batch.status[b] == one.status[0] and batch.steps[b] == one.steps[0]
        np.testing.assert_array_equal(batch.final_state[b], one.final_state[0])
        np.testing.assert_array_equal(batch.summary[b], one.summary[0])
        k = int(one.n_recorded[0])
        assert batch.n_recorded[b] == k
        np.testing.assert_array_equal(batch.x[b, :k], one.x[0, :k])


def test_plant_takes_the_c_librarys_trig_for_tilts_beyond_sincos_max():
    # the lane kernel's polynomial sincos is exact to SINCOS_MAX; beyond it the plant's
    # fix-up pass must give the same derivative as with math.sin / math.cos
    from rotorlab.elementary import SINCOS_MAX
    P = pack(load_preset("paper2"), ModelOptions())
    x = np.zeros(L.NX)
    x[L.QW] = 1.0
    x[L.ROTOR0:L.ROTOR0 + 4] = 400.0
    tilts = np.array([0.3, 4.0 * SINCOS_MAX, -1e12, 2.5e300])
    x[L.TILT0:L.TILT0 + 4] = tilts
    d = np.zeros(L.NX)
    derivative(x, np.zeros(L.NU), P, d)
    # the rotors' force in the body from the same tilts with the C library's trig
    from rotorlab.geometry import wrench_matrix
    A = wrench_matrix(P)
    n2 = x[L.ROTOR0:L.ROTOR0 + 4] ** 2
    N = np.empty(8)
    N[0::2] = n2 * np.array([math.sin(a) for a in tilts])
    N[1::2] = n2 * np.array([math.cos(a) for a in tilts])
    force = (A @ N)[:3]
    m = P[L.P_MASS]
    np.testing.assert_allclose(d[L.VX:L.VZ + 1], force / m + [0.0, 0.0, P[L.P_G]],
                               rtol=1e-13, atol=1e-13)


def test_a_group_mixing_actuator_models_and_kinematics_gives_each_vehicle_its_own_run():
    # one group holds ideal, first-order-rotor and eq. 9 (small-angle) vehicles: the group
    # takes the general RK4 path and the eq. 9 branch, which a lone ideal, full-kinematics
    # vehicle does not; each vehicle must still fly exactly as alone
    sc = load_scenario("tilt-stabilize", duration=0.3)
    P = np.tile(sc.params, (6, 1))
    P[1, L.P_ROTOR_MODEL] = L.ROTOR_FIRST_ORDER
    P[1, L.P_ROTOR_TAU] = 0.02
    P[2, L.P_SMALL_ANGLE] = 1.0
    P[4, L.P_ROTOR_MODEL] = L.ROTOR_FIRST_ORDER
    P[4, L.P_ROTOR_TAU] = 0.05
    P[4, L.P_SMALL_ANGLE] = 1.0
    R = random_targets(sc, 6, np.random.default_rng(5), position_spread=0.5)
    batch = simulate_batch(sc, params=P, references=R, record="full")
    assert batch.ok.all()
    for b in range(6):
        one = simulate_batch(sc, 1, params=P[b:b + 1], references=R[b:b + 1], record="full")
        np.testing.assert_array_equal(batch.x[b], one.x[0])
        np.testing.assert_array_equal(batch.summary[b], one.summary[0])
    # the variants really differ from the ideal vehicle under the same reference
    R_same = np.tile(R[0], (6, 1))
    same = simulate_batch(sc, params=P, references=R_same)
    for b in (1, 2, 4):
        assert np.abs(same.final_state[b] - same.final_state[0]).max() > 1e-9


def _bad_batch_inputs():
    sc = load_scenario("tilt-stabilize", duration=0.01)
    P = np.tile(sc.params, (3, 1))
    X = np.tile(sc.x0, (3, 1))

    def with_(a, row, col, value):
        a = a.copy()
        a[row, col] = value
        return a

    rng = np.random.default_rng(0)
    return sc, [
        # argument checks: each was a bare numpy error, or (n=True) a batch of one
        ("n-negative", dict(n=-1), "n", "negative"),
        ("n-float", dict(n=2.5), "n", "integer"),
        ("n-bool", dict(n=True), "n", "integer"),
        ("sample-every-zero", dict(n=2, record="full", sample_every=0), "sample_every",
         "at least 1"),
        ("sample-every-float", dict(n=2, record="full", sample_every=2.5), "sample_every",
         "integer"),
        # per-vehicle arrays: these flew, most of them reported "ok"
        ("params-negative-mass", dict(params=with_(P, 1, L.P_MASS, -1.38)),
         "params[1, mass]", "positive"),
        ("params-inf-inertia", dict(params=with_(P, 2, L.P_IZZ, np.inf)),
         "params[2, izz]", "finite"),
        ("params-complex", dict(params=P.astype(complex)), "params", "real numbers"),
        ("x0-nan", dict(x0=with_(X, 0, L.VY, np.nan)), "x0[0, vy]", "finite"),
        ("x0-quaternion", dict(x0=with_(X, 1, L.QW, 5.0)), "x0[1, quaternion]", "unit"),
        ("x0-rotor-speed", dict(x0=with_(X, 2, L.ROTOR0, 1e5)), "x0[2, rotor_speed]",
         "rotor_speed_max"),
        ("references-inf", dict(references=with_(np.tile(sc.reference_params, (3, 1)), 0,
                                                 L.RP_POS0, np.inf)),
         "references[0, 0]", "finite"),
        ("disturbances-nan", dict(n=3, disturbances=np.full((3, L.NDP), np.nan)),
         "disturbances[0, 0]", "number"),
    ], [
        (lambda: perturbed_params(sc, 2, 0, mass=0.1), "perturbed_params", "rng"),
        (lambda: random_targets(sc, 2, rng, position_spread=np.nan), "random_targets",
         "position_spread"),
        (lambda: random_targets(sc.vehicle, 2, rng), "random_targets", "scenario"),
    ]


_SC, _BATCH_BAD, _DRAW_BAD = _bad_batch_inputs()


@pytest.mark.parametrize("kw, key, word", [b[1:] for b in _BATCH_BAD],
                         ids=[b[0] for b in _BATCH_BAD])
def test_bad_batch_arguments_and_arrays_are_one_config_error_naming_the_entry(kw, key, word):
    from rotorlab.errors import ConfigError

    kw = dict(kw)
    with pytest.raises(ConfigError) as info:
        prepare_batch(_SC, kw.pop("n", None), **kw)
    assert (info.value.source, info.value.key) == ("simulate_batch", key), str(info.value)
    assert word in info.value.problem, str(info.value)


@pytest.mark.parametrize("build, source, key", _DRAW_BAD)
def test_the_batch_helpers_check_their_arguments(build, source, key):
    from rotorlab.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        build()
    assert (info.value.source, info.value.key) == (source, key), str(info.value)
