"""One narrow entry point, :func:`simulate`, and the result object it returns."""

from __future__ import annotations

import enum
import math
import sys
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .. import layout as L
from ..frames import quat_to_euler
from ..references import REFERENCE_KINDS
from ..scenarios.scenario import Scenario
from .closed_loop import (CONTROLLER_KINDS, LIM_FLIP_COS, LIM_OVERSPEED_FAILS,
                          LIM_SUMMARY_EVERY, NLIM, NSUM, check_batch_arrays, new_group,
                          run_group)


class Status(enum.Enum):
    """How a run ended; each value is the message a person can act on."""

    OK = "the run completed"
    NONFINITE = ("the state became non-finite (NaN or inf): the loop diverged; try a smaller "
                 "dt, gentler gains or a closer reference")
    ROTOR_OVERSPEED = ("a rotor was asked to spin faster than rotor_speed_max; raise the limit, "
                       "ask less of the controller, or set limits.rotor_saturation = \"clip\"")
    FLIP = ("the vehicle tilted past limits.flip_deg (it flipped over); check the gains and "
            "the initial attitude")

    @property
    def label(self) -> str:
        """Short name written to ``metrics.json`` (``"ok"``, ``"flip"``, ...)."""
        return self.name.lower()


_STATUS_CODES = {0: Status.OK, 1: Status.NONFINITE, 2: Status.ROTOR_OVERSPEED, 3: Status.FLIP}

AUX_NAMES = {
    "smc": ("S_phi", "S_theta", "S_psi", "S_x", "S_y", "S_z", "lyapunov_V", "alloc_flags"),
    "lqr": ("Fx_cmd", "Fy_cmd", "Fz_cmd", "Mx_cmd", "My_cmd", "Mz_cmd", "alloc_flags",
            "unused"),
}
"""Names of the controller diagnostics columns (body wrench in FRD, N and N m)."""


@dataclass
class SimResult:
    """Recorded run.

    Attributes:
        t: sample times, s (shape ``(n,)``).
        x: states ``(n, NX)`` (``layout.STATE_NAMES``).
        u: commands held at each sample ``(n, NU)``.
        r: references ``(n, NR)`` (``layout.REFERENCE_NAMES``).
        aux: controller diagnostics ``(n, NAUX)`` (``AUX_NAMES``).
        status: how the run ended.  message: status text with the time of the failure.
        scenario: what ran.  steps: plant steps taken.
        summary: the kernel's running summary (see ``closed_loop.S_*``).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    r: np.ndarray
    aux: np.ndarray
    status: Status
    message: str
    scenario: Scenario
    steps: int
    summary: np.ndarray = field(repr=False)

    @property
    def ok(self) -> bool:
        """True when the run completed."""
        return self.status is Status.OK

    @property
    def euler(self) -> np.ndarray:
        """Euler angles ``(n, 3)`` ``[phi, theta, psi]``, rad."""
        q = self.x[:, L.QW:L.QZ + 1]
        return np.array([quat_to_euler(*row) for row in q]) if len(q) else np.zeros((0, 3))

    @property
    def position(self) -> np.ndarray:
        """Positions ``(n, 3)``, m, NED."""
        return self.x[:, L.PX:L.PZ + 1]

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names and the table written to ``trajectory.csv``."""
        eul = self.euler
        names = ["t", "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
                 "qw", "qx", "qy", "qz"] + list(L.STATE_NAMES[L.ROTOR0:]) + list(
                     L.COMMAND_NAMES) + list(L.REFERENCE_NAMES) + list(
                         AUX_NAMES[self.scenario.controller_kind])
        table = np.column_stack([
            self.t, self.x[:, 0:3], eul, self.x[:, 3:6], self.x[:, 10:13], self.x[:, 6:10],
            self.x[:, L.ROTOR0:], self.u, self.r, self.aux])
        return names, table

    def write(self, out_dir: str, plots: bool = True) -> list[str]:
        """Write ``trajectory.csv``, ``metrics.json``, ``scenario.toml`` and figures into
        ``out_dir``; returns the paths written."""
        from ..analysis.output import write_outputs

        return write_outputs(self, out_dir, plots=plots)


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
