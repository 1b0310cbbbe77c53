"""LQI: the LQR of ``control.lqr`` with integral action on the position and the yaw, for
both vehicles.

The controller state (``lqr.STATE``, zero at the start of a run) holds the integrals of
the x, y, z errors (world NED, m s) and of the yaw error (rad s). The design model is the
LQR's augmented by ``dI/dt = e``:

* tilt-rotor: per axis of paper 2's decoupled double integrators the state
  ``[error, error rate, integral of error]`` for x, y, z and yaw (roll and pitch keep
  ``[error, error rate]``); ``K_p`` is 3x9 and ``K_T`` 3x7, states in ``lqr.ERROR_NAMES``
  order then the integrals;
* conventional: the 12-state hover model (``lqr.hover_model``) plus the four integrals,
  ``K`` 4x16 (the x and y integrals turned into the heading frame with the errors).

``Q`` gets ``q_integral`` on the integrals, ``R`` is the LQR's. The integrals take one
forward-Euler step of the control period per update (``lqr.integrate_errors``), after the
command is computed from the integrals so far.

Anti-windup, two measures: (1) conditional integration: an update whose allocation
saturates (any allocation flag: a rotor at its speed limit or asked for negative thrust, a
tilt at its limit, no thrust) leaves the integrals as they are; (2) each integral is
clamped to ``[-integral_limit, integral_limit]``.
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from .. import validation as V
from .allocation import FLAG_NAMES
from .base import ControllerSpec, register_controller
from .lqr import (AUX_NAMES, INTEGRAL_NAMES, INTEGRATED, SLOTS, STATE, C_ILIM, C_INTEGRATE,
                  LQRConfig, Loop, check, design, lqr_group, with_integrals)

_AUGMENT = {"position": ((0, 2, 4), slice(0, 3)), "attitude": ((4,), slice(3, 4)),
            "hover": (INTEGRATED, slice(0, 4))}
"""Per design loop: which of its states are integrated, and which integrals they are
(``lqr.INTEGRAL_NAMES``)."""

DEFAULT_Q_INTEGRAL = (100.0, 100.0, 100.0, 10.0)
"""Weights of the integrals of the x, y, z errors (1/(m s)^2) and of the yaw error
(1/(rad s)^2)."""


@dataclass(frozen=True)
class LQIConfig(LQRConfig):
    """LQR weights and options (``LQRConfig``, same defaults) plus the integral action.

    Attributes:
        q_integral: weights of the integrals of the x, y, z errors (1/(m s)^2) and the
            yaw error (1/(rad s)^2); positive.
        integral_limit: clamp of each integral (m s for position, rad s for yaw);
            positive.
    """

    q_integral: tuple[float, ...] = DEFAULT_Q_INTEGRAL
    integral_limit: float = 2.0

    def __post_init__(self) -> None:
        super().__post_init__()
        src = type(self).__name__
        V.store(self, "q_integral", V.vector(src, "q_integral", self.q_integral, 4,
                                             positive=True))
        V.store(self, "integral_limit", V.real(src, "integral_limit", self.integral_limit,
                                               positive=True))

    def loops(self, mass: float, g: float, ixx: float, iyy: float, izz: float,
              conventional: bool) -> dict[str, Loop]:
        """``LQRConfig.loops`` augmented by the integrals of x, y, z and yaw."""
        out = {}
        for name, loop in super().loops(mass, g, ixx, iyy, izz, conventional).items():
            rows, which = _AUGMENT[name]
            A, B = with_integrals(loop.A, loop.B, rows)
            Q = np.diag(np.concatenate([np.diag(loop.Q), self.q_integral[which]]))
            out[name] = Loop(A, B, Q, loop.R, loop.states + INTEGRAL_NAMES[which],
                             loop.inputs)
        return out

    def pack(self, P: np.ndarray) -> np.ndarray:
        """``LQRConfig.pack`` with the integral gains, integration on and the clamp."""
        C = super().pack(P)
        C[C_INTEGRATE] = 1.0
        C[C_ILIM] = self.integral_limit
        return C


SPEC = register_controller(ControllerSpec(
    name="lqi", module=__name__, config=LQIConfig, vehicles=("tilt_rotor", "conventional"),
    law=lqr_group, pack=lambda config, P: config.pack(P), slots=SLOTS, state=STATE,
    aux_names=AUX_NAMES,
    description="LQR with integral action on position and yaw (anti-windup: conditional "
                "integration while the allocation saturates, and a clamp), both vehicles",
    design=design, flags_names=FLAG_NAMES, check=check))

