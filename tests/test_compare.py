"""``rotorlab compare``: every controller flies the same scenario (and, with a Monte Carlo,
the same drawn vehicles); the table is what each run's own numbers give; what cannot fly is
skipped with its reason; bad input is one line and exit 2."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

import rotorlab as rl
from rotorlab.errors import ConfigError
from rotorlab.studies.compare import COLUMNS, compare, settings_for
from tests.cli_call import call

SC = dataclasses.replace(rl.load_scenario("smc-waypoint"), duration=4.0)


@pytest.fixture(scope="module")
def comparison():
    # the scenario's own SMC, and open_loop, which compare does not fly (no feedback)
    return compare(SC, ["smc", "open_loop"], montecarlo=64, seed=5)


def test_each_row_is_its_runs_own_numbers(comparison):
    assert list(comparison.rows) == ["smc"]
    res = comparison.runs["smc"]
    r = comparison.rows["smc"]
    assert res.scenario.vehicle == SC.vehicle and res.scenario.reference == SC.reference
    assert res.scenario.initial == SC.initial and res.scenario.disturbances == SC.disturbances
    err = np.sqrt(((res.position - np.asarray(SC.reference.position)) ** 2).sum(axis=1))
    assert r["final_position_error_m"] == pytest.approx(err[-1], rel=1e-12)
    assert r["position_error_max_m"] == pytest.approx(err.max(), rel=1e-12)
    assert r["peak_rotor_speed_rad_s"] == res.rotor_speed.max()
    assert r["status"] == "ok"


def test_the_monte_carlo_is_the_same_vehicles_and_its_percentiles_are_numpys(comparison):
    st = comparison.studies["smc"]
    again = rl.montecarlo(dataclasses.replace(SC, controller=settings_for("smc", SC)), 64,
                          seed=5, vary={"mass": "uniform:rel:-0.15:0.15"})
    assert np.array_equal(st.table["mass"], again.table["mass"])
    m0 = SC.vehicle.mass
    assert np.all(np.abs(st.table["mass"] / m0 - 1.0) <= 0.15 + 1e-12)
    ok = st.table["status"] == 0
    r = comparison.rows["smc"]
    assert r["mc_success_rate"] == pytest.approx(ok.mean())
    fe = st.table["final_position_error_m"][ok]
    assert r["mc_final_position_error_p50_m"] == pytest.approx(np.percentile(fe, 50))
    assert r["mc_final_position_error_p95_m"] == pytest.approx(np.percentile(fe, 95))


def test_what_cannot_fly_is_skipped_with_its_reason(comparison):
    assert "open_loop" in comparison.skipped
    assert "no feedback" in comparison.skipped["open_loop"]
    md = comparison.to_markdown()
    assert "skipped open_loop: open loop" in md and md.count("| smc |") == 1


def test_cli_writes_the_table_and_the_overlays(tmp_path, capsys):
    out = tmp_path / "cmp"
    code, so, se = call(capsys, "compare", "smc-waypoint", "--duration", "3",
                        "--controllers", "smc,external", "--out", str(out))
    assert code == 0, se
    names = {p.name for p in out.iterdir()}
    assert {"comparison.csv", "comparison.md", "comparison_position.png",
            "comparison_attitude.png", "comparison_actuators.png"} <= names
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["controller"] for r in rows] == ["smc"]
    assert set(rows[0]) == {"controller"} | {c for c in COLUMNS if not c.startswith("mc_")}
    assert "skipped external" in (out / "comparison.md").read_text()
    assert "| smc | ok |" in so


@pytest.mark.parametrize("argv, key", [
    (["--controllers", "smc,nope"], "unknown controller 'nope' (known: "),
    (["--controllers", "smc,smc"], "given twice"),
    (["--controllers", "smc", "--vary", "mass=normal:rel:0.1"], "--montecarlo N"),
    (["--controllers", "smc", "--montecarlo", "8", "--vary", "mass=normal:rel:-1"],
     "must not be negative"),
    (["--controllers", "smc", "--montecarlo", "8", "--vary", "nope=normal:rel:0.1"],
     "nope"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, key):
    out = tmp_path / "o"
    code, so, se = call(capsys, "compare", "smc-waypoint", "--out", str(out), *argv)
    assert code == 2 and key in se and se.strip().count("\n") == 0, se
    assert not out.exists()


def test_python_api_raises_the_same_error():
    with pytest.raises(ConfigError) as e:
        compare(SC, "smc,nope")
    assert "known: " in e.value.problem
