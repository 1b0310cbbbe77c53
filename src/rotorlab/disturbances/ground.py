"""``ground_effect``: the rotors' extra thrust near the ground, Cheeseman and Bennett's
image-rotor model.

Cheeseman and Bennett (1955, "The effect of the ground on a helicopter rotor in forward
flight", ARC R&M 3021) model the ground as an image rotor; in hover the thrust at the same
power and rotor speed grows by ::

    T_IGE / T_OGE = 1 / (1 - (R / (4 z))^2)

with ``R`` the rotor radius and ``z`` the rotor's height above the ground. Here ``z`` is
the centre of mass's height above the ground plane, ``ground_z - p_z`` (world NED: the
ground at ``z = ground_z``), the same for the four rotors, taken no lower than ``R / 2``
(where the ratio is 4/3: the model is not meant for the rotor nearly on the ground, and
it is singular at ``z = R / 4``), and the effect is applied only below ``height_max``. Each
rotor's thrust ``k_f n^2`` (along its tilted axis, as the plant computes it) is scaled by
the ratio: the disturbance adds ``(ratio - 1)`` times the rotors' thrust and its moment
about the centre of mass (body FRD), not their drag torque. Like every disturbance it is
evaluated at the start of each plant step and held over the step; absent from a vehicle's
disturbances it adds nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..elementary import sincos
from ..group import G_EXT, G_P, G_X, at
from ..validation import real
from .base import DisturbanceSpec, add_if, own_slots, register_disturbance

SLOTS = own_slots("ground_effect")
D_RADIUS = SLOTS.add("rotor_radius", unit="m")
D_GROUND = SLOTS.add("ground_z", unit="m", doc="world NED z of the ground plane")
D_HMAX = SLOTS.add("height_max", unit="m")


@dataclass(frozen=True, kw_only=True)
class GroundEffect:
    """Cheeseman-Bennett ground effect on the rotors' thrust (module docstring).

    Attributes:
        rotor_radius: ``R``, m, positive.
        ground_z: the ground plane's world NED ``z``, m (0: the ground at the origin; the
            vehicle is above it where ``p_z < ground_z``).
        height_max: the height above the ground (m, positive) from which there is no
            effect (default: everywhere, the ratio tending to 1 with height).
    """

    rotor_radius: float = field(default=0.12, metadata={"unit": "m"})
    ground_z: float = field(default=0.0, metadata={"unit": "m"})
    height_max: float = field(default=math.inf, metadata={"unit": "m", "allow_inf": True})

    def __post_init__(self) -> None:
        n = "GroundEffect"
        object.__setattr__(self, "rotor_radius", real(n, "rotor_radius", self.rotor_radius,
                                                      positive=True))
        object.__setattr__(self, "ground_z", real(n, "ground_z", self.ground_z))
        if self.height_max != math.inf:
            object.__setattr__(self, "height_max", real(n, "height_max", self.height_max,
                                                        positive=True))

    def ratio(self, height: float) -> float:
        """``T_IGE / T_OGE`` at ``height`` m above the ground: what the compiled plug-in
        applies, in Python."""
        if not height < self.height_max:
            return 1.0
        z = max(height, 0.5 * self.rotor_radius)
        return 1.0 / (1.0 - (self.rotor_radius / (4.0 * z)) ** 2)


def _pack(config: GroundEffect, own: np.ndarray) -> None:
    own[D_RADIUS] = config.rotor_radius
    own[D_GROUND] = config.ground_z
    own[D_HMAX] = config.height_max


@jit_inline
def _thrust(G: np.ndarray, l: int, j: int) -> tuple[float, float, float, float, float,
                                                     float]:
    """Rotor ``j``'s thrust (N, body FRD) and its moment about the centre of mass (N m), as
    ``geometry.rotor_wrench`` has them without the drag torque."""
    ca, sa = G[at(G_P + L.P_ARM_COS0 + j, l)], G[at(G_P + L.P_ARM_SIN0 + j, l)]
    kf, arm = G[at(G_P + L.P_KF, l)], G[at(G_P + L.P_ARM, l)]
    n = G[at(G_X + L.ROTOR0 + j, l)]
    st, ct = sincos(G[at(G_X + L.TILT0 + j, l)])
    t = kf * n * n
    fx, fy, fz = -sa * t * st, ca * t * st, -t * ct
    ox, oy = arm * ca, arm * sa
    return fx, fy, fz, oy * fz, -ox * fz, ox * fy - oy * fx


@jit_inline
def ground_apply(t: float, G: np.ndarray, nl: int, dp: int, ds: int) -> None:
    """Add ``(ratio - 1)`` times the rotors' thrust and its moment to the body-force and
    body-moment rows of ``G_EXT`` of every lane that has this plug-in. One loop over the
    lanes, no branch; the rotors written out by hand."""
    f = G_EXT + L.EXT_FORCE_BODY0
    m = G_EXT + L.EXT_MOMENT_BODY0
    for l in range(nl):
        act = G[at(dp, l)] != 0.0
        r = G[at(dp + D_RADIUS, l)]
        h = G[at(dp + D_GROUND, l)] - G[at(G_X + L.PZ, l)]
        z = max(h, 0.5 * r)
        q = r / (4.0 * z)
        k = 1.0 / (1.0 - q * q) - 1.0
        k = k if h < G[at(dp + D_HMAX, l)] else 0.0
        a = _thrust(G, l, 0)
        b = _thrust(G, l, 1)
        c = _thrust(G, l, 2)
        d = _thrust(G, l, 3)
        add_if(G, f, l, k * (a[0] + b[0] + c[0] + d[0]), act)
        add_if(G, f + 1, l, k * (a[1] + b[1] + c[1] + d[1]), act)
        add_if(G, f + 2, l, k * (a[2] + b[2] + c[2] + d[2]), act)
        add_if(G, m, l, k * (a[3] + b[3] + c[3] + d[3]), act)
        add_if(G, m + 1, l, k * (a[4] + b[4] + c[4] + d[4]), act)
        add_if(G, m + 2, l, k * (a[5] + b[5] + c[5] + d[5]), act)


SPEC = register_disturbance(DisturbanceSpec(
    name="ground_effect", module=__name__, config=GroundEffect, slots=SLOTS,
    apply=ground_apply, pack_own=_pack,
    description="Cheeseman-Bennett ground effect on the rotors' thrust"))

__all__ = ["GroundEffect", "SPEC", "ground_apply"]
