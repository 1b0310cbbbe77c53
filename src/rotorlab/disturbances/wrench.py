"""``wrench``: a scheduled external force and torque on the body over ``[t_start, t_end)``.

``frame = "world"``: the force is along world NED axes (a gust pushing north stays north
as the vehicle turns) and the torque about world axes; ``frame = "body"``: both along body
FRD axes (a payload's push). The plant integrates a world force and a body force exactly
(``models.dynamics``); a world torque is turned into body axes at the attitude at the start
of each plant step and held over the step, an error of order ``|omega| dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..errors import ConfigError
from ..frames import world_to_body
from ..group import G_EXT, G_X, at
from ..validation import choice, real, vector
from .base import DisturbanceSpec, own_slots, register_disturbance

FRAMES = ("world", "body")
SLOTS = own_slots("wrench")
D_T_START = SLOTS.add("t_start", unit="s")
D_T_END = SLOTS.add("t_end", unit="s")
D_FORCE0 = SLOTS.add("force", 3, unit="N")
D_TORQUE0 = SLOTS.add("torque", 3, unit="N m")
D_BODY = SLOTS.add("body_frame", doc="1: force and torque in body axes")


@dataclass(frozen=True, kw_only=True)
class ScheduledWrench:
    """A constant force (N) and torque (N m) in ``frame`` over ``[t_start, t_end)`` (s)."""

    force: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "N"})
    torque: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "N m"})
    frame: str = field(default="world", metadata={"doc": "world or body"})
    t_start: float = field(default=0.0, metadata={"unit": "s"})
    t_end: float = field(default=math.inf, metadata={"unit": "s", "allow_inf": True})

    def __post_init__(self) -> None:
        n = "ScheduledWrench"
        object.__setattr__(self, "force", vector(n, "force", self.force, 3))
        object.__setattr__(self, "torque", vector(n, "torque", self.torque, 3))
        choice(n, "frame", self.frame, FRAMES)
        object.__setattr__(self, "t_start", real(n, "t_start", self.t_start,
                                                       nonneg=True))
        if self.t_end != math.inf:
            object.__setattr__(self, "t_end", real(n, "t_end", self.t_end))
        if not self.t_end > self.t_start:
            raise ConfigError(n, "t_end", f"must be after t_start = {self.t_start:g} s, "
                              f"got {self.t_end!r}")


def _pack(config: ScheduledWrench, own: np.ndarray) -> None:
    own[D_T_START], own[D_T_END] = config.t_start, config.t_end
    own[D_FORCE0:D_FORCE0 + 3] = config.force
    own[D_TORQUE0:D_TORQUE0 + 3] = config.torque
    own[D_BODY] = 1.0 if config.frame == "body" else 0.0


@jit_inline
def wrench_apply(t: float, G: np.ndarray, nl: int, dp: int, ds: int) -> None:
    """Add the wrench of every lane whose window holds ``t`` (s) to its rows ``G_EXT``."""
    for l in range(nl):
        if not (G[at(dp + D_T_START, l)] <= t < G[at(dp + D_T_END, l)]):
            continue
        fx, fy, fz = (G[at(dp + D_FORCE0, l)], G[at(dp + D_FORCE0 + 1, l)],
                      G[at(dp + D_FORCE0 + 2, l)])
        mx, my, mz = (G[at(dp + D_TORQUE0, l)], G[at(dp + D_TORQUE0 + 1, l)],
                      G[at(dp + D_TORQUE0 + 2, l)])
        if G[at(dp + D_BODY, l)] != 0.0:
            f = G_EXT + L.EXT_FORCE_BODY0
        else:
            f = G_EXT + L.EXT_FORCE_WORLD0
            mx, my, mz = world_to_body(G[at(G_X + L.QW, l)], G[at(G_X + L.QX, l)],
                                       G[at(G_X + L.QY, l)], G[at(G_X + L.QZ, l)],
                                       mx, my, mz)
        G[at(f, l)] += fx
        G[at(f + 1, l)] += fy
        G[at(f + 2, l)] += fz
        m = G_EXT + L.EXT_MOMENT_BODY0
        G[at(m, l)] += mx
        G[at(m + 1, l)] += my
        G[at(m + 2, l)] += mz


SPEC = register_disturbance(DisturbanceSpec(
    name="wrench", module=__name__, config=ScheduledWrench, slots=SLOTS, apply=wrench_apply,
    pack_own=_pack, description="scheduled external force and torque"))
