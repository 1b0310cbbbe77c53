"""Trim, linearise, poles and python-control: the tilt-rotor of paper 2 with I_zz = 0.0571.

``rl.trim`` finds the rotor speeds and tilts that hold a pose; ``rl.linearize`` gives the
plant's ``(A, B, C, D)`` about it with named states and inputs; ``rl.linearize_closed_loop``
linearises the nonlinear plant with the LQR and the allocation in the loop, whose poles
are the LQR's design poles. ``to_statespace()`` hands any of them to python-control when it
is installed (``pip install 'rotorlab[control]'``).

    python examples/linearise.py
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

import numpy as np

import rotorlab as rl


def main(short: bool = False) -> dict[str, Any]:
    vehicle = replace(rl.load_preset("paper2"), izz=0.0571)
    op = rl.trim(vehicle, rl.ModelOptions(), position=(0.0, 0.0, -1.0))
    print("hover rotor speeds", np.round(op.rotor_speed, 3), "rad/s")

    plant = rl.linearize(vehicle, rl.ModelOptions(), op, inputs="wrench")
    print(f"plant: {plant.A.shape[0]} states, inputs {', '.join(plant.input_names)}")

    # the closed loop about a level hover 1 m up (about a tilted pose the attitude
    # kinematics couple the axes and the poles move)
    sc = rl.Scenario(vehicle=vehicle, controller=rl.LQRConfig(),
                     reference=rl.Setpoint(position=(0.0, 0.0, -1.0)))
    closed = rl.linearize_closed_loop(sc)
    poles = closed.poles()
    design = rl.closed_loop_poles(rl.LQRConfig(), vehicle.mass, vehicle.ixx, vehicle.iyy,
                                  vehicle.izz)
    print("closed-loop poles of the nonlinear plant (1/s), and the LQR's design poles:")
    for p, d in zip(poles, np.sort_complex(np.concatenate([design["position"],
                                                           design["attitude"]]))):
        print(f"  {p.real:9.4f} {p.imag:+8.4f}j    {d.real:9.4f} {d.imag:+8.4f}j")

    ss = None
    try:
        ss = closed.to_statespace()
        print("python-control:", type(ss).__name__, f"with {ss.nstates} states")
    except ImportError:
        print("python-control is not installed: pip install 'rotorlab[control]'")
    return {"trim": op, "plant": plant, "closed": closed, "poles": poles,
            "design": design, "statespace": ss}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--short", action="store_true", help="(the same: it runs in a second)")
    main(p.parse_args().short)
