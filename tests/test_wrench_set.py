"""The attainable wrench set (``rotorlab.control.wrench_set``, ``rotorlab design NAME
--wrench-set``) against an independent wrench map: each rotor's force and moment computed
here from its hub and frame (``geometry.rotor_frames``), thrust ``-k_f n^2`` along the
rotor axis and drag torque ``s k_m n^2`` about it, not from ``geometry.wrench_matrix``.

* every drawn boundary point is attainable: the actuators the module gives for it are
  within the limits and produce it (and the held components) through that map;
* every point 1 % beyond the boundary (scaled away from the hover point) is not: for the
  conventional quadrotor the four rotors' ``n^2`` that would give it are unique and leave
  ``[0, rotor_speed_max^2]``; for the tilt-rotor a separating hyperplane ``c`` is found
  here with ``c . w_out > max over all actuator settings of c . w``, that maximum taken in
  closed form over each rotor's speed and tilt range;
* the hover wrench is inside every slice, and the extreme thrusts are the analytic ones.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import rotorlab as rl
from rotorlab.control.wrench_set import FORCE_PLANES, MOMENT_PLANES, wrench_set
from rotorlab.geometry import layout_geometry, rotor_frames
from rotorlab.layout import WRENCH_NAMES

from cli_call import call


def _rotor_wrench(v: rl.VehicleParams, i: int, n: float, alpha: float) -> np.ndarray:
    """Rotor ``i``'s body wrench (N, N m, FRD) at speed ``n`` (rad/s) and tilt ``alpha``."""
    geo = layout_geometry(v.layout, v.arm_length)
    tilts = np.zeros(4)
    tilts[i] = alpha
    hubs, frames = rotor_frames(geo, tilts)
    axis = frames[i][:, 2]                              # the rotor's z axis, body frame
    f = -v.k_f * n * n * axis
    m = np.cross(hubs[i], f) + geo.spins[i] * v.k_m * n * n * axis
    return np.concatenate([f, m])


def _wrench(v: rl.VehicleParams, n: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    return sum(_rotor_wrench(v, i, n[i], alpha[i]) for i in range(4))


def _support(v: rl.VehicleParams, c: np.ndarray) -> float:
    """``max c . w`` over every actuator setting, exactly: per rotor, ``c . w_i`` is
    ``n^2 (a cos(alpha) + b sin(alpha))``, largest at the tilt nearest ``atan2(b, a)``
    within the limits, and at full speed when positive, else at rest."""
    total = 0.0
    for i in range(4):
        a = c @ _rotor_wrench(v, i, 1.0, 0.0)
        b = c @ _rotor_wrench(v, i, 1.0, math.pi / 2) if v.tilt_max > 0 else 0.0
        cands = [math.atan2(b, a), v.tilt_max, -v.tilt_max]
        best = max(a * math.cos(t) + b * math.sin(t) for t in np.clip(cands, -v.tilt_max,
                                                                        v.tilt_max))
        total += max(best, 0.0) * v.rotor_speed_max ** 2
    return total


def _full(s, point: np.ndarray) -> np.ndarray:
    w = s.held.copy()
    w[[WRENCH_NAMES.index(a) for a in s.axes]] = point
    return w


@pytest.fixture(scope="module")
def tilt():
    v = rl.load_preset("paper2")
    return v, wrench_set(v, directions=24)


@pytest.fixture(scope="module")
def quad():
    v = rl.load_preset("paper1")
    return v, wrench_set(v)


def _scale(v: rl.VehicleParams) -> np.ndarray:
    f = 4 * v.k_f * v.rotor_speed_max ** 2
    return np.array([f, f, f, f * v.arm_length, f * v.arm_length, f * v.arm_length])


@pytest.mark.parametrize("which", ["tilt", "quad"])
def test_every_boundary_point_is_attainable_within_the_limits(which, request) -> None:
    v, ws = request.getfixturevalue(which)
    assert [s.axes for s in ws.force] == list(FORCE_PLANES)
    assert [s.axes for s in ws.moment] == list(MOMENT_PLANES)
    for s in ws.force + ws.moment:
        assert len(s.boundary) >= 1
        assert np.all(s.rotor_speed >= 0.0) and np.all(s.rotor_speed <= v.rotor_speed_max)
        assert np.all(np.abs(s.tilt) <= v.tilt_max)
        for p, n, a in zip(s.boundary, s.rotor_speed, s.tilt):
            np.testing.assert_allclose(_wrench(v, n, a), _full(s, p), rtol=0,
                                       atol=1e-7 * _scale(v).max())


def test_points_one_percent_beyond_the_conventional_polytope_are_not_attainable(quad):
    v, ws = quad
    M = np.column_stack([_wrench(v, np.eye(4)[i], np.zeros(4)) for i in range(4)])  # per n^2
    for s in ws.force + ws.moment:
        h = s.hover_point
        for p in s.boundary:
            if np.allclose(p, h, atol=1e-12):
                continue                    # the Fx-Fy slice is the hover point alone
            w = _full(s, h + 1.01 * (p - h))
            n2, *_ = np.linalg.lstsq(M, w, rcond=None)
            exact = np.allclose(M @ n2, w, atol=1e-9 * _scale(v).max())
            # the four n^2 that give it are unique (M has rank 4): outside the box, or none
            assert not exact or n2.min() < -1e-9 * v.rotor_speed_max ** 2 or \
                n2.max() > (1 + 1e-9) * v.rotor_speed_max ** 2, (s.axes, p)


@pytest.mark.parametrize("which", ["tilt", "quad"])
def test_points_one_percent_beyond_the_boundary_are_separated_from_the_set(which, request):
    # each boundary point b comes with a direction c; checked here against the support
    # function computed independently: max c.w over the set is c.b (b is on the boundary
    # of the whole 6-D set), and c.w_out exceeds it (w_out is not attainable)
    v, ws = request.getfixturevalue(which)
    sc = _scale(v)
    checked = 0
    for s in ws.force + ws.moment:
        h = s.hover_point
        for p, c in zip(s.boundary, s.normals):
            top = _support(v, c)
            tol = 1e-7 * (np.abs(c) @ sc)
            assert abs(top - c @ _full(s, p)) <= tol, (s.axes, p)
            if np.allclose(p, h, atol=1e-12):
                continue
            w_out = _full(s, h + 1.01 * (p - h))
            assert c @ w_out > top + tol, (s.axes, p)
            checked += 1
    assert checked >= (40 if which == "tilt" else 14)   # of 6 x 24 directions; 14 vertices


def _inside(poly: np.ndarray, q: np.ndarray) -> bool:
    """``q`` strictly inside the counter-clockwise convex polygon ``poly``."""
    e = np.roll(poly, -1, axis=0) - poly
    r = q - poly
    return bool(np.all(e[:, 0] * r[:, 1] - e[:, 1] * r[:, 0] > 0.0))


def test_hover_is_inside_and_the_thrust_range_is_the_analytic_one(tilt, quad) -> None:
    for v, ws in (tilt, quad):
        full = 4 * v.k_f * v.rotor_speed_max ** 2         # N: four rotors at full speed, up
        np.testing.assert_allclose(ws.hover, [0, 0, -v.mass * v.g, 0, 0, 0], atol=1e-12)
        for s in ws.force + ws.moment:
            if len(s.boundary) >= 3:
                assert _inside(s.boundary, s.hover_point), (v.name, s.axes)
        fz = ws.force[1].boundary[:, 1]                    # the Fx-Fz slice
        np.testing.assert_allclose([fz.min(), fz.max()], [-full, 0.0], rtol=1e-7,
                                   atol=1e-9 * full)
    _, q = quad
    # a conventional rotor cannot push sideways: Fx-Fy is the hover point, Fx-Fz a segment
    assert len(q.force[0].boundary) == 1 and len(q.force[1].boundary) == 2
    np.testing.assert_allclose(q.force[1].boundary[:, 0], 0.0, atol=1e-12)
    assert all(s.method == "polytope" for s in q.force + q.moment)
    assert all(s.method == "convex program" for s in tilt[1].force + tilt[1].moment)


def test_the_command_writes_the_pngs_and_prints_their_paths(capsys, tmp_path: Path) -> None:
    rc, out, err = call(capsys, "design", "smc-waypoint", "--wrench-set", "--out",
                        str(tmp_path))
    assert rc == 0, err
    paths = out.split()
    assert [Path(p).name for p in paths] == ["wrench_set_force.png", "wrench_set_moment.png",
                                             "wrench_set.json"]
    for p in paths[:2]:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import json

    data = json.loads(Path(paths[2]).read_text())
    assert data["kind"] == "conventional"
    np.testing.assert_allclose(data["moment"][0]["boundary"],
                               wrench_set(rl.load_preset("paper1")).moment[0].boundary)


@pytest.mark.parametrize("argv, key", [
    (["design", "smc-waypoint", "--out", "x"], "--out"),
    (["design", "smc-waypoint", "--wrench-set", "--json"], "--json"),
])
def test_the_command_refuses_options_that_do_not_go_together(capsys, argv, key) -> None:
    rc, out, err = call(capsys, *argv)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and key in err


def test_bad_arguments_are_one_line_config_errors() -> None:
    v = rl.load_preset("paper1")
    with pytest.raises(rl.ConfigError, match="wrench_set: directions"):
        wrench_set(rl.load_preset("paper2"), directions=4)
    with pytest.raises(rl.ConfigError, match="wrench_set: attitude"):
        wrench_set(v, attitude=(0.3, 0.0, 0.0))    # a conventional rotor cannot push sideways
