"""Reading a run's output folder back: the :class:`~rotorlab.sim.results.SimResult` that
``rotorlab run`` (or ``SimResult.write``) wrote into it, for ``rotorlab animate`` and
``rotorlab report``.

A run's folder holds ``metrics.json``, ``scenario.toml`` and the trajectory in at least one
table format (``trajectory.csv``, ``.npz``, ``.mat`` or ``.parquet``;
``analysis.formats``). :func:`output_kind` tells what kind of output a folder holds, by the
files it holds: ``"run"``, ``"study"`` (``rotorlab montecarlo`` or ``sweep``:
``summary.json`` and ``vehicles.csv``) or ``"compare"`` (``comparison.csv`` and
``comparison.md``); each kind has its report builder (``analysis.report.BUILDERS``).

Every problem is a :class:`~rotorlab.errors.ConfigError` naming the folder (or the file),
the file or column at fault, and what is wrong.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from .. import layout as L
from ..errors import ConfigError
from .formats import FORMATS, read_table

KEY = "OUT_DIR"
"""The key blamed for a folder that is not a run's output (the commands' argument)."""

RUN_FILES = ("metrics.json", "scenario.toml")
"""Files every run's folder holds, besides its trajectory."""


def _bad(out_dir: str, key: str, problem: str) -> ConfigError:
    return ConfigError(str(out_dir), key, problem)


def check_run_dir(out_dir: str | os.PathLike) -> str:
    """``out_dir`` as a string if it is a folder holding a run's files, else a
    ``ConfigError`` naming the folder, the first missing file and what is wrong."""
    out_dir = os.fspath(out_dir)
    if not str(out_dir).strip():
        raise _bad(out_dir, KEY, "the folder's name is empty")
    if not os.path.exists(out_dir):
        raise _bad(out_dir, KEY, "no such folder")
    if not os.path.isdir(out_dir):
        raise _bad(out_dir, KEY, "is a file, not a run's output folder")
    for name in RUN_FILES:
        if not os.path.isfile(os.path.join(out_dir, name)):
            raise _bad(out_dir, name, "missing: not a run's output folder (rotorlab run "
                       "NAME --out DIR writes one)")
    if trajectory_path(out_dir) is None:
        raise _bad(out_dir, "trajectory.csv", "missing (nor trajectory." + ", .".join(
            FORMATS[1:]) + "): not a run's output folder")
    return out_dir


KIND_FILES = {"study": ("summary.json", "vehicles.csv"),
              "compare": ("comparison.csv", "comparison.md")}
"""The files that make a folder a study's or a comparison's output."""


def output_kind(out_dir: str | os.PathLike) -> str:
    """The kind of output ``out_dir`` holds: ``"run"`` (one simulated run), ``"study"`` or
    ``"compare"`` (:data:`KIND_FILES`). A folder of no known kind raises ``ConfigError``
    (as :func:`check_run_dir`: the first file a run's folder misses)."""
    d = os.fspath(out_dir)
    for kind, names in KIND_FILES.items():
        if str(d).strip() and all(os.path.isfile(os.path.join(d, n)) for n in names):
            return kind
    check_run_dir(out_dir)
    return "run"


def trajectory_path(out_dir: str) -> str | None:
    """The run's trajectory file, the first of ``FORMATS`` present (csv first)."""
    for fmt in FORMATS:
        p = os.path.join(out_dir, f"trajectory.{fmt}")
        if os.path.isfile(p):
            return p
    return None


def read_metrics(out_dir: str) -> dict[str, Any]:
    """``metrics.json`` of a run's folder as a dict (``ConfigError`` if unreadable)."""
    path = os.path.join(out_dir, "metrics.json")
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise _bad(path, "metrics.json", f"cannot read it: {e}") from None
    if not isinstance(data, dict):
        raise _bad(path, "metrics.json", "is not a JSON object")
    return data


def load_run(out_dir: str | os.PathLike) -> Any:
    """The :class:`~rotorlab.sim.results.SimResult` whose files are in ``out_dir``: its
    scenario from ``scenario.toml``, its recordings from the trajectory (SI units, world
    NED, body FRD, as written), its status from ``metrics.json``. The kernels' running
    summary is not in the files: ``summary`` is zeros.

    Raises ``ConfigError`` when the folder is not a run's output, a file is missing or
    unreadable, or the trajectory lacks a column."""
    from ..scenarios.scenario import load_scenario
    from ..sim.results import EULER_NAMES, SimResult, Status, aux_names_for

    out_dir = check_run_dir(out_dir)
    metrics = read_metrics(out_dir)
    scenario = load_scenario(os.path.join(out_dir, "scenario.toml"))
    path = trajectory_path(out_dir)
    assert path is not None
    try:
        names, table = read_table(path)
    except (OSError, ValueError, KeyError, ImportError) as e:
        raise _bad(path, os.path.basename(path), f"cannot read it: {e}") from None
    col = {n: j for j, n in enumerate(names)}
    aux_names = aux_names_for(scenario.controller_kind)

    def take(wanted: tuple[str, ...] | list[str]) -> np.ndarray:
        for n in wanted:
            if n not in col:
                raise _bad(path, n, "column missing: not a trajectory rotorlab wrote")
        return np.ascontiguousarray(table[:, [col[n] for n in wanted]])

    take(("t", *EULER_NAMES))
    if len(table) == 0:
        raise _bad(path, os.path.basename(path), "holds no sample")
    labels = {s.label: s for s in Status}
    status = labels.get(str(metrics.get("status", "ok")), Status.OK)
    return SimResult(t=table[:, col["t"]].copy(), x=take(L.STATE_NAMES),
                     u=take(L.COMMAND_NAMES), r=take(L.REFERENCE_NAMES),
                     aux=take(aux_names), status=status,
                     message=str(metrics.get("message", status.value)), scenario=scenario,
                     steps=int(round(float(table[-1, col["t"]]) / scenario.dt)),
                     summary=np.zeros(L.NSUM), aux_names=aux_names)
