"""One narrow entry point, :func:`simulate`, and the result object it returns."""

from __future__ import annotations

import math
import sys
from typing import Callable

import numpy as np

from .. import layout as L
from ..references import REFERENCE_KINDS
from ..scenarios.scenario import Scenario
from .results import _STATUS_CODES, AUX_NAMES, SimResult, Status
from .closed_loop import (CONTROLLER_KINDS, LIM_FLIP_COS, LIM_OVERSPEED_FAILS,
                          LIM_SUMMARY_EVERY, NLIM, NSUM, check_batch_arrays, new_group,
                          run_group)


def _progress_bar(total: int) -> Callable[[int], None]:
    def show(done: int) -> None:
        frac = done / total
        bar = "#" * int(30 * frac)
        sys.stdout.write(f"\r  [{bar:<30}] {100 * frac:5.1f} %")
        if done >= total:
            sys.stdout.write("\n")
        sys.stdout.flush()
    return show


def limits_vector(sc: Scenario) -> np.ndarray:
    """The closed loop's limits vector (``closed_loop.LIM_*``) of a scenario. Summary values
    are sampled at the recording period, on a controller update."""
    limits = np.zeros(NLIM)
    limits[LIM_FLIP_COS] = math.cos(sc.flip_limit)
    limits[LIM_OVERSPEED_FAILS] = float(sc.overspeed_fails)
    every = sc.sample_every
    limits[LIM_SUMMARY_EVERY] = every + (-every) % sc.control_every
    return limits


def simulate(scenario: Scenario, *, progress: bool | None = None) -> SimResult:
    """Run a scenario in closed loop and return its recorded result.

    ``progress``: show a progress bar (default: when stdout is a terminal). A failing run
    keeps everything it computed up to and including the failing state.
    """
    sc = scenario
    kind = CONTROLLER_KINDS[sc.controller_kind]
    ref_kind = REFERENCE_KINDS[sc.reference_kind]
    n_steps = sc.n_steps
    cap = n_steps // sc.sample_every + 2
    # a batch of one vehicle, flown as a group of one lane
    X = sc.x0.copy()[None]
    P = sc.params[None]
    C = sc.controller.pack(sc.params)[None]
    Rp = np.ascontiguousarray(sc.reference, dtype=np.float64)[None]
    rec_x = np.zeros((1, cap, L.NX))
    rec_u = np.zeros((1, cap, L.NU))
    rec_r = np.zeros((1, cap, L.NR))
    rec_aux = np.zeros((1, cap, L.NAUX))
    limits = limits_vector(sc)
    summary = np.zeros((1, NSUM))
    status = np.zeros(1, dtype=np.int64)
    steps = np.zeros(1, dtype=np.int64)
    n_rec = np.zeros(1, dtype=np.int64)
    check_batch_arrays(X, P, C, Rp, limits, rec_x, rec_u, rec_r, rec_aux, summary, status,
                       steps, n_rec)
    G = new_group(X, P, C, Rp, 0, 1)
    if progress is None:
        progress = sys.stdout.isatty()
    chunk = n_steps
    if progress:
        chunk = max(sc.control_every, (n_steps // 50) // sc.control_every * sc.control_every)
    show = _progress_bar(n_steps) if progress else None
    k = 0
    while True:
        end = min(k + chunk, n_steps)
        k = run_group(G, 1, 0, kind, ref_kind, sc.dt, k, end, end == n_steps,
                      sc.control_every, sc.sample_every, limits, X, rec_x, rec_u, rec_r,
                      rec_aux, summary, status, steps, n_rec)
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
    return SimResult(t=t, x=rec_x[0, :n], u=rec_u[0, :n], r=rec_r[0, :n],
                     aux=rec_aux[0, :n], status=status_, message=message, scenario=sc,
                     steps=k, summary=summary[0])
