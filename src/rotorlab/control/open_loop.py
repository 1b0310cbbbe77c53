"""``open_loop``: a constant actuator command (rotor speeds and tilts), no feedback.

For checking the plant, and as the smallest complete example of a controller plug-in."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..group import G_AUX, G_C, G_CFLAGS, G_U, at
from ..validation import vector
from .base import ControllerSpec, new_vector, register_controller

SLOTS = L.Layout("open_loop", start=L.CM_OWN0, capacity=L.NC)
C_COMMAND = SLOTS.add("command", L.NU, doc="rotor speeds (rad/s), then tilts (rad)")


@dataclass(frozen=True)
class OpenLoop:
    """A constant command: ``rotor_speed`` (rad/s) and ``tilt`` (rad; ``tilt_deg`` in
    files), one per rotor."""

    rotor_speed: tuple[float, ...] = field(default=(0.0,) * L.NROTORS,
                                           metadata={"unit": "rad/s"})
    tilt: tuple[float, ...] = field(default=(0.0,) * L.NROTORS, metadata={"deg": True})

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotor_speed", vector(
            "OpenLoop", "rotor_speed", self.rotor_speed, L.NROTORS, nonneg=True))
        object.__setattr__(self, "tilt", vector("OpenLoop", "tilt", self.tilt,
                                                      L.NROTORS))

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector (the design model and the command)."""
        C = new_vector(P)
        C[C_COMMAND:C_COMMAND + L.NROTORS] = self.rotor_speed
        C[C_COMMAND + L.NROTORS:C_COMMAND + L.NU] = self.tilt
        return C


@jit_inline
def open_loop_group(G: np.ndarray, nl: int) -> None:
    """Copy each lane's constant command into its command rows; no diagnostics."""
    for i in range(L.NU):
        for l in range(nl):
            G[at(G_U + i, l)] = G[at(G_C + C_COMMAND + i, l)]
    for i in range(L.NAUX):
        for l in range(nl):
            G[at(G_AUX + i, l)] = 0.0
    for l in range(nl):
        G[at(G_CFLAGS, l)] = 0.0


SPEC = register_controller(ControllerSpec(
    name="open_loop", module=__name__, config=OpenLoop,
    vehicles=("tilt_rotor", "conventional"), law=open_loop_group,
    pack=lambda config, P: config.pack(P), slots=SLOTS,
    aux_names=tuple(f"unused{i}" for i in range(L.NAUX)),
    description="constant rotor speeds and tilts (no feedback)"))
