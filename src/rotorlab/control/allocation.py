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
from ..group import G_ROWS, G_WREQ, at, load_rows, store_rows
from ..elementary import atan2
from ..geometry import conventional_mixer, wrench_matrix

W = L.LANES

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
    G = _one_lane(np.ascontiguousarray(A_pinv).ravel())
    flags = tilt_commands(w[0], w[1], w[2], w[3], w[4], w[5], G, 0, _MATRIX, nmax, amax,
                          _COMMAND)
    store_rows(G, 0, _COMMAND, u)
    return flags


# a lone vehicle's allocation in a group of one lane: the matrix (A^+ or the inverse mixer,
# row-major), then the command, after the rows of a whole group (where the kernels' entry
# points write what they write of a group: G_WREQ)
_ONE = L.Layout("one_allocation", start=G_ROWS)
_MATRIX = _ONE.add("matrix", 8 * 6)
_COMMAND = _ONE.add("command", L.NU)
_ONE_ROWS = _ONE.size


@jit_alloc
def _one_lane(M: np.ndarray) -> np.ndarray:
    # a group of one lane (layout.LANES) holding matrix M (at most 48 entries) at _MATRIX
    G = np.zeros(_ONE_ROWS * W)
    load_rows(G, 0, _MATRIX, M)
    return G


@jit_inline
def _tilt_rotor(fx: float, fy: float, fz: float, mx: float, my: float, mz: float,
                G: np.ndarray, l: int, a: int, nmax: float, amax: float, u: int,
                i: int) -> int:
    j = a + 12 * i
    nl = (G[at(j, l)] * fx + G[at(j + 1, l)] * fy + G[at(j + 2, l)] * fz
          + G[at(j + 3, l)] * mx + G[at(j + 4, l)] * my + G[at(j + 5, l)] * mz)
    nv = (G[at(j + 6, l)] * fx + G[at(j + 7, l)] * fy + G[at(j + 8, l)] * fz
          + G[at(j + 9, l)] * mx + G[at(j + 10, l)] * my + G[at(j + 11, l)] * mz)
    n = math.sqrt(math.sqrt(nl * nl + nv * nv))
    ang = atan2(nl, nv)
    return clip_command(G, l, u, i, n, ang, nmax, amax)


@jit_inline
def clip_command(G: np.ndarray, l: int, u: int, i: int, n: float, ang: float, nmax: float,
                 amax: float) -> int:
    """Rotor ``i``'s speed ``n`` clipped to ``[0, nmax]`` (rad/s) and tilt ``ang`` to
    ``[-amax, amax]`` (rad), written to the command rows from ``u`` of lane ``l``; returns
    the flags of what was clipped."""
    flags = 0
    if n > nmax:
        n = nmax
        flags |= FLAG_ROTOR_LIMIT
    elif n < 0.0:
        n = 0.0
        flags |= FLAG_ROTOR_LIMIT
    if ang > amax:
        ang = amax
        flags |= FLAG_TILT_LIMIT
    elif ang < -amax:
        ang = -amax
        flags |= FLAG_TILT_LIMIT
    G[at(u + L.CMD_ROTOR0 + i, l)] = n
    G[at(u + L.CMD_TILT0 + i, l)] = ang
    return flags


@jit_inline
def tilt_commands(fx: float, fy: float, fz: float, mx: float, my: float, mz: float,
                  G: np.ndarray, l: int, a: int, nmax: float, amax: float, u: int) -> int:
    """``allocate_tilt`` for the kernels, on lane ``l`` of group array ``G``
    (``layout.LANES``): the wrench as scalars, ``A^+`` row-major in the 48 rows from row
    ``a`` (inside a controller vector), the command written to the rows from row ``u``.
    The four rotors are unrolled by hand (a loop inside the lane loop would keep it from
    vectorising). The wrench is kept in rows ``G_WREQ`` for the constrained allocation
    (``control.constrained``)."""
    flags = FLAG_NO_THRUST if fz >= 0.0 else 0
    G[at(G_WREQ, l)], G[at(G_WREQ + 1, l)], G[at(G_WREQ + 2, l)] = fx, fy, fz
    G[at(G_WREQ + 3, l)], G[at(G_WREQ + 4, l)], G[at(G_WREQ + 5, l)] = mx, my, mz
    flags |= _tilt_rotor(fx, fy, fz, mx, my, mz, G, l, a, nmax, amax, u, 0)
    flags |= _tilt_rotor(fx, fy, fz, mx, my, mz, G, l, a, nmax, amax, u, 1)
    flags |= _tilt_rotor(fx, fy, fz, mx, my, mz, G, l, a, nmax, amax, u, 2)
    flags |= _tilt_rotor(fx, fy, fz, mx, my, mz, G, l, a, nmax, amax, u, 3)
    return flags


@jit_alloc
def mix_conventional(thrust: float, mx: float, my: float, mz: float, M_inv: np.ndarray,
                     nmax: float, u: np.ndarray) -> int:
    """Rotor speeds (at most ``nmax``, rad/s) for total thrust (N) and FRD moments (N m),
    tilts zero; ``M_inv`` is the 4x4 inverse mixer. Returns flags."""
    G = _one_lane(np.ascontiguousarray(M_inv).ravel())
    flags = rotor_commands(thrust, mx, my, mz, G, 0, _MATRIX, nmax, _COMMAND)
    store_rows(G, 0, _COMMAND, u)
    return flags


@jit_inline
def _mix_rotor(thrust: float, mx: float, my: float, mz: float, G: np.ndarray, l: int,
               m: int, nmax: float, u: int, i: int) -> int:
    j = m + 4 * i
    n2 = (G[at(j, l)] * thrust + G[at(j + 1, l)] * mx + G[at(j + 2, l)] * my
          + G[at(j + 3, l)] * mz)
    flags = 0
    if n2 < 0.0:
        n2 = 0.0
        flags |= FLAG_ROTOR_FLOOR
    n = math.sqrt(n2)
    if n > nmax:
        n = nmax
        flags |= FLAG_ROTOR_LIMIT
    G[at(u + L.CMD_ROTOR0 + i, l)] = n
    G[at(u + L.CMD_TILT0 + i, l)] = 0.0
    return flags


@jit_inline
def rotor_commands(thrust: float, mx: float, my: float, mz: float, G: np.ndarray, l: int,
                   m: int, nmax: float, u: int) -> int:
    """``mix_conventional`` for the kernels, on lane ``l`` of group array ``G``: the inverse
    mixer row-major in the 16 rows from row ``m``, the command written from row ``u`` (the
    rotors unrolled by hand, as in ``tilt_commands``), the wrench ``(0, 0, -T, Mx, My, Mz)``
    kept in rows ``G_WREQ``."""
    flags = FLAG_NO_THRUST if thrust <= 0.0 else 0
    G[at(G_WREQ, l)], G[at(G_WREQ + 1, l)], G[at(G_WREQ + 2, l)] = 0.0, 0.0, -thrust
    G[at(G_WREQ + 3, l)], G[at(G_WREQ + 4, l)], G[at(G_WREQ + 5, l)] = mx, my, mz
    flags |= _mix_rotor(thrust, mx, my, mz, G, l, m, nmax, u, 0)
    flags |= _mix_rotor(thrust, mx, my, mz, G, l, m, nmax, u, 1)
    flags |= _mix_rotor(thrust, mx, my, mz, G, l, m, nmax, u, 2)
    flags |= _mix_rotor(thrust, mx, my, mz, G, l, m, nmax, u, 3)
    return flags
