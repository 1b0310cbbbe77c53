"""Parameter sweeps: every combination of a grid of vehicle parameter values, flown on the
batch kernel in chunks of vehicles, each chunk a task on a Dask cluster
(``dask.distributed``, the optional ``rotorlab[dask]`` extra).

A grid is ``KEY=START:STOP:N`` (``N`` values from ``START`` to ``STOP`` inclusive, evenly
spaced, in the key's unit: ``rotorlab.sim.uncertainty``'s names, SI, angles in rad); the
table's rows run over the Cartesian product of the grids, the first key slowest. Without a
scheduler address the sweep starts an in-process ``LocalCluster`` (one worker thread: the
kernel itself uses every core); with one it runs on that cluster. Each chunk is a whole
number of the kernel's groups of vehicles, and a vehicle's result does not depend on the
other vehicles of its batch, so the table equals the same grid flown as one local batch, bit
for bit. Without Dask installed, the sweep runs locally and says so (a ``RuntimeWarning``,
which the CLI prints as one line on stderr).
"""

from __future__ import annotations

import importlib.util
import logging
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import layout as L
from ..errors import ConfigError
from ..params import derive
from ..progress import progress_bar
from ..scenarios.objects import Scenario
from ..sim.uncertainty import index, unit, violations
from .runs import (DEFAULT_CHUNK, StudyResult, build_table, check_all, check_chunk, chunks,
                   concat, fitted_chunk, fly, fly_local, sampled, scenario_of, summarize)

CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler before giving up."""

NO_DASK = ("dask is not installed: the sweep runs in this process (pip install "
           "'rotorlab[dask]' for a cluster)")


def parse_grid(source: str, key: str, text: str) -> np.ndarray:
    """The values of ``START:STOP:N``: ``numpy.linspace(START, STOP, N)``; ``N`` a whole
    number of at least 1 (``N = 1``: ``START`` alone). ``ConfigError(source, key, ...)``
    otherwise."""
    parts = [p.strip() for p in str(text).split(":")]
    if len(parts) != 3:
        raise ConfigError(source, key, f"{text!r} is not START:STOP:N (e.g. 1.2:1.6:5)")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(source, key, f"START and STOP must be numbers, got {text!r}") \
            from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ConfigError(source, key, f"START and STOP must be finite, got {text!r}")
    try:
        count = int(parts[2])
    except ValueError:
        raise ConfigError(source, key, f"N must be a whole number, got {parts[2]!r}") \
            from None
    if count < 1:
        raise ConfigError(source, key, f"N must be at least 1, got {count}")
    return np.linspace(start, stop, count)


def grid_params(source: str, P0: np.ndarray,
                grid: Mapping[str, str | Sequence[float]]) -> tuple[np.ndarray,
                                                                     dict[str, np.ndarray]]:
    """``(P, values)``: the packed parameters of every combination of the grid (rows over
    the Cartesian product, the first key slowest; derived slots recomputed) and each key's
    values. A key that cannot vary, a bad grid or a value the vehicle does not allow is a
    ``ConfigError`` naming the key."""
    if not isinstance(grid, Mapping) or not grid:
        raise ConfigError(source, "grid", "give at least one KEY=START:STOP:N")
    values: dict[str, np.ndarray] = {}
    for k, g in grid.items():
        index(source, k)
        v = parse_grid(source, k, g) if isinstance(g, str) else np.asarray(g, dtype=float)
        if v.ndim != 1 or not len(v):
            raise ConfigError(source, k, "give START:STOP:N or a non-empty list of values")
        bad, what = violations(k, v)
        if bad.any():
            raise ConfigError(source, k, f"the grid reaches {v[np.argmax(bad)]:g} "
                              f"{unit(k)}; the value must be {what}")
        values[k] = v
    mesh = np.meshgrid(*values.values(), indexing="ij")
    P = np.tile(np.asarray(P0, dtype=np.float64), (mesh[0].size, 1))
    for k, m in zip(values, mesh):
        P[:, L.PARAM_NAMES.index(k)] = m.ravel()
    return derive(P), values


def _client(scheduler: str | None, timeout: float) -> tuple[Any, Any]:
    """``(client, cluster)``: a client of the scheduler at ``scheduler``, or of a new
    in-process ``LocalCluster`` (``cluster``: to close afterwards; ``None`` otherwise)."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        # its workers' logs would print a task's error as a traceback: the error itself
        # comes back as the task's exception
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                               dashboard_address=None, silence_logs=logging.CRITICAL)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=timeout), None
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise ConfigError("--scheduler", scheduler, f"cannot reach the Dask scheduler: "
                          f"{type(e).__name__}: {e}") from None


def fly_dask(client: Any, sc: Scenario, P: np.ndarray, redesign: bool, chunk: int,
             desc: str, progress: bool | None) -> dict[str, np.ndarray]:
    """Fly every row of ``P`` on the cluster of ``client``, one task per chunk of
    ``chunk`` vehicles; the chunks' tables in order."""
    from distributed import as_completed

    sc_f = client.scatter(sc, broadcast=True)
    spans = chunks(len(P), chunk)
    futures = [client.submit(fly, sc_f, P[a:b], redesign, a, pure=False) for a, b in spans]
    where = {f.key: i for i, f in enumerate(futures)}
    parts: list[Any] = [None] * len(futures)
    done = 0
    with progress_bar(len(P), desc, "vehicle", progress) as show:
        for f in as_completed(futures):
            i = where[f.key]
            parts[i] = f.result()
            done += spans[i][1] - spans[i][0]
            if show is not None:
                show(done)
    return concat(parts)


def sweep(scenario: Scenario | str, grid: Mapping[str, str | Sequence[float]], *,
          scheduler: str | None = None, client: Any = None, redesign: bool = False,
          sample_period: float | None = None, chunk: int = DEFAULT_CHUNK,
          progress: bool | None = None, source: str = "sweep",
          connect_timeout: float = CONNECT_TIMEOUT) -> StudyResult:
    """Fly every combination of the grid's parameter values.

    Args:
        scenario: a ``Scenario`` or a built-in scenario's name or file.
        grid: ``{key: "START:STOP:N" or values}``, e.g. ``{"mass": "1.2:1.6:5",
            "izz": [0.05, 0.1]}``, in the key's unit.
        scheduler: address of a Dask scheduler (``tcp://host:8786``); default: an
            in-process ``LocalCluster``.
        client: a ``distributed.Client`` to use instead (not closed here).
        redesign, sample_period, chunk, progress: as :func:`~rotorlab.studies.montecarlo`
            takes them; ``chunk`` vehicles make one task.
        source: the name bad input is reported under (the CLI passes ``--grid``).
        connect_timeout: s to wait for ``scheduler``.

    Returns a :class:`~rotorlab.studies.runs.StudyResult` whose ``grid`` holds each key's
    values; without Dask it runs locally and warns (``RuntimeWarning``). A scheduler that
    cannot be reached is a ``ConfigError("--scheduler", ADDRESS, ...)``, raised before any
    vehicle flies.
    """
    src = "sweep"
    sc = sampled(scenario_of(scenario, src), sample_period)
    chunk = fitted_chunk(sc, check_chunk(src, chunk))
    P, values = grid_params(source, sc.params, grid)
    check_all(source, sc, P)
    desc = f"{sc.name} sweep"
    if client is not None:
        metrics = fly_dask(client, sc, P, bool(redesign), chunk, desc, progress)
        where = "the given Dask client"
    elif importlib.util.find_spec("distributed") is None:
        if scheduler is not None:
            raise ConfigError("--scheduler", scheduler, "needs dask: pip install "
                              "'rotorlab[dask]'")
        warnings.warn(NO_DASK, RuntimeWarning, stacklevel=2)
        metrics = fly_local(sc, P, bool(redesign), chunk, desc, progress)
        where = "local"
    else:
        own, cluster = _client(scheduler, connect_timeout)
        try:
            metrics = fly_dask(own, sc, P, bool(redesign), chunk, desc, progress)
        finally:
            own.close()
            if cluster is not None:
                cluster.close()
        where = scheduler or "an in-process LocalCluster"
    varied = tuple(values)
    table = build_table(P, varied, metrics)
    summary: dict[str, Any] = {
        "study": "sweep", "scenario": sc.name,
        "grid": {k: v.tolist() for k, v in values.items()}, "redesign": bool(redesign),
        "sample_period_s": sc.sample_period, "duration_s": sc.duration, "ran_on": where,
        **summarize(table, varied)}
    return StudyResult(table, summary, varied, sc, grid=values)
