"""Backstepping sliding-mode control of the conventional quadrotor (paper 1, corrected).

For each axis with state ``(x, dx)`` and reference ``(x_d, dx_d, ddx_d)`` (eq. 20-22):

    z1 = x_d - x,     S = z2 = dx - dx_d - alpha z1,
    a  = -q sat(S) - k S + ddx_d + alpha (dx_d - dx)        (the acceleration that makes
                                                             dS/dt = -q sat(S) - k S)
    V  = z1^2 / 2 + S^2 / 2                                 (eq. 21, 25)

``sat`` is ``sign`` (the paper) or the boundary layer ``clip(S / eps, -1, 1)``. Then, in the
library's NED / FRD frames (the paper's z-up laws are the same laws under the half turn about
x, see ``geometry``), with the paper's design model eq. 9 / 17:

    T  = m (g - a_z) / (cos phi cos theta)                          (U1, eq. 27 with S_z)
    Mx = Ixx a_phi   - dtheta dpsi (Iyy - Izz)                      (U2 = Mx / d, b1 = d/Ixx)
    My = Iyy a_theta - dphi dpsi (Izz - Ixx)                        (U3 law with a3, not a4)
    Mz = Izz a_psi   - dphi dtheta (Ixx - Iyy)                      (U4: b3 = 1/Izz, x6)

The paper leaves out the x/y loops. In ``position`` mode they are the same construction on x
and y with their own gains, giving ``a_x, a_y``; eq. 19 (corrected) says the thrust direction
``R e3 = (u_x, u_y, .)`` with ``u_x = -m a_x / T``, ``u_y = -m a_y / T`` in NED, so

    phi_d   = asin(sat1(u_x sin psi_d - u_y cos psi_d))
    theta_d = asin(sat1((u_x cos psi_d + u_y sin psi_d) / cos phi_d))

both limited to ``max_tilt``; their derivatives are taken as zero in the attitude loop.
In ``attitude`` mode the roll and pitch references come from the reference directly.
Rotor speeds follow from the inverse of the geometry's mixer.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..group import G_AUX, G_C, G_CFLAGS, G_P, G_R, G_SCRATCH, G_U, G_X, at
from ..elementary import atan2
from ..frames import wrap_angle
from ..layout import CM_G, CM_IXX, CM_IYY, CM_IZZ, CM_MASS, CM_NMAX
from ..models.dynamics import attitude_state
from .allocation import FLAG_NAMES, mixer_inverse, rotor_commands
from .base import ControllerSpec, new_vector, one_lane, register_controller, unload_command

SLOTS = L.Layout("smc", start=L.CM_OWN0, capacity=L.NC)
C_MODE = SLOTS.add("mode", doc="MODE_ATTITUDE or MODE_POSITION")
C_ATT = SLOTS.add("attitude_gains", 3, doc="k, q, alpha of roll, pitch, yaw")
C_ALT = SLOTS.add("altitude_gains", 3, doc="k, q, alpha of z")
C_XY = SLOTS.add("xy_gains", 3, doc="k, q, alpha of x and y")
C_EPS = SLOTS.add("boundary_layer")
C_MAX_TILT = SLOTS.add("max_tilt", unit="rad")
C_MINV = SLOTS.add("mixer_inverse", 16, doc="4x4 row-major")
MODE_ATTITUDE, MODE_POSITION = 0, 1
AUX_NAMES = ("S_phi", "S_theta", "S_psi", "S_x", "S_y", "S_z", "lyapunov_V", "alloc_flags")
"""Diagnostics: the sliding surfaces, the Lyapunov function (eq. 21, 25), the flags."""
A_FLAGS = AUX_NAMES.index("alloc_flags")
SMC_MODES = {"attitude": MODE_ATTITUDE, "position": MODE_POSITION}


@dataclass(frozen=True)
class SMCGains:
    """Gains of one loop group.

    Attributes:
        k: gain of the sliding variable in the reaching law, 1/s.
        q: gain of the switching term ``sat(S)``, m/s^2 (rad/s^2 for the attitude loops).
        alpha: gain of the tracking error in the sliding variable, 1/s.

    ``k`` and ``alpha`` must be positive and ``q`` non-negative (as in a scenario file), else
    ``ConfigError``; Python or numpy numbers, stored as ``float``."""

    k: float
    q: float
    alpha: float

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.store(self, "k", V.real(src, "k", self.k, positive=True))
        V.store(self, "q", V.real(src, "q", self.q, nonneg=True))
        V.store(self, "alpha", V.real(src, "alpha", self.alpha, positive=True))


@dataclass(frozen=True)
class SMCConfig:
    """Backstepping SMC settings.

    Attributes:
        mode: ``"attitude"`` (roll/pitch from the reference) or ``"position"`` (x/y loops).
        attitude, altitude, xy: gains of the roll/pitch/yaw, altitude and x/y loops.
        boundary_layer: ``eps`` of ``sat(S / eps)``; 0 gives the paper's ``sign``.
        max_tilt: limit of the roll and pitch the x/y loops may ask for, rad.

    An unknown mode, gains that are not ``SMCGains``, a negative ``boundary_layer`` or a
    non-positive ``max_tilt`` raise ``ConfigError``.
    """

    mode: str = "attitude"
    attitude: SMCGains = SMCGains(5.0, 1.0, 3.0)
    altitude: SMCGains = SMCGains(5.0, 1.0, 3.0)
    xy: SMCGains = SMCGains(1.0, 0.1, 0.5)
    boundary_layer: float = 0.0
    max_tilt: float = field(default=math.radians(30.0), metadata={"deg": True})

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.choice(src, "mode", self.mode, SMC_MODES)
        for name in ("attitude", "altitude", "xy"):
            V.instance(src, name, getattr(self, name), SMCGains, "an SMCGains")
        V.store(self, "boundary_layer",
                V.real(src, "boundary_layer", self.boundary_layer, nonneg=True))
        V.store(self, "max_tilt", V.real(src, "max_tilt", self.max_tilt, positive=True))

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector designed for vehicle parameters ``P``."""
        C = new_vector(P)
        C[C_MODE] = SMC_MODES[self.mode]
        for off, g in ((C_ATT, self.attitude), (C_ALT, self.altitude), (C_XY, self.xy)):
            C[off:off + 3] = (g.k, g.q, g.alpha)
        C[C_EPS] = self.boundary_layer
        C[C_MAX_TILT] = self.max_tilt
        C[SLOTS["mixer_inverse"].slice] = mixer_inverse(P).ravel()
        return C


@jit_inline
def _sat(s: float, eps: float) -> float:
    if eps > 0.0:
        v = s / eps
        return 1.0 if v > 1.0 else (-1.0 if v < -1.0 else v)
    return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)


@jit_inline
def sliding_axis(x: float, dx: float, xd: float, dxd: float, ddxd: float, k: float,
                 q: float, alpha: float, eps: float, wrap: bool) -> tuple[float, float, float]:
    """One axis of the backstepping SMC: ``(a, S, V)`` (see the module docstring)."""
    z1 = xd - x
    if wrap:
        z1 = wrap_angle(z1)
    s = dx - dxd - alpha * z1
    a = -q * _sat(s, eps) - k * s + ddxd + alpha * (dxd - dx)
    return a, s, 0.5 * z1 * z1 + 0.5 * s * s


@jit_inline
def smc_prepare(G: np.ndarray, l: int, r: int, yaw: int) -> None:
    """Sine and cosine of the reference yaw into rows ``yaw``, ``yaw + 1`` (the C library's
    trig, kept out of ``smc_law``'s loop so that it vectorises)."""
    psi_d = G[at(r + L.R_ATT0 + 2, l)]
    G[at(yaw, l)] = math.sin(psi_d)
    G[at(yaw + 1, l)] = math.cos(psi_d)


@jit_inline
def smc_law(G: np.ndarray, l: int, x: int, r: int, p: int, c: int, u: int, aux: int,
            yaw: int) -> None:
    """Backstepping SMC for lane ``l`` of group array ``G`` (``layout.LANES``; arguments
    after ``l`` are the rows where the state, reference, parameters, controller vector,
    command, diagnostics and the reference yaw's sine and cosine (``smc_prepare``) start):
    command ``u`` and ``aux = [S_phi, S_theta, S_psi, S_x, S_y, S_z, V, flags]``."""
    m, g = G[at(c + CM_MASS, l)], G[at(c + CM_G, l)]
    ixx, iyy = G[at(c + CM_IXX, l)], G[at(c + CM_IYY, l)]
    izz = G[at(c + CM_IZZ, l)]
    eps = G[at(c + C_EPS, l)]
    phi, theta, psi, dphi, dtheta, dpsi = attitude_state(G, l, x, p)

    az, sz, vz = sliding_axis(G[at(x + L.PZ, l)], G[at(x + L.VZ, l)],
                              G[at(r + L.R_POS0 + 2, l)], G[at(r + L.R_VEL0 + 2, l)],
                              G[at(r + L.R_ACC0 + 2, l)], G[at(c + C_ALT, l)],
                              G[at(c + C_ALT + 1, l)], G[at(c + C_ALT + 2, l)], eps,
                              False)
    # cos phi cos theta = R33 = (w^2 - x^2 - y^2 + z^2) / |q|^2, no trig needed
    q0, q1 = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    q2, q3 = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    cc = (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if cc < 0.1:
        cc = 0.1
    thrust = m * (g - az) / cc

    phi_d, theta_d = G[at(r + L.R_ATT0, l)], G[at(r + L.R_ATT0 + 1, l)]
    psi_d = G[at(r + L.R_ATT0 + 2, l)]
    dphi_d, dtheta_d = G[at(r + L.R_ATT_RATE0, l)], G[at(r + L.R_ATT_RATE0 + 1, l)]
    ddphi_d, ddtheta_d = G[at(r + L.R_ATT_ACC0, l)], G[at(r + L.R_ATT_ACC0 + 1, l)]
    v_total = vz
    sx = 0.0
    sy = 0.0
    if int(G[at(c + C_MODE, l)]) == MODE_POSITION:
        kx, qx, alx = (G[at(c + C_XY, l)], G[at(c + C_XY + 1, l)],
                       G[at(c + C_XY + 2, l)])
        ax, sx, vx = sliding_axis(G[at(x + L.PX, l)], G[at(x + L.VX, l)],
                                  G[at(r + L.R_POS0, l)], G[at(r + L.R_VEL0, l)],
                                  G[at(r + L.R_ACC0, l)], kx, qx, alx, eps, False)
        ay, sy, vy = sliding_axis(G[at(x + L.PY, l)], G[at(x + L.VY, l)],
                                  G[at(r + L.R_POS0 + 1, l)],
                                  G[at(r + L.R_VEL0 + 1, l)],
                                  G[at(r + L.R_ACC0 + 1, l)], kx, qx, alx, eps, False)
        v_total += vx + vy
        t_pos = thrust if thrust > 1e-6 else 1e-6
        ux, uy = -m * ax / t_pos, -m * ay / t_pos
        sp, cp = G[at(yaw, l)], G[at(yaw + 1, l)]
        sphi = min(max(ux * sp - uy * cp, -1.0), 1.0)
        cphi = math.sqrt((1.0 - sphi) * (1.0 + sphi))      # cos phi_d >= 0
        phi_d = atan2(sphi, cphi)                           # asin(sphi)
        cphi = max(cphi, 6.123233995736766e-17)             # cos(pi/2) in doubles: finite
        sth = min(max((ux * cp + uy * sp) / cphi, -1.0), 1.0)
        theta_d = atan2(sth, math.sqrt((1.0 - sth) * (1.0 + sth)))
        lim = G[at(c + C_MAX_TILT, l)]
        phi_d = min(max(phi_d, -lim), lim)
        theta_d = min(max(theta_d, -lim), lim)
        dphi_d = dtheta_d = ddphi_d = ddtheta_d = 0.0

    k, q, al = G[at(c + C_ATT, l)], G[at(c + C_ATT + 1, l)], G[at(c + C_ATT + 2, l)]
    aphi, sphi_, vphi = sliding_axis(phi, dphi, phi_d, dphi_d, ddphi_d, k, q, al, eps, False)
    ath, sth_, vth = sliding_axis(theta, dtheta, theta_d, dtheta_d, ddtheta_d, k, q, al, eps,
                                  False)
    aps, sps, vps = sliding_axis(psi, dpsi, psi_d, G[at(r + L.R_ATT_RATE0 + 2, l)],
                                 G[at(r + L.R_ATT_ACC0 + 2, l)], k, q, al, eps, True)
    v_total += vphi + vth + vps
    mx = ixx * aphi - dtheta * dpsi * (iyy - izz)
    my = iyy * ath - dphi * dpsi * (izz - ixx)
    mz = izz * aps - dphi * dtheta * (ixx - iyy)
    flags = rotor_commands(thrust, mx, my, mz, G, l, c + C_MINV, G[at(c + CM_NMAX, l)], u)
    G[at(aux, l)], G[at(aux + 1, l)], G[at(aux + 2, l)] = sphi_, sth_, sps
    G[at(aux + 3, l)], G[at(aux + 4, l)], G[at(aux + 5, l)] = sx, sy, sz
    G[at(aux + 6, l)] = v_total
    G[at(aux + 7, l)] = flags


@jit_inline
def smc_group(G: np.ndarray, nl: int) -> None:
    """The SMC law for lanes ``0:nl`` of a group array (``rotorlab.group``)."""
    for l in range(nl):
        smc_prepare(G, l, G_R, G_SCRATCH)
    for l in range(nl):
        smc_law(G, l, G_X, G_R, G_P, G_C, G_U, G_AUX, G_SCRATCH)
        G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]


@jit_alloc
def smc_control(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray, u: np.ndarray,
                aux: np.ndarray) -> None:
    """``smc_law`` for one vehicle's 1-D state ``x``, reference ``r``, parameters ``P`` and
    controller vector ``C``: writes command ``u`` and diagnostics ``aux``."""
    G = one_lane(x, r, P, C)
    smc_group(G, 1)
    unload_command(G, u, aux)


def _design(config: SMCConfig, scenario: Any) -> dict[str, Any]:
    from ..geometry import conventional_mixer

    # sliding dynamics on S = 0: de/dt = -alpha e; reaching: dS/dt = -k S
    groups = ("attitude", "altitude", "xy")
    return {"smc": {"mode": config.mode, "boundary_layer": config.boundary_layer,
                    "max_tilt_deg": math.degrees(config.max_tilt),
                    **{g: asdict(getattr(config, g)) for g in groups}},
            "mixer": conventional_mixer(scenario.params).tolist(),
            "closed_loop_poles": {g: np.array([-getattr(config, g).alpha,
                                               -getattr(config, g).k], dtype=complex)
                                  for g in groups}}


SPEC = register_controller(ControllerSpec(
    name="smc", module=__name__, config=SMCConfig, vehicles=("conventional", "tilt_rotor"),
    law=smc_group, pack=lambda config, P: config.pack(P), slots=SLOTS, aux_names=AUX_NAMES,
    description="backstepping sliding-mode control through the conventional mixer "
                "(paper 1); flies a tilt-rotor with its tilts held at 0",
    design=_design, flags_names=FLAG_NAMES))
