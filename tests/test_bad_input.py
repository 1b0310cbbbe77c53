"""No traceback on any input: the README's promise that bad input gives exit code 2 and ONE
line on stderr, ``rotorlab: SOURCE: KEY: what is wrong``, and that the Python API raises the
same ``ConfigError`` with the same text.

The corpus below is every input that once escaped as a traceback, a second stderr line or a
megabyte line: unreadable files (not UTF-8, a folder, no permission, a name too long), TOML
values beyond what Python reads (integers beyond a double, integers of more than 4,300
digits, arrays nested 1,000 deep), warnings printed before the error line, control
characters and huge values echoed into the line, a bad ``--out`` found only after the
simulation, and runs that would overflow their step count or need hundreds of GB. The CLI
runs in-process (``rotorlab.cli.main``); a few cases run a real process.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path
from typing import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rotorlab import cli
from rotorlab.errors import MAX_LINE, ConfigError, escape_line
from rotorlab.scenarios.scenario import load_scenario, to_toml
from cli_call import call

SRC = Path(__file__).resolve().parents[1] / "src"
BIG_INT = "1" + "0" * 400            # beyond a double (1.8e308): OverflowError in float()
HUGE_INT = "1" + "0" * 5000          # beyond Python's int parsing limit (4300 digits)
DEEP = "[" * 1000 + "]" * 1000       # RecursionError in tomllib
LONG_NAME = "a" * 300                # ENAMETOOLONG (36)


# ----------------------------------------------------------------------------- helpers




def assert_one_line(err: str, *must_name: str) -> None:
    """Exactly one line on stderr, no traceback, at most ``MAX_LINE`` characters, naming
    every string in ``must_name``."""
    assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err[:2000]!r}"
    assert "Traceback" not in err
    assert err.startswith("rotorlab: ")
    assert len(err) - 1 <= MAX_LINE, len(err)
    assert err[:-1].isprintable(), repr(err)
    for s in must_name:
        assert s in err, f"{s!r} not named in {err!r}"


def subprocess_cli(*argv: str, env: dict[str, str] | None = None,
                   cwd: str | None = None) -> subprocess.CompletedProcess[str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(SRC) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "rotorlab", *argv], capture_output=True,
                          text=True, env=e, timeout=600, cwd=cwd)


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if the CLI starts a simulation (bad input is refused before)."""
    def refuse(*a, **k):
        raise AssertionError("the simulation started")
    monkeypatch.setattr("rotorlab.sim.simulate.simulate", refuse)


@pytest.fixture
def warnings_to_stderr():
    """Warnings print to stderr as outside pytest (which records them instead), once per
    place."""
    def show(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield


def scenario_file(tmp: Path, body: str, name: str = "scen.toml") -> str:
    path = tmp / name
    path.write_text('base = "tilt-stabilize"\nname = "t"\n' + body)
    return str(path)


def non_utf8(tmp: Path, name: str = "latin1.toml") -> str:
    path = tmp / name
    path.write_bytes(b'name = "caf\xe9"\n')  # Latin-1, not UTF-8
    return str(path)


def folder(tmp: Path, name: str = "folder.toml") -> str:
    (tmp / name).mkdir()
    return str(tmp / name)


def unreadable(tmp: Path, monkeypatch: pytest.MonkeyPatch, name: str = "secret.toml") -> str:
    """A file without read permission. Root reads it anyway, so there the refusal of the
    operating system is simulated."""
    path = tmp / name
    path.write_text('name = "x"\n')
    path.chmod(0)
    if os.access(path, os.R_OK):  # root
        real = pathlib.Path.read_bytes

        def read_bytes(self: pathlib.Path) -> bytes:
            if self == path:
                raise PermissionError(13, "Permission denied", str(self))
            return real(self)
        monkeypatch.setattr(pathlib.Path, "read_bytes", read_bytes)
    return str(path)


# ----------------------------------------------------------------------------- corpus

Case = Callable[[Path, pytest.MonkeyPatch], tuple[list[str], list[str]]]
CASES: dict[str, Case] = {
    # unreadable input files, in run, params and design
    "run-not-utf8": lambda t, m: (["run", non_utf8(t)], ["latin1.toml", "not UTF-8", "line 1"]),
    "params-not-utf8": lambda t, m: (["params", non_utf8(t)], ["latin1.toml", "not UTF-8"]),
    "design-not-utf8": lambda t, m: (["design", non_utf8(t)], ["latin1.toml", "not UTF-8"]),
    "run-preset-not-utf8": lambda t, m: (
        ["run", scenario_file(t, f'vehicle = "{non_utf8(t)}"\n')], ["latin1.toml", "UTF-8"]),
    "run-folder": lambda t, m: (["run", folder(t)], ["folder.toml", "is a folder"]),
    "params-folder": lambda t, m: (["params", folder(t)], ["folder.toml", "is a folder"]),
    "design-folder": lambda t, m: (["design", folder(t)], ["folder.toml", "is a folder"]),
    "run-folder-no-suffix": lambda t, m: (["run", folder(t, "plain")], ["plain", "folder"]),
    "run-no-permission": lambda t, m: (["run", unreadable(t, m)],
                                       ["secret.toml", "Permission denied"]),
    "params-no-permission": lambda t, m: (["params", unreadable(t, m)],
                                          ["secret.toml", "Permission denied"]),
    "design-no-permission": lambda t, m: (["design", unreadable(t, m)],
                                          ["secret.toml", "Permission denied"]),
    "run-name-too-long": lambda t, m: (["run", LONG_NAME], ["File name too long"]),
    "run-path-too-long": lambda t, m: (["run", LONG_NAME + ".toml"], ["File name too long"]),
    "params-name-too-long": lambda t, m: (["params", LONG_NAME], ["File name too long"]),
    "design-name-too-long": lambda t, m: (["design", LONG_NAME], ["File name too long"]),
    # extreme TOML values
    "file-int-beyond-double": lambda t, m: (
        ["run", scenario_file(t, f"duration = {BIG_INT}\n")], ["duration", "too large"]),
    "preset-int-beyond-double": lambda t, m: (
        ["params", _preset(t, "mass = 1.38", f"mass = {BIG_INT}")],
        ["vehicle.mass", "too large"]),
    "file-int-too-many-digits": lambda t, m: (
        ["run", scenario_file(t, f"duration = {HUGE_INT}\n")], ["scen.toml", "digits"]),
    "set-int-too-many-digits": lambda t, m: (
        ["run", "tilt-stabilize", "--set", f"duration={HUGE_INT}"], ["--set", "digits"]),
    "design-set-int-too-many-digits": lambda t, m: (
        ["design", "tilt-stabilize", "--set", f"dt={HUGE_INT}"], ["--set", "digits"]),
    "set-nested-1000-deep": lambda t, m: (
        ["run", "tilt-stabilize", "--set", f"initial.position={DEEP}"],
        ["--set", "initial.position", "nested deeper"]),
    "file-nested-1000-deep": lambda t, m: (
        ["run", scenario_file(t, f"notes = {DEEP}\n")], ["scen.toml", "nested deeper"]),
    "file-nested-300-deep": lambda t, m: (  # tomllib reads it (it stops near 500)
        ["run", scenario_file(t, "[initial]\nposition = " + "[" * 300 + "]" * 300 + "\n")],
        ["initial.position", "nested deeper"]),
    "set-two-toml-values": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "duration=1\ndt = 5"], ["--set", "one TOML value"]),
    # one line: warnings held, control characters escaped, long lines shortened
    "warning-before-error-lqr": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "controller.q_position=[1e308,1e308,1e308,1e308,"
         "1e308,1e308]"], ["controller.q_position"]),
    "warning-before-error-mass": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "vehicle_overrides.mass=1e300"], ["controller.q_"]),
    "design-warning-before-error": lambda t, m: (
        ["design", "tilt-stabilize", "--set", "vehicle_overrides.mass=1e300"], ["LQR"]),
    "newline-in-file-key": lambda t, m: (
        ["run", scenario_file(t, '"colour\\nred" = 1\n')], ["colour\\nred", "unknown key"]),
    "newline-in-set-key": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "controller.ga\nin=1"], ["controller.ga\\nin"]),
    "escape-in-set-key": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "model.\x1b[31mred=1"], ["model.\\x1b[31mred"]),
    "newline-in-file-name": lambda t, m: (
        ["run", str(t / "two\nlines.toml")], ["two\\nlines.toml", "no such scenario file"]),
    "newline-in-value": lambda t, m: (  # the preset name is echoed, escaped
        ["run", "tilt-stabilize", "--set", 'vehicle="pap\\ner2"'],
        ["--set: vehicle: 'pap\\ner2': no such preset"]),
    # a preset the scenario names but that does not exist: the scenario's key is to blame
    "missing-preset-in-file": lambda t, m: (
        ["run", scenario_file(t, 'vehicle = "nope"\n')],
        ["scen.toml: vehicle: 'nope': no such preset (known: paper1"]),
    "empty-preset-in-file": lambda t, m: (
        ["run", scenario_file(t, 'vehicle = ""\n')], ["scen.toml: vehicle: is empty"]),
    "folder-as-preset-in-file-by-dot-slash": lambda t, m: (
        ["run", scenario_file(t, 'vehicle = "./"\n')], ["scen.toml: vehicle: './': is a folder"]),
    "folder-as-preset-in-file": lambda t, m: (
        ["run", scenario_file(t, 'vehicle = "."\n')], ["scen.toml: vehicle: '.': is a folder"]),
    "line-separator-in-value": lambda t, m: (
        ["run", "tilt-stabilize", "--set", 'vehicle="a\u2028b"'], ["a\\u2028b"]),
    "million-element-list": lambda t, m: (
        ["run", scenario_file(t, "[initial]\nposition = [" + "1.0, " * 1_000_000 + "]\n")],
        ["initial.position", "must have 3 entries, got 1000000"]),
    "long-set-key": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "x" * 5000 + "=1"], ["unknown key"]),
    "argparse-newline": lambda t, m: (["run", "tilt-stabilize", "--bo\ngus"], ["--bo\\ngus"]),
    "set-key-empty": lambda t, m: (["run", "tilt-stabilize", "--set", "=1"], ["--set"]),
    "set-key-empty-part": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "controller..type=1"], ["empty part"]),
    # --out checked before the simulation
    "out-is-a-file": lambda t, m: (
        ["run", "tilt-stabilize", "--out", _file(t)], ["--out", "is a file"]),
    "out-under-a-file": lambda t, m: (
        ["run", "tilt-stabilize", "--out", os.path.join(_file(t), "sub")],
        ["--out", "is a file, not a folder"]),
    "out-unwritable-parent": lambda t, m: (
        ["run", "tilt-stabilize", "--out", _unwritable(t, m) + "/o"],
        ["--out", "permission denied"]),
    "out-under-proc": lambda t, m: (
        ["run", "tilt-stabilize", "--out", "/proc/rotorlab-test/o"],
        ["--out", "cannot create files in /proc"]),
    "out-name-too-long": lambda t, m: (
        ["run", "tilt-stabilize", "--out", str(t / LONG_NAME)], ["--out", "too long"]),
    "out-trajectory-csv-is-a-folder": lambda t, m: (
        ["run", "tilt-stabilize", "--out", _with(t, "trajectory.csv/")],
        ["--out", "trajectory.csv in it is a folder"]),
    "out-holds-foreign-file": lambda t, m: (
        ["run", "tilt-stabilize", "--out", _with(t, "thesis.tex")],
        ["--out", "thesis.tex in it is a file rotorlab did not write"]),
    "out-empty": lambda t, m: (["run", "tilt-stabilize", "--out", ""], ["--out", "empty"]),
    # resource limits before work starts
    "duration-1e308": lambda t, m: (
        ["run", "tilt-stabilize", "--duration", "1e308"], ["duration", "inf steps"]),
    "dt-5e-324-set": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "dt=5e-324"], ["dt", "too small"]),
    "dt-5e-324-file": lambda t, m: (
        ["run", scenario_file(t, "dt = 5e-324\n")], ["scen.toml", "dt"]),
    "dt-tiny-control-rate": lambda t, m: (
        ["run", "tilt-stabilize", "--dt", "1e-300", "--duration", "1e-290"],
        ["control_rate", "steps"]),
    "duration-1e7-memory": lambda t, m: (
        ["run", "tilt-stabilize", "--duration", "1e7"], ["GB", "samples", "--force"]),
    "control-rate-1e-300": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "control_rate=1e-300"], ["control_rate", "steps"]),
    # trim and linearize: a pose no setting holds, a point with no derivative, a bad --out
    "trim-not-utf8": lambda t, m: (["trim", non_utf8(t)], ["latin1.toml", "not UTF-8"]),
    "trim-beyond-the-thrust": lambda t, m: (
        ["trim", "smc-attitude", "--set", "vehicle_overrides.rotor_speed_max=150"],
        ["trim: attitude: needs 2.08 N more thrust than the rotors can give"]),
    "trim-beyond-the-tilt": lambda t, m: (
        ["trim", "paper2", "--attitude-deg", "0", "75", "0"], ["beyond tilt_max (60 deg)"]),
    "trim-position-not-finite": lambda t, m: (
        ["trim", "paper2", "--position", "0", "inf", "0"], ["--position", "finite"]),
    "linearize-smc-sign": lambda t, m: (
        ["linearize", "smc-attitude", "--closed-loop"], ["not differentiable"]),
    "linearize-out-is-a-file": lambda t, m: (
        ["linearize", "paper2", "--out", _file(t)], ["--out", "cannot write"]),
    "design-control-rate-1e-300": lambda t, m: (
        ["design", "tilt-stabilize", "--set", "control_rate=1e-300"], ["control_rate"]),
    "one-billion-steps": lambda t, m: (
        ["run", "tilt-stabilize", "--duration", "1", "--dt", "1e-9"],
        ["1e+09 plant steps", "--force"]),
    "memory-limit-from-env": lambda t, m: (
        _env(m, "0.00001", ["run", "tilt-stabilize", "--duration", "1"]),
        ["ROTORLAB_MAX_MEMORY_GB", "GB"]),
    "memory-limit-env-not-a-number": lambda t, m: (
        _env(m, "lots", ["run", "tilt-stabilize", "--duration", "1"]),
        ["ROTORLAB_MAX_MEMORY_GB", "'lots'"]),
    # the value's source is blamed: the option that gave it, not the built-in file
    "duration-blames-the-option": lambda t, m: (
        ["run", "tilt-stabilize", "--duration", "1.0005"],
        ["rotorlab: --duration: duration: ", "multiple"]),
    "dt-blames-the-option": lambda t, m: (
        ["run", "tilt-stabilize", "--dt", "-0.001"], ["rotorlab: --dt: dt: "]),
    "set-blames-the-option": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "controller.q_position=[1,1,1,1,1,nan]"],
        ["rotorlab: --set: controller.q_position[5]: ", "finite"]),
    "set-table-blames-the-option": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "initial={ position = [1, 2] }"],
        ["rotorlab: --set: initial.position: "]),
    "steps-blame-the-option-not-the-name": lambda t, m: (
        ["run", "tilt-stabilize", "--set", 'name="lqr"', "--dt", "1e-9", "--duration", "1"],
        ["rotorlab: --duration: duration: ", "plant steps"]),
    "steps-blame-the-file-not-the-name": lambda t, m: (
        ["run", scenario_file(t, "duration = 1e7\n")],
        ["scen.toml: output.sample_period: ", "GB"]),
    "set-override-named-as-override": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "vehicle_overrides.mass=0"],
        ["rotorlab: --set: vehicle_overrides.mass: ", "positive"]),
    "file-override-named-as-override": lambda t, m: (
        ["run", scenario_file(t, "[vehicle_overrides]\nizz = -1.0\n")],
        ["rotorlab: ", "scen.toml: vehicle_overrides.izz: "]),
    # the exact rotor groups: only with the whole angular-momentum balance
    "set-rotor-groups-simplified": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "model.rotor_group_inertia=true", "--set",
         'model.variant="simplified"'],
        ["--set: model.rotor_group_inertia: ", "variant 'full'"]),
    "file-rotor-groups-without-gyro": lambda t, m: (
        ["run", scenario_file(t, "[model]\nrotor_group_inertia = true\ngyroscopic = false\n")],
        ["scen.toml: model.rotor_group_inertia: ", "gyroscopic"]),
    "set-rotor-groups-not-a-flag": lambda t, m: (
        ["run", "tilt-stabilize", "--set", "model.rotor_group_inertia=1"],
        ["model.rotor_group_inertia", "true or false"]),
}


def _preset(tmp: Path, old: str, new: str) -> str:
    text = (SRC / "rotorlab" / "presets" / "paper2.toml").read_text()
    assert old in text
    path = tmp / "preset.toml"
    path.write_text(text.replace(old, new))
    return str(path)


def _file(tmp: Path) -> str:
    path = tmp / "a_file"
    path.write_text("x")
    return str(path)


def _with(tmp: Path, entry: str) -> str:
    out = tmp / "o"
    out.mkdir()
    (out / "metrics.json").write_text("{}")
    if entry.endswith("/"):
        (out / entry).mkdir()
    else:
        (out / entry).write_text("x")
    return str(out)


def _unwritable(tmp: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A folder without write permission (as root, the refusal is simulated)."""
    d = tmp / "locked"
    d.mkdir()
    d.chmod(0o555)
    real = os.access

    def access(path, mode, *a, **k):
        if os.path.realpath(path) == os.path.realpath(d) and mode & os.W_OK:
            return False
        return real(path, mode, *a, **k)
    monkeypatch.setattr(os, "access", access)
    return str(d)


def _env(monkeypatch: pytest.MonkeyPatch, value: str, argv: list[str]) -> list[str]:
    monkeypatch.setenv("ROTORLAB_MAX_MEMORY_GB", value)
    return argv


@pytest.mark.parametrize("case", CASES)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, monkeypatch, no_simulation,
                                         warnings_to_stderr, case):
    monkeypatch.chdir(tmp_path)
    argv, named = CASES[case](tmp_path, monkeypatch)
    if argv[0] == "run" and "--out" not in argv:
        argv += ["--out", str(tmp_path / "out_dir"), "--no-plots"]
    t0 = time.perf_counter()
    rc, out, err = call(capsys, *argv)
    assert rc == 2, (rc, err[:2000])
    assert_one_line(err, *named)
    assert not (tmp_path / "out_dir").exists() and not (tmp_path / "out").exists()
    # a guard against the refused work starting (a billion steps, a million-element list:
    # hours), not a speed figure: linearize's cold compile alone took 116 s under load 5
    assert time.perf_counter() - t0 < 600


def test_the_out_checks_create_nothing(capsys, tmp_path, monkeypatch, no_simulation):
    from rotorlab.analysis.output import check_out_dir

    monkeypatch.chdir(tmp_path)
    call(capsys, "run", "tilt-stabilize", "--out", str(tmp_path / LONG_NAME))
    call(capsys, "run", "tilt-stabilize", "--out", "/proc/rotorlab-test/o")
    target = tmp_path / "a" / "b" / "c"
    assert check_out_dir(str(target)) == str(target.resolve())
    assert os.listdir(tmp_path) == []


def test_the_python_api_raises_the_same_one_line_config_error(capsys, tmp_path):
    """``load_scenario`` raises ``ConfigError`` whose ``str()`` is the CLI's line without
    its ``rotorlab: `` prefix, escaped and shortened the same way."""
    for body in ('"colour\\nred" = 1\n', "[initial]\nposition = [" + "1.0, " * 100_000 + "]\n",
                 f"duration = {BIG_INT}\n", f"notes = {DEEP}\n"):
        path = scenario_file(tmp_path, body)
        with pytest.raises(ConfigError) as info:
            load_scenario(path)
        rc, _, err = call(capsys, "run", path, "--out", str(tmp_path / "o"))
        assert rc == 2 and err == f"rotorlab: {info.value}\n"
    with pytest.raises(ConfigError):
        load_scenario(LONG_NAME)
    with pytest.raises(ConfigError):
        load_scenario("tilt-stabilize", [f"duration={HUGE_INT}"])
    with pytest.raises(ConfigError):
        load_scenario("tilt-stabilize", duration=1e308)
    sc = load_scenario("tilt-stabilize")
    with pytest.raises(ConfigError):
        sc.with_values(dt=5e-324)


def test_config_error_keeps_its_parts_and_survives_pickling():
    import pickle

    e = ConfigError("a\nb.toml", "k", "got " + "x" * 10_000)
    assert "\n" not in str(e) and len(str(e)) <= MAX_LINE - len("rotorlab: ")
    assert str(e).endswith("...") and e.source == "a\nb.toml"
    assert len(e.problem) == 10_004  # the parts are kept as given
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is ConfigError and str(again) == str(e)


def test_escape_line_leaves_printable_text_alone_and_escapes_every_line_breaker():
    assert escape_line("tilt-stabilize.toml: dt: 0.001 s") == "tilt-stabilize.toml: dt: 0.001 s"
    assert escape_line("é 中 \\ \u00a0") == "é 中 \\ \u00a0"
    for c in [chr(i) for i in range(32)] + ["\x7f", "\x85", "\u2028", "\u2029", "\udcff"]:
        s = escape_line(f"a{c}b")
        assert len(s.splitlines()) == 1 and s.isprintable(), repr(s)


def test_an_escape_sequence_in_a_value_does_not_reach_the_terminal(capsys, tmp_path):
    rc, _, err = call(capsys, "run", scenario_file(tmp_path, '"\\u001b]0;x\\u0007" = 1\n'),
                      "--out", str(tmp_path / "o"))
    assert rc == 2 and "\x1b" not in err and "\x07" not in err
    assert_one_line(err)


# ----------------------------------------------------------------------------- warnings


def test_a_warning_on_accepted_input_is_one_line_and_the_run_goes_on(capsys, tmp_path,
                                                                    monkeypatch):
    """Held warnings are not lost when the input is accepted: each becomes one line."""
    from rotorlab.scenarios import scenario

    real = scenario.resolve

    def resolve(*a, **k):
        warnings.warn("something odd\nsecond line", RuntimeWarning)
        return real(*a, **k)
    monkeypatch.setattr(scenario, "resolve", resolve)
    rc, out, err = call(capsys, "run", "tilt-stabilize", "--duration", "0.01", "--out",
                        str(tmp_path / "o"), "--no-plots")
    assert rc == 0
    assert err == "rotorlab: warning: RuntimeWarning: something odd\\nsecond line\n"


# ----------------------------------------------------------------------------- last resort


def _break_list(monkeypatch: pytest.MonkeyPatch, exc: BaseException) -> None:
    def broken() -> list[str]:
        raise exc
    monkeypatch.setattr("rotorlab.scenarios.scenario.builtin_names", broken)


def test_an_unexpected_exception_is_one_line_internal_error_exit_1(capsys, monkeypatch):
    monkeypatch.delenv("ROTORLAB_DEBUG", raising=False)
    _break_list(monkeypatch, RuntimeError("boom\nsecond line " + "x" * 1000))
    rc, out, err = call(capsys, "list")
    assert rc == 1
    assert err.startswith("rotorlab: internal error: RuntimeError: boom\\nsecond line xxx")
    assert err.endswith("(please report this; set ROTORLAB_DEBUG=1 for the traceback)\n")
    assert err.count("\n") == 1 and "Traceback" not in err and len(err) < 400


def test_rotorlab_debug_shows_the_traceback_of_an_internal_error(capsys, monkeypatch):
    monkeypatch.setenv("ROTORLAB_DEBUG", "1")
    _break_list(monkeypatch, RuntimeError("boom"))
    rc, out, err = call(capsys, "list")
    assert rc == 1
    assert "Traceback (most recent call last)" in err and "RuntimeError: boom" in err
    assert err.splitlines()[-1].startswith("rotorlab: internal error: RuntimeError: boom")


@pytest.mark.parametrize("exc, rc, text", [
    (KeyboardInterrupt(), 130, "rotorlab: interrupted"),
    (MemoryError(), 1, "rotorlab: out of memory"),
    (RecursionError("maximum recursion depth exceeded"), 1,
     "rotorlab: internal error: RecursionError"),
])
def test_interrupt_and_memory_errors_are_one_line(capsys, monkeypatch, exc, rc, text):
    monkeypatch.delenv("ROTORLAB_DEBUG", raising=False)
    _break_list(monkeypatch, exc)
    code, out, err = call(capsys, "list")
    assert code == rc and err.startswith(text) and err.count("\n") == 1


def test_internal_error_in_a_real_process_is_one_line_exit_1(tmp_path):
    code = ("import sys, rotorlab.scenarios.scenario as s, rotorlab.cli as c\n"
            "def broken(): raise ZeroDivisionError('x')\n"
            "s.builtin_names = broken\n"
            "sys.exit(c.main(['list']))\n")
    env = dict(os.environ, PYTHONPATH=str(SRC))
    env.pop("ROTORLAB_DEBUG", None)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert p.returncode == 1
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
    assert "internal error: ZeroDivisionError: x" in p.stderr


def test_bad_input_in_a_real_process_is_one_line(tmp_path):
    """The corpus' worst cases through the real ``python -m rotorlab``."""
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"name = \"\xff\"\n")
    for argv in (["run", str(bad)], ["params", LONG_NAME],
                 ["run", "tilt-stabilize", "--set", f"initial.position={DEEP}"],
                 ["run", "tilt-stabilize", "--set",
                  "controller.q_position=[1e308,1e308,1e308,1e308,1e308,1e308]"],
                 ["run", "tilt-stabilize", "--duration", "1e308"]):
        p = subprocess_cli(*argv, "--out", str(tmp_path / "o")) if argv[0] == "run" else \
            subprocess_cli(*argv)
        assert p.returncode == 2, (argv[:3], p.stderr[-2000:])
        assert_one_line(p.stderr)


# ----------------------------------------------------------------------------- scenario.toml


_CONTROLS = "".join(chr(i) for i in range(32)) + "\x7f"


def test_control_characters_in_name_description_notes_are_written_readable(capsys, tmp_path):
    """``scenario.toml`` escapes every control character (TOML forbids them raw): the file
    parses back to the same strings, and running it repeats the run."""
    body = ('name = "n\\u0001\\u001b[1m\\r\\b"\ndescription = "d\\t\\f\\u007f\\u0000"\n'
            'notes = """line one\nline two \\u0007"""\n')
    scen = tmp_path / "controls.toml"
    scen.write_text('base = "tilt-stabilize"\n' + body)
    raw = tomllib.loads(scen.read_text())
    out = tmp_path / "o"
    rc, _, err = call(capsys, "run", str(scen), "--duration", "0.05", "--out", str(out),
                      "--no-plots")
    assert rc == 0, err
    written = tomllib.loads((out / "scenario.toml").read_text(encoding="utf-8"))
    for k in ("name", "description", "notes"):
        assert written[k] == raw[k], k
    rc, _, err = call(capsys, "run", str(out / "scenario.toml"), "--out",
                      str(tmp_path / "again"), "--no-plots")
    assert rc == 0, err
    assert (tmp_path / "again" / "trajectory.csv").read_text() == \
        (out / "trajectory.csv").read_text()


def test_to_toml_writes_every_control_character_as_an_escape():
    text = to_toml({"name": _CONTROLS, "t": {"notes": 'q"\\'}})
    assert all(c not in text for c in _CONTROLS if c != "\n")
    assert tomllib.loads(text) == {"name": _CONTROLS, "t": {"notes": 'q"\\'}}


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.characters(blacklist_categories=("Cs",))))
def test_to_toml_round_trips_any_string(s):
    assert tomllib.loads(to_toml({"notes": s, "t": {"name": s}})) == \
        {"notes": s, "t": {"name": s}}


def test_a_set_value_that_is_not_utf8_is_refused(capsys, tmp_path):
    """A non-UTF-8 byte on the command line arrives as a lone surrogate, which no TOML
    file can hold."""
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", "name=caf\udce9", "--out",
                      str(tmp_path / "o"))
    assert rc == 2
    assert_one_line(err, "--set", "name", "not UTF-8")


def test_the_default_out_folder_is_a_plain_name_under_out(capsys, tmp_path, monkeypatch):
    """A scenario's name does not choose where the default output goes."""
    monkeypatch.chdir(tmp_path)
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", 'name="../../up\\nhere"',
                      "--duration", "0.01", "--no-plots")
    assert rc == 0, err
    assert sorted(n for n in os.listdir(tmp_path / "out") if not n.startswith(".")) == \
        ["_.._up_here"]
    assert not (tmp_path.parent / "up\nhere").exists()
    assert cli.default_out("tilt-stabilize") == os.path.join("out", "tilt-stabilize")


# ----------------------------------------------------------------------------- found by fuzzing


def test_a_huge_settle_band_warns_nothing(capsys, tmp_path, warnings_to_stderr):
    """``metrics.settle_band = 1e308`` overflowed in numpy (a RuntimeWarning and its source
    line on stderr of a successful run)."""
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", "metrics.settle_band=1e308",
                      "--duration", "0.05", "--out", str(tmp_path / "o"), "--no-plots")
    assert rc == 0 and err == "", err


def test_a_warning_during_the_run_is_one_line(capsys, tmp_path, monkeypatch,
                                              warnings_to_stderr):
    from rotorlab.analysis import metrics

    real = metrics.compute_metrics

    def noisy(*a, **k):
        warnings.warn("odd\nnumbers", RuntimeWarning)
        return real(*a, **k)
    monkeypatch.setattr(metrics, "compute_metrics", noisy)
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--duration", "0.01", "--out",
                      str(tmp_path / "o"), "--no-plots")
    assert rc == 0
    assert err == "rotorlab: warning: RuntimeWarning: odd\\nnumbers\n"


def test_over_speed_under_clip_does_not_advise_clip(capsys, tmp_path):
    """With clipped commands a rotor over the limit started there (first-order rotors at
    the hover speed of a vehicle whose rotor_speed_max is 1): the advice names the
    initial speed, not \"set clip\" (already set)."""
    out = tmp_path / "o"
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", 'model.rotor_model="first_order"',
                      "--set", "vehicle_overrides.rotor_speed_max=1", "--duration", "0.05",
                      "--out", str(out), "--no-plots")
    assert rc == 3
    assert_one_line(err, "simulation failed", "initial.rotor_speed", "rotor_speed_max = 1 ")
    assert "or set limits.rotor_saturation" not in err
    import json
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "rotor_overspeed" and "initial.rotor_speed" in m["message"]
