"""``attitude_square``: for ``tau = t - t_start >= 0`` the enabled axes take turns, one
``period`` each (roll, then pitch, then yaw): the active axis is at ``att0 + A`` for the
first half period and ``att0 - A`` for the second; after the last axis's period the attitude
returns to ``att0`` and stays there. Derivatives of the steps are zero.

With ``shaping`` (``[reference.shaping]``, a :class:`~rotorlab.references.shaping.MinJerk`
with the attitude's limits) each step is a minimum-jerk segment instead, starting where the
step is: ``0 -> +A`` and ``-A -> 0`` over ``T1 = T(A)``, ``+A -> -A`` over ``T2 = T(2 A)``,
with the Euler rates and accelerations of the segments as the reference's feed-forward.
``T2`` must fit in half a period, so that one axis's segments do not overlap. The limits
hold per axis: where one axis returns while the next rises, the Euler rates' norm reaches
up to sqrt(2) times the limit. Without shaping the reference is the step, bit for bit."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..errors import ConfigError
from ..group import at
from ..validation import real
from .base import ReferenceBase, ReferenceSpec, register_reference
from .shaping import MinJerk, min_jerk_step, speed_binds

AXES = ("roll", "pitch", "yaw")
SLOTS = L.Layout("attitude_square", start=L.RP_OWN0, capacity=L.NRP)
RP_AMPLITUDE = SLOTS.add("amplitude", unit="rad")
RP_PERIOD = SLOTS.add("period", unit="s")
RP_AXES0 = SLOTS.add("axes", 3, doc="1/0 for roll, pitch, yaw")
RP_T_STEP = SLOTS.add("shaping_step_duration", unit="s",
                      doc="of the shaped steps by the amplitude (shaping); 0: no shaping")
RP_T_SWING = SLOTS.add("shaping_swing_duration", unit="s",
                       doc="of the shaped steps by twice the amplitude (shaping)")


@dataclass(frozen=True, kw_only=True)
class AttitudeSquare(ReferenceBase):
    """Square-wave attitude steps of ``amplitude`` (rad; ``amplitude_deg`` in files), one
    ``period`` (s) per axis in ``axes`` (a subset of roll, pitch, yaw).

    Attributes:
        shaping: each step along a min-jerk segment within the attitude's rate and
            acceleration limits (a ``MinJerk`` with ``angular_speed_max`` and
            ``angular_acceleration_max``; ``[reference.shaping]`` in files); default none:
            the steps. The position is held, so the position's limits are refused.
    """

    amplitude: float = field(metadata={"deg": True})
    period: float = field(metadata={"unit": "s"})
    axes: tuple[str, ...] = field(metadata={"doc": "subset of roll, pitch, yaw"})
    shaping: MinJerk | None = field(default=None, metadata={
        "doc": "[reference.shaping]: min-jerk attitude steps (default none: the steps)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        n = "AttitudeSquare"
        object.__setattr__(self, "amplitude", real(n, "amplitude", self.amplitude,
                                                         positive=True))
        object.__setattr__(self, "period", real(n, "period", self.period,
                                                      positive=True))
        axes = self.axes
        if (isinstance(axes, str) or not isinstance(axes, (list, tuple)) or not axes
                or any(a not in AXES for a in axes)):
            raise ConfigError(n, "axes", f"must be a non-empty list of {', '.join(AXES)}, "
                              f"got {axes!r}")
        object.__setattr__(self, "axes", tuple(axes))
        sh = self.shaping
        if sh is None:
            return
        if not isinstance(sh, MinJerk):
            raise ConfigError(n, "shaping", f"must be a MinJerk or None, got "
                              f"{type(sh).__name__}")
        if sh.shapes_position:
            raise ConfigError(n, "shaping.speed_max", "an attitude square wave holds its "
                              "position: only the attitude's speed and acceleration limits "
                              "shape it")
        swing = sh.attitude_duration(2.0 * self.amplitude)
        if swing > 0.5 * self.period:
            key = ("angular_speed_max" if speed_binds(
                2.0 * self.amplitude, sh.angular_speed_max, sh.angular_acceleration_max)
                else "angular_acceleration_max")
            raise ConfigError(n, "shaping." + key, f"too low for the period: the swing by "
                              f"twice the amplitude takes {swing:.4g} s at this limit, more "
                              f"than half the period ({0.5 * self.period:.4g} s)")


def _pack(config: AttitudeSquare, Rp: np.ndarray) -> None:
    Rp[RP_AMPLITUDE], Rp[RP_PERIOD] = config.amplitude, config.period
    for a in config.axes:
        Rp[RP_AXES0 + AXES.index(a)] = 1.0
    if config.shaping is not None:
        Rp[RP_T_STEP] = config.shaping.attitude_duration(config.amplitude)
        Rp[RP_T_SWING] = config.shaping.attitude_duration(2.0 * config.amplitude)


@jit_inline
def attitude_square_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """The square wave at ``tau >= 0`` (s) added to the base attitude in rows ``out`` (with
    shaping, each step a min-jerk segment, and the Euler rates and accelerations set)."""
    amp, period = G[at(rp + RP_AMPLITUDE, l)], G[at(rp + RP_PERIOD, l)]
    n_axes = 0
    for k in range(3):
        if G[at(rp + RP_AXES0 + k, l)] != 0.0:
            n_axes += 1
    if n_axes == 0:
        return
    t1 = G[at(rp + RP_T_STEP, l)]
    if t1 > 0.0:
        _shaped_square(tau, G, l, rp, out, amp, period, t1)
        return
    cycle = int(math.floor(tau / period))
    if cycle >= n_axes:
        return
    active = cycle
    phase = tau - cycle * period
    value = amp if phase < 0.5 * period else -amp
    j = 0
    for k in range(3):
        if G[at(rp + RP_AXES0 + k, l)] != 0.0:
            if j == active:
                G[at(out + L.R_ATT0 + k, l)] += value
            j += 1


@jit_inline
def _shaped_square(tau: float, G: np.ndarray, l: int, rp: int, out: int, amp: float,
                   period: float, t1: float) -> None:
    # each enabled axis j, from u = tau - j period: +A at u = 0 and at u = period over t1,
    # -2A at u = period / 2 over t2, each a min-jerk step (their sum is 0 once all are done)
    t2 = G[at(rp + RP_T_SWING, l)]
    half = 0.5 * period
    j = 0
    for k in range(3):
        if G[at(rp + RP_AXES0 + k, l)] != 0.0:
            u = tau - j * period
            j += 1
            if u < 0.0 or u >= period + t1:
                continue
            v0, r0, a0 = min_jerk_step(u, t1, amp)
            v1, r1, a1 = min_jerk_step(u - half, t2, -2.0 * amp)
            v2, r2, a2 = min_jerk_step(u - period, t1, amp)
            G[at(out + L.R_ATT0 + k, l)] += v0 + v1 + v2
            G[at(out + L.R_ATT_RATE0 + k, l)] = r0 + r1 + r2
            G[at(out + L.R_ATT_ACC0 + k, l)] = a0 + a1 + a2


SPEC = register_reference(ReferenceSpec(
    name="attitude_square", module=__name__, config=AttitudeSquare, slots=SLOTS,
    motion=attitude_square_motion, pack_own=_pack, tracks=False,
    description="attitude square wave, one axis after the other"))
