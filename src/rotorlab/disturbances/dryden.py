"""``dryden``: continuous Dryden turbulence, MIL-F-8785C's low-altitude model, seeded per
vehicle, acting through the ``aero`` disturbance's drag.

The model (MIL-F-8785C, sec. 3.7.2.1 and 3.7.3, the Dryden forms; lengths in ft inside the
formulas, with ``h`` the altitude in ft)::

    L_w = h,    L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    sigma_w = intensity,    sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4

and in time, met at the speed ``V`` (Taylor's frozen turbulence, ``omega = Omega V``), the
one-sided power spectral densities over ``omega >= 0`` (rad/s), each integrating to its
variance ``sigma^2``::

    Phi_u(omega) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u omega / V)^2)
    Phi_v(omega) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v omega / V)^2) / (1 + (L_v omega / V)^2)^2
    Phi_w(omega): Phi_v with sigma_w, L_w

whose forming filters, driven by white noise, are ::

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2

MIL-HDBK-1797's Dryden form writes the same spectra with half the lateral and vertical
scale lengths (``L_v = L_u / 2``, ``L_w = h / 2``, and ``2 L_v``, ``2 L_w`` in the
formulas): the same numbers, so this is also that model. Above 1000 ft the specification
blends into its medium/high-altitude model, which is not implemented (``altitude`` is
limited to 304.8 m); below 10 ft the scale lengths are taken at 10 ft (3.048 m), as the
specification's own lower bound.

**Hovering vehicle.** The specification's ``V`` is the aircraft's airspeed; a hovering
vehicle has none, and at ``V = 0`` the frozen field does not move past it (the filters'
time constants ``L / V`` are infinite). Here ``V`` is the config's ``airspeed``, a constant
(for a hovering vehicle: the mean wind speed that carries the turbulence past it), and ``h``
is the config's ``altitude``, a constant: neither follows the vehicle's state, so the filters
are time-invariant and discretised once per run.

**Axes.** ``u`` is horizontal along ``heading`` (the mean wind's direction of travel, from
north towards east), ``v`` horizontal to its right, ``w`` down: the turbulence in world
NED is ``(cos psi u - sin psi v, sin psi u + cos psi v, w)``. It adds to the wind of the
``aero`` disturbance (its body and rotor drag feel the air's velocity ``wind + gust +
turbulence``), which a scenario with ``dryden`` must have.

**Exact discretisation.** Over a plant step ``dt`` the filters' states move by their
transition matrix ``Phi = expm(A dt)`` and a Gaussian increment whose covariance is the
exact discrete noise covariance ``Q = int_0^dt expm(A s) B B^T expm(A s)^T ds`` (what Van
Loan's matrix exponential computes), in closed form here: for ``H_u``, ``Phi = exp(-a dt)``
and ``Q = sigma_u^2 (1 - exp(-2 a dt))``; for ``H_v`` and ``H_w`` (a double pole ``-a``,
``a = V / L``, states ``x1' = -a x1 + n``, ``x2' = -a x2 + x1``, output ``sigma sqrt(a)
(sqrt(3) x1 + a (1 - sqrt(3)) x2)``), ``Phi = exp(-a dt) [[1, 0], [dt, 1]]`` and
``Q_ij = P(i + j - 1, 2 a dt) (i + j - 2)! / (2 a)^(i + j - 1)``, with ``P`` the regularised
lower incomplete gamma function. The states start from the stationary distribution (the
limit of ``Q`` as ``dt -> inf``), so the turbulence is stationary from ``t = 0``. No Euler
step: the discrete series has the continuous model's statistics at the samples for any
``dt``.

**Random stream.** Each vehicle's white noise is a counter-based stream
(``rotorlab.streams``, shared with the sensor noise): five standard normal numbers per
plant step, draws 0 to 5 of a hash (SplitMix64's finaliser, chained) of ``(seed, vehicle,
step)``, 53-bit uniforms paired by Box-Muller. It depends on nothing else, so vehicle
``b`` flies the same turbulence alone, in a batch, in any chunk of a Monte Carlo or a
sweep: ``vehicle`` is the config's, or, when that is ``-1`` (the default), the
vehicle's index in its batch (in a Monte Carlo or sweep, in the whole study), written into
the vehicle's parameter row when the batch is prepared (``disturbances.base.prepare_rows``).
The uniforms are integer arithmetic, the same on every machine (``rotorlab.streams``).

Like every disturbance it is evaluated at the start of each plant step and held over the
step (``disturbances.base``); absent from a vehicle's disturbances it adds nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from .._jit import jit, jit_inline
from ..errors import ConfigError
from ..group import G_DP, G_DS, G_ROWS, W, at, load_rows
from ..streams import SEED_MAX, normal_pair, stream_key
from ..validation import integer, real
from .base import DisturbanceSpec, own_slots, register_disturbance

FT = 0.3048
"""Metres in a foot."""
ALTITUDE_MIN = 10.0 * FT
"""The specification's lowest altitude (10 ft), m: the scale lengths below it are its."""
ALTITUDE_MAX = 1000.0 * FT
"""The top of the low-altitude model (1000 ft), m."""

SLOTS = own_slots("dryden")
D_SEED = SLOTS.add("seed", doc="the stream's seed")
D_VEHICLE = SLOTS.add("vehicle", doc="the stream's vehicle number (-1 until prepared)")
D_HEAD0 = SLOTS.add("heading_cos_sin", 2, doc="cos, sin of the u axis from north")
D_SIGMA0 = SLOTS.add("sigma", 3, unit="m/s", doc="sigma_u, sigma_v, sigma_w")
D_SCALE0 = SLOTS.add("scale_length", 3, unit="m", doc="L_u, L_v, L_w")
D_SPEED = SLOTS.add("airspeed", unit="m/s")
D_DT = SLOTS.add("dt", unit="s", doc="the step the coefficients are for (0: not prepared)")
D_U0 = SLOTS.add("u_filter", 3, doc="u: exp(-a dt), sqrt(Q), sigma_u (stationary)")
D_V0 = SLOTS.add("v_filter", 10, doc="v: e, e dt, chol(Q) (3), chol(P) (3), output (2)")
D_W0 = SLOTS.add("w_filter", 10, doc="w: as v")
# offsets inside a second-order filter's block
F_E, F_EDT, F_Q11, F_Q21, F_Q22, F_P11, F_P21, F_P22, F_C1, F_C2 = range(10)

STATE = L.Layout("dryden_state")
S_STEP = STATE.add("step", doc="plant steps drawn so far")
S_XU = STATE.add("u_state", unit="m/s")
S_XV0 = STATE.add("v_state", 2)
S_XW0 = STATE.add("w_state", 2)
S_WIND0 = STATE.add("turbulence", 3, unit="m/s",
                    doc="the turbulence of this step, world NED (0 without dryden)")


@dataclass(frozen=True, kw_only=True)
class Dryden:
    """Dryden turbulence, MIL-F-8785C low altitude (module docstring), through ``aero``.

    Attributes:
        intensity: ``sigma_w``, the vertical component's RMS, m/s, not negative
            (MIL-F-8785C: ``0.1 W20``, ``W20`` the wind speed at 20 ft: light turbulence
            at ``W20 = 15 kt`` is ``intensity = 0.77``); the horizontal components' RMS
            follows from the altitude.
        altitude: ``h``, m, for the scale lengths and the horizontal intensity, above 0
            and at most 304.8 (1000 ft); below 3.048 m (10 ft) the model is taken at
            3.048 m.
        airspeed: ``V``, m/s, positive: the speed at which the frozen turbulence moves
            past the vehicle (for a hovering vehicle, the mean wind speed).
        heading: direction of the ``u`` axis (the mean wind's direction of travel) from
            north towards east, rad (``heading_deg`` in files).
        seed: the random stream's seed, a whole number from 0 to 2^53.
        vehicle: the stream's vehicle number (from 0 to 2^53), or -1: the vehicle's
            index in its batch or study (0 for a single run).
    """

    intensity: float = field(default=1.0, metadata={"unit": "m/s"})
    altitude: float = field(default=10.0, metadata={"unit": "m"})
    airspeed: float = field(default=5.0, metadata={"unit": "m/s"})
    heading: float = field(default=0.0, metadata={"unit": "rad", "deg": True})
    seed: int = field(default=0, metadata={"doc": "random stream seed"})
    vehicle: int = field(default=-1, metadata={"doc": "stream's vehicle number; -1: the "
                                                      "vehicle's index in its batch"})

    def __post_init__(self) -> None:
        n = "Dryden"
        object.__setattr__(self, "intensity", real(n, "intensity", self.intensity,
                                                   nonneg=True))
        object.__setattr__(self, "altitude", real(n, "altitude", self.altitude,
                                                  positive=True))
        if self.altitude > ALTITUDE_MAX:
            raise ConfigError(n, "altitude", f"must be at most {ALTITUDE_MAX:g} m (1000 ft, "
                              f"the low-altitude model), got {self.altitude:g}")
        object.__setattr__(self, "airspeed", real(n, "airspeed", self.airspeed,
                                                  positive=True))
        object.__setattr__(self, "heading", real(n, "heading", self.heading))
        for k, lo in (("seed", 0), ("vehicle", -1)):
            v = integer(n, k, getattr(self, k))
            if not lo <= v <= SEED_MAX:
                raise ConfigError(n, k, f"must be from {lo} to 2^53, got {v}")
            object.__setattr__(self, k, v)

    def scales(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``((sigma_u, sigma_v, sigma_w) in m/s, (L_u, L_v, L_w) in m)``."""
        h = max(self.altitude, ALTITUDE_MIN) / FT
        d = 0.177 + 0.000823 * h
        lu = h / d ** 1.2 * FT
        su = self.intensity / d ** 0.4
        return (su, su, self.intensity), (lu, lu, h * FT)

    def psd(self, omega: np.ndarray) -> np.ndarray:
        """``(len(omega), 3)``: the one-sided PSDs ``Phi_u, Phi_v, Phi_w`` (m^2/s^2 per
        rad/s) at angular frequencies ``omega`` (rad/s), the module docstring's formulas."""
        w = np.asarray(omega, dtype=np.float64)
        (su, sv, sw), (lu, lv, lw) = self.scales()
        v = self.airspeed
        out = np.empty((len(w), 3))
        out[:, 0] = su ** 2 * 2.0 * lu / (math.pi * v) / (1.0 + (lu * w / v) ** 2)
        for k, s, ln in ((1, sv, lv), (2, sw, lw)):
            x = (ln * w / v) ** 2
            out[:, k] = s ** 2 * ln / (math.pi * v) * (1.0 + 3.0 * x) / (1.0 + x) ** 2
        return out

    def series(self, n_steps: int, dt: float, vehicle: int = 0) -> np.ndarray:
        """``(n_steps, 3)``: the turbulence (m/s, world NED) the compiled plug-in gives a
        vehicle at steps ``0 .. n_steps - 1`` of ``dt`` s, ``vehicle`` its index in its
        batch (used when the config's ``vehicle`` is -1)."""
        from .base import pack_disturbances, prepare_rows

        n_steps = integer("Dryden.series", "n_steps", n_steps, nonneg=True)
        dt = real("Dryden.series", "dt", dt, positive=True)
        D = pack_disturbances((self,), check=False)[None]
        D = prepare_rows(D, dt, integer("Dryden.series", "vehicle", vehicle, nonneg=True))
        out = np.empty((n_steps, 3))
        _series(np.zeros(G_ROWS * W), D[0], dt, out)
        return out


def _second_order(a: float, dt: float, sigma: float) -> list[float]:
    """A second-order block's coefficients (``F_*``) for pole ``-a`` (1/s), step ``dt`` (s)
    and RMS ``sigma`` (m/s)."""
    from scipy.special import gammainc

    e = math.exp(-a * dt)
    x = 2.0 * a * dt
    q11 = gammainc(1.0, x) / (2.0 * a)
    q12 = gammainc(2.0, x) / (2.0 * a) ** 2
    q22 = 2.0 * gammainc(3.0, x) / (2.0 * a) ** 3
    l11 = math.sqrt(q11)
    l21 = q12 / l11
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    # the stationary covariance (dt -> inf): 1/(2a), 1/(2a)^2, 2/(2a)^3
    p11 = 1.0 / math.sqrt(2.0 * a)
    p21 = (1.0 / (2.0 * a) ** 2) / p11
    p22 = 1.0 / math.sqrt(8.0 * a ** 3)
    c = sigma * math.sqrt(a)
    return [e, e * dt, l11, l21, l22, p11, p21, p22, c * math.sqrt(3.0),
            c * a * (1.0 - math.sqrt(3.0))]


def discrete_filters(sigma: tuple[float, float, float], scale: tuple[float, float, float],
                     airspeed: float, dt: float) -> tuple[list[float], list[float],
                                                          list[float]]:
    """The coefficients of the u, v and w blocks (``D_U0``, ``D_V0``, ``D_W0``) for RMS
    ``sigma`` (m/s), scale lengths ``scale`` (m), ``airspeed`` (m/s) and step ``dt`` (s):
    the module docstring's exact discretisation."""
    au = airspeed / scale[0]
    u = [math.exp(-au * dt), sigma[0] * math.sqrt(-math.expm1(-2.0 * au * dt)), sigma[0]]
    return (u, _second_order(airspeed / scale[1], dt, sigma[1]),
            _second_order(airspeed / scale[2], dt, sigma[2]))


def _pack(config: Dryden, own: np.ndarray) -> None:
    own[D_SEED] = config.seed
    own[D_VEHICLE] = config.vehicle
    own[D_HEAD0], own[D_HEAD0 + 1] = math.cos(config.heading), math.sin(config.heading)
    sigma, scale = config.scales()
    own[D_SIGMA0:D_SIGMA0 + 3] = sigma
    own[D_SCALE0:D_SCALE0 + 3] = scale
    own[D_SPEED] = config.airspeed


def _prepare(own: np.ndarray, dt: float, vehicles: np.ndarray) -> None:
    """Each row's coefficients for step ``dt`` (s) and, where its vehicle number is -1,
    the vehicle's index ``vehicles``."""
    for r in range(len(own)):
        if own[r, D_VEHICLE] < 0.0:
            own[r, D_VEHICLE] = float(vehicles[r])
        if own[r, D_DT] == dt:
            continue
        u, v, w = discrete_filters(tuple(own[r, D_SIGMA0:D_SIGMA0 + 3]),
                                   tuple(own[r, D_SCALE0:D_SCALE0 + 3]),
                                   float(own[r, D_SPEED]), dt)
        own[r, D_U0:D_U0 + 3] = u
        own[r, D_V0:D_V0 + 10] = v
        own[r, D_W0:D_W0 + 10] = w
        own[r, D_DT] = dt


@jit_inline
def _second(G: np.ndarray, l: int, f: int, x: int, z1: float, z2: float,
            first: bool) -> float:
    """Advance a second-order block (coefficients from row ``f``, states at ``x``) by one
    step with normals ``z1, z2`` (from the stationary law at the first step); its output."""
    x1, x2 = G[at(x, l)], G[at(x + 1, l)]
    e, edt = G[at(f + F_E, l)], G[at(f + F_EDT, l)]
    n1 = e * x1 + G[at(f + F_Q11, l)] * z1
    n2 = edt * x1 + e * x2 + G[at(f + F_Q21, l)] * z1 + G[at(f + F_Q22, l)] * z2
    s1 = G[at(f + F_P11, l)] * z1
    s2 = G[at(f + F_P21, l)] * z1 + G[at(f + F_P22, l)] * z2
    n1 = s1 if first else n1
    n2 = s2 if first else n2
    G[at(x, l)] = n1
    G[at(x + 1, l)] = n2
    return G[at(f + F_C1, l)] * n1 + G[at(f + F_C2, l)] * n2


@jit_inline
def dryden_apply(t: float, G: np.ndarray, nl: int, dp: int, ds: int) -> None:
    """Draw this step's turbulence of every lane that has this plug-in into its state rows
    ``S_WIND0`` (m/s, world NED), which ``aero`` adds to its wind; it adds no wrench of its
    own. One loop over the lanes, no branch."""
    for l in range(nl):
        act = G[at(dp, l)] != 0.0
        step = G[at(ds + S_STEP, l)]
        first = step == 0.0
        key = stream_key(G[at(dp + D_SEED, l)], G[at(dp + D_VEHICLE, l)], step)
        z0, z1 = normal_pair(key, 0)
        z2, z3 = normal_pair(key, 2)
        z4, _z5 = normal_pair(key, 4)
        xu = G[at(ds + S_XU, l)]
        u = G[at(dp + D_U0, l)] * xu + G[at(dp + D_U0 + 1, l)] * z0
        u = G[at(dp + D_U0 + 2, l)] * z0 if first else u
        v = _second(G, l, dp + D_V0, ds + S_XV0, z1, z2, first)
        w = _second(G, l, dp + D_W0, ds + S_XW0, z3, z4, first)
        c, s = G[at(dp + D_HEAD0, l)], G[at(dp + D_HEAD0 + 1, l)]
        G[at(ds + S_XU, l)] = u
        G[at(ds + S_WIND0, l)] = c * u - s * v if act else 0.0
        G[at(ds + S_WIND0 + 1, l)] = s * u + c * v if act else 0.0
        G[at(ds + S_WIND0 + 2, l)] = w if act else 0.0
        G[at(ds + S_STEP, l)] = step + 1.0 if act else step


SPEC = register_disturbance(DisturbanceSpec(
    name="dryden", module=__name__, config=Dryden, slots=SLOTS, apply=dryden_apply,
    pack_own=_pack, state=STATE, prepare=_prepare, acts_through="aero",
    description="Dryden turbulence (MIL-F-8785C, low altitude), seeded per vehicle, "
                "through the aero disturbance's drag"))

_DP, _DS = G_DP + SPEC.offset, G_DS + SPEC.state_offset


@jit
def _series(G: np.ndarray, D: np.ndarray, dt: float, out: np.ndarray) -> None:
    """The turbulence of one vehicle with disturbance vector ``D`` (prepared) at the steps
    ``0 .. len(out) - 1`` of ``dt`` s, through the plug-in's own compiled step, in lane 0
    of the zeroed group array ``G``."""
    load_rows(G, 0, G_DP, D)
    for k in range(out.shape[0]):
        dryden_apply(k * dt, G, 1, _DP, _DS)
        for i in range(3):
            out[k, i] = G[at(_DS + S_WIND0 + i, 0)]


__all__ = ["Dryden", "SPEC", "discrete_filters", "dryden_apply"]
