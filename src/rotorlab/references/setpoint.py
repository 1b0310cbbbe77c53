"""``setpoint``: the base pose, held from t = 0 (a step from wherever the vehicle starts).

With ``shaping`` (``[reference.shaping]``, a :class:`~rotorlab.references.shaping.MinJerk`)
the position instead follows a minimum-jerk segment from the initial position (packed with
the reference when the scenario is made: ``ReferenceSpec.pack`` with ``start``) to the
setpoint, with the velocity and acceleration of the segment as the reference's
feed-forward, when the shaping gives the position's limits; and the Euler angles follow
their own segment from the initial attitude, with their rates and accelerations, when it
gives the attitude's. Without shaping the reference is the step, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..errors import ConfigError
from ..group import at
from .base import ReferenceBase, ReferenceSpec, register_reference
from .shaping import MinJerk, min_jerk_profile

SLOTS = L.Layout("setpoint", start=L.RP_OWN0, capacity=L.NRP)
RP_FROM0 = SLOTS.add("shaping_from", 3, unit="m",
                     doc="start position minus the setpoint, world NED (shaping)")
RP_DURATION = SLOTS.add("shaping_duration", unit="s",
                        doc="of the shaped position segment from t = 0; 0: none")
RP_ATT_FROM0 = SLOTS.add("shaping_attitude_from", 3, unit="rad",
                         doc="start Euler angles minus the setpoint's (shaping)")
RP_ATT_DURATION = SLOTS.add("shaping_attitude_duration", unit="s",
                            doc="of the shaped attitude segment from t = 0; 0: none")


@dataclass(frozen=True, kw_only=True)
class Setpoint(ReferenceBase):
    """Hold ``position`` (m, NED) and ``attitude`` (rad) from t = 0.

    Attributes:
        shaping: a rate- and acceleration-limited path to ``position`` from the initial
            position, and to ``attitude`` from the initial attitude, for the limits it
            gives (a ``MinJerk``; ``[reference.shaping]`` in files); default none: the
            step.
    """

    shaping: MinJerk | None = field(default=None, metadata={
        "doc": "[reference.shaping]: a min-jerk path from the initial pose (default "
               "none: the step)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.shaping is not None:
            if not isinstance(self.shaping, MinJerk):
                raise ConfigError("Setpoint", "shaping", "must be a MinJerk or None, got "
                                  f"{type(self.shaping).__name__}")
            if self.t_start != 0.0:
                raise ConfigError("Setpoint", "t_start", "must be 0 with shaping (the "
                                  "shaped segment starts at t = 0 from the initial position)")


def _pack_start(config: Setpoint, Rp: np.ndarray, start: Any) -> None:
    """The shaped segment's rows of ``Rp`` from the setpoint already in ``Rp``'s base pose
    and ``start = (position, attitude)``, the initial pose (m, rad); none without shaping."""
    if config.shaping is None:
        return
    if start is None:
        raise ValueError("Setpoint with shaping: the reference vector needs the start pose "
                         "(ReferenceSpec.pack(config, start=(position, attitude)))")
    d = np.asarray(start[0], dtype=np.float64) - Rp[L.RP_POS0:L.RP_POS0 + 3]
    T = config.shaping.duration(math.sqrt(float(d @ d)))
    Rp[RP_FROM0:RP_FROM0 + 3] = d if T > 0.0 else 0.0
    Rp[RP_DURATION] = T
    # the shorter way round, and no segment for a start within rounding of the setpoint
    # (a batch's start comes back from its quaternion a few ulps off)
    e = np.asarray(start[1], dtype=np.float64) - Rp[L.RP_ATT0:L.RP_ATT0 + 3]
    e = (e + math.pi) % (2.0 * math.pi) - math.pi
    e[np.abs(e) < 1e-12] = 0.0
    T = config.shaping.attitude_duration(math.sqrt(float(e @ e)))
    Rp[RP_ATT_FROM0:RP_ATT_FROM0 + 3] = e if T > 0.0 else 0.0
    Rp[RP_ATT_DURATION] = T


@jit_inline
def _segment(tau: float, G: np.ndarray, l: int, rp_from: int, T: float, pos: int,
             vel: int, acc: int) -> None:
    # the min-jerk segment from (held value + from) at tau = 0 to the held value at tau = T
    # (s), 0 <= tau < T, added to rows pos and written to rows vel and acc
    s, ds, dds = min_jerk_profile(tau / T)
    rest, v, a = 1.0 - s, -ds / T, -dds / (T * T)
    for k in range(3):
        d = G[at(rp_from + k, l)]
        G[at(pos + k, l)] += d * rest
        G[at(vel + k, l)] = d * v
        G[at(acc + k, l)] = d * a


@jit_inline
def setpoint_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """No motion without shaping (the base pose is the reference); with it, the position's
    and the attitude's min-jerk segments from ``setpoint + from`` at ``tau = 0`` to the
    setpoint at ``tau = T`` (s, each its own ``T``; 0 for a segment not shaped)."""
    T = G[at(rp + RP_DURATION, l)]
    if tau < T:             # not: no position shaping (T = 0), or the segment is over
        _segment(tau, G, l, rp + RP_FROM0, T, out + L.R_POS0, out + L.R_VEL0,
                 out + L.R_ACC0)
    T = G[at(rp + RP_ATT_DURATION, l)]
    if tau < T:
        _segment(tau, G, l, rp + RP_ATT_FROM0, T, out + L.R_ATT0, out + L.R_ATT_RATE0,
                 out + L.R_ATT_ACC0)


SPEC = register_reference(ReferenceSpec(
    name="setpoint", module=__name__, config=Setpoint, slots=SLOTS, motion=setpoint_motion,
    pack_own=lambda config, Rp: None, pack_start=_pack_start, tracks=False,
    description="hold a pose (optionally reached along min-jerk paths: "
                "[reference.shaping])"))
