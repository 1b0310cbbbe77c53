"""``helix``: for ``tau = t - t_start >= 0``,
``x = x0 + r sin(w tau)``, ``y = y0 + r (1 - cos(w tau))``, ``z = z0 - c tau`` (NED: a
positive climb rate ``c`` goes up)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..group import at
from ..validation import real
from .base import ReferenceBase, ReferenceSpec, register_reference

SLOTS = L.Layout("helix", start=L.RP_OWN0, capacity=L.NRP)
RP_RADIUS = SLOTS.add("radius", unit="m")
RP_RATE = SLOTS.add("rate", unit="rad/s")
RP_CLIMB = SLOTS.add("climb_rate", unit="m/s")


@dataclass(frozen=True, kw_only=True)
class Helix(ReferenceBase):
    """A helix from the base pose: ``radius`` (m), angular ``rate`` (rad/s), ``climb_rate``
    (m/s, up)."""

    radius: float = field(metadata={"unit": "m"})
    rate: float = field(metadata={"unit": "rad/s"})
    climb_rate: float = field(metadata={"unit": "m/s"})

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "radius", real("Helix", "radius", self.radius,
                                                      positive=True))
        object.__setattr__(self, "rate", real("Helix", "rate", self.rate))
        object.__setattr__(self, "climb_rate", real("Helix", "climb_rate",
                                                          self.climb_rate))


def _pack(config: Helix, Rp: np.ndarray) -> None:
    Rp[RP_RADIUS], Rp[RP_RATE], Rp[RP_CLIMB] = config.radius, config.rate, config.climb_rate


@jit_inline
def helix_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """The helix's motion at ``tau >= 0`` (s) added to the base pose in rows ``out``."""
    r, w, c = G[at(rp + RP_RADIUS, l)], G[at(rp + RP_RATE, l)], G[at(rp + RP_CLIMB, l)]
    s, co = math.sin(w * tau), math.cos(w * tau)
    G[at(out + L.R_POS0, l)] += r * s
    G[at(out + L.R_POS0 + 1, l)] += r * (1.0 - co)
    G[at(out + L.R_POS0 + 2, l)] -= c * tau
    G[at(out + L.R_VEL0, l)] = r * w * co
    G[at(out + L.R_VEL0 + 1, l)] = r * w * s
    G[at(out + L.R_VEL0 + 2, l)] = -c
    G[at(out + L.R_ACC0, l)] = -r * w * w * s
    G[at(out + L.R_ACC0 + 1, l)] = r * w * w * co


SPEC = register_reference(ReferenceSpec(
    name="helix", module=__name__, config=Helix, slots=SLOTS, motion=helix_motion,
    pack_own=_pack, tracks=True, description="helix: circle in x/y while climbing"))
