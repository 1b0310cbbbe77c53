"""What a run leaves: its :class:`Status`, the recorded :class:`SimResult` of one vehicle and
the :class:`BatchResult` of many.

Both carry the same labelled accessors of their recordings (``velocity``, ``tilt_cmd``,
``euler_ref``, ``diagnostic("lyapunov_V")``, ...), each a view of the columns that
``rotorlab.layout`` declares for it: of shape ``(n, k)`` for a run of ``n`` samples and
``(B, n, k)`` for a recorded batch of ``B`` vehicles. World frame NED, body frame FRD, Euler
ZYX, SI units.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from .. import layout as L
from .._jit import jit_alloc
from ..frames import quat_to_euler
from ..group import load_rows, store_rows
from ..control.base import CONTROLLERS
from ..layout import NRP, S_ATT_SQ, S_POS_MAX, S_POS_SQ, S_SAMPLES
from ..scenarios.objects import Scenario
from .dispatch import call_keyed, kernel_key, reference_step


class Status(enum.Enum):
    """How a run ended; each value is the message a person can act on."""

    OK = "the run completed"
    NONFINITE = ("the state became non-finite (NaN or inf): the loop diverged; try a smaller "
                 "dt, gentler gains or a closer reference")
    ROTOR_OVERSPEED = ("a rotor was asked to spin faster than rotor_speed_max; raise the limit, "
                       "ask less of the controller, or set limits.rotor_saturation = \"clip\"")
    FLIP = ("the vehicle tilted past limits.flip_deg (it flipped over); check the gains and "
            "the initial attitude")
    DIVERGED = ("the position error exceeded limits.max_position_error_m (or the speed "
                "exceeded limits.max_speed_m_s): the controller lost the vehicle; check the "
                "gains and the actuator limits (a tilt or rotor limit the controller was not "
                "designed for), try a closer reference, or raise the limit if the run is "
                "meant to fly that far")
    CRASHED = ("the vehicle went below the ground plane limits.ground_z_m (world NED: z "
               "greater than ground_z_m); check the initial state, the thrust and the "
               "reference's height, or lower the ground (a larger ground_z_m)")

    @property
    def label(self) -> str:
        """Short name written to ``metrics.json`` (``"ok"``, ``"flip"``, ...)."""
        return self.name.lower()


_STATUS_CODES = {0: Status.OK, 1: Status.NONFINITE, 2: Status.ROTOR_OVERSPEED, 3: Status.FLIP,
                 4: Status.DIVERGED, 5: Status.CRASHED}
"""The enum of each kernel status code (``closed_loop.STATUS_*``)."""

class _AuxNames:
    """Names of each registered controller's diagnostics columns, by its TOML type name
    (what the controller's plug-in declares)."""

    def __getitem__(self, name: str) -> tuple[str, ...]:
        return CONTROLLERS.get(name).aux_names

    def get(self, name: str, default: Any = None) -> Any:
        return CONTROLLERS.get(name).aux_names if name in CONTROLLERS else default


AUX_NAMES = _AuxNames()


def aux_names_for(controller_kind: str) -> tuple[str, ...]:
    """Names of the ``layout.NREC_AUX`` diagnostics columns recorded for a controller kind:
    its ``layout.NAUX`` (``AUX_NAMES``, or ``aux1 .. aux8`` for a kind without names),
    then the allocation's ``layout.ALLOC_NAMES``."""
    names = AUX_NAMES.get(controller_kind)
    own = names if names is not None else tuple(f"aux{i + 1}" for i in range(L.NAUX))
    return tuple(own) + L.ALLOC_NAMES


# the slices of each group, from the layout's index constants
_POS = slice(L.PX, L.PZ + 1)
_VEL = slice(L.VX, L.VZ + 1)
_QUAT = slice(L.QW, L.QZ + 1)
_OMEGA = slice(L.WX, L.WZ + 1)
_ROTOR = slice(L.ROTOR0, L.TILT0)
_TILT = slice(L.TILT0, L.TILT_RATE0)
_TILT_RATE = slice(L.TILT_RATE0, L.NX)
_CMD_ROTOR = slice(L.CMD_ROTOR0, L.CMD_TILT0)
_CMD_TILT = slice(L.CMD_TILT0, L.NU)
_R_POS = slice(L.R_POS0, L.R_VEL0)
_R_VEL = slice(L.R_VEL0, L.R_ACC0)
_R_ACC = slice(L.R_ACC0, L.R_ATT0)
_R_ATT = slice(L.R_ATT0, L.R_ATT_RATE0)
_R_ATT_RATE = slice(L.R_ATT_RATE0, L.R_ATT_ACC0)
_R_ATT_ACC = slice(L.R_ATT_ACC0, L.NR)

EULER_NAMES = ("phi", "theta", "psi")
"""Column names of the Euler angles (``euler``) in ``columns()``."""


@jit_alloc
def _euler_rows(q: np.ndarray) -> np.ndarray:
    # quat_to_euler of each row of q (m, 4)
    out = np.empty((q.shape[0], 3))
    for i in range(q.shape[0]):
        phi, theta, psi = quat_to_euler(q[i, 0], q[i, 1], q[i, 2], q[i, 3])
        out[i, 0] = phi
        out[i, 1] = theta
        out[i, 2] = psi
    return out


@jit_alloc
def _reference_rows(key: str, kind: int, Rp: np.ndarray, t: np.ndarray) -> np.ndarray:
    # the kernels' reference of each row of Rp (B, NRP) at time t[b]
    numba.literally(key)
    G = np.zeros((NRP + L.NR) * L.LANES)
    out = np.empty((Rp.shape[0], L.NR))
    for b in range(Rp.shape[0]):
        load_rows(G, 0, 0, Rp[b])
        reference_step(key, kind, t[b], G, 0, 0, NRP)
        store_rows(G, 0, NRP, out[b])
    return out


def reference_at(kind: int, Rp: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(B, NR)`` reference (``layout.REFERENCE_NAMES``) that the closed loop gives vehicle
    ``b`` at time ``t[b]`` (s): reference kind ``kind`` (``references.REFERENCE_KINDS``),
    parameters ``Rp[b]`` (``(B, NRP)``)."""
    Rp = np.ascontiguousarray(np.atleast_2d(Rp), dtype=np.float64)
    t = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=np.float64), len(Rp)))
    key = kernel_key()
    return call_keyed(_reference_rows, key, key, int(kind), Rp, t)


def _euler_of(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles ``(..., 3)`` of quaternions ``(..., 4)``, rad (``quat_to_euler``);
    NaN where a quaternion is not finite (a batch's unrecorded samples)."""
    flat = q.reshape(-1, 4)
    out = np.full((len(flat), 3), np.nan)
    good = np.all(np.isfinite(flat), axis=1)
    if np.any(good):
        out[good] = _euler_rows(np.ascontiguousarray(flat[good]))
    return out.reshape(q.shape[:-1] + (3,))


class Recordings:
    """Labelled accessors of recorded states ``x``, commands ``u``, references ``r`` and
    controller diagnostics ``aux``, shared by :class:`SimResult` (shapes ``(n, k)``, ``n``
    samples) and :class:`BatchResult` (``(B, n, k)``, a leading vehicle axis). Each is a view
    of the recording's columns named in ``rotorlab.layout`` (``euler``: a new array). World
    frame NED, body frame FRD, Euler ZYX (``R = Rz(psi) Ry(theta) Rx(phi)``), SI units."""

    aux_names: tuple[str, ...]

    def _recording(self, name: str) -> np.ndarray:
        raise NotImplementedError

    # --- state (layout.STATE_NAMES) ----------------------------------------------------
    @property
    def position(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) position of the centre of mass in the world
        frame NED ``[x, y, z]``, m (``z`` positive down)."""
        return self._recording("x")[..., _POS]

    @property
    def velocity(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) velocity in the world frame NED
        ``[vx, vy, vz]``, m/s."""
        return self._recording("x")[..., _VEL]

    @property
    def quaternion(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) attitude quaternion ``[qw, qx, qy, qz]`` (unit,
        rotates body FRD vectors into the world frame NED), dimensionless."""
        return self._recording("x")[..., _QUAT]

    @property
    def euler(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) ZYX Euler angles ``[phi, theta, psi]`` of the
        body FRD relative to the world NED, rad, from ``quaternion``
        (``frames.quat_to_euler``; ``theta`` in [-pi/2, pi/2], ``psi`` in [-pi, pi]); NaN
        where the quaternion is not finite. A new array, not a view."""
        return _euler_of(self.quaternion)

    @property
    def body_rates(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) body rates ``[p, q, r]`` in the body frame FRD,
        rad/s. With the papers' small-angle kinematics (eq. 9, model option
        ``variant = "simplified"``) these slots hold the Euler rates ``[phi_dot, theta_dot, psi_dot]``
        instead (``models.dynamics``)."""
        return self._recording("x")[..., _OMEGA]

    @property
    def rotor_speed(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) rotor speeds ``[n1 .. n4]``, rad/s
        (non-negative; rotor ``i`` spins in the direction of its ``spin`` parameter)."""
        return self._recording("x")[..., _ROTOR]

    @property
    def tilt(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) tilt angles ``[alpha1 .. alpha4]`` of the rotors
        about their arms, rad."""
        return self._recording("x")[..., _TILT]

    @property
    def tilt_rate(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) tilt rates ``[alpha_dot1 .. alpha_dot4]``,
        rad/s."""
        return self._recording("x")[..., _TILT_RATE]

    # --- command (layout.COMMAND_NAMES), held at each sample ---------------------------
    @property
    def rotor_speed_cmd(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) rotor speed commands ``[n1_cmd .. n4_cmd]``,
        rad/s."""
        return self._recording("u")[..., _CMD_ROTOR]

    @property
    def tilt_cmd(self) -> np.ndarray:
        """``(n, 4)`` (batch ``(B, n, 4)``) tilt commands ``[alpha1_cmd .. alpha4_cmd]``,
        rad."""
        return self._recording("u")[..., _CMD_TILT]

    # --- reference (layout.REFERENCE_NAMES) --------------------------------------------
    @property
    def position_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference position in the world frame NED
        ``[x_ref, y_ref, z_ref]``, m."""
        return self._recording("r")[..., _R_POS]

    @property
    def velocity_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference velocity in the world frame NED
        ``[vx_ref, vy_ref, vz_ref]``, m/s."""
        return self._recording("r")[..., _R_VEL]

    @property
    def acceleration_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference acceleration in the world frame NED
        ``[ax_ref, ay_ref, az_ref]``, m/s^2."""
        return self._recording("r")[..., _R_ACC]

    @property
    def euler_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference attitude, ZYX Euler angles
        ``[phi_ref, theta_ref, psi_ref]`` of body FRD relative to world NED, rad."""
        return self._recording("r")[..., _R_ATT]

    @property
    def euler_rate_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference Euler rates
        ``[phi_dot_ref, theta_dot_ref, psi_dot_ref]``, rad/s."""
        return self._recording("r")[..., _R_ATT_RATE]

    @property
    def euler_acc_ref(self) -> np.ndarray:
        """``(n, 3)`` (batch ``(B, n, 3)``) reference Euler accelerations
        ``[phi_ddot_ref, theta_ddot_ref, psi_ddot_ref]``, rad/s^2."""
        return self._recording("r")[..., _R_ATT_ACC]

    # --- controller diagnostics -------------------------------------------------------
    def diagnostic(self, name: str) -> np.ndarray:
        """``(n,)`` (batch ``(B, n)``) controller diagnostic ``name``, one of
        ``aux_names`` (``AUX_NAMES`` of the controller: sliding surfaces and
        ``lyapunov_V`` for SMC; the commanded body wrench in FRD, N and N m, for LQR;
        ``alloc_flags``: the allocation's flag bits as a float)."""
        names = tuple(self.aux_names)
        if name not in names:
            raise KeyError(f"no diagnostic {name!r}; this controller's are {', '.join(names)}")
        return self._recording("aux")[..., names.index(name)]


@dataclass
class SimResult(Recordings):
    """Recorded run.

    Attributes:
        t: sample times, s (shape ``(n,)``).
        x: states ``(n, NX)`` (``layout.STATE_NAMES``).
        u: commands held at each sample ``(n, NU)``.
        r: references ``(n, NR)`` (``layout.REFERENCE_NAMES``).
        aux: controller diagnostics, then the allocation's ``(n, NREC_AUX)`` (named by
            ``aux_names``).
        status: how the run ended.  message: status text with the time of the failure.
        scenario: what ran.  steps: plant steps taken.
        summary: the kernel's running summary (see ``closed_loop.S_*``).
        aux_names: names of the ``aux`` columns (the controller's ``NAUX`` alone are
            followed by ``layout.ALLOC_NAMES``; default: ``aux_names_for`` the scenario's
            ``controller_kind``).
        measured: with sensors (``Scenario.sensors``), what the controller saw at the last
            update before each sample ``(n, NMEAS)`` (``layout.MEAS_NAMES``: position,
            velocity, quaternion, body rates); ``x`` stays the truth. ``None`` without.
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
    aux_names: tuple[str, ...] = None  # type: ignore[assignment]  # filled in __post_init__
    measured: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.aux_names is None:
            self.aux_names = aux_names_for(self.scenario.controller_kind)
        self.aux_names = tuple(self.aux_names)
        if len(self.aux_names) == L.NAUX:        # a controller's own: the allocation's after
            self.aux_names += L.ALLOC_NAMES
        if len(self.aux_names) != L.NREC_AUX:
            raise ValueError(f"aux_names must name {L.NREC_AUX} columns, got "
                             f"{self.aux_names}")

    def _recording(self, name: str) -> np.ndarray:
        return getattr(self, name)

    @property
    def ok(self) -> bool:
        """True when the run completed."""
        return self.status is Status.OK

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names and the table written to ``trajectory.csv``: ``t`` (s), position,
        Euler angles, velocity, body rates, quaternion, actuator states, commands,
        references, diagnostics (each group's names from ``rotorlab.layout``)."""
        S = L.STATE_NAMES
        names = (["t"] + list(S[_POS]) + list(EULER_NAMES) + list(S[_VEL]) + list(S[_OMEGA])
                 + list(S[_QUAT]) + list(S[L.ROTOR0:]) + list(L.COMMAND_NAMES)
                 + list(L.REFERENCE_NAMES) + list(self.aux_names))
        table = np.column_stack([
            self.t, self.position, self.euler, self.velocity, self.body_rates,
            self.quaternion, self.x[:, L.ROTOR0:], self.u, self.r, self.aux])
        return names, table

    def measured_columns(self) -> tuple[list[str], np.ndarray] | None:
        """Column names and the table written to ``measured.csv`` (``None`` without
        sensors): ``t`` (s), then what the controller saw, as ``columns()`` orders the true
        state (position, Euler angles, velocity, body rates, quaternion), each name with
        ``_meas``."""
        if self.measured is None:
            return None
        m = self.measured
        S = L.STATE_NAMES
        names = ["t"] + [n + "_meas" for n in (list(S[_POS]) + list(EULER_NAMES)
                                                 + list(S[_VEL]) + list(S[_OMEGA])
                                                 + list(S[_QUAT]))]
        table = np.column_stack([self.t, m[:, _POS], _euler_of(m[:, _QUAT]), m[:, _VEL],
                                 m[:, _OMEGA], m[:, _QUAT]])
        return names, table

    def to_pandas(self) -> Any:
        """The ``columns()`` table as a ``pandas.DataFrame`` indexed by time ``t`` (s), one
        column per name of ``columns()`` after ``t``, same units. Needs the optional
        ``pandas`` extra."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("to_pandas needs pandas: pip install 'rotorlab[pandas]'") from e
        names, table = self.columns()
        return pd.DataFrame(table[:, 1:], columns=names[1:],
                            index=pd.Index(table[:, 0], name=names[0]))

    def write(self, out_dir: str, plots: bool = True,
              formats: tuple[str, ...] | list[str] = ("csv",)) -> list[str]:
        """Write the trajectory (one file per format of ``formats``: ``"csv"``, ``"npz"``,
        ``"mat"``, ``"parquet"``), ``metrics.json``, ``scenario.toml`` and figures into
        ``out_dir``, replacing its previous set whole; returns the paths written."""
        from ..analysis.output import write_outputs

        return write_outputs(self, out_dir, plots=plots, formats=formats)

    def animate(self, path: str, *, speed: float = 1.0, fps: float = 20.0,
                progress: bool | None = None) -> int:
        """Write a 3D animation of this run to ``path`` (``.gif``, or ``.mp4`` with ffmpeg
        on PATH): the vehicle at its recorded position, attitude and rotor tilts (world
        NED drawn with altitude ``-z`` up) and the reference path. ``speed``: simulated
        seconds per second of animation; ``fps``: frames per second. Returns the number
        of frames, ``floor(T fps / speed) + 1`` for a run of ``T`` s
        (``rotorlab.analysis.animate``)."""
        from ..analysis.animate import animate_result

        return animate_result(self, path, speed=speed, fps=fps, progress=progress)


@dataclass
class BatchResult(Recordings):
    """Outcome of a batch.

    Attributes:
        final_state: ``(B, NX)`` state of each vehicle at its last step.
        status: ``(B,)`` :class:`Status` codes (0 ok; see ``closed_loop.STATUS_*``;
            ``statuses()`` gives the enums).
        steps: ``(B,)`` plant steps each vehicle took.
        summary: ``(B, NSUM)`` running summary, sampled every ``limits[LIM_SUMMARY_EVERY]``
            plant steps at a controller update.
        t: sample times, s, when recorded; ``x``, ``u``, ``r``, ``aux``: ``(B, n, ...)``
            recordings or ``None`` with ``record="summary"``. A vehicle's samples beyond its
            ``n_recorded`` (after its failure) are NaN.
        n_recorded: ``(B,)`` samples recorded per vehicle (fewer after a failure).
        times: ``(B, n)`` each vehicle's sample times, s, when recorded: ``t``, but a
            failed vehicle's last sample at its failing step and NaN beyond ``n_recorded``.
        references: ``(B, NRP)`` each vehicle's reference parameters
            (``rotorlab.references``).
        final_reference: ``(B, NR)`` the reference each vehicle had at its last step
            (``layout.REFERENCE_NAMES``).
        aux_names: names of the ``aux`` columns (``aux_names_for`` the controller).
        measured: with sensors and ``record="full"``, ``(B, n, NMEAS)`` what each
            controller saw (``SimResult.measured``), NaN beyond ``n_recorded``; else
            ``None``.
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
    times: np.ndarray | None = None
    references: np.ndarray | None = None
    final_reference: np.ndarray | None = None
    aux_names: tuple[str, ...] = tuple(f"aux{i + 1}" for i in range(L.NAUX)) + L.ALLOC_NAMES
    measured: np.ndarray | None = None

    def _recording(self, name: str) -> np.ndarray:
        a = getattr(self, name)
        if a is None:
            raise ValueError("this batch kept no trajectories (record=\"summary\"); run it "
                             "with record=\"full\" for its recordings")
        return a

    @property
    def ok(self) -> np.ndarray:
        """``(B,)`` True where the run completed."""
        return self.status == 0

    def statuses(self) -> list[Status]:
        """:class:`Status` of each vehicle."""
        return [_STATUS_CODES[int(s)] for s in self.status]

    def _summary_mean(self, col: int) -> np.ndarray:
        n = self.summary[:, S_SAMPLES]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(n > 0, self.summary[:, col] / n, np.nan)

    @property
    def position_rmse(self) -> np.ndarray:
        """``(B,)`` RMS position error (Euclidean, world NED) over the summary's samples, m;
        NaN for a vehicle without samples."""
        return np.sqrt(self._summary_mean(S_POS_SQ))

    @property
    def position_error_max(self) -> np.ndarray:
        """``(B,)`` largest position error over the summary's samples, m; NaN without
        samples, and NaN when a sampled position error was NaN (the kernel's running maximum
        passes over a NaN, its sum of squares does not)."""
        sm = self.summary
        bad = (sm[:, S_SAMPLES] <= 0) | np.isnan(sm[:, S_POS_SQ])
        return np.where(bad, np.nan, sm[:, S_POS_MAX])

    @property
    def attitude_rmse(self) -> np.ndarray:
        """``(B,)`` RMS attitude error angle (the angle of ``R_ref^T R``) over the summary's
        samples, rad; NaN without samples."""
        return np.sqrt(self._summary_mean(S_ATT_SQ))

    @property
    def final_position_error(self) -> np.ndarray:
        """``(B,)`` distance from each vehicle's final position to its reference position at
        its last step, m; NaN when the batch did not keep ``final_reference``."""
        if self.final_reference is None:
            return np.full(len(self.final_state), np.nan)
        d = self.final_state[:, _POS] - self.final_reference[:, _R_POS]
        return np.sqrt(np.sum(d * d, axis=1))

    def summary_table(self, settle_band: float = 0.02) -> dict[str, np.ndarray]:
        """Per-vehicle figures, one ``(B,)`` array per column:

        * ``vehicle``: index in the batch; ``status``: :class:`Status` (object array);
          ``steps``: plant steps taken;
        * ``position_rmse`` (m), ``position_error_max`` (m), ``attitude_rmse`` (rad): from
          the running summary (sampled every ``limits[LIM_SUMMARY_EVERY]`` steps, at a
          controller update, up to the vehicle's last step);
        * ``final_position_error`` (m): ``final_position_error``;
        * for each axis ``a`` of ``analysis.metrics.AXES`` (x, y, z in m, world NED; phi,
          theta, psi in rad): ``a_settling_time_s`` and ``a_overshoot_pct``, the worst of
          the axis's steps by ``analysis.metrics.step_metrics`` over the vehicle's recorded
          samples up to the first non-finite one (``settle_band``: fraction of the step;
          0.02 is the scenarios' default ``metrics.settle_band``).

        NaN where a figure does not exist: no recording (``record="summary"``), an axis
        without a step, a settling time of an axis that never settles, a figure without
        samples.
        """
        from ..analysis.metrics import AXES, step_metrics

        B = len(self.status)
        cols: dict[str, np.ndarray] = {
            "vehicle": np.arange(B),
            "status": np.array(self.statuses(), dtype=object),
            "steps": np.asarray(self.steps).copy(),
            "position_rmse": self.position_rmse,
            "position_error_max": self.position_error_max,
            "attitude_rmse": self.attitude_rmse,
            "final_position_error": self.final_position_error,
        }
        settle = np.full((B, len(AXES)), np.nan)
        over = np.full((B, len(AXES)), np.nan)
        if self.x is not None and self.n_recorded is not None:
            times = self.times if self.times is not None else np.broadcast_to(
                self.t, (B, len(self.t)))
            values = np.concatenate([self.position, self.euler], axis=-1)
            refs = np.concatenate([self.position_ref, self.euler_ref], axis=-1)
            rates = np.concatenate([self.velocity_ref, self.euler_rate_ref], axis=-1)
            for b in range(B):
                k = int(self.n_recorded[b])
                # up to the first non-finite sample (the state a divergence ends on)
                finite = (np.isfinite(values[b, :k]).all(axis=-1)
                          & np.isfinite(refs[b, :k]).all(axis=-1))
                if not finite.all():
                    k = int(np.argmin(finite))
                if k < 2:
                    continue
                for j, ax in enumerate(AXES):
                    steps = step_metrics(times[b, :k], values[b, :k, j], refs[b, :k, j],
                                         settle_band, wrap=ax == "psi",
                                         rate=rates[b, :k, j])
                    if not steps:
                        continue
                    if all(s["settled"] for s in steps):
                        settle[b, j] = max(s["settling_time_s"] for s in steps)
                    over[b, j] = max(s["overshoot_pct"] for s in steps)
        for j, ax in enumerate(AXES):
            cols[f"{ax}_settling_time_s"] = settle[:, j]
            cols[f"{ax}_overshoot_pct"] = over[:, j]
        return cols

    def to_pandas(self, settle_band: float = 0.02) -> Any:
        """``summary_table(settle_band)`` as a ``pandas.DataFrame`` indexed by ``vehicle``.
        Needs the optional ``pandas`` extra."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("to_pandas needs pandas: pip install 'rotorlab[pandas]'") from e
        cols = self.summary_table(settle_band)
        index = pd.Index(cols.pop("vehicle"), name="vehicle")
        return pd.DataFrame(cols, index=index)

