"""Writing a run's files: ``trajectory.csv``, ``metrics.json``, ``scenario.toml``, figures."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from ..scenarios.scenario import resolved_tables, to_toml
from .metrics import compute_metrics


def write_outputs(result: Any, out_dir: str, plots: bool = True) -> list[str]:
    """Write every output file of ``result`` into ``out_dir`` (created); returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    names, table = result.columns()
    csv_path = os.path.join(out_dir, "trajectory.csv")
    np.savetxt(csv_path, table, delimiter=",", header=",".join(names), comments="",
               fmt="%.10g")
    metrics = compute_metrics(result)
    metrics_path = os.path.join(out_dir, "metrics.json")
    with open(metrics_path, "w") as f:
        json.dump(_finite(metrics), f, indent=2, allow_nan=False, default=_json_default)
        f.write("\n")
    toml_path = os.path.join(out_dir, "scenario.toml")
    with open(toml_path, "w") as f:
        f.write("# The fully resolved scenario of this run: `rotorlab run scenario.toml` "
                "repeats it.\n")
        f.write(to_toml(resolved_tables(result.scenario)) + "\n")
    paths = [csv_path, metrics_path, toml_path]
    if plots and len(result.t) > 1:
        from .plots import write_figures

        paths += write_figures(result, out_dir)
    return paths


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"cannot write {o!r} to JSON")


def _finite(o: Any) -> Any:
    """JSON has no NaN: a non-finite figure (a diverged run) is written as null."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_finite(v) for v in o]
    if isinstance(o, float) and not np.isfinite(o):
        return None
    return o
