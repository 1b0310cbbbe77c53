"""Your own controller in the loop: a Python callable called at the control rate while the
compiled plant advances between its calls.

``controller(t, obs) -> command`` is any callable (a function, or an object with
``__call__``; its state lives in the object, and its ``reset()``, if it has one, is called
before each run). At every controller update the kernel stops, ``obs`` (an
:class:`Observation`) is read out of the group arrays, the callable answers, and its command
is written back; the kernel then flies every vehicle one control period
(``closed_loop.advance_groups``, the batch shared out among threads) with that command held.

The command is either

* :class:`Actuators` (rotor speeds in rad/s, tilts in rad), or a plain array of
  ``layout.NU`` values in that order, clipped to the vehicle's limits; or
* :class:`Wrench` (body force in N and moment in N m, FRD), which the vehicle's own
  allocation turns into actuator commands (``control.external``).

In a batch the callable is called once per update for all vehicles: every array of ``obs``
has a leading vehicle axis, and so must the command's. A non-finite command fails only its
own vehicle (status ``nonfinite``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable

import numba
import numpy as np

from .. import layout as L
from ..control.base import CONTROLLERS
from ..errors import ConfigError
from ..control.external import IN_MODE
from ..group import GROUP, G_ROWS, W
from .closed_loop import advance_groups, advance_groups_serial, fill_group, observe_groups
from .dispatch import call_keyed, kernel_key

PARALLEL_WORK = 200_000
"""Vehicle-steps per control period from which a batch is advanced on all threads."""
MODE_ROW = IN_MODE
"""Row of a vehicle's controller input (``group.G_CIN``) that says what the rest holds."""


@dataclass(frozen=True)
class Actuators:
    """Actuator commands: ``rotor_speed`` (rad/s) and ``tilt`` (rad, default 0), each with
    ``layout.NROTORS`` entries (and a leading vehicle axis in a batch)."""

    rotor_speed: Any
    tilt: Any = None


@dataclass(frozen=True)
class Wrench:
    """A desired body wrench: ``force`` (N) and ``moment`` (N m), body FRD, 3 entries each
    (and a leading vehicle axis in a batch)."""

    force: Any
    moment: Any


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at one time: world NED position (m), velocity (m/s), acceleration
    (m/s^2); Euler ZYX angles (rad), rates (rad/s), accelerations (rad/s^2)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    euler: np.ndarray
    euler_rate: np.ndarray
    euler_acc: np.ndarray


@dataclass(frozen=True)
class Observation:
    """What a controller sees at time ``t`` (s). World NED and body FRD, SI units.

    Attributes:
        t: time, s.
        position: world NED position, m.
        velocity: world NED velocity, m/s.
        quaternion: ``[w, x, y, z]``, body to world.
        euler: ``[phi, theta, psi]``, rad.
        euler_rate: their rates, rad/s, computed as the compiled controllers compute them.
        body_rates: ``[p, q, r]``, rad/s, body FRD (Euler rates with the eq. 9 kinematics).
        rotor_speed: per rotor, rad/s.
        tilt: per rotor, rad.
        tilt_rate: per rotor, rad/s.
        reference: the reference at ``t``.
        live: True for the vehicles still flying (a failed one's values are not its own).
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    quaternion: np.ndarray
    euler: np.ndarray
    euler_rate: np.ndarray
    body_rates: np.ndarray
    rotor_speed: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray
    reference: ReferenceSample
    live: np.ndarray


def load_entry_point(entry_point: str, source: str = "(python)",
                     key: str = "controller.entry_point") -> Callable[..., Any]:
    """The callable ``"module:name"`` names; a class or factory is called with no arguments
    when what it returns is the controller (it takes ``(t, obs)``)."""
    mod, _, name = entry_point.partition(":")
    try:
        obj: Any = importlib.import_module(mod)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as e:
        raise ConfigError(source, key, f"cannot load {entry_point!r}: {e}") from None
    if isinstance(obj, type):
        obj = obj()
    if not callable(obj):
        raise ConfigError(source, key, f"{entry_point!r} is not callable")
    return obj


class GroupArrays:
    """A batch held as group arrays ``Gs`` (``(n_groups, G_ROWS * LANES)``) for stepping from
    outside the kernel, with named row views per vehicle."""

    def __init__(self, X: np.ndarray, P: np.ndarray, C: np.ndarray, Rp: np.ndarray,
                 D: np.ndarray) -> None:
        self.n = len(X)
        n_groups = (self.n + W - 1) // W
        self.Gs = np.empty((n_groups, G_ROWS * W))
        self.nls = np.array([min(W, self.n - g * W) for g in range(n_groups)],
                            dtype=np.int64)
        for g in range(n_groups):
            fill_group(self.Gs[g], X, P, C, Rp, D, g * W, int(self.nls[g]))
        self._rows = self.Gs.reshape(n_groups, G_ROWS, W)

    def get(self, start: int, size: int) -> np.ndarray:
        """``(n, size)``: rows ``start .. start + size`` of every vehicle (a copy)."""
        g = self._rows[:, start:start + size, :].transpose(0, 2, 1)
        return g.reshape(-1, size)[:self.n].copy()

    def region(self, name: str) -> np.ndarray:
        """``(n, size)`` of the group region ``name`` (``group.GROUP``)."""
        r = GROUP[name]
        return self.get(r.start, r.size)

    def put(self, name: str, values: np.ndarray) -> None:
        """Write ``values`` ``(n, size)`` into the group region ``name`` of every vehicle
        (its whole size: a shape that does not fit it is an error, never a write into the
        next region)."""
        r = GROUP[name]
        if values.shape != (self.n, r.size):
            raise ValueError(f"region {name} takes ({self.n}, {r.size}), got {values.shape}")
        pad = np.zeros((self._rows.shape[0] * W, r.size))
        pad[:self.n] = values
        self._rows[:, r.start:r.stop, :] = pad.reshape(-1, W, r.size).transpose(0, 2, 1)


def observation(ga: GroupArrays, t: float, single: bool) -> Observation:
    """The :class:`Observation` of every vehicle of ``ga`` (rows already refreshed by
    ``observe_groups``)."""
    x = ga.region("state")
    r = ga.region("reference")
    obs = ga.region("observation")

    def v(a: np.ndarray) -> np.ndarray:
        return a[0] if single else a

    rs = L.REFERENCE
    ref = ReferenceSample(**{name: v(r[:, rs[f"{name}_ref"].slice]) for name in (
        "position", "velocity", "acceleration", "euler", "euler_rate", "euler_acc")})
    st = L.STATE
    live = ga.region("live")[:, 0] != 0.0
    return Observation(
        t=t, position=v(x[:, st["position"].slice]), velocity=v(x[:, st["velocity"].slice]),
        quaternion=v(x[:, st["quaternion"].slice]),
        euler=v(obs[:, L.OBSERVATION["euler"].slice]),
        euler_rate=v(obs[:, L.OBSERVATION["euler_rate"].slice]),
        body_rates=v(x[:, st["body_rates"].slice]),
        rotor_speed=v(x[:, st["rotor_speed"].slice]), tilt=v(x[:, st["tilt"].slice]),
        tilt_rate=v(x[:, st["tilt_rate"].slice]), reference=ref,
        live=live[0] if single else live)


def _numbers(a: Any) -> np.ndarray | None:
    """``a`` as an array when it holds real numbers (integers or floats), else ``None``:
    booleans, complex numbers, strings, ``None`` and ragged nests of lists are not a
    command (``np.asarray(..., dtype=float)`` would turn ``"1"`` into 1, ``True`` into 1,
    ``1 + 2j`` into 1 and ``None`` into NaN)."""
    try:
        b = np.asarray(a)
    except (TypeError, ValueError):     # a ragged nest of lists
        return None
    return b if b.dtype.kind in "iuf" else None


_COMMAND = "controller command"
"""The source of a ``ConfigError`` about what a Python controller returned."""


def command_rows(cmd: Any, n: int, single: bool) -> np.ndarray:
    """``(n, NCIN)``: a command as the controller-input rows (values, then the mode:
    0 actuators, 1 wrench); otherwise a ``ConfigError`` (a ``ValueError``) naming the
    expected shapes: a command that is not one is bad input of the user's controller, and
    the command line reports it as such (exit code 2), not as an internal error.

    A vehicle whose command holds a non-finite value (NaN or +-inf) gets NaN in all its
    values, so that it fails with status ``nonfinite`` (an infinite rotor speed would
    otherwise be clipped to the limit and fly on as if it had been asked for)."""
    lead = () if single else (n,)
    out = np.zeros((n, L.NCIN))

    def arr(a: Any, width: int, what: str) -> np.ndarray:
        b = _numbers(a)
        if b is None:
            got = (f"an array of {np.asarray(a).dtype}" if isinstance(a, np.ndarray)
                   else type(a).__name__)
            raise ConfigError(_COMMAND, what, f"must hold real numbers of shape "
                              f"{lead + (width,)}, got {got}")
        if b.shape != lead + (width,):
            raise ConfigError(_COMMAND, what, f"must have shape {lead + (width,)}, "
                              f"got {b.shape}")
        return b.astype(np.float64).reshape(n, width)

    if isinstance(cmd, Wrench):
        out[:, 0:3] = arr(cmd.force, 3, "Wrench.force")
        out[:, 3:6] = arr(cmd.moment, 3, "Wrench.moment")
        out[:, MODE_ROW] = 1.0
    elif isinstance(cmd, Actuators):
        out[:, L.CMD_ROTOR0:L.CMD_ROTOR0 + L.NROTORS] = arr(
            cmd.rotor_speed, L.NROTORS, "Actuators.rotor_speed")
        if cmd.tilt is not None:
            out[:, L.CMD_TILT0:L.CMD_TILT0 + L.NROTORS] = arr(cmd.tilt, L.NROTORS,
                                                              "Actuators.tilt")
    elif _numbers(cmd) is None:
        raise ConfigError(_COMMAND, "type", "return rotorlab.Actuators, rotorlab.Wrench or "
                          f"an array of {L.NU} real numbers, got {type(cmd).__name__}")
    else:
        out[:, 0:L.NU] = arr(cmd, L.NU, "an actuator command array")
    bad = ~np.all(np.isfinite(out[:, :MODE_ROW]), axis=1)
    out[bad, :MODE_ROW] = np.nan
    return out


class Stepper:
    """A batch flown one control period at a time from outside the kernel, under the
    ``external`` controller: the loop that :func:`fly_external` runs and that the Gymnasium
    environments (``rotorlab.envs``) step. Arrays as ``closed_loop.run_batch`` takes them;
    ``X`` receives a vehicle's final state when it is retired (failed, or at the end of the
    run).

    ``parallel``: advance the groups on all of numba's threads (``advance_groups``);
    ``None``: when there is more than one group and at least ``PARALLEL_WORK``
    vehicle-steps per control period."""

    def __init__(self, X: np.ndarray, P: np.ndarray, C: np.ndarray, Rp: np.ndarray,
                 D: np.ndarray, ref_kind: int, dt: float, ctrl_every: int,
                 limits: np.ndarray, rec_every: int = 0,
                 rec: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
                 summary: np.ndarray | None = None, status: np.ndarray | None = None,
                 steps: np.ndarray | None = None, n_rec: np.ndarray | None = None,
                 parallel: bool | None = None) -> None:
        n = len(X)
        self.ga = GroupArrays(X, P, C, Rp, D)
        self.X, self.ref_kind, self.dt, self.ctrl_every = X, ref_kind, dt, ctrl_every
        self.limits, self.rec_every = limits, rec_every
        self.rec = rec if rec is not None else tuple(
            np.zeros((n, 0, m)) for m in (L.NX, L.NU, L.NR, L.NREC_AUX))
        self._rec_m = np.zeros((n, 0, L.NMEAS))   # no sensors outside the kernel
        self.summary = summary if summary is not None else np.zeros((n, L.NSUM))
        self.status = status if status is not None else np.zeros(n, dtype=np.int64)
        self.steps = steps if steps is not None else np.zeros(n, dtype=np.int64)
        self.n_rec = n_rec if n_rec is not None else np.zeros(n, dtype=np.int64)
        self.key = kernel_key()
        self.code = CONTROLLERS.code("external")
        if parallel is None:
            # the workers pay off only with enough work per control period (see
            # advance_groups)
            parallel = (len(self.ga.Gs) > 1 and numba.get_num_threads() > 1
                        and n * ctrl_every >= PARALLEL_WORK)
        self._advance = advance_groups if parallel else advance_groups_serial
        self._scratch = np.empty(G_ROWS * W)

    def observe(self, t: float, single: bool) -> Observation:
        """Every vehicle's :class:`Observation` at time ``t`` (s), its reference there."""
        call_keyed(observe_groups, self.key, self.ga.Gs, self.ga.nls, self.key,
                   self.ref_kind, t, also=(self._advance,))
        return observation(self.ga, t, single)

    def command(self, rows: np.ndarray) -> None:
        """Hold the controller-input rows ``(n, NCIN)`` (``command_rows``) over the next
        control period."""
        self.ga.put("controller_input", rows)

    def advance(self, k0: int, k1: int, last: bool) -> None:
        """Fly plant steps ``k0 .. k1`` (time ``k dt``) with the command held; ``last``:
        ``k1`` ends the run (the vehicles still flying are retired)."""
        call_keyed(self._advance, self.key, self.ga.Gs, self.ga.nls, self.key, self.code,
                   self.ref_kind, self.dt, k0, k1, last, self.ctrl_every, self.rec_every,
                   self.limits, self.X, *self.rec, self._rec_m, self.summary, self.status,
                   self.steps, self.n_rec)

    def live(self) -> np.ndarray:
        """``(n,)`` bool: the vehicles still flying (a failed one is retired, its final
        state in ``X`` and its status code in ``status``)."""
        return self.ga.region("live")[:, 0] != 0.0

    def refill(self, index: np.ndarray, X: np.ndarray, P: np.ndarray, C: np.ndarray,
               Rp: np.ndarray, D: np.ndarray) -> None:
        """Start vehicles ``index`` afresh (flying, controller, disturbance and summary
        states zero, status 0) from row ``j`` of the arrays for the ``j``-th of ``index``;
        the other vehicles are untouched."""
        rows = self.ga._rows
        lane0 = self._scratch.reshape(G_ROWS, W)
        for j, b in enumerate(np.asarray(index, dtype=np.int64)):
            fill_group(self._scratch, X, P, C, Rp, D, j, 1)
            rows[b // W, :, b % W] = lane0[:, 0]
            self.status[b] = 0
            self.steps[b] = 0


def fly_external(controller: Callable[..., Any], X: np.ndarray, P: np.ndarray,
                 C: np.ndarray, Rp: np.ndarray, D: np.ndarray, ref_kind: int, dt: float,
                 n_steps: int, ctrl_every: int, rec_every: int, limits: np.ndarray,
                 rec: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
                 summary: np.ndarray, status: np.ndarray, steps: np.ndarray,
                 n_rec: np.ndarray, single: bool,
                 progress: Callable[[int], None] | None = None) -> None:
    """Fly the batch ``X`` (changed in place to the final states) under ``controller``;
    arrays as ``closed_loop.run_batch`` takes them."""
    if hasattr(controller, "reset"):
        controller.reset()
    st = Stepper(X, P, C, Rp, D, ref_kind, dt, ctrl_every, limits, rec_every, rec, summary,
                 status, steps, n_rec)
    n_rec[:] = 0
    summary[:] = 0.0
    k = 0
    while k < n_steps:
        t = k * dt
        cmd = controller(t, st.observe(t, single))
        st.command(command_rows(cmd, st.ga.n, single))
        k1 = min(k + ctrl_every, n_steps)
        st.advance(k, k1, k1 == n_steps)
        k = k1
        if progress is not None:
            progress(k)
        if not st.live().any():
            break
