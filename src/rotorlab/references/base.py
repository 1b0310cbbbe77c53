"""What a reference plug-in declares, and the registry of them.

Every reference is a base pose (position, world NED, m; attitude, Euler ZYX, rad) held
from t = 0, plus a motion that starts at ``t_start`` (s). Its parameter vector ``Rp``
(``layout.REF_PARAMS``) holds the base pose and ``t_start`` in shared slots and the kind's
own values from ``layout.RP_OWN0``. A reference module registers a :class:`ReferenceSpec`:

* its config dataclass (fields ``position``, ``attitude``, ``t_start`` first, via
  :class:`ReferenceBase`) and its TOML ``type`` name;
* its own slots (a ``layout.Layout`` from ``layout.RP_OWN0``) and ``pack(config) -> Rp``;
* its compiled motion ``motion(tau, G, l, rp, out)``: for ``tau = t - t_start >= 0`` it
  adds its motion to the reference rows from ``out`` (position, velocity, acceleration,
  Euler angles and their derivatives, ``layout.REFERENCE``), which already hold the base
  pose and zero derivatives; ``rp`` is the row of its parameter vector;
* ``tracks``: whether it moves continuously (tracking metrics, such as the RMSE from
  ``t_start``, apply) or holds poses (step metrics apply);
* optionally ``pack_start(config, Rp, start)``: the slots that depend on where the vehicle
  starts (``start = (position, attitude)``, m and rad; the setpoint's shaped segment
  starts there), written after the rest of ``Rp``, whose base pose it may read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .. import layout as L
from ..errors import ConfigError
from ..registry import Registry


def _vector3(owner: str, key: str, v: Any) -> tuple[float, float, float]:
    from ..validation import vector

    return tuple(vector(owner, key, v, 3))  # type: ignore[return-value]


@dataclass(frozen=True, kw_only=True)
class ReferenceBase:
    """The shared part of every reference's config.

    Attributes:
        position: base position, m, world NED.
        attitude: base attitude ``[phi, theta, psi]``, rad (``attitude_deg`` in files).
        t_start: when the motion starts, s (the base pose is held before).
    """

    position: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m"})
    attitude: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"deg": True})
    t_start: float = field(default=0.0, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        from ..validation import real

        name = type(self).__name__
        object.__setattr__(self, "position", _vector3(name, "position", self.position))
        object.__setattr__(self, "attitude", _vector3(name, "attitude", self.attitude))
        object.__setattr__(self, "t_start", real(name, "t_start", self.t_start,
                                                       nonneg=True))


@dataclass(frozen=True)
class ReferenceSpec:
    """A reference plug-in's declaration (see the module docstring)."""

    name: str
    module: str
    config: type
    slots: L.Layout
    motion: Any
    pack_own: Callable[[Any, np.ndarray], None]
    tracks: bool
    description: str = ""
    pack_start: Callable[[Any, np.ndarray, Any], None] | None = None

    def pack(self, config: Any, start: Any = None) -> np.ndarray:
        """The reference parameter vector ``Rp`` of ``config`` for a vehicle that starts
        at ``start = (position, attitude)`` (m, world NED; rad, Euler ZYX), which only a
        reference with ``pack_start`` reads."""
        Rp = np.zeros(L.NRP)
        Rp[L.RP_POS0:L.RP_POS0 + 3] = config.position
        Rp[L.RP_ATT0:L.RP_ATT0 + 3] = config.attitude
        Rp[L.RP_T_START] = config.t_start
        self.pack_own(config, Rp)
        if self.pack_start is not None:
            self.pack_start(config, Rp, start)
        return Rp


REFERENCES: Registry[ReferenceSpec] = Registry("reference")


def register_reference(spec: ReferenceSpec) -> ReferenceSpec:
    """Add a reference plug-in; checks that its slots fit ``Rp``."""
    if spec.slots.start < L.RP_OWN0 or spec.slots.size > L.NRP:
        raise ValueError(f"reference {spec.name}: slots must lie in [{L.RP_OWN0}, {L.NRP})")
    if not issubclass(spec.config, ReferenceBase):
        raise ValueError(f"reference {spec.name}: its config must derive from ReferenceBase")
    return REFERENCES.register(spec)


def spec_of(config: Any) -> Any:
    """The reference plug-in whose config class ``config`` is an instance of."""
    return REFERENCES.spec_of(config, "reference")