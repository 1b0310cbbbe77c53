"""Counter-based random streams: the one generator of every seeded per-vehicle random
number the kernels draw (``dryden``'s turbulence, ``sensors``' measurement noise).

A draw is a pure function of ``(seed, vehicle, step, draw)``: a hash (SplitMix64's
finaliser, chained) of the four to a 53-bit uniform number, and two uniforms to a pair of
standard normal numbers by Box-Muller. Nothing else enters, so vehicle ``b`` draws the same
numbers alone, in a batch, or in any chunk of a Monte Carlo or a sweep, and two users of
the same ``(seed, vehicle, step)`` key draw independent numbers as long as they take
different draw indices (``dryden`` takes draws 0 to 5 of a step, ``sensors`` from
``SENSOR_DRAW0``). The uniforms are integer arithmetic, the same on every machine; the
normals are plain floating-point arithmetic (``log_unit``, ``sqrt`` and rotorlab's own
``sincos``), with no call into the C library's ``log``, and every function is written with
selects, so that a loop of it over the lanes vectorises.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit_inline
from .elementary import sincos

SEED_MAX = 2 ** 53
"""Seeds and vehicle numbers are held exactly in the parameter rows up to here."""


@jit_inline
def mix(x: np.uint64) -> np.uint64:
    """SplitMix64's finaliser (a bijection of 64-bit words)."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@jit_inline
def stream_key(seed: float, vehicle: float, step: float) -> np.uint64:
    """The key of step ``step`` of vehicle ``vehicle``'s stream of seed ``seed`` (whole
    numbers from 0 to ``SEED_MAX``, as the parameter rows hold them)."""
    key = mix(np.uint64(seed) + np.uint64(0x9E3779B97F4A7C15))
    return mix(mix(key + np.uint64(vehicle)) + np.uint64(step))


@jit_inline
def uniform(key: np.uint64, j: int) -> float:
    """Draw ``j`` of a step's key: a uniform number in (0, 1), 53 bits."""
    h = mix(key + np.uint64(j + 1) * np.uint64(0x9E3779B97F4A7C15))
    return (float(h >> np.uint64(11)) + 0.5) * 1.1102230246251565e-16


_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10   # fdlibm's


@jit_inline
def log_unit(u: float) -> float:
    """``log(u)`` for ``2^-63 <= u <= 1``, within 2 ulp of the C library's, as plain
    arithmetic with selects (a call of ``math.log`` would keep the lane loop scalar): ``u``
    scaled into ``[sqrt(1/2), sqrt(2))`` by powers of two, then ``2 atanh(s)``, ``s = (x -
    1) / (x + 1)``, to the ``s^21`` term (``|s| < 0.172``: truncation below 1e-18)."""
    e = 0.0
    t = u * 4294967296.0
    u, e = (t, e + 32.0) if t < 1.0 else (u, e)
    t = u * 65536.0
    u, e = (t, e + 16.0) if t < 1.0 else (u, e)
    t = u * 256.0
    u, e = (t, e + 8.0) if t < 1.0 else (u, e)
    t = u * 16.0
    u, e = (t, e + 4.0) if t < 1.0 else (u, e)
    t = u * 4.0
    u, e = (t, e + 2.0) if t < 1.0 else (u, e)
    t = u * 2.0
    u, e = (t, e + 1.0) if t < 1.0 else (u, e)
    u, e = (u + u, e + 1.0) if u < 0.7071067811865476 else (u, e)
    f = u - 1.0
    s = f / (2.0 + f)
    z = s * s
    p = (((((((((z * (1.0 / 21.0) + 1.0 / 19.0) * z + 1.0 / 17.0) * z + 1.0 / 15.0) * z
              + 1.0 / 13.0) * z + 1.0 / 11.0) * z + 1.0 / 9.0) * z + 1.0 / 7.0) * z
          + 1.0 / 5.0) * z + 1.0 / 3.0) * z + 1.0
    return 2.0 * s * p - e * _LN2_LO - e * _LN2_HI


@jit_inline
def normal_pair(key: np.uint64, j: int) -> tuple[float, float]:
    """Two standard normal numbers from draws ``j, j + 1`` (Box-Muller)."""
    r = math.sqrt(-2.0 * log_unit(uniform(key, j)))
    s, c = sincos(6.283185307179586 * uniform(key, j + 1) - 3.141592653589793)
    return r * c, r * s


__all__ = ["SEED_MAX", "log_unit", "mix", "normal_pair", "stream_key", "uniform"]
