"""The ``rotorlab`` command line (``rotorlab.cli``): what each subcommand prints and writes,
that a written ``scenario.toml`` repeats its run exactly, and that bad input gives exit code 2
with one line on stderr naming the file and the key, while a failing simulation gives exit
code 3 and still writes its files.

Most cases call ``rotorlab.cli.main([...])`` in-process (cheap); a few run
``python -m rotorlab`` in a subprocess to prove the real exit code and that no traceback
reaches the user.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rotorlab import cli
from cli_call import call

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
SCENARIO_DIR = SRC / "rotorlab" / "scenarios"
PRESET_DIR = SRC / "rotorlab" / "presets"
BUILTINS = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
FIGURES = ("position", "attitude", "rotors", "path3d", "errors")
PAPER2_PRESET = (PRESET_DIR / "paper2.toml").read_text()


# ----------------------------------------------------------------------------- helpers




def call_quiet(*argv: str) -> tuple[int, str, str]:
    """``call`` for module-scoped fixtures (no capsys there)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = cli.main(list(argv))
        except SystemExit as e:
            rc = int(e.code) if e.code is not None else 0
    return rc, out.getvalue(), err.getvalue()


def subprocess_cli(*argv: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                    else "")
    return subprocess.run([sys.executable, "-m", "rotorlab", *argv], capture_output=True,
                          text=True, env=env, timeout=600)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, data


def col(header: list[str], data: np.ndarray, name: str) -> np.ndarray:
    return data[:, header.index(name)]


def assert_one_line_error(err: str, *must_name: str) -> None:
    """Exactly one line on stderr, no traceback, naming every string in ``must_name``."""
    assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err!r}"
    assert "Traceback" not in err
    for s in must_name:
        assert s in err, f"{s!r} not named in {err!r}"


def write(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


# ----------------------------------------------------------------------------- list


def test_list_prints_every_builtin_scenario_one_per_line_name_then_description(capsys):
    rc, out, err = call(capsys, "list")
    assert rc == 0 and err == ""
    lines = out.splitlines()
    assert len(lines) == len(BUILTINS) >= 10
    for line, name in zip(lines, BUILTINS):
        first, rest = line.split(None, 1)
        assert first == name
        description = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())["description"]
        assert rest.strip() == description


# ----------------------------------------------------------------------------- run


@pytest.fixture(scope="module")
def tilt_run(tmp_path_factory):
    """``rotorlab run tilt-stabilize --out DIR`` (with figures)."""
    out = tmp_path_factory.mktemp("tilt-stabilize")
    rc, stdout, stderr = call_quiet("run", "tilt-stabilize", "--out", str(out))
    return out, rc, stdout, stderr


def test_run_exits_zero_and_prints_a_summary(tilt_run):
    out, rc, stdout, stderr = tilt_run
    assert rc == 0 and stderr == ""
    assert "scenario tilt-stabilize: ok" in stdout
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        assert re.search(rf"^\s+{ax}\s", stdout, re.M)


def test_run_writes_trajectory_csv_with_t_first_then_pose_states_commands_and_refs(tilt_run):
    out = tilt_run[0]
    header, data = read_csv(out / "trajectory.csv")
    assert header[:7] == ["t", "x", "y", "z", "phi", "theta", "psi"]
    required = (["vx", "vy", "vz", "p", "q", "r"]
                + [f"n{i}" for i in range(1, 5)] + [f"alpha{i}" for i in range(1, 5)]
                + [f"n{i}_cmd" for i in range(1, 5)] + [f"alpha{i}_cmd" for i in range(1, 5)]
                + [f"{a}_ref" for a in ("x", "y", "z", "phi", "theta", "psi")])
    for name in required:
        assert name in header, name
    assert len(set(header)) == len(header) == data.shape[1]
    t = col(header, data, "t")
    assert t[0] == 0.0 and t[-1] == pytest.approx(10.0)
    np.testing.assert_allclose(np.diff(t), 0.005, atol=1e-9)
    # SI inside the file: the reference is P = (3, 2, -4) m, attitude (10, 15, 20) deg in rad
    np.testing.assert_allclose(col(header, data, "x_ref"), 3.0)
    np.testing.assert_allclose(col(header, data, "z_ref"), -4.0)
    np.testing.assert_allclose(col(header, data, "phi_ref"), math.radians(10.0), rtol=1e-9)
    np.testing.assert_allclose(col(header, data, "psi_ref"), math.radians(20.0), rtol=1e-9)
    assert col(header, data, "theta")[-1] == pytest.approx(math.radians(15.0), abs=1e-6)
    assert col(header, data, "z")[-1] == pytest.approx(-4.0, abs=1e-6)


def test_run_writes_metrics_json_with_status_and_figures_per_axis(tilt_run):
    out = tilt_run[0]
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok" and isinstance(m["message"], str) and m["message"]
    header, data = read_csv(out / "trajectory.csv")
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        a = m[ax]
        for key in ("settling_time_s", "overshoot_pct", "final_error", "rmse"):
            assert key in a, (ax, key)
        assert 0.0 < a["settling_time_s"] < 10.0
        assert a["overshoot_pct"] >= 0.0
        assert a["rmse"] is None  # a setpoint: no tracking phase
        last = data[-1]
        expected = last[header.index(ax)] - last[header.index(ax + "_ref")]
        assert a["final_error"] == pytest.approx(expected, abs=1e-8)


def test_run_writes_scenario_toml_and_the_five_png_figures(tilt_run):
    out = tilt_run[0]
    sc = tomllib.loads((out / "scenario.toml").read_text())
    assert sc["name"] == "tilt-stabilize" and sc["vehicle"] == "paper2"
    assert sc["controller"]["type"] == "lqr" and sc["dt"] == 0.001
    for fig in FIGURES:
        png = out / f"{fig}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", fig
        assert png.stat().st_size > 2000, fig


@pytest.mark.parametrize("name, extra", [
    ("tilt-stabilize", ["--duration", "2", "--set", "reference.attitude_deg=[5.0,-5.0,40.0]"]),
    ("smc-attitude-motor", ["--duration", "1.5", "--set", "controller.boundary_layer=0.02"]),
    ("smc-helix", ["--duration", "6", "--dt", "0.002", "--set", "control_rate=500.0"]),
])
def test_written_scenario_toml_reproduces_the_trajectory_csv_exactly(capsys, tmp_path, name,
                                                                      extra):
    a, b = tmp_path / "a", tmp_path / "b"
    rc, _, err = call(capsys, "run", name, "--out", str(a), "--no-plots", *extra)
    assert rc == 0, err
    rc, _, err = call(capsys, "run", str(a / "scenario.toml"), "--out", str(b), "--no-plots")
    assert rc == 0, err
    assert (a / "trajectory.csv").read_bytes() == (b / "trajectory.csv").read_bytes()
    assert (a / "scenario.toml").read_text() == (b / "scenario.toml").read_text()


def test_no_plots_writes_the_data_files_but_no_figures(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--out", str(tmp_path), "--no-plots",
                      "--duration", "0.5")
    assert rc == 0, err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["metrics.json", "scenario.toml", "trajectory.csv"]


def test_set_duration_and_dt_options_change_the_run(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--out", str(tmp_path), "--no-plots",
                      "--duration", "1.5", "--dt", "0.002", "--set", "control_rate=500.0",
                      "--set", "reference.position=[1.0,0.0,-2.0]")
    assert rc == 0, err
    header, data = read_csv(tmp_path / "trajectory.csv")
    assert col(header, data, "t")[-1] == pytest.approx(1.5)
    np.testing.assert_allclose(col(header, data, "x_ref"), 1.0)
    np.testing.assert_allclose(col(header, data, "z_ref"), -2.0)
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["duration_s"] == 1.5 and m["steps"] == 750  # 1.5 s / 0.002 s
    sc = tomllib.loads((tmp_path / "scenario.toml").read_text())
    assert sc["dt"] == 0.002 and sc["duration"] == 1.5 and sc["control_rate"] == 500.0
    assert sc["reference"]["position"] == [1.0, 0.0, -2.0]


# ----------------------------------------------------------------------------- params


@pytest.mark.parametrize("preset", ["paper1", "paper2"])
def test_params_prints_every_preset_value_with_its_unit(capsys, preset):
    rc, out, err = call(capsys, "params", preset)
    assert rc == 0 and err == ""
    data = tomllib.loads((PRESET_DIR / f"{preset}.toml").read_text())
    units = {"mass": "kg", "g": "m/s^2", "ixx": "kg m^2", "iyy": "kg m^2", "izz": "kg m^2",
             "k_f": "N/(rad/s)^2", "k_m": "N m/(rad/s)^2", "j_rotor": "kg m^2",
             "arm_length": "m", "rotor_speed_max": "rad/s", "tilt_max_deg": "deg",
             "b": "rad/s^2/V", "beta0": "rad/s^2", "beta1": "1/s", "voltage_max": "V"}
    tables = [t for t in ("vehicle", "motor") if t in data]
    assert ("motor" in tables) == (preset == "paper1")
    for table in tables:
        for key, value in data[table].items():
            line = next((ln for ln in out.splitlines() if ln.split()[:1] == [key]), None)
            assert line is not None, key
            fields = line.split()
            if isinstance(value, str):
                assert fields[1] == value
            else:
                assert float(fields[1]) == pytest.approx(value, rel=1e-12), key
            if key in units:
                assert line.rstrip().endswith(units[key]), line
    hover = math.sqrt(data["vehicle"]["mass"] * data["vehicle"]["g"]
                      / (4 * data["vehicle"]["k_f"]))
    m = re.search(r"hover rotor speed ([0-9.]+) rad/s", out)
    assert m and float(m.group(1)) == pytest.approx(hover, abs=0.01)


# ----------------------------------------------------------------------------- design


@pytest.fixture(scope="module")
def design_json():
    rc, out, err = call_quiet("design", "tilt-stabilize", "--json")
    assert rc == 0, err
    return json.loads(out)  # the whole of stdout is one JSON object


def test_design_json_has_allocation_gains_hover_poles_and_params(design_json):
    d = design_json
    A = np.array(d["allocation_matrix"])
    assert A.shape == (6, 8)
    kf, km, arm = 3.10e-5, 5.61e-7, 0.25
    # level rotors: every N_v column pushes up (-z in FRD) with k_f; N_v of rotor 1 (front,
    # spin +1) pitches the nose up by l k_f and reacts in yaw with +k_m (docs/conventions.md)
    np.testing.assert_allclose(A[2, 1::2], -kf, rtol=1e-12)
    np.testing.assert_allclose(A[4, 1], arm * kf, rtol=1e-12)
    np.testing.assert_allclose(A[5, 1::2], [km, -km, km, -km], rtol=1e-12)
    Kp, Kt = np.array(d["lqr_gains"]["position"]), np.array(d["lqr_gains"]["attitude"])
    assert Kp.shape == (3, 6) and Kt.shape == (3, 6)
    assert Kp[0, 0] == pytest.approx(math.sqrt(81.7), rel=1e-9)
    n = d["hover"]["rotor_speed_rad_s"]
    assert len(n) == 4 and len(d["hover"]["tilt_rad"]) == 4
    np.testing.assert_allclose(n, math.sqrt(1.38 * 9.81 / (4 * kf)), rtol=1e-9)  # 330 rad/s
    np.testing.assert_allclose(d["hover"]["tilt_rad"], 0.0, atol=1e-12)
    poles = d["closed_loop_poles"]
    assert set(poles) == {"position", "attitude"}
    for p in poles.values():
        assert len(p) == 6 and all(re < 0 for re, _ in p)
    assert d["params"]["vehicle"]["mass"] == 1.38
    assert d["params"]["vehicle"]["arm_length"] == 0.25


def _numbers(line: str) -> list[float]:
    return [float(x) for x in line.split()]


def test_design_text_prints_readable_tables_with_the_json_values(capsys, design_json):
    rc, out, err = call(capsys, "design", "tilt-stabilize")
    assert rc == 0 and err == ""
    lines = out.splitlines()
    i = next(k for k, ln in enumerate(lines) if "allocation matrix" in ln)
    A = np.array([_numbers(ln) for ln in lines[i + 1:i + 7]])
    np.testing.assert_allclose(A, design_json["allocation_matrix"], rtol=1e-4, atol=1e-20)
    for key in ("position", "attitude"):
        j = next(k for k, ln in enumerate(lines) if f"K_{key}" in ln)
        K = np.array([_numbers(ln) for ln in lines[j + 1:j + 4]])
        np.testing.assert_allclose(K, design_json["lqr_gains"][key], atol=1e-4)
        assert any(f"closed-loop poles ({key})" in ln for ln in lines)
    assert any(ln.strip().startswith("hover (level): rotor speed 330.42") for ln in lines)


# ----------------------------------------------------------------------------- bad input

_SYNTAX = 'name = "broken"\nvehicle = "paper2\nduration = 1.0\n'
_NO_CONTROLLER = 'name = "m"\nvehicle = "paper2"\nduration = 1.0\n'


def _scenario_file(tmp: Path, body: str) -> str:
    return write(tmp / "scenario_under_test.toml", body)


def _preset_file(tmp: Path, old: str, new: str) -> tuple[str, str]:
    """A user preset (paper2 with one line changed) and a scenario using it by path."""
    assert old in PAPER2_PRESET
    preset = write(tmp / "my_preset.toml", PAPER2_PRESET.replace(old, new))
    scen = _scenario_file(tmp, f'base = "tilt-stabilize"\nname = "p"\nvehicle = "{preset}"\n'
                               "duration = 0.5\n")
    return preset, scen


def test_a_preset_file_given_by_path_is_used_as_the_vehicle(capsys, tmp_path):
    preset, scen = _preset_file(tmp_path, "mass = 1.38", "mass = 1.5")
    rc, _, err = call(capsys, "run", scen, "--out", str(tmp_path / "o"), "--no-plots")
    assert rc == 0, err
    sc = tomllib.loads((tmp_path / "o" / "scenario.toml").read_text())
    assert sc["vehicle"] == preset and sc["vehicle_overrides"]["mass"] == 1.5


@pytest.mark.parametrize("body, named", [
    (_SYNTAX, ["(syntax)", "line 2"]),
    ('base = "tilt-stabilize"\nname = "t"\ncolour = "red"\n', ["colour", "unknown key"]),
    ('base = "tilt-stabilize"\nname = "t"\n[controller]\ngain = 3.0\n', ["controller.gain"]),
    ('base = "tilt-stabilize"\nname = "t"\n[reference]\nspeed = 3.0\n', ["reference.speed"]),
    ('base = "tilt-stabilize"\nname = "t"\n[model]\ndrag = true\n', ["model.drag"]),
    ('base = "smc-attitude"\nname = "t"\n[controller.attitude]\nbeta = 1.0\n',
     ["controller.attitude.beta"]),
    ('base = "tilt-stabilize"\nname = "t"\n[initial]\nheight = 1.0\n', ["initial.height"]),
    (_NO_CONTROLLER, ["controller", "missing"]),
    ('base = "tilt-stabilize"\nname = "t"\nduration = "long"\n', ["duration", "number"]),
    ('base = "tilt-stabilize"\nname = "t"\n[controller]\nfeedforward = 1\n',
     ["controller.feedforward"]),
    ('base = "tilt-stabilize"\nname = "t"\nduration = 1.0005\n', ["duration", "multiple"]),
], ids=["toml-syntax", "unknown-top-key", "unknown-controller-key", "unknown-reference-key",
        "unknown-model-key", "unknown-gains-key", "unknown-initial-key", "missing-key",
        "wrong-type", "wrong-type-bool", "dt-not-dividing-duration"])
def test_bad_scenario_file_exits_2_with_one_line_naming_file_and_key(capsys, tmp_path, body,
                                                                     named):
    scen = _scenario_file(tmp_path, body)
    rc, out, err = call(capsys, "run", scen, "--out", str(tmp_path / "o"), "--no-plots")
    assert rc == 2
    assert_one_line_error(err, scen, *named)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("old, new, key", [
    ("mass = 1.38", "mass = nan", "vehicle.mass"),
    ("mass = 1.38", "mass = inf", "vehicle.mass"),
    ("mass = 1.38", "mass = 0.0", "vehicle.mass"),
    ("ixx = 0.0298", "ixx = -0.0298", "vehicle.ixx"),
    ("izz = 0.571", "izz = nan", "vehicle.izz"),
    ("k_f = 3.10e-5", "k_f = 0.0", "vehicle.k_f"),
    ("k_m = 5.61e-7", "k_m = -5.61e-7", "vehicle.k_m"),
    ("arm_length = 0.25", "arm_length = 0.0", "vehicle.arm_length"),
    ("arm_length = 0.25", "arm_length = -0.25", "vehicle.arm_length"),
    ('layout = "tilt_plus"', 'layout = "hexa_x"', "vehicle.layout"),
    ("servo_zeta = 0.9", 'servo_zeta = 0.9\ncolour = "red"', "vehicle.colour"),
    ("izz = 0.571", "", "vehicle.izz"),
    ("mass = 1.38", 'mass = "heavy"', "vehicle.mass"),
], ids=["mass-nan", "mass-inf", "mass-zero", "ixx-negative", "izz-nan", "kf-zero",
        "km-negative", "arm-zero", "arm-negative", "unknown-layout", "unknown-key",
        "missing-key", "wrong-type"])
def test_bad_user_preset_file_exits_2_naming_the_preset_file_and_key(capsys, tmp_path, old,
                                                                     new, key):
    preset, scen = _preset_file(tmp_path, old, new)
    rc, _, err = call(capsys, "run", scen, "--out", str(tmp_path / "o"), "--no-plots")
    assert rc == 2
    assert_one_line_error(err, preset, key)


@pytest.mark.parametrize("setting, key", [
    ("vehicle_overrides.mass=0", "mass"),
    ("vehicle_overrides.ixx=-1.0", "ixx"),
    ("vehicle_overrides.izz=inf", "izz"),
    ("vehicle_overrides.k_f=nan", "k_f"),
    ("vehicle_overrides.k_m=-1e-7", "k_m"),
    ("vehicle_overrides.arm_length=0", "arm_length"),
    ("vehicle_overrides.arm_length=-0.1", "arm_length"),
    ("vehicle_overrides.layout=\"hexa\"", "vehicle_overrides.layout"),
])
def test_bad_vehicle_override_exits_2_naming_the_set_option_and_override_key(capsys, tmp_path, setting, key):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", setting,
                      "--out", str(tmp_path), "--no-plots")
    assert rc == 2
    assert_one_line_error(err, "--set: vehicle_overrides.", key)


@pytest.mark.parametrize("argv, named", [
    (["run", "no-such-scenario"], ["no-such-scenario", "no such built-in scenario"]),
    (["run", "missing_file.toml"], ["missing_file.toml", "no such scenario file"]),
    (["run", "tilt-stabilize", "--set", "foo.bar=1"], ["tilt-stabilize.toml", "foo"]),
    (["run", "tilt-stabilize", "--set", "controller.gain=1"], ["controller.gain"]),
    (["run", "tilt-stabilize", "--set", "no_equals_sign"], ["--set", "no_equals_sign"]),
    (["run", "tilt-stabilize", "--duration", "1.0005"], ["--duration: duration", "multiple"]),
    (["run", "tilt-stabilize", "--dt", "0.003"], ["tilt-stabilize.toml", "multiple of dt"]),
    (["run", "tilt-stabilize", "--dt", "-0.001"], ["--dt: dt"]),
    (["params", "no-such-preset"], ["no-such-preset", "vehicle"]),
    (["design", "no-such-scenario"], ["no-such-scenario"]),
    (["frobnicate"], ["frobnicate"]),
    (["run", "tilt-stabilize", "--bogus"], ["--bogus"]),
    (["run", "tilt-stabilize", "--duration", "abc"], ["--duration", "abc"]),
], ids=["unknown-scenario", "missing-file", "set-unknown-key", "set-unknown-nested-key",
        "set-without-value", "duration-not-multiple-of-dt", "dt-not-dividing-control-period",
        "dt-negative", "unknown-preset", "design-unknown-scenario", "unknown-subcommand",
        "unknown-option", "option-not-a-number"])
def test_bad_command_line_exits_2_with_one_line(capsys, tmp_path, monkeypatch, argv, named):
    monkeypatch.chdir(tmp_path)
    rc, _, err = call(capsys, *argv)
    assert rc == 2
    assert_one_line_error(err, *named)
    assert not (tmp_path / "out").exists()


def test_bad_input_in_a_real_process_exits_2_without_traceback(tmp_path):
    scen = _scenario_file(tmp_path, _SYNTAX)
    p = subprocess_cli("run", scen, "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    assert_one_line_error(p.stderr, scen, "(syntax)")
    p = subprocess_cli("run", "no-such-scenario", "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    assert_one_line_error(p.stderr, "no-such-scenario")
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- failing runs


def _tilt_deg(header: list[str], data: np.ndarray) -> np.ndarray:
    c = np.cos(col(header, data, "phi")) * np.cos(col(header, data, "theta"))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _failed_run_files(out: Path, status: str) -> tuple[dict, list[str], np.ndarray]:
    for f in ("trajectory.csv", "metrics.json", "scenario.toml"):
        assert (out / f).is_file(), f
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == status
    header, data = read_csv(out / "trajectory.csv")
    t_fail = float(re.search(r"at t = ([0-9.]+) s", m["message"]).group(1))
    assert col(header, data, "t")[-1] == pytest.approx(t_fail, abs=1e-9)
    assert m["simulated_s"] == pytest.approx(t_fail, abs=1e-9)
    assert t_fail < m["duration_s"]
    return m, header, data


def test_flip_exits_3_and_writes_the_trajectory_up_to_the_flip(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", "limits.flip_deg=5",
                      "--out", str(tmp_path))
    assert rc == 3
    assert_one_line_error(err, "flip")
    m, header, data = _failed_run_files(tmp_path, "flip")
    tilt = _tilt_deg(header, data)
    assert tilt[-1] > 5.0 and np.all(tilt[:-1] <= 5.0)  # the failing state is the last row
    assert len(data) > 10
    assert (tmp_path / "attitude.png").is_file()  # figures of the partial run too


def test_huge_dt_diverges_to_nonfinite_exits_3_and_keeps_the_finite_part(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--dt", "0.5", "--set",
                      "control_rate=2.0", "--set", "limits.flip_deg=180", "--out",
                      str(tmp_path), "--no-plots")
    assert rc == 3
    assert_one_line_error(err, "non-finite")
    m, header, data = _failed_run_files(tmp_path, "nonfinite")
    assert not np.all(np.isfinite(data[-1]))
    # the rigid-body part of the state is finite up to the failing row
    body = [header.index(c) for c in ("x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy",
                                      "qz", "p", "q", "r")]
    assert np.all(np.isfinite(data[:-1][:, body])) and len(data) >= 3
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        assert set(m[ax]) >= {"settling_time_s", "overshoot_pct", "final_error", "rmse"}


def test_rotor_saturation_fail_ends_with_rotor_overspeed_exit_3(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-attitude-square", "--set",
                      "limits.rotor_saturation=\"fail\"", "--set",
                      "vehicle_overrides.rotor_speed_max=400.0", "--set",
                      "initial.position=[1.0,2.0,-3.0]", "--out", str(tmp_path), "--no-plots")
    assert rc == 3
    assert_one_line_error(err, "rotor_speed_max")
    m, header, data = _failed_run_files(tmp_path, "rotor_overspeed")
    assert col(header, data, "t")[-1] > 2.0  # holds until an attitude step asks too much
    n_cmd = data[:, [header.index(f"n{i}_cmd") for i in range(1, 5)]]
    assert n_cmd[-1].max() == pytest.approx(400.0) and n_cmd[:-1].max() < 400.0


def test_failing_run_in_a_real_process_exits_3_without_traceback(tmp_path):
    p = subprocess_cli("run", "tilt-stabilize", "--set", "limits.flip_deg=5", "--out",
                       str(tmp_path), "--no-plots")
    assert p.returncode == 3
    assert_one_line_error(p.stderr, "flip")
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "flip"


# ----------------------------------------------------------------------------- fixed bugs


def test_run_failing_before_tracking_start_still_exits_3_with_metrics(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-circle", "--set", "limits.flip_deg=5", "--out",
                      str(tmp_path), "--no-plots")
    assert rc == 3
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "flip"


def test_duration_shorter_than_tracking_start_is_rejected_or_handled(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "smc-helix", "--duration", "2", "--out", str(tmp_path),
                      "--no-plots")
    if rc == 2:
        assert_one_line_error(err, "tracking_start")
    else:
        assert rc == 0
        assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "ok"


def test_nonfinite_failure_is_reported_at_the_first_nonfinite_state(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--dt", "0.5", "--set",
                      "control_rate=2.0", "--set", "limits.flip_deg=180", "--out",
                      str(tmp_path), "--no-plots")
    assert rc == 3
    header, data = read_csv(tmp_path / "trajectory.csv")
    state = [header.index(c) for c in ("x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz",
                                       "p", "q", "r", "n1", "n2", "n3", "n4")]
    assert np.all(np.isfinite(data[:-1][:, state]))


@pytest.mark.parametrize("setting", ["controller.q_position=[0,0,0,0,0,0]",
                                     "controller.r_position=[1e-300,1,1]"])
def test_lqr_weights_without_a_stabilising_solution_exit_2(capsys, tmp_path, setting):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", setting, "--duration", "0.5",
                      "--out", str(tmp_path), "--no-plots")
    assert rc == 2
    assert_one_line_error(err, "controller.")


def test_set_base_is_applied_or_rejected(capsys, tmp_path):
    rc, _, err = call(capsys, "run", "tilt-stabilize", "--set", "base=\"tilt-circle\"",
                      "--duration", "0.5", "--out", str(tmp_path), "--no-plots")
    if rc == 2:
        assert_one_line_error(err, "base")
    else:
        sc = tomllib.loads((tmp_path / "scenario.toml").read_text())
        assert sc["reference"]["type"] == "circle"


def test_bench_memory_is_the_child_process_own_peak():
    """The 10,000-vehicle memory figure is measured in a fresh child; a parent holding 600 MB
    must not leak into it (Linux carries ``ru_maxrss`` over fork and exec)."""
    import rotorlab as rl
    from rotorlab import bench
    from rotorlab.layout import LANES

    # the child's batch kernel compiled into the disk cache first, as `rotorlab bench` has
    # it before it measures (a child that compiles peaks at the compiler's memory)
    rl.simulate_batch(rl.load_scenario("tilt-stabilize").with_values(duration=0.01), 2 * LANES)
    ballast = np.ones(600 * 2**20 // 8)   # 600 MB, touched
    mem = bench._peak_memory("tilt-stabilize", 0.01)
    assert ballast[-1] == 1.0
    assert mem["memory_batch_ok"] == 10000
    assert 0 < mem["memory_before_batch_mb"] <= mem["peak_memory_mb"] < 500
    # the private memory excludes the ballast too, and with the mapped files stays within
    # the peak
    assert 0 < mem["memory_private_mb"] < mem["peak_memory_mb"]
    assert mem["memory_private_mb"] + mem["memory_mapped_files_mb"] <= mem["peak_memory_mb"] + 1


def test_bench_takes_one_workload_option(capsys):
    rc, out, err = call(capsys, "bench", "--dryden", "--allocation")
    assert rc == 2 and out == ""
    assert err.strip().count("\n") == 0 and "--allocation" in err
