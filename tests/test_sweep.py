"""Parameter sweeps on Dask (``rotorlab.studies.sweep``, ``rotorlab sweep``).

The table of a sweep on a 2-worker ``LocalCluster`` (separate processes, loading the
kernels from numba's on-disk cache) equals the same grid flown as one local batch, bit for
bit; its rows are the grid's Cartesian product (``itertools.product``); without Dask it runs
locally and says so; bad grids and an unreachable scheduler are one line and exit 2, and
leave no table behind.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools
import json
import os

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import layout as L
from rotorlab.analysis.formats import read_table
from rotorlab.studies.runs import fly, sampled
from rotorlab.studies.sweep import grid_params
from cli_call import call

SC = "tilt-stabilize"


def test_sweep_on_a_two_worker_cluster_equals_one_local_batch():
    distributed = pytest.importorskip("distributed")
    # with Dryden turbulence: each vehicle's stream is keyed by its row in the whole sweep,
    # so the chunks on the workers fly what the one local batch does
    sc = dataclasses.replace(sampled(rl.load_scenario(SC, duration=0.3), None), disturbances=(
        rl.Aero(body_linear=(0.3, 0.3, 0.3)), rl.Dryden(intensity=2.0, seed=3)))
    grid = {"mass": "1.0:1.8:3", "izz": "0.2:0.7:50"}       # 150 vehicles: 3 chunks of 64
    P, values = grid_params("test", sc.params, grid)
    local = fly(sc, P, False)          # first: the workers then load the warm cache
    rows = list(itertools.product(np.linspace(1.0, 1.8, 3), np.linspace(0.2, 0.7, 50)))
    np.testing.assert_array_equal(P[:, [L.P_MASS, L.P_IZZ]], np.array(rows))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        # by its address, as `rotorlab sweep --scheduler ADDRESS` reaches a cluster
        swept = rl.sweep(sc, grid, scheduler=cluster.scheduler_address, chunk=64)
    assert swept.summary["ran_on"] == cluster.scheduler_address
    assert swept.varied == ("mass", "izz")
    np.testing.assert_array_equal(swept.table["mass"], P[:, L.P_MASS])
    for k, v in local.items():
        np.testing.assert_array_equal(swept.table[k], v, err_msg=k)
    calm = fly(dataclasses.replace(sc, disturbances=sc.disturbances[:1]), P, False)
    assert np.all(calm["position_rmse_m"] != local["position_rmse_m"])   # turbulence acts


def test_cli_sweep_on_the_in_process_cluster_writes_table_and_heatmap(capsys, tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "sw"
    rc, stdout, err = call(capsys, "sweep", SC, "--duration", "0.3", "--grid",
                           "mass=1.2:1.5:2", "--grid", "k_f=3e-5:3.2e-5:3", "--out", str(out))
    assert rc == 0, err
    names, table = read_table(str(out / "vehicles.csv"))
    assert names[:3] == ["vehicle", "mass", "k_f"] and len(table) == 6
    sc = sampled(rl.load_scenario(SC, duration=0.3), None)
    P, _ = grid_params("test", sc.params, {"mass": "1.2:1.5:2", "k_f": "3e-5:3.2e-5:3"})
    local = fly(sc, P, False)
    for j, n in enumerate(names[3:], start=3):
        np.testing.assert_array_equal(table[:, j], local[n], err_msg=n)
    s = json.loads((out / "summary.json").read_text())
    assert s["ran_on"] == "an in-process LocalCluster" and s["vehicles"] == 6
    assert {"heatmap.png", "histograms.png"} <= set(os.listdir(out))


def test_without_dask_the_sweep_runs_locally_and_says_so(capsys, tmp_path, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "distributed" else real(name, *a))
    out = tmp_path / "sw"
    rc, _, err = call(capsys, "sweep", SC, "--duration", "0.2", "--grid", "mass=1.2:1.5:2",
                      "--no-plots", "--out", str(out))
    assert rc == 0
    assert err.count("\n") == 1 and "dask is not installed" in err
    assert json.loads((out / "summary.json").read_text())["ran_on"] == "local"


@pytest.mark.parametrize("args, names", [
    (["--grid", "mass=1:2:0"], ["--grid", "mass", "at least 1"]),
    (["--grid", "nosuch=1:2:3"], ["--grid", "nosuch", "not a vehicle parameter"]),
    (["--grid", "mass=-1:2:3"], ["--grid", "mass", "positive"]),
    (["--grid", "mass=1:2"], ["--grid", "mass", "START:STOP:N"]),
    (["--grid", "mass=1:2:3", "--grid", "mass=1:2:4"], ["--grid", "mass", "twice"]),
    # below the scenario's initial (hover) rotor speed: refused before any task, as input
    (["--grid", "rotor_speed_max=200:800:3"], ["--grid", "x0[0, rotor_speed]"]),
    (["--grid", "mass=1.2:1.5:2", "--scheduler", "tcp://127.0.0.1:1",
      "--connect-timeout", "0.5"], ["--scheduler", "tcp://127.0.0.1:1", "cannot reach"]),
], ids=["n-zero", "unknown-key", "negative-mass", "no-count", "twice", "below-hover",
        "no-scheduler"])
def test_cli_bad_sweep_is_one_line_and_exit_2(capsys, tmp_path, args, names):
    if "--scheduler" in args:
        pytest.importorskip("distributed")
    out = tmp_path / "sw"
    rc, _, err = call(capsys, "sweep", SC, "--duration", "0.1", *args, "--out", str(out))
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("rotorlab: ") and "Traceback" not in err
    for n in names:
        assert n in err, (n, err)
    assert not out.exists()
