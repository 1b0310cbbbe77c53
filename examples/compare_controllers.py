"""Several controllers on the same vehicle, reference and disturbance, one metrics table.

Paper 2's tilt-rotor (with I_zz = 0.0571 kg m^2: with the printed 0.571 the sliding-mode
controller's yaw demand saturates the rotors and it loses the vehicle) flies from rest to (2, 1, -3) m (world NED: 3 m up) with yaw 30 deg,
and is hit by a 2 N lateral gust (world y) from t = 3 s to 3.5 s, under

* paper 2's LQR (compiled),
* paper 1's backstepping sliding-mode control in position mode, with the tilts held at 0
  (compiled; the gains of the smc-waypoint scenario, boundary layer 0.05),
* a PD law of your own asking for a body wrench (Python, ``own_controller.py``).

Metrics are those of ``metrics.json`` (``rotorlab.analysis.metrics``): 2 % settling time
of x (s), the largest overshoot of x, y and z (%), the final position error (m) and the
largest deviation while the gust pushes (m).

    python examples/compare_controllers.py [--short]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

import rotorlab as rl
from rotorlab.analysis.metrics import compute_metrics

sys.path.insert(0, str(Path(__file__).resolve().parent))   # the example beside this one
from own_controller import PDWrench  # noqa: E402


def main(short: bool = False) -> dict[str, Any]:
    vehicle = rl.load_preset("paper2-izz0571")
    target = rl.Setpoint(position=(2.0, 1.0, -3.0), attitude=(0.0, 0.0, np.radians(30.0)))
    gust = rl.ScheduledWrench(force=(0.0, 2.0, 0.0), t_start=3.0, t_end=3.5)   # N, world
    smc = replace(rl.load_scenario("smc-waypoint").controller, boundary_layer=0.05)
    controllers = {"lqr": rl.LQRConfig(), "smc": smc, "own PD": PDWrench(vehicle)}
    duration = 5.0 if short else 10.0
    rows = {}
    for name, ctrl in controllers.items():
        res = rl.simulate(vehicle, ctrl, target, duration=duration, control_rate=500.0,
                          disturbances=[gust])
        m = compute_metrics(res)
        during = (res.t >= 3.0) & (res.t <= 4.5)
        dev = np.linalg.norm(res.position[during] - target.position, axis=1).max()
        rows[name] = {
            "status": res.status.label,
            "settling_x_s": m["x"]["settling_time_s"],
            "overshoot_pct": max(m[a]["overshoot_pct"] or 0.0 for a in ("x", "y", "z")),
            "final_error_m": float(np.linalg.norm(res.position[-1] - target.position)),
            "gust_deviation_m": float(dev),
        }
    print("| controller | status | settling x (s) | overshoot (%) | final error (m) | "
          "deviation in gust (m) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, r in rows.items():
        settle = "-" if r["settling_x_s"] is None else f"{r['settling_x_s']:.2f}"
        print(f"| {name} | {r['status']} | {settle} | {r['overshoot_pct']:.2f} | "
              f"{r['final_error_m']:.2e} | {r['gust_deviation_m']:.3f} |")
    return rows


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true")
    main(p.parse_args().short)
