"""Progress bars (``rotorlab.progress``, tqdm): drawn on stderr only when it is a terminal and
only for work that takes longer than ``DELAY``; the kernels are then run in chunks between
which the bar moves, and what they compute is the same as in one call; stdout gets nothing.
"""

from __future__ import annotations

import io

import numpy as np
import pytest

import rotorlab as rl
from rotorlab import progress
from rotorlab.sim import batch as batch_mod
from rotorlab.sim import simulate as sim_mod


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


@pytest.fixture
def kernel_calls(monkeypatch):
    """Count the single-run kernel's calls (``call_keyed`` of ``simulate``)."""
    calls = []
    real = sim_mod.call_keyed

    def counting(*a, **k):
        calls.append(1)
        return real(*a, **k)
    monkeypatch.setattr(sim_mod, "call_keyed", counting)
    return calls


def test_off_when_stderr_is_not_a_terminal(monkeypatch, kernel_calls, capsys):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    sc = rl.load_scenario("tilt-stabilize", duration=0.5)
    rl.simulate(sc)                       # pytest's captured stderr is no terminal
    out, err = capsys.readouterr()
    assert (out, err) == ("", "")
    assert len(kernel_calls) == 1         # one kernel call: no chunks without a bar
    assert progress.wanted(None) is False


def test_drawn_on_a_terminal_between_kernel_chunks(monkeypatch, kernel_calls, capsys):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    sc = rl.load_scenario("tilt-stabilize", duration=0.5)
    res = rl.simulate(sc)
    text = term.getvalue()
    assert "tilt-stabilize" in text and "/500" in text and "step" in text, text
    assert 10 <= len(kernel_calls) <= 60, len(kernel_calls)   # about 50 chunks
    assert capsys.readouterr().out == ""  # nothing on stdout (the old bar wrote there)
    assert res.ok and res.steps == sc.n_steps


def test_the_bar_is_one_short_line_whatever_the_scenario_is_named(monkeypatch):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    rl.simulate(rl.load_scenario("smc-attitude", duration=0.1), name="a\nb\x1b[2J" * 50)
    text = term.getvalue()
    assert "a\\nb\\x1b" in text and "\n" not in text and "\x1b" not in text, text
    assert max(len(part) for part in text.split("\r")) < 120


def test_a_short_run_shows_no_bar_even_on_a_terminal(monkeypatch):
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    rl.simulate(rl.load_scenario("smc-attitude", duration=0.05))
    assert progress.DELAY >= 0.5 and term.getvalue() == ""


def test_progress_false_on_a_terminal_draws_nothing(monkeypatch, kernel_calls):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    rl.simulate(rl.load_scenario("tilt-stabilize", duration=0.2), progress=False)
    assert term.getvalue() == "" and len(kernel_calls) == 1


def test_batch_with_a_bar_flies_slices_and_computes_the_same(monkeypatch):
    sc = rl.load_scenario("tilt-stabilize", duration=0.2)
    params = rl.perturbed_params(sc, 300, np.random.default_rng(1), mass=0.1)
    whole = rl.simulate_batch(sc, params=params, record="full", progress=False)
    monkeypatch.setattr(progress, "DELAY", 0.0)
    calls = []
    real = batch_mod.run_batch

    def counting(X, *a, **k):
        calls.append(len(X))
        return real(X, *a, **k)
    monkeypatch.setattr(batch_mod, "run_batch", counting)
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    parts = rl.simulate_batch(sc, params=params, record="full")
    assert len(calls) > 1 and sum(calls) == 300
    assert all(c % 64 == 0 for c in calls[:-1])           # whole groups of LANES
    assert "batch" in term.getvalue() and "vehicle" in term.getvalue()
    for a, b in ((parts.x, whole.x), (parts.u, whole.u), (parts.final_state,
                 whole.final_state), (parts.summary, whole.summary),
                 (parts.status, whole.status), (parts.times, whole.times)):
        np.testing.assert_array_equal(a, b)


def test_a_prepared_batch_is_timed_without_a_bar(monkeypatch):
    """``PreparedBatch.run()`` (what ``rotorlab bench`` times) draws no bar by default."""
    monkeypatch.setattr(progress, "DELAY", 0.0)
    term = Terminal()
    monkeypatch.setattr("sys.stderr", term)
    batch_mod.prepare_batch(rl.load_scenario("smc-attitude", duration=0.05), 70).run()
    assert term.getvalue() == ""
