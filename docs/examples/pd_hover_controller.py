"""``pd_hover``: a PD pose controller for the tilt-rotor, as a plug-in outside rotorlab.

Importing this module registers the controller (TOML ``type = "pd_hover"``). World NED,
body FRD, Euler ZYX, SI units (``docs/conventions.md``). For each lane of a group, with the
state ``x``, the reference ``r`` and the controller's own model of the vehicle (mass ``m``,
gravity ``g``, inertia ``I``; ``layout.CONTROLLER``):

    a   = -kp_position (p - p_ref) - kd_position (v - v_ref) + a_ref      world, m/s^2
    F   = m (a - g e3)                      world force the rotors must give, N
    f   = R(q)^T F                          the same force in body axes, N
    M_i = I_i (-kp_attitude e_i - kd_attitude de_i + dd_ref_i)            body, N m
          (e: Euler angles minus the reference's, yaw wrapped; de: Euler rates' error)
    [f; M] -> rotor speeds and tilts        control.allocation.tilt_commands (A^+)

A tilt-rotor produces a body force in any direction, so the position loop needs no
attitude: with the allocation within its limits (no flag set) the vehicle's centre of mass
follows ``e'' = -kp_position e - kd_position e'`` per axis whatever its attitude does (up to
how far the body turns in a control period, over which the body force is held), and a
level vehicle stays level. A conventional quadrotor can only push along its body z axis, so
this controller declares ``vehicles=("tilt_rotor",)`` and a scenario that pairs it with a
conventional vehicle is refused when it is built.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotorlab import layout as L
from rotorlab import validation as V
from rotorlab._jit import jit_inline
from rotorlab.control.allocation import FLAG_NAMES, allocation_pinv, tilt_commands
from rotorlab.control.base import ControllerSpec, new_vector, register_controller
from rotorlab.frames import world_to_body, wrap_angle
from rotorlab.group import G_AUX, G_C, G_CFLAGS, G_P, G_R, G_U, G_X, at
from rotorlab.models.dynamics import attitude_state

# the controller's own slots of the controller vector, after the shared vehicle model
SLOTS = L.Layout("pd_hover", start=L.CM_OWN0, capacity=L.NC)
C_KP_POS = SLOTS.add("kp_position", unit="1/s^2")
C_KD_POS = SLOTS.add("kd_position", unit="1/s")
C_KP_ATT = SLOTS.add("kp_attitude", unit="1/s^2")
C_KD_ATT = SLOTS.add("kd_attitude", unit="1/s")
C_APINV = SLOTS.add("allocation_pinv", 48, doc="A^+, 8x6 row-major")

AUX_NAMES = ("Fx_cmd", "Fy_cmd", "Fz_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "alloc_flags",
             "position_error")
"""Diagnostics: the body wrench asked of the allocation (FRD, N and N m), its flags, and the
distance to the reference position (m)."""


@dataclass(frozen=True)
class PDHover:
    """Gains of the PD pose controller (``layout.NAUX`` diagnostics: ``AUX_NAMES``).

    Attributes:
        kp_position: 1/s^2.  kd_position: 1/s (per axis, world frame).
        kp_attitude: 1/s^2.  kd_attitude: 1/s (per Euler angle).

    The defaults are critically damped: natural frequency 2 rad/s for position, 10 rad/s
    for attitude. Each gain must be a positive number, else ``ConfigError``.
    """

    kp_position: float = field(default=4.0, metadata={"unit": "1/s^2"})
    kd_position: float = field(default=4.0, metadata={"unit": "1/s"})
    kp_attitude: float = field(default=100.0, metadata={"unit": "1/s^2"})
    kd_attitude: float = field(default=20.0, metadata={"unit": "1/s"})

    def __post_init__(self) -> None:
        for name in ("kp_position", "kd_position", "kp_attitude", "kd_attitude"):
            V.store(self, name, V.real("PDHover", name, getattr(self, name), positive=True))

    def pack(self, P: np.ndarray) -> np.ndarray:
        """The controller vector (``layout.NC``) designed for plant parameters ``P``."""
        C = new_vector(P)
        C[C_KP_POS], C[C_KD_POS] = self.kp_position, self.kd_position
        C[C_KP_ATT], C[C_KD_ATT] = self.kp_attitude, self.kd_attitude
        C[SLOTS["allocation_pinv"].slice] = allocation_pinv(P).ravel()
        return C


@jit_inline
def pd_hover_lane(G: np.ndarray, l: int) -> None:
    """The law for lane ``l`` of group array ``G``: command rows ``G_U``, diagnostics
    ``G_AUX``, flags ``G_CFLAGS``."""
    m, g = G[at(G_C + L.CM_MASS, l)], G[at(G_C + L.CM_G, l)]
    kp, kd = G[at(G_C + C_KP_POS, l)], G[at(G_C + C_KD_POS, l)]
    kpa, kda = G[at(G_C + C_KP_ATT, l)], G[at(G_C + C_KD_ATT, l)]
    # position loop: world acceleration, then the world force, in body axes
    ex = G[at(G_X + L.PX, l)] - G[at(G_R + L.R_POS0, l)]
    ey = G[at(G_X + L.PY, l)] - G[at(G_R + L.R_POS0 + 1, l)]
    ez = G[at(G_X + L.PZ, l)] - G[at(G_R + L.R_POS0 + 2, l)]
    ax = -kp * ex - kd * (G[at(G_X + L.VX, l)] - G[at(G_R + L.R_VEL0, l)]) \
        + G[at(G_R + L.R_ACC0, l)]
    ay = -kp * ey - kd * (G[at(G_X + L.VY, l)] - G[at(G_R + L.R_VEL0 + 1, l)]) \
        + G[at(G_R + L.R_ACC0 + 1, l)]
    az = -kp * ez - kd * (G[at(G_X + L.VZ, l)] - G[at(G_R + L.R_VEL0 + 2, l)]) \
        + G[at(G_R + L.R_ACC0 + 2, l)]
    fx, fy, fz = world_to_body(G[at(G_X + L.QW, l)], G[at(G_X + L.QX, l)],
                               G[at(G_X + L.QY, l)], G[at(G_X + L.QZ, l)],
                               m * ax, m * ay, m * (az - g))
    # attitude loop on the Euler angles and Euler rates, as the compiled controllers see them
    phi, theta, psi, dphi, dtheta, dpsi = attitude_state(G, l, G_X, G_P)
    r = G_R
    mx = G[at(G_C + L.CM_IXX, l)] * (
        -kpa * (phi - G[at(r + L.R_ATT0, l)]) - kda * (dphi - G[at(r + L.R_ATT_RATE0, l)])
        + G[at(r + L.R_ATT_ACC0, l)])
    my = G[at(G_C + L.CM_IYY, l)] * (
        -kpa * (theta - G[at(r + L.R_ATT0 + 1, l)])
        - kda * (dtheta - G[at(r + L.R_ATT_RATE0 + 1, l)]) + G[at(r + L.R_ATT_ACC0 + 1, l)])
    mz = G[at(G_C + L.CM_IZZ, l)] * (
        -kpa * wrap_angle(psi - G[at(r + L.R_ATT0 + 2, l)])
        - kda * (dpsi - G[at(r + L.R_ATT_RATE0 + 2, l)]) + G[at(r + L.R_ATT_ACC0 + 2, l)])
    flags = tilt_commands(fx, fy, fz, mx, my, mz, G, l, G_C + C_APINV,
                          G[at(G_C + L.CM_NMAX, l)], G[at(G_C + L.CM_TILT_MAX, l)], G_U)
    G[at(G_AUX, l)], G[at(G_AUX + 1, l)], G[at(G_AUX + 2, l)] = fx, fy, fz
    G[at(G_AUX + 3, l)], G[at(G_AUX + 4, l)], G[at(G_AUX + 5, l)] = mx, my, mz
    G[at(G_AUX + 6, l)] = flags
    G[at(G_AUX + 7, l)] = (ex * ex + ey * ey + ez * ez) ** 0.5
    G[at(G_CFLAGS, l)] = flags


@jit_inline
def pd_hover_group(G: np.ndarray, nl: int) -> None:
    """The law for lanes ``0:nl`` of a group array (rows in ``rotorlab.group``)."""
    for l in range(nl):
        pd_hover_lane(G, l)


SPEC = register_controller(ControllerSpec(
    name="pd_hover", module=__name__, config=PDHover, vehicles=("tilt_rotor",),
    law=pd_hover_group, pack=lambda config, P: config.pack(P), slots=SLOTS,
    aux_names=AUX_NAMES, flags_names=FLAG_NAMES,
    description="PD pose control of the tilt-rotor through the A^+ allocation "
                "(docs/examples/pd_hover_controller.py)"))
