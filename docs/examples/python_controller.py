"""A controller written in Python, no plug-in: the law of ``pd_hover_controller.py`` as a
callable ``controller(t, obs) -> rotorlab.Wrench``.

Nothing is registered, so the kernels compiled for rotorlab's own plug-ins serve it: the
compiled plant flies one control period, stops, hands the callable an
``rotorlab.Observation`` and takes its answer (``rotorlab.sim.external``). World NED,
body FRD, Euler ZYX, SI units. Every array of ``obs`` has a leading vehicle axis in a
batch (``rotorlab.simulate_batch``), so the law below indexes the last axis only and
serves one vehicle and a batch alike.

Run: ``python docs/examples/python_controller.py``.
"""

from __future__ import annotations

import math

import numpy as np

import rotorlab as rl


def world_to_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(q)^T v`` for unit quaternions ``q`` ``[..., (w, x, y, z)]`` (body to world) and
    world vectors ``v`` ``[..., 3]``."""
    w, x, y, z = (q[..., i] for i in range(4))
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)
    return np.einsum("...ji,...j->...i", R, v)


class PDHoverPython:
    """PD pose control of a tilt-rotor asking for a body wrench (see
    ``pd_hover_controller.py`` for the law); gains in 1/s^2 and 1/s."""

    def __init__(self, vehicle: rl.VehicleParams, kp_position: float = 4.0,
                 kd_position: float = 4.0, kp_attitude: float = 100.0,
                 kd_attitude: float = 20.0) -> None:
        self.m, self.g = vehicle.mass, vehicle.g
        self.inertia = np.array([vehicle.ixx, vehicle.iyy, vehicle.izz])       # kg m^2
        self.kp, self.kd = kp_position, kd_position
        self.kpa, self.kda = kp_attitude, kd_attitude
        self.calls = 0

    def reset(self) -> None:
        """Called by rotorlab before each run."""
        self.calls = 0

    def __call__(self, t: float, obs: rl.Observation) -> rl.Wrench:
        self.calls += 1
        ref = obs.reference
        a = (-self.kp * (obs.position - ref.position) - self.kd * (obs.velocity - ref.velocity)
             + ref.acceleration)                                               # m/s^2, world
        a[..., 2] -= self.g
        force = world_to_body(obs.quaternion, self.m * a)                      # N, body
        e = obs.euler - ref.euler
        e[..., 2] = (e[..., 2] + math.pi) % (2 * math.pi) - math.pi            # wrap the yaw
        moment = self.inertia * (-self.kpa * e - self.kda * (obs.euler_rate - ref.euler_rate)
                                 + ref.euler_acc)                              # N m, body
        return rl.Wrench(force=force, moment=moment)


def fly(duration: float = 2.0) -> rl.SimResult:
    """Hold a hover point from an offset, tilted start (the same flight as
    ``fly_examples.hover``)."""
    vehicle = rl.load_preset("paper2")
    return rl.simulate(vehicle, PDHoverPython(vehicle), rl.Setpoint(position=(0.0, 0.0, -1.0)),
                       duration=duration, control_rate=200.0,
                       initial=rl.Initial(position=(0.3, -0.2, -0.8),
                                          attitude=(math.radians(10.0), math.radians(-5.0),
                                                    math.radians(3.0))))


if __name__ == "__main__":
    res = fly()
    err = np.linalg.norm(res.position[-1] - res.position_ref[-1])
    print(f"python PD: {res.status.label}, {res.steps} steps, final position error "
          f"{err:.2e} m")
