"""``external``: a controller that runs outside the kernel, in Python.

A user's controller is any callable ``controller(t, obs) -> command``
(``sim.external``): the compiled plant advances between its calls, at the control rate.
What it returns reaches the kernel through the rows ``group.G_CIN`` of each vehicle, and
this plug-in's law turns it into the actuator command:

* actuator commands (``rotorlab.Actuators``, or an array of ``layout.NU``): rotor speeds
  clipped to ``[0, rotor_speed_max]`` and tilts to ``[-tilt_max, tilt_max]``, each clip
  flagged as the allocation flags it;
* a body wrench (``rotorlab.Wrench``: force in N and moment in N m, body FRD): through the
  vehicle's own allocation, ``A^+`` then clipping for a tilt-rotor (paper 2 eq. 13-15), the
  inverse mixer for a conventional quadrotor (thrust ``-Fz``).

Diagnostics: the wrench asked for (zeros with actuator commands) and the flags.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..group import G_AUX, G_C, G_CFLAGS, G_CIN, G_U, at

from .allocation import (FLAG_NAMES, allocation_pinv, clip_command, mixer_inverse,
                         rotor_commands, tilt_commands)
from .base import ControllerSpec, new_vector, register_controller

INPUTS = ("actuators", "wrench")
SLOTS = L.Layout("external", start=L.CM_OWN0, capacity=L.NC)
C_TILTING = SLOTS.add("tilting", doc="1: allocate through A^+, 0: through the mixer")
C_APINV = SLOTS.add("allocation_pinv", 48, doc="A^+, 8x6 row-major")
C_MINV = SLOTS.add("mixer_inverse", 16, doc="4x4 row-major")
IN_MODE = L.NCIN - 1
"""Row of ``G_CIN`` after the values: 0 actuator commands, 1 a body wrench."""
AUX_NAMES = ("Fx_cmd", "Fy_cmd", "Fz_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "alloc_flags",
             "unused")


@dataclass(frozen=True)
class External:
    """Settings of a controller outside the kernel.

    Attributes:
        entry_point: ``"module:name"`` of a callable ``(t, obs) -> command``, or of a
            class or factory that returns one when called with no arguments; this is how
            a scenario file names a user's controller. Empty when the callable is given
            from Python.
    """

    entry_point: str = field(default="", metadata={"doc": "module:name of the callable"})

    def __post_init__(self) -> None:
        ep = self.entry_point
        if not isinstance(ep, str):
            from ..errors import ConfigError
            raise ConfigError("External", "entry_point", f"must be a string, got {ep!r}")
        if ep and (ep.count(":") != 1 or not all(ep.split(":"))):
            from ..errors import ConfigError
            raise ConfigError("External", "entry_point",
                              f"must be \"module:name\", got {ep!r}")

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Controller vector: the vehicle model and both allocations."""
        C = new_vector(P)
        C[C_TILTING] = 1.0 if P[L.P_TILT_MAX] > 0.0 else 0.0
        C[SLOTS["allocation_pinv"].slice] = allocation_pinv(P).ravel()
        C[SLOTS["mixer_inverse"].slice] = mixer_inverse(P).ravel()
        return C


@jit_inline
def _actuators(G: np.ndarray, l: int) -> int:
    nmax, amax = G[at(G_C + L.CM_NMAX, l)], G[at(G_C + L.CM_TILT_MAX, l)]
    flags = 0
    for i in range(L.NROTORS):
        flags |= clip_command(G, l, G_U, i, G[at(G_CIN + L.CMD_ROTOR0 + i, l)],
                              G[at(G_CIN + L.CMD_TILT0 + i, l)], nmax, amax)
    return flags


@jit_inline
def external_group(G: np.ndarray, nl: int) -> None:
    """Lower each lane's input rows ``G_CIN`` to its command (see the module docstring)."""
    for l in range(nl):
        wrench = G[at(G_CIN + IN_MODE, l)] != 0.0
        fx, fy, fz = G[at(G_CIN, l)], G[at(G_CIN + 1, l)], G[at(G_CIN + 2, l)]
        mx, my, mz = G[at(G_CIN + 3, l)], G[at(G_CIN + 4, l)], G[at(G_CIN + 5, l)]
        if not wrench:
            flags = _actuators(G, l)
            fx = fy = fz = mx = my = mz = 0.0
        elif G[at(G_C + C_TILTING, l)] != 0.0:
            flags = tilt_commands(fx, fy, fz, mx, my, mz, G, l, G_C + C_APINV,
                                  G[at(G_C + L.CM_NMAX, l)], G[at(G_C + L.CM_TILT_MAX, l)],
                                  G_U)
        else:
            flags = rotor_commands(-fz, mx, my, mz, G, l, G_C + C_MINV,
                                   G[at(G_C + L.CM_NMAX, l)], G_U)
        G[at(G_AUX, l)], G[at(G_AUX + 1, l)], G[at(G_AUX + 2, l)] = fx, fy, fz
        G[at(G_AUX + 3, l)], G[at(G_AUX + 4, l)], G[at(G_AUX + 5, l)] = mx, my, mz
        G[at(G_AUX + 6, l)] = flags
        G[at(G_AUX + 7, l)] = 0.0
        G[at(G_CFLAGS, l)] = flags


SPEC = register_controller(ControllerSpec(
    name="external", module=__name__, config=External,
    vehicles=("tilt_rotor", "conventional"), law=external_group,
    pack=lambda config, P: config.pack(P), slots=SLOTS, aux_names=AUX_NAMES,
    description="your own controller, a Python callable called at the control rate",
    flags_names=FLAG_NAMES))


