"""``attitude_square``: for ``tau = t - t_start >= 0`` the enabled axes take turns, one
``period`` each (roll, then pitch, then yaw): the active axis is at ``att0 + A`` for the
first half period and ``att0 - A`` for the second; after the last axis's period the attitude
returns to ``att0`` and stays there. Derivatives of the steps are zero."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit_inline
from ..errors import ConfigError
from ..group import at
from ..validation import real
from .base import ReferenceBase, ReferenceSpec, register_reference

AXES = ("roll", "pitch", "yaw")
SLOTS = L.Layout("attitude_square", start=L.RP_OWN0, capacity=L.NRP)
RP_AMPLITUDE = SLOTS.add("amplitude", unit="rad")
RP_PERIOD = SLOTS.add("period", unit="s")
RP_AXES0 = SLOTS.add("axes", 3, doc="1/0 for roll, pitch, yaw")


@dataclass(frozen=True, kw_only=True)
class AttitudeSquare(ReferenceBase):
    """Square-wave attitude steps of ``amplitude`` (rad; ``amplitude_deg`` in files), one
    ``period`` (s) per axis in ``axes`` (a subset of roll, pitch, yaw)."""

    amplitude: float = field(metadata={"deg": True})
    period: float = field(metadata={"unit": "s"})
    axes: tuple[str, ...] = field(metadata={"doc": "subset of roll, pitch, yaw"})

    def __post_init__(self) -> None:
        super().__post_init__()
        n = "AttitudeSquare"
        object.__setattr__(self, "amplitude", real(n, "amplitude", self.amplitude,
                                                         positive=True))
        object.__setattr__(self, "period", real(n, "period", self.period,
                                                      positive=True))
        axes = self.axes
        if (isinstance(axes, str) or not isinstance(axes, (list, tuple)) or not axes
                or any(a not in AXES for a in axes)):
            raise ConfigError(n, "axes", f"must be a non-empty list of {', '.join(AXES)}, "
                              f"got {axes!r}")
        object.__setattr__(self, "axes", tuple(axes))


def _pack(config: AttitudeSquare, Rp: np.ndarray) -> None:
    Rp[RP_AMPLITUDE], Rp[RP_PERIOD] = config.amplitude, config.period
    for a in config.axes:
        Rp[RP_AXES0 + AXES.index(a)] = 1.0


@jit_inline
def attitude_square_motion(tau: float, G: np.ndarray, l: int, rp: int, out: int) -> None:
    """The square wave at ``tau >= 0`` (s) added to the base attitude in rows ``out``."""
    amp, period = G[at(rp + RP_AMPLITUDE, l)], G[at(rp + RP_PERIOD, l)]
    n_axes = 0
    for k in range(3):
        if G[at(rp + RP_AXES0 + k, l)] != 0.0:
            n_axes += 1
    if n_axes == 0:
        return
    cycle = int(math.floor(tau / period))
    if cycle >= n_axes:
        return
    active = cycle
    phase = tau - cycle * period
    value = amp if phase < 0.5 * period else -amp
    j = 0
    for k in range(3):
        if G[at(rp + RP_AXES0 + k, l)] != 0.0:
            if j == active:
                G[at(out + L.R_ATT0 + k, l)] += value
            j += 1


SPEC = register_reference(ReferenceSpec(
    name="attitude_square", module=__name__, config=AttitudeSquare, slots=SLOTS,
    motion=attitude_square_motion, pack_own=_pack, tracks=False,
    description="attitude square wave, one axis after the other"))
