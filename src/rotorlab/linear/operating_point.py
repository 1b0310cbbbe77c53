"""Trim: the rotor speeds and tilts that hold a vehicle still at a pose.

At rest (zero velocity, body rates and tilt rates) the plant's right-hand side
(``rotorlab.models.dynamics.derivative``) is zero exactly when the rotors' body wrench is
``w = [R^T [0, 0, -m g]; 0, 0, 0]`` (body FRD, N and N m), ``R`` the attitude's rotation:
every other term (gyroscopic, servo reaction, ``omega x I omega``) vanishes at rest. The
rotors' wrench is linear in ``N = [n_i^2 sin alpha_i, n_i^2 cos alpha_i]`` (paper 2
eq. 13, ``rotorlab.geometry.wrench_matrix``), so the trim is a set of 6 linear equations in
8 unknowns (4 for a conventional quadrotor, whose tilts are zero), with each rotor's ``N_i``
limited to a disc (``n_i <= rotor_speed_max``, and the DC motor's steady speed at
``voltage_max``) and a cone (``|alpha_i| <= tilt_max``).

``trim`` takes the allocation's answer, ``N = A^+ w`` (``rotorlab.control.allocation``:
the least-norm solution, and what the LQR commands at rest), when it lies within the limits;
otherwise the solution within the limits nearest to it (``scipy.optimize``, SLSQP); then
polishes ``(n, alpha)`` by Gauss-Newton steps on the plant's own derivative, so that the
operating point is an equilibrium of the compiled plant to rounding. A pose no setting
within the limits can hold raises one ``ConfigError`` line saying why: which limit, and by
how much.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from .. import layout as L
from .. import validation as V
from ..control.allocation import allocation_pinv, mixer_inverse
from ..control.design import hover_wrench
from ..errors import ConfigError
from ..frames import euler_to_quat
from ..geometry import wrench_matrix
from ..models.dynamics import body_wrench, derivative
from ..params import ModelOptions, VehicleParams, pack

SOURCE = "trim"
"""The source every ``ConfigError`` of a trim names."""

_FEASIBLE_TOL = 1e-9
"""Relative slack of the limits when a solution is checked against them."""


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A vehicle at rest at a pose, and the actuator settings that hold it there.

    Attributes:
        vehicle: the vehicle's name.  model: the plant's options it was trimmed for.
        position: m, world NED.  attitude: Euler ZYX ``(phi, theta, psi)``, rad.
        rotor_speed: ``n_1..n_4``, rad/s.  tilt: ``alpha_1..alpha_4``, rad.
        wrench: the rotors' body wrench ``(Fx, Fy, Fz, Mx, My, Mz)``, N and N m, body FRD.
        x: the plant's state (``layout.STATE``: velocity, rates and tilt rates zero,
            actuator slots at the command).
        u: the command (``layout.COMMAND``: rotor speeds, then tilts).
        residual: ``max |dx/dt|`` of the compiled plant at ``(x, u)``, in each state slot's
            unit per second (m/s^2, rad/s^2, ...): zero to rounding at a trim.
    """

    vehicle: str
    model: ModelOptions
    position: tuple[float, ...]
    attitude: tuple[float, ...]
    rotor_speed: tuple[float, ...]
    tilt: tuple[float, ...]
    wrench: tuple[float, ...]
    x: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    residual: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: SI units, angles also in degrees (keys ending in ``_deg``)."""
        return {"vehicle": self.vehicle, "position_m": list(self.position),
                "attitude_deg": [math.degrees(a) for a in self.attitude],
                "rotor_speed_rad_s": list(self.rotor_speed), "tilt_rad": list(self.tilt),
                "tilt_deg": [math.degrees(a) for a in self.tilt],
                "wrench_body": dict(zip(L.WRENCH_NAMES, self.wrench)),
                "state": dict(zip(L.STATE_NAMES, self.x.tolist())),
                "command": dict(zip(L.COMMAND_NAMES, self.u.tolist())),
                "residual": self.residual}


def speed_limit(vehicle: VehicleParams, model: ModelOptions) -> float:
    """The highest rotor speed the vehicle can hold, rad/s: ``rotor_speed_max``, and with
    ``rotor_model = "dc_motor"`` also the motor's steady speed at ``voltage_max`` (paper 1
    eq. 13 at rest: ``b V = beta0 + beta1 n + beta2 n^2``)."""
    nmax = vehicle.rotor_speed_max
    m = vehicle.motor
    if model.rotor_model == "dc_motor" and m is not None:
        c = m.b * m.voltage_max - m.beta0
        if c <= 0.0:
            return 0.0
        n = (c / m.beta1 if m.beta2 == 0.0 else
             (-m.beta1 + math.sqrt(m.beta1 ** 2 + 4.0 * m.beta2 * c)) / (2.0 * m.beta2))
        nmax = min(nmax, n)
    return nmax


def _pose_text(attitude: tuple[float, ...]) -> str:
    return "roll {:g}, pitch {:g}, yaw {:g} deg".format(
        *(round(math.degrees(a), 6) for a in attitude))


def _rotor_constraints(Nt: np.ndarray, t: float) -> np.ndarray:
    # per rotor, on N / nmax^2: inside the unit disc and the cone |N_l| <= tan(tilt_max) N_v
    nl, nv = Nt[0::2], Nt[1::2]
    return np.concatenate([1.0 - nl * nl - nv * nv, t * nv - nl, t * nv + nl])


def _feasible(Nt: np.ndarray, t: float) -> bool:
    return bool(np.all(_rotor_constraints(Nt, t) >= -_FEASIBLE_TOL))


def _max_thrust(A: np.ndarray, direction: np.ndarray, t: float) -> tuple[float, np.ndarray]:
    """The largest ``s`` with ``A N = s direction`` for ``N / nmax^2`` within the limits
    (``A`` scaled by ``nmax^2``), and that ``N / nmax^2``."""
    n = A.shape[1]
    x0 = np.concatenate([np.zeros(n), [0.0]])
    cons = [{"type": "eq", "fun": lambda v: A @ v[:n] - v[n] * direction},
            {"type": "ineq", "fun": lambda v: _rotor_constraints(v[:n], t)}]
    r = scipy.optimize.minimize(lambda v: -v[n], x0, method="SLSQP", constraints=cons,
                                options={"maxiter": 500, "ftol": 1e-12})
    return float(r.x[n]), r.x[:n]


def _tilt_feasible(A: np.ndarray, w: np.ndarray, t: float) -> bool:
    # is there any N in the cones (speed unlimited) with A N = w? A linear program
    n = A.shape[1]
    rows = []
    for i in range(n // 2):
        for sign in (1.0, -1.0):
            r = np.zeros(n)
            r[2 * i], r[2 * i + 1] = sign, -t
            rows.append(r)
    res = scipy.optimize.linprog(np.zeros(n), A_ub=np.array(rows), b_ub=np.zeros(len(rows)),
                                 A_eq=A, b_eq=w, bounds=[(None, None)] * n, method="highs")
    return bool(res.status == 0)


def _tilt_needed(A: np.ndarray, w: np.ndarray, amax: float) -> float | None:
    """The smallest tilt limit (rad) under which some rotor setting gives ``w``, or ``None``
    when none below 90 deg does."""
    hi = math.radians(89.99)
    if not _tilt_feasible(A, w, math.tan(hi)):
        return None
    lo = amax
    while hi - lo > 1e-5:
        mid = 0.5 * (lo + hi)
        if _tilt_feasible(A, w, math.tan(mid)):
            hi = mid
        else:
            lo = mid
    return hi


def _tilt_rotor_N(P: np.ndarray, w: np.ndarray, weight: float, nmax: float, amax: float,
                  attitude: tuple[float, ...]) -> np.ndarray:
    """``N`` (8, rad^2/s^2) of a tilt-rotor that gives body wrench ``w`` within the limits,
    or the ``ConfigError`` that says why none does."""
    scale = nmax * nmax
    t = math.tan(amax)
    A = wrench_matrix(P) * scale                      # acting on N / nmax^2
    N0 = allocation_pinv(P) @ w / scale
    if _feasible(N0, t):
        return N0 * scale
    Z = scipy.linalg.null_space(A)
    cons = [{"type": "ineq", "fun": lambda z: _rotor_constraints(N0 + Z @ z, t)}]
    r = scipy.optimize.minimize(lambda z: float(z @ z), np.zeros(Z.shape[1]), method="SLSQP",
                                constraints=cons, options={"maxiter": 500, "ftol": 1e-14})
    N = N0 + Z @ r.x
    if _feasible(N, t) and np.allclose(A @ N, w, rtol=0.0, atol=1e-9 * weight):
        return N * scale
    pose = _pose_text(attitude)
    if not _tilt_feasible(A, w, t):
        need = _tilt_needed(A, w, amax)
        if need is None:
            raise ConfigError(SOURCE, "attitude", f"no tilt below 90 deg holds the vehicle "
                              f"at {pose}: its rotors cannot point the thrust that way")
        raise ConfigError(SOURCE, "attitude", f"needs the rotors to tilt "
                          f"{math.degrees(need):.1f} deg to hold {pose}, beyond tilt_max "
                          f"({math.degrees(amax):g} deg)")
    s, Ns = _max_thrust(A, w / weight, t)
    if s >= weight * (1.0 - 1e-9) and _feasible(Ns, t):
        return Ns * (weight / s) * scale          # a cone is kept by scaling, a disc too
    raise ConfigError(SOURCE, "attitude", f"needs {weight - s:.3g} N more thrust than the "
                      f"rotors can give at this attitude ({pose}: at most {s:.4g} N against "
                      f"the weight of {weight:.4g} N at {nmax:.4g} rad/s)")


def _conventional_N(P: np.ndarray, w: np.ndarray, weight: float, nmax: float,
                    attitude: tuple[float, ...]) -> np.ndarray:
    """``N`` (8; the tilted components zero) of a quadrotor whose rotors do not tilt."""
    side = math.hypot(w[0], w[1])
    if side > 1e-9 * weight:
        raise ConfigError(SOURCE, "attitude", f"a vehicle whose rotors do not tilt hovers "
                          f"only level (roll and pitch 0): {_pose_text(attitude)} needs a "
                          f"sideways body force of {side:.3g} N that its rotors cannot give")
    nv = mixer_inverse(P) @ np.array([-w[2], w[3], w[4], w[5]])
    peak = float(np.max(nv))
    if peak > nmax * nmax * (1.0 + _FEASIBLE_TOL):
        thrust = -w[2]
        can = thrust * nmax * nmax / peak
        raise ConfigError(SOURCE, "attitude", f"needs {thrust - can:.3g} N more thrust than "
                          f"the rotors can give at this attitude ({_pose_text(attitude)}: at "
                          f"most {can:.4g} N against the weight of {weight:.4g} N at "
                          f"{nmax:.4g} rad/s)")
    N = np.zeros(2 * L.NROTORS)
    N[1::2] = np.maximum(nv, 0.0)
    return N


def rest_state(position: tuple[float, ...], attitude: tuple[float, ...],
               u: np.ndarray) -> np.ndarray:
    """The plant state (``layout.STATE``) at rest at a pose with the actuator slots at the
    command ``u`` (rotor speeds, tilts; tilt rates zero)."""
    x = np.zeros(L.NX)
    x[L.PX:L.PX + 3] = position
    x[L.QW:L.QZ + 1] = euler_to_quat(*attitude)
    x[L.ROTOR0:L.ROTOR0 + L.NROTORS] = u[:L.NROTORS]
    x[L.TILT0:L.TILT0 + L.NROTORS] = u[L.NROTORS:]
    return x


def _rest_residual(v: np.ndarray, x: np.ndarray, P: np.ndarray, tilting: bool) -> np.ndarray:
    # the velocity and rate derivatives of the plant at rest with actuators v
    u = np.zeros(L.NU)
    u[:L.NROTORS] = v[:L.NROTORS]
    if tilting:
        u[L.NROTORS:] = v[L.NROTORS:]
    xx = x.copy()
    xx[L.ROTOR0:L.ROTOR0 + L.NROTORS] = u[:L.NROTORS]
    xx[L.TILT0:L.TILT0 + L.NROTORS] = u[L.NROTORS:]
    dx = np.empty(L.NX)
    derivative(xx, u, P, dx)
    return np.concatenate([dx[L.VX:L.VX + 3], dx[L.WX:L.WX + 3]])


def _polish(v: np.ndarray, x: np.ndarray, P: np.ndarray, tilting: bool, nmax: float,
            amax: float) -> np.ndarray:
    """Gauss-Newton on the compiled plant's derivative (least-norm steps), within limits."""
    lo = np.concatenate([np.zeros(L.NROTORS), np.full(L.NROTORS, -amax)])[:v.size]
    hi = np.concatenate([np.full(L.NROTORS, nmax), np.full(L.NROTORS, amax)])[:v.size]
    best, best_r = v, np.max(np.abs(_rest_residual(v, x, P, tilting)))
    h = np.where(np.arange(v.size) < L.NROTORS, 1e-6 * max(nmax, 1.0), 1e-6)
    for _ in range(4):
        r0 = _rest_residual(best, x, P, tilting)
        J = np.empty((r0.size, v.size))
        for j in range(v.size):
            e = np.zeros(v.size)
            e[j] = h[j]
            J[:, j] = (_rest_residual(best + e, x, P, tilting)
                       - _rest_residual(best - e, x, P, tilting)) / (2.0 * h[j])
        cand = np.clip(best - np.linalg.lstsq(J, r0, rcond=None)[0], lo, hi)
        r = np.max(np.abs(_rest_residual(cand, x, P, tilting)))
        if not r < best_r:
            break
        best, best_r = cand, r
    return best


def trim(vehicle: VehicleParams, model: ModelOptions | None = None,
         position: Any = (0.0, 0.0, 0.0), attitude: Any = (0.0, 0.0, 0.0)) -> OperatingPoint:
    """The rotor speeds and tilts that hold ``vehicle`` at rest at a pose.

    Args:
        vehicle: the vehicle (``load_preset("paper2")``).
        model: the plant's options (default ``ModelOptions()``); at rest only the actuator
            models matter (a DC motor lowers the speed limit to its steady speed at
            ``voltage_max``).
        position: m, world NED (the plant does not depend on it; it is the state's).
        attitude: Euler ZYX ``(phi, theta, psi)``, rad.

    Returns the :class:`OperatingPoint`. A tilt-rotor takes the allocation's least-norm
    answer when it is within the limits, else the nearest answer within them; a quadrotor
    whose rotors do not tilt holds only level attitudes. A pose no setting within the
    limits can hold raises ``ConfigError`` (source ``trim``, key ``attitude``) with one line
    naming the limit and by how much it is missed, e.g. ``needs 9.3 N more thrust than the
    rotors can give at this attitude (...)``.
    """
    V.instance(SOURCE, "vehicle", vehicle, VehicleParams, "a VehicleParams")
    model = ModelOptions() if model is None else V.instance(
        SOURCE, "model", model, ModelOptions, "a ModelOptions")
    position = V.vector(SOURCE, "position", position, 3)
    attitude = V.vector(SOURCE, "attitude", attitude, 3)
    P = pack(vehicle, model)
    weight = vehicle.mass * vehicle.g
    w = hover_wrench(P, *attitude)
    if w[2] >= -1e-12 * weight:
        raise ConfigError(SOURCE, "attitude", f"at {_pose_text(attitude)} the vehicle is on "
                          "its side or upside down: its rotors cannot hold it up")
    nmax = speed_limit(vehicle, model)
    tilting = vehicle.tilt_max > 0.0
    if tilting:
        N = _tilt_rotor_N(P, w, weight, nmax, vehicle.tilt_max, attitude)
    else:
        N = _conventional_N(P, w, weight, nmax, attitude)
    nl, nv = N[0::2], N[1::2]
    n = np.minimum(np.sqrt(np.sqrt(nl * nl + nv * nv)), nmax)
    alpha = np.clip(np.arctan2(nl, nv), -vehicle.tilt_max, vehicle.tilt_max)
    x = rest_state(position, attitude, np.zeros(L.NU))
    v = _polish(np.concatenate([n, alpha]) if tilting else n, x, P, tilting, nmax,
                vehicle.tilt_max)
    u = np.zeros(L.NU)
    u[:v.size] = v
    x = rest_state(position, attitude, u)
    dx = np.empty(L.NX)
    derivative(x, u, P, dx)
    wrench = np.empty(6)
    body_wrench(x, u, P, np.zeros(3), wrench)
    x.setflags(write=False)
    u.setflags(write=False)
    return OperatingPoint(vehicle=vehicle.name, model=model, position=position,
                          attitude=attitude, rotor_speed=tuple(u[:L.NROTORS].tolist()),
                          tilt=tuple(u[L.NROTORS:].tolist()), wrench=tuple(wrench.tolist()),
                          x=x, u=u, residual=float(np.max(np.abs(dx))))
