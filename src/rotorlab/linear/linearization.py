"""Linear models of the plant about an operating point, open loop and with a controller.

``dxi/dt = A xi + B v``, ``y = C xi + D v`` in deviations from the operating point, with a
minimal state ``xi`` (the plant's quaternion is replaced by Euler ZYX angles, which have
no unit-norm constraint):

=========================  =========  ==================================================
states                     unit       meaning
=========================  =========  ==================================================
``x, y, z``                m          position, world NED
``vx, vy, vz``             m/s        velocity, world NED
``phi, theta, psi``        rad        Euler ZYX angles
``p, q, r``                rad/s      body rates, FRD (``phi_dot, theta_dot, psi_dot``,
                                      the Euler rates, with ``model.variant =
                                      "simplified"``, whose rate slots hold those)
``n1..n4``                 rad/s      rotor speeds, only with rotor dynamics
``alpha1..alpha4``         rad        tilts, only with servo dynamics (tilt-rotor)
``alpha_dot1..alpha_dot4`` rad/s      tilt rates, only with second-order servos
=========================  =========  ==================================================

Ideal actuators reach their command at once, so the plant has no actuator state for them
and its derivative does not depend on the command slots at all (the simulator writes the
command into the actuator slots, ``sim.closed_loop.apply_command``): differentiating with
respect to the command would give ``B = 0``. Here an ideal actuator's slots are set from
the input, as the simulator sets them, so that ``B`` is the derivative with respect to
the actuator values themselves. A conventional quadrotor (``tilt_max = 0``) keeps its tilts
at zero: they are neither states nor inputs.

The Jacobians come from the compiled plant (``rotorlab.models.dynamics.derivative``) and
the compiled control laws by central differences with one Richardson step (error about
``1e-10`` relative). A point where the model is not differentiable (a limit reached, a
switching law such as SMC's ``sign(S)``) is detected from the differences and refused with
a ``ConfigError``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .. import layout as L
from .. import validation as V
from ..layout import LANES
from ..control.allocation import (allocate_tilt, allocation_pinv, mix_conventional,
                                  mixer_inverse)
from ..control.base import one_lane, unload_command
from ..errors import ConfigError
from ..frames import euler_to_quat
from ..geometry import wrench_matrix
from ..group import G_CS
from ..models.dynamics import attitude_of, derivative
from ..params import ModelOptions, VehicleParams, pack
from ..scenarios.objects import Scenario
from .operating_point import OperatingPoint, trim

INPUTS = ("actuators", "wrench")
"""What the inputs of an open-loop model are: the actuator commands (rotor speeds in rad/s,
then tilts in rad), or the body wrench (N, N m, FRD) the vehicle's allocation turns into
them."""

_SOURCE = "linearize"
_H = 1e-3
"""Relative step of the differences (times each variable's scale)."""
_KINK = 0.02
"""Largest jump or change of slope the differences may show, relative to the Jacobian's
row, before a point counts as not differentiable."""


@dataclass(frozen=True, eq=False)
class LinearModel:
    """``dxi/dt = A xi + B v``, ``y = C xi + D v``, deviations from ``(x_op, u_op)``.

    Attributes:
        A, B, C, D: the matrices (``C`` the identity, ``D`` zero: the outputs are the states).
        state_names, input_names, output_names: one name per row or column.
        state_units, input_units: SI unit of each state and input (outputs: the states').
        x_op: the operating point in the model's states (``state_names``; SI, rad).
        u_op: the inputs at the operating point (``input_names``).
        plant_state, plant_command: the plant's full state (``layout.STATE``, with the
            quaternion) and command (``layout.COMMAND``) at the operating point.
        inputs: ``"actuators"``, ``"wrench"`` or, closed loop, ``"reference"``.
        controller: the controller's type name in the loop, ``""`` for the open plant.
        residual: ``max |dxi/dt|`` at the operating point (SI per second): zero to rounding
            at an equilibrium; a model about a point that is not one still describes the
            deviations, but the point moves.
        vehicle: the vehicle's name.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    x_op: np.ndarray = field(repr=False)
    u_op: np.ndarray = field(repr=False)
    plant_state: np.ndarray = field(repr=False)
    plant_command: np.ndarray = field(repr=False)
    inputs: str = "actuators"
    controller: str = ""
    residual: float = 0.0
    vehicle: str = ""

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (1/s), sorted by real part, then imaginary part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, ev.real))]

    def to_statespace(self) -> Any:
        """The model as a python-control ``StateSpace`` with the same names (needs the
        ``control`` package: ``pip install 'rotorlab[control]'``)."""
        try:
            import control
        except ImportError:
            raise ImportError("to_statespace needs python-control: pip install "
                              "'rotorlab[control]' (or pip install control)") from None
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.state_names),
                          inputs=list(self.input_names), outputs=list(self.output_names),
                          name=f"{self.vehicle or 'rotorlab'}_"
                               f"{self.controller or 'plant'}_{self.inputs}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the matrices as nested lists, names, units, the operating point and
        the poles as ``[re, im]`` pairs (1/s)."""
        return {"vehicle": self.vehicle, "controller": self.controller,
                "inputs": self.inputs, "A": self.A.tolist(), "B": self.B.tolist(),
                "C": self.C.tolist(), "D": self.D.tolist(),
                "state_names": list(self.state_names), "state_units": list(self.state_units),
                "input_names": list(self.input_names), "input_units": list(self.input_units),
                "output_names": list(self.output_names), "x_op": self.x_op.tolist(),
                "u_op": self.u_op.tolist(),
                "plant_state": dict(zip(L.STATE_NAMES, self.plant_state.tolist())),
                "plant_command": dict(zip(L.COMMAND_NAMES, self.plant_command.tolist())),
                "poles": [[float(z.real), float(z.imag)] for z in self.poles()],
                "residual": self.residual}

    def write(self, folder: str) -> list[str]:
        """Write ``linear_model.npz`` (``A``, ``B``, ``C``, ``D``, the names, units and
        operating point), ``linear_model.md`` (names, units, operating point and poles) and
        ``poles.csv`` (``re, im``, 1/s) into ``folder`` (created if missing; these three
        files are replaced, nothing else is touched); returns their paths.
        ``ConfigError`` (key ``--out``) when the folder cannot be written."""
        paths = [os.path.join(folder, n)
                 for n in ("linear_model.npz", "linear_model.md", "poles.csv")]
        try:
            os.makedirs(folder, exist_ok=True)
            np.savez(paths[0], A=self.A, B=self.B, C=self.C, D=self.D,
                     state_names=np.array(self.state_names),
                     state_units=np.array(self.state_units),
                     input_names=np.array(self.input_names),
                     input_units=np.array(self.input_units),
                     output_names=np.array(self.output_names), x_op=self.x_op,
                     u_op=self.u_op, plant_state=self.plant_state,
                     plant_command=self.plant_command)
            with open(paths[1], "w", encoding="utf-8") as fh:
                fh.write(self._markdown())
            with open(paths[2], "w", encoding="utf-8") as fh:
                fh.write("re,im\n" + "".join(f"{float(z.real)!r},{float(z.imag)!r}\n"
                                              for z in self.poles()))
        except OSError as e:
            raise ConfigError(folder, "--out", f"cannot write the files: "
                              f"{e.strerror or e}") from None
        return paths

    def _markdown(self) -> str:
        what = f"the closed loop with {self.controller}" if self.controller else "the plant"
        lines = [f"# Linear model of {what} ({self.vehicle}), inputs: {self.inputs}", "",
                 "`dxi/dt = A xi + B v`, `y = C xi + D v` in deviations from the operating "
                 "point; the matrices are in `linear_model.npz` (rows and columns in the "
                 "order below; outputs = states). World NED, body FRD, Euler ZYX, SI "
                 "units.", ""]
        for title, names, units, op in (("States", self.state_names, self.state_units,
                                         self.x_op),
                                        ("Inputs", self.input_names, self.input_units,
                                         self.u_op)):
            lines += [f"## {title}", "", "| # | name | unit | operating point |",
                      "| --- | --- | --- | --- |"]
            lines += [f"| {i} | {n} | {u or '-'} | {v:.10g} |"
                      for i, (n, u, v) in enumerate(zip(names, units, op))]
            lines.append("")
        lines += ["## Poles (eigenvalues of A)", "", "| re (1/s) | im (rad/s) |",
                  "| --- | --- |"]
        lines += [f"| {z.real:.6g} | {z.imag:.6g} |" for z in self.poles()]
        lines += ["", f"Largest |dxi/dt| at the operating point: {self.residual:.3g}", ""]
        return "\n".join(lines)


# --- coordinates -------------------------------------------------------------------------

_RIGID_NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi")
_RIGID_UNITS = ("m",) * 3 + ("m/s",) * 3 + ("rad",) * 3


class _Coordinates:
    """The minimal state of one plant: which actuator slots are states, and the maps
    between it and the plant's state."""

    def __init__(self, P: np.ndarray, tilting: bool) -> None:
        self.P = P
        self.tilting = tilting
        self.rotor_ideal = int(P[L.P_ROTOR_MODEL]) == L.ROTOR_IDEAL
        self.servo_ideal = int(P[L.P_SERVO_MODEL]) == L.SERVO_IDEAL
        simplified = P[L.P_SMALL_ANGLE] != 0.0
        rates = ("phi_dot", "theta_dot", "psi_dot") if simplified else ("p", "q", "r")
        names, units = list(_RIGID_NAMES + rates), list(_RIGID_UNITS + ("rad/s",) * 3)
        slots: list[int] = []
        r = L.NROTORS
        if not self.rotor_ideal:
            slots += range(L.ROTOR0, L.ROTOR0 + r)
        if tilting and not self.servo_ideal:
            slots += range(L.TILT0, L.TILT0 + r)
            if int(P[L.P_SERVO_MODEL]) == L.SERVO_SECOND_ORDER:
                slots += range(L.TILT_RATE0, L.TILT_RATE0 + r)
        self.slots = np.array(slots, dtype=int)
        names += [L.STATE_NAMES[s] for s in slots]
        units += [_slot_unit(s) for s in slots]
        self.names, self.units = tuple(names), tuple(units)

    def add_states(self, state: L.Layout) -> None:
        """Append a controller's own state slots (``ControllerSpec.state``) to the names."""
        names = tuple(state.slot_names())
        units = tuple(reg.unit for reg in state for _ in range(reg.size))
        self.names, self.units = self.names + names, self.units + units

    def minimal(self, x: np.ndarray) -> np.ndarray:
        """The minimal state of plant state ``x``."""
        e = attitude_of(x, self.P)
        return np.concatenate([x[L.PX:L.PX + 3], x[L.VX:L.VX + 3], e[:3],
                               x[L.WX:L.WX + 3], x[self.slots]])

    def plant(self, xi: np.ndarray, base: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The plant state of minimal state ``xi``: the other slots from ``base``, the ideal
        actuators' from command ``u``."""
        x = base.copy()
        x[L.PX:L.PX + 3] = xi[0:3]
        x[L.VX:L.VX + 3] = xi[3:6]
        x[L.QW:L.QZ + 1] = euler_to_quat(xi[6], xi[7], xi[8])
        x[L.WX:L.WX + 3] = xi[9:12]
        x[self.slots] = xi[12:12 + len(self.slots)]    # a controller's states follow
        r = L.NROTORS
        if self.rotor_ideal:
            x[L.ROTOR0:L.ROTOR0 + r] = u[L.CMD_ROTOR0:L.CMD_ROTOR0 + r]
        if self.servo_ideal:
            x[L.TILT0:L.TILT0 + r] = u[L.CMD_TILT0:L.CMD_TILT0 + r]
            x[L.TILT_RATE0:L.TILT_RATE0 + r] = 0.0
        return x

    def rate(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dxi/dt`` of the plant at state ``x`` under command ``u``."""
        dx = np.empty(L.NX)
        derivative(x, u, self.P, dx)
        e = attitude_of(x, self.P)
        return np.concatenate([dx[L.PX:L.PX + 3], dx[L.VX:L.VX + 3], e[3:6],
                               dx[L.WX:L.WX + 3], dx[self.slots]])

    def scales(self, P: np.ndarray) -> np.ndarray:
        """Each state's scale for the difference steps."""
        s = np.ones(len(self.names))
        s[12:12 + len(self.slots)][np.isin(self.slots, range(L.ROTOR0, L.ROTOR0 +
                                                              L.NROTORS))] = P[L.P_NMAX]
        return s


def _slot_unit(slot: int) -> str:
    for r in L.STATE:
        if r.start <= slot < r.stop:
            return r.unit
    return ""


# --- differences -------------------------------------------------------------------------

def _jacobian(f: Callable[[np.ndarray], np.ndarray], v0: np.ndarray, scale: np.ndarray,
              names: tuple[str, ...], what: str) -> np.ndarray:
    """``df/dv`` at ``v0`` by central differences and one Richardson step; ``ConfigError``
    when the differences at two step sizes show a jump or a kink (``f`` is not
    differentiable there: a limit or a switching law acts)."""
    f0 = f(v0)
    J = np.empty((f0.size, v0.size))
    kink = np.empty_like(J)
    for j in range(v0.size):
        h = _H * max(abs(v0[j]), scale[j])
        e = np.zeros(v0.size)
        e[j] = h
        fp, fm = f(v0 + e), f(v0 - e)
        fp2, fm2 = f(v0 + 0.5 * e), f(v0 - 0.5 * e)
        d1, d2 = (fp - fm) / (2.0 * h), (fp2 - fm2) / h
        J[:, j] = (4.0 * d2 - d1) / 3.0
        # smooth: both vanish as h^2 and h^3; a jump keeps the first at jump / 2h, a kink
        # the second at the change of slope
        jump = np.abs((fp - fm) - 2.0 * (fp2 - fm2)) / (2.0 * h)
        bend = np.abs((fp - 2.0 * f0 + fm) - 4.0 * (fp2 - 2.0 * f0 + fm2)) / h
        kink[:, j] = np.maximum(jump, bend)
    row = np.max(np.abs(J), axis=1, keepdims=True) + 1e-6 * np.max(np.abs(J)) + 1e-9
    bad = np.any(kink > _KINK * (np.abs(J) + row), axis=0)
    if np.any(bad):
        cols = ", ".join(n for n, b in zip(names, bad) if b)
        raise ConfigError(_SOURCE, what, f"the model is not differentiable at the operating "
                          f"point in {cols} (a limit or a switching law acts there: move the "
                          "point away from the limits; an SMC needs controller.boundary_layer"
                          " > 0)")
    return J


# --- open loop ---------------------------------------------------------------------------

def _operating(vehicle: VehicleParams, model: ModelOptions, x_op: Any,
               u_op: Any) -> tuple[np.ndarray, np.ndarray]:
    """The plant state (quaternion normalised) and command of an operating point given as
    an ``OperatingPoint`` or as a state and a command, checked."""
    if isinstance(x_op, OperatingPoint):
        x_op, u_op = x_op.x, x_op.u if u_op is None else u_op
    elif u_op is None:
        raise ConfigError(_SOURCE, "u_op", "give the command at the operating point "
                          f"({L.NU} numbers: rotor speeds in rad/s, then tilts in rad), or "
                          "an OperatingPoint (rotorlab.trim) as x_op")
    x = np.array(V.vector(_SOURCE, "x_op", x_op, L.NX))
    u = np.array(V.vector(_SOURCE, "u_op", u_op, L.NU))
    q = x[L.QW:L.QZ + 1]
    if not np.linalg.norm(q) > 0.0:
        raise ConfigError(_SOURCE, "x_op", "the quaternion (qw, qx, qy, qz) is zero")
    x[L.QW:L.QZ + 1] = q / np.linalg.norm(q)
    e = attitude_of(x, pack(vehicle, model))
    if abs(e[1]) > np.radians(89.0):
        raise ConfigError(_SOURCE, "x_op", f"pitch {np.degrees(e[1]):.2f} deg is within 1 "
                          "deg of +-90 deg, where Euler angles are singular")
    return x, u


def _tilt_n(u: np.ndarray) -> np.ndarray:
    n, a = u[:L.NROTORS], u[L.NROTORS:]
    N = np.empty(2 * L.NROTORS)
    N[0::2], N[1::2] = n * n * np.sin(a), n * n * np.cos(a)
    return N


def _allocation(P: np.ndarray, tilting: bool) -> tuple[Callable[[np.ndarray], np.ndarray],
                                                      tuple[str, ...]]:
    """The vehicle's own allocation from a body wrench to a command, as the external
    controller applies it (``rotorlab.control.external``), and its wrench's names."""
    nmax, amax = float(P[L.P_NMAX]), float(P[L.P_TILT_MAX])
    if tilting:
        Ap = allocation_pinv(P)

        def alloc(w: np.ndarray) -> np.ndarray:
            u = np.zeros(L.NU)
            allocate_tilt(w, Ap, nmax, amax, u)
            return u
        return alloc, L.WRENCH_NAMES
    Mi = mixer_inverse(P)

    def mix(w: np.ndarray) -> np.ndarray:
        u = np.zeros(L.NU)
        mix_conventional(-w[0], w[1], w[2], w[3], Mi, nmax, u)
        return u
    return mix, L.WRENCH_NAMES[2:]


def linearize(vehicle: VehicleParams, model: ModelOptions | None = None, x_op: Any = None,
              u_op: Any = None, inputs: str = "actuators") -> LinearModel:
    """The plant linearised about an operating point.

    Args:
        vehicle: the plant's parameters.
        model: which terms the plant includes (default ``ModelOptions()``).
        x_op: the operating point: an :class:`OperatingPoint` (``rotorlab.trim``; default:
            the level hover at the origin), or a plant state (``layout.STATE``, 25 numbers,
            with the quaternion; SI).
        u_op: the command there (``layout.COMMAND``: rotor speeds in rad/s, tilts in rad);
            taken from an ``OperatingPoint`` when not given.
        inputs: ``"actuators"``: the commands (``n1_cmd..n4_cmd``, and
            ``alpha1_cmd..alpha4_cmd`` for a tilt-rotor). With ideal actuators these act
            as the actuator values themselves (the actuator slots follow the command at
            once), so ``B`` is not zero. ``"wrench"``: the body wrench
            (``Fx, Fy, Fz, Mx, My, Mz``, N and N m, FRD; ``Fz, Mx, My, Mz`` for a
            quadrotor whose rotors do not tilt) through the vehicle's own allocation
            (``A^+`` for a tilt-rotor, the inverse mixer otherwise), about the wrench the
            operating command gives; the allocation must give back that command.

    Returns a :class:`LinearModel` with the states of this module's table; ``C`` is the
    identity and ``D`` zero. ``ConfigError`` (source ``linearize``) for bad arguments, a
    pitch within 1 deg of +-90 deg, or a point where the model is not differentiable.
    """
    V.instance(_SOURCE, "vehicle", vehicle, VehicleParams, "a VehicleParams")
    model = ModelOptions() if model is None else V.instance(
        _SOURCE, "model", model, ModelOptions, "a ModelOptions")
    V.choice(_SOURCE, "inputs", inputs, INPUTS)
    if x_op is None:
        x_op = trim(vehicle, model)
    x, u = _operating(vehicle, model, x_op, u_op)
    P = pack(vehicle, model)
    tilting = vehicle.tilt_max > 0.0
    co = _Coordinates(P, tilting)
    xi0 = co.minimal(x)
    nu = L.NU if tilting else L.NROTORS

    if inputs == "actuators":
        def command(v: np.ndarray) -> np.ndarray:
            c = u.copy()
            c[:nu] = v
            return c
        v0 = u[:nu].copy()
        names = L.COMMAND_NAMES[:nu]
        units = tuple(r.unit for r in L.COMMAND for _ in range(r.size))[:nu]
        vscale = np.where(np.arange(nu) < L.NROTORS, P[L.P_NMAX], 1.0)
    else:
        alloc, names = _allocation(P, tilting)
        w_all = wrench_matrix(P) @ _tilt_n(u)
        v0 = w_all if tilting else w_all[2:]
        back = alloc(v0)
        if not np.allclose(back, u, rtol=1e-9, atol=1e-9):
            raise ConfigError(_SOURCE, "inputs", "the allocation does not give back the "
                              "operating command for its own wrench (a limit acts, or the "
                              "command is not the allocation's): use inputs='actuators'")
        command = alloc
        units = tuple("N" if n.startswith("F") else "N m" for n in names)
        weight = vehicle.mass * vehicle.g
        vscale = np.array([weight if n.startswith("F") else weight * vehicle.arm_length
                           for n in names])

    def f_state(xi: np.ndarray) -> np.ndarray:
        c = command(v0)
        return co.rate(co.plant(xi, x, c), c)

    def f_input(v: np.ndarray) -> np.ndarray:
        c = command(v)
        return co.rate(co.plant(xi0, x, c), c)

    A = _jacobian(f_state, xi0, co.scales(P), co.names, "x_op")
    B = _jacobian(f_input, v0, vscale, tuple(names), "u_op")
    return _model(A, B, co, tuple(names), units, xi0, v0, x, command(v0), inputs, "",
                  f_state(xi0), vehicle.name)


def _model(A: np.ndarray, B: np.ndarray, co: _Coordinates, names: tuple[str, ...],
           units: tuple[str, ...], xi0: np.ndarray, v0: np.ndarray, x: np.ndarray,
           u: np.ndarray, inputs: str, controller: str, rate0: np.ndarray,
           vehicle: str) -> LinearModel:
    n = A.shape[0]
    arrays = [A, B, np.eye(n), np.zeros((n, B.shape[1])), xi0, v0,
              co.plant(xi0, x, u), u]
    for a in arrays:
        a.setflags(write=False)
    A, B, C, D, xi0, v0, xp, up = arrays
    return LinearModel(A=A, B=B, C=C, D=D, state_names=co.names, input_names=names,
                       output_names=co.names, state_units=co.units, input_units=units,
                       x_op=xi0, u_op=v0, plant_state=xp, plant_command=up, inputs=inputs,
                       controller=controller, residual=float(np.max(np.abs(rate0))),
                       vehicle=vehicle)


# --- closed loop -------------------------------------------------------------------------

def _reference_at_rest(scenario: Scenario) -> np.ndarray:
    """The reference vector (``layout.REFERENCE``) of the scenario's reference held at its
    base pose: position and attitude, zero rates and accelerations."""
    Rp = scenario.reference_params
    r = np.zeros(L.NR)
    r[L.R_POS0:L.R_POS0 + 3] = Rp[L.RP_POS0:L.RP_POS0 + 3]
    r[L.R_ATT0:L.R_ATT0 + 3] = Rp[L.RP_ATT0:L.RP_ATT0 + 3]
    return r


def linearize_closed_loop(scenario: Scenario, x_op: Any = None) -> LinearModel:
    """The closed loop of a scenario (plant, controller and its allocation) linearised
    about an operating point, with the reference as the input.

    Args:
        scenario: a ``Scenario`` (``rotorlab.load_scenario`` or built in Python); its
            reference is held at its base pose (position and attitude, zero rates and
            accelerations), so a moving reference's motion is not part of the model.
        x_op: an :class:`OperatingPoint` or a plant state (``layout.STATE``); default: the
            trim at the reference's base pose (``rotorlab.trim``).

    The controller acts continuously (its law evaluated at every instant: the control
    rate's zero-order hold is not modelled) on the plant designed for the scenario's
    vehicle, through the compiled law of its plug-in; ideal actuators follow its command
    at once. Inputs: the reference slots (``layout.REFERENCE_NAMES``, SI); states as in
    :func:`linearize`, then the controller's own state (``ControllerSpec.state``, e.g.
    LQI's integrals, zero at the operating point) when it keeps one: a law updates it
    once per control period ``T``, and its rate here is that update's change over ``T``
    (an integrator's ``dI/dt = e``). A controller outside the kernel (``External``) is
    refused with ``ConfigError``, as is a point where the law is not differentiable (SMC
    with ``boundary_layer = 0`` switches on ``sign(S)``).
    """
    V.instance(_SOURCE, "scenario", scenario, Scenario, "a Scenario")
    spec = scenario.controller_spec
    if spec.name == "external":
        raise ConfigError(_SOURCE, "controller", "an external (Python) controller is not "
                          "in the compiled loop: linearise the plant (rotorlab.linearize) "
                          "and close the loop yourself")
    vehicle, model = scenario.vehicle, scenario.model
    r0 = _reference_at_rest(scenario)
    if x_op is None:
        x_op = trim(vehicle, model, r0[L.R_POS0:L.R_POS0 + 3], r0[L.R_ATT0:L.R_ATT0 + 3])
    if isinstance(x_op, OperatingPoint):
        x, u_given = _operating(vehicle, model, x_op, None)
    else:   # the actuator slots of the state stand for the command the controller replaces
        xs = np.asarray(V.vector(_SOURCE, "x_op", x_op, L.NX))
        held = np.concatenate([xs[L.ROTOR0:L.ROTOR0 + L.NROTORS],
                               xs[L.TILT0:L.TILT0 + L.NROTORS]])
        x, u_given = _operating(vehicle, model, xs, held)
    P = scenario.params
    Cv = scenario.controller_vector()
    co = _Coordinates(P, vehicle.tilt_max > 0.0)
    ns = 0 if spec.state is None else spec.state.size
    if ns:
        co.add_states(spec.state)
    period = 1.0 / scenario.control_rate
    law = spec.law
    base = co.plant(co.minimal(x), x, u_given)
    n_plant = len(co.names) - ns

    def control(xs: np.ndarray, r: np.ndarray,
                s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # the command, and the controller state's rate (its update's change / T)
        G = one_lane(xs, r, P, Cv)
        G[(G_CS + np.arange(ns)) * LANES] = s
        law(G, 1)
        u = np.empty(L.NU)
        unload_command(G, u, np.empty(L.NAUX))
        return u, (G[(G_CS + np.arange(ns)) * LANES] - s) / period

    def f(xi: np.ndarray, r: np.ndarray) -> np.ndarray:
        xp, s = xi[:n_plant], xi[n_plant:]
        xs = co.plant(xp, base, u_given)          # what the controller reads
        u, ds = control(xs, r, s)
        return np.concatenate([co.rate(co.plant(xp, base, u), u), ds])

    xi0 = np.concatenate([co.minimal(x), np.zeros(ns)])
    A = _jacobian(lambda xi: f(xi, r0), xi0, co.scales(P), co.names, "x_op")
    rscale = np.ones(L.NR)
    B = _jacobian(lambda r: f(xi0, r), r0, rscale, L.REFERENCE_NAMES, "reference")
    u0 = control(co.plant(xi0[:n_plant], base, u_given), r0, xi0[n_plant:])[0]
    units = tuple(reg.unit for reg in L.REFERENCE for _ in range(reg.size))
    return _model(A, B, co, L.REFERENCE_NAMES, units, xi0, r0, base, u0, "reference",
                  spec.name, f(xi0, r0), vehicle.name)
