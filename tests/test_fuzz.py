"""Fuzzing the README's promise with Hypothesis: whatever the scenario file and the command
line hold, ``rotorlab run`` exits 0, 2 (bad input: ONE line on stderr, ``rotorlab: ...``) or
3 (the simulation failed: its files written, ``metrics.json``'s status not ``"ok"``), never
1 and never with a traceback.

Examples start from a built-in scenario's resolved tables (every key it has), then replace,
delete or insert keys and values with hostile ones (wrong types, huge, tiny, negative, NaN
and infinite numbers, huge integers, long strings with control characters, nested lists,
unknown keys, empty tables), or write broken TOML; the command line adds random
``--set``, ``--dt`` and odd ``--out`` paths. ``--duration`` is always set last, to at most
0.05 s, so that each example simulates little.

Profiles: the suite (``make test``, CI) runs 1,000 derandomised examples, the same ones every
time; ``ROTORLAB_FUZZ_EXAMPLES=N`` (``make fuzz``: 20,000) runs N random ones.
``ROTORLAB_FUZZ_LOG=FILE`` appends one line per example (exit code, first stderr line) for a
report.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rotorlab import builtin_names, cli
from rotorlab.errors import escape_line
from rotorlab.scenarios.scenario import load_scenario, resolved_tables, to_toml

_COMMON = dict(deadline=None, suppress_health_check=list(HealthCheck))
settings.register_profile("suite", derandomize=True, max_examples=1000, **_COMMON)
_N = os.environ.get("ROTORLAB_FUZZ_EXAMPLES")
if _N:
    settings.register_profile("fuzz", max_examples=int(_N), derandomize=False, **_COMMON)
settings.load_profile("fuzz" if _N else "suite")

NAMES = builtin_names()
TABLES = {n: resolved_tables(load_scenario(n)) for n in NAMES}
MAX_FLIGHT = 0.05  # s simulated per example, at most
MAX_STEPS = 1000   # plant steps per example, at most (0.05 s at dt = 50 us)
LOG = os.environ.get("ROTORLAB_FUZZ_LOG")

# ----------------------------------------------------------------------------- strategies

_CONTROL = "".join(chr(i) for i in range(32)) + "\x7f\x85\u2028\u2029"
hostile_floats = st.one_of(
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 5e-324, -5e-324, 1e308, -1e308, 1.7976931348623157e308,
                     math.inf, -math.inf, math.nan, 1e-9, 1e9, 0.5, 2.0, 1e15]),
    st.floats(allow_nan=True, allow_infinity=True))
hostile_ints = st.one_of(st.sampled_from([0, -1, 1, 2**53 + 1, 2**63, -2**63, 10**400, 10**30]),
                         st.integers(-10**6, 10**6))
hostile_strings = st.one_of(
    st.sampled_from(["", "clip", "fail", "hover", "lqr", "smc", "setpoint", "circle", "paper2",
                     "paper1", "first_order", "ideal", "full", "nan", "inf", "../../etc",
                     "x" * 5000]),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=40),
    st.text(alphabet=_CONTROL + "ab", max_size=300))
scalars = st.one_of(hostile_floats, hostile_ints, hostile_strings, st.booleans())
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=8),
                            st.dictionaries(st.sampled_from(["type", "a", "gain", "k", "x"]),
                                            inner, max_size=3)),
    max_leaves=12)
key_names = st.one_of(st.sampled_from(["type", "gain", "colour", "k", "mass", "position",
                                       "dt", "duration", "x"]),
                      st.text(alphabet=st.characters(blacklist_categories=("Cs",)),
                              min_size=1, max_size=12))


def _paths(d: dict[str, Any], prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = []
    for k, v in d.items():
        out.append(prefix + (k,))
        if isinstance(v, dict):
            out += _paths(v, prefix + (k,))
        elif isinstance(v, list):
            for i, e in enumerate(v):
                out.append(prefix + (k, i))
                if isinstance(e, dict):
                    out += _paths(e, prefix + (k, i))
    return out


def _parent(d: Any, path: tuple[Any, ...]) -> Any:
    for p in path[:-1]:
        d = d[p]
    return d


def _near(v: Any, draw: Any) -> Any:
    """A value like ``v``: the same type, perturbed to an extreme."""
    if isinstance(v, bool):
        return not v
    if isinstance(v, (int, float)):
        return draw(st.sampled_from([-v, v * 1e6, v * 1e-6, v + 1e-9, 0 * v, float(v) * 1.5]))
    if isinstance(v, list):
        return draw(st.lists(st.sampled_from(v) if v else values, max_size=len(v) + 2))
    return draw(hostile_strings)


@st.composite
def mutated_tables(draw: Any) -> tuple[str, dict[str, Any]]:
    """A built-in's resolved tables with 0 to 3 mutations: mostly values near the valid
    ones (so that runs start and some of them fail), else anything."""
    name = draw(st.sampled_from(NAMES))
    d = json.loads(json.dumps(TABLES[name]))  # a deep copy of plain data
    for _ in range(draw(st.integers(0, 3))):
        paths = _paths(d)
        if not paths:
            break
        op = draw(st.sampled_from(["near", "near", "near", "replace", "delete", "insert",
                                   "empty"]))
        path = draw(st.sampled_from(paths))
        parent = _parent(d, path)
        last = path[-1]
        if op == "replace":
            parent[last] = draw(values)
        elif op == "near":
            parent[last] = _near(parent[last], draw)
        elif op == "delete":
            del parent[last]
        elif op == "insert":
            target = parent[last] if isinstance(parent[last], dict) else (
                parent if isinstance(parent, dict) else d)
            target[draw(key_names)] = draw(values)
        elif op == "empty":
            parent[last] = {} if isinstance(parent[last], dict) else []
    return name, d


set_keys = st.one_of(
    st.sampled_from(["controller.q_position", "controller.gain", "vehicle_overrides.mass",
                     "vehicle_overrides.rotor_speed_max", "model.rotor_model", "limits.flip_deg",
                     "limits.rotor_saturation", "metrics.settle_band", "initial.rotor_speed",
                     "reference.position", "reference.attitude_deg", "dt", "control_rate",
                     "output.sample_period", "vehicle", "controller.type", "reference.type",
                     "name", "notes", "disturbances", "initial.position", "a.b.c", "model",
                     "initial.body_rates", "initial.attitude_deg", "initial.velocity",
                     "vehicle_overrides.rotor_tau", "model.servo_model",
                     "vehicle_overrides.k_f", "vehicle_overrides.izz"]),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=20))
set_values = st.one_of(
    st.sampled_from(["1", "0", "-1", "nan", "inf", "-inf", "1e308", "5e-324", "1e-300",
                     "\"clip\"", "\"fail\"", "\"first_order\"", "[1.0,2.0,3.0]", "[]", "{}",
                     "[[1]]", "\"\"", "true", "\"hover\"", "10" + "0" * 400, "abc", "[1,",
                     "{ a = 1 }", "\"paper1\"", "[1e3,-1e3,1e3]", "[170.0,0.0,0.0]", "1e-3",
                     "0.1", "100", "\"dc_motor\"", "\"second_order\"", "[1e308,0,0]"]),
    hostile_floats.map(repr),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=30))
failing_sets = st.sampled_from([  # valid input whose run fails (exit 3), or nearly
    "limits.rotor_saturation=\"fail\"", "limits.flip_deg=1.0", "limits.flip_deg=0.001",
    "initial.body_rates=[300.0,0.0,0.0]", "initial.body_rates=[1e3,-1e3,1e3]",
    "initial.attitude_deg=[175.0,0.0,0.0]", "initial.velocity=[1e5,0.0,0.0]",
    "vehicle_overrides.rotor_speed_max=1.0", "model.rotor_model=\"first_order\"",
    "initial.rotor_speed=1e6", "initial.rotor_speed=0.0", "reference.position=[1e6,0.0,0.0]",
    "vehicle_overrides.mass=100.0", "vehicle_overrides.izz=1e-9", "metrics.settle_band=1e308",
    "metrics.settle_band=5e-324", "output.sample_period=0.05"])
odd_outs = st.sampled_from(["plain", "sub/dir/deeper", "a b", "é", "dot.toml", "x" * 200,
                            "trajectory.csv", ".hidden", "-dash", "new\nline", "./.",
                            "o/" + "y" * 255])
good_dts = st.sampled_from([0.001, 0.0005, 0.002, 0.00025])


@st.composite
def command_lines(draw: Any) -> tuple[list[str], str | None]:
    """Arguments after the scenario: ``--set``, ``--dt`` and ``--out``; and the relative
    ``--out`` (``None``: the test's own folder). ``--opt=VALUE``, so that a value starting
    with ``-`` is not taken for an option."""
    argv: list[str] = []
    for _ in range(draw(st.integers(0, 3))):
        item = draw(st.one_of(failing_sets, failing_sets, failing_sets,
                              st.builds(lambda k, v: f"{k}={v}", set_keys, set_values)))
        argv.append(f"--set={item}")
    if draw(st.integers(0, 3)) == 0:
        argv.append("--dt=" + repr(draw(st.one_of(hostile_floats, good_dts))))
    out = draw(st.one_of(st.none(), st.none(), st.none(), odd_outs))
    return argv, out


@st.composite
def examples(draw: Any) -> tuple[str, str, list[str], str | None, float]:
    """(base scenario, TOML text, argv after it, --out, --duration)."""
    kind = draw(st.sampled_from(["mutated"] * 6 + ["syntax", "builtin"]))
    name, tables = draw(mutated_tables())
    if kind == "builtin":
        text = to_toml(TABLES[name])
    else:
        try:
            text = to_toml(tables)
        except (TypeError, ValueError):  # what to_toml cannot write: broken TOML instead
            kind = "syntax"
        if kind == "syntax":
            text = to_toml(TABLES[name])
            cut = draw(st.integers(0, len(text)))
            text = text[:cut] + draw(st.sampled_from(["\"", "[", "= =", "\x00", "]]", "\n[a",
                                                      "\nx = 1\nx = 2", "{", "\\u"])) + \
                text[cut:]
    argv, out = draw(command_lines())
    duration = draw(st.sampled_from([0.01, 0.02, 0.05] * 3 + [0.0, 0.001, 0.0105, -0.01]))
    return name, text, argv, out, duration


# ----------------------------------------------------------------------------- the property


def _call(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        rc = cli.main(argv)
    except SystemExit as e:
        rc = int(e.code) if isinstance(e.code, int) else 2
    out, err = capsys.readouterr()
    return rc, out, err


def _flight(argv: list[str], text: str) -> None:
    """Never more than MAX_FLIGHT s simulated: --duration is the last option, so it wins."""
    last = [a for a in argv if a.startswith("--duration=")][-1]
    assert float(last.split("=", 1)[1]) <= MAX_FLIGHT


@given(examples())
def test_any_input_exits_0_2_or_3_as_promised(capsys, monkeypatch, ex):
    name, text, extra, out, duration = ex
    # a dt made tiny by a mutation is refused like a billion-step run (exit 2), so that no
    # example simulates more than MAX_STEPS steps
    monkeypatch.setattr("rotorlab.sim.resources.MAX_STEPS", MAX_STEPS)
    with tempfile.TemporaryDirectory() as tmp:
        monkeypatch.chdir(tmp)
        Path(tmp, "scen.toml").write_text(text, encoding="utf-8")
        out_dir = os.path.join(tmp, out if out is not None else "out_dir")
        argv = ["run", "scen.toml", *extra, "--out", out_dir, "--no-plots",
                f"--duration={duration!r}"]
        _flight(argv, text)
        rc, stdout, err = _call(argv, capsys)
        if LOG:
            with open(LOG, "a", encoding="utf-8") as f:
                f.write(json.dumps([rc, err.splitlines()[0] if err else ""]) + "\n")
        assert "Traceback" not in err and "Traceback" not in stdout, err[-3000:]
        assert rc in (0, 2, 3), (rc, err[:3000], argv, text[:3000])
        lines = err.splitlines()
        if rc == 2:
            assert len(lines) == 1 and err.endswith("\n"), err[:3000]
            # one line in any terminal (an unassigned code point may stay: it breaks nothing)
            assert lines[0].startswith("rotorlab: ") and escape_line(lines[0]) == lines[0]
            assert not os.path.exists(os.path.join(out_dir, "trajectory.csv"))
        elif rc == 3:
            for f in ("trajectory.csv", "metrics.json", "scenario.toml"):
                assert os.path.isfile(os.path.join(out_dir, f)), f
            status = json.loads(Path(out_dir, "metrics.json").read_text())["status"]
            assert status != "ok"
            assert all(line.startswith("rotorlab: ") for line in lines), err[:3000]
        else:
            # a successful run: its files, and no Python warning (one-line notes only)
            for f in ("trajectory.csv", "metrics.json", "scenario.toml"):
                assert os.path.isfile(os.path.join(out_dir, f)), f
            assert all(line.startswith("rotorlab: warning: ") for line in lines), err[:3000]
