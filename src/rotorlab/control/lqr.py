"""LQR pose control of the tilt-rotor after nonlinear separation (paper 2, section 2).

Design (``design_lqr``): each axis of the linear dynamic part (eq. 10) is a double
integrator; the state-space models of eq. 17/18 (position, input ``dU_F`` in N, ``B = 1/m``)
and eq. 20/21 (attitude, input ``U_M`` in N m, ``B = 1/I``) with the weights of eq. 25 give
``K = R^-1 B' P`` where ``A'P + PA - P B R^-1 B' P + Q = 0`` (eq. 23 corrected), solved by
``scipy.linalg.solve_continuous_are``.

Law (``lqr_control``), NED / FRD:

    X_p = [x - x_d, dx - dx_d, y - y_d, ..., dz - dz_d]
    U_F = [0, 0, -m g] - K_p X_p  (+ m ddP_d with feed-forward)      (eq. 16 corrected, 24)
    X_T = [phi - phi_d, dphi - dphi_d, ...]    (Euler angles and Euler rates, rad, rad/s)
    U_M = -K_T X_T  (+ I ddTheta_d with feed-forward)                (eq. 19, 24)
    w   = [R^T U_F; U_M]  ->  allocation (eq. 13-15)

The conventional quadrotor (``tilt_max = 0``) has no input for a horizontal force: it tilts
its thrust. Its design model (``hover_model``) is the hover linearisation through the
thrust-and-moment mixer, 12 states in the vehicle's heading frame (world NED turned by the
yaw about z; FRD body; Euler ZYX)

    e = [x, vx, y, vy, z, vz, phi, dphi, theta, dtheta, psi, dpsi] - reference
    ddx = -g theta,  ddy = g phi,  ddz = -dT / m,
    ddphi = Mx / Ixx,  ddtheta = My / Iyy,  ddpsi = Mz / Izz

with inputs ``v = [dT, Mx, My, Mz]`` (thrust above the weight in N, body moments in N m),
the same ``Q = diag(q_position, q_attitude)`` and ``R = diag(r_position[2], r_attitude)``
(``r_position[2]`` weighs the thrust, the vertical force; the horizontal force weights
``r_position[0:2]`` have no input to weigh on this vehicle). Law:

    v = -K e,   thrust T = m g + dT,   (T, Mx, My, Mz) -> mixer inverse -> rotor speeds

with ``e`` computed in the heading frame (the position and velocity errors turned by the
vehicle's yaw, taken from the quaternion without trigonometry). With ``feedforward`` the
reference's horizontal acceleration ``a`` (heading frame) enters as the tilt that makes it,
``phi_ff = a_y / g``, ``theta_ff = -a_x / g`` (subtracted from the roll and pitch errors),
and ``dT`` gets ``-m a_z``, the moments ``I ddTheta_d``.

LQI (``rotorlab.control.lqi``) is the same law with integral action on the position and the
yaw: the controller state holds ``I = integral of [x - x_d, y - y_d, z - z_d, psi - psi_d]``
(world NED, m s and rad s), and ``v = -K [e; I]`` with ``K`` designed on the model above
(or each axis of paper 2's double integrators) augmented by ``dI/dt = e_pos, e_psi``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.linalg

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..group import G_AUX, G_C, G_CFLAGS, G_CS, G_P, G_R, G_U, G_X, at
from ..frames import world_to_body, wrap_angle
from ..layout import CM_G, CM_IXX, CM_MASS, CM_NMAX, CM_PERIOD, CM_TILT_MAX
from ..models.dynamics import attitude_state
from .allocation import (FLAG_NAMES, allocation_pinv, mixer_inverse, rotor_commands,
                         tilt_commands)
from .base import ControllerSpec, new_vector, one_lane, register_controller, unload_command

SLOTS = L.Layout("lqr", start=L.CM_OWN0, capacity=L.NC)
C_KPOS = SLOTS.add("k_position", 18, doc="K_p, 3x6 row-major")
C_KATT = SLOTS.add("k_attitude", 18, doc="K_T, 3x6 row-major")
C_APINV = SLOTS.add("allocation_pinv", 48, doc="A^+, 8x6 row-major")
C_FF = SLOTS.add("feedforward", doc="1: add the reference's accelerations")
C_KINT = SLOTS.add("k_integral", 4, doc="tilt-rotor LQI: gains of Fx, Fy, Fz on the x, y, z "
                   "integrals and of Mz on the yaw integral (0: LQR)")
C_CONV = SLOTS.add("conventional", doc="1: a conventional vehicle (gains in CONV_SLOTS)")
C_INTEGRATE = SLOTS.add("integrate", doc="1: integrate the errors (LQI), 0: LQR")
C_ILIM = SLOTS.add("integral_limit", doc="clamp of each integral, m s or rad s")
CONV_SLOTS = L.Layout("lqr_conventional", start=C_KPOS, capacity=C_FF)
"""A conventional vehicle's gain and mixer, in the slots the tilt-rotor's gains and ``A^+``
take (a vector holds one vehicle kind's design, ``C_CONV`` says which)."""
C_K = CONV_SLOTS.add("k", 64, doc="K, 4x16 row-major: rows dT, Mx, My, Mz; columns "
                     "ERROR_NAMES then the integrals of x, y, z, psi (heading frame)")
C_MINV = CONV_SLOTS.add("mixer_inverse", 16, doc="4x4 row-major")
STATE = L.Layout("lqr_state", capacity=L.NCS)
S_INT = STATE.add("integral", 4, unit="m s, rad s",
                  names=("int_ex", "int_ey", "int_ez", "int_epsi"),
                  doc="integrals of the x, y, z errors (world NED) and the yaw error (LQI)")
AUX_NAMES = ("Fx_cmd", "Fy_cmd", "Fz_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "alloc_flags",
             "unused")
"""Diagnostics: the body wrench demanded (FRD, N and N m) and the allocation flags."""
A_FLAGS = AUX_NAMES.index("alloc_flags")

PAPER_Q_POS = (81.7, 12.4, 81.7, 12.4, 81.7, 12.4)
PAPER_Q_ATT = (15.0, 2.8, 15.0, 2.8, 15.0, 2.8)
PAPER_R = (1.0, 1.0, 1.0)
ERROR_NAMES = ("e_x", "e_vx", "e_y", "e_vy", "e_z", "e_vz",
               "e_phi", "e_dphi", "e_theta", "e_dtheta", "e_psi", "e_dpsi")
"""The 12 errors of both vehicles' designs, in this order (SI, rad)."""
INTEGRAL_NAMES = ("int_ex", "int_ey", "int_ez", "int_epsi")
INTEGRATED = (0, 2, 4, 10)
"""Which of ``ERROR_NAMES`` LQI integrates: x, y, z and psi."""


def position_model(mass: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A_p, B_p)`` of paper 2 eq. 18; state ``[e_x, de_x, e_y, de_y, e_z, de_z]``."""
    A = np.kron(np.eye(3), np.array([[0.0, 1.0], [0.0, 0.0]]))
    B = np.zeros((6, 3))
    B[1, 0] = B[3, 1] = B[5, 2] = 1.0 / mass
    return A, B


def attitude_model(ixx: float, iyy: float, izz: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A_T, B_T)`` of paper 2 eq. 21; state ``[e_phi, de_phi, e_theta, ..., de_psi]``."""
    A = np.kron(np.eye(3), np.array([[0.0, 1.0], [0.0, 0.0]]))
    B = np.zeros((6, 3))
    B[1, 0], B[3, 1], B[5, 2] = 1.0 / ixx, 1.0 / iyy, 1.0 / izz
    return A, B


def hover_model(mass: float, g: float, ixx: float, iyy: float,
                izz: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of the conventional quadrotor at hover (module docstring): states
    ``ERROR_NAMES`` in the heading frame, inputs ``[dT (N), Mx, My, Mz (N m)]``."""
    A = np.kron(np.eye(6), np.array([[0.0, 1.0], [0.0, 0.0]]))
    A[1, 8] = -g            # ddx = -g theta
    A[3, 6] = g             # ddy = g phi
    B = np.zeros((12, 4))
    B[5, 0] = -1.0 / mass   # thrust up the body is -z in NED
    B[7, 1], B[9, 2], B[11, 3] = 1.0 / ixx, 1.0 / iyy, 1.0 / izz
    return A, B


def with_integrals(A: np.ndarray, B: np.ndarray,
                   rows: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` augmented by one integral state per state in ``rows``
    (``dI/dt = xi[row]``), appended after the states."""
    n, k = A.shape[0], len(rows)
    Aa = np.zeros((n + k, n + k))
    Aa[:n, :n] = A
    for i, row in enumerate(rows):
        Aa[n + i, row] = 1.0
    return Aa, np.vstack([B, np.zeros((k, B.shape[1]))])


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray,
                                                                                 np.ndarray]:
    """Continuous LQR: ``(K, P)`` with ``K = R^-1 B' P`` and ``P`` the CARE solution."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return K, P


@dataclass(frozen=True)
class Loop:
    """One LQR design problem: ``dxi/dt = A xi + B v`` with weights ``Q``, ``R``, and the
    names of its states and inputs."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]

    def gain(self) -> np.ndarray:
        """``K = R^-1 B' P`` (``lqr_gain``)."""
        return lqr_gain(self.A, self.B, self.Q, self.R)[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A - B K`` (1/s)."""
        return np.linalg.eigvals(self.A - self.B @ self.gain())


@dataclass(frozen=True)
class LQRConfig:
    """LQR weights (diagonals of eq. 25) and options.

    Attributes:
        q_position: weights of the errors ``[x, vx, y, vy, z, vz]`` (1/m^2, s^2/m^2).
        r_position: weights of the world force ``[Fx, Fy, Fz]`` (1/N^2); a conventional
            vehicle uses only ``Fz``'s, for its thrust (module docstring).
        q_attitude: weights of ``[phi, dphi, theta, dtheta, psi, dpsi]`` (1/rad^2,
            s^2/rad^2).
        r_attitude: weights of the body moment ``[Mx, My, Mz]`` (1/(N m)^2).
        feedforward: add the reference's acceleration (``m ddP_d``, ``I ddTheta_d``); the
            paper's law has none. On a conventional vehicle the horizontal acceleration
            enters as a tilt (module docstring).

    Defaults: paper 2's eq. 25 (``Q_p = diag(81.7, 12.4, ...)``, ``Q_T = diag(15, 2.8, ...)``,
    ``R = I``), for both vehicles. The diagonals may be tuples, lists or 1-D arrays of
    Python or numpy numbers and are stored as tuples of ``float``; a wrong length, a
    negative ``Q`` entry or a non-positive ``R`` entry raises ``ConfigError``. (Whether the
    weights have a stabilising solution for a given vehicle is checked where vehicle and
    weights meet: the scenario loader.)
    """

    q_position: tuple[float, ...] = PAPER_Q_POS
    r_position: tuple[float, ...] = PAPER_R
    q_attitude: tuple[float, ...] = PAPER_Q_ATT
    r_attitude: tuple[float, ...] = PAPER_R
    feedforward: bool = False

    def __post_init__(self) -> None:
        src = type(self).__name__
        for name, n in (("q_position", 6), ("q_attitude", 6)):
            V.store(self, name, V.vector(src, name, getattr(self, name), n, nonneg=True))
        for name, n in (("r_position", 3), ("r_attitude", 3)):
            V.store(self, name, V.vector(src, name, getattr(self, name), n, positive=True))
        V.store(self, "feedforward", V.flag(src, "feedforward", self.feedforward))

    def gains(self, mass: float, ixx: float, iyy: float, izz: float) -> tuple[np.ndarray,
                                                                              np.ndarray]:
        """The tilt-rotor's ``(K_p, K_T)``, each 3x6 (gravity does not enter them)."""
        loops = self.loops(mass, 0.0, ixx, iyy, izz, conventional=False)
        return loops["position"].gain(), loops["attitude"].gain()

    def loops(self, mass: float, g: float, ixx: float, iyy: float, izz: float,
              conventional: bool) -> dict[str, Loop]:
        """The design problems for a vehicle (kg, m/s^2, kg m^2): the tilt-rotor's
        ``position`` and ``attitude`` loops, or the conventional vehicle's ``hover``."""
        q = np.array(self.q_position + self.q_attitude)
        if conventional:
            A, B = hover_model(mass, g, ixx, iyy, izz)
            R = np.diag((self.r_position[2],) + self.r_attitude)
            return {"hover": Loop(A, B, np.diag(q), R, ERROR_NAMES,
                                  ("dT", "Mx", "My", "Mz"))}
        return {"position": Loop(*position_model(mass), np.diag(q[:6]),
                                 np.diag(self.r_position), ERROR_NAMES[:6],
                                 ("Fx", "Fy", "Fz")),
                "attitude": Loop(*attitude_model(ixx, iyy, izz), np.diag(q[6:]),
                                 np.diag(self.r_attitude), ERROR_NAMES[6:],
                                 ("Mx", "My", "Mz"))}

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector designed for vehicle parameters ``P``."""
        conventional = not P[L.P_TILT_MAX] > 0.0
        loops = self.loops(P[L.P_MASS], P[L.P_G], P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ],
                           conventional)
        C = new_vector(P)
        C[C_FF] = float(self.feedforward)
        C[C_CONV] = float(conventional)
        n = len(ERROR_NAMES)
        if conventional:
            K = loops["hover"].gain()
            full = np.zeros((4, n + len(INTEGRAL_NAMES)))
            full[:, :K.shape[1]] = K
            C[CONV_SLOTS["k"].slice] = full.ravel()
            C[CONV_SLOTS["mixer_inverse"].slice] = mixer_inverse(P).ravel()
        else:
            Kp, Kt = loops["position"].gain(), loops["attitude"].gain()
            C[SLOTS["k_position"].slice] = Kp[:, :6].ravel()
            C[SLOTS["k_attitude"].slice] = Kt[:, :6].ravel()
            C[SLOTS["allocation_pinv"].slice] = allocation_pinv(P).ravel()
            if Kp.shape[1] > 6:     # the integrals of x, y, z (LQI): one gain per axis
                C[C_KINT:C_KINT + 3] = np.diag(Kp[:, 6:9])
                C[C_KINT + 3] = Kt[2, 6]
        return C


def vehicle_loops(config: LQRConfig, vehicle: Any) -> dict[str, Loop]:
    """``config.loops`` for a ``VehicleParams``."""
    return config.loops(vehicle.mass, vehicle.g, vehicle.ixx, vehicle.iyy, vehicle.izz,
                        conventional=not vehicle.tilt_max > 0.0)


def closed_loop_poles(config: LQRConfig, mass: float, ixx: float, iyy: float,
                      izz: float) -> dict[str, np.ndarray]:
    """Eigenvalues of ``A - B K`` of the tilt-rotor's position and attitude loops (1/s)."""
    loops = config.loops(mass, 0.0, ixx, iyy, izz, conventional=False)
    return {k: loop.poles() for k, loop in loops.items()}


@jit_inline
def _dot6(G: np.ndarray, l: int, j: int,
          e: tuple[float, float, float, float, float, float]) -> float:
    # -G[j:j + 6] . e in lane l (written out: a loop inside the lane loop would keep it
    # from vectorising)
    a = 0.0
    a -= G[at(j, l)] * e[0]
    a -= G[at(j + 1, l)] * e[1]
    a -= G[at(j + 2, l)] * e[2]
    a -= G[at(j + 3, l)] * e[3]
    a -= G[at(j + 4, l)] * e[4]
    a -= G[at(j + 5, l)] * e[5]
    return a


@jit_inline
def _gain_row(G: np.ndarray, l: int, k: int, i: int,
              e: tuple[float, float, float, float, float, float]) -> float:
    # -K[i] e for the 3x6 gain stored row-major from row k
    return _dot6(G, l, k + 6 * i, e)


@jit_inline
def integrate_errors(G: np.ndarray, l: int, c: int, cs: int, flags: int, ex: float,
                     ey: float, ez: float, epsi: float) -> None:
    """LQI's integrator in the controller state rows from ``cs``: one forward-Euler step of
    the control period (``CM_PERIOD``, s) of the x, y, z (world NED, m) and yaw (rad)
    errors, each clamped to ``[-integral_limit, integral_limit]``. Anti-windup: no step
    while this update's allocation saturates (``flags != 0``: a rotor or tilt at its limit,
    or no thrust). With ``integrate = 0`` (LQR) the state stays zero."""
    h = G[at(c + CM_PERIOD, l)] * G[at(c + C_INTEGRATE, l)]
    h = h if flags == 0 else 0.0
    lim = G[at(c + C_ILIM, l)]
    G[at(cs, l)] = min(max(G[at(cs, l)] + h * ex, -lim), lim)
    G[at(cs + 1, l)] = min(max(G[at(cs + 1, l)] + h * ey, -lim), lim)
    G[at(cs + 2, l)] = min(max(G[at(cs + 2, l)] + h * ez, -lim), lim)
    G[at(cs + 3, l)] = min(max(G[at(cs + 3, l)] + h * epsi, -lim), lim)


@jit_inline
def lqr_law(G: np.ndarray, l: int, x: int, r: int, p: int, c: int, cs: int, u: int,
            aux: int) -> None:
    """LQR (LQI) + allocation of the tilt-rotor for lane ``l`` of group array ``G``
    (``layout.LANES``; arguments after ``l`` are the rows where the state, reference,
    parameters, controller vector, controller state, command and diagnostics start):
    command ``u``; ``aux = [Fx, Fy, Fz, Mx, My, Mz, flags, 0]`` (body wrench demanded,
    FRD)."""
    m = G[at(c + CM_MASS, l)]
    ff = G[at(c + C_FF, l)] != 0.0
    phi, theta, psi, dphi, dtheta, dpsi = attitude_state(G, l, x, p)
    ep = (G[at(x + L.PX, l)] - G[at(r + L.R_POS0, l)],
          G[at(x + L.VX, l)] - G[at(r + L.R_VEL0, l)],
          G[at(x + L.PY, l)] - G[at(r + L.R_POS0 + 1, l)],
          G[at(x + L.VY, l)] - G[at(r + L.R_VEL0 + 1, l)],
          G[at(x + L.PZ, l)] - G[at(r + L.R_POS0 + 2, l)],
          G[at(x + L.VZ, l)] - G[at(r + L.R_VEL0 + 2, l)])
    et = (phi - G[at(r + L.R_ATT0, l)], dphi - G[at(r + L.R_ATT_RATE0, l)],
          theta - G[at(r + L.R_ATT0 + 1, l)], dtheta - G[at(r + L.R_ATT_RATE0 + 1, l)],
          wrap_angle(psi - G[at(r + L.R_ATT0 + 2, l)]),
          dpsi - G[at(r + L.R_ATT_RATE0 + 2, l)])
    ki = c + C_KINT
    uf0 = _gain_row(G, l, c + C_KPOS, 0, ep) - G[at(ki, l)] * G[at(cs, l)]
    uf1 = _gain_row(G, l, c + C_KPOS, 1, ep) - G[at(ki + 1, l)] * G[at(cs + 1, l)]
    uf2 = _gain_row(G, l, c + C_KPOS, 2, ep) - G[at(ki + 2, l)] * G[at(cs + 2, l)]
    um0 = _gain_row(G, l, c + C_KATT, 0, et)
    um1 = _gain_row(G, l, c + C_KATT, 1, et)
    um2 = _gain_row(G, l, c + C_KATT, 2, et) - G[at(ki + 3, l)] * G[at(cs + 3, l)]
    if ff:
        uf0 += m * G[at(r + L.R_ACC0, l)]
        uf1 += m * G[at(r + L.R_ACC0 + 1, l)]
        uf2 += m * G[at(r + L.R_ACC0 + 2, l)]
        um0 += G[at(c + CM_IXX, l)] * G[at(r + L.R_ATT_ACC0, l)]
        um1 += G[at(c + CM_IXX + 1, l)] * G[at(r + L.R_ATT_ACC0 + 1, l)]
        um2 += G[at(c + CM_IXX + 2, l)] * G[at(r + L.R_ATT_ACC0 + 2, l)]
    uf2 = uf2 - m * G[at(c + CM_G, l)]
    # U_F in body axes; U_M is the body moment
    fx, fy, fz = world_to_body(G[at(x + L.QW, l)], G[at(x + L.QX, l)],
                               G[at(x + L.QY, l)], G[at(x + L.QZ, l)], uf0, uf1, uf2)
    flags = tilt_commands(fx, fy, fz, um0, um1, um2, G, l, c + C_APINV,
                          G[at(c + CM_NMAX, l)], G[at(c + CM_TILT_MAX, l)], u)
    integrate_errors(G, l, c, cs, flags, ep[0], ep[2], ep[4], et[4])
    G[at(aux, l)], G[at(aux + 1, l)], G[at(aux + 2, l)] = fx, fy, fz
    G[at(aux + 3, l)], G[at(aux + 4, l)], G[at(aux + 5, l)] = um0, um1, um2
    G[at(aux + 6, l)] = flags
    G[at(aux + 7, l)] = 0.0


@jit_inline
def _gain16(G: np.ndarray, l: int, j: int, e: tuple[float, ...]) -> float:
    # -K[row] e for one row of 16 gains from row j: 12 errors, then 4 integrals
    return (_dot6(G, l, j, (e[0], e[1], e[2], e[3], e[4], e[5]))
            + _dot6(G, l, j + 6, (e[6], e[7], e[8], e[9], e[10], e[11]))
            - G[at(j + 12, l)] * e[12] - G[at(j + 13, l)] * e[13]
            - G[at(j + 14, l)] * e[14] - G[at(j + 15, l)] * e[15])


@jit_inline
def hover_law(G: np.ndarray, l: int, x: int, r: int, p: int, c: int, cs: int, u: int,
              aux: int) -> None:
    """LQR (LQI) of the conventional vehicle for lane ``l`` (arguments as ``lqr_law``):
    ``[dT, Mx, My, Mz] = -K [e; I]`` in the heading frame, ``T = m g + dT``, through the
    inverse mixer; ``aux = [0, 0, -T, Mx, My, Mz, flags, 0]``."""
    phi, theta, psi, dphi, dtheta, dpsi = attitude_state(G, l, x, p)
    qw, qx = G[at(x + L.QW, l)], G[at(x + L.QX, l)]
    qy, qz = G[at(x + L.QY, l)], G[at(x + L.QZ, l)]
    # heading: the body x axis projected on the horizontal plane, R11 and R21 (any norm)
    hx = qw * qw + qx * qx - qy * qy - qz * qz
    hy = 2.0 * (qx * qy + qw * qz)
    h = math.sqrt(hx * hx + hy * hy)
    level = h > 1e-12
    cy = hx / h if level else 1.0
    sy = hy / h if level else 0.0
    ex = G[at(x + L.PX, l)] - G[at(r + L.R_POS0, l)]
    ey = G[at(x + L.PY, l)] - G[at(r + L.R_POS0 + 1, l)]
    evx = G[at(x + L.VX, l)] - G[at(r + L.R_VEL0, l)]
    evy = G[at(x + L.VY, l)] - G[at(r + L.R_VEL0 + 1, l)]
    ix, iy = G[at(cs, l)], G[at(cs + 1, l)]
    m, g = G[at(c + CM_MASS, l)], G[at(c + CM_G, l)]
    # feedforward (ff = 1): the reference's horizontal acceleration as the tilt that makes
    # it (ddx = -g theta, ddy = g phi), its vertical one and its Euler accelerations as
    # thrust and moments
    ff = G[at(c + C_FF, l)]
    ax, ay = G[at(r + L.R_ACC0, l)], G[at(r + L.R_ACC0 + 1, l)]
    phi_ff = ff * (cy * ay - sy * ax) / g
    theta_ff = -ff * (cy * ax + sy * ay) / g
    epsi = wrap_angle(psi - G[at(r + L.R_ATT0 + 2, l)])
    e = (cy * ex + sy * ey, cy * evx + sy * evy, cy * ey - sy * ex, cy * evy - sy * evx,
         G[at(x + L.PZ, l)] - G[at(r + L.R_POS0 + 2, l)],
         G[at(x + L.VZ, l)] - G[at(r + L.R_VEL0 + 2, l)],
         phi - G[at(r + L.R_ATT0, l)] - phi_ff, dphi - G[at(r + L.R_ATT_RATE0, l)],
         theta - G[at(r + L.R_ATT0 + 1, l)] - theta_ff,
         dtheta - G[at(r + L.R_ATT_RATE0 + 1, l)],
         epsi, dpsi - G[at(r + L.R_ATT_RATE0 + 2, l)],
         cy * ix + sy * iy, cy * iy - sy * ix, G[at(cs + 2, l)], G[at(cs + 3, l)])
    k = c + C_K
    thrust = m * (g - ff * G[at(r + L.R_ACC0 + 2, l)]) + _gain16(G, l, k, e)
    mx = _gain16(G, l, k + 16, e) + ff * G[at(c + CM_IXX, l)] * G[at(r + L.R_ATT_ACC0, l)]
    my = _gain16(G, l, k + 32, e) + ff * G[at(c + CM_IXX + 1, l)] * G[
        at(r + L.R_ATT_ACC0 + 1, l)]
    mz = _gain16(G, l, k + 48, e) + ff * G[at(c + CM_IXX + 2, l)] * G[
        at(r + L.R_ATT_ACC0 + 2, l)]
    flags = rotor_commands(thrust, mx, my, mz, G, l, c + C_MINV, G[at(c + CM_NMAX, l)], u)
    integrate_errors(G, l, c, cs, flags, ex, ey, e[4], epsi)
    G[at(aux, l)], G[at(aux + 1, l)], G[at(aux + 2, l)] = 0.0, 0.0, -thrust
    G[at(aux + 3, l)], G[at(aux + 4, l)], G[at(aux + 5, l)] = mx, my, mz
    G[at(aux + 6, l)] = flags
    G[at(aux + 7, l)] = 0.0


@jit_inline
def lqr_group(G: np.ndarray, nl: int) -> None:
    """The LQR (LQI) law for lanes ``0:nl`` of a group array (``rotorlab.group``): the
    conventional vehicle's or the tilt-rotor's, as lane 0's controller vector says (a
    group flies one vehicle kind: a scenario's batch does)."""
    if G[at(G_C + C_CONV, 0)] != 0.0:
        for l in range(nl):
            hover_law(G, l, G_X, G_R, G_P, G_C, G_CS, G_U, G_AUX)
            G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]
    else:
        for l in range(nl):
            lqr_law(G, l, G_X, G_R, G_P, G_C, G_CS, G_U, G_AUX)
            G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]


@jit_alloc
def lqr_control(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray, u: np.ndarray,
                aux: np.ndarray) -> None:
    """``lqr_group`` for one vehicle's 1-D state ``x``, reference ``r``, parameters ``P``
    and controller vector ``C`` (controller state zero): writes command ``u`` and
    diagnostics ``aux``."""
    G = one_lane(x, r, P, C)
    lqr_group(G, 1)
    unload_command(G, u, aux)


def design(config: LQRConfig, scenario: Any) -> dict[str, Any]:
    """``rotorlab design``'s part of an LQR or LQI: each loop's gain with the names of its
    states (columns) and inputs (rows), its closed-loop poles and the weights."""
    loops = vehicle_loops(config, scenario.vehicle)
    return {"lqr_gains": {k: loop.gain().tolist() for k, loop in loops.items()},
            "lqr_states": {k: list(loop.states) for k, loop in loops.items()},
            "lqr_inputs": {k: list(loop.inputs) for k, loop in loops.items()},
            "closed_loop_poles": {k: loop.poles() for k, loop in loops.items()},
            "weights": cfg_table(config)}


def check(config: LQRConfig, vehicle: Any) -> None:
    """``ConfigError`` when the weights have no stabilising solution for ``vehicle``."""
    from ..errors import ConfigError

    src = type(config).__name__
    for name, loop in vehicle_loops(config, vehicle).items():
        try:
            loop.gain()
        except (ValueError, np.linalg.LinAlgError) as e:
            key = {"position": "q_position/r_position", "attitude": "q_attitude/r_attitude"
                   }.get(name, "q_position/q_attitude/r_position/r_attitude")
            if hasattr(config, "q_integral"):
                key += "/q_integral"
            raise ConfigError(src, key, "these LQR weights have no "
                              f"stabilising solution ({str(e).splitlines()[0]})") from None


def cfg_table(config: Any) -> dict[str, Any]:
    """The config's fields as JSON-ready values."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(config).items()}


SPEC = register_controller(ControllerSpec(
    name="lqr", module=__name__, config=LQRConfig, vehicles=("tilt_rotor", "conventional"),
    law=lqr_group, pack=lambda config, P: config.pack(P), slots=SLOTS, aux_names=AUX_NAMES,
    description="LQR: after nonlinear separation with pseudo-inverse allocation on a "
                "tilt-rotor (paper 2); about hover through the mixer on a conventional "
                "quadrotor",
    design=design, flags_names=FLAG_NAMES, check=check))
