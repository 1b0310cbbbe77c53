"""rotorlab's inlined atan2 against the C library's (math.atan2), which it replaces in the
kernels: within 2 ulp everywhere, and exactly C99's results at the special values."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rotorlab.elementary import atan2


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
