"""A run's files are one set (``analysis.output.write_outputs``): written beside the output
folder and swapped in whole, so that a run killed while writing leaves the previous complete
set, a run without figures leaves no figures of an earlier run, and two runs into the same
folder (threads or processes) do not interleave: the second waits for the first."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import pytest

from rotorlab.analysis import output
from rotorlab.errors import ConfigError
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.simulate import simulate

SRC = Path(__file__).resolve().parents[1] / "src"


@pytest.fixture(scope="module")
def runs():
    """Two short runs of different scenarios (different names, lengths, controllers)."""
    a = simulate(load_scenario("smc-attitude", duration=0.2), progress=False)
    b = simulate(load_scenario("tilt-stabilize", duration=0.3), progress=False)
    return a, b


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def assert_set_of(folder: Path, result, plots: bool) -> None:
    """``folder`` holds exactly one complete set of files, all of ``result``'s run."""
    names = sorted(os.listdir(folder))
    pngs = [n for n in names if n.endswith(".png")]
    assert sorted(set(names) - set(pngs)) == sorted(output.OUTPUT_FILES)
    assert bool(pngs) == plots, names
    name = result.scenario.name
    assert json.loads((folder / "metrics.json").read_text())["scenario"] == name
    assert tomllib.loads((folder / "scenario.toml").read_text())["name"] == name
    rows = (folder / "trajectory.csv").read_text().count("\n") - 1
    assert rows == len(result.t)


def leftovers(parent: Path, name: str) -> list[str]:
    """Temporary folders a write left beside ``parent/name`` (the lock file may stay)."""
    return [n for n in os.listdir(parent) if n.startswith(f".{name}.") and
            n != f".{name}.lock"]


def test_a_run_without_figures_after_one_with_figures_leaves_no_png(runs, tmp_path):
    a, b = runs
    out = tmp_path / "o"
    output.write_outputs(a, str(out), plots=True)
    assert_set_of(out, a, plots=True)
    paths = output.write_outputs(b, str(out), plots=False)
    assert_set_of(out, b, plots=False)
    assert sorted(paths) == sorted(str(out / n) for n in output.OUTPUT_FILES)
    assert leftovers(tmp_path, "o") == []


def test_the_cli_replaces_a_plotted_run_by_an_unplotted_one(tmp_path):
    from rotorlab import cli

    out = str(tmp_path / "o")
    assert cli.main(["run", "smc-attitude", "--duration", "0.2", "--out", out]) == 0
    assert any(n.endswith(".png") for n in os.listdir(out))
    assert cli.main(["run", "smc-attitude", "--duration", "0.2", "--out", out,
                     "--no-plots"]) == 0
    assert not any(n.endswith(".png") for n in os.listdir(out))


@pytest.mark.parametrize("exc", [RuntimeError("killed"), KeyboardInterrupt()])
def test_a_write_failing_midway_leaves_the_previous_complete_set(runs, tmp_path,
                                                                 monkeypatch, exc):
    a, b = runs
    out = tmp_path / "o"
    output.write_outputs(a, str(out), plots=False)
    before = snapshot(out)

    def fail(result):  # after trajectory.csv, before metrics.json
        (tmp,) = tmp_path.glob(".o.tmp-*")
        assert (tmp / "trajectory.csv").is_file()
        raise exc
    monkeypatch.setattr(output, "compute_metrics", fail)
    with pytest.raises(type(exc)):
        output.write_outputs(b, str(out), plots=False)
    assert snapshot(out) == before
    assert leftovers(tmp_path, "o") == []


def test_a_write_error_is_one_line_and_keeps_the_previous_set(runs, tmp_path, monkeypatch):
    a, b = runs
    out = tmp_path / "o"
    output.write_outputs(a, str(out), plots=False)
    before = snapshot(out)

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(output, "write_table", full)
    with pytest.raises(ConfigError) as e:
        output.write_outputs(b, str(out), plots=False)
    assert "No space left on device" in str(e.value) and e.value.key == "--out"
    assert snapshot(out) == before and leftovers(tmp_path, "o") == []


def test_without_rename_exchange_the_swap_renames_aside(runs, tmp_path, monkeypatch):
    a, b = runs
    monkeypatch.setattr(output, "_exchange", None)
    out = tmp_path / "o"
    output.write_outputs(a, str(out), plots=False)
    output.write_outputs(b, str(out), plots=False)
    assert_set_of(out, b, plots=False)
    assert leftovers(tmp_path, "o") == []


def test_a_run_killed_between_the_renames_is_repaired_by_the_next(runs, tmp_path,
                                                                 monkeypatch):
    """Without RENAME_EXCHANGE a kill between "old aside" and "new in" leaves no folder,
    the old set aside and the new one in its temporary folder; the next write puts the old
    set back before anything else, so even a failing next write leaves a complete set."""
    a, b = runs
    out = tmp_path / "o"
    output.write_outputs(a, str(out), plots=False)
    before = snapshot(out)
    os.rename(out, tmp_path / ".o.old-0123abcd")       # the state a kill leaves
    (tmp_path / ".o.tmp-89abcdef").mkdir()
    (tmp_path / ".o.tmp-89abcdef" / "trajectory.csv").write_text("t\n")
    (tmp_path / ".o.tmp-1.tmp-89abcdef").mkdir()       # another folder's: not touched

    def fail(result):
        raise RuntimeError("killed")
    with monkeypatch.context() as m:
        m.setattr(output, "compute_metrics", fail)
        with pytest.raises(RuntimeError):
            output.write_outputs(b, str(out), plots=False)
    assert snapshot(out) == before
    assert leftovers(tmp_path, "o") == [".o.tmp-1.tmp-89abcdef"]
    output.write_outputs(b, str(out), plots=False)
    assert_set_of(out, b, plots=False)


def test_rename_exchange_swaps_two_folders_in_one_step(tmp_path):
    if output._exchange is None:
        pytest.skip("no renameat2 on this system")
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "1").write_text("")
    (tmp_path / "y").mkdir()
    output._exchange(str(tmp_path / "x"), str(tmp_path / "y"))
    assert os.listdir(tmp_path / "y") == ["1"] and os.listdir(tmp_path / "x") == []


def _blocked_writer(monkeypatch, blocked_result):
    """compute_metrics waits for ``release`` when writing ``blocked_result``."""
    entered, release = threading.Event(), threading.Event()
    real = output.compute_metrics

    def compute(result):
        if result is blocked_result:
            entered.set()
            assert release.wait(30)
        return real(result)
    monkeypatch.setattr(output, "compute_metrics", compute)
    return entered, release


def test_a_second_writer_waits_for_the_first_and_the_last_set_wins(runs, tmp_path,
                                                                   monkeypatch):
    a, b = runs
    out = str(tmp_path / "o")
    entered, release = _blocked_writer(monkeypatch, a)
    errors: list[BaseException] = []

    def write(result):
        try:
            output.write_outputs(result, out, plots=False)
        except BaseException as e:  # noqa: BLE001 (reported below)
            errors.append(e)
    first = threading.Thread(target=write, args=(a,))
    first.start()
    assert entered.wait(30)
    second = threading.Thread(target=write, args=(b,))
    second.start()
    second.join(0.5)
    assert second.is_alive(), "the second writer did not wait for the first"
    release.set()
    first.join(30)
    second.join(30)
    assert not errors
    assert_set_of(Path(out), b, plots=False)
    assert leftovers(tmp_path, "o") == []


def test_a_writer_waiting_longer_than_the_timeout_gives_one_line(runs, tmp_path,
                                                                 monkeypatch):
    a, b = runs
    out = str(tmp_path / "o")
    entered, release = _blocked_writer(monkeypatch, a)
    first = threading.Thread(target=output.write_outputs, args=(a, out),
                             kwargs={"plots": False})
    first.start()
    try:
        assert entered.wait(30)
        t0 = time.monotonic()
        with pytest.raises(ConfigError) as e:
            output.write_outputs(b, out, plots=False, lock_timeout=0.3)
        assert 0.3 <= time.monotonic() - t0 < 5
        assert "another run" in str(e.value) and "\n" not in str(e.value)
    finally:
        release.set()
        first.join(30)
    assert_set_of(Path(out), a, plots=False)


def test_two_processes_into_the_same_out_leave_one_complete_set(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(SRC))
    out = str(tmp_path / "o")
    procs = [subprocess.Popen([sys.executable, "-m", "rotorlab", "run", name, "--duration",
                               dur, "--out", out, "--no-plots"], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for name, dur in (("smc-attitude", "0.4"), ("tilt-stabilize", "0.6"))]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    sc = tomllib.loads((tmp_path / "o" / "scenario.toml").read_text())
    assert m["scenario"] == sc["name"]
    rows = (tmp_path / "o" / "trajectory.csv").read_text().count("\n") - 1
    assert rows == round(sc["duration"] / sc["output"]["sample_period"]) + 1
    assert leftovers(tmp_path, "o") == []


def test_a_folder_holding_other_files_is_refused_and_left_alone(runs, tmp_path):
    a, _ = runs
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("precious")
    with pytest.raises(ConfigError) as e:
        output.write_outputs(a, str(out), plots=False)
    assert "chapter1.tex" in str(e.value)
    assert os.listdir(out) == ["chapter1.tex"]


def test_an_output_folder_given_as_a_link_keeps_the_link(runs, tmp_path):
    a, b = runs
    real = tmp_path / "real"
    output.write_outputs(a, str(real), plots=False)
    link = tmp_path / "link"
    link.symlink_to(real)
    output.write_outputs(b, str(link), plots=False)
    assert link.is_symlink()
    assert_set_of(real, b, plots=False)


def test_replacing_swaps_the_file_whole_or_leaves_the_old_one(tmp_path):
    from rotorlab.analysis.output import replacing
    from rotorlab.errors import ConfigError

    path = tmp_path / "report.html"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with replacing(str(path), "the report") as tmp:
            Path(tmp).write_text("half")
            raise RuntimeError("killed mid-write")
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == [
        "report.html"]
    with replacing(str(path), "the report") as tmp:
        Path(tmp).write_text("new")
    assert path.read_text() == "new" and len(list(tmp_path.iterdir())) == 1
    with pytest.raises(ConfigError, match="cannot write the report"):
        with replacing(str(tmp_path / "missing" / "report.html"), "the report") as tmp:
            open(tmp, "w").close()
