"""``linear_drag``: air drag proportional to the velocity through the air, as a disturbance
plug-in outside rotorlab.

Importing this module registers the disturbance (TOML ``[[disturbances]]`` with
``type = "linear_drag"``). World NED, SI units. On every vehicle that has it, with the
velocity ``v`` (m/s, world), the wind ``w`` (m/s, world: the air's velocity) and the
coefficient ``c`` (N per m/s):

    F = -c (v - w)         a force in the world frame, N, through the centre of mass

Like every disturbance it is evaluated at the start of each plant step and held over the
step (``disturbances.base``). A vehicle that only balances gravity then loses velocity
relative to the air as ``(1 - c dt / m)^k`` after ``k`` steps of ``dt`` seconds: the exact
decay ``exp(-c t / m)`` to first order in ``c dt / m``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab import layout as L
from rotorlab import validation as V
from rotorlab._jit import jit_inline
from rotorlab.disturbances.base import DisturbanceSpec, own_slots, register_disturbance
from rotorlab.group import G_EXT, G_X, at

# own_slots starts the layout with the "active" flag the closed loop looks at
SLOTS = own_slots("linear_drag")
D_COEFFICIENT = SLOTS.add("coefficient", unit="N/(m/s)")
D_WIND0 = SLOTS.add("wind", 3, unit="m/s", doc="world NED")


@dataclass(frozen=True, kw_only=True)
class LinearDrag:
    """Drag ``-coefficient (v - wind)`` in the world frame: ``coefficient`` in N per m/s
    (not negative), ``wind`` the air's velocity in m/s, world NED."""

    coefficient: float = field(metadata={"unit": "N/(m/s)"})
    wind: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m/s"})

    def __post_init__(self) -> None:
        V.store(self, "coefficient", V.real("LinearDrag", "coefficient", self.coefficient,
                                            nonneg=True))
        V.store(self, "wind", V.vector("LinearDrag", "wind", self.wind, 3))


def _pack(config: LinearDrag, own: np.ndarray) -> None:
    # own[0] (the active flag) is set by DisturbanceSpec.pack
    own[D_COEFFICIENT] = config.coefficient
    own[D_WIND0:D_WIND0 + 3] = config.wind


@jit_inline
def linear_drag_apply(t: float, G: np.ndarray, nl: int, dp: int, ds: int) -> None:
    """Add the drag of every lane that has it to its world-force rows of ``G_EXT`` (N);
    ``dp``: the first row of this disturbance's parameters (``ds``, its state: unused)."""
    for l in range(nl):
        if G[at(dp, l)] == 0.0:         # not this vehicle's: leave its wrench untouched
            continue
        c = G[at(dp + D_COEFFICIENT, l)]
        for k in range(3):
            v_air = G[at(G_X + L.VX + k, l)] - G[at(dp + D_WIND0 + k, l)]
            G[at(G_EXT + L.EXT_FORCE_WORLD0 + k, l)] += -c * v_air


SPEC = register_disturbance(DisturbanceSpec(
    name="linear_drag", module=__name__, config=LinearDrag, slots=SLOTS,
    apply=linear_drag_apply, pack_own=_pack,
    description="linear air drag -c (v - wind), world frame "
                "(docs/examples/linear_drag.py)"))
