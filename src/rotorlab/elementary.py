"""Elementary functions for the per-step kernels: ``atan2`` inlined as a rational
polynomial, so that the closed loop's angles make no calls into the C library.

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
