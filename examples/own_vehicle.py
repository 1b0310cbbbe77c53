"""A vehicle of your own: a heavier, longer-armed tilt-rotor from paper 2's numbers, trimmed
at a tilted hover and flown there by the LQR designed for it.

A vehicle is a ``VehicleParams`` (SI units); ``rl.load_preset`` reads one from a preset file
(``rotorlab params paper2`` shows its keys), and ``dataclasses.replace`` changes any field,
checked on construction as a preset file is. Frames: world NED, body FRD.

    python examples/own_vehicle.py [--short]
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

import numpy as np

import rotorlab as rl
from rotorlab.geometry import layout_geometry


def main(short: bool = False) -> dict[str, Any]:
    base = rl.load_preset("paper2")
    arm = 0.30                                   # m
    mine = replace(base, name="my-tiltrotor", mass=1.6 * base.mass, ixx=1.5 * base.ixx,
                   iyy=1.5 * base.iyy, izz=1.5 * base.izz,
                   geometry=layout_geometry(base.layout, arm), source="examples/own_vehicle")
    print(f"{mine.name}: {mine.mass:.3f} kg, arm {arm} m, "
          f"hover rotor speed {mine.hover_rotor_speed:.1f} rad/s")

    # the rotor speeds and tilts that hold it still 2 m up, rolled 10 deg
    attitude = tuple(np.radians([10.0, 0.0, 0.0]))
    op = rl.trim(mine, rl.ModelOptions(), position=(0.0, 0.0, -2.0), attitude=attitude)
    print("trim: rotor speeds", np.round(op.rotor_speed, 2), "rad/s; tilts",
          np.round(np.degrees(op.tilt), 2), "deg")

    # fly there from a level hover at the origin, with the LQR designed for this vehicle
    target = rl.Setpoint(position=(0.0, 0.0, -2.0), attitude=attitude)
    res = rl.simulate(mine, rl.LQRConfig(), target, duration=3.0 if short else 8.0)
    err = np.abs(res.position[-1] - target.position).max()
    print(f"flight: {res.status.label}, final position error {err:.2e} m")
    return {"vehicle": mine, "trim": op, "result": res, "final_error": err}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true")
    main(p.parse_args().short)
