"""Rotations and attitude kinematics (docs/conventions.md).

World frame NED, body frame FRD, Euler ZYX: ``R_world_from_body = Rz(psi) Ry(theta) Rx(phi)``.
Quaternions are ``[w, x, y, z]`` and rotate body vectors into the world frame.
Every function is compiled and works on one vehicle; batches loop over it.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit_alloc, jit_inline
from .elementary import atan2


@jit_alloc
def rot_x(a: float) -> np.ndarray:
    """Elementary rotation about x by ``a`` rad (active, right-handed)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@jit_alloc
def rot_y(a: float) -> np.ndarray:
    """Elementary rotation about y by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@jit_alloc
def rot_z(a: float) -> np.ndarray:
    """Elementary rotation about z by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@jit_alloc
def euler_to_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R_world_from_body = Rz(psi) Ry(theta) Rx(phi)`` (paper 1 eq. 5, corrected)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])


@jit_inline
def euler_quat_components(phi: float, theta: float,
                          psi: float) -> tuple[float, float, float, float]:
    """``(w, x, y, z)`` of the unit quaternion of the ZYX Euler angles (rad), allocation-free
    for the kernels."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (cp * ct * cf + sp * st * sf, cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf, sp * ct * cf - cp * st * sf)


@jit_alloc
def euler_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` of the ZYX Euler angles (rad)."""
    w, x, y, z = euler_quat_components(phi, theta, psi)
    return np.array([w, x, y, z])


@jit_alloc
def quat_to_rotation(qw: float, qx: float, qy: float, qz: float) -> np.ndarray:
    """Rotation matrix (body to world) of a quaternion; the quaternion is normalised first."""
    nrm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / nrm, qx / nrm, qy / nrm, qz / nrm
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ])


@jit_inline
def body_to_world(qw: float, qx: float, qy: float, qz: float, vx: float, vy: float,
                  vz: float) -> tuple[float, float, float]:
    """``R(q) v``: a body-frame vector in world axes (quaternion of any norm)."""
    s = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    wx = ((qw * qw + qx * qx - qy * qy - qz * qz) * vx + 2.0 * (qx * qy - qw * qz) * vy
          + 2.0 * (qx * qz + qw * qy) * vz)
    wy = (2.0 * (qx * qy + qw * qz) * vx + (qw * qw - qx * qx + qy * qy - qz * qz) * vy
          + 2.0 * (qy * qz - qw * qx) * vz)
    wz = (2.0 * (qx * qz - qw * qy) * vx + 2.0 * (qy * qz + qw * qx) * vy
          + (qw * qw - qx * qx - qy * qy + qz * qz) * vz)
    return wx * s, wy * s, wz * s


@jit_inline
def world_to_body(qw: float, qx: float, qy: float, qz: float, vx: float, vy: float,
                  vz: float) -> tuple[float, float, float]:
    """``R(q)^T v``: a world-frame vector in body axes (quaternion of any norm)."""
    s = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    bx = ((qw * qw + qx * qx - qy * qy - qz * qz) * vx + 2.0 * (qx * qy + qw * qz) * vy
          + 2.0 * (qx * qz - qw * qy) * vz)
    by = (2.0 * (qx * qy - qw * qz) * vx + (qw * qw - qx * qx + qy * qy - qz * qz) * vy
          + 2.0 * (qy * qz + qw * qx) * vz)
    bz = (2.0 * (qx * qz + qw * qy) * vx + 2.0 * (qy * qz - qw * qx) * vy
          + (qw * qw - qx * qx - qy * qy + qz * qz) * vz)
    return bx * s, by * s, bz * s


@jit_inline
def wrap_angle(a: float) -> float:
    """Angle ``a`` (rad) wrapped into ``[-pi, pi]`` (``pi`` only by rounding, for ``a`` just
    below an odd multiple of ``-pi``); an angle already in ``[-pi, pi)`` is returned
    unchanged."""
    if -math.pi <= a < math.pi:
        return a
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@jit_inline
def quat_to_euler(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """ZYX Euler angles ``(phi, theta, psi)`` in rad of a quaternion.

    ``theta`` lies in [-pi/2, pi/2]; at +-90 deg pitch (|sin theta| within 1e-14 of 1) roll
    and yaw are not separable: roll is returned as 0 and yaw carries their combination.
    """
    e = quat_to_euler_trig(qw, qx, qy, qz)
    return e[0], e[1], e[2]


@jit_inline
def quat_to_euler_trig(qw: float, qx: float, qy: float,
                       qz: float) -> tuple[float, float, float, float, float, float, float]:
    """``quat_to_euler`` with the sines and cosines of roll and pitch:
    ``(phi, theta, psi, sin phi, cos phi, sin theta, cos theta)``.

    The trig comes from the rotation matrix, not from trig functions (and the angles from
    ``elementary.atan2``, inlined):
    ``R32 = cos theta sin phi``, ``R33 = cos theta cos phi``, ``R31 = -sin theta``, so
    ``cos theta = hypot(R32, R33)`` (>= 0 on [-pi/2, pi/2]).
    """
    nrm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / nrm, qx / nrm, qy / nrm, qz / nrm
    s = 2.0 * (w * y - x * z)
    if abs(s) >= 1.0 - 1e-14:
        # gimbal lock: only psi - phi (s = +1) or psi + phi (s = -1) is defined; put it all
        # in yaw, roll zero, so the angles still describe the same rotation
        theta = math.copysign(0.5 * math.pi, s)
        half = 2.0 * atan2(x, w)
        psi = -half if s > 0.0 else half
        return 0.0, theta, wrap_angle(psi), 0.0, 1.0, math.copysign(1.0, s), 0.0
    r32 = 2.0 * (w * x + y * z)
    r33 = 1.0 - 2.0 * (x * x + y * y)
    ct = math.sqrt(r32 * r32 + r33 * r33)
    phi = atan2(r32, r33)
    theta = atan2(s, ct)        # asin(s), but accurate up to the gimbal-lock band
    psi = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    if ct > 0.0:
        return phi, theta, psi, r32 / ct, r33 / ct, s, ct
    return phi, theta, psi, 0.0, 1.0, s, ct


@jit_alloc
def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """``W(phi, theta)`` with ``d(phi, theta, psi)/dt = W omega`` (docs/conventions.md)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([
        [1.0, sf * tt, cf * tt],
        [0.0, cf, -sf],
        [0.0, sf / ct, cf / ct],
    ])


@jit_inline
def body_rates_from_euler_rates(phi: float, theta: float, dphi: float, dtheta: float,
                                dpsi: float) -> tuple[float, float, float]:
    """``omega = W^-1 dTheta`` (paper 1 eq. 3); defined at every attitude."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    p = dphi - st * dpsi
    q = cf * dtheta + sf * ct * dpsi
    r = -sf * dtheta + cf * ct * dpsi
    return p, q, r


@jit_alloc
def skew(a: np.ndarray) -> np.ndarray:
    """``S(a)`` with ``S(a) b = a x b`` (paper 1 eq. 6, corrected)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
