"""What a run leaves: its :class:`Status`, the recorded :class:`SimResult` of one vehicle and
the :class:`BatchResult` of many."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .. import layout as L
from ..frames import quat_to_euler
from ..scenarios.scenario import Scenario
from ..layout import S_ATT_SQ, S_POS_MAX, S_POS_SQ, S_SAMPLES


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

class _AuxNames:
    """Names of each registered controller's diagnostics columns, by its TOML type name
    (what the controller's plug-in declares)."""

    def __getitem__(self, name: str) -> tuple[str, ...]:
        from ..control.base import CONTROLLERS

        return CONTROLLERS.get(name).aux_names


AUX_NAMES = _AuxNames()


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


@dataclass
class BatchResult:
    """Outcome of a batch.

    Attributes:
        final_state: ``(B, NX)`` state of each vehicle at its last step.
        status: ``(B,)`` :class:`Status` codes (0 ok; see ``closed_loop.STATUS_*``).
        steps: ``(B,)`` plant steps each vehicle took.
        summary: ``(B, NSUM)`` running summary, sampled at every controller update.
        t: sample times, s, when recorded; ``x``, ``u``, ``r``, ``aux``: ``(B, n, ...)``
            recordings or ``None`` with ``record="summary"``.
        n_recorded: ``(B,)`` samples recorded per vehicle (fewer after a failure).
    """

    final_state: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    summary: np.ndarray
    t: np.ndarray | None = None
    x: np.ndarray | None = None
    u: np.ndarray | None = None
    r: np.ndarray | None = None
    aux: np.ndarray | None = None
    n_recorded: np.ndarray | None = None

    @property
    def ok(self) -> np.ndarray:
        """``(B,)`` True where the run completed."""
        return self.status == 0

    def statuses(self) -> list[Status]:
        """Status of each vehicle."""
        return [_STATUS_CODES[int(s)] for s in self.status]

    @property
    def position_rmse(self) -> np.ndarray:
        """``(B,)`` RMS position error over the whole run, m."""
        return np.sqrt(self.summary[:, S_POS_SQ] / np.maximum(self.summary[:, S_SAMPLES], 1))

    @property
    def position_error_max(self) -> np.ndarray:
        """``(B,)`` largest position error, m."""
        return self.summary[:, S_POS_MAX]

    @property
    def attitude_rmse(self) -> np.ndarray:
        """``(B,)`` RMS attitude error angle, rad."""
        return np.sqrt(self.summary[:, S_ATT_SQ] / np.maximum(self.summary[:, S_SAMPLES], 1))
