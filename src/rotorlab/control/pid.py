"""Cascaded PID control in the style of PX4's multicopter controllers, for both vehicles.

Four loops, outer to inner, world NED / body FRD, SI units:

    position P:    v_sp = v_d + kp_position (p_d - p)                         (m/s)
                   |v_sp,xy| <= velocity_max[0], |v_sp,z| <= velocity_max[1]
    velocity PID:  a_sp = a_d + kp_velocity e_v + I_v - kd_velocity dv_f      (m/s^2)
                   e_v = v_sp - v,  dI_v/dt = ki_velocity e_v,
                   dv_f: the derivative of the measured velocity through a first-order
                   filter, (v - z_v) / tau_v with dz_v/dt = (v - z_v) / tau_v
    force:         F = m (a_sp - g e3), limited: the thrust up -F_z within
                   thrust_range (fractions of the vehicle's largest total thrust
                   4 k_f n_max^2), then the horizontal part to |F_z| tan(max_tilt) and to
                   |F| <= the largest thrust (the vertical part has priority)
    attitude P:    omega_sp = kp_attitude e_q,  |omega_sp,i| <= rate_max[i]           (rad/s)
                   e_q = 2 sign(q_e,w) vec(q_e),  q_e = q^* (x) q_sp  (body axes)
    rate PID:      alpha = kp_rate e_w + I_w - kd_rate dw_f,  M = J alpha            (N m)
                   e_w = omega_sp - omega, dI_w/dt = ki_rate e_w, dw_f as dv_f with tau_w

``kd`` acts on the measurement, not the error (no kick on a setpoint step), as PX4's does.
The attitude setpoint ``q_sp`` and the wrench:

* conventional quadrotor: body z along ``-F`` (the thrust tilts to make the force), the
  reference yaw ``psi_d``: ``q_sp = q_yaw(psi_d) (x) q_tilt`` with ``q_tilt`` the shortest
  turn from ``e3`` to ``Rz(psi_d)^T (-F / |F|)``; thrust ``T = -F . R e3`` (the force
  along the body's up axis, held within thrust_range) and the moment ``M`` through the
  inverse mixer (``allocation.rotor_commands``);
* tilt-rotor: ``q_sp`` is the reference attitude (Euler ZYX), the force is the body force
  ``R^T F``, and ``[R^T F; M]`` goes through the pseudo-inverse allocation
  (``allocation.tilt_commands``), as ``control.lqr``'s does.

The controller state (``STATE``, zero at the start of a run) holds the integral terms
``I_v`` (world NED, m/s^2) and ``I_w`` (body, rad/s^2) and the derivative filters' states
``z_v`` (m/s) and ``z_w`` (rad/s); a run that starts moving sees the filters start from
zero. Each update takes one step of the control period ``h``: ``I += ki e h``,
``z += min(h / tau, 1) (meas - z)``, after the command is computed from the values so far.

Anti-windup (``anti_windup = true``, the default), as PX4's: (1) conditional integration:
the velocity integral of z stands still while the thrust is at an end of thrust_range and
its error asks for more of the same, that of x and y while the horizontal force is limited
and their error points along it, and both integrals stand still while the allocation
saturates (any allocation flag); (2) each integral term is clamped to its
``*_integral_limit``. Without it the integrals run free.

The rate slots of the state are read as body rates: exact with ``model.variant = "full"``;
the small-angle variant stores Euler rates there, which the law takes for body rates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..elementary import atan2, sincos
from ..errors import ConfigError
from ..frames import world_to_body
from ..group import G_AUX, G_C, G_CFLAGS, G_CS, G_R, G_U, G_X, at
from ..layout import CM_G, CM_IXX, CM_IYY, CM_IZZ, CM_MASS, CM_NMAX, CM_PERIOD, CM_TILT_MAX
from .allocation import (FLAG_NAMES, allocation_pinv, mixer_inverse, rotor_commands,
                         tilt_commands)
from .base import ControllerSpec, new_vector, one_lane, register_controller, unload_command

SLOTS = L.Layout("pid", start=L.CM_OWN0, capacity=L.NC)
C_KPP = SLOTS.add("kp_position", 2, unit="1/s", doc="horizontal, vertical")
C_VMAX = SLOTS.add("velocity_max", 2, unit="m/s", doc="horizontal, vertical")
C_KPV = SLOTS.add("kp_velocity", 2, unit="1/s")
C_KIV = SLOTS.add("ki_velocity", 2, unit="1/s^2")
C_KDV = SLOTS.add("kd_velocity", 2, unit="-")
C_IVLIM = SLOTS.add("velocity_integral_limit", 2, unit="m/s^2",
                    doc="clamp of the velocity integrals (huge without anti-windup)")
C_ITAU = SLOTS.add("inverse_derivative_tau", 2, unit="1/s", doc="velocity, rate filters")
C_TAN_TILT = SLOTS.add("tan_max_tilt")
C_TRANGE = SLOTS.add("thrust_range", 2, unit="N", doc="least and largest thrust")
C_KPA = SLOTS.add("kp_attitude", 3, unit="1/s")
C_WMAX = SLOTS.add("rate_max", 3, unit="rad/s")
C_KPR = SLOTS.add("kp_rate", 3, unit="1/s")
C_KIR = SLOTS.add("ki_rate", 3, unit="1/s^2")
C_KDR = SLOTS.add("kd_rate", 3, unit="-")
C_IWLIM = SLOTS.add("rate_integral_limit", 3, unit="rad/s^2",
                    doc="clamp of the rate integrals (huge without anti-windup)")
C_AW = SLOTS.add("anti_windup", doc="1: conditional integration")
C_CONV = SLOTS.add("conventional", doc="1: a conventional vehicle (inverse mixer in C_MIX)")
C_MIX = SLOTS.add("allocation", 48, doc="A^+ 8x6 row-major, or the 4x4 inverse mixer")

STATE = L.Layout("pid_state", capacity=L.NCS)
S_IV = STATE.add("velocity_integral", 3, unit="m/s^2", names=("i_vx", "i_vy", "i_vz"),
                 doc="velocity integral terms, world NED")
S_IW = STATE.add("rate_integral", 3, unit="rad/s^2", names=("i_p", "i_q", "i_r"),
                 doc="rate integral terms, body FRD")
S_ZV = STATE.add("velocity_filter", 3, unit="m/s", names=("f_vx", "f_vy", "f_vz"),
                 doc="the velocity derivative's filter state")
S_ZW = STATE.add("rate_filter", 3, unit="rad/s", names=("f_p", "f_q", "f_r"),
                 doc="the rate derivative's filter state")

AUX_NAMES = ("thrust_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "tilt_sp", "speed_sp_xy", "i_vz",
             "alloc_flags")
"""Diagnostics: the thrust (N; the force's magnitude on a tilt-rotor) and body moment
(N m, FRD) commanded, the angle of the limited force from the vertical (rad), the
horizontal speed setpoint (m/s), the z velocity integral after the update (m/s^2) and the
allocation flags."""
A_FLAGS = AUX_NAMES.index("alloc_flags")
UNLIMITED = 1e300
"""The integral clamp packed without anti-windup."""


def max_thrust(k_f: float, n_max: float) -> float:
    """A vehicle's largest total thrust, N: four rotors of thrust coefficient ``k_f``
    (N/(rad/s)^2) at ``n_max`` (rad/s), level."""
    return 4.0 * float(k_f) * float(n_max) ** 2


def thrust_bounds(src: str, value: Any) -> tuple[float, float]:
    """``thrust_range``: two fractions ``0 < lo < hi <= 1`` of the largest thrust."""
    lo, hi = V.vector(src, "thrust_range", value, 2, positive=True)
    if not lo < hi <= 1.0:
        raise ConfigError(src, "thrust_range", f"must be two fractions of the largest "
                          f"thrust with 0 < least < largest <= 1, got [{lo:g}, {hi:g}]")
    return lo, hi


@dataclass(frozen=True)
class PIDConfig:
    """Gains and limits of the cascaded PID (module docstring). Pairs are
    ``(horizontal, vertical)``, triples ``(roll, pitch, yaw)``.

    Attributes:
        kp_position: position gain, 1/s.
        velocity_max: limit of the velocity setpoint, m/s.
        kp_velocity, ki_velocity, kd_velocity: velocity PID, 1/s, 1/s^2 and s/s.
        velocity_integral_limit: clamp of the velocity integral terms, m/s^2.
        max_tilt: largest angle of the commanded force from the vertical, rad.
        thrust_range: least and largest thrust, fractions of the vehicle's largest total
            thrust ``4 k_f n_max^2`` (``0 < least < largest <= 1``).
        kp_attitude: attitude gain, 1/s.
        rate_max: limit of the body-rate setpoint, rad/s.
        kp_rate, ki_rate, kd_rate: rate PID, as angular acceleration per rate error:
            1/s, 1/s^2 and s/s (the moment is the inertia times it).
        rate_integral_limit: clamp of the rate integral terms, rad/s^2.
        derivative_tau: time constants of the velocity and rate derivative filters, s.
        anti_windup: conditional integration and the clamps (module docstring).

    Defaults follow PX4's multicopter defaults where they are physical (position and
    velocity gains, attitude gains, rate limits); the rate gains are rotorlab's, in
    physical units. Gains are non-negative (``kp_*`` and limits positive); anything else is
    a one-line ``ConfigError``.
    """

    kp_position: tuple[float, ...] = (0.95, 1.0)
    velocity_max: tuple[float, ...] = (5.0, 3.0)
    kp_velocity: tuple[float, ...] = (1.8, 4.0)
    ki_velocity: tuple[float, ...] = (0.4, 2.0)
    kd_velocity: tuple[float, ...] = (0.2, 0.0)
    velocity_integral_limit: tuple[float, ...] = (3.0, 5.0)
    max_tilt: float = field(default=math.radians(35.0), metadata={"deg": True})
    thrust_range: tuple[float, ...] = (0.05, 0.9)
    kp_attitude: tuple[float, ...] = (6.5, 6.5, 2.8)
    rate_max: tuple[float, ...] = (3.8, 3.8, 3.5)
    kp_rate: tuple[float, ...] = (25.0, 25.0, 12.0)
    ki_rate: tuple[float, ...] = (5.0, 5.0, 2.0)
    kd_rate: tuple[float, ...] = (0.02, 0.02, 0.0)
    rate_integral_limit: tuple[float, ...] = (5.0, 5.0, 2.0)
    derivative_tau: tuple[float, ...] = (0.02, 0.005)
    anti_windup: bool = True

    def __post_init__(self) -> None:
        src = type(self).__name__
        for name, n, positive in (
                ("kp_position", 2, True), ("velocity_max", 2, True), ("kp_velocity", 2, True),
                ("ki_velocity", 2, False), ("kd_velocity", 2, False),
                ("velocity_integral_limit", 2, True), ("kp_attitude", 3, True),
                ("rate_max", 3, True), ("kp_rate", 3, True), ("ki_rate", 3, False),
                ("kd_rate", 3, False), ("rate_integral_limit", 3, True),
                ("derivative_tau", 2, True)):
            V.store(self, name, V.vector(src, name, getattr(self, name), n,
                                         positive=positive, nonneg=not positive))
        V.store(self, "max_tilt", V.real(src, "max_tilt", self.max_tilt, positive=True,
                                         below=math.pi / 2, below_text="90 deg"))
        V.store(self, "thrust_range", thrust_bounds(src, self.thrust_range))
        V.store(self, "anti_windup", V.flag(src, "anti_windup", self.anti_windup))

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector designed for vehicle parameters ``P``."""
        conventional = not P[L.P_TILT_MAX] > 0.0
        C = new_vector(P)
        for off, v in ((C_KPP, self.kp_position), (C_VMAX, self.velocity_max),
                       (C_KPV, self.kp_velocity), (C_KIV, self.ki_velocity),
                       (C_KDV, self.kd_velocity), (C_KPA, self.kp_attitude),
                       (C_WMAX, self.rate_max), (C_KPR, self.kp_rate),
                       (C_KIR, self.ki_rate), (C_KDR, self.kd_rate)):
            C[off:off + len(v)] = v
        aw = self.anti_windup
        C[C_IVLIM:C_IVLIM + 2] = self.velocity_integral_limit if aw else UNLIMITED
        C[C_IWLIM:C_IWLIM + 3] = self.rate_integral_limit if aw else UNLIMITED
        C[C_ITAU:C_ITAU + 2] = 1.0 / np.array(self.derivative_tau)
        C[C_TAN_TILT] = math.tan(self.max_tilt)
        C[C_TRANGE:C_TRANGE + 2] = np.array(self.thrust_range) * max_thrust(P[L.P_KF], P[L.P_NMAX])
        C[C_AW] = float(aw)
        C[C_CONV] = float(conventional)
        M = mixer_inverse(P) if conventional else allocation_pinv(P)
        C[C_MIX:C_MIX + M.size] = M.ravel()
        return C


@jit_inline
def _clamp(v: float, lim: float) -> float:
    return min(max(v, -lim), lim)


@jit_inline
def force_setpoint(G: np.ndarray, l: int, x: int, r: int, c: int,
                   cs: int) -> tuple[float, ...]:
    """The position P and velocity PID of lane ``l``: ``(Fx, Fy, Fz)`` limited, then the
    force before the limits, the velocity errors, the horizontal speed setpoint and
    whether the horizontal and the vertical part were limited (1.0 or 0.0); world NED,
    N, m/s."""
    m, g = G[at(c + CM_MASS, l)], G[at(c + CM_G, l)]
    kpxy, kpz = G[at(c + C_KPP, l)], G[at(c + C_KPP + 1, l)]
    vsx = G[at(r + L.R_VEL0, l)] + kpxy * (G[at(r + L.R_POS0, l)] - G[at(x + L.PX, l)])
    vsy = G[at(r + L.R_VEL0 + 1, l)] + kpxy * (G[at(r + L.R_POS0 + 1, l)]
                                               - G[at(x + L.PY, l)])
    vsz = G[at(r + L.R_VEL0 + 2, l)] + kpz * (G[at(r + L.R_POS0 + 2, l)]
                                              - G[at(x + L.PZ, l)])
    vh = math.sqrt(vsx * vsx + vsy * vsy)
    vmax = G[at(c + C_VMAX, l)]
    s = vmax / vh if vh > vmax else 1.0
    speed = min(vh, vmax)
    vsx, vsy = vsx * s, vsy * s
    vsz = _clamp(vsz, G[at(c + C_VMAX + 1, l)])
    vx, vy, vz = G[at(x + L.VX, l)], G[at(x + L.VY, l)], G[at(x + L.VZ, l)]
    evx, evy, evz = vsx - vx, vsy - vy, vsz - vz
    itau = G[at(c + C_ITAU, l)]
    kvxy, kvz = G[at(c + C_KPV, l)], G[at(c + C_KPV + 1, l)]
    kdxy, kdz = G[at(c + C_KDV, l)], G[at(c + C_KDV + 1, l)]
    ax = (G[at(r + L.R_ACC0, l)] + kvxy * evx + G[at(cs + S_IV, l)]
          - kdxy * (vx - G[at(cs + S_ZV, l)]) * itau)
    ay = (G[at(r + L.R_ACC0 + 1, l)] + kvxy * evy + G[at(cs + S_IV + 1, l)]
          - kdxy * (vy - G[at(cs + S_ZV + 1, l)]) * itau)
    az = (G[at(r + L.R_ACC0 + 2, l)] + kvz * evz + G[at(cs + S_IV + 2, l)]
          - kdz * (vz - G[at(cs + S_ZV + 2, l)]) * itau)
    fx, fy, fz = m * ax, m * ay, m * (az - g)
    tmin, tmax = G[at(c + C_TRANGE, l)], G[at(c + C_TRANGE + 1, l)]
    fzc = min(max(fz, -tmax), -tmin)
    hmax = min(-fzc * G[at(c + C_TAN_TILT, l)], math.sqrt(max(tmax * tmax - fzc * fzc, 0.0)))
    fh = math.sqrt(fx * fx + fy * fy)
    sat_xy = fh > hmax
    s = hmax / fh if sat_xy else 1.0
    return (fx * s, fy * s, fzc, fx, fy, fz, evx, evy, evz, speed, 1.0 if sat_xy else 0.0,
            1.0 if fzc != fz else 0.0)


@jit_inline
def rate_loop(G: np.ndarray, l: int, x: int, c: int, cs: int, sw: float, sx: float,
              sy: float, sz: float) -> tuple[float, float, float, float, float, float]:
    """Attitude P and rate PID of lane ``l`` towards the unit quaternion ``(sw, sx, sy,
    sz)``: the body moment ``(Mx, My, Mz)`` (N m, FRD) and the rate errors (rad/s)."""
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    # q_e = q^* (x) q_sp, the turn from the body to the setpoint in body axes
    ew = qw * sw + qx * sx + qy * sy + qz * sz
    ex = qw * sx - qx * sw - qy * sz + qz * sy
    ey = qw * sy + qx * sz - qy * sw - qz * sx
    ez = qw * sz - qx * sy + qy * sx - qz * sw
    k = 2.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    k = k if ew >= 0.0 else -k
    mx, ewx = _rate_axis(G, l, x, c, cs, 0, k * ex)
    my, ewy = _rate_axis(G, l, x, c, cs, 1, k * ey)
    mz, ewz = _rate_axis(G, l, x, c, cs, 2, k * ez)
    return mx, my, mz, ewx, ewy, ewz


@jit_inline
def _rate_axis(G: np.ndarray, l: int, x: int, c: int, cs: int, i: int,
               e: float) -> tuple[float, float]:
    # body axis i: the rate setpoint from attitude error e (rad), its rate PID; the moment
    # (N m) and the rate error (rad/s)
    wsp = _clamp(G[at(c + C_KPA + i, l)] * e, G[at(c + C_WMAX + i, l)])
    w = G[at(x + L.WX + i, l)]
    ew = wsp - w
    alpha = (G[at(c + C_KPR + i, l)] * ew + G[at(cs + S_IW + i, l)]
             - G[at(c + C_KDR + i, l)] * (w - G[at(cs + S_ZW + i, l)])
             * G[at(c + C_ITAU + 1, l)])
    return G[at(c + CM_IXX + i, l)] * alpha, ew


@jit_inline
def integrate(G: np.ndarray, l: int, x: int, c: int, cs: int, flags: int,
              f: tuple[float, ...], ewx: float, ewy: float, ewz: float) -> None:
    """One step of the control period of the integrals and the derivative filters of lane
    ``l`` (module docstring: anti-windup); ``f``: ``force_setpoint``'s tuple, ``ew*``: the
    rate errors."""
    h = G[at(c + CM_PERIOD, l)]
    aw = G[at(c + C_AW, l)] != 0.0
    hold = aw and flags != 0
    fx, fy, fz = f[3], f[4], f[5]
    evx, evy, evz = f[6], f[7], f[8]
    hold_xy = hold or (aw and f[10] != 0.0 and evx * fx + evy * fy > 0.0)
    hold_z = hold or (aw and f[11] != 0.0 and (fz - f[2]) * evz > 0.0)
    hxy = 0.0 if hold_xy else h
    hz = 0.0 if hold_z else h
    kixy, kiz = G[at(c + C_KIV, l)], G[at(c + C_KIV + 1, l)]
    lxy, lz = G[at(c + C_IVLIM, l)], G[at(c + C_IVLIM + 1, l)]
    G[at(cs + S_IV, l)] = _clamp(G[at(cs + S_IV, l)] + kixy * evx * hxy, lxy)
    G[at(cs + S_IV + 1, l)] = _clamp(G[at(cs + S_IV + 1, l)] + kixy * evy * hxy, lxy)
    G[at(cs + S_IV + 2, l)] = _clamp(G[at(cs + S_IV + 2, l)] + kiz * evz * hz, lz)
    hw = 0.0 if hold else h
    _step_rate_integral(G, l, c, cs, 0, ewx, hw)
    _step_rate_integral(G, l, c, cs, 1, ewy, hw)
    _step_rate_integral(G, l, c, cs, 2, ewz, hw)
    av = min(h * G[at(c + C_ITAU, l)], 1.0)
    ar = min(h * G[at(c + C_ITAU + 1, l)], 1.0)
    _step_filter(G, l, cs + S_ZV, x + L.VX, av)
    _step_filter(G, l, cs + S_ZV + 1, x + L.VY, av)
    _step_filter(G, l, cs + S_ZV + 2, x + L.VZ, av)
    _step_filter(G, l, cs + S_ZW, x + L.WX, ar)
    _step_filter(G, l, cs + S_ZW + 1, x + L.WY, ar)
    _step_filter(G, l, cs + S_ZW + 2, x + L.WZ, ar)


@jit_inline
def _step_rate_integral(G: np.ndarray, l: int, c: int, cs: int, i: int, e: float,
                        h: float) -> None:
    j = cs + S_IW + i
    G[at(j, l)] = _clamp(G[at(j, l)] + G[at(c + C_KIR + i, l)] * e * h,
                         G[at(c + C_IWLIM + i, l)])


@jit_inline
def _step_filter(G: np.ndarray, l: int, z: int, meas: int, a: float) -> None:
    # one step of a first-order filter in row z towards the value in row meas
    G[at(z, l)] = G[at(z, l)] + a * (G[at(meas, l)] - G[at(z, l)])


@jit_inline
def _write_aux(G: np.ndarray, l: int, cs: int, aux: int, f: tuple[float, ...],
               thrust: float, mx: float, my: float, mz: float, flags: int) -> None:
    G[at(aux, l)], G[at(aux + 1, l)] = thrust, mx
    G[at(aux + 2, l)], G[at(aux + 3, l)] = my, mz
    G[at(aux + 4, l)] = atan2(math.sqrt(f[0] * f[0] + f[1] * f[1]), -f[2])
    G[at(aux + 5, l)] = f[9]
    G[at(aux + 6, l)] = G[at(cs + S_IV + 2, l)]
    G[at(aux + 7, l)] = flags


@jit_inline
def pid_conventional(G: np.ndarray, l: int, x: int, r: int, c: int, cs: int, u: int,
                     aux: int) -> None:
    """The cascaded PID of the conventional quadrotor for lane ``l`` (rows as in
    ``lqr.lqr_law``): the force's direction as the attitude setpoint, thrust and moment
    through the inverse mixer."""
    f = force_setpoint(G, l, x, r, c, cs)
    fx, fy, fz = f[0], f[1], f[2]
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    zx, zy, zz = -fx / n, -fy / n, -fz / n          # body z wanted, world NED
    s2, c2 = sincos(0.5 * G[at(r + L.R_ATT0 + 2, l)])
    cp, sp = c2 * c2 - s2 * s2, 2.0 * s2 * c2
    hx, hy = cp * zx + sp * zy, cp * zy - sp * zx   # in the heading frame
    tw, tx, ty = 1.0 + zz, -hy, hx                  # shortest turn from e3 to it
    tn = math.sqrt(tw * tw + tx * tx + ty * ty)
    tw, tx, ty = tw / tn, tx / tn, ty / tn
    mx, my, mz, ewx, ewy, ewz = rate_loop(G, l, x, c, cs, c2 * tw, c2 * tx - s2 * ty,
                                          c2 * ty + s2 * tx, s2 * tw)
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    q2 = qw * qw + qx * qx + qy * qy + qz * qz
    b3x, b3y = 2.0 * (qx * qz + qw * qy) / q2, 2.0 * (qy * qz - qw * qx) / q2
    b3z = (qw * qw - qx * qx - qy * qy + qz * qz) / q2
    thrust = min(max(-(fx * b3x + fy * b3y + fz * b3z), G[at(c + C_TRANGE, l)]),
                 G[at(c + C_TRANGE + 1, l)])
    flags = rotor_commands(thrust, mx, my, mz, G, l, c + C_MIX, G[at(c + CM_NMAX, l)], u)
    integrate(G, l, x, c, cs, flags, f, ewx, ewy, ewz)
    _write_aux(G, l, cs, aux, f, thrust, mx, my, mz, flags)


@jit_inline
def pid_tilt(G: np.ndarray, l: int, x: int, r: int, c: int, cs: int, u: int,
             aux: int) -> None:
    """The cascaded PID of the tilt-rotor for lane ``l``: the reference attitude as the
    attitude setpoint, ``[R^T F; M]`` through the pseudo-inverse allocation."""
    f = force_setpoint(G, l, x, r, c, cs)
    sf, cf = sincos(0.5 * G[at(r + L.R_ATT0, l)])
    st, ct = sincos(0.5 * G[at(r + L.R_ATT0 + 1, l)])
    sp, cp = sincos(0.5 * G[at(r + L.R_ATT0 + 2, l)])
    mx, my, mz, ewx, ewy, ewz = rate_loop(
        G, l, x, c, cs, cp * ct * cf + sp * st * sf, cp * ct * sf - sp * st * cf,
        cp * st * cf + sp * ct * sf, sp * ct * cf - cp * st * sf)
    bx, by, bz = world_to_body(G[at(x + L.QW, l)], G[at(x + L.QX, l)], G[at(x + L.QY, l)],
                               G[at(x + L.QZ, l)], f[0], f[1], f[2])
    flags = tilt_commands(bx, by, bz, mx, my, mz, G, l, c + C_MIX, G[at(c + CM_NMAX, l)],
                          G[at(c + CM_TILT_MAX, l)], u)
    integrate(G, l, x, c, cs, flags, f, ewx, ewy, ewz)
    _write_aux(G, l, cs, aux, f, math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]),
               mx, my, mz, flags)


@jit_inline
def pid_group(G: np.ndarray, nl: int) -> None:
    """The cascaded PID for lanes ``0:nl`` of a group array: the conventional vehicle's or
    the tilt-rotor's law, as lane 0's controller vector says (a group flies one kind)."""
    if G[at(G_C + C_CONV, 0)] != 0.0:
        for l in range(nl):
            pid_conventional(G, l, G_X, G_R, G_C, G_CS, G_U, G_AUX)
            G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]
    else:
        for l in range(nl):
            pid_tilt(G, l, G_X, G_R, G_C, G_CS, G_U, G_AUX)
            G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]


@jit_alloc
def pid_control(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray, s: np.ndarray,
                u: np.ndarray, aux: np.ndarray) -> None:
    """``pid_group`` for one vehicle's state ``x``, reference ``r``, parameters ``P``,
    controller vector ``C`` and controller state ``s`` (``STATE``, updated in place):
    writes command ``u`` and diagnostics ``aux``."""
    G = one_lane(x, r, P, C)
    for k in range(s.shape[0]):
        G[at(G_CS + k, 0)] = s[k]
    pid_group(G, 1)
    for k in range(s.shape[0]):
        s[k] = G[at(G_CS + k, 0)]
    unload_command(G, u, aux)


# --------------------------------------------------------------------------- design

def axis_models(config: PIDConfig, vehicle: Any) -> dict[str, tuple[np.ndarray,
                                                                      tuple[str, ...]]]:
    """The linear closed loops of each axis about level hover with no limit active
    (continuous time, the control period's hold left out): ``{axis: (A, state names)}``.
    Conventional: ``x`` (its roll-pitch loop through ``ddx = -g theta``), ``y`` (the same
    polynomial), ``z``, ``yaw``; tilt-rotor: ``x``, ``y``, ``z`` (each
    ``[p, v, I_v, z_v]``) and ``roll``, ``pitch``, ``yaw`` (each ``[angle, rate, I_w,
    z_w]``)."""
    tv, tw = config.derivative_tau

    def rate_axis(i: int) -> np.ndarray:
        # [angle, rate, I_w, z_w] towards a zero angle
        kpa, kpr = config.kp_attitude[i], config.kp_rate[i]
        kir, kdr = config.ki_rate[i], config.kd_rate[i]
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1] = [-kpr * kpa, -kpr - kdr / tw, 1.0, kdr / tw]        # alpha
        A[2] = [-kir * kpa, -kir, 0.0, 0.0]
        A[3] = [0.0, 1.0 / tw, 0.0, -1.0 / tw]
        return A

    def velocity_axis(j: int) -> np.ndarray:
        # [p, v, I_v, z_v]: the acceleration setpoint row is A[1]
        kpp, kpv = config.kp_position[j], config.kp_velocity[j]
        kiv, kdv = config.ki_velocity[j], config.kd_velocity[j]
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1] = [-kpv * kpp, -kpv - kdv / tv, 1.0, kdv / tv]
        A[2] = [-kiv * kpp, -kiv, 0.0, 0.0]
        A[3] = [0.0, 1.0 / tv, 0.0, -1.0 / tv]
        return A

    pos_names = ("p", "v", "i_v", "f_v")
    att_names = ("angle", "rate", "i_w", "f_w")
    if vehicle.tilt_max > 0.0:
        out = {a: (velocity_axis(j), pos_names) for a, j in (("x", 0), ("y", 0), ("z", 1))}
        out.update({a: (rate_axis(i), att_names)
                    for i, a in enumerate(("roll", "pitch", "yaw"))})
        return out
    # conventional: x and y tilt the thrust, [p, v, i_v, f_v, angle, rate, i_w, f_w]
    g = vehicle.g

    def tilt_axis(i: int, sign: float) -> np.ndarray:
        # dv/dt = sign g angle, angle_sp = sign a_sp / g (x: pitch, -1; y: roll, +1)
        Av, Ar = velocity_axis(0), rate_axis(i)
        A = np.zeros((8, 8))
        A[:4, :4] = Av
        A[1] = 0.0
        A[1, 4] = sign * g
        A[4:, 4:] = Ar
        angle_sp = sign * Av[1] / g             # over the velocity states
        A[5, :4] = -Ar[1, 0] * angle_sp         # alpha gets kpr kpa angle_sp
        A[6, :4] = -Ar[2, 0] * angle_sp         # and the rate integral kir kpa angle_sp
        return A

    return {"x": (tilt_axis(1, -1.0), pos_names + ("theta", "q", "i_q", "f_q")),
            "y": (tilt_axis(0, 1.0), pos_names + ("phi", "p", "i_p", "f_p")),
            "z": (velocity_axis(1), pos_names),
            "yaw": (rate_axis(2), att_names)}


def design(config: PIDConfig, scenario: Any) -> dict[str, Any]:
    """``rotorlab design``'s part: the gains and limits, each axis's linear closed loop's
    poles (``axis_models``) and the operating point (hover thrust, the thrust range)."""
    from .lqr import cfg_table

    v = scenario.vehicle
    models = axis_models(config, v)
    return {"pid": cfg_table(config),
            "pid_axis_states": {k: list(n) for k, (_, n) in models.items()},
            "closed_loop_poles": {k: np.linalg.eigvals(A) for k, (A, _) in models.items()},
            "operating_point": {"hover_thrust_n": v.mass * v.g,
                                "thrust_range_n": [t * max_thrust(v.k_f, v.rotor_speed_max)
                                                   for t in config.thrust_range],
                                "max_tilt_deg": math.degrees(config.max_tilt)}}


def check(config: Any, vehicle: Any) -> None:
    """``ConfigError`` when the config's ``thrust_range`` cannot carry the vehicle's weight
    (the PID's and the SE(3) controller's)."""
    top = config.thrust_range[1] * max_thrust(vehicle.k_f, vehicle.rotor_speed_max)
    if top <= vehicle.mass * vehicle.g:
        raise ConfigError(type(config).__name__, "thrust_range", f"its largest thrust, "
                          f"{top:.3g} N, cannot carry the vehicle's weight "
                          f"({vehicle.mass * vehicle.g:.3g} N)")


SPEC = register_controller(ControllerSpec(
    name="pid", module=__name__, config=PIDConfig, vehicles=("tilt_rotor", "conventional"),
    law=pid_group, pack=lambda config, P: config.pack(P), slots=SLOTS, state=STATE,
    aux_names=AUX_NAMES,
    description="cascaded PID in PX4's style (position P, velocity PID, attitude P, rate "
                "PID) with anti-windup and output limits; thrust vectoring through the "
                "mixer on a conventional quadrotor, the A^+ allocation on a tilt-rotor",
    design=design, flags_names=FLAG_NAMES, check=check))
