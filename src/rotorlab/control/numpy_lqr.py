"""Paper 2's LQR (eq. 16-24, NED) written as a user's own Python controller: plain numpy,
called at the control rate through the callable path (``sim.external``), asking for a body
wrench that the vehicle's allocation turns into rotor speeds and tilts.

It is what ``docs/extending.md`` shows for that path, what the tests hold against the
compiled LQR (equal to 1e-12), and the workload of ``rotorlab bench``'s own-controller
figure.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import VehicleParams
from ..rotations import rotation_matrices
from ..sim.external import Observation, Wrench
from .lqr import LQRConfig


class NumpyLQR:
    """Paper 2's LQR law (eq. 16-24, NED) in plain numpy, asking for a body wrench that the
    vehicle's own allocation turns into rotor speeds and tilts. Works on one vehicle or on
    arrays with a leading vehicle axis."""

    def __init__(self, vehicle: VehicleParams, config: LQRConfig | None = None) -> None:
        config = config if config is not None else LQRConfig()
        self.Kp, self.Kt = config.gains(vehicle.mass, vehicle.ixx, vehicle.iyy, vehicle.izz)
        self.mg = vehicle.mass * vehicle.g
        self.calls = 0

    def reset(self) -> None:
        """Count the calls of the next run from zero (the law itself keeps no state)."""
        self.calls = 0

    def __call__(self, t: float, obs: Observation) -> Wrench:
        self.calls += 1
        ref = obs.reference
        ep = np.stack([obs.position - ref.position, obs.velocity - ref.velocity], axis=-1)
        ep = ep.reshape(ep.shape[:-2] + (6,))              # [ex, dex, ey, dey, ez, dez]
        e_att = obs.euler - ref.euler
        yaw = e_att[..., 2]
        e_att[..., 2] = np.where((yaw >= -math.pi) & (yaw < math.pi), yaw,
                                 (yaw + math.pi) % (2 * math.pi) - math.pi)
        et = np.stack([e_att, obs.euler_rate - ref.euler_rate], axis=-1)
        et = et.reshape(et.shape[:-2] + (6,))
        uf = -ep @ self.Kp.T
        uf[..., 2] -= self.mg
        um = -et @ self.Kt.T
        R = rotation_matrices(obs.quaternion)
        f_body = np.einsum("...ji,...j->...i", R, uf)
        return Wrench(force=f_body, moment=um)
