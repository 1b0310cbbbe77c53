"""Run a built-in scenario from Python, plot it, and write its output folder.

Paper 2's tilt-stabilize: the tilt-rotor from rest to P = (3, 2, -4) m (world NED: 4 m up)
at attitude (10, 15, 20) deg under the paper's LQR. Frames: world NED, body FRD; SI units.

    python examples/run_and_plot.py [--short] [--out DIR]
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rotorlab as rl  # noqa: E402


def main(short: bool = False, out: str = "out/example-run") -> dict[str, Any]:
    sc = rl.load_scenario("tilt-stabilize")
    if short:
        sc = replace(sc, duration=3.0)
    res = rl.simulate(sc)
    print(f"{sc.name}: {res.status.label}, final position {np.round(res.position[-1], 4)} m")

    # the run's files first: writing them replaces the folder's previous run whole
    written = res.write(out, plots=False)       # trajectory.csv, metrics.json, scenario.toml

    fig, (ax_p, ax_a) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax_p.plot(res.t, res.position, label=["x", "y", "z"])
    ax_p.set_ylabel("position, m (NED)")
    ax_p.legend()
    ax_a.plot(res.t, np.degrees(res.euler), label=["roll", "pitch", "yaw"])
    ax_a.set_ylabel("attitude, deg")
    ax_a.set_xlabel("t, s")
    ax_a.legend()
    png = Path(out) / "my_plot.png"
    fig.savefig(png, dpi=80)
    plt.close(fig)
    print("wrote", png, *written)
    return {"result": res, "png": png, "written": written}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true", help="a 3 s run instead of 10 s")
    p.add_argument("--out", default="out/example-run")
    a = p.parse_args()
    main(a.short, a.out)
