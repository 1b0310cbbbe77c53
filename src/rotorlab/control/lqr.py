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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from .. import layout as L
from .. import validation as V
from .._jit import jit_alloc, jit_inline
from ..group import G_AUX, G_C, G_CFLAGS, G_P, G_R, G_U, G_X, at
from ..frames import world_to_body, wrap_angle
from ..layout import CM_G, CM_IXX, CM_MASS, CM_NMAX, CM_TILT_MAX
from ..models.dynamics import attitude_state
from .allocation import FLAG_NAMES, allocation_pinv, tilt_commands
from .base import ControllerSpec, new_vector, one_lane, register_controller, unload_command

SLOTS = L.Layout("lqr", start=L.CM_OWN0, capacity=L.NC)
C_KPOS = SLOTS.add("k_position", 18, doc="K_p, 3x6 row-major")
C_KATT = SLOTS.add("k_attitude", 18, doc="K_T, 3x6 row-major")
C_APINV = SLOTS.add("allocation_pinv", 48, doc="A^+, 8x6 row-major")
C_FF = SLOTS.add("feedforward", doc="1: add the reference's accelerations")
AUX_NAMES = ("Fx_cmd", "Fy_cmd", "Fz_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "alloc_flags",
             "unused")
"""Diagnostics: the body wrench demanded (FRD, N and N m) and the allocation flags."""
A_FLAGS = AUX_NAMES.index("alloc_flags")

PAPER_Q_POS = (81.7, 12.4, 81.7, 12.4, 81.7, 12.4)
PAPER_Q_ATT = (15.0, 2.8, 15.0, 2.8, 15.0, 2.8)
PAPER_R = (1.0, 1.0, 1.0)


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


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray,
                                                                                 np.ndarray]:
    """Continuous LQR: ``(K, P)`` with ``K = R^-1 B' P`` and ``P`` the CARE solution."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return K, P


@dataclass(frozen=True)
class LQRConfig:
    """LQR weights (diagonals of eq. 25) and options.

    Attributes:
        q_position, r_position: diagonal of ``Q_p`` (6) and ``R_p`` (3).
        q_attitude, r_attitude: diagonal of ``Q_T`` (6) and ``R_T`` (3).
        feedforward: add the reference's acceleration (``m ddP_d``, ``I ddTheta_d``); the
            paper's law has none.

    The diagonals may be tuples, lists or 1-D arrays of Python or numpy numbers and are
    stored as tuples of ``float``; a wrong length, a negative ``Q`` entry or a non-positive
    ``R`` entry raises ``ConfigError``. (Whether the weights have a stabilising solution for
    a given vehicle is checked where vehicle and weights meet: the scenario loader.)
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
        """``(K_p, K_T)``, each 3x6."""
        Kp, _ = lqr_gain(*position_model(mass), np.diag(self.q_position),
                         np.diag(self.r_position))
        Kt, _ = lqr_gain(*attitude_model(ixx, iyy, izz), np.diag(self.q_attitude),
                         np.diag(self.r_attitude))
        return Kp, Kt

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector designed for vehicle parameters ``P``."""
        Kp, Kt = self.gains(P[L.P_MASS], P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ])
        C = new_vector(P)
        C[SLOTS["k_position"].slice] = Kp.ravel()
        C[SLOTS["k_attitude"].slice] = Kt.ravel()
        C[SLOTS["allocation_pinv"].slice] = allocation_pinv(P).ravel()
        C[C_FF] = float(self.feedforward)
        return C


def closed_loop_poles(config: LQRConfig, mass: float, ixx: float, iyy: float,
                      izz: float) -> dict[str, np.ndarray]:
    """Eigenvalues of ``A - B K`` of the position and attitude loops (1/s)."""
    Kp, Kt = config.gains(mass, ixx, iyy, izz)
    Ap, Bp = position_model(mass)
    At, Bt = attitude_model(ixx, iyy, izz)
    return {"position": np.linalg.eigvals(Ap - Bp @ Kp),
            "attitude": np.linalg.eigvals(At - Bt @ Kt)}


@jit_inline
def _gain_row(G: np.ndarray, l: int, k: int, i: int,
              e: tuple[float, float, float, float, float, float]) -> float:
    # -K[i] e for the 3x6 gain stored row-major from row k (written out: a loop inside the
    # lane loop would keep it from vectorising)
    j = k + 6 * i
    a = 0.0
    a -= G[at(j, l)] * e[0]
    a -= G[at(j + 1, l)] * e[1]
    a -= G[at(j + 2, l)] * e[2]
    a -= G[at(j + 3, l)] * e[3]
    a -= G[at(j + 4, l)] * e[4]
    a -= G[at(j + 5, l)] * e[5]
    return a


@jit_inline
def lqr_law(G: np.ndarray, l: int, x: int, r: int, p: int, c: int, u: int,
            aux: int) -> None:
    """LQR + allocation for lane ``l`` of group array ``G`` (``layout.LANES``; arguments
    after ``l`` are the rows where the state, reference, parameters, controller vector,
    command and diagnostics start): command ``u``; ``aux = [Fx, Fy, Fz, Mx, My, Mz, flags,
    0]`` (body wrench demanded, FRD)."""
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
    uf0 = _gain_row(G, l, c + C_KPOS, 0, ep)
    uf1 = _gain_row(G, l, c + C_KPOS, 1, ep)
    uf2 = _gain_row(G, l, c + C_KPOS, 2, ep)
    um0 = _gain_row(G, l, c + C_KATT, 0, et)
    um1 = _gain_row(G, l, c + C_KATT, 1, et)
    um2 = _gain_row(G, l, c + C_KATT, 2, et)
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
    G[at(aux, l)], G[at(aux + 1, l)], G[at(aux + 2, l)] = fx, fy, fz
    G[at(aux + 3, l)], G[at(aux + 4, l)], G[at(aux + 5, l)] = um0, um1, um2
    G[at(aux + 6, l)] = flags
    G[at(aux + 7, l)] = 0.0


@jit_inline
def lqr_group(G: np.ndarray, nl: int) -> None:
    """The LQR law for lanes ``0:nl`` of a group array (``rotorlab.group``)."""
    for l in range(nl):
        lqr_law(G, l, G_X, G_R, G_P, G_C, G_U, G_AUX)
        G[at(G_CFLAGS, l)] = G[at(G_AUX + A_FLAGS, l)]


@jit_alloc
def lqr_control(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray, u: np.ndarray,
                aux: np.ndarray) -> None:
    """``lqr_law`` for one vehicle's 1-D state ``x``, reference ``r``, parameters ``P`` and
    controller vector ``C``: writes command ``u`` and diagnostics ``aux``."""
    G = one_lane(x, r, P, C)
    lqr_group(G, 1)
    unload_command(G, u, aux)


def _design(config: LQRConfig, scenario: Any) -> dict[str, Any]:
    v = scenario.vehicle
    Kp, Kt = config.gains(v.mass, v.ixx, v.iyy, v.izz)
    poles = closed_loop_poles(config, v.mass, v.ixx, v.iyy, v.izz)
    return {"lqr_gains": {"position": Kp.tolist(), "attitude": Kt.tolist()},
            "closed_loop_poles": {k: p for k, p in poles.items()},
            "weights": {"q_position": list(config.q_position),
                        "r_position": list(config.r_position),
                        "q_attitude": list(config.q_attitude),
                        "r_attitude": list(config.r_attitude),
                        "feedforward": config.feedforward}}


def _check(config: LQRConfig, vehicle: Any) -> None:
    from ..errors import ConfigError

    for loop, plant, q, r in (
            ("position", position_model(vehicle.mass), config.q_position, config.r_position),
            ("attitude", attitude_model(vehicle.ixx, vehicle.iyy, vehicle.izz),
             config.q_attitude, config.r_attitude)):
        try:
            lqr_gain(*plant, np.diag(q), np.diag(r))
        except (ValueError, np.linalg.LinAlgError) as e:
            raise ConfigError("LQRConfig", f"q_{loop}/r_{loop}", "these LQR weights have no "
                              f"stabilising solution ({str(e).splitlines()[0]})") from None


SPEC = register_controller(ControllerSpec(
    name="lqr", module=__name__, config=LQRConfig, vehicles=("tilt_rotor",), law=lqr_group,
    pack=lambda config, P: config.pack(P), slots=SLOTS, aux_names=AUX_NAMES,
    description="LQR after nonlinear separation, pseudo-inverse allocation (paper 2)",
    design=_design, flags_names=FLAG_NAMES, check=_check))
