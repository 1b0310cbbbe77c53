"""rotorlab's inlined atan2 and sincos against the C library's (math.atan2, math.sin and
math.cos), which they replace in the kernels: atan2 within 2 ulp everywhere, sincos within
1 ulp up to SINCOS_MAX, and both exactly C99's results at the special values."""

from __future__ import annotations

import math
import platform
import re

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rotorlab.elementary import SINCOS_MAX, atan2, sincos


@numba.njit(error_model="numpy")
def _atan2_all(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.empty(y.shape[0])
    for i in range(y.shape[0]):
        out[i] = atan2(y[i], x[i])
    return out


def _ulps(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(got - ref) / np.spacing(np.abs(ref))


@pytest.mark.parametrize("y_scale", [1e-300, 1e-8, 1.0, 1e3, 1e300])
def test_atan2_within_2_ulp_of_the_c_library_over_many_decades(y_scale):
    rng = np.random.default_rng(7)
    n = 400_000
    y = rng.standard_normal(n) * y_scale
    x = rng.standard_normal(n) * 10.0 ** rng.uniform(-300, 300, n)
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    assert np.max(_ulps(_atan2_all(y, x), ref)) <= 2.0


def test_atan2_mostly_equals_the_c_library_bit_for_bit():
    # the octant's multiple of pi/4 is added in two parts; with only the rounded pi/4 a
    # quarter of the results are off by an ulp (74 % equal, mean 0.26 ulp; here 89 %, 0.11)
    rng = np.random.default_rng(1)
    y, x = rng.standard_normal(200_000), rng.standard_normal(200_000)
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    got = _atan2_all(y, x)
    assert np.mean(got == ref) > 0.85
    assert np.mean(_ulps(got, ref)) < 0.15


def test_atan2_within_2_ulp_near_the_axes_diagonals_and_octant_seams():
    # angles where the argument reduction switches (tan = 0.66, the diagonal, the axes)
    base = np.array([0.0, math.atan(0.66), math.pi / 4, math.pi / 2, 3 * math.pi / 4,
                     math.pi - math.atan(0.66), math.pi])
    rng = np.random.default_rng(3)
    ang = (base[:, None] + np.linspace(-1e-6, 1e-6, 20001)[None, :]).ravel()
    ang = np.concatenate([ang, -ang])
    r = 10.0 ** rng.uniform(-5, 5, ang.size)
    y, x = r * np.sin(ang), r * np.cos(ang)
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    got = _atan2_all(y, x)
    nz = ref != 0.0
    assert np.max(_ulps(got[nz], ref[nz])) <= 2.0
    assert np.all(got[~nz] == ref[~nz])


def test_atan2_within_2_ulp_where_x_plus_y_would_overflow():
    rng = np.random.default_rng(5)
    big = np.finfo(float).max
    y = big * rng.uniform(-1.0, 1.0, 50_000)
    x = big * rng.uniform(-1.0, 1.0, 50_000)
    y[:4], x[:4] = [1.7e308, 9e307, 1.5e308, -1.5e308], [1.2e308, 9.1e307, -1.0e308, 1.0e308]
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    assert np.max(_ulps(_atan2_all(y, x), ref)) <= 2.0


SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 1.0, -1.0, 1e308, -1e308, math.inf, -math.inf,
           math.nan]


@pytest.mark.parametrize("y", SPECIAL)
def test_atan2_special_values_equal_c99_with_the_sign_of_zero(y):
    x = np.array(SPECIAL)
    got = _atan2_all(np.full(x.size, y), x)
    for xi, g in zip(SPECIAL, got):
        ref = math.atan2(y, xi)
        if math.isnan(ref):
            assert math.isnan(g), (y, xi)
        else:
            assert g == ref and math.copysign(1.0, g) == math.copysign(1.0, ref), (y, xi, g)


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(finite, finite)
def test_atan2_is_odd_in_y_bounded_and_close_to_the_c_library(y, x):
    a = atan2(y, x)
    assert -math.pi <= a <= math.pi
    assert atan2(-y, x) == -a
    ref = math.atan2(y, x)
    assert abs(a - ref) <= 2.0 * np.spacing(abs(ref)) or a == ref


@numba.njit(error_model="numpy")
def _sincos_all(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s, c = np.empty(x.shape[0]), np.empty(x.shape[0])
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])
    return s, c


def _sin_cos_ref(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array([math.sin(v) for v in x]), np.array([math.cos(v) for v in x])


def _assert_within_1_ulp(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # ulps of the result, also where sin x or cos x is tiny (x next to k pi/2): fdlibm's
    # three-part reduction keeps the reduced argument to 151 bits, so its relative error
    # stays below an ulp there too (a reduction by pi/2 as one double gives 1e-16 absolute,
    # 1e-16 / 1e-18 = 100 relative). Exactly 0 (x = +-0) must come out exactly.
    s, c = _sincos_all(x)
    rs, rc = _sin_cos_ref(x)
    for got, ref in ((s, rs), (c, rc)):
        nz = ref != 0.0
        assert np.max(_ulps(got[nz], ref[nz])) <= 1.0
        assert np.all(got[~nz] == ref[~nz])
    return s, c


@pytest.mark.parametrize("scale", [1e-8, math.pi, 100.0, SINCOS_MAX])
def test_sincos_within_1_ulp_of_the_c_library_up_to_sincos_max(scale):
    x = np.random.default_rng(11).uniform(-scale, scale, 300_000)
    _assert_within_1_ulp(x)


def test_sincos_within_1_ulp_at_the_quadrant_seams():
    # the doubles nearest k pi/2 (where sin or cos is as small as 1e-18, the reduction
    # cancelling up to 80 bits of x), and the odd multiples of pi/4, where the quadrant
    # switches, with neighbours a few ulp and 1e-12 relative away; k to 1e5, sampled to 2^20
    rng = np.random.default_rng(13)
    k = np.concatenate([np.arange(-100_000, 100_001),
                        rng.integers(-2**20, 2**20, 50_000)]).astype(float)
    k = np.concatenate([k, k + 0.5])
    x = k * 1.57079632673412561417e+00 + k * 6.07710050650619224932e-11   # k pi/2
    x = x[np.abs(x) <= SINCOS_MAX]
    near = [x, np.nextafter(x, np.inf), np.nextafter(x, -np.inf),
            x + 3 * np.spacing(x), x - 3 * np.spacing(x), x * (1 + 1e-12), x * (1 - 1e-12)]
    _assert_within_1_ulp(np.concatenate(near))
    # where the result is tiny, the reduced argument itself: bit-identical
    s, c = _sincos_all(x)
    rs, rc = _sin_cos_ref(x)
    tiny_s, tiny_c = np.abs(rs) < 1e-9, np.abs(rc) < 1e-9
    assert tiny_s.sum() > 100_000 and tiny_c.sum() > 100_000
    assert np.all(s[tiny_s] == rs[tiny_s]) and np.all(c[tiny_c] == rc[tiny_c])


def test_sincos_special_values_signed_zero_infinities_nan_and_subnormals():
    x = np.array([0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, -1e-310,
                  2.2250738585072014e-308, 1e-200, -1e-20, 1e-9])
    s, c = _sincos_all(x)
    assert s[0] == 0.0 and math.copysign(1.0, s[0]) == 1.0 and c[0] == 1.0
    assert s[1] == 0.0 and math.copysign(1.0, s[1]) == -1.0 and c[1] == 1.0
    assert np.all(np.isnan(s[2:5])) and np.all(np.isnan(c[2:5]))
    assert np.all(s[5:] == x[5:]) and np.all(c[5:] == 1.0)   # sin x rounds to x below 1.8e-8
    assert sincos(-0.0) == (-0.0, 1.0) and math.copysign(1.0, sincos(-0.0)[0]) == -1.0


def test_sincos_mostly_equals_the_c_library_bit_for_bit():
    # fdlibm against glibc's correctly rounded sin and cos: 96.9 % and 96.9 % of results
    # equal on [-pi, pi], mean 0.031 ulp (all of them on [-1e-3, 1e-3]); without the
    # reduced argument's tail in the kernels 88.9 % and 84.9 %, mean 0.11 and 0.15 ulp
    rng = np.random.default_rng(1)
    x = rng.uniform(-math.pi, math.pi, 200_000)
    s, c = _sincos_all(x)
    rs, rc = _sin_cos_ref(x)
    for got, ref in ((s, rs), (c, rc)):
        assert np.mean(got == ref) > 0.96
        assert np.mean(_ulps(got, ref)) < 0.04
    x = rng.uniform(-1e-3, 1e-3, 100_000)
    assert all(np.array_equal(g, r) for g, r in zip(_sincos_all(x), _sin_cos_ref(x)))


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                    reason="checked on x86-64 (SSE2 at least: 2 lanes)")
def test_a_loop_of_sincos_vectorises():
    # why sincos exists: LLVM's loop vectoriser leaves a loop that calls the C library's sin
    # or cos scalar; this one runs in 4 lanes on AVX2/AVX-512 (<4 x double> and vmulpd,
    # vsubpd, vcmpltpd, vblendmpd on ymm), 3 to 5 times the speed of math.sin + math.cos
    @numba.njit(error_model="numpy")
    def loop(a, s, c):
        for i in range(a.shape[0]):
            s[i], c[i] = sincos(a[i])

    a = np.linspace(-4.0, 4.0, 101)
    s, c = np.empty(a.size), np.empty(a.size)
    loop(a, s, c)
    assert all(np.array_equal(g, r) for g, r in zip((s, c), _sincos_all(a)))
    ir = loop.inspect_llvm(loop.signatures[0])
    assert re.search(r"<(2|4|8) x double>", ir)
    assert not re.search(r"@(llvm\.)?(sin|cos)\b", ir)


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-SINCOS_MAX, max_value=SINCOS_MAX))
def test_sincos_is_on_the_unit_circle_odd_even_and_close_to_the_c_library(x):
    s, c = sincos(x)
    assert abs((s * s + c * c) - 1.0) <= 4.0 * np.spacing(1.0)
    assert sincos(-x) == (-s, c)
    assert abs(s - math.sin(x)) <= np.spacing(abs(math.sin(x))) or s == math.sin(x)
    assert abs(c - math.cos(x)) <= np.spacing(abs(math.cos(x)))
