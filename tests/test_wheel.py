"""A plain install works as well as the checkout: the wheel that ``python -m build`` makes,
installed (not editable) into a fresh venv, runs ``rotorlab list``, ``rotorlab run
smc-attitude --no-plots`` and ``rotorlab bench --quick`` from outside the source tree (the
bench run is also the check of ``--json``'s keys).

No network: the wheel is built without build isolation (the test venv's setuptools), from a
copy of the checkout's files, and installed with ``--no-deps --no-index``; the fresh venv
finds numpy, numba, scipy and matplotlib through one ``.pth`` line naming the test venv's
``site-packages`` (a path in a ``.pth`` file is added to ``sys.path`` without its own
``.pth`` files being run, so the test venv's editable rotorlab stays invisible; the test
checks that the package imported is the installed one).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import rotorlab

ROOT = Path(__file__).resolve().parents[1]
_SKIP = {".git", ".venv", "out", "build", "dist", "__pycache__", ".pytest_cache",
         ".hypothesis", "site"}


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None,
         timeout: float = 600) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    return r


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    pytest.importorskip("build")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src-copy"
    shutil.copytree(ROOT, src, ignore=lambda d, names: [
        n for n in names if n in _SKIP or n.endswith(".egg-info")])
    dist = tmp / "dist"
    _run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist),
          str(src)], cwd=tmp)
    (wheel,) = dist.glob("rotorlab-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet",
          "--no-deps", "--no-index", str(wheel)], cwd=tmp)
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     cwd=tmp).stdout.strip())
    (site / "test-venv-deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    work = tmp / "elsewhere"
    work.mkdir()
    return {"wheel": wheel, "venv": venv, "site": site, "work": work}


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["ROTORLAB_QUIET"] = "1"
    return env


def test_wheel_holds_the_package_data(installed: dict[str, Path]) -> None:
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    for needed in ("rotorlab/bench/numpy_baseline.py", "rotorlab/scenarios/smc-attitude.toml",
                   "rotorlab/presets/paper2.toml", "rotorlab/py.typed"):
        assert needed in names
    assert not [n for n in names if n.startswith(("tests/", "benchmarks/", "docs/"))]


def test_installed_wheel_lists_runs_and_benches(installed: dict[str, Path]) -> None:
    bin_ = installed["venv"] / "bin"
    work = installed["work"]
    where = _run([str(bin_ / "python"), "-c", "import rotorlab; print(rotorlab.__file__)"],
                 cwd=work, env=_env()).stdout.strip()
    assert Path(where).is_relative_to(installed["site"]), where
    assert _run([str(bin_ / "rotorlab"), "--version"], cwd=work,
                env=_env()).stdout.strip() == f"rotorlab {rotorlab.__version__}"

    listed = _run([str(bin_ / "rotorlab"), "list"], cwd=work, env=_env()).stdout
    assert set(rotorlab.builtin_names()) <= set(listed.split())

    _run([str(bin_ / "rotorlab"), "run", "smc-attitude", "--no-plots", "--out", "o"],
         cwd=work, env=_env())
    metrics = json.loads((work / "o" / "metrics.json").read_text())
    assert metrics["status"] == "ok"

    out = _run([str(bin_ / "rotorlab"), "bench", "--quick", "--json"], cwd=work,
               env=_env()).stdout
    # one JSON object with the keys for the tilt-rotor at the top level and the
    # conventional vehicle under "conventional"; what it measures is not asserted
    res = json.loads(out)
    for r in (res, res["conventional"]):
        for key in ("single_steps_per_s", "numpy_single_steps_per_s", "ratio_single",
                    "peak_memory_mb", "cpu_count"):
            assert r[key] > 0, key
        for key in ("batch_vehicle_steps_per_s", "numpy_batch_vehicle_steps_per_s",
                    "ratio_batch"):
            assert set(r[key]) == {"1", "100", "10000"}
            assert all(v > 0 for v in r[key].values())
        assert r["ratio_single"] == pytest.approx(r["single_steps_per_s"]
                                                  / r["numpy_single_steps_per_s"])
        assert r["memory_batch_ok"] == 10000
        assert r["memory_before_batch_mb"] <= r["peak_memory_mb"] < 1000
    assert res["own_controller"]["ratio_own_to_compiled"] > 0
    a = res["aero"]
    assert a["vehicles"] == 10000 and a["ratio_aero_to_plain"] == pytest.approx(
        a["aero_vehicle_steps_per_s"] / a["plain_vehicle_steps_per_s"])
    c = res["allocation"]
    assert c["vehicles"] == 10000 and c["scenario"] == "tilt-stabilize"
    for r in (c["random_targets"], c["whole_scenario"]):
        assert r["ratio_constrained_to_pinv_clip"] == pytest.approx(
            r["constrained_vehicle_steps_per_s"] / r["pinv_clip_vehicle_steps_per_s"])
    # the first steps toward random targets saturate (all of them in the quick run); the
    # scenario's own target only at its start
    assert 0.5 < c["random_targets"]["saturated_update_share"] <= 1.0
    assert 0.0 < c["whole_scenario"]["saturated_update_share"] < 0.5
