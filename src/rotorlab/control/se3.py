"""Geometric tracking control on SE(3) of the conventional quadrotor (Lee, Leok, McClamroch
2010, "Geometric tracking control of a quadrotor UAV on SE(3)": its thrust and moment laws
with its desired attitude from the position loop and a heading, position mode).

Frames. The paper takes the inertial ``e3`` pointing down, gravity ``+g e3``, the thrust
``-f R e3`` and ``R`` from the body to the inertial frame, body axes ``b1`` forward and
``b3`` down: its equations are written in NED / FRD already, and carry over to
``docs/conventions.md``'s frames without a change of sign (``R`` is
``rotorlab.frames.quat_to_rotation`` of the state's quaternion, ``Omega`` the body rates).
Only its rotor numbering and its mixer are not used: ``f`` and ``M`` go
through this vehicle's own inverse mixer (``allocation.rotor_commands``).

Law (position mode), with ``e_x = x - x_d``, ``e_v = v - v_d`` (world NED):

    A     = -k_x e_x - k_v e_v - m g e3 + m a_d
    f     = -A . R e3,                 held within thrust_range (the rotors only push)
    b3d   = -A / |A|,   b1d = [cos psi_d, sin psi_d, 0],
    b2d   = b3d x b1d / |b3d x b1d|,   R_d = [b2d x b3d, b2d, b3d]
    e_R   = 1/2 (R_d^T R - R^T R_d)^v,  e_Omega = Omega - R^T R_d Omega_d
    M     = -k_R e_R - k_Omega e_Omega + Omega x J Omega
    Psi   = 1/2 tr(I - R_d^T R)        (the paper's attitude error function)

``Omega_d`` and its derivative are taken as zero (the paper differentiates ``R_d`` along
the trajectory; the references here give no jerk or snap), so the law regulates poses and
tracks positions through ``a_d``. Attitude mode (the paper's attitude-controlled flight):
``R_d`` is the reference attitude (Euler ZYX) and ``A`` keeps only its vertical part, so
``f`` holds the altitude along the body's axis.

The paper's gains are scalars; here ``k_x = m k_x'``, ``k_v = m k_v'`` and
``k_R = J_min k_R'``, ``k_Omega = J_min k_Omega'`` with ``J_min`` the smallest principal
inertia of the design model, so one config serves vehicles of any size. The paper's own
values (``k_x = 16 m``, ``k_v = 5.6 m``, ``k_R = 8.81``, ``k_Omega = 2.54`` for
``J = diag(0.0820, 0.0845, 0.1377)``, that is ``k_x' = 16``, ``k_v' = 5.6``,
``k_R' = 107.4``, ``k_Omega' = 31.0``: ``PAPER_GAINS``) put the slower attitude pole of a
``J_min`` axis at -4 1/s, no faster than the position loop (poles of modulus 4 1/s): on
paper 1's vehicle they flip it on ``smc-waypoint``'s 3.7 m step and leave it swaying on a
0.4 m one (measured). The defaults are rotorlab's: ``k_x' = 4``, ``k_v' = 3`` (position
poles -1.5 +- 1.3j 1/s), ``k_R' = 250``, ``k_Omega' = 30`` (attitude poles -15 +- 5j 1/s on
a ``J_min`` axis). Psi < 2 (an attitude error below 180 deg) is the paper's region of
attraction of the attitude dynamics ("almost global"); with ``R_d`` held (attitude mode,
a constant reference) ``W = k_R Psi + Omega . J Omega / 2`` cannot grow:
``dW/dt = -k_Omega |Omega|^2`` (the paper's attitude Lyapunov function without its cross
term).

The least thrust (``thrust_range``) keeps the mixer's moment authority while the vehicle is
upside down, where the paper's ``f`` is negative (its model pushes both ways).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..elementary import sincos
from ..group import G_AUX, G_C, G_CFLAGS, G_R, G_U, G_X, at
from ..layout import CM_G, CM_IXX, CM_IYY, CM_IZZ, CM_MASS, CM_NMAX
from .allocation import FLAG_NAMES, mixer_inverse, rotor_commands
from .base import ControllerSpec, new_vector, one_lane, register_controller, unload_command
from .pid import check, max_thrust, thrust_bounds

SLOTS = L.Layout("se3", start=L.CM_OWN0, capacity=L.NC)
C_KX = SLOTS.add("k_x", unit="N/m")
C_KV = SLOTS.add("k_v", unit="N s/m")
C_KR = SLOTS.add("k_R", unit="N m/rad")
C_KW = SLOTS.add("k_Omega", unit="N m s/rad")
C_TRANGE = SLOTS.add("thrust_range", 2, unit="N", doc="least and largest thrust")
C_MODE = SLOTS.add("mode", doc="MODE_POSITION or MODE_ATTITUDE")
C_MINV = SLOTS.add("mixer_inverse", 16, doc="4x4 row-major")
MODE_POSITION, MODE_ATTITUDE = 0, 1
SE3_MODES = {"position": MODE_POSITION, "attitude": MODE_ATTITUDE}

AUX_NAMES = ("thrust_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "Psi", "e_R_norm", "e_Omega_norm",
             "alloc_flags")
"""Diagnostics: the thrust (N) and body moment (N m, FRD) commanded, the attitude error
function ``Psi``, the norms of ``e_R`` and ``e_Omega`` (rad/s), the allocation flags."""
A_FLAGS = AUX_NAMES.index("alloc_flags")

PAPER_J_MIN = 0.0820
"""The smallest principal inertia of the paper's vehicle, kg m^2."""
PAPER_GAINS = {"k_x": 16.0, "k_v": 5.6, "k_r": 8.81 / PAPER_J_MIN,
               "k_omega": 2.54 / PAPER_J_MIN}
"""The paper's gains as this module's config keys (module docstring)."""


@dataclass(frozen=True)
class SE3Config:
    """Gains of the geometric controller (module docstring).

    Attributes:
        mode: ``"position"`` (the paper's position-controlled flight) or ``"attitude"``
            (``R_d`` from the reference attitude, the thrust holding the altitude).
        k_x: position gain per unit mass, 1/s^2 (the paper's ``k_x / m``).
        k_v: velocity gain per unit mass, 1/s (``k_v / m``).
        k_r: attitude gain per unit of the smallest inertia, 1/s^2 (``k_R / J_min``).
        k_omega: rate gain per unit of the smallest inertia, 1/s (``k_Omega / J_min``).
        thrust_range: least and largest thrust, fractions of the vehicle's largest total
            thrust ``4 k_f n_max^2`` (``0 < least < largest <= 1``).

    Defaults: rotorlab's (module docstring; the paper's are ``PAPER_GAINS``). Gains must be
    positive, else a one-line ``ConfigError``.
    """

    mode: str = "position"
    k_x: float = 4.0
    k_v: float = 3.0
    k_r: float = 250.0
    k_omega: float = 30.0
    thrust_range: tuple[float, ...] = (0.125, 1.0)

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.choice(src, "mode", self.mode, SE3_MODES)
        for name in ("k_x", "k_v", "k_r", "k_omega"):
            V.store(self, name, V.real(src, name, getattr(self, name), positive=True))
        V.store(self, "thrust_range", thrust_bounds(src, self.thrust_range))

    def gains(self, mass: float, j_min: float) -> tuple[float, float, float, float]:
        """The paper's scalars ``(k_x, k_v, k_R, k_Omega)`` for a vehicle (kg, kg m^2)."""
        return (self.k_x * mass, self.k_v * mass, self.k_r * j_min, self.k_omega * j_min)

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector designed for vehicle parameters ``P``."""
        C = new_vector(P)
        j_min = min(P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ])
        C[C_KX], C[C_KV], C[C_KR], C[C_KW] = self.gains(P[L.P_MASS], j_min)
        C[C_TRANGE:C_TRANGE + 2] = np.array(self.thrust_range) * max_thrust(P[L.P_KF],
                                                                           P[L.P_NMAX])
        C[C_MODE] = SE3_MODES[self.mode]
        C[C_MINV:C_MINV + 16] = mixer_inverse(P).ravel()
        return C


@jit_inline
def _cross(ax: float, ay: float, az: float, bx: float, by: float,
           bz: float) -> tuple[float, float, float]:
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@jit_inline
def se3_law(G: np.ndarray, l: int, x: int, r: int, c: int, u: int, aux: int) -> None:
    """The geometric controller for lane ``l`` of group array ``G`` (rows where the state,
    reference, controller vector, command and diagnostics start): command ``u``,
    ``aux = [f, Mx, My, Mz, Psi, |e_R|, |e_Omega|, flags]``."""
    m, g = G[at(c + CM_MASS, l)], G[at(c + CM_G, l)]
    kx, kv = G[at(c + C_KX, l)], G[at(c + C_KV, l)]
    kr, kw = G[at(c + C_KR, l)], G[at(c + C_KW, l)]
    attitude_mode = G[at(c + C_MODE, l)] == MODE_ATTITUDE
    ex = G[at(x + L.PX, l)] - G[at(r + L.R_POS0, l)]
    ey = G[at(x + L.PY, l)] - G[at(r + L.R_POS0 + 1, l)]
    ez = G[at(x + L.PZ, l)] - G[at(r + L.R_POS0 + 2, l)]
    evx = G[at(x + L.VX, l)] - G[at(r + L.R_VEL0, l)]
    evy = G[at(x + L.VY, l)] - G[at(r + L.R_VEL0 + 1, l)]
    evz = G[at(x + L.VZ, l)] - G[at(r + L.R_VEL0 + 2, l)]
    hz = 0.0 if attitude_mode else 1.0
    a1 = hz * (-kx * ex - kv * evx + m * G[at(r + L.R_ACC0, l)])
    a2 = hz * (-kx * ey - kv * evy + m * G[at(r + L.R_ACC0 + 1, l)])
    a3 = -kx * ez - kv * evz - m * g + m * G[at(r + L.R_ACC0 + 2, l)]
    # R of the state's quaternion (any norm), body to world
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    s = 1.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    r11 = (qw * qw + qx * qx - qy * qy - qz * qz) * s
    r12 = 2.0 * (qx * qy - qw * qz) * s
    r13 = 2.0 * (qx * qz + qw * qy) * s
    r21 = 2.0 * (qx * qy + qw * qz) * s
    r22 = (qw * qw - qx * qx + qy * qy - qz * qz) * s
    r23 = 2.0 * (qy * qz - qw * qx) * s
    r31 = 2.0 * (qx * qz - qw * qy) * s
    r32 = 2.0 * (qy * qz + qw * qx) * s
    r33 = (qw * qw - qx * qx - qy * qy + qz * qz) * s
    f = min(max(-(a1 * r13 + a2 * r23 + a3 * r33), G[at(c + C_TRANGE, l)]),
            G[at(c + C_TRANGE + 1, l)])
    # the desired attitude: position mode from -A and the heading
    sp, cp = sincos(G[at(r + L.R_ATT0 + 2, l)])
    na = math.sqrt(a1 * a1 + a2 * a2 + a3 * a3)
    na = na if na > 1e-12 else 1e-12
    b3x, b3y, b3z = -a1 / na, -a2 / na, -a3 / na
    cx, cy, cz = _cross(b3x, b3y, b3z, cp, sp, 0.0)
    nc = math.sqrt(cx * cx + cy * cy + cz * cz)
    nc = nc if nc > 1e-12 else 1e-12
    b2x, b2y, b2z = cx / nc, cy / nc, cz / nc
    b1x, b1y, b1z = _cross(b2x, b2y, b2z, b3x, b3y, b3z)
    if attitude_mode:   # the reference attitude, R = Rz(psi) Ry(theta) Rx(phi)
        sf, cf = sincos(G[at(r + L.R_ATT0, l)])
        st, ct = sincos(G[at(r + L.R_ATT0 + 1, l)])
        b1x, b1y, b1z = cp * ct, sp * ct, -st
        b2x, b2y, b2z = cp * st * sf - sp * cf, sp * st * sf + cp * cf, ct * sf
        b3x, b3y, b3z = cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf
    # S = R_d^T R (rows: b1d, b2d, b3d dotted with R's columns)
    s11 = b1x * r11 + b1y * r21 + b1z * r31
    s12 = b1x * r12 + b1y * r22 + b1z * r32
    s13 = b1x * r13 + b1y * r23 + b1z * r33
    s21 = b2x * r11 + b2y * r21 + b2z * r31
    s22 = b2x * r12 + b2y * r22 + b2z * r32
    s23 = b2x * r13 + b2y * r23 + b2z * r33
    s31 = b3x * r11 + b3y * r21 + b3z * r31
    s32 = b3x * r12 + b3y * r22 + b3z * r32
    s33 = b3x * r13 + b3y * r23 + b3z * r33
    erx, ery, erz = 0.5 * (s32 - s23), 0.5 * (s13 - s31), 0.5 * (s21 - s12)
    wx, wy, wz = G[at(x + L.WX, l)], G[at(x + L.WY, l)], G[at(x + L.WZ, l)]
    jx, jy, jz = G[at(c + CM_IXX, l)], G[at(c + CM_IYY, l)], G[at(c + CM_IZZ, l)]
    gx, gy, gz = _cross(wx, wy, wz, jx * wx, jy * wy, jz * wz)
    mx = -kr * erx - kw * wx + gx
    my = -kr * ery - kw * wy + gy
    mz = -kr * erz - kw * wz + gz
    flags = rotor_commands(f, mx, my, mz, G, l, c + C_MINV, G[at(c + CM_NMAX, l)], u)
    G[at(aux, l)], G[at(aux + 1, l)], G[at(aux + 2, l)], G[at(aux + 3, l)] = f, mx, my, mz
    G[at(aux + 4, l)] = 0.5 * (3.0 - s11 - s22 - s33)
    G[at(aux + 5, l)] = math.sqrt(erx * erx + ery * ery + erz * erz)
    G[at(aux + 6, l)] = math.sqrt(wx * wx + wy * wy + wz * wz)
    G[at(aux + 7, l)] = flags


@jit_inline
def se3_group(G: np.ndarray, nl: int) -> None:
    """The geometric controller for lanes ``0:nl`` of a group array."""
    for l in range(nl):
        se3_law(G, l, G_X, G_R, G_C, G_U, G_AUX)
        G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]


@jit_alloc
def se3_control(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray, u: np.ndarray,
                aux: np.ndarray) -> None:
    """``se3_group`` for one vehicle's state ``x``, reference ``r``, parameters ``P`` and
    controller vector ``C``: writes command ``u`` and diagnostics ``aux``."""
    G = one_lane(x, r, P, C)
    se3_group(G, 1)
    unload_command(G, u, aux)


def hover_poles(config: SE3Config, vehicle: Any) -> dict[str, np.ndarray]:
    """Poles (1/s) of the law's linear closed loop about level hover (no limit active):
    ``z``: ``m s^2 + k_v s + k_x``; ``yaw``: ``J_z s^2 + k_Omega s + k_R``; ``x`` and ``y``:
    each the 4th-order loop of position and pitch (roll) through ``ddx = -g theta``,
    ``J s^2 theta = -k_R (theta - theta_d) - k_Omega s theta`` with
    ``theta_d = (k_x e_x + k_v de_x) / (m g)``. Position mode; attitude mode has the
    attitude axes and ``z`` only."""
    m, g = vehicle.mass, vehicle.g
    kx, kv, kR, kW = config.gains(m, min(vehicle.ixx, vehicle.iyy, vehicle.izz))
    out = {"z": np.roots([m, kv, kx]), "yaw": np.roots([vehicle.izz, kW, kR])}
    for axis, j in (("x", vehicle.iyy), ("y", vehicle.ixx)):
        if config.mode == "attitude":
            out["roll" if axis == "y" else "pitch"] = np.roots([j, kW, kR])
            continue
        # s^2 x = -g theta,  J s^2 theta + kW s theta + kR theta = kR (kx x + kv s x)/(m g)
        # -> (J s^4 + kW s^3 + kR s^2) x = -kR/m (kx + kv s) x
        out[axis] = np.roots([j, kW, kR, kR * kv / m, kR * kx / m])
    return out


def design(config: SE3Config, scenario: Any) -> dict[str, Any]:
    """``rotorlab design``'s part: the paper's gains for this vehicle, the poles of the
    hover linearisation (``hover_poles``) and the operating point."""
    from .lqr import cfg_table

    v = scenario.vehicle
    kx, kv, kR, kW = config.gains(v.mass, min(v.ixx, v.iyy, v.izz))
    return {"se3": cfg_table(config),
            "se3_gains": {"k_x_n_per_m": kx, "k_v_n_s_per_m": kv, "k_R_n_m_per_rad": kR,
                          "k_Omega_n_m_s_per_rad": kW},
            "closed_loop_poles": hover_poles(config, v),
            "operating_point": {"hover_thrust_n": v.mass * v.g,
                                "thrust_range_n": [t * max_thrust(v.k_f, v.rotor_speed_max)
                                                   for t in config.thrust_range]}}


SPEC = register_controller(ControllerSpec(
    name="se3", module=__name__, config=SE3Config, vehicles=("conventional",),
    law=se3_group, pack=lambda config, P: config.pack(P), slots=SLOTS, aux_names=AUX_NAMES,
    description="geometric tracking control on SE(3) (Lee, Leok, McClamroch 2010) through "
                "the mixer: almost-global attitude, conventional quadrotor",
    design=design, flags_names=FLAG_NAMES, check=check))
