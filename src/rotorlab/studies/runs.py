"""What Monte Carlo and sweeps share: flying a set of vehicles (packed parameter rows) on the
batch kernel, chunk by chunk, and the per-vehicle metrics table, its summary and its files.

Every vehicle flies the scenario with its own plant parameters; its controller is the one
designed for the scenario's nominal vehicle unless ``redesign`` (then each vehicle's own).
Settling time, overshoot and the time saturated need trajectories: each chunk is flown with
``record="full"`` at the study's ``sample_period`` (the scenario's ``output.sample_period``
set to it, which also sets how often the running summary samples), its metrics computed
and its recordings dropped, so memory stays bounded by one chunk. Figures that are taken at
the samples (settling time, peaks, time saturated) have that resolution.

World frame NED, body frame FRD, Euler ZYX, SI units (angles in rad unless a column says
``_deg``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .. import layout as L
from ..analysis.metrics import AXES
from ..errors import ConfigError
from ..frames import euler_to_quat
from ..progress import progress_bar
from ..scenarios.objects import Scenario
from ..scenarios.scenario import load_scenario
from ..sim.batch import check_vehicles, simulate_batch
from ..sim.results import BatchResult, Status, _STATUS_CODES
from ..sim.uncertainty import unit

DEFAULT_SAMPLE_PERIOD = 0.01
"""Seconds between the recorded samples the metrics are computed from (the settling
time's resolution)."""

DEFAULT_CHUNK = 256
"""Vehicles flown per kernel call (a Dask task with ``sweep``): a whole number of the
kernel's groups (``layout.LANES``); one chunk of a 10 s run at 0.01 s holds about 120 MB
of recordings (a longer run flies smaller chunks: :func:`fitted_chunk`)."""

METRICS: dict[str, tuple[str, str]] = {
    "status": ("-", "how the run ended: 0 ok, 1 nonfinite, 2 rotor_overspeed, 3 flip, "
                    "4 diverged, 5 crashed (rotorlab.Status)"),
    "simulated_s": ("s", "time flown (less than the duration when the run failed)"),
    **{f"{a}_settling_time_s": ("s", f"settling time of {a} (worst of its steps; NaN: "
                                     "never settles or no step)") for a in AXES},
    **{f"{a}_overshoot_pct": ("%", f"overshoot of {a} in % of its step (worst step)")
       for a in AXES},
    "position_error_max_m": ("m", "largest position error (Euclidean, world NED)"),
    "attitude_error_max_rad": ("rad", "largest attitude error angle (of R_ref^T R)"),
    "final_position_error_m": ("m", "position error at the last step"),
    "final_attitude_error_rad": ("rad", "attitude error angle at the last step"),
    "position_rmse_m": ("m", "RMS position error over the samples"),
    "attitude_rmse_rad": ("rad", "RMS attitude error angle over the samples"),
    "peak_rotor_speed_rad_s": ("rad/s", "largest rotor speed of the four"),
    "peak_tilt_deg": ("deg", "largest |tilt angle| of the four"),
    "time_saturated_s": ("s", "samples at which the last allocation clipped (any flag: "
                              "rotor_limit, tilt_limit, rotor_floor, no_thrust) times the "
                              "sample period; NaN for a controller without alloc_flags"),
    "saturated": ("-", "1 if any controller update's allocation clipped, else 0 (every "
                       "update, not only the samples)"),
}
"""Per-vehicle metric columns: ``name: (unit, meaning)``."""


def scenario_of(scenario: Scenario | str, source: str) -> Scenario:
    """A ``Scenario`` (a built-in name or a file path is loaded)."""
    if isinstance(scenario, str):
        return load_scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise ConfigError(source, "scenario", f"must be a Scenario or a scenario's name, got "
                          f"{type(scenario).__name__}")
    return scenario


def sampled(sc: Scenario, sample_period: float | None) -> Scenario:
    """The scenario with its recording (and summary) period set to ``sample_period`` s
    (``None``: :data:`DEFAULT_SAMPLE_PERIOD`, or the scenario's own when that is coarser, or
    when it does not divide the duration); a bad one is ``ConfigError``."""
    if sample_period is None:
        sample_period = max(DEFAULT_SAMPLE_PERIOD, sc.sample_period)
        k = max(1, round(sample_period / sc.dt))
        if round(sc.duration / sc.dt) % k:
            return sc
        sample_period = k * sc.dt
    return sc.with_values(**{"output.sample_period": float(sample_period)})


def _attitude_error(final_state: np.ndarray, final_reference: np.ndarray) -> np.ndarray:
    """Angle of ``R_ref^T R`` per vehicle, rad: ``2 atan2(|e_v|, |e_w|)`` of
    ``q_ref^* (x) q`` (as the kernel's running summary measures it)."""
    q = final_state[:, L.QW:L.QZ + 1]
    eul = final_reference[:, L.R_ATT0:L.R_ATT0 + 3]
    out = np.full(len(q), np.nan)
    for b in range(len(q)):
        if not (np.all(np.isfinite(q[b])) and np.all(np.isfinite(eul[b]))):
            continue
        r = euler_to_quat(float(eul[b, 0]), float(eul[b, 1]), float(eul[b, 2]))
        w = r[0] * q[b, 0] + r[1:] @ q[b, 1:]
        v = r[0] * q[b, 1:] - q[b, 0] * r[1:] - np.cross(r[1:], q[b, 1:])
        out[b] = 2.0 * math.atan2(float(np.linalg.norm(v)), abs(float(w)))
    return out


def vehicle_metrics(sc: Scenario, res: BatchResult) -> dict[str, np.ndarray]:
    """The :data:`METRICS` columns of a batch flown with ``record="full"`` at the
    scenario's sample period, one ``(B,)`` float array each."""
    st = res.summary_table(sc.settle_band)
    sm = res.summary
    none = sm[:, L.S_SAMPLES] <= 0
    cols: dict[str, np.ndarray] = {
        "status": res.status.astype(np.float64),
        "simulated_s": res.steps * sc.dt,
    }
    for a in AXES:
        cols[f"{a}_settling_time_s"] = st[f"{a}_settling_time_s"]
    for a in AXES:
        cols[f"{a}_overshoot_pct"] = st[f"{a}_overshoot_pct"]
    cols["position_error_max_m"] = res.position_error_max
    cols["attitude_error_max_rad"] = np.where(none | np.isnan(sm[:, L.S_ATT_SQ]), np.nan,
                                              sm[:, L.S_ATT_MAX])
    cols["final_position_error_m"] = res.final_position_error
    cols["final_attitude_error_rad"] = _attitude_error(res.final_state, res.final_reference)
    cols["position_rmse_m"] = res.position_rmse
    cols["attitude_rmse_rad"] = res.attitude_rmse
    cols["peak_rotor_speed_rad_s"] = np.where(none, np.nan, sm[:, L.S_ROTOR_MAX])
    cols["peak_tilt_deg"] = np.where(none, np.nan, np.degrees(sm[:, L.S_TILT_MAX]))
    if "alloc_flags" in res.aux_names:
        flags = res.diagnostic("alloc_flags")
        hit = np.nan_to_num(flags, nan=0.0) != 0.0
        cols["time_saturated_s"] = hit.sum(axis=1) * sc.sample_period
    else:
        cols["time_saturated_s"] = np.full(len(res.status), np.nan)
    cols["saturated"] = (sm[:, L.S_FLAGS] != 0.0).astype(np.float64)
    assert tuple(cols) == tuple(METRICS)
    return cols


def check_all(source: str, sc: Scenario, P: np.ndarray) -> None:
    """Every vehicle of ``P`` can fly the scenario (``sim.batch.check_vehicles``: its
    parameters valid, the scenario's initial state within its own limits), checked here
    before any chunk flies, so that bad input is one ``ConfigError(source, ...)`` naming
    the vehicle's row, not an error inside a chunk or on a worker."""
    try:
        check_vehicles(np.tile(sc.x0, (len(P), 1)), P)
    except ConfigError as e:
        raise ConfigError(source, e.key, f"{e.problem} (row: the vehicle's number in the "
                          "table; x0: the scenario's initial state)") from None


def fly(sc: Scenario, params: np.ndarray, redesign: bool,
        first: int = 0) -> dict[str, np.ndarray]:
    """Fly the vehicles of ``params`` (``(B, NP)``), vehicles ``first ..`` of the study, as
    one batch; their metric columns. (The task a Dask worker runs for one chunk.)"""
    res = simulate_batch(sc, params=params, redesign=redesign, record="full", progress=False,
                         first_vehicle=first)
    return vehicle_metrics(sc, res)


def concat(parts: Sequence[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The columns of several chunks' tables, in order."""
    return {k: np.concatenate([p[k] for p in parts]) for k in METRICS}


def chunks(n: int, chunk: int) -> list[tuple[int, int]]:
    """``[a, b)`` ranges of ``chunk`` vehicles covering ``0 .. n``."""
    return [(a, min(a + chunk, n)) for a in range(0, n, chunk)]


def check_chunk(source: str, chunk: Any) -> int:
    """A chunk size: a positive whole number of the kernel's groups (``layout.LANES``)."""
    from .. import validation as V

    c = V.integer(source, "chunk", chunk)
    if c < 1 or c % L.LANES:
        raise ConfigError(source, "chunk", f"must be a positive multiple of {L.LANES} "
                          f"(the kernel's group of vehicles), got {c}")
    return c


CHUNK_MEMORY = 256e6
"""Bytes of recordings one chunk may hold: a long scenario flies smaller chunks."""


def fitted_chunk(sc: Scenario, chunk: int) -> int:
    """``chunk``, made smaller (a multiple of ``layout.LANES``, at least one group) when its
    recordings at the scenario's sample period would pass :data:`CHUNK_MEMORY`."""
    per_vehicle = (sc.n_steps // sc.sample_every + 2) * (L.NX + L.NU + L.NR + L.NREC_AUX) * 8
    fit = int(CHUNK_MEMORY // per_vehicle) // L.LANES * L.LANES
    return max(L.LANES, min(chunk, fit))


def fly_local(sc: Scenario, P: np.ndarray, redesign: bool, chunk: int, desc: str,
              progress: bool | None) -> dict[str, np.ndarray]:
    """Fly every row of ``P`` in this process, ``chunk`` vehicles per kernel call, with a
    progress bar of vehicles (``rotorlab.progress``)."""
    parts = []
    with progress_bar(len(P), desc, "vehicle", progress) as show:
        for a, b in chunks(len(P), chunk):
            parts.append(fly(sc, P[a:b], redesign, a))
            if show is not None:
                show(b)
    return concat(parts)


def _percentiles(v: np.ndarray) -> dict[str, Any]:
    v = v[np.isfinite(v)]
    if not len(v):
        return {"n": 0, "p5": None, "p50": None, "p95": None, "mean": None}
    p5, p50, p95 = np.percentile(v, [5.0, 50.0, 95.0])
    return {"n": int(len(v)), "p5": float(p5), "p50": float(p50), "p95": float(p95),
            "mean": float(np.mean(v))}


def summarize(table: Mapping[str, np.ndarray], varied: Sequence[str]) -> dict[str, Any]:
    """``summary.json``: the success rate (fraction of vehicles whose status is ok), the
    count of each status, and p5/p50/p95 and mean of each metric over the vehicles that
    completed (finite values only; ``n``: how many) and of each varied parameter over all
    vehicles."""
    status = np.asarray(table["status"])
    ok = status == 0
    n = len(status)
    counts = {s.label: int(np.sum(status == code)) for code, s in _STATUS_CODES.items()}
    return {
        "vehicles": n,
        "success_rate": float(np.mean(ok)) if n else None,
        "status_counts": {k: v for k, v in counts.items() if v},
        "metrics": {k: {"unit": METRICS[k][0], **_percentiles(np.asarray(table[k])[ok])}
                    for k in METRICS if k != "status"},
        "parameters": {k: {"unit": unit(k), **_percentiles(np.asarray(table[k]))}
                       for k in varied},
    }


@dataclass
class StudyResult:
    """A Monte Carlo or a sweep: one row per vehicle.

    Attributes:
        table: ``vehicle`` (index), the varied parameters (``rotorlab.sim.uncertainty``'s
            names and units) and the :data:`METRICS` columns, one ``(B,)`` float64 array
            each.
        summary: what ``summary.json`` holds (:func:`summarize`, plus the study's inputs).
        varied: names of the varied parameters, in the table's order.
        scenario: the scenario flown (at the study's sample period).
        grid: for a sweep, each key's grid values (the table's rows run over their
            Cartesian product, the first key slowest); empty for a Monte Carlo.
    """

    table: dict[str, np.ndarray]
    summary: dict[str, Any]
    varied: tuple[str, ...]
    scenario: Scenario = field(repr=False)
    grid: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        """``(B,)`` True where the vehicle's run completed."""
        return self.table["status"] == 0

    def statuses(self) -> list[Status]:
        """:class:`~rotorlab.Status` of each vehicle."""
        return [_STATUS_CODES[int(s)] for s in self.table["status"]]

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names and the ``(B, columns)`` table written to ``vehicles.csv``."""
        names = list(self.table)
        return names, np.column_stack([self.table[k] for k in names])

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` indexed by ``vehicle``; needs the optional
        ``pandas`` extra."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("to_pandas needs pandas: pip install 'rotorlab[pandas]'") from e
        cols = dict(self.table)
        index = pd.Index(cols.pop("vehicle").astype(np.int64), name="vehicle")
        return pd.DataFrame(cols, index=index)

    def write(self, out_dir: str, plots: bool = True) -> list[str]:
        """Write ``vehicles.csv`` (and ``vehicles.parquet`` when pyarrow is installed),
        ``summary.json`` and, with ``plots``, the figures (``studies.plots``) into
        ``out_dir``, replacing its previous set as a whole
        (``analysis.output.write_folder``); returns the paths."""
        from ..analysis.output import write_folder

        return write_folder(out_dir, lambda tmp: self._write_files(tmp, plots))

    def _write_files(self, folder: str, plots: bool) -> list[str]:
        import importlib.util

        from ..analysis.formats import write_table
        from ..analysis.output import _finite, _json_default

        names, table = self.columns()
        paths = [write_table(names, table, os.path.join(folder, "vehicles"), "csv")]
        if importlib.util.find_spec("pyarrow") is not None:
            paths.append(write_table(names, table, os.path.join(folder, "vehicles"),
                                     "parquet"))
        path = os.path.join(folder, "summary.json")
        with open(path, "w", encoding="utf-8") as f:
            json.dump(_finite(self.summary), f, indent=2, allow_nan=False,
                      default=_json_default)
            f.write("\n")
        paths.append(path)
        if plots and len(self.table["vehicle"]):
            from .plots import write_study_figures

            paths += write_study_figures(self, folder)
        return paths


def build_table(P: np.ndarray, varied: Sequence[str],
                metrics: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``vehicle``, the varied parameters' columns of ``P`` and the metrics."""
    table: dict[str, np.ndarray] = {"vehicle": np.arange(len(P), dtype=np.float64)}
    for k in varied:
        table[k] = P[:, L.PARAM_NAMES.index(k)].copy()
    table.update(metrics)
    return table

