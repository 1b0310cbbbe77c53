"""Elementary functions for the per-step kernels, inlined so that the closed loop makes no
calls into the C library: ``atan2`` as a rational polynomial, and ``sincos``, fdlibm's sine
and cosine.

Why: perf sampling of a 10,000-vehicle tilt-rotor batch put 22 % of the closed loop's time
in the C library's ``atan2`` (then six calls a step: roll, yaw and the four tilt commands),
about 25 ns a call here against 4-9 ns for this one (eight calls a step now: roll, pitch,
yaw, the four tilt commands and the summary's attitude error); numba cannot inline the C
function or vectorise a loop that calls it. This version is plain arithmetic with selects
instead of branches, which LLVM schedules with the rest of the step.

Accuracy: within 2 ulp of the C library's ``atan2``, 89 % of results bit-identical (tests:
about 2.5 million arguments, x over 600 decades, the octant seams, pairs near the largest
double, and C99's special values: signed zeros, infinities, NaN). The method is the
rational approximation of Cephes' ``atan`` (S. L. Moshier; relative error 1.8e-16 on
``[-0.66, 0.66]``), the argument reduced by octant to ``min/max`` of ``|x|, |y|`` or, near
the diagonal, ``(min - max) / (min + max)``; the octant's multiple of ``pi/4`` is added as a
two-part constant.

``sincos(x)``, ``(sin x, cos x)``, is for the plant's tilt trigonometry in SIMD lanes of
vehicles: a call of the C library's ``sin`` or ``cos`` keeps a loop scalar, a loop of
``sincos`` vectorises (4 lanes here: 5.3 ns a value against 18-26 ns for ``math.sin`` and
``math.cos``). It is fdlibm's ``sin`` and ``cos`` with selects for branches: Cody-Waite
reduction by ``pi/2`` in three parts to a head and a tail in ``[-pi/4, pi/4]``, fdlibm's
kernels with the tail's correction, the quadrant picked by select. Within 1 ulp of the C
library's (correctly rounded) results for ``|x| <= SINCOS_MAX`` (about ``2^20 pi/2``;
beyond it callers must use ``math.sin`` and ``math.cos``), also where ``sin x`` is 1e-18
next to a multiple of ``pi``; 97 % bit-identical on ``[-pi, pi]``, all on ``[-1e-3, 1e-3]``.
"""

from __future__ import annotations

import math

from ._jit import jit_inline

# Cephes atan: atan(x) = x + x z P(z) / Q(z), z = x^2, |x| <= 0.66
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1,
                           -7.500855792314704667340e1, -1.228866684490136173410e2,
                           -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2,
                           4.328810604912902668951e2, 4.853903996359136964868e2,
                           1.945506571482613964425e2)
# m pi/4 = _PIO4_HI * m + _PIO4_LO * m to about 107 bits (m = 0..4: exact products)
_PIO4_HI = 7.85398163397448278999e-01
_PIO4_LO = 3.06161699786838301793e-17


@jit_inline
def atan2(y: float, x: float) -> float:
    """``atan2(y, x)`` in rad, ``[-pi, pi]``, with C99's signed zeros, infinities and NaN.

    Written with selects, not branches, so that a loop of them vectorises."""
    ax, ay = abs(x), abs(y)
    steep = ay > ax
    mx = ay if steep else ax
    mn = ax if steep else ay
    # a: tan of the angle to the nearer axis (in [0, 0.66)), or from the diagonal (in
    # (-0.21, 0]), where atan's polynomial is accurate; mn - mx is exact there (Sterbenz)
    big = (mn >= 0.66 * mx) & (mx > 0.0)
    d = mx if mx > 0.0 else 1.0                 # no 0/0 (both zero: a = 0)
    h = 0.5 if mx > 1.0 else 1.0                # exact; keeps mn + mx finite near 1e308
    a_diag = (mn * h - mx * h) / (mn * h + d * h)
    a_axis = mn / d                             # mx infinite: 0
    a = a_diag if big else a_axis
    a = 0.0 if mn == mx else a                  # also both zero or both infinite
    z = a * a
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    r = a + a * (z * p / q)             # atan(a)
    # angle = m pi/4 + s r by octant: (x >= 0, flat) m = 0|1, s = 1; (x >= 0, steep)
    # 2 - (0|1), -1; (x < 0, steep) 2 + (0|1), 1; (x < 0, flat) 4 - (0|1), -1
    neg = math.copysign(1.0, x) < 0.0
    s = -1.0 if neg != steep else 1.0
    base = 4.0 if neg else 0.0
    base = 2.0 if steep else base
    m = base + s * (1.0 if big else 0.0)
    ang = math.copysign(_PIO4_HI * m + (_PIO4_LO * m + s * r), y)
    return x + y if (x != x or y != y) else ang


# fdlibm's __rem_pio2, its medium path: 2/pi to 53 bits, and pi/2 in three 33-bit heads,
# each with the rest of pi/2 after it as a tail; n * head is exact for |n| <= 2^20
_INVPIO2 = 6.36619772367581382433e-01   # 0x3FE45F30 6DC9C883
_PIO2_1 = 1.57079632673412561417e+00    # 0x3FF921FB 54400000
_PIO2_1T = 6.07710050650619224932e-11   # 0x3DD0B461 1A626331
_PIO2_2 = 6.07710050630396597660e-11    # 0x3DD0B461 1A600000
_PIO2_2T = 2.02226624879595063154e-21   # 0x3BA3198A 2E037073
_PIO2_3 = 2.02226624871116645580e-21    # 0x3BA3198A 2E000000
_PIO2_3T = 8.47842766036889956997e-32   # 0x397B839A 252049C1
_RINT = 6755399441055744.0              # 1.5 2^52: (v + _RINT) - _RINT = rint(v)
# fdlibm's __kernel_sin and __kernel_cos on [-pi/4, pi/4] (as musl's __sin and __cos)
_S1, _S2 = -1.66666666666666324348e-01, 8.33333333332248946124e-03
_S3, _S4 = -1.98412698298579493134e-04, 2.75573137070700676789e-06
_S5, _S6 = -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2 = 4.16666666666666019037e-02, -1.38888888888741095749e-03
_C3, _C4 = 2.48015872894767294178e-05, -2.75573143513906633035e-07
_C5, _C6 = 2.08757232129817482790e-09, -1.13596475577881948265e-11

SINCOS_MAX = 1647099.0
"""Largest ``|x|`` for which ``sincos`` is accurate: ``0x1.921fbp20``, about ``2^20 pi/2``,
fdlibm's bound for its three-part reduction (high word ``0x413921fb``), where the quadrant
``n <= 2^20`` and ``n`` times each part of ``pi/2`` is exact. Beyond it ``sincos`` is
inaccurate (from about ``2^60`` not even in ``[-1, 1]``, from ``2^400`` NaN): callers must
use ``math.sin`` and ``math.cos`` there."""


@jit_inline
def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)``, x in rad: within 1 ulp of the C library for ``|x| <= SINCOS_MAX``
    (inaccurate beyond: use ``math.sin`` and ``math.cos`` there), NaN for both where x is
    infinite or NaN, ``sin(-0.0) == -0.0``.

    Written with selects, not branches, so that a loop of them vectorises."""
    # x = n pi/2 + (y0 + y1), |y0 + y1| <~ pi/4, by fdlibm's __rem_pio2: its three rounds
    # all computed and the one where fdlibm stops selected (fdlibm counts the binades lost
    # to cancellation, i > 16 and i > 49; here |y0| < |x| 2^-16 and 2^-49, which takes the
    # later round up to one binade sooner, where it is as exact)
    fn = (x * _INVPIO2 + _RINT) - _RINT
    r1 = x - fn * _PIO2_1                   # exact
    w1 = fn * _PIO2_1T                      # 1st round: pi/2 to 85 bits
    w = fn * _PIO2_2
    r2 = r1 - w
    w2 = fn * _PIO2_2T - ((r1 - r2) - w)    # 2nd: 118 bits
    w = fn * _PIO2_3
    r3 = r2 - w
    w3 = fn * _PIO2_3T - ((r2 - r3) - w)    # 3rd: 151 bits (only after cancellation)
    ax = abs(x)
    use2 = abs(r1 - w1) < ax * 1.52587890625e-05                   # 2^-16
    use3 = use2 & (abs(r2 - w2) < ax * 1.7763568394002505e-15)     # 2^-49
    r = r3 if use3 else (r2 if use2 else r1)
    w = w3 if use3 else (w2 if use2 else w1)
    y0 = r - w
    y1 = (r - y0) - w
    # fdlibm's kernels with the tail y1; where n = 0 (y1 = 0), __sin's form without it, as
    # fdlibm's sin for |x| < pi/4 (but not at x = -0, which that form turns to +0)
    z = y0 * y0
    zz = z * z
    v = z * y0
    p = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    s = y0 - ((z * (0.5 * y1 - v * p) - y1) - v * _S1)
    s0 = y0 + v * (_S1 + z * p)
    s = (s0 if y0 != 0.0 else y0) if fn == 0.0 else s
    q = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    u = 1.0 - hz
    c = u + (((1.0 - u) - hz) + (z * q - y0 * y1))
    # n mod 4, exactly, in floats: floor(n / 4) = rint(n / 4 - 3/8), never a tie
    m = fn - 4.0 * (((fn * 0.25 - 0.375) + _RINT) - _RINT)
    sn = s if m == 0.0 else (c if m == 1.0 else (-s if m == 2.0 else -c))
    cs = c if m == 0.0 else (-s if m == 1.0 else (-c if m == 2.0 else s))
    return sn, cs
