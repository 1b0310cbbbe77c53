"""``rotorlab.sim.resources``: a run's steps and recording memory estimated before it starts,
and refused with one line when they exceed the limits (``ROTORLAB_MAX_MEMORY_GB``, the step
limit), unless forced; counts that cannot be computed at all are refused even then."""

from __future__ import annotations

import dataclasses

import pytest

from rotorlab import cli, layout as L
from rotorlab.errors import ConfigError
from rotorlab.scenarios.objects import Output
from rotorlab.scenarios.scenario import MAX_COUNT, load_scenario
from rotorlab.sim.resources import (DEFAULT_MAX_MEMORY_GB, MAX_STEPS, RECORD_COLUMNS,
                                    check_resources, estimate, max_memory_gb)


def test_estimate_counts_steps_samples_and_bytes_of_the_recording():
    sc = load_scenario("tilt-stabilize")  # 10 s at 1 ms, a sample every 5 ms
    est = estimate(sc)
    assert RECORD_COLUMNS == L.NX + L.NU + L.NR + L.NREC_AUX == 63
    assert est.steps == sc.n_steps == 10_000
    assert est.samples == 10_000 // 5 + 2
    assert est.bytes == est.samples * 63 * 8
    assert check_resources(sc) == est


def test_the_estimate_is_the_recording_simulate_allocates(monkeypatch):
    """The arrays ``simulate`` allocates up front are what the estimate counts."""
    import numpy as np

    from rotorlab.sim import simulate as sim

    sc = load_scenario("smc-attitude", duration=0.5)
    sim.simulate(sc, progress=False)    # compile first: numba must not see the patched zeros
    allocated = []
    real = np.zeros

    def zeros(shape, *a, **k):
        arr = real(shape, *a, **k)
        if isinstance(shape, tuple) and len(shape) == 3:
            allocated.append(arr.nbytes)
        return arr
    monkeypatch.setattr(sim.np, "zeros", zeros)
    sim.simulate(sc, progress=False)
    assert sum(allocated) == estimate(sc).bytes


def test_a_recording_above_the_memory_limit_is_refused_unless_forced(monkeypatch):
    # 5e6 samples (sampled every step) x 504 bytes = 2.52 GB, and only 5e6 steps
    sc = load_scenario("tilt-stabilize", ["output.sample_period=0.001"], duration=5000.0)
    monkeypatch.delenv("ROTORLAB_MAX_MEMORY_GB", raising=False)
    with pytest.raises(ConfigError) as e:
        check_resources(sc)
    assert "2.52 GB" in str(e.value) and "limit of 2 GB" in str(e.value)
    assert e.value.key == "output.sample_period"
    assert check_resources(sc, force=True).bytes == (5_000_000 + 2) * 504
    monkeypatch.setenv("ROTORLAB_MAX_MEMORY_GB", "3")
    assert check_resources(sc).steps == 5_000_000


def test_more_steps_than_the_limit_are_refused_unless_forced():
    sc = load_scenario("tilt-stabilize", duration=1.0, dt=1e-9)
    with pytest.raises(ConfigError) as e:
        check_resources(sc)
    assert e.value.key == "duration" and "1e+09 plant steps" in str(e.value)
    assert MAX_STEPS < 1e9
    assert check_resources(sc, force=True).steps == 10**9


@pytest.mark.parametrize("changes, key", [
    ({"duration": 1e308}, "duration"),
    ({"dt": 5e-324}, "dt"),
    ({"control_rate": 1e-300}, "control_rate"),
    ({"output": Output(sample_period=1e300)}, "output.sample_period"),
])
def test_counts_beyond_what_can_be_counted_are_refused_by_the_scenario_itself(changes, key):
    """A Scenario built by hand refuses them as it is made (``Scenario.n_steps`` would raise
    OverflowError, the kernels' integers would overflow), so no run can start."""
    with pytest.raises(ConfigError) as e:
        dataclasses.replace(load_scenario("tilt-stabilize"), **changes)
    assert e.value.key == key and ("counted" in str(e.value) or "too small" in str(e.value))


def test_the_loader_refuses_counts_that_would_overflow_its_validation():
    for kwargs in ({"duration": 1e308}, {"dt": 5e-324}, {"dt": 1e-300, "duration": 1e-290}):
        with pytest.raises(ConfigError):
            load_scenario("tilt-stabilize", **kwargs)
    with pytest.raises(ConfigError) as e:
        load_scenario("tilt-stabilize", ["control_rate=1e-300"])
    assert e.value.key == "control_rate"
    assert MAX_COUNT == 2**53


@pytest.mark.parametrize("value", ["", "  "])
def test_memory_limit_defaults_when_unset_or_blank(monkeypatch, value):
    monkeypatch.setenv("ROTORLAB_MAX_MEMORY_GB", value)
    assert max_memory_gb() == DEFAULT_MAX_MEMORY_GB == 2.0


@pytest.mark.parametrize("value", ["lots", "0", "-1", "nan", "inf"])
def test_a_bad_memory_limit_is_a_config_error_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv("ROTORLAB_MAX_MEMORY_GB", value)
    with pytest.raises(ConfigError) as e:
        max_memory_gb()
    assert e.value.source == "ROTORLAB_MAX_MEMORY_GB"


def test_run_force_runs_above_the_limit(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("ROTORLAB_MAX_MEMORY_GB", "0.00001")  # 10 kB
    argv = ["run", "smc-attitude", "--duration", "0.5", "--out", str(tmp_path / "o"),
            "--no-plots"]
    assert cli.main(argv) == 2
    assert "above the limit of 1e-05 GB" in capsys.readouterr().err
    assert cli.main(argv + ["--force"]) == 0
    assert (tmp_path / "o" / "trajectory.csv").is_file()
