"""Allocation: from a body wrench to rotor speeds and tilt angles (paper 2 eq. 13-15).

``N = A^+ w`` with the constant 6x8 matrix ``A`` of ``geometry.wrench_matrix`` and its
Moore-Penrose pseudo-inverse, then per rotor ``n_i = (N_l,i^2 + N_v,i^2)^(1/4)`` and
``alpha_i = atan2(N_l,i, N_v,i)``. The conventional quadrotor uses the 4x4 inverse of its
mixer instead (``mix_conventional``).

A wrench the vehicle cannot produce still gives finite commands, clipped to the limits,
and a bit in the returned flags:
"""

from __future__ import annotations

import math

import numpy as np

from .. import layout as L
from .._jit import jit_alloc, jit_inline
from ..elementary import atan2
from ..geometry import conventional_mixer, wrench_matrix

FLAG_NO_THRUST = 1
"""The wrench asks for zero or negative thrust along the body's up axis (``Fz >= 0``)."""
FLAG_ROTOR_LIMIT = 2
"""A rotor speed was clipped to ``rotor_speed_max``."""
FLAG_TILT_LIMIT = 4
"""A tilt angle was clipped to ``[-tilt_max, tilt_max]``."""
FLAG_ROTOR_FLOOR = 8
"""A conventional rotor was asked for negative thrust (``n^2 < 0``) and stopped instead."""
FLAG_NAMES = {FLAG_NO_THRUST: "no_thrust", FLAG_ROTOR_LIMIT: "rotor_limit",
              FLAG_TILT_LIMIT: "tilt_limit", FLAG_ROTOR_FLOOR: "rotor_floor"}


def allocation_pinv(P: np.ndarray) -> np.ndarray:
    """Pseudo-inverse ``A^+`` (8x6) of the constant allocation matrix."""
    return np.linalg.pinv(wrench_matrix(P))


def mixer_inverse(P: np.ndarray) -> np.ndarray:
    """Inverse (4x4) of the conventional mixer ``[T, Mx, My, Mz] = M n^2``."""
    return np.linalg.inv(conventional_mixer(P))


@jit_alloc
def allocate_tilt(w: np.ndarray, A_pinv: np.ndarray, nmax: float, amax: float,
                  u: np.ndarray) -> int:
    """Rotor speeds and tilts for body wrench ``w`` (FRD, N and N m) into command ``u``,
    within the rotor speed limit ``nmax`` (rad/s) and tilt limit ``amax`` (rad).

    ``A_pinv`` is the 8x6 pseudo-inverse. Returns the flags (``FLAG_*``); the commands are
    always finite.
    """
    return tilt_commands(w[0], w[1], w[2], w[3], w[4], w[5], np.ascontiguousarray(A_pinv).ravel(),
                         0, nmax, amax, u)


@jit_inline
def tilt_commands(fx: float, fy: float, fz: float, mx: float, my: float, mz: float,
                  A: np.ndarray, a0: int, nmax: float, amax: float, u: np.ndarray) -> int:
    """``allocate_tilt`` for the kernels: the wrench as scalars and ``A^+`` stored row-major
    in ``A[a0:a0 + 48]`` (inside a controller vector), so the hot loop makes no array views."""
    flags = 0
    if fz >= 0.0:
        flags |= FLAG_NO_THRUST
    for i in range(4):
        j = a0 + 12 * i
        nl = (A[j] * fx + A[j + 1] * fy + A[j + 2] * fz + A[j + 3] * mx + A[j + 4] * my
              + A[j + 5] * mz)
        nv = (A[j + 6] * fx + A[j + 7] * fy + A[j + 8] * fz + A[j + 9] * mx + A[j + 10] * my
              + A[j + 11] * mz)
        n = math.sqrt(math.sqrt(nl * nl + nv * nv))
        a = atan2(nl, nv)
        if n > nmax:
            n = nmax
            flags |= FLAG_ROTOR_LIMIT
        if a > amax:
            a = amax
            flags |= FLAG_TILT_LIMIT
        elif a < -amax:
            a = -amax
            flags |= FLAG_TILT_LIMIT
        u[L.CMD_ROTOR0 + i] = n
        u[L.CMD_TILT0 + i] = a
    return flags


@jit_alloc
def mix_conventional(thrust: float, mx: float, my: float, mz: float, M_inv: np.ndarray,
                     nmax: float, u: np.ndarray) -> int:
    """Rotor speeds (at most ``nmax``, rad/s) for total thrust (N) and FRD moments (N m),
    tilts zero; ``M_inv`` is the 4x4 inverse mixer. Returns flags."""
    return rotor_commands(thrust, mx, my, mz, np.ascontiguousarray(M_inv).ravel(), 0, nmax, u)


@jit_inline
def rotor_commands(thrust: float, mx: float, my: float, mz: float, M: np.ndarray, m0: int,
                   nmax: float, u: np.ndarray) -> int:
    """``mix_conventional`` for the kernels, the inverse mixer row-major in
    ``M[m0:m0 + 16]``."""
    flags = 0
    if thrust <= 0.0:
        flags |= FLAG_NO_THRUST
    for i in range(4):
        j = m0 + 4 * i
        n2 = M[j] * thrust + M[j + 1] * mx + M[j + 2] * my + M[j + 3] * mz
        if n2 < 0.0:
            n2 = 0.0
            flags |= FLAG_ROTOR_FLOOR
        n = math.sqrt(n2)
        if n > nmax:
            n = nmax
            flags |= FLAG_ROTOR_LIMIT
        u[L.CMD_ROTOR0 + i] = n
        u[L.CMD_TILT0 + i] = 0.0
    return flags
