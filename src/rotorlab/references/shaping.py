"""Reference shaping: a rate- and acceleration-limited path from where the vehicle starts
to a setpoint, or between a reference's attitude steps, evaluated as a function of time
alone (no state), so that the compiled loop computes it from the reference's parameter rows
like any other reference.

``min_jerk``: the minimum-jerk (quintic) segment ``p(tau) = p1 + (p0 - p1) (1 - s(tau /
T))`` from the start ``p0`` to the setpoint ``p1`` (world NED, m) for ``0 <= tau <= T``,
with ``s(sigma) = 10 sigma^3 - 15 sigma^4 + 6 sigma^5``: position, velocity and acceleration
are continuous, zero velocity and acceleration at both ends. Along the straight line of
length ``D = |p1 - p0|`` the speed peaks at ``s'(1/2) D / T = 1.875 D / T`` (mid-segment)
and the acceleration at ``s''(1/2 -+ sqrt(3)/6) D / T^2 = (10 / sqrt(3)) D / T^2``; the
duration ``T = max(1.875 D / speed_max, sqrt((10 / sqrt(3)) D / acceleration_max))`` puts
the binding one of the two peaks exactly at its limit and the other within its own.

The attitude is shaped alike, along the straight line between two sets of Euler angles
(ZYX, rad; each angle's difference taken the shorter way round), with
``angular_speed_max`` (rad/s) and ``angular_acceleration_max`` (rad/s^2) in the same
formula: ``D`` the length of the difference of the two angle vectors (rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._jit import jit_inline
from ..errors import ConfigError
from ..validation import choice, real

SHAPING_TYPES = ("min_jerk",)
"""The shaping filters a setpoint reference offers (``[reference.shaping] type``)."""
PEAK_SPEED = 1.875
"""Largest ``ds/dsigma`` of the min-jerk profile (at ``sigma = 1/2``)."""
PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
"""Largest ``|d^2 s / d sigma^2|`` of the min-jerk profile (at ``sigma = 1/2 -+ sqrt(3)/6``)."""


def _durations(distance: float, speed_max: float,
               acceleration_max: float) -> tuple[float, float]:
    # the durations (s) that put the peak speed, and the peak acceleration, at its limit
    return (PEAK_SPEED * distance / speed_max,
            math.sqrt(PEAK_ACCELERATION * distance / acceleration_max))


def segment_duration(distance: float, speed_max: float, acceleration_max: float) -> float:
    """The min-jerk segment's duration ``T`` (s) over ``distance`` (m, or rad) with the peak
    speed at most ``speed_max`` and the peak acceleration at most ``acceleration_max`` (per
    s and per s^2 of the distance's unit); 0 for no distance."""
    if distance <= 0.0:
        return 0.0
    return max(_durations(distance, speed_max, acceleration_max))


def speed_binds(distance: float, speed_max: float, acceleration_max: float) -> bool:
    """Whether ``speed_max`` rather than ``acceleration_max`` sets ``segment_duration``."""
    by_speed, by_acceleration = _durations(distance, speed_max, acceleration_max)
    return by_speed >= by_acceleration


_PAIRS = (("speed_max", "acceleration_max"),
          ("angular_speed_max", "angular_acceleration_max"))


@dataclass(frozen=True, kw_only=True)
class MinJerk:
    """Minimum-jerk segments, as fast as the limits allow (``[reference.shaping]``; module
    docstring: the profile and its duration): the position's with ``speed_max`` and
    ``acceleration_max``, the attitude's with ``angular_speed_max`` and
    ``angular_acceleration_max``. Each pair is given whole or not at all, and at least one
    pair is given; which ones a reference uses is the reference's (a setpoint shapes its
    position and its attitude from the initial pose, an attitude square wave its steps).

    Attributes:
        type: the shaping filter; only ``"min_jerk"``.
        speed_max: the largest speed of the shaped position, m/s (default: the position
            is not shaped).
        acceleration_max: the largest acceleration of the shaped position, m/s^2.
        angular_speed_max: the largest rate of the shaped Euler angles, rad/s
            (``angular_speed_max_deg`` in files; default: the attitude is not shaped).
        angular_acceleration_max: the largest angular acceleration of the shaped Euler
            angles, rad/s^2 (``angular_acceleration_max_deg`` in files, deg/s^2).
    """

    type: str = field(default="min_jerk", metadata={"doc": "min_jerk"})
    speed_max: float | None = field(default=None, metadata={
        "unit": "m/s", "doc": "with acceleration_max: shape the position"})
    acceleration_max: float | None = field(default=None, metadata={
        "unit": "m/s^2", "doc": "with speed_max: the position's largest acceleration"})
    angular_speed_max: float | None = field(default=None, metadata={
        "deg": True, "deg_unit": "deg/s",
        "doc": "with angular_acceleration_max_deg: shape the attitude"})
    angular_acceleration_max: float | None = field(default=None, metadata={
        "deg": True, "deg_unit": "deg/s^2",
        "doc": "with angular_speed_max_deg: the Euler angles' largest acceleration"})

    def __post_init__(self) -> None:
        n = "MinJerk"
        choice(n, "type", self.type, SHAPING_TYPES)
        for pair in _PAIRS:
            given = [getattr(self, k) is not None for k in pair]
            for k, other in (pair, pair[::-1]):
                if getattr(self, other) is not None and getattr(self, k) is None:
                    raise ConfigError(n, k, "missing (a segment's speed and acceleration "
                                      "limits go together)")
            if all(given):
                for k in pair:
                    object.__setattr__(self, k, real(n, k, getattr(self, k),
                                                     positive=True))
        if self.speed_max is None and self.angular_speed_max is None:
            raise ConfigError(n, "speed_max", "missing: give speed_max and acceleration_max "
                              "(the position), or angular_speed_max and "
                              "angular_acceleration_max (the attitude), or both")

    @property
    def shapes_position(self) -> bool:
        """Whether the position limits are given."""
        return self.speed_max is not None

    def duration(self, distance: float) -> float:
        """The position segment's duration ``T`` (s) over ``distance`` m (0 for no
        distance, or without the position's limits)."""
        if self.speed_max is None or self.acceleration_max is None:
            return 0.0
        return segment_duration(distance, self.speed_max, self.acceleration_max)

    def attitude_duration(self, angle: float) -> float:
        """The attitude segment's duration ``T`` (s) over ``angle`` rad (the length of the
        Euler angles' difference; 0 for none, or without the attitude's limits)."""
        if self.angular_speed_max is None or self.angular_acceleration_max is None:
            return 0.0
        return segment_duration(angle, self.angular_speed_max, self.angular_acceleration_max)


@jit_inline
def min_jerk_profile(sigma: float) -> tuple[float, float, float]:
    """``s(sigma)``, ``ds/dsigma`` and ``d^2s/dsigma^2`` of the min-jerk profile at
    ``0 <= sigma <= 1`` (dimensionless)."""
    s2 = sigma * sigma
    u = 1.0 - sigma
    return (s2 * sigma * (10.0 + sigma * (-15.0 + 6.0 * sigma)), 30.0 * s2 * u * u,
            60.0 * sigma * u * (1.0 - 2.0 * sigma))


@jit_inline
def min_jerk_step(u: float, T: float, d: float) -> tuple[float, float, float]:
    """A step of ``d`` at ``u = 0`` shaped over ``T`` s: its value, rate and acceleration at
    ``u`` (s from the step; ``d`` and 0, 0 past ``T``, 0, 0, 0 before the step)."""
    if u < 0.0:
        return 0.0, 0.0, 0.0
    if not u < T:
        return d, 0.0, 0.0
    s, ds, dds = min_jerk_profile(u / T)
    return d * s, d * ds / T, d * dds / (T * T)
