"""Your own controller in the loop: a Python callable ``(t, obs) -> command`` called at the
control rate while the compiled plant flies in between, beside the compiled LQR.

The controller is a PD law on the pose that asks for a body wrench (N, N m, body FRD); the
vehicle's own allocation (paper 2's pseudo-inverse) turns it into rotor speeds and tilts.
It keeps its own state (the number of calls here; a PID's integrator the same way) and
``reset()``, if it has one, is called before each run.

    python examples/own_controller.py [--short]
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import rotorlab as rl
from rotorlab.frames import quat_to_rotation


class PDWrench:
    """PD pose control of the tilt-rotor. Gains: position 4 1/s^2 and 3 1/s, attitude
    2 N m/rad and 0.8 N m s/rad. Frames: world NED for the force, body FRD for the wrench."""

    def __init__(self, vehicle: rl.VehicleParams) -> None:
        self.vehicle = vehicle
        self.calls = 0

    def reset(self) -> None:
        self.calls = 0

    def __call__(self, t: float, obs: rl.Observation) -> rl.Wrench:
        self.calls += 1
        v = self.vehicle
        e = obs.position - obs.reference.position
        de = obs.velocity - obs.reference.velocity
        f_world = v.mass * (-4.0 * e - 3.0 * de - np.array([0.0, 0.0, v.g]))
        R = quat_to_rotation(*obs.quaternion)            # body to world
        m_body = -2.0 * (obs.euler - obs.reference.euler) - 0.8 * obs.euler_rate
        return rl.Wrench(force=R.T @ f_world, moment=m_body)


def main(short: bool = False) -> dict[str, Any]:
    vehicle = rl.load_preset("paper2")
    target = rl.Setpoint(position=(1.0, -1.0, -2.0), attitude=tuple(np.radians([5, 0, 10])))
    duration = 4.0 if short else 8.0
    mine = PDWrench(vehicle)
    res_mine = rl.simulate(vehicle, mine, target, duration=duration, control_rate=200.0)
    res_lqr = rl.simulate(vehicle, rl.LQRConfig(), target, duration=duration,
                          control_rate=200.0)
    out = {}
    for name, res in (("own PD", res_mine), ("compiled LQR", res_lqr)):
        err = np.abs(res.position[-1] - target.position).max()
        out[name] = err
        print(f"{name:>12}: {res.status.label}, final position error {err:.2e} m")
    print(f"the PD controller was called {mine.calls} times (200 Hz x {duration} s)")
    return {"own": res_mine, "lqr": res_lqr, "errors": out, "calls": mine.calls}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true")
    main(p.parse_args().short)
