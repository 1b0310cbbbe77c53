"""The ``ground_effect`` disturbance against Cheeseman and Bennett's closed form: the rotor
speed that hovers at height z, the lift over one step at the out-of-ground-effect hover
speed, the cut-off height, and its bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import rotorlab as rl
from rotorlab.errors import ConfigError

V = rl.load_preset("paper2-izz0571")
FREE = rl.Limits(max_position_error_m=math.inf, max_speed_m_s=math.inf)
R = 0.12


def _ratio(z: float) -> float:
    return 1.0 / (1.0 - (R / (4.0 * z)) ** 2)      # Cheeseman-Bennett, written out here


def _hover(n: float, z: float, ge: rl.GroundEffect, duration: float = 0.5) -> rl.SimResult:
    return rl.simulate(V, rl.OpenLoop(rotor_speed=(n,) * 4), rl.Setpoint(), duration=duration,
                       dt=1e-3, disturbances=(ge,), limits=FREE,
                       initial=rl.Initial(position=(0.0, 0.0, -z), rotor_speed=n),
                       output=rl.Output(sample_period=1e-3))


@pytest.mark.parametrize("z", [0.08, 0.15, 0.4])
def test_the_hover_speed_at_height_z_is_the_closed_form(z):
    ge = rl.GroundEffect(rotor_radius=R)
    n = V.hover_rotor_speed / math.sqrt(_ratio(z))  # 4 k_f n^2 ratio(z) = m g
    res = _hover(n, z, ge)
    assert res.ok
    np.testing.assert_allclose(res.position[:, 2], -z, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.velocity, 0.0, atol=1e-9)
    assert ge.ratio(z) == pytest.approx(_ratio(z), rel=1e-15)


def test_at_the_free_air_hover_speed_it_lifts_by_ratio_minus_one_g():
    z = 0.1
    res = _hover(V.hover_rotor_speed, z, rl.GroundEffect(rotor_radius=R), duration=0.002)
    dt = res.t[1] - res.t[0]
    # the extra thrust (ratio - 1) m g, upwards (NED -z), held over the step
    assert res.velocity[1, 2] == pytest.approx(-(_ratio(z) - 1.0) * V.g * dt, rel=1e-9)
    np.testing.assert_allclose(res.velocity[1, :2], 0.0, atol=1e-15)
    np.testing.assert_allclose(res.body_rates[1], 0.0, atol=1e-12)


def test_above_height_max_and_clamped_near_the_ground():
    ge = rl.GroundEffect(rotor_radius=R, height_max=0.3)
    res = _hover(V.hover_rotor_speed, 0.5, ge, duration=0.05)
    free = rl.simulate(V, rl.OpenLoop(rotor_speed=(V.hover_rotor_speed,) * 4), rl.Setpoint(),
                       duration=0.05, dt=1e-3, limits=FREE,
                       initial=rl.Initial(position=(0.0, 0.0, -0.5)),
                       output=rl.Output(sample_period=1e-3))
    np.testing.assert_array_equal(res.x, free.x)                        # no effect at all
    assert ge.ratio(0.5) == 1.0 and ge.ratio(0.29) == pytest.approx(_ratio(0.29))
    assert ge.ratio(0.01) == pytest.approx(4.0 / 3.0)                   # z taken at R / 2
    shifted = rl.GroundEffect(rotor_radius=R, ground_z=-1.0)            # a floor at 1 m up
    res = _hover(V.hover_rotor_speed / math.sqrt(_ratio(0.2)), 1.2, shifted)
    np.testing.assert_allclose(res.velocity, 0.0, atol=1e-9)


@pytest.mark.parametrize("kw, key", [({"rotor_radius": 0.0}, "rotor_radius"),
                                     ({"height_max": -1.0}, "height_max"),
                                     ({"ground_z": float("nan")}, "ground_z")])
def test_bad_input_is_one_config_error(kw, key):
    with pytest.raises(ConfigError) as e:
        rl.GroundEffect(**kw)
    assert e.value.key == key and "\n" not in str(e.value)
