"""``circle`` (paper 2 eq. 26): for ``tau = t - t_start >= 0``,
``x = x0 + r sin(2 pi tau / T)``, ``y = y0 + r cos(2 pi tau / T) - r``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..group import at
from ..validation import real
from .base import ReferenceBase, ReferenceSpec, register_reference

SLOTS = L.Layout("circle", start=L.RP_OWN0, capacity=L.NRP)
RP_RADIUS = SLOTS.add("radius", unit="m")
RP_PERIOD = SLOTS.add("period", unit="s")


@dataclass(frozen=True, kw_only=True)
class Circle(ReferenceBase):
    """A circle of ``radius`` (m) flown once per ``period`` (s) from the base pose."""

    radius: float = field(metadata={"unit": "m"})
    period: float = field(metadata={"unit": "s"})

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "radius", real("Circle", "radius", self.radius,
                                                      positive=True))
        object.__setattr__(self, "period", real("Circle", "period", self.period,
                                                      positive=True))


def _pack(config: Circle, Rp: np.ndarray) -> None:
    Rp[RP_RADIUS], Rp[RP_PERIOD] = config.radius, config.period


@jit_inline
def circle_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """The circle's motion at ``tau >= 0`` (s) added to the base pose in rows ``out``."""
    r, w = G[at(rp + RP_RADIUS, l)], 2.0 * math.pi / G[at(rp + RP_PERIOD, l)]
    s, co = math.sin(w * tau), math.cos(w * tau)
    G[at(out + L.R_POS0, l)] += r * s
    G[at(out + L.R_POS0 + 1, l)] += r * co - r
    G[at(out + L.R_VEL0, l)] = r * w * co
    G[at(out + L.R_VEL0 + 1, l)] = -r * w * s
    G[at(out + L.R_ACC0, l)] = -r * w * w * s
    G[at(out + L.R_ACC0 + 1, l)] = -r * w * w * co


SPEC = register_reference(ReferenceSpec(
    name="circle", module=__name__, config=Circle, slots=SLOTS, motion=circle_motion,
    pack_own=_pack, tracks=True, description="circle of paper 2 eq. 26"))
