"""Figures of a Monte Carlo or a sweep (PNG, matplotlib's Agg backend):

* ``histograms.png``: one panel per metric, the histogram of its values over the vehicles
  that completed (the six axes' settling times share one panel, as do their overshoots);
* ``scatter_KEY.png`` for each varied parameter: the same panels against the parameter,
  completed vehicles as dots, failed ones (where the metric exists) as red crosses (not for
  a sweep over two parameters, whose heatmap shows the same);
* ``heatmap.png`` for a sweep over two parameters: the status, the worst axis's settling
  time and overshoot, and the metrics of ``_HEATMAP`` over the grid (failed vehicles left
  blank).

Metrics without a finite value are left out. Units as in ``studies.runs.METRICS``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..analysis.metrics import AXES
from ..analysis.plots import _plt
from ..sim.uncertainty import unit
from .runs import METRICS

_GROUPS = {"settling time [s]": [f"{a}_settling_time_s" for a in AXES],
           "overshoot [%]": [f"{a}_overshoot_pct" for a in AXES]}


_HEATMAP = ("position_error_max_m", "final_position_error_m", "final_attitude_error_rad",
            "peak_rotor_speed_rad_s", "peak_tilt_deg", "time_saturated_s")
"""The single metrics a heatmap shows (beside the status and the worst axis's settling
time and overshoot)."""


def _label(key: str) -> str:
    u = METRICS[key][0] if key in METRICS else unit(key)
    return f"{key} [{u}]" if u and u != "-" else key


def _panels(t: dict[str, np.ndarray]) -> list[tuple[str, list[str]]]:
    """``(label, metric columns)`` of each panel with a finite value."""
    grouped = {k for ks in _GROUPS.values() for k in ks}
    out = [(label, [k for k in ks if np.isfinite(t[k]).any()])
           for label, ks in _GROUPS.items()]
    out += [(_label(k), [k]) for k in METRICS
            if k not in grouped and k != "status" and np.isfinite(t[k]).any()]
    return [(label, ks) for label, ks in out if ks]


def _grid(plt: Any, count: int, width: float = 3.0) -> tuple[Any, list[Any]]:
    cols = min(4, max(count, 1))
    rows = max(1, math.ceil(count / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(width * cols, 2.5 * rows), squeeze=False)
    flat = list(axs.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return fig, flat[:count]


def _style(ax: Any, xlabel: str, ylabel: str = "") -> None:
    ax.set_xlabel(xlabel, fontsize=8)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.locator_params(nbins=4)


def _save(plt: Any, fig: Any, folder: str, name: str) -> str:
    path = os.path.join(folder, name + ".png")
    # fixed margins: tight_layout measures every label with extra draws
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.1, top=0.9, wspace=0.4,
                        hspace=0.7)
    fig.savefig(path, dpi=72)
    plt.close(fig)
    return path


def write_study_figures(study: Any, folder: str) -> list[str]:
    """Write the figures of ``study`` (a ``StudyResult``) into ``folder``; their paths."""
    plt = _plt()
    t = study.table
    ok = study.ok
    panels = _panels(t)
    title = f"{study.scenario.name}: {len(ok)} vehicles, {int(ok.sum())} completed"
    paths = []
    fig, axs = _grid(plt, len(panels))
    for ax, (label, ks) in zip(axs, panels):
        vals = [t[k][ok & np.isfinite(t[k])] for k in ks]
        ax.hist(vals, bins=25, histtype="step", label=[k.split("_")[0] for k in ks])
        if len(ks) > 1:
            ax.legend(fontsize=6, ncol=2)
        _style(ax, label, "vehicles")
    fig.suptitle(title, fontsize=10)
    paths.append(_save(plt, fig, folder, "histograms"))
    # a 2-D sweep's heatmap shows each metric against both keys: no scatter plots then
    for p in study.varied if len(study.grid) != 2 else ():
        fig, axs = _grid(plt, len(panels))
        for ax, (label, ks) in zip(axs, panels):
            for k in ks:
                ax.plot(t[p][ok], t[k][ok], ".", ms=2, label=k.split("_")[0])
            if (~ok).any():
                for k in ks:
                    ax.plot(t[p][~ok], t[k][~ok], "x", ms=3, color="tab:red")
            if len(ks) > 1:
                ax.legend(fontsize=6, ncol=2, markerscale=3)
            _style(ax, _label(p), label)
        fig.suptitle(f"{title}: against {p}", fontsize=10)
        paths.append(_save(plt, fig, folder, f"scatter_{p}"))
    if len(study.grid) == 2:
        (kx, vx), (ky, vy) = study.grid.items()
        maps = [("status (0: ok)", t["status"])]
        for label, ks in panels:
            if len(ks) == 1 and ks[0] not in _HEATMAP:
                continue
            with np.errstate(all="ignore"):
                worst = np.max(np.column_stack([t[k] for k in ks]), axis=1)
            maps.append((label if len(ks) == 1 else f"worst axis {label} (blank: none)",
                         np.where(ok, worst, np.nan)))
        fig, axs = _grid(plt, len(maps), width=3.4)
        for ax, (label, v) in zip(axs, maps):
            status = label.startswith("status")
            im = ax.pcolormesh(vy, vx, v.reshape(len(vx), len(vy)), shading="nearest",
                               cmap="Reds" if status else "viridis",
                               vmin=0.0 if status else None, vmax=5.0 if status else None)
            fig.colorbar(im, ax=ax).ax.tick_params(labelsize=7)
            ax.set_title(label, fontsize=8)
            _style(ax, _label(ky), _label(kx))
        fig.suptitle(title, fontsize=10)
        paths.append(_save(plt, fig, folder, "heatmap"))
    return paths
