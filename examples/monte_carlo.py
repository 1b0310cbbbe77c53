"""A Monte Carlo on the batch kernel: 1,000 tilt-rotors with mass and inertia drawn +-15 %
(uniform, seeded) fly paper 2's tilt-stabilize with the LQR designed for the nominal
vehicle; the success rate and percentiles of the final position error.

The LQR has no integral action, so a vehicle heavier or lighter than the nominal one
settles off the target by ``dm g / K_z`` (m), ``K_z = sqrt(q_z / r_z) = sqrt(81.7)`` N/m
the LQR's position gain (paper 2's weights): the error follows the mass error, as the
correlation shows.

    python examples/monte_carlo.py [--short] [--n N] [--seed S]
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import rotorlab as rl
from rotorlab import layout as L


def main(short: bool = False, n: int = 1000, seed: int = 0) -> dict[str, Any]:
    sc = rl.load_scenario("tilt-stabilize")
    if short:
        n = min(n, 200)
    params = rl.perturbed_params(sc, n, np.random.default_rng(seed), mass=0.15,
                                 inertia=0.15)
    batch = rl.simulate_batch(sc, params=params)
    table = batch.summary_table()
    ok = np.array([s is rl.Status.OK for s in table["status"]])
    err = table["final_position_error"]
    mass_ratio = params[:, L.P_MASS] / sc.params[L.P_MASS]
    p5, p50, p95 = np.percentile(err, [5, 50, 95])
    corr = float(np.corrcoef(np.abs(mass_ratio - 1.0), err)[0, 1])
    print(f"{n} vehicles, seed {seed}: {ok.mean():.1%} completed")
    print(f"final position error p5 / p50 / p95: {p5:.4f} / {p50:.4f} / {p95:.4f} m")
    print(f"correlation of the error with |mass / nominal - 1|: {corr:.4f}")
    return {"table": table, "params": params, "ok": ok, "error": err, "corr": corr,
            "percentiles": (p5, p50, p95)}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true")
    p.add_argument("--n", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    main(a.short, a.n, a.seed)
