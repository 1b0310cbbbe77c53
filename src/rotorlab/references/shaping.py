"""Reference shaping: a rate- and acceleration-limited path from where the vehicle starts
to a setpoint, evaluated as a function of time alone (no state), so that the compiled loop
computes it from the reference's parameter rows like any other reference.

``min_jerk``: the minimum-jerk (quintic) segment ``p(tau) = p1 + (p0 - p1) (1 - s(tau /
T))`` from the start ``p0`` to the setpoint ``p1`` (world NED, m) for ``0 <= tau <= T``,
with ``s(sigma) = 10 sigma^3 - 15 sigma^4 + 6 sigma^5``: position, velocity and acceleration
are continuous, zero velocity and acceleration at both ends. Along the straight line of
length ``D = |p1 - p0|`` the speed peaks at ``s'(1/2) D / T = 1.875 D / T`` (mid-segment)
and the acceleration at ``s''(1/2 -+ sqrt(3)/6) D / T^2 = (10 / sqrt(3)) D / T^2``; the
duration ``T = max(1.875 D / speed_max, sqrt((10 / sqrt(3)) D / acceleration_max))`` puts
the binding one of the two peaks exactly at its limit and the other within its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._jit import jit_inline
from ..validation import choice, real

SHAPING_TYPES = ("min_jerk",)
"""The shaping filters a setpoint reference offers (``[reference.shaping] type``)."""
PEAK_SPEED = 1.875
"""Largest ``ds/dsigma`` of the min-jerk profile (at ``sigma = 1/2``)."""
PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
"""Largest ``|d^2 s / d sigma^2|`` of the min-jerk profile (at ``sigma = 1/2 -+ sqrt(3)/6``)."""


@dataclass(frozen=True, kw_only=True)
class MinJerk:
    """A minimum-jerk segment from the initial position to the setpoint, as fast as the two
    limits allow (``[reference.shaping]``; module docstring: the profile and its duration).

    Attributes:
        type: the shaping filter; only ``"min_jerk"``.
        speed_max: the largest speed of the shaped reference, m/s.
        acceleration_max: the largest acceleration of the shaped reference, m/s^2.
    """

    type: str = field(default="min_jerk", metadata={"doc": "min_jerk"})
    speed_max: float = field(metadata={"unit": "m/s"})
    acceleration_max: float = field(metadata={"unit": "m/s^2"})

    def __post_init__(self) -> None:
        n = "MinJerk"
        choice(n, "type", self.type, SHAPING_TYPES)
        object.__setattr__(self, "speed_max", real(n, "speed_max", self.speed_max,
                                                   positive=True))
        object.__setattr__(self, "acceleration_max", real(
            n, "acceleration_max", self.acceleration_max, positive=True))

    def duration(self, distance: float) -> float:
        """The segment's duration ``T`` (s) over ``distance`` m (0 for no distance)."""
        if distance <= 0.0:
            return 0.0
        return max(PEAK_SPEED * distance / self.speed_max,
                   math.sqrt(PEAK_ACCELERATION * distance / self.acceleration_max))


@jit_inline
def min_jerk_profile(sigma: float) -> tuple[float, float, float]:
    """``s(sigma)``, ``ds/dsigma`` and ``d^2s/dsigma^2`` of the min-jerk profile at
    ``0 <= sigma <= 1`` (dimensionless)."""
    s2 = sigma * sigma
    u = 1.0 - sigma
    return (s2 * sigma * (10.0 + sigma * (-15.0 + 6.0 * sigma)), 30.0 * s2 * u * u,
            60.0 * sigma * u * (1.0 - 2.0 * sigma))
