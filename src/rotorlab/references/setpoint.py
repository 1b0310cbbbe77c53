"""``setpoint``: the base pose, held from t = 0 (a step from wherever the vehicle starts)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from .base import ReferenceBase, ReferenceSpec, register_reference

SLOTS = L.Layout("setpoint", start=L.RP_OWN0, capacity=L.NRP)


@dataclass(frozen=True, kw_only=True)
class Setpoint(ReferenceBase):
    """Hold ``position`` (m, NED) and ``attitude`` (rad) from t = 0."""


@jit_inline
def setpoint_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """No motion: the base pose is the reference."""


SPEC = register_reference(ReferenceSpec(
    name="setpoint", module=__name__, config=Setpoint, slots=SLOTS, motion=setpoint_motion,
    pack_own=lambda config, Rp: None, tracks=False, description="hold a pose"))
