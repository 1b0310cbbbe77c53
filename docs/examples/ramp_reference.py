"""``ramp``: a constant-velocity ramp reference, as a plug-in outside rotorlab.

Importing this module registers the reference (TOML ``type = "ramp"``). World NED, SI
units. With the base pose ``p0`` (``position``, m), ``t_start`` (s) and ``velocity`` ``v``
(m/s), for ``tau = t - t_start``:

    tau <  0:  p_ref = p0,          v_ref = 0
    tau >= 0:  p_ref = p0 + v tau,  v_ref = v,   a_ref = 0

The attitude reference is the base attitude throughout (``attitude``, rad). Before
``t_start`` the closed loop holds the base pose without calling the motion at all
(``sim.dispatch.reference_step``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab import layout as L
from rotorlab import validation as V
from rotorlab._jit import jit_inline
from rotorlab.group import at
from rotorlab.references.base import ReferenceBase, ReferenceSpec, register_reference

# the reference's own slots of the reference parameter vector, after the shared base pose
SLOTS = L.Layout("ramp", start=L.RP_OWN0, capacity=L.NRP)
RP_VEL0 = SLOTS.add("velocity", 3, unit="m/s", doc="world NED")


@dataclass(frozen=True, kw_only=True)
class Ramp(ReferenceBase):
    """Move from the base pose at constant ``velocity`` (m/s, world NED; a negative z
    climbs) from ``t_start`` (s) on."""

    velocity: tuple[float, ...] = field(metadata={"unit": "m/s"})

    def __post_init__(self) -> None:
        super().__post_init__()
        V.store(self, "velocity", V.vector("Ramp", "velocity", self.velocity, 3))


def _pack(config: Ramp, Rp: np.ndarray) -> None:
    # the base pose and t_start are packed by ReferenceSpec.pack; only our own slots here
    Rp[RP_VEL0:RP_VEL0 + 3] = config.velocity


@jit_inline
def ramp_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """The ramp at ``tau = t - t_start >= 0`` (s) added to the base pose in the reference
    rows from ``out`` (``layout.REFERENCE``) of lane ``l``; parameters from row ``rp``."""
    for k in range(3):
        v = G[at(rp + RP_VEL0 + k, l)]
        G[at(out + L.R_POS0 + k, l)] += v * tau
        G[at(out + L.R_VEL0 + k, l)] = v


SPEC = register_reference(ReferenceSpec(
    name="ramp", module=__name__, config=Ramp, slots=SLOTS, motion=ramp_motion,
    pack_own=_pack, tracks=True,
    description="constant-velocity ramp from the base pose "
                "(docs/examples/ramp_reference.py)"))
