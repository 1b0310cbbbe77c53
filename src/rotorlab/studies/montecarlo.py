"""Monte Carlo over uncertain vehicle parameters: ``n`` vehicles, each parameter of
``vary`` drawn per vehicle from its distribution (``rotorlab.sim.uncertainty``'s grammar)
from one seed, flown on the batch kernel (``rotorlab.studies.runs``), one row of metrics per
vehicle. The same scenario, ``n``, seed and ``vary`` give the same table, bit for bit.

Wind, gusts and Dryden turbulence are the scenario's disturbances, or given to the study as
``wind`` specs (``rotorlab.studies.wind``, ``--wind`` on the command line); each vehicle's
turbulence is its own stream, keyed by the seed and its index in the study, whatever the
chunk it flies in. No sensor noise yet.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import validation as V
from ..errors import ConfigError
from ..scenarios.objects import Scenario
from ..sim.uncertainty import Distribution, draw, parse
from .wind import with_wind
from .runs import (DEFAULT_CHUNK, StudyResult, build_table, check_all, check_chunk,
                   fitted_chunk, fly_local, sampled, scenario_of, summarize)


def montecarlo(scenario: Scenario | str, n: int, *, seed: int = 0,
               vary: Mapping[str, str | Distribution], redesign: bool = False,
               sample_period: float | None = None, chunk: int = DEFAULT_CHUNK,
               progress: bool | None = None, source: str = "montecarlo",
               wind: str | Sequence[str] = ()) -> StudyResult:
    """Fly ``n`` vehicles of ``scenario`` whose parameters ``vary`` are drawn per vehicle.

    Args:
        scenario: a ``Scenario`` or a built-in scenario's name or file.
        n: number of vehicles (at least 1).
        seed: seed of ``numpy.random.default_rng``; the keys of ``vary`` are drawn in the
            order given, one call of the generator per key (``sim.uncertainty.draw``).
        vary: ``{key: distribution}``, e.g. ``{"mass": "normal:rel:0.05",
            "izz": "uniform:rel:-0.2:0.2"}``; keys from ``sim.uncertainty.VARIABLE`` (the
            packed parameter names, SI units, angles in rad).
        redesign: design each vehicle's controller for its own parameters (default: every
            vehicle flies the controller of the nominal vehicle).
        sample_period: s between the samples the metrics are taken from (default
            ``studies.runs.DEFAULT_SAMPLE_PERIOD``).
        chunk: vehicles per kernel call (a multiple of ``layout.LANES``).
        progress: a progress bar on stderr (default: when stderr is a terminal).
        source: the name bad input is reported under (the CLI passes ``--vary``).
        wind: wind specs (``rotorlab.studies.wind``'s grammar, e.g.
            ``"dryden:intensity=1.0,drag=0.2"``) put into the scenario's disturbances; a
            Dryden stream without its own seed takes ``seed``.

    Returns:
        a :class:`~rotorlab.studies.runs.StudyResult`; its ``summary`` also records
        ``scenario``, ``n``, ``seed``, ``vary``, ``redesign``, ``sample_period_s`` and
        ``wind``.

    Bad input (an unknown key, a malformed distribution, min above max, a negative sigma,
    a range or a draw outside what the vehicle allows, ``n < 1``) raises ``ConfigError``
    before any vehicle flies.
    """
    src = "montecarlo"
    sc = sampled(scenario_of(scenario, src), sample_period)
    n = V.integer(src, "n", n)
    if n < 1:
        raise ConfigError(src, "n", f"must be at least 1, got {n}")
    seed = V.integer(src, "seed", seed, nonneg=True)
    winds = [wind] if isinstance(wind, str) else list(wind)
    if winds:
        sc = with_wind(sc, winds, seed=seed)
    chunk = fitted_chunk(sc, check_chunk(src, chunk))
    V.instance(src, "vary", vary, Mapping, "a mapping of parameter names to distributions")
    if not vary:
        raise ConfigError(source, "vary", "give at least one parameter to vary, e.g. "
                          "mass=normal:rel:0.05")
    dists = {k: parse(source, k, d) for k, d in vary.items()}
    P = draw(source, sc.params, n, np.random.default_rng(seed), dists)
    check_all(source, sc, P)
    metrics = fly_local(sc, P, bool(redesign), chunk, f"{sc.name} montecarlo", progress)
    varied = tuple(dists)
    table = build_table(P, varied, metrics)
    summary: dict[str, Any] = {
        "study": "montecarlo", "scenario": sc.name, "n": n, "seed": seed,
        "vary": {k: str(d) for k, d in dists.items()}, "redesign": bool(redesign),
        "sample_period_s": sc.sample_period, "duration_s": sc.duration, "wind": winds,
        **summarize(table, varied)}
    return StudyResult(table, summary, varied, sc)
