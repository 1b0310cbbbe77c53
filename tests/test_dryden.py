"""The ``dryden`` turbulence against independent computations: the spectrum of long generated
series (scipy's Welch estimate) against MIL-F-8785C's analytic PSD, their variance against
the intensity, the exact discretisation against scipy's matrix exponential (Van Loan) and
``cont2discrete``, the forming filters' frequency response against the spectra, the
stream's determinism per (seed, vehicle), the same vehicle alone, in a batch and in a
chunked Monte Carlo, and its bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg, signal

import rotorlab as rl
from rotorlab import layout as L
from rotorlab import streams
from rotorlab.disturbances import dryden as DR
from rotorlab.errors import ConfigError
from rotorlab.studies.runs import fly

# short scale lengths and a fast airspeed: many correlation times in a short series
FAST = rl.Dryden(intensity=1.5, altitude=3.0, airspeed=10.0, seed=11)
DT = 0.01


def _series(cfg: rl.Dryden, n: int, vehicles: range) -> np.ndarray:
    """``(vehicles, n, 3)`` turbulence, world NED; heading 0: (u, v, w) = (N, E, D)."""
    return np.stack([cfg.series(n, DT, vehicle=b) for b in vehicles])


@pytest.fixture(scope="module")
def long_series() -> np.ndarray:
    return _series(FAST, 2 ** 17, range(8))      # 8 streams of 1311 s


def test_the_welch_spectrum_matches_the_analytic_psd_over_two_decades(long_series):
    f, S = signal.welch(long_series, fs=1.0 / DT, nperseg=4096, axis=1)
    S = S.mean(axis=0)                           # (freq, 3), one-sided per Hz
    want = 2.0 * np.pi * FAST.psd(2.0 * np.pi * f)   # Phi per rad/s -> per Hz
    for lo in (0.05, 0.5):                       # the decades [0.05, 0.5] and [0.5, 5] Hz
        band = (f >= lo) & (f <= 10.0 * lo)
        ratio = (S[band] / want[band]).mean(axis=0)
        np.testing.assert_allclose(ratio, 1.0, atol=0.10)
    # up to Nyquist (50 Hz) the samples of the continuous process have its spectrum folded
    # at the sampling rate, which an exact discretisation gives and an Euler step does not
    fs = 1.0 / DT
    folded = sum(2.0 * np.pi * FAST.psd(2.0 * np.pi * np.abs(f + k * fs))
                 for k in range(-2000, 2001))
    band = (f >= 5.0) & (f <= 50.0)
    assert (S[band] / want[band]).mean() > 1.3               # the fold matters up there
    np.testing.assert_allclose((S[band] / folded[band]).mean(axis=0), 1.0, atol=0.02)


def test_the_variance_is_the_intensity(long_series):
    (su, sv, sw), _ = FAST.scales()
    var = long_series.reshape(-1, 3).var(axis=0)
    np.testing.assert_allclose(var, [su ** 2, sv ** 2, sw ** 2], rtol=0.05)
    assert sw == 1.5 and su > sw                 # intensity is sigma_w; horizontal larger
    # the spectra integrate to the variance (the one-sided convention)
    w = np.geomspace(1e-5, 1e5, 400001)
    np.testing.assert_allclose(np.trapezoid(FAST.psd(w), w, axis=0),
                               [su ** 2, sv ** 2, sw ** 2], rtol=2e-3)


def test_the_low_altitude_scales_of_mil_f_8785c():
    cfg = rl.Dryden(intensity=2.0, altitude=100 * 0.3048)
    (su, sv, sw), (lu, lv, lw) = cfg.scales()
    h = 100.0                                     # ft
    assert lw == pytest.approx(h * 0.3048, rel=1e-14)
    assert lu == lv == pytest.approx(h / (0.177 + 0.000823 * h) ** 1.2 * 0.3048, rel=1e-14)
    assert su == sv == pytest.approx(2.0 / (0.177 + 0.000823 * h) ** 0.4, rel=1e-14)
    # below 10 ft the scales are those at 10 ft
    assert rl.Dryden(altitude=1.0).scales() == rl.Dryden(altitude=3.048).scales()


def _van_loan(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    n = len(A)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, B @ B.T, A.T
    E = linalg.expm(M * dt)
    Phi = E[n:, n:].T
    return Phi, Phi @ E[:n, n:]


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 0.02, 0.5])
def test_the_discretisation_is_scipys_van_loan_to_round_off(dt):
    sigma, scale, speed = (1.3, 1.1, 0.7), (40.0, 25.0, 6.0), 4.0
    u, v, w = DR.discrete_filters(sigma, scale, speed, dt)
    # u: x' = -a x + sigma sqrt(2a) n
    a = speed / scale[0]
    A, B = np.array([[-a]]), np.array([[sigma[0] * math.sqrt(2.0 * a)]])
    Phi, Q = _van_loan(A, B, dt)
    Ad = signal.cont2discrete((A, B, np.eye(1), np.zeros((1, 1))), dt, method="zoh")[0]
    assert u[0] == pytest.approx(Phi[0, 0], rel=1e-14) == pytest.approx(Ad[0, 0], rel=1e-14)
    assert u[1] ** 2 == pytest.approx(Q[0, 0], rel=1e-12)
    assert u[2] ** 2 == pytest.approx(linalg.solve_continuous_lyapunov(A, -B @ B.T)[0, 0],
                                      rel=1e-12)
    for blk, s, ln in ((v, sigma[1], scale[1]), (w, sigma[2], scale[2])):
        a = speed / ln
        A, B = np.array([[-a, 0.0], [1.0, -a]]), np.array([[1.0], [0.0]])
        Phi, Q = _van_loan(A, B, dt)
        Ad = signal.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), dt, method="zoh")[0]
        np.testing.assert_allclose(Phi, Ad, rtol=1e-13, atol=0)
        mine = np.array([[blk[DR.F_E], 0.0], [blk[DR.F_EDT], blk[DR.F_E]]])
        np.testing.assert_allclose(mine, Phi, rtol=1e-13, atol=1e-300)
        Lq = np.array([[blk[DR.F_Q11], 0.0], [blk[DR.F_Q21], blk[DR.F_Q22]]])
        np.testing.assert_allclose(Lq @ Lq.T, Q, rtol=1e-10, atol=0)
        P = linalg.solve_continuous_lyapunov(A, -B @ B.T)
        Lp = np.array([[blk[DR.F_P11], 0.0], [blk[DR.F_P21], blk[DR.F_P22]]])
        np.testing.assert_allclose(Lp @ Lp.T, P, rtol=1e-12)
        C = np.array([[blk[DR.F_C1], blk[DR.F_C2]]])
        assert (C @ P @ C.T)[0, 0] == pytest.approx(s ** 2, rel=1e-12)


def _response(A, B, C, w):
    """``C (j w I - A)^-1 B`` at each angular frequency ``w`` (rad/s)."""
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    n = len(A)
    return np.array([(C @ np.linalg.solve(1j * x * np.eye(n) - A, B))[0, 0] for x in w])


def test_the_forming_filters_give_the_spectra():
    # the state-space blocks driven by unit white noise: one-sided PSD |H(jw)|^2 / pi
    cfg = rl.Dryden(intensity=0.9, altitude=20.0, airspeed=3.0)
    (su, sv, sw), (lu, lv, lw) = cfg.scales()
    w = np.geomspace(1e-3, 1e3, 200)
    _, v, z = DR.discrete_filters((su, sv, sw), (lu, lv, lw), 3.0, 0.01)
    want = cfg.psd(w)
    for blk, ln, k in ((v, lv, 1), (z, lw, 2)):
        a = 3.0 / ln
        h = _response([[-a, 0.0], [1.0, -a]], [[1.0], [0.0]],
                      [[blk[DR.F_C1], blk[DR.F_C2]]], w)
        np.testing.assert_allclose(np.abs(h) ** 2 / np.pi, want[:, k], rtol=1e-10)
    a = 3.0 / lu
    h = _response([[-a]], [[su * math.sqrt(2 * a)]], [[1.0]], w)
    np.testing.assert_allclose(np.abs(h) ** 2 / np.pi, want[:, 0], rtol=1e-10)


def test_the_stream_is_a_function_of_seed_and_vehicle():
    a = FAST.series(500, DT, vehicle=3)
    assert np.array_equal(a, FAST.series(500, DT, vehicle=3))
    assert np.array_equal(a, dataclasses.replace(FAST, vehicle=3).series(500, DT, vehicle=0))
    assert not np.allclose(a, FAST.series(500, DT, vehicle=4))
    assert not np.allclose(a, dataclasses.replace(FAST, seed=12).series(500, DT, vehicle=3))
    # a longer series starts with the shorter one
    assert np.array_equal(FAST.series(2000, DT, vehicle=3)[:500], a)
    # the heading turns (u, v) into world axes
    h = dataclasses.replace(FAST, heading=math.radians(90.0)).series(500, DT, vehicle=3)
    np.testing.assert_allclose(h[:, 0], -a[:, 1], atol=1e-12)
    np.testing.assert_allclose(h[:, 1], a[:, 0], atol=1e-12)
    np.testing.assert_array_equal(h[:, 2], a[:, 2])


AERO = rl.Aero(body_linear=(0.4, 0.4, 0.4), rotor_drag=1e-4)
TURB = rl.Dryden(intensity=2.0, altitude=5.0, airspeed=8.0, seed=5)


def _scenario(duration=0.5):
    sc = rl.load_scenario("tilt-stabilize")
    return dataclasses.replace(sc, duration=duration, disturbances=(AERO, TURB))


def test_vehicle_b_alone_in_a_batch_and_in_a_chunked_monte_carlo():
    sc = _scenario()
    batch = rl.simulate_batch(sc, n=70, record="full", progress=False)
    b = 67                                          # the second group of 64 lanes
    alone = rl.simulate(dataclasses.replace(sc, disturbances=(
        AERO, dataclasses.replace(TURB, vehicle=b))))
    assert np.array_equal(batch.x[b], alone.x)
    one = rl.simulate_batch(sc, n=1, first_vehicle=b, record="full", progress=False)
    assert np.array_equal(one.x[0], alone.x)
    assert not np.array_equal(batch.x[b], batch.x[b - 1])   # each its own turbulence
    vary = {"mass": "uniform:rel:0:0"}
    whole = rl.montecarlo(sc, 130, vary=vary, chunk=256, progress=False)
    chunked = rl.montecarlo(sc, 130, vary=vary, chunk=64, progress=False)
    for k in whole.table:
        np.testing.assert_array_equal(whole.table[k], chunked.table[k], err_msg=k)
    # vehicle b flown on its own as the study's vehicle b
    single = fly(whole.scenario, whole.scenario.params[None], False, b)
    for k, v in single.items():
        np.testing.assert_array_equal(v[0], whole.table[k][b], err_msg=k)
    assert len(np.unique(whole.table["position_rmse_m"])) > 100


def test_off_is_bit_identical_and_it_moves_the_vehicle():
    sc = _scenario()
    plain = dataclasses.replace(sc, disturbances=(AERO,))
    D = np.stack([plain.disturbance_params, sc.disturbance_params])
    batch = rl.simulate_batch(sc, disturbances=D, record="full", progress=False)
    assert np.array_equal(batch.x[0], rl.simulate(plain).x)
    assert np.abs(batch.x[1, :, :3] - batch.x[0, :, :3]).max() > 1e-3


def test_it_acts_through_aero_and_its_bad_input():
    with pytest.raises(ConfigError) as e:
        rl.pack_disturbances((TURB,))
    assert "aero" in str(e.value) and e.value.key == "disturbances[0]"
    for kw, key in (({"intensity": -1.0}, "intensity"), ({"altitude": 400.0}, "altitude"),
                    ({"airspeed": 0.0}, "airspeed"), ({"seed": -1}, "seed"),
                    ({"vehicle": -2}, "vehicle"), ({"seed": 1.5}, "seed")):
        with pytest.raises(ConfigError) as e:
            rl.Dryden(**kw)
        assert e.value.key == key and "\n" not in str(e.value)


def test_from_a_scenario_file(tmp_path):
    f = tmp_path / "turb.toml"
    f.write_text('base = "tilt-stabilize"\nname = "turb"\nduration = 0.5\n'
                 '[[disturbances]]\ntype = "aero"\nbody_linear = [0.2, 0.2, 0.2]\n'
                 '[[disturbances]]\ntype = "dryden"\nintensity = 1.0\nheading_deg = 90.0\n'
                 'seed = 4\n')
    sc = rl.load_scenario(str(f))
    d = sc.disturbances[1]
    assert isinstance(d, rl.Dryden) and d.heading == pytest.approx(math.pi / 2) and d.seed == 4
    assert rl.simulate(sc).ok
    assert L.NDP_PLUGINS >= sum(s.slots.size for s in rl.DISTURBANCES)


def test_the_streams_log_is_the_c_librarys_to_2_ulp():
    rng = np.random.default_rng(1)
    u = np.concatenate([(rng.integers(0, 2 ** 53, 20000).astype(np.float64) + 0.5) * 2.0 ** -53,
                        (np.arange(50) + 0.5) * 2.0 ** -53, 1.0 - np.arange(50) * 2.0 ** -53,
                        np.geomspace(2.0 ** -63, 1.0, 5000)])
    mine = np.array([streams.log_unit(x) for x in u])
    ref = np.log(u)
    assert np.all(np.abs(mine - ref) <= 2.0 * np.spacing(np.abs(ref)))
