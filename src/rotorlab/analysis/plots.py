"""Figures of a run: position, attitude, rotor speeds and tilt angles, 3D path, tracking
errors, allocation status. Like paper 2's figures 3-5: each quantity against time with its
reference dashed.

What a figure shows is declared once, by :func:`figures`, as :class:`Figure` objects (a
title, panels, and in each panel labelled series); each output renders them:
:func:`write_figures` as PNG (matplotlib's Agg backend), ``analysis.report`` as interactive
plots. Units are SI except angles, in degrees; positions in world NED, the 3D path with
altitude ``-z`` up (:func:`plot_axes`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import layout as L

PATH_LABELS = ("x north [m]", "y east [m]", "altitude -z [m]")
"""Axis labels of a 3D view of world NED positions (:func:`plot_axes`)."""


def plot_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World NED points ``(..., 3)`` (m) as the three coordinates a 3D view draws: north,
    east and altitude ``-z`` (``PATH_LABELS``)."""
    p = np.asarray(points)
    return p[..., 0], p[..., 1], -p[..., 2]


@dataclass
class Series:
    """One line: ``y`` against ``x`` (and ``z`` in a 3D figure), dashed for a reference."""

    label: str
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray | None = None
    dashed: bool = False


@dataclass
class Panel:
    """One set of axes of a figure."""

    ylabel: str
    series: list[Series] = field(default_factory=list)
    legend_columns: int = 1


@dataclass
class Figure:
    """A figure: ``name`` (its file's stem, ``position`` for ``position.png``), title,
    panels stacked with a shared x axis (one 3D panel when ``three_d``)."""

    name: str
    title: str
    panels: list[Panel]
    size: tuple[float, float] = (7.0, 6.0)
    xlabel: str = "t [s]"
    three_d: bool = False


def figures(result: Any, allocation: bool = False) -> list[Figure]:
    """The figures of ``result`` (a ``SimResult``): ``position``, ``attitude``, ``rotors``
    (rotor speeds, and tilts for a vehicle whose rotors tilt), ``path3d``, ``errors``, and
    with ``allocation`` also ``allocation`` (the allocation's flags over time) when the
    controller records them."""
    t = result.t
    pos = result.position
    eul = np.degrees(result.euler)
    ref = result.r
    name = result.scenario.name
    out = []

    def against_reference(values: np.ndarray, refs: np.ndarray, labels: tuple[str, ...],
                          unit: str, title: str, fname: str) -> None:
        panels = [Panel(f"{lab} [{unit}]", [Series(lab, t, values[:, j]),
                                            Series(lab + " ref", t, refs[:, j], dashed=True)])
                  for j, lab in enumerate(labels)]
        out.append(Figure(fname, f"{name}: {title}", panels))

    against_reference(pos, ref[:, L.R_POS0:L.R_POS0 + 3], ("x", "y", "z"), "m",
                      "position (NED)", "position")
    against_reference(eul, np.degrees(ref[:, L.R_ATT0:L.R_ATT0 + 3]), ("phi", "theta", "psi"),
                      "deg", "attitude (Euler ZYX)", "attitude")

    tilting = result.scenario.vehicle.tilt_max > 0.0
    panels = [Panel("rotor speed [rad/s]", [Series(f"n{i + 1}", t, result.x[:, L.ROTOR0 + i])
                                            for i in range(4)], legend_columns=4)]
    if tilting:
        panels.append(Panel("tilt [deg]", [Series(f"alpha{i + 1}", t,
                                                  np.degrees(result.x[:, L.TILT0 + i]))
                                           for i in range(4)], legend_columns=4))
    out.append(Figure("rotors", f"{name}: actuators", panels,
                      size=(7.0, 5.0 if tilting else 3.0)))

    path = Series("path", *plot_axes(pos))
    ref_path = Series("reference", *plot_axes(ref[:, L.R_POS0:L.R_POS0 + 3]), dashed=True)
    out.append(Figure("path3d", f"{name}: 3D path", [Panel(PATH_LABELS[2], [path, ref_path])],
                      size=(6.0, 5.0), xlabel=PATH_LABELS[0], three_d=True))

    perr = pos - ref[:, L.R_POS0:L.R_POS0 + 3]
    aerr = eul - np.degrees(ref[:, L.R_ATT0:L.R_ATT0 + 3])
    aerr[:, 2] = (aerr[:, 2] + 180.0) % 360.0 - 180.0
    out.append(Figure("errors", f"{name}: tracking errors", [
        Panel("position error [m]", [Series(f"e_{lab}", t, perr[:, j])
                                     for j, lab in enumerate(("x", "y", "z"))], 3),
        Panel("attitude error [deg]", [Series(f"e_{lab}", t, aerr[:, j])
                                       for j, lab in enumerate(("phi", "theta", "psi"))], 3),
    ], size=(7.0, 5.0)))

    if allocation and "alloc_flags" in result.aux_names:
        from ..control.allocation import FLAG_NAMES

        bits = result.diagnostic("alloc_flags").astype(np.int64)
        series = [Series(flag, t, i + 0.8 * ((bits & bit) != 0))
                  for i, (bit, flag) in enumerate(FLAG_NAMES.items())]
        out.append(Figure("allocation", f"{name}: allocation status", [
            Panel("flag (raised: active)", series, legend_columns=len(series))],
            size=(7.0, 3.0)))
    return out


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(result: Any, out_dir: str) -> list[str]:
    """Write the figures of ``result`` (:func:`figures`) into ``out_dir`` as PNG; returns
    their paths."""
    plt = _plt()
    paths = []
    for spec in figures(result):
        if spec.three_d:
            fig = plt.figure(figsize=spec.size)
            ax = fig.add_subplot(projection="3d")
            for s in spec.panels[0].series:
                ax.plot(s.x, s.y, s.z, "--" if s.dashed else "-", label=s.label)
            ax.set_xlabel(PATH_LABELS[0])
            ax.set_ylabel(PATH_LABELS[1])
            ax.set_zlabel(PATH_LABELS[2])
            ax.legend(loc="upper right", fontsize=8)
            axs = [ax]
        else:
            fig, grid = plt.subplots(len(spec.panels), 1, figsize=spec.size, sharex=True,
                                     squeeze=False)
            axs = list(grid[:, 0])
            for ax, panel in zip(axs, spec.panels):
                for s in panel.series:
                    ax.plot(s.x, s.y, "--" if s.dashed else "-", label=s.label)
                ax.set_ylabel(panel.ylabel)
                ax.legend(loc="upper right", fontsize=8, ncol=panel.legend_columns)
                ax.grid(True, alpha=0.3)
            axs[-1].set_xlabel(spec.xlabel)
        axs[0].set_title(spec.title)
        path = os.path.join(out_dir, spec.name + ".png")
        # fixed margins: tight_layout measures every label with an extra draw (a third of
        # the plotting time); these fit the labels and titles written here
        fig.subplots_adjust(left=0.13, right=0.97, bottom=0.09, top=0.93, hspace=0.18)
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths
