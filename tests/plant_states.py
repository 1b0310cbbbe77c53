"""Helpers shared by the plant tests (test_dynamics, test_errata): build a state vector from
readable pieces, evaluate the plant's derivative, and the command that holds the actuators;
the rotations about x and z written out."""

from __future__ import annotations

import math

import numpy as np

from rotorlab import frames
from rotorlab import layout as L
from rotorlab.models import dynamics


def deriv(x: np.ndarray, u: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``dx/dt`` of the plant at ``x`` under command ``u``."""
    dx = np.zeros(L.NX)
    dynamics.derivative(np.asarray(x, float), np.asarray(u, float), P, dx)
    return dx


def state(euler=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), n=(0.0,) * 4, alpha=(0.0,) * 4,
          pos=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0)) -> np.ndarray:
    """State vector from Euler angles (rad), rate slots ``omega`` (body rates, or Euler rates
    in the simplified variant), rotor speeds, tilts, position and velocity."""
    x = np.zeros(L.NX)
    x[L.PX:L.PZ + 1] = pos
    x[L.VX:L.VZ + 1] = vel
    x[L.QW:L.QZ + 1] = frames.euler_to_quat(*euler)
    x[L.WX:L.WZ + 1] = omega
    x[L.ROTOR0:L.ROTOR0 + 4] = n
    x[L.TILT0:L.TILT0 + 4] = alpha
    return x


def held(x: np.ndarray) -> np.ndarray:
    """The command that keeps the (ideal) actuators where the state has them."""
    return np.concatenate([x[L.ROTOR0:L.ROTOR0 + 4], x[L.TILT0:L.TILT0 + 4]])


def rx(a: float) -> np.ndarray:
    """The rotation by ``a`` rad about x, written out (not the package's)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rz(a: float) -> np.ndarray:
    """The rotation by ``a`` rad about z, written out (not the package's)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
