"""The plain-numpy benchmark baseline (rotorlab.bench.numpy_baseline) computes what rotorlab's
compiled kernels compute: plant derivative, RK4 step, LQR and SMC commands and short closed
loops, all to 1e-9."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from rotorlab import layout as L
from rotorlab.frames import quat_to_euler, quat_to_rotation
from rotorlab.control import allocation as alloc
from rotorlab.control.lqr import LQRConfig, lqr_control
from rotorlab.control.smc import SMCConfig, SMCGains, smc_control
from rotorlab.models.dynamics import derivative as rl_derivative
from rotorlab.params import ModelOptions, load_preset, pack
from rotorlab.references import REF_SETPOINT, NRP
from rotorlab.sim import closed_loop as CL
from rotorlab.sim.integrate import rk4_step as rl_rk4_step
from rotorlab.sim.simulate import make_limits
from rotorlab.bench import numpy_baseline as nb


RTOL = ATOL = 1e-9

OPTIONS = {
    "full": ModelOptions(),
    "full_bare": ModelOptions(rigid_coupling=False, gyroscopic=False, servo_reaction=False),
    "full_first_order": ModelOptions(rotor_model="first_order", servo_model="first_order"),
    "full_second_order": ModelOptions(rotor_model="first_order", servo_model="second_order"),
    "simplified": ModelOptions(variant="simplified", rigid_coupling=False),
    "simplified_second_order": ModelOptions(variant="simplified", servo_model="second_order"),
    "dc_motor": ModelOptions(rotor_model="dc_motor", servo_model="second_order"),
}


def _P(preset: str, opt: str) -> np.ndarray:
    return pack(load_preset(preset), OPTIONS[opt])


def _random_states(rng: np.random.Generator, B: int, P: np.ndarray, unit: bool = False
                   ) -> tuple[np.ndarray, np.ndarray]:
    X = np.zeros((B, L.NX))
    X[:, L.PX:L.VZ + 1] = rng.normal(size=(B, 6))
    q = rng.normal(size=(B, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    if not unit:  # RK4 stages see non-unit quaternions
        q *= rng.uniform(0.9, 1.1, (B, 1))
    X[:, L.QW:L.QZ + 1] = q
    X[:, L.WX:L.WZ + 1] = rng.normal(scale=3.0, size=(B, 3))
    nmax, rmax = P[L.P_NMAX], P[L.P_TILT_RATE_MAX]
    X[:, L.ROTOR0:L.ROTOR0 + 4] = rng.uniform(0.0, nmax, (B, 4))
    X[:, L.ROTOR0] = 0.0  # the DC motor's stop at n = 0
    X[:, L.TILT0:L.TILT0 + 4] = rng.uniform(-1.0, 1.0, (B, 4))
    X[:, L.TILT_RATE0:L.TILT_RATE0 + 4] = rng.uniform(-1.3 * rmax, 1.3 * rmax, (B, 4))
    X[::7, L.TILT_RATE0:L.TILT_RATE0 + 4] = rmax   # exactly on the rate limit
    U = np.empty((B, L.NU))
    U[:, :4] = rng.uniform(0.0, nmax, (B, 4))
    U[:, 4:] = rng.uniform(-1.0, 1.0, (B, 4))
    return X, U


def _rl_derivative(X, U, P):
    out = np.empty_like(X)
    for b in range(X.shape[0]):
        rl_derivative(X[b], U[b], P if P.ndim == 1 else P[b], out[b])
    return out


def test_layout_agrees_with_rotorlab():
    assert (nb.NX, nb.NU, nb.NR, nb.NAUX, nb.NP) == (L.NX, L.NU, L.NR, L.NAUX, L.NP)
    names = {"P_MASS": L.P_MASS, "P_G": L.P_G, "P_IXX": L.P_IXX, "P_IZZ": L.P_IZZ,
             "P_KF": L.P_KF, "P_KM": L.P_KM, "P_ARM": L.P_ARM, "P_JR": L.P_JR,
             "P_JA": L.P_JA, "P_NMAX": L.P_NMAX, "P_TILT_MAX": L.P_TILT_MAX,
             "P_TILT_RATE_MAX": L.P_TILT_RATE_MAX, "P_MB": L.P_MB, "P_MKW": L.P_MKW,
             "P_VMAX": L.P_VMAX, "P_ROTOR_TAU": L.P_ROTOR_TAU, "P_SERVO_TAU": L.P_SERVO_TAU,
             "P_SERVO_WN": L.P_SERVO_WN, "P_SERVO_ZETA": L.P_SERVO_ZETA,
             "P_SMALL_ANGLE": L.P_SMALL_ANGLE, "P_RIGID_COUPLING": L.P_RIGID_COUPLING,
             "P_GYRO": L.P_GYRO, "P_SERVO_REACTION": L.P_SERVO_REACTION,
             "P_ROTOR_MODEL": L.P_ROTOR_MODEL, "P_SERVO_MODEL": L.P_SERVO_MODEL,
             "P_ROTOR_GROUP": L.P_ROTOR_GROUP}
    for k, v in names.items():
        assert getattr(nb, k) == v, k
    assert nb.P_ARM_ANGLE.start == L.P_ARM_ANGLE0 and nb.P_SPIN.start == L.P_SPIN0
    assert (nb.ROTOR.start, nb.TILT.start, nb.TILT_RATE.start) == (L.ROTOR0, L.TILT0,
                                                                   L.TILT_RATE0)
    assert (nb.R_ATT.start, nb.R_ATT_ACC.start) == (L.R_ATT0, L.R_ATT_ACC0)
    assert (nb.FLAG_NO_THRUST, nb.FLAG_ROTOR_LIMIT, nb.FLAG_TILT_LIMIT,
            nb.FLAG_ROTOR_FLOOR) == (alloc.FLAG_NO_THRUST, alloc.FLAG_ROTOR_LIMIT,
                                     alloc.FLAG_TILT_LIMIT, alloc.FLAG_ROTOR_FLOOR)
    assert (nb.STATUS_NONFINITE, nb.STATUS_OVERSPEED, nb.STATUS_FLIP) == (
        CL.STATUS_NONFINITE, CL.STATUS_OVERSPEED, CL.STATUS_FLIP)
    assert (nb.NSUM, nb.S_FLAGS, nb.S_SAMPLES, nb.S_SATURATED) == (
        CL.NSUM, CL.S_FLAGS, CL.S_SAMPLES, L.S_SATURATED)


def _gimbal_lock_quats(rng, n):
    """Quaternions at exactly +-90 deg pitch (and within 1e-15 of it), any roll and yaw."""
    att = rng.uniform(-math.pi, math.pi, (n, 3))
    att[:, 1] = np.where(np.arange(n) % 2 == 0, 0.5 * math.pi, -0.5 * math.pi)
    q = nb.euler_to_quat(att)
    q[1::3] *= 1.0 + 1e-15
    return q


def test_quat_to_euler_matches_rotorlab():
    rng = np.random.default_rng(4)
    q = np.concatenate([rng.normal(size=(50, 4)), _gimbal_lock_quats(rng, 12)])
    got = np.stack(nb.quat_to_euler(q), axis=-1)
    want = np.array([quat_to_euler(*row) for row in q])
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(nb.quat_to_rotation(q),
                               np.array([quat_to_rotation(*row) for row in q]),
                               rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("preset,opt", [(p, o) for p in ("paper1", "paper2")
                                        for o in OPTIONS
                                        if not (o == "dc_motor" and p == "paper2")])
def test_derivative_matches_rotorlab(preset, opt):
    # (paper2 has no DC motor: that pair is not a vehicle)
    P = _P(preset, opt)
    rng = np.random.default_rng(zlib.crc32(f"{preset}/{opt}".encode()))
    X, U = _random_states(rng, 64, P)
    X[-8:, L.QW:L.QZ + 1] = _gimbal_lock_quats(rng, 8)
    np.testing.assert_allclose(nb.derivative(X, U, P), _rl_derivative(X, U, P),
                               rtol=RTOL, atol=ATOL)


def test_derivative_per_vehicle_parameters_and_mixed_options():
    rng = np.random.default_rng(7)
    keys = ["full", "simplified", "full_second_order", "full_bare"]
    B = 40
    rows = []
    for b in range(B):
        v = load_preset("paper2").with_values(arm_length=rng.uniform(0.2, 0.3),
                                              mass=rng.uniform(1.0, 2.0))
        rows.append(pack(v, OPTIONS[keys[b % len(keys)]]))
    P = np.array(rows)
    X, U = _random_states(rng, B, P[0])
    np.testing.assert_allclose(nb.derivative(X, U, P), _rl_derivative(X, U, P),
                               rtol=RTOL, atol=ATOL)
    # one vehicle, 1-D arrays
    np.testing.assert_allclose(nb.derivative(X[3], U[3], P[3]),
                               _rl_derivative(X[3:4], U[3:4], P[3])[0], rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("preset,opt", [("paper2", "full"), ("paper2", "full_second_order"),
                                        ("paper1", "simplified"), ("paper1", "dc_motor")])
def test_rk4_step_matches_rotorlab(preset, opt):
    P = _P(preset, opt)
    X, U = _random_states(np.random.default_rng(3), 32, P, unit=True)
    got = nb.rk4_step(X, U, P, 1e-3)
    want = X.copy()
    for b in range(X.shape[0]):
        rl_rk4_step(want[b], U[b], P, 1e-3)
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=ATOL)


def _perturbed(P):
    """A plant unlike the controller's design model (mass, inertia, limits)."""
    Q = P.copy()
    Q[L.P_MASS] *= 1.15
    Q[L.P_IXX] *= 0.9
    Q[L.P_IZZ] *= 1.2
    Q[L.P_NMAX] *= 0.95
    Q[L.P_TILT_MAX] *= 0.8
    return Q


def _random_refs(rng, B):
    R = np.zeros((B, L.NR))
    R[:, L.R_POS0:L.R_POS0 + 3] = rng.normal(size=(B, 3))
    R[:, L.R_VEL0:L.R_VEL0 + 3] = rng.normal(scale=0.5, size=(B, 3))
    R[:, L.R_ACC0:L.R_ACC0 + 3] = rng.normal(scale=0.5, size=(B, 3))
    R[:, L.R_ATT0:L.R_ATT0 + 3] = rng.uniform(-0.5, 0.5, (B, 3))
    R[:, L.R_ATT0 + 2] = rng.uniform(-math.pi, math.pi, B)
    R[:, L.R_ATT_RATE0:L.R_ATT_RATE0 + 3] = rng.normal(scale=0.3, size=(B, 3))
    R[:, L.R_ATT_ACC0:L.R_ATT_ACC0 + 3] = rng.normal(scale=0.3, size=(B, 3))
    return R


def _near_hover(rng, B, P, scale):
    """States from mild to wild (``scale`` 0.1 to 1) so that limits are hit sometimes."""
    X, _ = _random_states(rng, B, P, unit=True)
    att = rng.uniform(-1.0, 1.0, (B, 3)) * scale * np.array([1.0, 1.0, 3.0])
    X[:, L.QW:L.QZ + 1] = nb.euler_to_quat(att)
    X[:, L.PX:L.VZ + 1] *= scale
    X[:, L.WX:L.WZ + 1] *= scale
    return X


@pytest.mark.parametrize("opt", ["full", "simplified"])
@pytest.mark.parametrize("feedforward", [False, True])
@pytest.mark.parametrize("preset", ["paper2", "paper1"])
def test_lqr_control_matches_rotorlab(opt, feedforward, preset):
    """The controller reads mass, g, inertia and limits from its design model, not from the
    plant: the plant here is perturbed. Paper 1's frame flies with a tilt limit of 0.3 rad:
    the baseline's LQR is paper 2's, through ``A^+``; on a vehicle whose rotors cannot tilt
    rotorlab's ``lqr`` is the hover LQR through the mixer, which the baseline does not
    have (``tests/test_lqr_lqi.py`` checks that one)."""
    design = _P(preset, opt)
    if design[L.P_TILT_MAX] == 0.0:
        design[L.P_TILT_MAX] = 0.3
    P = _perturbed(design)
    cfg = LQRConfig(feedforward=feedforward)
    C = cfg.pack(design)
    s = nb.lqr_setup(design, cfg)
    rng = np.random.default_rng(11)
    B = 120
    X = np.concatenate([_near_hover(rng, B // 3, P, sc) for sc in (0.1, 0.4, 1.0)])
    X[-4:, L.QW:L.QZ + 1] = _gimbal_lock_quats(rng, 4)
    R = _random_refs(rng, B)
    U, aux = nb.lqr_control(X, R, P, s["Kp"], s["Kt"], s["A_pinv"], feedforward, design)
    U_rl, aux_rl = np.empty((B, L.NU)), np.empty((B, L.NAUX))
    for b in range(B):
        lqr_control(X[b], R[b], P, C, U_rl[b], aux_rl[b])
    np.testing.assert_allclose(U, U_rl, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(aux, aux_rl, rtol=RTOL, atol=ATOL)
    assert len(np.unique(aux_rl[:, 6])) > 1   # several flag combinations were exercised


@pytest.mark.parametrize("mode", ["attitude", "position"])
@pytest.mark.parametrize("eps", [0.0, 0.05])
@pytest.mark.parametrize("opt", ["full", "simplified"])
def test_smc_control_matches_rotorlab(mode, eps, opt):
    design = _P("paper1", opt)
    P = _perturbed(design)
    cfg = SMCConfig(mode=mode, boundary_layer=eps, xy=SMCGains(1.5, 0.2, 0.7))
    C = cfg.pack(design)
    params = nb.SMCParams(**nb.smc_setup(design, cfg))
    rng = np.random.default_rng(5)
    B = 120
    X = np.concatenate([_near_hover(rng, B // 3, P, sc) for sc in (0.1, 0.4, 1.0)])
    X[-4:, L.QW:L.QZ + 1] = _gimbal_lock_quats(rng, 4)
    R = _random_refs(rng, B)
    U, aux = nb.smc_control(X, R, P, params, design)
    U_rl, aux_rl = np.empty((B, L.NU)), np.empty((B, L.NAUX))
    for b in range(B):
        smc_control(X[b], R[b], P, C, U_rl[b], aux_rl[b])
    np.testing.assert_allclose(U, U_rl, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(aux, aux_rl, rtol=RTOL, atol=ATOL)


# --------------------------------------------------------------------------- closed loops


def _rl_closed_loop(X0, P, kind, C, pos_ref, att_ref, dt, n_steps, flip_cos, overspeed):
    B = X0.shape[0]
    X = X0.copy()
    summ = np.zeros((B, CL.NSUM))
    status = np.zeros(B, dtype=np.int64)
    steps = np.zeros(B, dtype=np.int64)
    limits = make_limits(flip_cos, overspeed, 1)   # summary at every step, no other limit
    for b in range(B):
        Rp = np.zeros(NRP)
        Rp[0:3] = pos_ref[b] if np.ndim(pos_ref) == 2 else pos_ref
        Rp[3:6] = att_ref[b] if np.ndim(att_ref) == 2 else att_ref
        Pb = P[b] if P.ndim == 2 else P
        Cb = C[b] if C.ndim == 2 else C
        st, k, _ = CL.run_closed_loop(
            X[b], Pb, kind, Cb, REF_SETPOINT, Rp, dt, n_steps, 1, 0, limits,
            np.zeros((0, L.NX)), np.zeros((0, L.NU)), np.zeros((0, L.NR)),
            np.zeros((0, L.NREC_AUX)), summ[b])
        status[b], steps[b] = st, k
    return X, summ, status, steps


def _compare(res, want):
    X, summ, status, steps = want
    np.testing.assert_array_equal(res.status, status)
    np.testing.assert_array_equal(res.steps, steps)
    np.testing.assert_allclose(res.x, X, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(res.summary, summ, rtol=RTOL, atol=ATOL)


def _start(P, B, seed, spread):
    return nb.hover_states(P, B, spread, seed)


@pytest.mark.parametrize("opt", ["full", "full_second_order"])
def test_lqr_closed_loop_matches_rotorlab(opt):
    P = _P("paper2", opt)
    s = nb.lqr_setup(P)
    C = LQRConfig().pack(P)
    X0 = _start(P, 4, 1, 0.3)
    pos_ref, att_ref = np.array([0.5, -0.3, -1.0]), np.array([0.05, -0.05, 0.4])
    res = nb.simulate_tilt_lqr(X0, P, s["Kp"], s["Kt"], s["A_pinv"], pos_ref, att_ref,
                               1e-3, 200)
    _compare(res, _rl_closed_loop(X0, P, CL.CTRL_LQR, C, pos_ref, att_ref, 1e-3, 200,
                                  -2.0, False))
    assert np.all(res.status == 0) and res.summary[0, nb.S_SAMPLES] == 200


def test_lqr_closed_loop_per_vehicle_and_failures():
    """Per-vehicle plants, design models, gains and references, the plants unlike the
    designs; some vehicles stop early (overspeed from the allocation, flip limit) and must
    be frozen where rotorlab stops them."""
    rng = np.random.default_rng(2)
    B = 6
    base = load_preset("paper2")
    design = np.array([pack(base.with_values(arm_length=a), ModelOptions())
                       for a in rng.uniform(0.2, 0.3, B)])
    P = design.copy()
    P[:, L.P_MASS] *= rng.uniform(0.9, 1.1, B)
    P[:, L.P_IYY] *= rng.uniform(0.9, 1.1, B)
    Kp, Kt, Ap, C = [], [], [], []
    for b in range(B):
        s = nb.lqr_setup(design[b])
        Kp.append(s["Kp"]), Kt.append(s["Kt"]), Ap.append(s["A_pinv"])
        C.append(LQRConfig().pack(design[b]))
    Kp, Kt, Ap, C = map(np.array, (Kp, Kt, Ap, C))
    X0 = _start(P[0], B, 3, 0.2)
    pos_ref = rng.uniform(-0.5, 0.5, (B, 3))
    pos_ref[1] = [30.0, 0.0, 0.0]               # saturates the rotors at once
    att_ref = np.zeros((B, 3))
    att_ref[3] = [0.0, 0.0, 3.0]
    X0[4, L.QW:L.QZ + 1] = nb.euler_to_quat(np.array([1.2, 0.0, 0.0]))  # beyond flip_cos
    X0[5, L.VX] = np.nan                        # a non-finite command at once
    for overspeed in (False, True):
        res = nb.simulate_tilt_lqr(X0, P, Kp, Kt, Ap, pos_ref, att_ref, 1e-3, 150,
                                   flip_cos=0.5, overspeed_fails=overspeed, design=design)
        want = _rl_closed_loop(X0, P, CL.CTRL_LQR, C, pos_ref, att_ref, 1e-3, 150, 0.5,
                               overspeed)
        _compare(res, want)
        assert (want[2] != 0).any() and (want[2] == 0).any()


def test_smc_closed_loop_nominal_controller_on_perturbed_plants():
    """One nominal SMC design flying a batch of perturbed plants (Monte Carlo style)."""
    rng = np.random.default_rng(9)
    B = 5
    design = _P("paper1", "full")
    P = np.tile(design, (B, 1))
    P[:, L.P_MASS] *= rng.uniform(0.8, 1.2, B)
    P[:, L.P_IXX] *= rng.uniform(0.8, 1.2, B)
    cfg = SMCConfig(mode="position", boundary_layer=0.05)
    X0 = _start(design, B, 6, 0.3)
    pos_ref, att_ref = np.array([0.3, 0.2, -1.0]), np.array([0.0, 0.0, 0.3])
    res = nb.simulate_conventional_smc(X0, P, pos_ref=pos_ref, att_ref=att_ref, dt=1e-3,
                                       n_steps=200, design=design,
                                       **nb.smc_setup(design, cfg))
    _compare(res, _rl_closed_loop(X0, P, CL.CTRL_SMC, cfg.pack(design), pos_ref, att_ref,
                                  1e-3, 200, -2.0, False))


@pytest.mark.parametrize("mode,eps,opt", [("attitude", 0.0, "full"),
                                          ("position", 0.0, "full"),
                                          ("position", 0.1, "simplified"),
                                          ("attitude", 0.0, "dc_motor")])
def test_smc_closed_loop_matches_rotorlab(mode, eps, opt):
    P = _P("paper1", opt)
    cfg = SMCConfig(mode=mode, boundary_layer=eps)
    C = cfg.pack(P)
    X0 = _start(P, 4, 4, 0.3)
    pos_ref, att_ref = np.array([0.3, 0.2, -1.0]), np.array([0.1, -0.1, 0.3])
    res = nb.simulate_conventional_smc(X0, P, pos_ref=pos_ref, att_ref=att_ref, dt=1e-3,
                                       n_steps=200, **nb.smc_setup(P, cfg))
    _compare(res, _rl_closed_loop(X0, P, CL.CTRL_SMC, C, pos_ref, att_ref, 1e-3, 200,
                                  -2.0, False))
