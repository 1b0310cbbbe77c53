"""Rotor geometry and every effectiveness matrix computed from it (never typed in).

A vehicle has four rotors. Rotor ``i`` sits at ``O_i = Rz(a_i) [l, 0, 0]`` in the body frame
(FRD), its frame is ``B_R_Ri = Rz(a_i) Rx(alpha_i)`` (it tilts about its own arm), it pushes
with ``T_i = [0, 0, -k_f n_i^2]`` and its drag reacts on the body with
``Q_i = [0, 0, s_i k_m n_i^2]``, both in the rotor frame (paper 2 eq. 2, 5). ``s_i = +1``
means the rotor spins about its -z axis (anticlockwise seen from above), so its drag
pushes the body clockwise seen from above.

With ``N_l,i = n_i^2 sin(alpha_i)`` and ``N_v,i = n_i^2 cos(alpha_i)`` (paper 2 eq. 13) the
wrench is linear: ``[F; M] = A N`` with the constant 6x8 matrix ``A``. A conventional
quadrotor is the same vehicle with every ``alpha_i = 0``: its mixer is the ``N_v`` columns.

Layouts shipped (arm angles ``a_i`` in deg, spin signs ``s_i``):

* ``tilt_plus`` (paper 2): rotor 1 front, 2 right, 3 back, 4 left, ``a_i = (i-1) 90``,
  ``s_i = (-1)^(i-1)``.
* ``paper1_plus`` (paper 1): rotor 1 right, 2 front, 3 left, 4 back, ``a = (90, 0, -90, 180)``,
  ``s = (-1, +1, -1, +1)``. Paper 1 writes z up (x forward, y left, z up); its body axes map
  onto FRD by a half turn about x, so its ``U2`` is the FRD roll moment over ``d``, its ``U3``
  is minus the FRD pitch moment over ``d`` and its ``U4`` minus the FRD yaw moment. With this
  layout eq. 10 follows exactly (``paper1_mixer``), rotors 1 and 3 rolling, 2 and 4 pitching.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import layout as L
from . import validation as V
from ._jit import jit_alloc, jit_inline
from .errors import ConfigError
from .frames import rot_x, rot_z
from .group import at, load_rows

W = L.LANES


@dataclass(frozen=True)
class RotorGeometry:
    """Where the four rotors are and which way they spin.

    Attributes:
        arm_length: distance ``l`` from the centre of mass to each rotor hub, m.
        arm_angles: angle ``a_i`` of each arm from body x towards body y (FRD), rad.
        spins: drag-torque sign ``s_i`` of each rotor, +1 or -1.

    Numbers may be Python or numpy scalars, the two sequences tuples, lists or 1-D arrays;
    they are stored as ``float`` and tuples of ``float``. A bad value raises
    :class:`~rotorlab.errors.ConfigError` (``RotorGeometry: <field>: <problem>``).
    """

    arm_length: float
    arm_angles: tuple[float, float, float, float]
    spins: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.store(self, "arm_length", V.real(src, "arm_length", self.arm_length, positive=True))
        V.store(self, "arm_angles", V.vector(src, "arm_angles", self.arm_angles, 4))
        spins = V.vector(src, "spins", self.spins, 4)
        for i, s in enumerate(spins):
            if s not in (1.0, -1.0):
                raise ConfigError(src, f"spins[{i}]", f"must be +1 or -1, got {V.show(s)}")
        V.store(self, "spins", spins)


LAYOUTS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "tilt_plus": ((0.0, 90.0, 180.0, 270.0), (1.0, -1.0, 1.0, -1.0)),
    "paper1_plus": ((90.0, 0.0, -90.0, 180.0), (-1.0, 1.0, -1.0, 1.0)),
}
"""Named layouts: arm angles in degrees and spin signs."""


def layout_geometry(name: str, arm_length: float) -> RotorGeometry:
    """The named layout of ``LAYOUTS`` with arm length ``arm_length`` (m)."""
    V.choice("layout_geometry", "name", name, LAYOUTS)
    angles, spins = LAYOUTS[name]
    return RotorGeometry(arm_length, tuple(math.radians(a) for a in angles), spins)  # type: ignore[arg-type]


@jit_inline
def rotor_wrench(G: np.ndarray, l: int, p: int, i: int, n_l: float,
                 n_v: float) -> tuple[float, float, float, float, float, float]:
    """Rotor ``i``'s force and moment ``(Fx, Fy, Fz, Mx, My, Mz)`` (body FRD, N and N m) for
    the vehicle in lane ``l`` whose parameters start at row ``p`` of group array ``G``
    (``layout.LANES``).

    ``n_l = n^2 sin(alpha)``, ``n_v = n^2 cos(alpha)`` in rad^2/s^2. This is the single
    place where thrust and drag torque turn into a body wrench.
    """
    ca, sa = G[at(p + L.P_ARM_COS0 + i, l)], G[at(p + L.P_ARM_SIN0 + i, l)]
    kf, km, arm = G[at(p + L.P_KF, l)], G[at(p + L.P_KM, l)], G[at(p + L.P_ARM, l)]
    s = G[at(p + L.P_SPIN0 + i, l)]
    # rotor-frame vectors [0, n_l, -n_v] (thrust / k_f) and [0, -n_l, n_v] (drag / k_m),
    # rotated by Rz(a): Rz(a) [0, y, z] = [-sa y, ca y, z]
    fx, fy, fz = -sa * kf * n_l, ca * kf * n_l, -kf * n_v
    ox, oy = arm * ca, arm * sa
    # O x F with O = [ox, oy, 0], plus the drag torque
    return (fx, fy, fz, oy * fz + s * km * (sa * n_l), -ox * fz + s * km * (-ca * n_l),
            ox * fy - oy * fx + s * km * n_v)


@jit_alloc
def _wrench_matrix(P: np.ndarray) -> np.ndarray:
    G = np.empty(P.shape[0] * W)
    load_rows(G, 0, 0, P)
    A = np.zeros((6, 8))
    for i in range(4):
        col_l = rotor_wrench(G, 0, 0, i, 1.0, 0.0)
        col_v = rotor_wrench(G, 0, 0, i, 0.0, 1.0)
        for k in range(6):
            A[k, 2 * i] = col_l[k]
            A[k, 2 * i + 1] = col_v[k]
    return A


def packed_vector(P: np.ndarray, who: str) -> np.ndarray:
    """``P`` as a 1-D ``float64`` array of length ``layout.NP`` (one vehicle's packed
    parameters, ``params.pack``), else a one-line ``ValueError`` naming ``who``.

    A wrong shape is a programming error rather than bad user input, hence ``ValueError``
    and not ``ConfigError``: the compiled code would read past the end of a short vector."""
    try:
        a = np.asarray(P, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{who}: P must be a packed parameter vector of {L.NP} numbers "
                         f"(rotorlab.params.pack), got {type(P).__name__}") from None
    if a.shape != (L.NP,):
        raise ValueError(f"{who}: P must be a packed parameter vector of shape ({L.NP},) "
                         f"(rotorlab.params.pack; one vehicle, not a batch), got shape "
                         f"{a.shape}")
    return a


def wrench_matrix(P: np.ndarray) -> np.ndarray:
    """Constant 6x8 matrix ``A`` of paper 2 eq. 13 (corrected).

    Rows: body ``Fx, Fy, Fz`` (N) and ``Mx, My, Mz`` (N m), FRD. Columns:
    ``N_l1, N_v1, ..., N_l4, N_v4`` (rad^2/s^2). ``P`` is a packed parameter vector
    (shape ``(layout.NP,)``; any other shape raises ``ValueError``).
    """
    return _wrench_matrix(packed_vector(P, "wrench_matrix"))


def tilt_effectiveness(P: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """6x4 ``A(alpha)`` of paper 2 eq. 11-12 (corrected): wrench = ``A(alpha) n^2``.

    ``alpha``: the four tilt angles, rad (shape ``(4,)``; any other shape raises
    ``ValueError``)."""
    A8 = wrench_matrix(packed_vector(P, "tilt_effectiveness"))
    try:
        alpha = np.asarray(alpha, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("tilt_effectiveness: alpha must be 4 tilt angles (rad), got "
                         f"{type(alpha).__name__}") from None
    if alpha.shape != (4,):
        raise ValueError(f"tilt_effectiveness: alpha must be 4 tilt angles (rad) of shape "
                         f"(4,), got shape {alpha.shape}")
    return A8[:, 0::2] * np.sin(alpha) + A8[:, 1::2] * np.cos(alpha)


def conventional_mixer(P: np.ndarray) -> np.ndarray:
    """4x4 matrix from ``n_i^2`` to ``[T, Mx, My, Mz]`` with all tilts at zero.

    ``T = -Fz`` is the total thrust (N, positive up the body); moments in FRD (N m).
    """
    A0 = wrench_matrix(packed_vector(P, "conventional_mixer"))[:, 1::2]
    return np.vstack([-A0[2], A0[3], A0[4], A0[5]])


def paper1_mixer(P: np.ndarray) -> np.ndarray:
    """Paper 1's eq. 10 matrix, obtained from the geometry: ``[U1..U4] = M [w1^2..w4^2]``.

    Converts the FRD mixer to the paper's z-up body axes: ``U1 = T``, ``U2 = Mx / d``,
    ``U3 = -My / d``, ``U4 = -Mz``.
    """
    P = packed_vector(P, "paper1_mixer")
    M = conventional_mixer(P)
    d = P[L.P_ARM]
    return np.vstack([M[0], M[1] / d, -M[2] / d, -M[3]])


def rotor_frames(geometry: RotorGeometry,
                 tilt: np.ndarray | tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Each rotor's hub and frame in the body (FRD), for drawing and checking.

    Returns ``(hubs, frames)``: ``hubs[i] = O_i = Rz(a_i) [l, 0, 0]`` (m, shape ``(4, 3)``)
    and ``frames[i] = B_R_Ri = Rz(a_i) Rx(alpha_i)`` (shape ``(4, 3, 3)``), whose columns
    are the rotor frame's x (along the arm), y and z (the rotor axis; thrust points along
    ``-z``, so the thrust direction is ``-frames[i][:, 2] = Rz(a_i) [0, sin(alpha_i),
    -cos(alpha_i)]``). ``tilt``: the four tilt angles ``alpha_i``, rad.
    """
    alpha = np.asarray(tilt, dtype=np.float64).reshape(4)
    hubs = np.empty((4, 3))
    frames = np.empty((4, 3, 3))
    for i, a in enumerate(geometry.arm_angles):
        Rz = rot_z(a)
        hubs[i] = Rz @ np.array([geometry.arm_length, 0.0, 0.0])
        frames[i] = Rz @ rot_x(alpha[i])
    return hubs, frames
