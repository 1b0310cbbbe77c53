"""``setpoint``: the base pose, held from t = 0 (a step from wherever the vehicle starts).

With ``shaping`` (``[reference.shaping]``, a :class:`~rotorlab.references.shaping.MinJerk`)
the position instead follows a minimum-jerk segment from the initial position (packed with
the reference when the scenario is made: ``ReferenceSpec.pack`` with ``start``) to the
setpoint, with the velocity and acceleration of the segment as the reference's
feed-forward; the attitude still steps (the reference's parameter rows hold the position's
segment only). Without shaping the reference is the step, bit for bit.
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
                        doc="of the shaped segment from t = 0; 0: no shaping")


@dataclass(frozen=True, kw_only=True)
class Setpoint(ReferenceBase):
    """Hold ``position`` (m, NED) and ``attitude`` (rad) from t = 0.

    Attributes:
        shaping: a rate- and acceleration-limited path to ``position`` from the initial
            position (a ``MinJerk``; ``[reference.shaping]`` in files); default none: the
            step.
    """

    shaping: MinJerk | None = field(default=None, metadata={
        "doc": "[reference.shaping]: a min-jerk path from the initial position (default "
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


@jit_inline
def setpoint_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """No motion without shaping (the base pose is the reference); with it, the min-jerk
    segment from ``setpoint + from`` at ``tau = 0`` to the setpoint at ``tau = T`` (s)."""
    T = G[at(rp + RP_DURATION, l)]
    if not tau < T:         # no shaping (T = 0), or the segment is over
        return
    s, ds, dds = min_jerk_profile(tau / T)
    rest, v, a = 1.0 - s, -ds / T, -dds / (T * T)
    for k in range(3):
        d = G[at(rp + RP_FROM0 + k, l)]
        G[at(out + L.R_POS0 + k, l)] += d * rest
        G[at(out + L.R_VEL0 + k, l)] = d * v
        G[at(out + L.R_ACC0 + k, l)] = d * a


SPEC = register_reference(ReferenceSpec(
    name="setpoint", module=__name__, config=Setpoint, slots=SLOTS, motion=setpoint_motion,
    pack_own=lambda config, Rp: None, pack_start=_pack_start, tracks=False,
    description="hold a pose (optionally reached along a min-jerk path: "
                "[reference.shaping])"))
