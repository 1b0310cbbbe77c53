"""Parameter uncertainty and Monte Carlo (``rotorlab.sim.uncertainty``,
``rotorlab.studies.montecarlo``, ``rotorlab montecarlo``).

Checked against what does not share their code: the drawn values' empirical bounds and
moments, the legacy spread keywords, a single ``simulate`` of each vehicle's own
parameters read by ``compute_metrics``, the table read back from its CSV, and numpy's
percentiles of it; bad input is one line and exit 2.
"""

from __future__ import annotations

import io
import json
import math
import os

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.analysis.formats import read_table
from rotorlab.analysis.metrics import AXES, compute_metrics
from rotorlab.errors import ConfigError
from rotorlab.sim.batch import perturbed_params
from cli_call import call

SC = "tilt-stabilize"


@pytest.fixture(scope="module")
def short():
    return rl.load_scenario(SC, duration=0.5)


def test_draws_stay_in_their_bounds_with_their_moments(short):
    n = 20000
    m0, izz0 = short.vehicle.mass, short.vehicle.izz
    P = perturbed_params(short, n, np.random.default_rng(11), vary={
        "mass": "uniform:rel:-0.1:0.2", "izz": "normal:abs:0.01",
        "arm_angle1": "uniform:abs:-0.3:0.3"})
    mass = P[:, L.P_MASS]
    assert mass.min() >= m0 * 0.9 and mass.max() <= m0 * 1.2
    # U[-0.1, 0.2]: both ends reached to within 1 % of the range, mean 0.05, sd 0.3/sqrt(12)
    assert mass.min() < m0 * (0.9 + 0.003) and mass.max() > m0 * (1.2 - 0.003)
    sd_u = 0.3 / math.sqrt(12.0)
    assert abs(mass.mean() / m0 - 1.05) < 4 * sd_u / math.sqrt(n)
    izz = P[:, L.P_IZZ]
    assert abs(izz.mean() - izz0) < 4 * 0.01 / math.sqrt(n)
    assert abs(izz.std() / 0.01 - 1.0) < 0.03
    # every other parameter is the nominal one; the derived trig follows the drawn angle
    others = [j for j in range(L.DERIVED0) if j not in (L.P_MASS, L.P_IZZ, L.P_ARM_ANGLE0)]
    np.testing.assert_array_equal(P[:, others], np.tile(short.params[others], (n, 1)))
    np.testing.assert_allclose(P[:, L.P_ARM_COS0], np.cos(P[:, L.P_ARM_ANGLE0]), atol=1e-15)
    np.testing.assert_allclose(P[:, L.P_ARM_SIN0], np.sin(P[:, L.P_ARM_ANGLE0]), atol=1e-15)
    assert np.ptp(P[:, L.P_ARM_ANGLE0]) > 0.5


def test_spread_keywords_are_the_uniform_relative_grammar(short):
    a = perturbed_params(short, 50, np.random.default_rng(4), mass=0.1, inertia=0.2)
    b = perturbed_params(short, 50, np.random.default_rng(4), vary={
        "mass": "uniform:rel:-0.1:0.1", "ixx": "uniform:rel:-0.2:0.2",
        "iyy": "uniform:rel:-0.2:0.2", "izz": "uniform:rel:-0.2:0.2"})
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ConfigError) as info:
        perturbed_params(short, 5, np.random.default_rng(0), {"mass": "normal:rel:0.1"},
                         mass=0.1)
    assert (info.value.source, info.value.key) == ("perturbed_params", "mass")


def test_same_seed_same_table_and_the_csv_holds_it(short, tmp_path):
    vary = {"mass": "normal:rel:0.05", "izz": "uniform:rel:-0.2:0.2"}
    a = rl.montecarlo(short, 6, seed=3, vary=vary)
    b = rl.montecarlo(short, 6, seed=3, vary=vary)
    c = rl.montecarlo(short, 6, seed=4, vary=vary)
    assert list(a.table) == list(b.table)
    for k in a.table:
        np.testing.assert_array_equal(a.table[k], b.table[k])
    assert not np.array_equal(a.table["mass"], c.table["mass"])
    paths = a.write(str(tmp_path / "mc"), plots=False)
    names, table = read_table(str(tmp_path / "mc" / "vehicles.csv"))
    assert names == list(a.table)
    np.testing.assert_array_equal(table, a.columns()[1])
    assert sorted(os.path.basename(p) for p in paths) == ["summary.json", "vehicles.csv",
                                                          "vehicles.parquet"]
    names_pq, table_pq = read_table(str(tmp_path / "mc" / "vehicles.parquet"))
    np.testing.assert_array_equal(table_pq, table)


def test_each_row_is_the_single_run_of_that_vehicle():
    """With ``redesign``, vehicle ``i`` of the table is the scenario with its mass, flown
    alone and measured by the single run's ``compute_metrics``."""
    sc = rl.load_scenario(SC, duration=2.0)
    mc = rl.montecarlo(sc, 3, seed=2, vary={"mass": "uniform:rel:-0.1:0.1"},
                       redesign=True, sample_period=0.01)
    t = mc.table
    for i in range(3):
        one = sc.with_values(**{"vehicle_overrides.mass": float(t["mass"][i]),
                                "output.sample_period": 0.01})
        res = rl.simulate(one, progress=False)
        m = compute_metrics(res)
        assert t["status"][i] == 0 and m["status"] == "ok"
        for a in AXES:
            assert t[f"{a}_settling_time_s"][i] == pytest.approx(m[a]["settling_time_s"],
                                                                 abs=1e-12)
            assert t[f"{a}_overshoot_pct"][i] == pytest.approx(m[a]["overshoot_pct"],
                                                               abs=1e-9)
        final = math.sqrt(sum(m[a]["final_error"] ** 2 for a in "xyz"))
        assert t["final_position_error_m"][i] == pytest.approx(final, rel=1e-12)
        assert t["peak_rotor_speed_rad_s"][i] == pytest.approx(m["peak_rotor_speed_rad_s"])
        assert t["peak_tilt_deg"][i] == pytest.approx(m["peak_tilt_deg"], rel=1e-12)
        flags = res.diagnostic("alloc_flags")
        assert t["time_saturated_s"][i] == pytest.approx(np.count_nonzero(flags) * 0.01)
    # the nominal controller (no redesign) flies the same plants differently
    nominal = rl.montecarlo(sc, 3, seed=2, vary={"mass": "uniform:rel:-0.1:0.1"},
                            sample_period=0.01)
    np.testing.assert_array_equal(nominal.table["mass"], t["mass"])
    assert not np.array_equal(nominal.table["final_position_error_m"],
                              t["final_position_error_m"])


def test_cli_writes_the_table_summary_and_figures(capsys, tmp_path):
    """Vehicles whose own rotor_speed_max is below what their redesigned controller asks
    fail (rotor_saturation = "fail"); the summary's rate and percentiles are of the CSV."""
    out = tmp_path / "mc"
    rc, stdout, err = call(capsys, "montecarlo", SC, "--n", "6", "--seed", "1",
                           "--duration", "0.5", "--set", "limits.rotor_saturation=fail",
                           "--vary", "rotor_speed_max=uniform:abs:-200:1500", "--redesign",
                           "--out", str(out))
    assert rc == 0, err
    assert "success rate" in stdout
    names, table = read_table(str(out / "vehicles.csv"))
    col = {n: table[:, j] for j, n in enumerate(names)}
    s = json.loads((out / "summary.json").read_text())
    ok = col["status"] == 0
    assert 0 < ok.sum() < 6                       # some completed, some did not
    assert np.all(col["simulated_s"][~ok] < 0.5)
    assert s["success_rate"] == pytest.approx(ok.mean())
    assert s["status_counts"] == {"ok": int(ok.sum()), "rotor_overspeed": int((~ok).sum())}
    assert s["n"] == 6 and s["seed"] == 1 and s["redesign"] is True
    assert s["vary"] == {"rotor_speed_max": "uniform:abs:-200.0:1500.0"}
    v = col["final_position_error_m"][ok]
    got = s["metrics"]["final_position_error_m"]
    assert got["n"] == ok.sum()
    assert [got["p5"], got["p50"], got["p95"]] == pytest.approx(
        list(np.percentile(v, [5, 50, 95])), rel=1e-12)
    assert {"histograms.png", "scatter_rotor_speed_max.png"} <= set(os.listdir(out))


def _one_line(err: str, *names: str) -> None:
    assert err.count("\n") == 1 and err.startswith("rotorlab: "), err
    assert "Traceback" not in err
    for n in names:
        assert n in err, (n, err)


@pytest.mark.parametrize("vary, names", [
    ("mass=uniform:rel:0.2:0.1", ["--vary", "mass", "above max"]),
    ("mass=normal:rel:-0.05", ["--vary", "mass", "negative"]),
    ("nosuch=normal:rel:0.05", ["--vary", "nosuch", "not a vehicle parameter"]),
    ("spin1=normal:rel:0.05", ["--vary", "spin1", "not a vehicle parameter"]),
    ("mass=uniform:rel:-1.5:0.1", ["--vary", "mass", "positive"]),
    ("tilt_max=uniform:abs:0:1", ["--vary", "tilt_max", "pi/2"]),
    ("mass=gauss:0.1", ["--vary", "mass", "not a distribution"]),
    ("mass=normal:abs:5", ["--vary", "mass", "drew", "vehicle"]),
    ("mass", ["--vary", "KEY=VALUE"]),
    ("rotor_speed_max=uniform:abs:-500:0", ["--vary", "rotor_speed", "initial state"]),
], ids=["min-above-max", "negative-sigma", "unknown-key", "spin-sign", "reaches-zero",
        "tilt-past-90", "grammar", "normal-draws-negative", "no-equals", "below-hover"])
def test_cli_bad_vary_is_one_line_and_exit_2(capsys, tmp_path, vary, names):
    out = tmp_path / "mc"
    rc, _, err = call(capsys, "montecarlo", SC, "--n", "40", "--duration", "0.1",
                      "--vary", vary, "--out", str(out))
    assert rc == 2
    _one_line(err, *names)
    assert not out.exists()


def test_the_progress_bar_moves_per_chunk_and_changes_nothing(short, monkeypatch):
    from rotorlab import progress
    from rotorlab.studies import runs

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    vary = {"mass": "uniform:rel:-0.1:0.1"}
    quiet = rl.montecarlo(short, 150, seed=5, vary=vary, chunk=64, progress=False)
    monkeypatch.setattr(progress, "DELAY", 0.0)
    sizes = []
    real = runs.fly
    monkeypatch.setattr(runs, "fly", lambda sc, P, r, first=0: sizes.append(len(P))
                        or real(sc, P, r, first))
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    shown = rl.montecarlo(short, 150, seed=5, vary=vary, chunk=64)
    assert sizes == [64, 64, 22]
    assert "montecarlo" in term.getvalue() and "/150 " in term.getvalue()
    for k in quiet.table:
        np.testing.assert_array_equal(shown.table[k], quiet.table[k])
