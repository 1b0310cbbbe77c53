"""Fly the three example plug-ins: the ``pd_hover`` controller, the ``ramp`` reference and
the ``linear_drag`` disturbance, each through ``rotorlab.simulate``.

Run: ``python docs/examples/fly_examples.py`` (the folder of a script is on Python's path,
so the plug-in modules beside it import). The first run compiles the kernels for this set
of plug-ins, about a minute; later runs load them from the on-disk cache.
"""

from __future__ import annotations

import math

import numpy as np

import rotorlab as rl

# importing a plug-in's module registers it
from linear_drag import LinearDrag
from pd_hover_controller import PDHover
from ramp_reference import Ramp

VEHICLE = rl.load_preset("paper2")       # the tilt-rotor of paper 2


def hover(duration: float = 2.0) -> rl.SimResult:
    """``pd_hover`` holding a hover point from an offset, tilted start (control at 200 Hz,
    as ``python_controller.py`` flies the same law in Python)."""
    return rl.simulate(VEHICLE, PDHover(), rl.Setpoint(position=(0.0, 0.0, -1.0)),
                       duration=duration, control_rate=200.0,
                       initial=rl.Initial(position=(0.3, -0.2, -0.8),
                                          attitude=(math.radians(10.0), math.radians(-5.0),
                                                    math.radians(3.0))))


RAMP = Ramp(position=(0.0, 0.0, -1.0), velocity=(0.5, -0.25, -0.2), t_start=0.25)
DRAG = LinearDrag(coefficient=0.69)      # N per m/s: a time constant m / c of 2 s


STIFF = PDHover(kp_position=25.0, kd_position=10.0)    # critically damped at 5 rad/s


def ramp(duration: float = 2.0) -> rl.SimResult:
    """``pd_hover`` following the ``ramp`` through ``linear_drag`` (``pd_ramp_drag.toml`` is
    the same flight as a scenario file): the drag the controller does not know of leaves a
    steady lag of ``c |v| / (m kp_position)`` behind the ramp."""
    return rl.simulate(VEHICLE, STIFF, RAMP, duration=duration, disturbances=(DRAG,),
                       initial=rl.Initial(position=(0.0, 0.0, -1.0)))


DRIFT = LinearDrag(coefficient=1.38, wind=(0.5, 0.0, 0.0))   # m / c = 1 s


def drift(duration: float = 1.0) -> rl.SimResult:
    """No feedback: rotors at the hover speed, a horizontal start velocity, and the drag
    slowing the vehicle to the wind's velocity, ``w + (v0 - w) exp(-c t / m)``."""
    n = VEHICLE.hover_rotor_speed
    return rl.simulate(VEHICLE, rl.OpenLoop(rotor_speed=(n, n, n, n)),
                       rl.Setpoint(position=(0.0, 0.0, -1.0)), duration=duration,
                       disturbances=(DRIFT,),
                       initial=rl.Initial(position=(0.0, 0.0, -1.0), velocity=(2.0, -1.0, 0.0)))


def main() -> dict[str, rl.SimResult]:
    """Fly all three and print one line each; returns the results by name."""
    out = {"hover": hover(), "ramp": ramp(), "drift": drift()}
    for name, res in out.items():
        err = np.linalg.norm(res.position[-1] - res.position_ref[-1])
        print(f"{name:>6}: {res.status.label}, {res.steps} steps, final position "
              f"{np.round(res.position[-1], 4)} m, {err:.3e} m from the reference")
    return out


if __name__ == "__main__":
    main()
