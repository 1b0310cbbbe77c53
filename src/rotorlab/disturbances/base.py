"""What a disturbance plug-in declares, and the registry of them.

A disturbance acts on the plant as an external wrench (``layout.EXTERNAL``: a force in the
world frame, a force and a moment in the body frame), evaluated at the start of each plant
step and held over the step. A disturbance module registers a :class:`DisturbanceSpec`:

* its config dataclass and TOML ``type`` name (``[[disturbances]]`` tables in a scenario);
* its own parameter slots (``slots``, sized in ``layout.NDP``) and state slots (``state``,
  in ``layout.NDS``; per vehicle, e.g. a turbulence filter's state or a random stream),
  placed at offsets the registry assigns in registration order; slot 0 of its parameters
  is 1 where the disturbance acts on that vehicle;
* ``pack(config, D)``: write its parameters into a vehicle's disturbance vector ``D`` at
  its offset (``D[spec.offset + k]``);
* its compiled ``apply(t, G, nl, dp, ds)``: for lanes ``0:nl`` of a group array, at time
  ``t`` (s), add its wrench into the rows ``group.G_EXT``; ``dp`` and ``ds`` are the first
  rows of its own parameters and state;
* optionally ``prepare(own, dt, vehicles)``: complete the parameter rows ``own`` (``(m,
  slots.size)``, the vehicles that have it) for the run's plant step ``dt`` (s) and the
  vehicles' indices in their batch or study ``vehicles`` (``prepare_rows``, called by
  ``rl.simulate`` and ``simulate_batch`` before the kernel flies), e.g. a filter's discrete
  coefficients and a random stream's vehicle number;
* optionally ``acts_through``: the name of a disturbance it needs beside it on a vehicle
  (``dryden``'s turbulence acts through ``aero``'s drag), checked by
  ``pack_disturbances``.

The closed loop calls every registered disturbance whose slot 0 is set for any vehicle of
a group; with none active it adds nothing and the plant is bit-identical to one without
the term (``layout.EXT_NONE``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..errors import ConfigError
from ..group import at
from ..registry import Registry


@dataclass(frozen=True)
class DisturbanceSpec:
    """A disturbance plug-in's declaration (see the module docstring)."""

    name: str
    module: str
    config: type
    slots: L.Layout
    apply: Any
    pack_own: Callable[[Any, np.ndarray], None]
    state: L.Layout | None = None
    description: str = ""
    prepare: Callable[[np.ndarray, float, np.ndarray], None] | None = None
    acts_through: str = ""
    offset: int = -1
    state_offset: int = -1

    def pack(self, config: Any, D: np.ndarray) -> None:
        """Write ``config`` into disturbance vector ``D`` (``layout.NDP``) and mark it
        active; its own slots start at ``D[self.offset]``."""
        own = np.zeros(self.slots.size)
        self.pack_own(config, own)
        own[0] = 1.0
        D[self.offset:self.offset + self.slots.size] = own


DISTURBANCES: Registry[DisturbanceSpec] = Registry("disturbance")


def register_disturbance(spec: DisturbanceSpec) -> DisturbanceSpec:
    """Add a disturbance plug-in, placing its slots after those registered before it."""
    import dataclasses

    end = sum(s.slots.size for s in DISTURBANCES)
    send = sum(s.state.size for s in DISTURBANCES if s.state is not None)
    size = spec.state.size if spec.state is not None else 0
    if spec.slots.start != 0 or "active" not in spec.slots.regions or (
            spec.slots["active"].start != 0):
        raise ValueError(f"disturbance {spec.name}: its slots start with 'active'")
    if end + spec.slots.size > L.NDP_PLUGINS or send + size > L.NDS:
        raise ValueError(f"disturbance {spec.name}: no room left in the disturbance "
                         f"vectors ({L.NDP_PLUGINS} parameters, {L.NDS} state slots)")
    return DISTURBANCES.register(dataclasses.replace(spec, offset=end, state_offset=send))


def own_slots(name: str) -> L.Layout:
    """A disturbance's parameter layout, starting with its ``active`` flag."""
    lay = L.Layout(name)
    lay.add("active", doc="1 where the disturbance acts on the vehicle")
    return lay


def spec_of(config: Any) -> Any:
    """The disturbance plug-in whose config class ``config`` is an instance of."""
    return DISTURBANCES.spec_of(config, "disturbances")


def pack_disturbances(configs: Any, source: str = "(python)", *,
                      check: bool = True) -> np.ndarray:
    """One vehicle's disturbance vector (``layout.NDP``) from a sequence of configs (at
    most one of each kind; with ``check``, each one's ``acts_through`` among them)."""
    D = np.zeros(L.NDP)
    seen: dict[str, int] = {}
    for i, c in enumerate(configs):
        spec = spec_of(c)
        if spec.name in seen:
            raise ConfigError(source, f"disturbances[{i}]", f"a second {spec.name} "
                              "disturbance: give one of each kind")
        seen[spec.name] = i
        spec.pack(c, D)
    for name, i in seen.items():
        need = DISTURBANCES.get(name).acts_through
        if check and need and need not in seen:
            raise ConfigError(source, f"disturbances[{i}]", f"{name} acts through the "
                              f"{need} disturbance: add one (type = \"{need}\") beside it")
    return D


def prepare_rows(D: np.ndarray, dt: float, first: int = 0) -> np.ndarray:
    """A copy of the disturbance vectors ``D`` (``(B, NDP)``) completed for plant step
    ``dt`` (s) by each plug-in's ``prepare``, row ``b`` being the vehicle of index
    ``first + b`` in its batch or study (also the sensors' stream vehicle number where it
    is -1)."""
    out = np.array(D, dtype=np.float64, copy=True)
    for spec in DISTURBANCES:
        if spec.prepare is None:
            continue
        rows = np.flatnonzero(out[:, spec.offset] != 0.0)
        if len(rows):
            cols = slice(spec.offset, spec.offset + spec.slots.size)
            own = out[rows, cols]
            spec.prepare(own, float(dt), first + rows)
            out[rows, cols] = own
    # the sensors' noise stream (``rotorlab.sensors``), keyed as dryden's
    rows = np.flatnonzero((out[:, L.SP_ACTIVE] != 0.0) & (out[:, L.SP_VEHICLE] < 0.0))
    out[rows, L.SP_VEHICLE] = first + rows
    return out


@jit_inline
def add_if(G: np.ndarray, row: int, l: int, value: float, act: bool) -> None:
    """``G[row] += value`` in lane ``l`` where ``act`` (a select, so that the loops over
    the lanes stay branch-free and vectorise)."""
    i = at(row, l)
    old = G[i]
    G[i] = old + value if act else old
