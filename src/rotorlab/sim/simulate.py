"""One narrow entry point, :func:`simulate`: a vehicle, a controller and a reference in, a
:class:`~rotorlab.sim.results.SimResult` out.

``simulate(vehicle, controller, reference, *, model=..., initial=..., duration=..., ...)``
builds the :class:`~rotorlab.scenarios.objects.Scenario` that a scenario file resolves into
and runs it; ``simulate(scenario)`` runs one already built (``load_scenario``). The
controller is the config of a registered controller (``LQRConfig()``, ``SMCConfig()``, ...)
or any Python callable ``controller(t, obs) -> command`` (``sim.external``).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from typing import Any, Callable

import numpy as np

from .. import layout as L
from ..control.base import CONTROLLERS
from ..control.external import External
from ..disturbances.base import prepare_rows
from ..layout import (LIM_FLIP_COS, LIM_GROUND_Z, LIM_OVERSPEED_FAILS, LIM_POS_ERR_SQ,
                      LIM_SPEED_SQ, LIM_SUMMARY_EVERY, NLIM, NSUM)
from ..progress import progress_bar
from ..references.base import REFERENCES
from ..scenarios.objects import Scenario, default_position_error
from .closed_loop import check_batch_arrays, new_group, run_group
from .dispatch import call_keyed, kernel_key
from .external import fly_external, load_entry_point
from .results import _STATUS_CODES, SimResult, Status

_PARTS = tuple(f.name for f in dataclasses.fields(Scenario))


def _square_limit(v: float) -> float:
    # the kernel compares squares: a finite limit's square is kept finite (at most the
    # largest double), so that an error whose square overflows to inf still exceeds it
    return v * v if v == math.inf else min(v * v, sys.float_info.max)


def make_limits(flip_cos: float, overspeed_fails: bool, summary_every: int, *,
                max_position_error: float = math.inf, max_speed: float = math.inf,
                ground_z: float = math.inf) -> np.ndarray:
    """A limits vector (``layout.LIMITS``) from its values: the cosine of the flip limit,
    whether a clipped rotor command fails, plant steps between summary samples, the largest
    position error (m) and speed (m/s) and the ground plane's world NED z (m) (``inf``: no
    such limit)."""
    limits = np.zeros(NLIM)
    limits[LIM_FLIP_COS] = flip_cos
    limits[LIM_OVERSPEED_FAILS] = float(overspeed_fails)
    limits[LIM_SUMMARY_EVERY] = summary_every
    limits[LIM_POS_ERR_SQ] = _square_limit(max_position_error)
    limits[LIM_SPEED_SQ] = _square_limit(max_speed)
    limits[LIM_GROUND_Z] = ground_z
    return limits


def limits_vector(sc: Scenario, X0: np.ndarray | None = None,
                  Rp: np.ndarray | None = None) -> np.ndarray:
    """The closed loop's limits vector (``layout.LIMITS``) of a scenario. Summary values
    are sampled at the recording period, on a controller update.

    The default position error limit (``Scenario.max_position_error``) is taken over a
    batch's initial states ``X0`` and reference vectors ``Rp`` when given (the farthest
    vehicle from its reference sets it), so that a batch of spread targets is not failed by
    the limit of the scenario's own target."""
    every = sc.sample_every
    pos_err = sc.max_position_error
    if sc.limits.max_position_error_m is None and X0 is not None and Rp is not None and len(
            X0):
        d = X0[:, L.PX:L.PX + 3] - Rp[:, L.RP_POS0:L.RP_POS0 + 3]
        far = float(np.max(np.hypot.reduce(d, axis=1)))
        pos_err = max(pos_err, default_position_error(far + sc.reference_extent))
    return make_limits(math.cos(sc.flip_limit), sc.overspeed_fails,
                       every + (-every) % sc.control_every, max_position_error=pos_err,
                       max_speed=sc.max_speed, ground_z=sc.ground_z)


def is_callable_controller(controller: Any) -> bool:
    """True for a user's Python controller (not the config of a registered one)."""
    return callable(controller) and not any(type(controller) is s.config
                                            for s in CONTROLLERS)


def make_scenario(first: Any, controller: Any = None, reference: Any = None,
                  **parts: Any) -> tuple[Scenario, Callable[..., Any] | None]:
    """The scenario of ``simulate``'s arguments, and the Python controller if one is
    given (its scenario's controller is then ``External``)."""
    unknown = sorted(set(parts) - set(_PARTS))
    if unknown:
        raise TypeError(f"unknown argument(s): {', '.join(unknown)}")
    fn = None
    if controller is not None and is_callable_controller(controller):
        fn, controller = controller, External()
    given = {k: v for k, v in (("controller", controller), ("reference", reference),
                               *parts.items()) if v is not None}
    if isinstance(first, Scenario):
        sc = dataclasses.replace(first, **given) if given else first
    else:
        if controller is None or reference is None:
            raise TypeError("simulate(vehicle, controller, reference, ...) needs all three")
        sc = Scenario(vehicle=first, **given)
    if fn is None and isinstance(sc.controller, External):
        if not sc.controller.entry_point:
            raise TypeError("an External controller needs the callable: pass it as the "
                            "controller, or name it by controller.entry_point")
        fn = load_entry_point(sc.controller.entry_point)
    return sc, fn


def simulate(first: Any, controller: Any = None, reference: Any = None, *,
             progress: bool | None = None, **parts: Any) -> SimResult:
    """Fly one vehicle in closed loop and return its recorded result.

    Args:
        first: a ``VehicleParams`` (``load_preset("paper2")``), or a whole ``Scenario``.
        controller: a registered controller's config (``LQRConfig()``, ``SMCConfig()``) or
            a callable ``controller(t, obs) -> command`` (``sim.external``).
        reference: a registered reference's config (``Setpoint(position=...)``,
            ``Circle(...)``, ...).
        progress: show a progress bar on stderr (``rotorlab.progress``; default: when
            stderr is a terminal, and only once the run has taken a second).
        **parts: keyword-only, any other part of a ``Scenario``: ``model``,
            ``disturbances``, ``initial``, ``duration`` (s), ``dt`` (s), ``control_rate``
            (Hz), ``limits``, ``metrics``, ``output``, ``name``, ... (with a scenario as
            ``first``, these replace its own).

    A failing run keeps everything it computed up to and including the failing state, and
    its ``status`` says why.
    """
    sc, fn = make_scenario(first, controller, reference, **parts)
    kind = CONTROLLERS.code(sc.controller_kind)
    ref_kind = REFERENCES.code(sc.reference_kind)
    n_steps = sc.n_steps
    cap = n_steps // sc.sample_every + 2
    # a batch of one vehicle, flown as a group of one lane
    X = sc.x0.copy()[None]
    P = sc.params[None]
    C = sc.controller_vector()[None]
    Rp = sc.reference_params[None]
    D = prepare_rows(sc.disturbance_params[None], sc.dt)
    rec = tuple(np.zeros((1, cap, m)) for m in (L.NX, L.NU, L.NR, L.NREC_AUX))
    rec_m = np.zeros((1, cap if sc.sensors.active else 0, L.NMEAS))
    limits = limits_vector(sc)
    summary = np.zeros((1, NSUM))
    status = np.zeros(1, dtype=np.int64)
    steps = np.zeros(1, dtype=np.int64)
    n_rec = np.zeros(1, dtype=np.int64)
    check_batch_arrays(X, P, C, Rp, D, limits, *rec, summary, status, steps, n_rec, rec_m)
    with progress_bar(n_steps, sc.name, "step", progress) as show:
        if fn is not None:
            fly_external(fn, X, P, C, Rp, D, ref_kind, sc.dt, n_steps, sc.control_every,
                         sc.sample_every, limits, rec, summary, status, steps, n_rec, True,
                         show)
            k = int(steps[0])
        else:
            G = new_group(X, P, C, Rp, D, 0, 1)
            key = kernel_key()
            chunk = n_steps
            if show is not None:  # about 50 kernel calls, each a whole number of periods
                chunk = max(sc.control_every,
                            (n_steps // 50) // sc.control_every * sc.control_every)
            k = 0
            while True:
                end = min(k + chunk, n_steps)
                k = call_keyed(run_group, key, G, 1, 0, key, kind, ref_kind, sc.dt, k, end,
                               end == n_steps, sc.control_every, sc.sample_every, limits, X,
                               *rec, rec_m, summary, status, steps, n_rec)
                if show is not None:
                    show(k)
                if status[0] != 0 or k >= n_steps:
                    break
    code, n = int(status[0]), int(n_rec[0])
    status_ = _STATUS_CODES[code]
    t = np.empty(n)
    # sample times: every sample_every steps, and the failing step last
    t[:] = np.arange(n) * sc.sample_every * sc.dt
    if code != 0 and n:
        t[-1] = k * sc.dt
    message = (status_.value if status_ is Status.OK
               else f"at t = {k * sc.dt:.4f} s: {status_.value}")
    rx, ru, rr, ra = rec
    return SimResult(t=t, x=rx[0, :n], u=ru[0, :n], r=rr[0, :n], aux=ra[0, :n],
                     status=status_, message=message, scenario=sc, steps=k,
                     summary=summary[0], measured=rec_m[0, :n] if rec_m.shape[1] else None)
