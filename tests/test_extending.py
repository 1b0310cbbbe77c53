"""The examples of docs/extending.md fly, and do what they claim, checked against
computations that do not use rotorlab.

Registering a plug-in changes the kernel key (``sim.dispatch.kernel_key``), which compiles
the closed loop anew (about a minute on a 2-core machine the first time; later runs load it
from the on-disk cache). So the examples never run in the test process: this file is also
the driver of two subprocesses (``python tests/test_extending.py MODE OUT``), each a fresh
interpreter with ``docs/examples`` on its path, which fly everything once and save what they
saw to ``OUT``:

* ``plugins``: runs ``docs/examples/fly_examples.py`` (which imports and so registers
  ``pd_hover``, ``ramp`` and ``linear_drag``), refuses a conventional vehicle under
  ``pd_hover`` from Python and from ``docs/examples/run_with_plugins.py`` (the CLI),
  flies ``docs/examples/pd_ramp_drag.toml`` and the ``scenario.toml`` it writes, round-trips
  the plug-ins' configs through their TOML tables, and checks their slots with
  ``tests/test_layout.py``'s checks;
* ``python``: runs ``docs/examples/python_controller.py`` (no plug-in: rotorlab's own key).

The tests below then compare the recordings with what each example's docstring claims.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"
PLUGIN_FILES = {"pd_hover": "pd_hover_controller.py", "ramp": "ramp_reference.py",
                "linear_drag": "linear_drag.py"}
TIMEOUT = 900                       # s: a cold compile on a busy 2-core machine
RUNS = ("hover", "ramp", "drift")

# ----------------------------------------------------------------------------- the driver


def _save(out: Path, name: str, res) -> dict:  # type: ignore[no-untyped-def]
    np.savez(out / f"{name}.npz", t=res.t, x=res.x, u=res.u, r=res.r, aux=res.aux,
             euler=res.euler)
    sc = res.scenario
    return {"status": res.status.label, "steps": res.steps, "dt": sc.dt,
            "control_every": sc.control_every, "sample_every": sc.sample_every,
            "mass": sc.vehicle.mass, "g": sc.vehicle.g, "aux_names": list(res.aux_names)}


def _cli(runner: Path, *argv: str) -> dict:
    """Run ``runner`` as ``__main__`` with ``argv``: exit code, stdout, stderr."""
    import contextlib
    import io
    import runpy

    out, err = io.StringIO(), io.StringIO()
    saved = sys.argv
    sys.argv = [str(runner), *argv]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                runpy.run_path(str(runner), run_name="__main__")
                code = 0
            except SystemExit as e:
                code = int(e.code or 0)
    finally:
        sys.argv = saved
    return {"code": code, "stdout": out.getvalue(), "stderr": err.getvalue()}


def drive_plugins(out: Path) -> None:
    """The ``plugins`` subprocess (see the module docstring)."""
    import runpy
    import tomllib

    import rotorlab as rl
    from rotorlab import config as cfg
    from rotorlab.scenarios.scenario import to_toml
    from rotorlab.sim.dispatch import kernel_key

    ns = runpy.run_path(str(EXAMPLES / "fly_examples.py"))
    results = ns["main"]()
    report: dict = {"runs": {k: _save(out, k, v) for k, v in results.items()}}
    report["ramp_reference"] = {"position": ns["RAMP"].position, "velocity": ns["RAMP"].velocity,
                                "t_start": ns["RAMP"].t_start}
    report["drag"] = {"coefficient": ns["DRAG"].coefficient, "wind": ns["DRAG"].wind}
    report["drift_drag"] = {"coefficient": ns["DRIFT"].coefficient, "wind": ns["DRIFT"].wind}
    report["gains"] = {k: dataclass_dict(v) for k, v in (("hover", ns["PDHover"]()),
                                                         ("ramp", ns["STIFF"]))}
    report["kernel_key"] = kernel_key()

    # a conventional vehicle under pd_hover, from Python and from the command line
    try:
        rl.simulate(rl.load_preset("paper1"), ns["PDHover"](), rl.Setpoint(), duration=0.1)
        report["python_refusal"] = None
    except rl.ConfigError as e:
        report["python_refusal"] = str(e)
    runner = EXAMPLES / "run_with_plugins.py"
    toml = EXAMPLES / "pd_ramp_drag.toml"
    report["cli_ok"] = _cli(runner, "run", str(toml), "--no-plots", "--out", str(out / "cli"))
    report["cli_refusal"] = _cli(runner, "run", str(toml), "--no-plots", "--set",
                                 "vehicle=paper1", "--out", str(out / "refused"))
    # the file and the scenario.toml its run wrote fly the Python flight exactly
    for name, path in (("from_file", toml), ("rewritten", out / "cli" / "scenario.toml")):
        _save(out, name, rl.simulate(rl.load_scenario(str(path)), progress=False))

    # the plug-ins' configs through their TOML tables (written and read back as text)
    trips = {}
    for obj in (ns["PDHover"](), ns["STIFF"], ns["RAMP"], ns["DRAG"], ns["DRIFT"]):
        text = to_toml(cfg.to_table(obj))
        back = cfg.from_table(type(obj), tomllib.loads(text), "(round trip)")
        trips[f"{type(obj).__name__}: {text!r}"] = back == obj
    report["round_trips"] = trips

    sys.path.insert(0, str(ROOT / "tests"))
    from test_layout import plugin_problems

    report["registered"] = {"controllers": rl.CONTROLLERS.names(),
                            "references": rl.REFERENCES.names(),
                            "disturbances": rl.DISTURBANCES.names()}
    report["layout_problems"] = plugin_problems()
    (out / "report.json").write_text(json.dumps(report, indent=1))


def drive_python(out: Path) -> None:
    """The ``python`` subprocess: ``python_controller.py``'s flight, and its printed line."""
    import contextlib
    import io
    import runpy

    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        runpy.run_path(str(EXAMPLES / "python_controller.py"), run_name="__main__")
    ns = runpy.run_path(str(EXAMPLES / "python_controller.py"))
    t0 = time.process_time()            # CPU time of this process: less at the mercy of
    res = ns["fly"]()                   # whatever else the machine runs than wall time
    seconds = time.process_time() - t0
    from rotorlab.sim.dispatch import kernel_key

    report = {"runs": {"python": _save(out, "python", res)}, "stdout": text.getvalue(),
              "kernel_key": kernel_key(), "flight_seconds": seconds}
    (out / "report.json").write_text(json.dumps(report, indent=1))


def dataclass_dict(obj) -> dict:  # type: ignore[no-untyped-def]
    import dataclasses

    return dataclasses.asdict(obj)


# ----------------------------------------------------------------------------- running them


class Flights:
    """What one subprocess left: its report, its recordings, its output and wall time."""

    def __init__(self, out: Path, proc: subprocess.CompletedProcess, seconds: float) -> None:
        self.out, self.proc, self.seconds = out, proc, seconds
        assert proc.returncode == 0, proc.stderr[-4000:]
        self.report = json.loads((out / "report.json").read_text())

    def run(self, name: str) -> dict[str, np.ndarray]:
        with np.load(self.out / f"{name}.npz") as f:
            return {k: f[k] for k in f.files}

    def meta(self, name: str) -> dict:
        return self.report["runs"][name]


def _start(mode: str, out: Path) -> tuple[subprocess.Popen, float]:
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(EXAMPLES), str(ROOT / "src"),
                                         env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), mode, str(out)],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    return proc, time.perf_counter()


@pytest.fixture(scope="module")
def flights(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Flights]:
    """Both subprocesses, each once, one after the other (so that the Python controller's
    flight is timed on a machine not busy compiling the plug-ins' kernels)."""
    base = tmp_path_factory.mktemp("extending")
    done = {}
    for mode in ("plugins", "python"):
        out = base / mode
        proc, t0 = _start(mode, out)
        stdout, stderr = proc.communicate(timeout=TIMEOUT)
        seconds = time.perf_counter() - t0
        done[mode] = Flights(out, subprocess.CompletedProcess(proc.args, proc.returncode,
                                                              stdout, stderr), seconds)
        sys.stderr.write(f"\n[test_extending] {mode} subprocess: {seconds:.1f} s\n")
    return done


def _state(run: dict[str, np.ndarray], name: str) -> np.ndarray:
    from rotorlab import layout as L

    return run["x"][:, L.STATE[name].slice]


def _ref(run: dict[str, np.ndarray], name: str) -> np.ndarray:
    from rotorlab import layout as L

    return run["r"][:, L.REFERENCE[name].slice]


# ----------------------------------------------------------------------------- the examples


def test_the_example_scripts_run_and_report_each_flight(flights):
    plugins, python = flights["plugins"], flights["python"]
    lines = plugins.proc.stdout.strip().splitlines()
    for name in RUNS:
        assert any(line.strip().startswith(f"{name}: ok") for line in lines), lines
        assert plugins.meta(name)["status"] == "ok"
    assert python.report["stdout"].startswith("python PD: ok")
    assert plugins.report["registered"]["controllers"][-1] == "pd_hover"
    assert plugins.report["registered"]["references"][-1] == "ramp"
    assert plugins.report["registered"]["disturbances"][-1] == "linear_drag"


def test_ramp_reference_is_x0_plus_v_tau_exactly_at_every_sample(flights):
    """``ramp_reference.py``: ``p_ref = p0`` and ``v_ref = 0`` before ``t_start``, then
    ``p_ref = p0 + v (t - t_start)`` and ``v_ref = v``, computed here in numpy (the kernel
    does the same two float operations in the same order, so the numbers are equal, not
    merely close); acceleration and attitude references are zero throughout."""
    run, meta = flights["plugins"].run("ramp"), flights["plugins"].meta("ramp")
    spec = flights["plugins"].report["ramp_reference"]
    p0, v, ts = np.array(spec["position"]), np.array(spec["velocity"]), spec["t_start"]
    k = np.arange(len(run["t"])) * meta["sample_every"]
    t = k * meta["dt"]
    np.testing.assert_array_equal(run["t"], t)
    tau = t - ts
    moving = tau >= 0.0
    assert 0 < moving.sum() < len(t)                         # both phases are sampled
    want_p = np.where(moving[:, None], p0 + v * tau[:, None], p0)
    want_v = np.where(moving[:, None], v, 0.0)
    np.testing.assert_array_equal(_ref(run, "position_ref"), want_p)
    np.testing.assert_array_equal(_ref(run, "velocity_ref"), want_v)
    for name in ("acceleration_ref", "euler_ref", "euler_rate_ref", "euler_acc_ref"):
        np.testing.assert_array_equal(_ref(run, name), 0.0)


def test_linear_drag_decays_the_velocity_as_first_order_drag(flights):
    """``linear_drag.py`` on a vehicle that only balances gravity (rotors at the hover
    speed, level, no feedback): the velocity relative to the wind decays.

    The force is evaluated at the start of each plant step and held over it, and RK4 is
    exact for a constant acceleration, so after ``k`` steps the velocity is
    ``w + (v0 - w) (1 - h)^k`` with ``h = c dt / m``, to rounding (1e-12 m/s allows a few
    ulps per step over 1000 steps). Against the exact first-order decay
    ``w + (v0 - w) exp(-k h)`` the difference is at most ``|v0 - w| k h^2 / (2 (1 - h))``:
    ``exp(-kh) - (1-h)^k = exp(-kh) (1 - exp(-k (-ln(1-h) - h)))`` and
    ``-ln(1-h) - h = h^2/2 + h^3/3 + ... <= h^2 / (2 (1 - h))``. With ``h = 1e-3`` and
    ``k = 1000`` that is 5e-4 of the initial speed, while the speed itself falls to
    ``1/e`` of it: the test tells drag from no drag, or from a drag 1 % off."""
    run, meta = flights["plugins"].run("drift"), flights["plugins"].meta("drift")
    drag = flights["plugins"].report["drift_drag"]
    c, w, m, dt = drag["coefficient"], np.array(drag["wind"]), meta["mass"], meta["dt"]
    vel = _state(run, "velocity")
    v0 = vel[0]
    k = np.arange(len(run["t"])) * meta["sample_every"]
    h = c * dt / m
    assert h == pytest.approx(1e-3)
    discrete = w + (v0 - w) * (1.0 - h) ** k[:, None]
    exact = w + (v0 - w) * np.exp(-h * k)[:, None]
    np.testing.assert_allclose(vel, discrete, rtol=0, atol=1e-12)
    bound = np.abs(v0 - w) * (k * h * h / (2.0 * (1.0 - h)))[:, None]
    assert np.all(np.abs(vel - exact) <= bound + 1e-12)
    assert np.abs(vel[-1] - exact[-1]).max() > 0.2 * bound[-1].max()   # the bound is tight
    assert abs(vel[-1, 0] - w[0]) == pytest.approx(abs(v0[0] - w[0]) * math.exp(-1.0),
                                                   rel=1e-3)
    # level and not climbing: the rotors carry the weight and nothing else acts
    assert np.abs(vel[:, 2]).max() < 1e-9
    assert np.abs(run["euler"]).max() < 1e-12


def _pd_ramp_model(run: dict, meta: dict, gains: dict, ramp: dict, drag: dict) -> np.ndarray:
    """Positions (m) at the samples of a point mass under the PD law of
    ``pd_hover_controller.py``, the ramp and the drag, stepped as the plant is stepped: the
    commanded acceleration and the drag held over each plant step of ``dt`` (the controller
    updating every ``control_every`` steps), position and velocity advanced exactly for a
    constant acceleration."""
    dt, every, m = meta["dt"], meta["control_every"], meta["mass"]
    kp, kd = gains["kp_position"], gains["kd_position"]
    p0, vr, ts = np.array(ramp["position"]), np.array(ramp["velocity"]), ramp["t_start"]
    c, w = drag["coefficient"], np.array(drag["wind"])
    x = _state(run, "position")[0].copy()
    v = _state(run, "velocity")[0].copy()
    out = []
    a_cmd = np.zeros(3)
    for k in range(meta["steps"] + 1):
        if k % meta["sample_every"] == 0:
            out.append(x.copy())
        if k == meta["steps"]:
            break
        t = k * dt
        if k % every == 0:
            moving = t - ts >= 0.0
            pr = p0 + vr * (t - ts) if moving else p0
            a_cmd = -kp * (x - pr) - kd * (v - (vr if moving else 0.0))
        a = a_cmd - c * (v - w) / m
        x = x + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
    return np.array(out)


def test_pd_hover_on_the_ramp_flies_its_linear_closed_loop(flights):
    """``pd_hover_controller.py`` claims that a tilt-rotor's centre of mass follows
    ``e'' = -kp e - kd e'`` whatever its attitude, and that a level vehicle stays level. On
    the ramp through the drag (``fly_examples.ramp``), level from the start, the recorded
    positions equal those of a point mass under the same law and drag (``_pd_ramp_model``)
    to 1e-9 m: what is left is rounding in the allocation and the plant (1e-15 relative
    per step).

    Against the continuous solution: with the drag the controller does not know of, the
    error ``e = p - p_ref`` obeys ``e'' + (kd + c/m) e' + kp e = -(c/m) v`` from
    ``e = 0``, ``e' = -v`` at ``t_start`` (the vehicle holds the base pose at rest until
    then), so ``e = e_ss + A exp(s1 tau) + B exp(s2 tau)`` with the lag the docstring
    names, ``e_ss = -c v / (m kp)``. Holding the law over each 1 ms step delays it by half
    a step on average, which moves the error curve by ``dt/2`` times its slope (at most
    ``|v|``): ``dt |v|`` allowed. After the 1.75 s of the ramp the transient (roots -3.6 and
    -6.9 per second) still holds 2.2 % of the lag, so the final error is the lag to 3 %."""
    plugins = flights["plugins"]
    run, meta = plugins.run("ramp"), plugins.meta("ramp")
    gains, ramp, drag = (plugins.report["gains"]["ramp"], plugins.report["ramp_reference"],
                         plugins.report["drag"])
    model = _pd_ramp_model(run, meta, gains, ramp, drag)
    pos = _state(run, "position")
    assert pos.shape == model.shape
    np.testing.assert_allclose(pos, model, rtol=0, atol=1e-9)
    assert np.abs(run["euler"]).max() < 1e-9
    flags = run["aux"][:, meta["aux_names"].index("alloc_flags")]
    assert np.all(flags == 0.0)
    vr, ts = np.array(ramp["velocity"]), ramp["t_start"]
    kp, b = gains["kp_position"], gains["kd_position"] + drag["coefficient"] / meta["mass"]
    s1, s2 = (-b + math.sqrt(b * b - 4.0 * kp)) / 2.0, (-b - math.sqrt(b * b - 4.0 * kp)) / 2.0
    e_ss = -drag["coefficient"] * vr / (meta["mass"] * kp)
    a1 = (-vr + s2 * e_ss) / (s1 - s2)          # e(0) = 0, e'(0) = -v
    a2 = -e_ss - a1
    tau = run["t"] - ts
    on = tau >= 0.0
    analytic = e_ss + a1 * np.exp(s1 * tau[on, None]) + a2 * np.exp(s2 * tau[on, None])
    e = pos - _ref(run, "position_ref")
    assert np.abs(e[~on]).max() < 1e-12
    assert np.all(np.abs(e[on] - analytic) <= meta["dt"] * np.abs(vr))
    np.testing.assert_allclose(e[-1], e_ss, rtol=0.03)
    assert np.all(np.abs(e[-1] - e_ss) > 0.01 * np.abs(e_ss))     # the transient is real


def test_pd_hover_holds_hover_from_an_offset_tilted_start(flights):
    """``fly_examples.hover``: 0.41 m off and tilted (10, -5, 3 deg), control at 200 Hz.

    The position loop is critically damped at ``wn = sqrt(kp) = 2 rad/s``: the point-mass
    model of the law (``_pd_ramp_model`` with the setpoint as a ramp of zero velocity, no
    drag) leaves 9 % of the initial error after 2 s. The vehicle departs from that model
    only while it turns: the body force is turned into body axes at each update and held
    for the 5 ms of a control period while the body rotates at up to 0.6 rad/s, so the
    world force is off by up to ``|w| T |F|`` (3e-3 of the weight, 0.03 m/s^2) during the
    half second of the attitude transient: at most ``0.03 * 0.5^2 / 2``, 4 mm (0.8 mm
    seen), 5 mm allowed. The
    attitude loop, at 10 rad/s, settles within the first second and stays below 1e-3 rad.
    """
    plugins = flights["plugins"]
    run, meta = plugins.run("hover"), plugins.meta("hover")
    gains = plugins.report["gains"]["hover"]
    setpoint = {"position": _ref(run, "position_ref")[0].tolist(), "velocity": [0.0] * 3,
                "t_start": 0.0}
    model = _pd_ramp_model(run, meta, gains, setpoint, {"coefficient": 0.0,
                                                        "wind": [0.0] * 3})
    pos = _state(run, "position")
    e = pos - _ref(run, "position_ref")
    assert np.abs(pos - model).max() < 5e-3
    assert np.linalg.norm(e[-1]) < 0.1 * np.linalg.norm(e[0])
    att = run["euler"] - _ref(run, "euler_ref")
    late = run["t"] >= 1.0
    assert np.abs(att[late]).max() < 1e-3
    assert np.abs(att[0]).max() == pytest.approx(math.radians(10.0))
    assert np.all(run["aux"][:, meta["aux_names"].index("alloc_flags")] == 0.0)


def test_python_controller_flies_the_compiled_plugin_law(flights):
    """``python_controller.py`` computes ``pd_hover``'s law in numpy from the observation
    and asks for the wrench; rotorlab's own allocation (``control.external``) turns it into
    actuator commands, as ``pd_hover`` does in the kernel. The same flight then agrees to
    rounding: the laws differ only in the order of floating-point operations (1e-16
    relative), and a stable closed loop does not amplify that (1e-9 m allowed)."""
    py = flights["python"].run("python")
    compiled = flights["plugins"].run("hover")
    assert flights["python"].meta("python")["status"] == "ok"
    np.testing.assert_array_equal(py["t"], compiled["t"])
    np.testing.assert_allclose(_state(py, "position"), _state(compiled, "position"),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(py["euler"], compiled["euler"], rtol=0, atol=1e-9)
    # the reference the Python controller was flown against is the one it was given
    np.testing.assert_array_equal(py["r"], compiled["r"])


def test_a_control_update_of_the_python_controller_costs_milliseconds(flights):
    """Each update runs the callable (numpy on 3-vectors: tens of microseconds), builds the
    observation and steps the compiled plant one control period: 4 to 8 ms of CPU time on a
    busy 2-core machine (the threads of the parallel step counted, waiting included; 2 ms
    of wall time when the machine is idle); 20 ms allowed. Before ``sim.dispatch.call_keyed``
    numba typed both kernels anew at every update: 55 ms."""
    meta = flights["python"].meta("python")
    updates = meta["steps"] // meta["control_every"]
    assert updates == 400
    assert flights["python"].report["flight_seconds"] / updates < 20e-3


# ----------------------------------------------------------------------------- plug-in plumbing


def test_pd_hover_refuses_a_conventional_vehicle_from_python_and_the_cli(flights):
    rep = flights["plugins"].report
    msg = rep["python_refusal"]
    assert msg is not None and "\n" not in msg
    assert "pd_hover" in msg and "conventional" in msg
    refused = rep["cli_refusal"]
    assert refused["code"] == 2
    lines = refused["stderr"].splitlines()
    assert len(lines) == 1 and "pd_hover" in lines[0] and "controller.type" in lines[0]


def test_scenario_file_of_plugins_flies_the_python_flight_and_rewrites_itself(flights):
    """``pd_ramp_drag.toml`` through ``run_with_plugins.py`` (the CLI) exits 0; loaded from
    Python, the file flies ``fly_examples.ramp`` bit for bit, and so does the
    ``scenario.toml`` that the CLI run wrote (the plug-ins' configs written out and read
    back)."""
    plugins = flights["plugins"]
    ok = plugins.report["cli_ok"]
    assert ok["code"] == 0, ok["stderr"]
    assert "pd-ramp-drag: ok" in ok["stdout"]
    written = (plugins.out / "cli" / "scenario.toml").read_text()
    for kind in PLUGIN_FILES:
        assert f'type = "{kind}"' in written
    python = plugins.run("ramp")
    for name in ("from_file", "rewritten"):
        run = plugins.run(name)
        for k in ("t", "x", "u", "r", "aux"):
            np.testing.assert_array_equal(run[k], python[k], err_msg=f"{name}: {k}")


def test_plugin_configs_round_trip_through_their_toml_tables(flights):
    trips = flights["plugins"].report["round_trips"]
    assert len(trips) == 5
    assert [k for k, ok in trips.items() if not ok] == []


def test_plugin_slots_fit_beside_the_built_in_ones(flights):
    """``tests/test_layout.py``'s checks, run with the example plug-ins registered."""
    assert flights["plugins"].report["layout_problems"] == []


def test_kernel_key_names_each_outside_plugin_by_a_hash_of_its_file(flights):
    """A plug-in outside the package enters the kernel key as ``name@`` and the first 12
    hex digits of its file's SHA-256, so editing the file compiles anew instead of loading
    a kernel cached for the old code; rotorlab's own members enter by name alone, and a
    process without outside plug-ins has rotorlab's own key."""
    key = flights["plugins"].report["kernel_key"]
    for name, file in PLUGIN_FILES.items():
        digest = hashlib.sha256((EXAMPLES / file).read_bytes()).hexdigest()[:12]
        assert f"{name}@{digest}" in key
    assert key.count("@") == len(PLUGIN_FILES)
    from rotorlab.sim.dispatch import kernel_key

    assert flights["python"].report["kernel_key"] == kernel_key()
    assert "@" not in kernel_key()


# ----------------------------------------------------------------------------- the page

PAGE = ROOT / "docs" / "extending.md"
RUN_HERE = {"pd_hover_controller.py", "ramp_reference.py", "linear_drag.py",
            "fly_examples.py", "run_with_plugins.py", "python_controller.py",
            "pd_ramp_drag.toml"}
"""Every file of docs/examples, each run (or imported, or flown) by the subprocesses."""


def test_every_example_file_is_run_here_and_shown_on_the_page():
    files = {p.name for p in EXAMPLES.iterdir() if p.is_file() and p.suffix in (".py",
                                                                                ".toml")}
    assert files == RUN_HERE
    text = PAGE.read_text()
    assert [f for f in sorted(files) if f"docs/examples/{f}" not in text] == []


def test_code_excerpts_on_the_page_are_the_example_files_own_lines():
    """A fenced block whose first line is ``# docs/examples/<file>`` quotes that file
    verbatim, so the page cannot drift from the code the tests run."""
    blocks, block, fenced = [], [], False
    for line in PAGE.read_text().split("\n"):
        if line.startswith("```"):
            if fenced and block and block[0].startswith("# docs/examples/"):
                blocks.append(block)
            block, fenced = [], not fenced
        elif fenced:
            block.append(line)
    assert len(blocks) >= 8
    for block in blocks:
        source = (ROOT / block[0][2:].strip()).read_text()
        assert "\n".join(block[1:]) + "\n" in source, block[0] + "\n" + "\n".join(block[1:4])


# ----------------------------------------------------------------------------- driver entry

if __name__ == "__main__":
    _mode, _out = sys.argv[1], Path(sys.argv[2])
    {"plugins": drive_plugins, "python": drive_python}[_mode](_out)
