"""Every script in examples/ runs (with ``short=True``: the suite's durations) and does what
its docstring says, checked against a computation of its own; the notebook executes."""

from __future__ import annotations

import runpy
import shutil
from pathlib import Path

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _main(name: str):
    return runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name=name)["main"]


def test_every_example_is_tested() -> None:
    tested = {"run_and_plot", "own_vehicle", "own_controller", "linearise",
              "compare_controllers", "monte_carlo"}
    scripts = {p.stem for p in EXAMPLES.glob("*.py")} - {"train_hover_ppo"}
    assert scripts == tested
    assert len(list(EXAMPLES.glob("*.ipynb"))) <= 2


def test_run_and_plot(tmp_path: Path) -> None:
    out = _main("run_and_plot")(short=True, out=str(tmp_path / "run"))
    res = out["result"]
    assert res.ok and res.t[-1] == pytest.approx(3.0)
    png = out["png"].read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    names = {Path(p).name for p in out["written"]}
    assert {"trajectory.csv", "metrics.json", "scenario.toml"} <= names
    csv = np.loadtxt(tmp_path / "run" / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.allclose(csv[:, 1:4], res.position, rtol=1e-9, atol=1e-12)


def test_own_vehicle_trim_holds_and_the_flight_arrives() -> None:
    out = _main("own_vehicle")(short=True)
    v, op = out["vehicle"], out["trim"]
    assert v.mass == pytest.approx(1.6 * rl.load_preset("paper2").mass)
    assert op.residual < 1e-9
    # the trim's rotor wrench carries the weight: body force magnitude m g
    assert np.linalg.norm(op.wrench[:3]) == pytest.approx(v.mass * v.g, rel=1e-9)
    assert out["result"].ok and out["final_error"] < 0.05


def test_own_controller_flies_and_keeps_its_state() -> None:
    out = _main("own_controller")(short=True)
    assert out["own"].ok and out["lqr"].ok
    assert out["calls"] == 4.0 * 200
    assert out["errors"]["own PD"] < 0.01 and out["errors"]["compiled LQR"] < 0.01


def test_linearise_gives_the_papers_closed_loop_poles() -> None:
    out = _main("linearise")(short=True)
    # the values given for paper 2 with I_zz = 0.0571 (rad/s), to the digits given
    given = [-2.214 + 1.283j, -2.214 - 1.283j] * 3 + [-56.1, -56.1, -29.2, -2.322, -2.317,
                                                      -2.317]
    left = list(out["poles"])
    for z in given:
        k = int(np.argmin([abs(g - z) for g in left]))
        assert abs(left.pop(k) - z) < 0.06
    assert out["plant"].input_names == ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    if out["statespace"] is not None:
        assert np.allclose(np.sort_complex(out["statespace"].poles()),
                           np.sort_complex(out["poles"]), atol=1e-9)


def test_compare_controllers_table() -> None:
    rows = _main("compare_controllers")(short=True)
    assert set(rows) == {"lqr", "smc", "own PD"}
    for r in rows.values():
        assert r["status"] == "ok"
        # the gust of 2 N for 0.5 s moves each vehicle, and each comes back towards the target
        assert 0.01 < r["gust_deviation_m"] < 1.0
    # the LQR: x settles as in tilt-stabilize's position loop (the same poles: 1.70 s)
    assert rows["lqr"]["settling_x_s"] == pytest.approx(1.70, abs=0.05)


def test_monte_carlo_errors_follow_the_mass_offset() -> None:
    out = _main("monte_carlo")(short=True, n=200, seed=3)
    assert out["ok"].all()
    sc = rl.load_scenario("tilt-stabilize")
    dm = out["params"][:, L.P_MASS] - sc.params[L.P_MASS]
    # the LQR's steady state: e_z = dm g / sqrt(81.7) (position gain of paper 2's weights)
    predicted = np.abs(dm) * sc.vehicle.g / np.sqrt(81.7)
    assert np.allclose(out["error"], predicted, rtol=1e-6, atol=1e-8)


def test_quickstart_notebook_executes(tmp_path: Path) -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(EXAMPLES / "quickstart.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [c.outputs for c in nb.cells if c.cell_type == "code"]
    assert not [o for out in outputs for o in out if o.get("output_type") == "error"]
    assert (tmp_path / "out" / "notebook" / "animation.gif").read_bytes()[:6] == b"GIF89a"
    shutil.rmtree(tmp_path / "out")
