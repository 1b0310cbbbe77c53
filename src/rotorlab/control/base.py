"""What a controller plug-in declares, and the registry of them.

A controller is one module under ``control/`` that registers a :class:`ControllerSpec`:

* its config dataclass (validated in ``__post_init__``) and its TOML ``type`` name;
* the vehicles it can fly (``"tilt_rotor"``, ``"conventional"``), checked at load;
* its own slots of the controller vector (a ``layout.Layout`` from ``layout.CM_OWN0``)
  and, if it keeps state between updates (integrators), of the controller state;
* its compiled law ``law(G, nl)``: for lanes ``0:nl`` of a group array (rows in
  ``rotorlab.group``) it reads the state ``G_X``, reference ``G_R``, controller vector
  ``G_C`` and state ``G_CS``, and writes the command ``G_U``, its diagnostics ``G_AUX``
  (named by ``aux_names``) and its allocation flags ``G_CFLAGS``;
* ``pack(config, P)``: its controller vector designed for plant parameters ``P``.

The closed loop, the scenario reader and writer and ``rotorlab design`` take everything
from here; none of them changes when a controller is added (``docs/extending.md``).

The controller vector always starts with the controller's own model of the vehicle
(``layout.CONTROLLER``: mass, gravity, inertia, limits). A controller reads the vehicle only
from there, never from the plant's parameters, so a batch can fly perturbed plants under a
controller designed for the nominal vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .. import layout as L
from .._jit import jit_alloc
from ..errors import ConfigError
from ..group import G_AUX, G_C, G_P, G_R, G_ROWS, G_U, G_X, W, load_rows, store_rows
from ..registry import Registry
from .constrained import Allocation, allocation_block

VEHICLE_KINDS = ("tilt_rotor", "conventional")
"""``tilt_rotor``: rotors that tilt (``tilt_max > 0``); ``conventional``: fixed rotors."""


def vehicle_kind(vehicle: Any) -> str:
    """``"tilt_rotor"`` when the vehicle's rotors can tilt, else ``"conventional"``."""
    return "tilt_rotor" if vehicle.tilt_max > 0.0 else "conventional"


@dataclass(frozen=True)
class ControllerSpec:
    """A controller plug-in's declaration (see the module docstring)."""

    name: str
    module: str
    config: type
    vehicles: tuple[str, ...]
    law: Any
    pack: Callable[[Any, np.ndarray], np.ndarray]
    slots: L.Layout
    aux_names: tuple[str, ...]
    state: L.Layout | None = None
    description: str = ""
    design: Callable[[Any, Any], dict[str, Any]] | None = None
    flags_names: dict[int, str] = field(default_factory=dict)
    check: Callable[[Any, Any], None] | None = None
    """``check(config, vehicle)``: a ``ConfigError`` (source: the config's class name) when
    the config cannot be designed for that vehicle (e.g. LQR weights with no solution)."""

    def check_vehicle(self, vehicle: Any, source: str = "(python)",
                      key: str = "controller.type") -> None:
        """``ConfigError`` unless this controller can fly ``vehicle``."""
        kind = vehicle_kind(vehicle)
        if kind not in self.vehicles:
            raise ConfigError(source, key, f"the {self.name} controller cannot fly a "
                              f"{kind.replace('_', '-')} vehicle ({vehicle.name}); it "
                              f"flies: {', '.join(v.replace('_', '-') for v in self.vehicles)}")


CONTROLLERS: Registry[ControllerSpec] = Registry("controller")


def register_controller(spec: ControllerSpec) -> ControllerSpec:
    """Add a controller plug-in; checks that its slots and diagnostics fit."""
    if spec.slots.start < L.CM_OWN0 or spec.slots.size > L.NC:
        raise ValueError(f"controller {spec.name}: slots must lie in "
                         f"[{L.CM_OWN0}, {L.NC})")
    if spec.state is not None and spec.state.size > L.NCS:
        raise ValueError(f"controller {spec.name}: state needs {spec.state.size} slots, "
                         f"{L.NCS} exist")
    if len(spec.aux_names) != L.NAUX:
        raise ValueError(f"controller {spec.name}: give {L.NAUX} aux names")
    return CONTROLLERS.register(spec)


def spec_of(config: Any) -> Any:
    """The controller plug-in whose config class ``config`` is an instance of."""
    return CONTROLLERS.spec_of(config, "controller")


def new_vector(P: np.ndarray) -> np.ndarray:
    """A zeroed controller vector holding the design model taken from parameters ``P``."""
    C = np.zeros(L.NC)
    P = np.asarray(P)
    C[L.CM_MASS], C[L.CM_G] = P[L.P_MASS], P[L.P_G]
    C[L.CM_IXX], C[L.CM_IYY], C[L.CM_IZZ] = P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ]
    C[L.CM_NMAX], C[L.CM_TILT_MAX] = P[L.P_NMAX], P[L.P_TILT_MAX]
    set_allocation(C, Allocation(), P)
    return C


def set_allocation(C: np.ndarray, config: Allocation, P: np.ndarray) -> np.ndarray:
    """Controller vector ``C`` with its allocation slots (``layout.CM_ALLOC``) designed by
    ``config`` for the vehicle of parameters ``P`` (the tilt-rotor when ``P``'s tilt limit
    is positive); returns ``C``."""
    block = allocation_block(config, P, bool(np.asarray(P)[L.P_TILT_MAX] > 0.0))
    C[L.CM_ALLOC:L.CM_ALLOC + block.size] = block
    return C


@jit_alloc
def one_lane(x: np.ndarray, r: np.ndarray, P: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A group array (``rotorlab.group``) of one vehicle in lane 0 holding state ``x``,
    reference ``r``, parameters ``P`` and controller vector ``C``; for the one-vehicle
    entry points of the control laws."""
    G = np.zeros(G_ROWS * W)
    load_rows(G, 0, G_X, x)
    load_rows(G, 0, G_R, r)
    load_rows(G, 0, G_P, P)
    load_rows(G, 0, G_C, C)
    return G


@jit_alloc
def unload_command(G: np.ndarray, u: np.ndarray, aux: np.ndarray) -> None:
    """Command and diagnostics of ``one_lane``'s vehicle into ``u`` and ``aux``."""
    store_rows(G, 0, G_U, u)
    store_rows(G, 0, G_AUX, aux)
