"""``aero``: air drag on the body and on the rotors, in a constant wind with a discrete
1-cosine gust.

The air moves with the wind ``w(t)`` (m/s, world NED), plus the turbulence of the
``dryden`` disturbance where a vehicle has it::

    w(t) = wind + gust * (1 - cos(2 pi (t - gust_start) / gust_duration)) / 2
                                     for gust_start <= t < gust_start + gust_duration
    w(t) = wind                      otherwise

the discrete gust of MIL-F-8785C (sec. 3.7.5) and MIL-HDBK-1797: ``v = (v_m / 2) (1 -
cos(pi x / d_m))`` over ``0 <= x <= 2 d_m``, written in time as the vehicle meets it
(``x = V t``, so ``gust_duration = 2 d_m / V``); ``gust`` is the peak ``v_m`` per world axis.

With the velocity through the air ``v_a = R^T (v - w)`` in body axes (FRD):

* **body drag**, linear and quadratic per body axis (N, body FRD)::

      F_i = -body_linear_i v_a,i - body_quadratic_i |v_a,i| v_a,i          (i = x, y, z)

* **rotor drag** (the H-force), per rotor ``j`` at hub ``r_j`` with spin axis ``e_j``
  (``B_R_Rj e_z``: tilted by ``alpha_j``) and speed ``n_j`` (rad/s): the hub's air velocity
  ``u_j = v_a + omega x r_j`` loses its component along the axis, and ::

      F_j = -rotor_drag n_j (u_j - (u_j . e_j) e_j),     M_j = r_j x F_j

  the rotor-drag force of RotorPy's aerodynamic model (``F = -n K_d v_perp`` per rotor, from
  blade flapping and induced drag: Mahony, Kumar, Corke 2012, IEEE RAM, "Multirotor aerial
  vehicles", eq. 13), with a single in-plane coefficient; the thrust's own change with the
  air velocity (RotorPy's ``k_z`` term) is not modelled.

Like every disturbance, the forces are evaluated at the start of each plant step and held
over the step (``disturbances.base``). Off (the plug-in absent from a vehicle's
disturbances) it adds nothing and the plant is bit-identical to one without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..elementary import sincos
from ..frames import world_to_body
from ..group import G_DS, G_EXT, G_P, G_X, at
from ..validation import real, vector
from . import dryden
from .base import DisturbanceSpec, add_if, own_slots, register_disturbance

SLOTS = own_slots("aero")
D_LIN0 = SLOTS.add("body_linear", 3, unit="N/(m/s)", doc="body FRD axes")
D_QUAD0 = SLOTS.add("body_quadratic", 3, unit="N/(m/s)^2", doc="body FRD axes")
D_ROTOR = SLOTS.add("rotor_drag", unit="N/((rad/s) (m/s))")
D_WIND0 = SLOTS.add("wind", 3, unit="m/s", doc="world NED")
D_GUST0 = SLOTS.add("gust", 3, unit="m/s", doc="peak, world NED")
D_GUST_T0 = SLOTS.add("gust_start", unit="s")
D_GUST_T = SLOTS.add("gust_duration", unit="s")


@dataclass(frozen=True, kw_only=True)
class Aero:
    """Air drag in a constant wind with a 1-cosine gust (module docstring).

    Attributes:
        body_linear: linear drag coefficient per body axis (FRD), N/(m/s), not negative.
        body_quadratic: quadratic drag coefficient per body axis (FRD), N/(m/s)^2, not
            negative.
        rotor_drag: the rotors' H-force coefficient, N per (rad/s) per (m/s), not negative.
        wind: the constant wind, m/s, world NED (the air's velocity: a wind from the north
            is ``(-5, 0, 0)``).
        gust: the 1-cosine gust's peak per world axis, m/s, world NED.
        gust_start: when the gust starts, s, not negative.
        gust_duration: how long it lasts, s, positive (``2 d_m / V`` for a gust of length
            ``d_m`` met at airspeed ``V``).
    """

    body_linear: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                           metadata={"unit": "N/(m/s)"})
    body_quadratic: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                              metadata={"unit": "N/(m/s)^2"})
    rotor_drag: float = field(default=0.0, metadata={"unit": "N/((rad/s) (m/s))"})
    wind: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m/s"})
    gust: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m/s"})
    gust_start: float = field(default=0.0, metadata={"unit": "s"})
    gust_duration: float = field(default=1.0, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        n = "Aero"
        for k in ("body_linear", "body_quadratic"):
            object.__setattr__(self, k, vector(n, k, getattr(self, k), 3, nonneg=True))
        for k in ("wind", "gust"):
            object.__setattr__(self, k, vector(n, k, getattr(self, k), 3))
        object.__setattr__(self, "rotor_drag", real(n, "rotor_drag", self.rotor_drag,
                                                    nonneg=True))
        object.__setattr__(self, "gust_start", real(n, "gust_start", self.gust_start,
                                                    nonneg=True))
        object.__setattr__(self, "gust_duration", real(n, "gust_duration",
                                                       self.gust_duration, positive=True))

    def wind_at(self, t: float) -> tuple[float, float, float]:
        """The wind ``w(t)``, m/s, world NED, at time ``t`` (s): what the compiled plug-in
        computes, in Python."""
        s = t - self.gust_start
        k = 0.0
        if 0.0 <= s < self.gust_duration:
            k = 0.5 * (1.0 - math.cos(2.0 * math.pi * s / self.gust_duration))
        return tuple(w + k * g for w, g in zip(self.wind, self.gust))  # type: ignore[return-value]


def _pack(config: Aero, own: np.ndarray) -> None:
    own[D_LIN0:D_LIN0 + 3] = config.body_linear
    own[D_QUAD0:D_QUAD0 + 3] = config.body_quadratic
    own[D_ROTOR] = config.rotor_drag
    own[D_WIND0:D_WIND0 + 3] = config.wind
    own[D_GUST0:D_GUST0 + 3] = config.gust
    own[D_GUST_T0] = config.gust_start
    own[D_GUST_T] = config.gust_duration


TURBULENCE = G_DS + dryden.SPEC.state_offset + dryden.S_WIND0
"""Rows of the ``dryden`` turbulence of this step (world NED, m/s; 0 without it): that
plug-in is registered before this one, so it has drawn them when this one runs."""

SCRATCH = L.Layout("aero_scratch")
S_AIR0 = SCRATCH.add("air_velocity_body", 3, unit="m/s",
                     doc="scratch of the current step: v_a, body FRD (not carried over)")


@jit_inline
def aero_apply(t: float, G: np.ndarray, nl: int, dp: int, ds: int) -> None:
    """Add the body and rotor drag of every lane that has this plug-in to its body-force and
    body-moment rows of ``G_EXT`` (N, N m, FRD), at time ``t`` (s). Each part is a loop over
    the lanes with no branch; the rotors' part runs when a lane of the group has rotor
    drag."""
    f = G_EXT + L.EXT_FORCE_BODY0
    m = G_EXT + L.EXT_MOMENT_BODY0
    for l in range(nl):
        act = G[at(dp, l)] != 0.0
        s = t - G[at(dp + D_GUST_T0, l)]
        dur = G[at(dp + D_GUST_T, l)]
        _, c = sincos(2.0 * math.pi * min(max(s / dur, 0.0), 1.0))
        k = 0.5 * (1.0 - c) if (s >= 0.0 and s < dur) else 0.0
        # the turbulence is subtracted last: where there is none it is +0.0, and x - 0.0
        # is x bit for bit, so a run without dryden is the one before it existed
        ax = (G[at(G_X + L.VX, l)] - G[at(dp + D_WIND0, l)] - k * G[at(dp + D_GUST0, l)]
              - G[at(TURBULENCE, l)])
        ay = (G[at(G_X + L.VX + 1, l)] - G[at(dp + D_WIND0 + 1, l)]
              - k * G[at(dp + D_GUST0 + 1, l)] - G[at(TURBULENCE + 1, l)])
        az = (G[at(G_X + L.VX + 2, l)] - G[at(dp + D_WIND0 + 2, l)]
              - k * G[at(dp + D_GUST0 + 2, l)] - G[at(TURBULENCE + 2, l)])
        bx, by, bz = world_to_body(G[at(G_X + L.QW, l)], G[at(G_X + L.QX, l)],
                                   G[at(G_X + L.QY, l)], G[at(G_X + L.QZ, l)], ax, ay, az)
        G[at(ds + S_AIR0, l)] = bx
        G[at(ds + S_AIR0 + 1, l)] = by
        G[at(ds + S_AIR0 + 2, l)] = bz
        add_if(G, f, l, -G[at(dp + D_LIN0, l)] * bx - G[at(dp + D_QUAD0, l)] * abs(bx) * bx,
             act)
        add_if(G, f + 1, l,
             -G[at(dp + D_LIN0 + 1, l)] * by - G[at(dp + D_QUAD0 + 1, l)] * abs(by) * by, act)
        add_if(G, f + 2, l,
             -G[at(dp + D_LIN0 + 2, l)] * bz - G[at(dp + D_QUAD0 + 2, l)] * abs(bz) * bz, act)
    rotor = False
    for l in range(nl):
        rotor = rotor or (G[at(dp, l)] != 0.0 and G[at(dp + D_ROTOR, l)] != 0.0)
    if not rotor:
        return
    for j in range(L.NROTORS):
        for l in range(nl):
            act = G[at(dp, l)] != 0.0
            arm = G[at(G_P + L.P_ARM, l)]
            ca = G[at(G_P + L.P_ARM_COS0 + j, l)]
            sa = G[at(G_P + L.P_ARM_SIN0 + j, l)]
            rx, ry = arm * ca, arm * sa             # hub, body FRD (rz = 0)
            st, ct = sincos(G[at(G_X + L.TILT0 + j, l)])
            ex, ey, ez = sa * st, -ca * st, ct      # spin axis Rz(a) Rx(alpha) e_z
            p, q, r = (G[at(G_X + L.WX, l)], G[at(G_X + L.WX + 1, l)],
                       G[at(G_X + L.WX + 2, l)])
            ux = G[at(ds + S_AIR0, l)] - r * ry     # v_a + omega x r
            uy = G[at(ds + S_AIR0 + 1, l)] + r * rx
            uz = G[at(ds + S_AIR0 + 2, l)] + p * ry - q * rx
            dot = ux * ex + uy * ey + uz * ez
            c = -G[at(dp + D_ROTOR, l)] * G[at(G_X + L.ROTOR0 + j, l)]
            hx, hy, hz = c * (ux - dot * ex), c * (uy - dot * ey), c * (uz - dot * ez)
            add_if(G, f, l, hx, act)
            add_if(G, f + 1, l, hy, act)
            add_if(G, f + 2, l, hz, act)
            add_if(G, m, l, ry * hz, act)
            add_if(G, m + 1, l, -rx * hz, act)
            add_if(G, m + 2, l, rx * hy - ry * hx, act)


SPEC = register_disturbance(DisturbanceSpec(
    name="aero", module=__name__, config=Aero, slots=SLOTS, apply=aero_apply,
    pack_own=_pack, state=SCRATCH, description="air drag on the body and the rotors in a constant wind "
                                "with a 1-cosine gust"))

__all__ = ["Aero", "SPEC", "aero_apply"]
