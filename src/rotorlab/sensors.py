"""Sensors: the controller sees noisy, biased and delayed measurements of the rigid-body
state instead of the truth; the plant, the checks, the summary and the recorded state stay
true.

**The model.** At every controller update ``j`` (plant step ``k = j * control_every``)
each vehicle's measurement is ::

    position_meas  = position  + position_bias  + position_std  * n_p     (world NED, m)
    velocity_meas  = velocity  + velocity_bias  + velocity_std  * n_v     (world NED, m/s)
    q_meas         = q (x) exp(d / 2),  d = attitude_bias + attitude_std * n_a
    body_rate_meas = body_rate + body_rate_bias + body_rate_std * n_w     (body FRD, rad/s)

with each ``n_*`` three independent standard normal numbers, new at each update. The
attitude error ``d`` (rad) is a small rotation in the body frame: ``q_meas`` is ``q``
followed by the rotation of angle ``|d|`` about body axis ``d / |d|`` (the exact
quaternion, not a first-order one), so ``R_meas = R Exp(d)``; with the papers'
small-angle kinematics the rate slots hold the Euler rates and the rate terms apply to
them. The biases are fixed vectors, the same for every vehicle of a run (a batch may give
each vehicle its own through the sensor slots of its disturbance vector, ``Sensors.pack``).
The controller then sees the measurement of update ``max(j - delay_steps, 0)``: a delay
of ``delay_steps`` control periods, the first measurement until that many have passed.
The rotor speeds and tilts a controller reads (for the allocation) stay true.

**Random stream.** The noise is drawn from ``rotorlab.streams`` with key ``(seed, vehicle,
k)``, draws ``SENSOR_DRAW0`` to ``SENSOR_DRAW0 + 11`` (``dryden``'s turbulence takes
draws 0 to 5 of the same key, so the two never share a number even with one seed):
``vehicle`` is the config's, or, when -1 (the default), the vehicle's index in its batch
or study, as for ``dryden``; a vehicle measures the same alone or in a batch.

**In the kernel.** The parameters are the disturbance vector's last slots
(``layout.SENSOR_PARAMS``). Right before a controller update, ``measure`` keeps the true
rigid-body rows, writes the delayed measurement over them (and into the rows
``group.G_MEAS``, recorded beside the truth), the controller runs unchanged, and
``restore`` puts the truth back before the command is applied and the plant integrated.
A group with no vehicle measuring skips both (``sensors_on``): runs without sensors are
bit-identical to runs before sensors existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import layout as L
from ._jit import jit_inline
from .elementary import sincos
from .errors import ConfigError
from .group import G_DP, G_MEAS, G_MRING, G_MTRUE, G_X, at
from .streams import SEED_MAX, normal_pair, stream_key
from .validation import integer, real, vector

SENSOR_DRAW0 = 8
"""First draw of a step's key the sensor noise takes (``streams``)."""
NRING = L.SENSOR_DELAY_MAX + 1
"""Measurements kept per vehicle (``group.G_MRING``)."""
CHANNELS = ("position", "velocity", "attitude", "body_rate")
"""The measured channels, in the order of their slots (``layout.SP_STD0``,
``layout.SP_BIAS0``)."""


@dataclass(frozen=True, kw_only=True)
class Sensors:
    """Noise, bias and delay of the rigid-body state the controller sees (default: none).

    The model is the module docstring's; the default measures the truth (no sensors).

    Attributes:
        position_std: standard deviation of the position noise, m, per axis (world NED).
        velocity_std: of the velocity noise, m/s, per axis (world NED).
        attitude_std: of the attitude noise, rad, per body axis (a small rotation).
        body_rate_std: of the body-rate noise, rad/s, per axis (body FRD).
        position_bias: fixed position offset, m, world NED (3 numbers).
        velocity_bias: fixed velocity offset, m/s, world NED (3 numbers).
        attitude_bias: fixed attitude error, rad, a rotation vector in the body frame (3
            numbers; the measured attitude is the true one rotated by it about body axes).
        body_rate_bias: fixed body-rate offset, rad/s, body FRD (3 numbers).
        delay_steps: the controller sees the measurement of this many control periods
            ago (0 to 16; the first measurement until that many have passed).
        seed: the noise stream's seed, a whole number from 0 to 2^53.
        vehicle: the stream's vehicle number (0 to 2^53), or -1: the vehicle's index in
            its batch or study (0 for a single run).
    """

    position_std: float = field(default=0.0, metadata={"unit": "m"})
    velocity_std: float = field(default=0.0, metadata={"unit": "m/s"})
    attitude_std: float = field(default=0.0, metadata={"unit": "rad"})
    body_rate_std: float = field(default=0.0, metadata={"unit": "rad/s"})
    position_bias: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m"})
    velocity_bias: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                             metadata={"unit": "m/s"})
    attitude_bias: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                             metadata={"unit": "rad"})
    body_rate_bias: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                              metadata={"unit": "rad/s"})
    delay_steps: int = field(default=0, metadata={"doc": "control periods, 0 to 16"})
    seed: int = field(default=0, metadata={"doc": "noise stream seed"})
    vehicle: int = field(default=-1, metadata={"doc": "stream's vehicle number; -1: the "
                                                      "vehicle's index in its batch"})

    def __post_init__(self) -> None:
        n = "Sensors"
        for c in CHANNELS:
            object.__setattr__(self, c + "_std", real(n, c + "_std",
                                                      getattr(self, c + "_std"), nonneg=True))
            object.__setattr__(self, c + "_bias", vector(n, c + "_bias",
                                                         getattr(self, c + "_bias"), 3))
        d = integer(n, "delay_steps", self.delay_steps)
        if not 0 <= d <= L.SENSOR_DELAY_MAX:
            raise ConfigError(n, "delay_steps", f"must be from 0 to {L.SENSOR_DELAY_MAX} "
                              f"control periods, got {d}")
        object.__setattr__(self, "delay_steps", d)
        for k, lo in (("seed", 0), ("vehicle", -1)):
            v = integer(n, k, getattr(self, k))
            if not lo <= v <= SEED_MAX:
                raise ConfigError(n, k, f"must be from {lo} to 2^53, got {v}")
            object.__setattr__(self, k, v)

    @property
    def active(self) -> bool:
        """True when the controller's view differs from the truth (any noise, bias or
        delay)."""
        return self.delay_steps > 0 or any(
            getattr(self, c + "_std") != 0.0 or any(getattr(self, c + "_bias"))
            for c in CHANNELS)

    def pack(self, D: np.ndarray) -> None:
        """Write the sensor slots (``layout.SENSOR_PARAMS``) of disturbance vector ``D``
        (``layout.NDP``); left zero (no sensors) when not ``active``."""
        D[L.NDP_PLUGINS:L.NDP] = 0.0
        if not self.active:
            return
        D[L.SP_ACTIVE] = 1.0
        D[L.SP_SEED] = self.seed
        D[L.SP_VEHICLE] = self.vehicle
        D[L.SP_DELAY] = self.delay_steps
        for i, c in enumerate(CHANNELS):
            D[L.SP_STD0 + i] = getattr(self, c + "_std")
            D[L.SP_BIAS0 + 3 * i:L.SP_BIAS0 + 3 * i + 3] = getattr(self, c + "_bias")


@jit_inline
def sensors_on(G: np.ndarray, nl: int) -> bool:
    """True when a vehicle of lanes ``0:nl`` measures (its ``SP_ACTIVE`` slot is set)."""
    on = False
    for l in range(nl):
        on = on or G[at(G_DP + L.SP_ACTIVE, l)] != 0.0
    return on


@jit_inline
def _draw_lane(G: np.ndarray, l: int, k: int, w: int) -> None:
    """Lane ``l``'s measurement of this update into the ring rows from ``w``: the truth
    plus bias plus noise (no branch and the same rows for every lane, so that a loop of it
    over the lanes vectorises)."""
    p = G_DP
    key = stream_key(G[at(p + L.SP_SEED, l)], G[at(p + L.SP_VEHICLE, l)], float(k))
    z0, z1 = normal_pair(key, SENSOR_DRAW0)
    z2, z3 = normal_pair(key, SENSOR_DRAW0 + 2)
    z4, z5 = normal_pair(key, SENSOR_DRAW0 + 4)
    z6, z7 = normal_pair(key, SENSOR_DRAW0 + 6)
    z8, z9 = normal_pair(key, SENSOR_DRAW0 + 8)
    z10, z11 = normal_pair(key, SENSOR_DRAW0 + 10)
    sp, sv = G[at(p + L.SP_STD0, l)], G[at(p + L.SP_STD0 + 1, l)]
    sa, sr = G[at(p + L.SP_STD0 + 2, l)], G[at(p + L.SP_STD0 + 3, l)]
    b = p + L.SP_BIAS0
    G[at(w + L.PX, l)] = G[at(G_X + L.PX, l)] + G[at(b, l)] + sp * z0
    G[at(w + L.PY, l)] = G[at(G_X + L.PY, l)] + G[at(b + 1, l)] + sp * z1
    G[at(w + L.PZ, l)] = G[at(G_X + L.PZ, l)] + G[at(b + 2, l)] + sp * z2
    G[at(w + L.VX, l)] = G[at(G_X + L.VX, l)] + G[at(b + 3, l)] + sv * z3
    G[at(w + L.VY, l)] = G[at(G_X + L.VY, l)] + G[at(b + 4, l)] + sv * z4
    G[at(w + L.VZ, l)] = G[at(G_X + L.VZ, l)] + G[at(b + 5, l)] + sv * z5
    # the attitude error: the exact quaternion of rotation vector d, applied in the body
    # frame (q_meas = q (x) dq)
    dx = G[at(b + 6, l)] + sa * z6
    dy = G[at(b + 7, l)] + sa * z7
    dz = G[at(b + 8, l)] + sa * z8
    a = math.sqrt(dx * dx + dy * dy + dz * dz)
    s, c = sincos(0.5 * a)
    f = s / (a if a > 0.0 else 1.0)
    ex, ey, ez = f * dx, f * dy, f * dz
    qw, qx = G[at(G_X + L.QW, l)], G[at(G_X + L.QX, l)]
    qy, qz = G[at(G_X + L.QY, l)], G[at(G_X + L.QZ, l)]
    G[at(w + L.QW, l)] = qw * c - qx * ex - qy * ey - qz * ez
    G[at(w + L.QX, l)] = qw * ex + qx * c + qy * ez - qz * ey
    G[at(w + L.QY, l)] = qw * ey - qx * ez + qy * c + qz * ex
    G[at(w + L.QZ, l)] = qw * ez + qx * ey - qy * ex + qz * c
    G[at(w + L.WX, l)] = G[at(G_X + L.WX, l)] + G[at(b + 9, l)] + sr * z9
    G[at(w + L.WY, l)] = G[at(G_X + L.WY, l)] + G[at(b + 10, l)] + sr * z10
    G[at(w + L.WZ, l)] = G[at(G_X + L.WZ, l)] + G[at(b + 11, l)] + sr * z11


@jit_inline
def _show_lane(G: np.ndarray, l: int, j: int) -> None:
    """What lane ``l``'s controller sees at update ``j``: the measurement of update
    ``max(j - delay, 0)`` (its own ring slot, a gather), or, without sensors, the truth."""
    p = G_DP
    jr = max(j - int(G[at(p + L.SP_DELAY, l)]), 0)
    r = G_MRING + (jr % NRING) * L.NMEAS
    act = G[at(p + L.SP_ACTIVE, l)] != 0.0
    for i in range(L.NMEAS):
        m = G[at(r + i, l)] if act else G[at(G_X + i, l)]
        G[at(G_MEAS + i, l)] = m
        G[at(G_X + i, l)] = m


@jit_inline
def measure(G: np.ndarray, nl: int, k: int, ctrl_every: int) -> None:
    """Before the controller update of plant step ``k`` (update ``k // ctrl_every``): keep
    the true rigid-body rows of lanes ``0:nl`` (``G_MTRUE``), take this update's
    measurement into the ring (``G_MRING``) and write the delayed one over the state rows
    and into ``G_MEAS``; a lane without sensors keeps its truth there. Three loops over
    the lanes: the copy and the draws vectorise, the delayed read (a slot per lane) does
    not."""
    j = k // ctrl_every
    for i in range(L.NMEAS):
        for l in range(nl):
            G[at(G_MTRUE + i, l)] = G[at(G_X + i, l)]
    w = G_MRING + (j % NRING) * L.NMEAS
    for l in range(nl):
        _draw_lane(G, l, k, w)
    for l in range(nl):
        _show_lane(G, l, j)


@jit_inline
def restore(G: np.ndarray, nl: int) -> None:
    """After the controller update: the true rigid-body rows back (``G_MTRUE``)."""
    for i in range(L.NMEAS):
        for l in range(nl):
            G[at(G_X + i, l)] = G[at(G_MTRUE + i, l)]


__all__ = ["CHANNELS", "SENSOR_DRAW0", "Sensors", "measure", "restore", "sensors_on"]
