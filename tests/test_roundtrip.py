"""A run's ``scenario.toml`` repeats the run exactly: for every built-in scenario, and with
Hypothesis-chosen valid overrides (gains, reference, initial state, vehicle values scaled
a little; a duration that is a whole number of steps), running the written
``scenario.toml`` again gives a bit-identical ``trajectory.csv``, the same exit code and
the same ``scenario.toml``.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from rotorlab import builtin_names, cli
from rotorlab.scenarios.scenario import load_scenario, resolved_tables

NAMES = builtin_names()
TABLES = {n: resolved_tables(load_scenario(n)) for n in NAMES}
EXAMPLES = 100 if os.environ.get("CI") else 30


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    rc = cli.main(list(argv))
    return rc, capsys.readouterr().err


def _twice(capsys: pytest.CaptureFixture[str], tmp: str, name: str,
           extra: list[str]) -> tuple[int, int, str]:
    a, b = os.path.join(tmp, "a"), os.path.join(tmp, "b")
    rc1, err = _run(capsys, "run", name, "--out", a, "--no-plots", *extra)
    if rc1 == 2:
        return rc1, rc1, err
    rc2, err2 = _run(capsys, "run", os.path.join(a, "scenario.toml"), "--out", b, "--no-plots")
    assert rc2 == rc1, (rc1, rc2, err2)
    for f in ("trajectory.csv", "scenario.toml", "metrics.json"):
        assert Path(a, f).read_bytes() == Path(b, f).read_bytes(), f
    return rc1, rc2, err


def _short(name: str) -> str:
    """A duration of about 0.05 s that is a whole number of control periods."""
    t = TABLES[name]
    period = max(t["dt"], 1.0 / t["control_rate"])
    return repr(round(0.05 / period) * period)


@pytest.mark.parametrize("name", NAMES)
def test_every_builtin_scenario_toml_repeats_its_run(capsys, tmp_path, name):
    rc, _, err = _twice(capsys, str(tmp_path), name, ["--duration", _short(name)])
    assert rc == 0, err


def _numbers(d: Any, prefix: str) -> list[tuple[str, Any]]:
    """Dotted keys of the numbers (and lists of numbers) under ``d``."""
    out = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out += _numbers(v, key + ".")
        elif isinstance(v, float) or (isinstance(v, list) and v and all(
                isinstance(e, float) for e in v)):
            out.append((key, v))
    return out


def _toml(v: Any) -> str:
    return "[" + ", ".join(repr(float(e)) for e in v) + "]" if isinstance(v, list) else \
        repr(float(v))


_SHIFTED = {"reference.position": 0.5, "reference.attitude_deg": 5.0,
            "initial.position": 0.5, "initial.velocity": 0.2, "initial.attitude_deg": 5.0,
            "initial.body_rates": 0.2}
_SCALED_VEHICLE = ("mass", "ixx", "iyy", "izz", "k_f", "k_m", "j_rotor", "arm_length")


@st.composite
def valid_overrides(draw: Any) -> tuple[str, list[str]]:
    name = draw(st.sampled_from(NAMES))
    t = TABLES[name]
    candidates = _numbers(t["controller"], "controller.")
    candidates += [(k, v) for k, v in _numbers(t, "") if k in _SHIFTED]
    candidates += [(f"vehicle_overrides.{k}", t["vehicle_overrides"][k])
                   for k in _SCALED_VEHICLE if k in t.get("vehicle_overrides", {})]
    chosen = draw(st.lists(st.sampled_from(candidates), max_size=4,
                           unique_by=lambda kv: kv[0]))
    argv = []
    for key, v in chosen:
        if key in _SHIFTED:
            d = _SHIFTED[key]
            new = [e + draw(st.floats(-d, d)) for e in v]
        else:
            f = st.floats(0.8, 1.25)
            new = [e * draw(f) for e in v] if isinstance(v, list) else v * draw(f)
        argv.append(f"--set={key}={_toml(new)}")
    period = max(t["dt"], 1.0 / t["control_rate"])
    argv.append(f"--duration={draw(st.integers(1, 40)) * period!r}")
    return name, argv


@settings(max_examples=EXAMPLES, deadline=None, derandomize=bool(os.environ.get("CI")),
          suppress_health_check=list(HealthCheck))
@given(valid_overrides())
def test_scenario_toml_repeats_a_run_with_any_valid_overrides(capsys, ex):
    name, argv = ex
    with tempfile.TemporaryDirectory() as tmp:
        rc, _, err = _twice(capsys, tmp, name, argv)
    assume(rc != 2)  # a combination the scenario's own checks refuse (rare)
    assert rc in (0, 3), err


def test_an_angle_that_no_rounding_reads_back_is_written_exactly(capsys, tmp_path):
    """Found by the property above: 2.977147881628022 deg was written as
    2.9771478816280226, one ulp off in radians; the re-run's theta_ref differed."""
    from rotorlab.config import degrees_exact

    rad = math.radians(2.977147881628022)
    assert math.radians(degrees_exact(rad)) == rad
    rc, _, err = _twice(capsys, str(tmp_path), "tilt-circle",
                        ["--set=reference.attitude_deg=[10.0, 2.977147881628022, 0.0]",
                         "--duration=0.005"])
    assert rc == 0, err
