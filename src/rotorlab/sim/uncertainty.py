"""Parameter uncertainty: which packed vehicle parameters may vary per vehicle, the grammar
of a distribution, and the one function that draws them (``draw``), which
:func:`rotorlab.sim.batch.perturbed_params`, Monte Carlo and sweeps share.

Keys are the names of the packed parameter vector (``rotorlab.layout.PARAM_NAMES``), in its
units (SI; angles in rad, so ``tilt_max`` here is in rad where a preset writes
``tilt_max_deg``): :data:`VARIABLE` lists them. Left out: the rotors' spin signs, the model
options (``opt_*``, enumerations) and the derived slots, which ``params.derive`` recomputes
from the arm angles after every draw.

Grammar of a distribution (``KEY=DIST`` on the command line, ``{KEY: DIST}`` in Python)::

    uniform:rel:LO:HI    value = nominal * (1 + u),  u ~ U[LO, HI]   (fractions of nominal)
    uniform:abs:LO:HI    value = nominal + u,        u ~ U[LO, HI]   (the key's unit)
    normal:rel:SIGMA     value = nominal * (1 + e),  e ~ N(0, SIGMA^2)
    normal:abs:SIGMA     value = nominal + e,        e ~ N(0, SIGMA^2) (the key's unit)

``LO <= HI`` and ``SIGMA >= 0``. A uniform range must keep the parameter within what a
vehicle allows (a positive mass, a non-negative ``j_rotor``, ``tilt_max`` below pi/2):
checked before any number is drawn. A normal distribution has no bound: a draw outside what
the vehicle allows is refused after the draw, naming the vehicle and the value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import layout as L
from ..errors import ConfigError
from ..params import VEHICLE_NON_NEGATIVE, VEHICLE_POSITIVE, derive
from ..validation import show

KINDS = ("uniform", "normal")
MODES = ("rel", "abs")

_EXCLUDED_PREFIXES = ("spin", "opt_")
VARIABLE: tuple[str, ...] = tuple(
    n for n in L.PARAM_NAMES[:L.DERIVED0] if not n.startswith(_EXCLUDED_PREFIXES))
"""Parameter names a Monte Carlo or sweep may vary (``layout.PARAM_NAMES`` before the
derived slots, without the spin signs and the model options)."""

_POSITIVE = frozenset(VEHICLE_POSITIVE) | {"arm_length", "motor_b", "motor_voltage_max"}
_NON_NEGATIVE = (frozenset(VEHICLE_NON_NEGATIVE)
                 | {"motor_beta0", "motor_beta1", "motor_beta2", "motor_speed_gain"})


def unit(key: str) -> str:
    """Unit of parameter ``key`` (``layout.PARAMS``; ``""`` when dimensionless)."""
    for r in L.PARAMS:
        if key == r.name or key in r.names:
            return r.unit
    return ""


def index(source: str, key: str) -> int:
    """Slot of ``key`` in the packed parameter vector; ``ConfigError(source, key, ...)``
    for a key that cannot vary."""
    if key not in VARIABLE:
        raise ConfigError(source, key, "not a vehicle parameter that can vary (known: "
                          f"{', '.join(VARIABLE)})")
    return L.PARAM_NAMES.index(key)


def violations(key: str, values: np.ndarray) -> tuple[np.ndarray, str]:
    """``(mask, what)``: where ``values`` of parameter ``key`` break what a vehicle allows
    (non-finite, and for some keys not positive, negative, or ``tilt_max`` from pi/2 up),
    and what the value must be."""
    v = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(v)
    what = "finite"
    with np.errstate(invalid="ignore"):
        if key in _POSITIVE:
            bad |= ~(v > 0.0)
            what = "positive"
        elif key in _NON_NEGATIVE:
            bad |= ~(v >= 0.0)
            what = "non-negative"
        if key == "tilt_max":
            bad |= ~(v < math.pi / 2)
            what = "non-negative and below pi/2 rad (90 deg)"
    return bad, what


@dataclass(frozen=True)
class Distribution:
    """One parameter's spread around its nominal value.

    Attributes:
        kind: ``"uniform"`` or ``"normal"``.
        mode: ``"rel"`` (a fraction of the nominal value) or ``"abs"`` (the key's unit).
        a, b: uniform: the bounds ``LO``, ``HI`` of the deviation; normal: ``a`` is the
            standard deviation ``SIGMA`` and ``b`` is 0.
    """

    kind: str
    mode: str
    a: float
    b: float = 0.0

    def __str__(self) -> str:
        if self.kind == "uniform":
            return f"uniform:{self.mode}:{self.a!r}:{self.b!r}"
        return f"normal:{self.mode}:{self.a!r}"

    def apply(self, nominal: float, dev: np.ndarray) -> np.ndarray:
        """The values of deviations ``dev`` from ``nominal``."""
        return nominal * (1.0 + dev) if self.mode == "rel" else nominal + dev

    def sample(self, nominal: float, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` values drawn from ``rng`` (one call of ``rng.uniform`` or ``rng.normal``)."""
        if self.kind == "uniform":
            dev = rng.uniform(self.a, self.b, n)
        else:
            dev = rng.normal(0.0, self.a, n)
        return self.apply(nominal, dev)


def finite_number(source: str, key: str, text: str, where: str = "") -> float:
    """The finite number written ``text`` (in ``where``, for the message), else a
    ``ConfigError(source, key, ...)``."""
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(source, key, f"not a number: {text!r}{where}") from None
    if not math.isfinite(v):
        raise ConfigError(source, key, f"must be finite, got {text!r}{where}")
    return v


def parse(source: str, key: str, spec: "str | Distribution") -> Distribution:
    """A :class:`Distribution` from its text (the module's grammar), checked; else a
    ``ConfigError(source, key, ...)`` that quotes the grammar."""
    if isinstance(spec, Distribution):
        spec = str(spec)   # checked as text, one path
    if not isinstance(spec, str):
        raise ConfigError(source, key, f"a distribution must be text such as "
                          f"'normal:rel:0.05', got {show(spec)}")
    parts = [p.strip() for p in spec.split(":")]
    usage = ("uniform:rel|abs:LO:HI or normal:rel|abs:SIGMA, e.g. uniform:rel:-0.1:0.1")
    if len(parts) < 2 or parts[0] not in KINDS or parts[1] not in MODES:
        raise ConfigError(source, key, f"{spec!r} is not a distribution ({usage})")
    kind, mode, nums = parts[0], parts[1], parts[2:]
    want = 2 if kind == "uniform" else 1
    if len(nums) != want:
        raise ConfigError(source, key, f"{kind} takes {want} number(s) after the mode, "
                          f"got {spec!r} ({usage})")
    vals = [finite_number(source, key, t, f" in {spec!r}") for t in nums]
    if kind == "uniform" and vals[0] > vals[1]:
        raise ConfigError(source, key, f"uniform min {vals[0]:g} is above max {vals[1]:g}")
    if kind == "normal" and vals[0] < 0.0:
        raise ConfigError(source, key, f"normal spread (sigma) must not be negative, got "
                          f"{vals[0]:g}")
    return Distribution(kind, mode, *vals)


def parse_assignment(source: str, text: str) -> tuple[str, str]:
    """``(KEY, VALUE)`` of a command-line ``KEY=VALUE``; ``ConfigError`` otherwise."""
    key, sep, value = str(text).partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(source, text, "must be KEY=VALUE")
    return key, value.strip()


def draw(source: str, P0: np.ndarray, n: int, rng: np.random.Generator,
         vary: Mapping[str, "str | Distribution"]) -> np.ndarray:
    """``(n, NP)`` packed parameters: the nominal vector ``P0`` on every row, each key of
    ``vary`` drawn from its distribution (in the order given, one ``rng`` call per key), then
    the derived slots recomputed (``params.derive``). Every key and distribution is checked,
    and every uniform range against what the vehicle allows, before anything is drawn;
    ``ConfigError(source, key, ...)`` otherwise."""
    dists = {k: parse(source, k, d) for k, d in vary.items()}
    cols = {k: index(source, k) for k in dists}
    for k, d in dists.items():
        if d.kind == "uniform":
            nom = float(P0[cols[k]])
            ends = d.apply(nom, np.array([d.a, d.b]))
            bad, what = violations(k, ends)
            if bad.any():
                v = float(ends[np.argmax(bad)])
                raise ConfigError(source, k, f"{d} reaches {v:g} {unit(k)}".rstrip()
                                  + f" from the nominal {nom:g}; the value must be {what}")
    P = np.tile(np.asarray(P0, dtype=np.float64), (n, 1))
    for k, d in dists.items():
        j = cols[k]
        P[:, j] = d.sample(float(P0[j]), n, rng)
        bad, what = violations(k, P[:, j])
        if bad.any():   # a normal draw (a uniform range was checked above)
            i = int(np.argmax(bad))
            raise ConfigError(source, k, f"{d} drew {P[i, j]:g} for vehicle {i} (must be "
                              f"{what}): give a smaller sigma or a uniform range")
    return derive(P)
