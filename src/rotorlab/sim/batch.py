"""Batched simulation: many vehicles at once, each with its own initial state, plant
parameters and reference, in parallel threads, through the same compiled closed loop as a
single run (``closed_loop.run_group``, groups of ``layout.LANES`` vehicles in lock step).

Memory stays bounded with ``record="summary"``: only the final states and the running
summary (``closed_loop.S_*``) are kept. ``record="full"`` keeps every ``sample_every``-th
step of every vehicle.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import layout as L
from .. import validation as V
from ..errors import ConfigError
from ..params import derive
from ..progress import progress_bar
from ..control.base import CONTROLLERS
from ..disturbances.base import prepare_rows
from ..layout import NRP, NSUM
from ..references.base import REFERENCES
from ..scenarios.objects import Scenario
from .closed_loop import run_batch
from .external import fly_external
from .results import BatchResult, _euler_of, reference_at
from .simulate import limits_vector, make_scenario
from .uncertainty import Distribution, draw


_SRC = "simulate_batch"


def _rows(a: np.ndarray | None, default: np.ndarray, n: int, width: int,
          name: str, names: tuple[str, ...] = (), *, allow_inf: bool = False) -> np.ndarray:
    """``(n, width)`` float64 rows of a per-vehicle array (a 1-D one is every vehicle's);
    an array that does not hold real numbers, or holds NaN (or, unless ``allow_inf``, an
    infinity: a disturbance's ``t_end`` may be ``inf``), is a ``ConfigError`` naming the
    first bad entry, ``name[vehicle, column]``."""
    if a is None:
        return np.tile(default, (n, 1))
    b = np.asarray(a)
    if b.dtype.kind not in "iuf":   # np.asarray(dtype=float) would read "1", True, 1+2j
        raise ConfigError(_SRC, name, f"must hold real numbers, got an array of {b.dtype}")
    a = b.astype(np.float64)
    if a.ndim == 1:
        a = np.tile(a, (n, 1))
    if a.shape != (n, width):
        raise ValueError(f"{name} must have shape ({n}, {width}), got {a.shape}")
    bad = np.isnan(a) if allow_inf else ~np.isfinite(a)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        col = names[j] if j < len(names) else str(j)
        raise ConfigError(_SRC, f"{name}[{i}, {col}]", "must be " + (
            "a number" if allow_inf else "finite") + f", got {V.show(a[i, j])}")
    return np.ascontiguousarray(a)


def _check_params(P: np.ndarray) -> None:
    """Each vehicle's packed parameters obey what ``VehicleParams`` checks (a negative mass
    or inertia flew without complaint); ``ConfigError`` on the first one that does not."""
    from ..params import VEHICLE_NON_NEGATIVE, VEHICLE_POSITIVE

    names = L.PARAM_NAMES
    for key in VEHICLE_POSITIVE + VEHICLE_NON_NEGATIVE + ("arm_length",):
        j = names.index(key)
        positive = key not in VEHICLE_NON_NEGATIVE
        col = P[:, j]
        bad = np.flatnonzero(col <= 0.0 if positive else col < 0.0)
        if key == "tilt_max":
            bad = np.union1d(bad, np.flatnonzero(col >= math.pi / 2))
        if len(bad):
            i = int(bad[0])
            V.real(_SRC, f"params[{i}, {key}]", col[i], positive=positive,
                   nonneg=not positive, below=math.pi / 2 if key == "tilt_max" else None,
                   below_text="pi/2 rad (90 deg)")


def _check_states(X: np.ndarray, P: np.ndarray) -> None:
    """Each vehicle's initial state has a unit quaternion and its rotor speeds and tilts
    within that vehicle's limits, as ``Initial`` requires of a single run."""
    q = np.linalg.norm(X[:, L.QW:L.QZ + 1], axis=1)
    nmax, amax = P[:, L.P_NMAX:L.P_NMAX + 1], P[:, L.P_TILT_MAX:L.P_TILT_MAX + 1]
    n = X[:, L.ROTOR0:L.ROTOR0 + L.NROTORS]
    a = X[:, L.TILT0:L.TILT0 + L.NROTORS]
    for bad, key, what in (
            (np.abs(q - 1.0) > 1e-6, "quaternion", "must be a unit quaternion"),
            (np.any((n < 0.0) | (n > nmax), axis=1), "rotor_speed",
             "must lie in [0, that vehicle's rotor_speed_max]"),
            (np.any(np.abs(a) > amax + 1e-12, axis=1), "tilt",
             "must lie within that vehicle's tilt_max")):
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            sl = L.STATE[key].slice
            raise ConfigError(_SRC, f"x0[{i}, {key}]", f"{what}, got "
                              f"{np.array2string(X[i, sl], precision=6)}")


def _sensor_rows(sc: Scenario, D: np.ndarray) -> None:
    """The sensor slots (``layout.SENSOR_PARAMS``) of the disturbance vectors a user gave:
    the scenario's sensors where the rows leave them zero; rows that give their own (a
    batch of per-vehicle sensors) are checked as ``Sensors`` checks itself, and may not
    meet the scenario's own sensors (one of the two would be ignored)."""
    from ..sensors import CHANNELS, Sensors

    own = D[:, L.NDP_PLUGINS:]
    given = np.flatnonzero(np.any(own != 0.0, axis=1))
    if len(given) and sc.sensors.active:
        raise ConfigError(_SRC, f"disturbances[{given[0]}, sensors]",
                          "gives its own sensor slots and the scenario has sensors too: "
                          "give them in one place")
    if not len(given):
        D[:, L.NDP_PLUGINS:] = sc.disturbance_params[L.NDP_PLUGINS:]
        return
    rows, first = np.unique(own[given], axis=0, return_index=True)
    for row, i in zip(rows, given[first]):
        d = np.zeros(L.NDP)
        d[L.NDP_PLUGINS:] = row
        std, bias = d[L.SP_STD0:L.SP_STD0 + 4], d[L.SP_BIAS0:L.SP_BIAS0 + 12]
        vals = {c + "_std": std[j] for j, c in enumerate(CHANNELS)}
        vals.update({c + "_bias": tuple(bias[3 * j:3 * j + 3])
                     for j, c in enumerate(CHANNELS)})
        try:
            for k, slot in (("delay_steps", L.SP_DELAY), ("seed", L.SP_SEED),
                            ("vehicle", L.SP_VEHICLE)):
                if d[slot] != round(d[slot]):
                    raise ConfigError("Sensors", k, f"must be a whole number, got {d[slot]!r}")
                vals[k] = int(d[slot])
            s = Sensors(**vals)
        except ConfigError as e:
            raise ConfigError(_SRC, f"disturbances[{i}, sensors.{e.key}]", e.problem) from None
        if d[L.SP_ACTIVE] != 1.0 or not s.active:
            raise ConfigError(_SRC, f"disturbances[{i}, sensors.active]",
                              "the sensor slots must be Sensors.pack's (active 1)")
        try:                    # what the scenario refuses with sensors of its own
            dataclasses.replace(sc, sensors=s)
        except ConfigError as e:
            raise ConfigError(_SRC, f"disturbances[{i}, {e.key}]", e.problem) from None


def check_vehicles(X: np.ndarray, P: np.ndarray) -> None:
    """Each vehicle's packed parameters (row of ``P``) as ``VehicleParams`` requires them,
    and its initial state (row of ``X``) within its own limits; a ``ConfigError``
    (``simulate_batch``, ``params[i, key]`` or ``x0[i, key]``) on the first that is not."""
    _check_params(P)
    _check_states(X, P)


@dataclass
class PreparedBatch:
    """Every array the batch kernel takes, built once (``prepare_batch``); ``run()``
    simulates from a fresh copy of the initial states, so it can be timed and repeated."""

    X0: np.ndarray
    P: np.ndarray
    ctrl_kind: int
    C: np.ndarray
    ref_kind: int
    R: np.ndarray
    dt: float
    n_steps: int
    control_every: int
    sample_every: int
    limits: np.ndarray
    D: np.ndarray | None = None
    controller: Callable[..., Any] | None = None

    def run(self, progress: bool | None = False) -> BatchResult:
        """Run the kernel once and wrap what it kept. ``progress``: a progress bar on
        stderr (``rotorlab.progress``; ``None``: when stderr is a terminal); off by
        default, so that a timed run is the kernel alone."""
        n = len(self.X0)
        X = self.X0.copy()
        cap = self.n_steps // self.sample_every + 2 if self.sample_every else 0
        rec_x = np.zeros((n, cap, L.NX))
        rec_u = np.zeros((n, cap, L.NU))
        rec_r = np.zeros((n, cap, L.NR))
        rec_aux = np.zeros((n, cap, L.NREC_AUX))
        sensing = self.D is not None and bool(np.any(self.D[:, L.SP_ACTIVE] != 0.0))
        rec_m = np.zeros((n, cap if sensing else 0, L.NMEAS))
        summary = np.zeros((n, NSUM))
        status = np.zeros(n, dtype=np.int64)
        steps = np.zeros(n, dtype=np.int64)
        n_rec = np.zeros(n, dtype=np.int64)
        D = self.D if self.D is not None else np.zeros((n, L.NDP))
        recs = (rec_x, rec_u, rec_r, rec_aux)
        if self.controller is not None:
            with progress_bar(self.n_steps, "batch", "step", progress) as show:
                fly_external(self.controller, X, self.P, self.C, self.R, D, self.ref_kind,
                             self.dt, self.n_steps, self.control_every, self.sample_every,
                             self.limits, recs, summary, status, steps, n_rec, False, show)
        else:
            with progress_bar(n, "batch", "vehicle", progress) as show:
                # with a bar, the batch is flown a slice of vehicles at a time (about 20
                # kernel calls, each a whole number of groups for every core: numba's
                # default thread count; numba is not imported here, so that this module
                # stays out of the kernel cache key, see rotorlab._jit)
                per = L.LANES * (os.cpu_count() or 1)
                chunk = max(n, 1) if show is None else max(per, -(-n // 20 // per) * per)
                for a in range(0, max(n, 1), chunk):
                    b = min(a + chunk, n)
                    run_batch(X[a:b], self.P[a:b], self.ctrl_kind, self.C[a:b],
                              self.ref_kind, self.R[a:b], self.dt, self.n_steps,
                              self.control_every, self.sample_every, self.limits,
                              *(r[a:b] for r in recs), summary[a:b], status[a:b],
                              steps[a:b], n_rec[a:b], D=D[a:b], rec_m=rec_m[a:b])
                    if show is not None:
                        show(b)
        spec = list(CONTROLLERS)[self.ctrl_kind]
        out = BatchResult(final_state=X, status=status, steps=steps, summary=summary,
                          references=self.R.copy(),
                          final_reference=reference_at(self.ref_kind, self.R, steps * self.dt),
                          aux_names=tuple(spec.aux_names) + L.ALLOC_NAMES)
        if self.sample_every:
            m = int(n_rec.max()) if n else 0
            out.t = np.arange(m) * self.sample_every * self.dt
            # a vehicle's samples after its last (a failed one's) are NaN, not the buffers'
            # zeros, so that no figure mistakes them for a vehicle at rest at the origin
            unrecorded = np.arange(m)[None, :] >= n_rec[:, None]
            recs = []
            for rec in (rec_x, rec_u, rec_r, rec_aux):
                rec = rec[:, :m]
                rec[unrecorded] = np.nan
                recs.append(rec)
            out.x, out.u, out.r, out.aux = recs
            if sensing:
                out.measured = rec_m[:, :m]
                out.measured[unrecorded] = np.nan
            out.n_recorded = n_rec
            # a failed vehicle's last sample is its failing state, at its failing step
            times = np.where(unrecorded, np.nan, out.t[None, :])
            failed = (status != 0) & (n_rec > 0)
            times[failed, n_rec[failed] - 1] = steps[failed] * self.dt
            out.times = times
        return out


def prepare_batch(scenario: Any, n: int | None = None, *, controller: Any = None,
                  reference: Any = None, x0: np.ndarray | None = None,
                  params: np.ndarray | None = None, references: np.ndarray | None = None,
                  disturbances: np.ndarray | None = None, redesign: bool = False,
                  record: str = "summary", sample_every: int | None = None,
                  first_vehicle: int = 0, **parts: Any) -> PreparedBatch:
    """The arrays of :func:`simulate_batch` (same arguments), without running."""
    if n is not None:
        n = V.integer(_SRC, "n", n, nonneg=True)
    if sample_every is not None and V.integer(_SRC, "sample_every", sample_every) < 1:
        raise ConfigError(_SRC, "sample_every", f"must be at least 1, got {sample_every}")
    if n is None:
        for a in (x0, params, references, disturbances):
            if a is not None and np.ndim(a) == 2:
                n = len(a)
                break
        else:
            raise ValueError("give n or a per-vehicle array")
    if record not in ("summary", "full"):
        raise ValueError(f"record must be 'summary' or 'full', got {record!r}")
    sc, fn = make_scenario(scenario, controller, reference, **parts)
    P0 = sc.params
    X = _rows(x0, sc.x0, n, L.NX, "x0", L.STATE_NAMES)
    P = derive(_rows(params, P0, n, L.NP, "params",
                     L.PARAM_NAMES).copy())   # never change the caller's
    R = _rows(references, sc.reference_params, n, NRP, "references")
    if references is None and x0 is not None:   # a shaped setpoint starts at each vehicle
        _pack_starts(sc, R, X[:, L.PX:L.PX + 3], _euler_of(X[:, L.QW:L.QZ + 1]))
    D = _rows(disturbances, sc.disturbance_params, n, L.NDP, "disturbances", allow_inf=True)
    if disturbances is not None:
        _sensor_rows(sc, D)
    D = prepare_rows(D, sc.dt, V.integer(_SRC, "first_vehicle", first_vehicle, nonneg=True))
    check_vehicles(X, P)
    if redesign:
        C = np.stack([sc.controller_vector(p) for p in P])
    else:
        C = np.tile(sc.controller_vector(P0), (n, 1))
    limits = limits_vector(sc, X, R)
    every = (sample_every or sc.sample_every) if record == "full" else 0
    return PreparedBatch(X, P, CONTROLLERS.code(sc.controller_kind), C,
                         REFERENCES.code(sc.reference_kind), R, sc.dt, sc.n_steps,
                         sc.control_every, every, limits, D, fn)


def simulate_batch(scenario: Any, n: int | None = None, *, controller: Any = None,
                   reference: Any = None, x0: np.ndarray | None = None,
                   params: np.ndarray | None = None, references: np.ndarray | None = None,
                   disturbances: np.ndarray | None = None, redesign: bool = False,
                   record: str = "summary", sample_every: int | None = None,
                   progress: bool | None = None, first_vehicle: int = 0,
                   **parts: Any) -> BatchResult:
    """Simulate a batch of vehicles: one scenario, per-vehicle variations.

    Args:
        scenario: a ``Scenario``, or a ``VehicleParams`` with ``controller`` and
            ``reference`` (and any other part of a scenario as keywords, as
            :func:`~rotorlab.sim.simulate.simulate` takes them).
        n: batch size (else taken from the first per-vehicle array given).
        controller: a registered controller's config or a Python callable (it receives
            arrays with a leading vehicle axis).
        x0: ``(B, NX)`` initial states (default: the scenario's).
        params: ``(B, NP)`` packed plant parameters (default: the scenario's vehicle), e.g.
            from :func:`perturbed_params`.
        references: ``(B, NRP)`` reference vectors (default: the scenario's), e.g. from
            :func:`random_targets`.
        disturbances: ``(B, NDP)`` disturbance vectors (default: the scenario's), e.g.
            ``pack_disturbances`` of each vehicle's disturbances.
        redesign: design each vehicle's controller for its own parameters; by default every
            vehicle flies the controller designed for the scenario's nominal vehicle.
        record: ``"summary"`` (final states and summary only) or ``"full"``.
        sample_every: plant steps per recorded sample with ``record="full"`` (default: the
            scenario's).
        progress: a progress bar on stderr (``rotorlab.progress``; default: when stderr
            is a terminal, and only once the batch has taken a second).
        first_vehicle: the index of the batch's first vehicle in a larger study (row
            ``b`` is vehicle ``first_vehicle + b``): what a per-vehicle random stream is
            keyed by (``dryden``'s turbulence, ``vehicle = -1``), so that a chunk of a study
            flies as the whole would.

    The per-vehicle arrays are checked before the run, as the objects of a single run
    check themselves: real numbers, no NaN (no infinity but a disturbance's ``t_end``),
    each vehicle's parameters as ``VehicleParams`` requires them, a unit quaternion and
    rotor speeds and tilts within that vehicle's limits; else ``ConfigError("simulate_batch",
    "x0[3, quaternion]", ...)`` naming the first bad entry.
    """
    return prepare_batch(scenario, n, controller=controller, reference=reference, x0=x0,
                         params=params, references=references, disturbances=disturbances,
                         redesign=redesign, record=record, sample_every=sample_every,
                         first_vehicle=first_vehicle, **parts).run(progress=progress)


def _check_draw(src: str, scenario: Any, rng: Any) -> None:
    V.instance(src, "scenario", scenario, Scenario, "a Scenario")
    V.instance(src, "rng", rng, np.random.Generator,
               "a numpy.random.Generator (np.random.default_rng(seed))")


def perturbed_params(scenario: Scenario, n: int, rng: np.random.Generator,
                     vary: Mapping[str, str | Distribution] | None = None, *,
                     mass: float = 0.0, inertia: float = 0.0, arm_length: float = 0.0,
                     k_f: float = 0.0, k_m: float = 0.0) -> np.ndarray:
    """``(n, NP)`` plant parameters of the scenario's vehicle with some parameters drawn
    per vehicle from ``rng``, derived slots recomputed (``params.derive``).

    Args:
        vary: ``{key: distribution}``, any key of ``rotorlab.sim.uncertainty.VARIABLE``
            (the packed parameter names, e.g. ``"mass"``, ``"izz"``, ``"tilt_max"`` in rad)
            and a distribution in its grammar (``"uniform:rel:-0.1:0.1"``,
            ``"normal:abs:0.02"``: ``rotorlab.sim.uncertainty``), drawn in the order given.
        mass, inertia, arm_length, k_f, k_m: the shorthand of a relative uniform spread
            ``s``, each value scaled by ``1 + u``, ``u`` uniform in [-s, s] (``inertia``: the
            three axes by independent draws): ``mass=0.1`` is ``vary={"mass":
            "uniform:rel:-0.1:0.1"}``. Drawn first, in this order, then ``vary``.

    Every shorthand spread is a positive quantity's, so it must lie in ``0 <= s < 1``: a
    spread of 1 or more could draw a zero or negative mass, inertia, arm or coefficient.
    A key given both ways, an unknown key, a bad distribution or one that can reach a value
    the vehicle does not allow raises ``ConfigError("perturbed_params", <key>, ...)``,
    before any number is drawn (a normal draw that does is refused after it).
    """
    src = "perturbed_params"
    _check_draw(src, scenario, rng)
    n = V.integer(src, "n", n, nonneg=True)
    spreads = {"mass": mass, "inertia": inertia, "arm_length": arm_length, "k_f": k_f,
               "k_m": k_m}
    specs: dict[str, str] = {}
    for name, s in spreads.items():
        s = V.real(src, name, s, nonneg=True)
        if s >= 1.0:
            raise ConfigError(src, name, f"relative spread must be below 1 (1 + s u with u "
                              f"in [-1, 1] would reach {1.0 - s:g} times the nominal value), "
                              f"got {V.show(spreads[name])}")
        if s:
            for key in (("ixx", "iyy", "izz") if name == "inertia" else (name,)):
                specs[key] = f"uniform:rel:{-s!r}:{s!r}"
    if vary is not None:
        V.instance(src, "vary", vary, Mapping, "a mapping of parameter names to "
                   "distributions")
        for key, d in vary.items():
            if key in specs:
                raise ConfigError(src, key, "given both in vary and as a spread argument")
            specs[key] = d   # type: ignore[assignment]
    return draw(src, scenario.params, n, rng, specs)


def random_targets(scenario: Scenario, n: int, rng: np.random.Generator, *,
                   position_spread: float = 1.0, attitude_spread: float = 0.0) -> np.ndarray:
    """``(n, NRP)`` references of the scenario with the target position moved uniformly by up
    to ``position_spread`` m per axis and the target attitude by up to ``attitude_spread``
    rad."""
    src = "random_targets"
    _check_draw(src, scenario, rng)
    n = V.integer(src, "n", n, nonneg=True)
    position_spread = V.real(src, "position_spread", position_spread, nonneg=True)
    attitude_spread = V.real(src, "attitude_spread", attitude_spread, nonneg=True)
    R = np.tile(scenario.reference_params, (n, 1))
    R[:, 0:3] += rng.uniform(-position_spread, position_spread, (n, 3))
    if attitude_spread:
        R[:, 3:6] += rng.uniform(-attitude_spread, attitude_spread, (n, 3))
    pos, att = scenario.reference_start
    _pack_starts(scenario, R, np.tile(pos, (n, 1)), np.tile(att, (n, 1)))
    return R


def _pack_starts(sc: Scenario, R: np.ndarray, positions: np.ndarray,
                 attitudes: np.ndarray) -> None:
    """Rewrite what depends on the start in each row of ``R`` (``(n, NRP)``: a shaped
    setpoint's segment, ``ReferenceSpec.pack_start``) for vehicle ``b`` starting at
    ``positions[b]`` (m) and ``attitudes[b]`` (rad), to the target in that row."""
    spec = sc.reference_spec
    if spec.pack_start is not None:
        for b in range(len(R)):
            spec.pack_start(sc.reference, R[b], (positions[b], attitudes[b]))
