"""Figures of a run (PNG, matplotlib's Agg backend): position, attitude, rotor speeds and
tilt angles, 3D path, tracking errors. Like paper 2's figures 3-5: each quantity against
time with its reference dashed."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from .. import layout as L


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(result: Any, out_dir: str) -> list[str]:
    """Write the figures of ``result`` into ``out_dir``; returns their paths."""
    plt = _plt()
    t = result.t
    pos = result.position
    eul = np.degrees(result.euler)
    ref = result.r
    name = result.scenario.name
    paths = []

    def save(fig: Any, fname: str) -> None:
        path = os.path.join(out_dir, fname)
        # fixed margins: tight_layout measures every label with an extra draw (a third of
        # the plotting time); these fit the labels and titles written here
        fig.subplots_adjust(left=0.13, right=0.97, bottom=0.09, top=0.93, hspace=0.18)
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)

    def against_reference(values: np.ndarray, refs: np.ndarray, labels: tuple[str, ...],
                          unit: str, title: str, fname: str) -> None:
        fig, axs = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
        for j, lab in enumerate(labels):
            axs[j].plot(t, values[:, j], label=lab)
            axs[j].plot(t, refs[:, j], "--", label=lab + " ref")
            axs[j].set_ylabel(f"{lab} [{unit}]")
            axs[j].legend(loc="upper right", fontsize=8)
            axs[j].grid(True, alpha=0.3)
        axs[0].set_title(f"{name}: {title}")
        axs[-1].set_xlabel("t [s]")
        save(fig, fname)

    against_reference(pos, ref[:, L.R_POS0:L.R_POS0 + 3], ("x", "y", "z"), "m",
                      "position (NED)", "position.png")
    against_reference(eul, np.degrees(ref[:, L.R_ATT0:L.R_ATT0 + 3]), ("phi", "theta", "psi"),
                      "deg", "attitude (Euler ZYX)", "attitude.png")

    tilting = result.scenario.vehicle.tilt_max > 0.0
    fig, axs = plt.subplots(2 if tilting else 1, 1, figsize=(7, 5 if tilting else 3),
                            sharex=True, squeeze=False)
    for i in range(4):
        axs[0, 0].plot(t, result.x[:, L.ROTOR0 + i], label=f"n{i + 1}")
    axs[0, 0].set_ylabel("rotor speed [rad/s]")
    axs[0, 0].legend(loc="upper right", fontsize=8, ncol=4)
    axs[0, 0].grid(True, alpha=0.3)
    axs[0, 0].set_title(f"{name}: actuators")
    if tilting:
        for i in range(4):
            axs[1, 0].plot(t, np.degrees(result.x[:, L.TILT0 + i]), label=f"alpha{i + 1}")
        axs[1, 0].set_ylabel("tilt [deg]")
        axs[1, 0].legend(loc="upper right", fontsize=8, ncol=4)
        axs[1, 0].grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel("t [s]")
    save(fig, "rotors.png")

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(pos[:, 0], pos[:, 1], -pos[:, 2], label="path")
    ax.plot(ref[:, L.R_POS0], ref[:, L.R_POS0 + 1], -ref[:, L.R_POS0 + 2], "--",
            label="reference")
    ax.set_xlabel("x north [m]")
    ax.set_ylabel("y east [m]")
    ax.set_zlabel("altitude -z [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{name}: 3D path")
    save(fig, "path3d.png")

    fig, axs = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    perr = pos - ref[:, L.R_POS0:L.R_POS0 + 3]
    aerr = eul - np.degrees(ref[:, L.R_ATT0:L.R_ATT0 + 3])
    aerr[:, 2] = (aerr[:, 2] + 180.0) % 360.0 - 180.0
    for j, lab in enumerate(("x", "y", "z")):
        axs[0].plot(t, perr[:, j], label=f"e_{lab}")
    axs[0].set_ylabel("position error [m]")
    for j, lab in enumerate(("phi", "theta", "psi")):
        axs[1].plot(t, aerr[:, j], label=f"e_{lab}")
    axs[1].set_ylabel("attitude error [deg]")
    for a in axs:
        a.legend(loc="upper right", fontsize=8, ncol=3)
        a.grid(True, alpha=0.3)
    axs[0].set_title(f"{name}: tracking errors")
    axs[-1].set_xlabel("t [s]")
    save(fig, "errors.png")
    return paths
