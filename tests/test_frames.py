"""Rotations and attitude kinematics (``rotorlab.frames``) against docs/conventions.md."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rotorlab import frames

# Euler angles away from the +-90 deg pitch singularity of the ZYX split
ROLL = st.floats(-math.pi + 1e-6, math.pi - 1e-6)
PITCH = st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3)
YAW = st.floats(-math.pi + 1e-6, math.pi - 1e-6)
ANY_ANGLE = st.floats(-10.0, 10.0)
VEC = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array)


def _angle_diff(a: float, b: float) -> float:
    return (a - b + math.pi) % (2.0 * math.pi) - math.pi


@settings(max_examples=200, deadline=None)
@given(ANY_ANGLE, ANY_ANGLE, ANY_ANGLE)
def test_euler_to_rotation_is_orthogonal_with_det_one(phi, theta, psi):
    R = frames.euler_to_rotation(phi, theta, psi)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)


@settings(max_examples=100, deadline=None)
@given(ANY_ANGLE)
def test_elementary_rotations_are_orthogonal_with_det_one(a):
    for R in (frames.rot_x(a), frames.rot_y(a), frames.rot_z(a)):
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)


def test_elementary_rotations_are_active_right_handed():
    # a quarter turn about z carries x onto y, about x carries y onto z, about y z onto x
    h = math.pi / 2
    np.testing.assert_allclose(frames.rot_z(h) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(frames.rot_x(h) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(frames.rot_y(h) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(ANY_ANGLE, ANY_ANGLE, ANY_ANGLE)
def test_euler_to_rotation_equals_rz_ry_rx(phi, theta, psi):
    expected = frames.rot_z(psi) @ frames.rot_y(theta) @ frames.rot_x(phi)
    np.testing.assert_allclose(frames.euler_to_rotation(phi, theta, psi), expected,
                               atol=1e-13)


@settings(max_examples=200, deadline=None)
@given(ANY_ANGLE, ANY_ANGLE, ANY_ANGLE)
def test_quat_to_rotation_agrees_with_euler_to_rotation(phi, theta, psi):
    q = frames.euler_to_quat(phi, theta, psi)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(frames.quat_to_rotation(*q),
                               frames.euler_to_rotation(phi, theta, psi), atol=1e-13)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 1e-2))
def test_quat_to_rotation_normalises_and_is_a_rotation(qv):
    q = np.array(qv)
    R = frames.quat_to_rotation(*q)
    np.testing.assert_allclose(R, frames.quat_to_rotation(*(q / np.linalg.norm(q))),
                               atol=1e-13)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    # q and -q are the same rotation
    np.testing.assert_allclose(frames.quat_to_rotation(*(-q)), R, atol=1e-13)


@settings(max_examples=300, deadline=None)
@given(ROLL, PITCH, YAW)
def test_euler_quat_euler_round_trip(phi, theta, psi):
    q = frames.euler_to_quat(phi, theta, psi)
    phi2, theta2, psi2 = frames.quat_to_euler(*q)
    assert _angle_diff(phi2, phi) == pytest.approx(0.0, abs=1e-9)
    assert theta2 == pytest.approx(theta, abs=1e-9)
    assert _angle_diff(psi2, psi) == pytest.approx(0.0, abs=1e-9)


def _pitch_sine(q: np.ndarray) -> float:
    w, x, y, z = q / np.linalg.norm(q)
    return 2.0 * (w * y - x * z)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 1e-2 and abs(_pitch_sine(np.array(v))) < 1.0 - 1e-6))
def test_quat_euler_quat_round_trip_gives_the_same_rotation(qv):
    q = np.array(qv)
    e = frames.quat_to_euler(*q)
    assert -math.pi / 2 <= e[1] <= math.pi / 2
    np.testing.assert_allclose(frames.euler_to_rotation(*e), frames.quat_to_rotation(*q),
                               atol=1e-9)


def test_quat_to_euler_close_to_90_deg_pitch_gives_the_same_rotation():
    # 1e-6 rad short of gimbal lock the split is still exact enough
    for phi, psi in ((0.0, 0.0), (0.3, -0.7), (1.2, 2.0)):
        for theta in (math.pi / 2 - 1e-6, -math.pi / 2 + 1e-6):
            q = frames.euler_to_quat(phi, theta, psi)
            e = frames.quat_to_euler(*q)
            np.testing.assert_allclose(frames.euler_to_rotation(*e),
                                       frames.euler_to_rotation(phi, theta, psi), atol=1e-8)


def test_quat_to_euler_pitch_is_exact_close_to_90_deg():
    # theta = atan2(sin theta, cos theta) from the rotation matrix: to an ulp. The textbook
    # asin(sin theta) is ill-conditioned there: 1e-6 rad short of lock it is 7e-11 to
    # 1.8e-10 rad off
    asin_err = 0.0
    for phi, psi in ((0.0, 0.0), (0.3, -0.7), (1.2, 2.0)):
        for theta in (math.pi / 2 - 1e-6, -math.pi / 2 + 1e-6, math.pi / 2 - 1e-4):
            q = frames.euler_to_quat(phi, theta, psi)
            assert abs(frames.quat_to_euler(*q)[1] - theta) <= 2.3e-16
            w, x, y, z = q / np.linalg.norm(q)
            asin_err = max(asin_err, abs(math.asin(2.0 * (w * y - x * z)) - theta))
    assert asin_err > 5e-11


@pytest.mark.parametrize("q", [
    frames.euler_to_quat(0.3, math.pi / 2, -0.7),
    np.array([0.0, 1.0, 0.0, 1.0]) / math.sqrt(2.0),   # half turn about (1, 0, 1)
    frames.euler_to_quat(-1.1, -math.pi / 2, 2.5),
])
def test_quat_to_euler_at_exactly_90_deg_pitch_gives_the_same_rotation(q):
    e = frames.quat_to_euler(*q)
    assert all(math.isfinite(a) for a in e)
    assert abs(e[1]) == pytest.approx(math.pi / 2, abs=1e-7)
    np.testing.assert_allclose(frames.euler_to_rotation(*e), frames.quat_to_rotation(*q),
                               atol=1e-6)


def test_euler_rate_matrix_matches_docs_conventions():
    phi, theta = 0.4, -0.3
    sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
    W = np.array([[1, sf * tt, cf * tt], [0, cf, -sf], [0, sf / ct, cf / ct]])
    np.testing.assert_allclose(frames.euler_rate_matrix(phi, theta), W, atol=1e-15)


def _skew(a: np.ndarray) -> np.ndarray:
    """The cross-product matrix, written here independently of the library."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _rotate(R: np.ndarray, omega: np.ndarray, t: float) -> np.ndarray:
    """R(t) for a constant body rate ``omega``: R(t) = R0 expm(t S(omega))."""
    w = np.linalg.norm(omega)
    K = _skew(omega / w)
    a = w * t
    return R @ (np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K))


def _euler_of(R: np.ndarray) -> np.ndarray:
    return np.array([math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]),
                     math.atan2(R[1, 0], R[0, 0])])


@settings(max_examples=50, deadline=None)
@given(ROLL.filter(lambda a: abs(a) < 3.0), PITCH.filter(lambda a: abs(a) < 1.3),
       YAW.filter(lambda a: abs(a) < 3.0), VEC.filter(lambda v: np.linalg.norm(v) > 0.1))
def test_euler_rates_are_w_times_body_rates_along_a_rotation(phi, theta, psi, omega):
    # rotate at the constant body rate omega and differentiate the Euler angles numerically
    R0 = frames.euler_to_rotation(phi, theta, psi)
    h = 1e-6
    ep = _euler_of(_rotate(R0, omega, h))
    em = _euler_of(_rotate(R0, omega, -h))
    d = np.array([_angle_diff(ep[k], em[k]) for k in range(3)]) / (2 * h)
    W = frames.euler_rate_matrix(phi, theta)
    expected = W @ omega
    np.testing.assert_allclose(d, expected, rtol=1e-5, atol=1e-5 * (1 + np.abs(expected).max()))


@settings(max_examples=200, deadline=None)
@given(ROLL, PITCH, YAW, VEC)
def test_body_rates_from_euler_rates_inverts_w(phi, theta, psi, omega):
    dtheta = frames.euler_rate_matrix(phi, theta) @ omega
    back = frames.body_rates_from_euler_rates(phi, theta, *dtheta)
    np.testing.assert_allclose(back, omega, atol=1e-9 * (1 + np.abs(dtheta).max()))


def test_body_rates_from_euler_rates_is_paper1_eq3():
    # paper 1 eq. 3: Omega = [[1, 0, -s_theta], [0, c_phi, c_theta s_phi],
    #                          [0, -s_phi, c_theta c_phi]] dTheta
    phi, theta = 0.5, -0.8
    M = np.array([[1, 0, -math.sin(theta)],
                  [0, math.cos(phi), math.cos(theta) * math.sin(phi)],
                  [0, -math.sin(phi), math.cos(theta) * math.cos(phi)]])
    dth = np.array([0.3, -1.1, 2.0])
    np.testing.assert_allclose(frames.body_rates_from_euler_rates(phi, theta, *dth), M @ dth,
                               atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(VEC, VEC)
def test_skew_a_times_b_is_cross_product(a, b):
    S = frames.skew(a)
    np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(S, -S.T, atol=0)


@settings(max_examples=100, deadline=None)
@given(ANY_ANGLE, ANY_ANGLE, ANY_ANGLE, VEC)
def test_rotation_derivative_is_r_times_skew_of_body_rate(phi, theta, psi, omega):
    # dR/dt = R S(omega) (paper 1 eq. 1, third line): check against a central difference
    R0 = frames.euler_to_rotation(phi, theta, psi)
    if np.linalg.norm(omega) < 1e-3:
        omega = np.array([0.1, 0.2, 0.3])
    h = 1e-5
    dR = (_rotate(R0, omega, h) - _rotate(R0, omega, -h)) / (2 * h)
    np.testing.assert_allclose(dR, R0 @ frames.skew(omega),
                               atol=1e-8 * (1 + np.linalg.norm(omega)) ** 3)


@settings(max_examples=300, deadline=None)
@given(ROLL, PITCH, YAW, st.floats(0.5, 2.0))
def test_quat_to_euler_trig_gives_the_sines_and_cosines_of_its_angles(phi, theta, psi, scale):
    """The roll and pitch trig taken from the rotation matrix equals sin/cos of the angles
    returned, for quaternions of any norm."""
    q = scale * frames.euler_to_quat(phi, theta, psi)
    e = frames.quat_to_euler_trig(*q)
    assert e[0:3] == frames.quat_to_euler(*q)
    assert e[3] == pytest.approx(math.sin(e[0]), abs=1e-14)
    assert e[4] == pytest.approx(math.cos(e[0]), abs=1e-14)
    assert e[5] == pytest.approx(math.sin(e[1]), abs=1e-14)
    assert e[6] == pytest.approx(math.cos(e[1]), abs=1e-12)


def test_quat_to_euler_trig_at_gimbal_lock():
    for s in (1.0, -1.0):
        e = frames.quat_to_euler_trig(*frames.euler_to_quat(0.3, s * math.pi / 2, -0.2))
        assert e[0] == 0.0 and e[1] == s * math.pi / 2
        assert (e[3], e[4], e[5], e[6]) == (0.0, 1.0, s, 0.0)


@given(st.floats(-50.0, 50.0))
def test_wrap_angle_keeps_the_angle_and_lands_in_range(a):
    w = frames.wrap_angle(a)
    assert -math.pi <= w <= math.pi
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-12)
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-12)
    if -math.pi <= a < math.pi:
        assert w == a
