"""The environments' one implementation, without Gymnasium: a fleet of ``n`` independent
episodes flown together by the batch kernel (``sim.external.Stepper``, the external
controller's path), one control period per :meth:`Fleet.step`.

The single environment is a fleet of one and the vector environment a fleet of ``n``, so
both compute every transition with the same code; a vehicle's arithmetic in the kernel does
not depend on the other lanes of its group, so sub-environment ``i`` of a vector env follows
the same trajectory as a single env seeded alike.

Frames and units (``docs/envs.md``): world NED, body FRD, SI units; quaternions
``[w, x, y, z]`` body to world.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from functools import lru_cache
from typing import Any, Mapping

import numpy as np

from .. import layout as L
from ..control.external import External
from ..params import derive
from ..references import helix as H
from ..references.base import REFERENCES
from ..rotations import rotation_matrices
from ..scenarios.objects import Initial, Scenario
from ..scenarios.scenario import load_scenario
from ..sim.batch import perturbed_params
from ..sim.external import Actuators, Stepper, Wrench, command_rows
from ..sim.results import _STATUS_CODES, reference_at
from ..sim.simulate import make_limits

VEHICLES = {"quad": "smc-waypoint", "tilt": "tilt-stabilize"}
"""The shipped scenario whose vehicle and plant model each vehicle kind flies: paper 1's
conventional quadrotor, paper 2's tilt-rotor."""
TASKS = ("hover", "waypoint", "track")
ACTIONS = {"quad": ("actuators", "wrench", "rates"), "tilt": ("actuators", "wrench")}
"""Action levels of each vehicle kind (``docs/envs.md``)."""
DEFAULT_ACTION = {"quad": "rates", "tilt": "wrench"}
EPISODE_SECONDS = {"hover": 5.0, "waypoint": 8.0, "track": 10.0}
CENTRE = np.array([0.0, 0.0, -5.0])
"""m, world NED: the middle of the arena (5 m above the ground plane ``z = 0``)."""
STATUS_LABELS = {code: s.label for code, s in _STATUS_CODES.items()}
"""Kernel status code -> label (``"ok"``, ``"crashed"``, ``"flip"``, ``"diverged"``: left
the arena, ``"nonfinite"``)."""


@dataclass(frozen=True)
class Reward:
    """Weights of the per-step reward (SI units, not the scaled observation):

    ``r = alive - position |p - p_ref| - velocity |v - v_ref| - tilt (1 - R33)
    - rate |omega| - action mean(a^2)``, and ``r = -crash`` on the step that terminates
    (crash, flip, leaving the arena, non-finite state). ``R33`` is the cosine of the angle
    between body z and world z; ``omega`` the body rates (rad/s); ``a`` the normalised
    action."""

    alive: float = 1.0
    position: float = 1.0      # per m
    velocity: float = 0.1      # per m/s
    tilt: float = 0.5          # per unit of 1 - cos(tilt)
    rate: float = 0.05         # per rad/s
    action: float = 0.05       # per unit of mean(a^2)
    crash: float = 100.0       # once, at termination


@dataclass(frozen=True)
class Scaling:
    """Divisors of the observation's dimensional parts: position error (m), velocities
    (m/s), body rates (rad/s)."""

    position: float = 2.0
    velocity: float = 2.0
    rate: float = 5.0


@dataclass(frozen=True)
class Randomization:
    """Domain randomisation of the plant at each reset: relative spreads ``s`` (``0 <= s <
    1``) of ``rotorlab.perturbed_params`` (each quantity scaled by ``1 + s u``, ``u``
    uniform in [-1, 1]). The allocation and the action scaling keep the nominal vehicle's
    values. Wind and other disturbances are not randomised: there is no Monte Carlo
    machinery for them yet."""

    mass: float = 0.0
    inertia: float = 0.0
    arm_length: float = 0.0
    k_f: float = 0.0
    k_m: float = 0.0

    @property
    def any(self) -> bool:
        return any(v != 0.0 for v in asdict(self).values())


def _dataclass_of(cls: type, value: Any, what: str) -> Any:
    """``value`` as a ``cls``: an instance, a mapping of its fields, or ``None`` (default)."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(value) - names)
        if unknown:
            raise ValueError(f"{what}: unknown key(s) {unknown}; known: {sorted(names)}")
        return cls(**{k: float(v) for k, v in value.items()})
    raise ValueError(f"{what} must be a {cls.__name__} or a dict, got {type(value).__name__}")


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an environment (the keywords of ``gymnasium.make``).

    Attributes:
        vehicle: ``"quad"`` (conventional quadrotor) or ``"tilt"`` (tilt-rotor).
        task: ``"hover"``, ``"waypoint"`` or ``"track"``.
        action: the action level (``ACTIONS``; default ``DEFAULT_ACTION``).
        control_rate: actions per second, Hz; the plant steps at 1 kHz (RK4).
        episode_seconds: time limit (truncation), s (default ``EPISODE_SECONDS``).
        reward, scaling, randomize: see those classes (or dicts of their fields).
        arena_radius: leaving the sphere of this radius (m) around ``CENTRE`` terminates.
        ground_z: world NED z of the ground plane (m); below it is a crash.
        flip_deg: tilt of body z from world z that counts as a flip, deg.
        max_speed: a faster vehicle has left the arena too, m/s.
        rate_max: body rates (rad/s) that a rates action of +-1 asks for (roll, pitch,
            yaw).
        rate_gain: the rate loop's proportional gains (1/s).
        parallel: advance the fleet on all threads (``None``: by the amount of work).
    """

    vehicle: str = "quad"
    task: str = "hover"
    action: str | None = None
    control_rate: float = 100.0
    episode_seconds: float | None = None
    reward: Any = None
    scaling: Any = None
    randomize: Any = None
    arena_radius: float = 12.0
    ground_z: float = 0.0
    flip_deg: float = 90.0
    max_speed: float = 20.0
    rate_max: tuple[float, float, float] = (6.0, 6.0, 3.0)
    rate_gain: tuple[float, float, float] = (20.0, 20.0, 10.0)
    parallel: bool | None = None

    def __post_init__(self) -> None:
        if self.vehicle not in VEHICLES:
            raise ValueError(f"vehicle must be one of {sorted(VEHICLES)}, got {self.vehicle!r}")
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {list(TASKS)}, got {self.task!r}")
        action = self.action if self.action is not None else DEFAULT_ACTION[self.vehicle]
        if action not in ACTIONS[self.vehicle]:
            raise ValueError(f"action for vehicle {self.vehicle!r} must be one of "
                             f"{list(ACTIONS[self.vehicle])}, got {action!r}")
        object.__setattr__(self, "action", action)
        if self.episode_seconds is None:
            object.__setattr__(self, "episode_seconds", EPISODE_SECONDS[self.task])
        object.__setattr__(self, "reward", _dataclass_of(Reward, self.reward, "reward"))
        object.__setattr__(self, "scaling", _dataclass_of(Scaling, self.scaling, "scaling"))
        object.__setattr__(self, "randomize", _dataclass_of(Randomization, self.randomize,
                                                            "randomize"))
        for name in ("control_rate", "episode_seconds", "arena_radius", "max_speed",
                     "flip_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")


    @property
    def env_id(self) -> str:
        """The registered id of this vehicle and task (``rotorlab/QuadHover-v0``)."""
        return f"rotorlab/{self.vehicle.capitalize()}{self.task.capitalize()}-v0"

    @property
    def name(self) -> str:
        """The id and the action level, as error messages name the environment."""
        return f"{self.env_id} (action={self.action})"


@lru_cache(maxsize=None)
def _scenario(vehicle: str) -> Scenario:
    return load_scenario(VEHICLES[vehicle])


class Fleet:
    """``n`` episodes of one :class:`EnvConfig`, stepped together.

    Observation (``obs_dim`` float64 values, in this order; ``docs/envs.md``):
    position error ``(p - p_ref) / scaling.position`` (world NED), velocity error
    ``(v - v_ref) / scaling.velocity`` (world NED), reference velocity
    ``v_ref / scaling.velocity`` (world NED; zero for hover and waypoint), the rotation
    matrix body to world row by row (9), body rates ``omega / scaling.rate`` (body FRD),
    rotor speeds ``n / rotor_speed_max`` (4), and for the tilt-rotor tilts
    ``alpha / tilt_max`` (4).
    """

    def __init__(self, config: EnvConfig, n: int) -> None:
        self.config = c = config
        self.n = n
        sc = _scenario(c.vehicle)
        self.scenario = sc
        v = sc.vehicle
        self.P0 = sc.params
        self._spreads = asdict(c.randomize) if c.randomize.any else {}
        self.C0 = External().pack(self.P0)
        self.tilting = c.vehicle == "tilt"
        self.mg = v.mass * v.g
        self.n_hover = v.hover_rotor_speed
        self.n_max = v.rotor_speed_max
        self.tilt_max = v.tilt_max
        self.inertia = np.array([v.ixx, v.iyy, v.izz])
        # moment of a normalised wrench action of 1: half the weight at the arm (roll,
        # pitch), its drag-torque counterpart (yaw)
        self.moment_scale = 0.5 * self.mg * np.array([v.arm_length, v.arm_length,
                                                      v.k_m / v.k_f])
        self.rate_max = np.asarray(c.rate_max, dtype=np.float64)
        self.rate_gain = np.asarray(c.rate_gain, dtype=np.float64)
        self.dt = sc.dt
        every = 1.0 / (c.control_rate * sc.dt)
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise ValueError(f"control_rate must divide the plant's {1 / sc.dt:g} Hz, got "
                             f"{c.control_rate!r} Hz")
        self.ctrl_every = int(round(every))
        self.control_dt = self.ctrl_every * self.dt
        self.max_steps = int(round(c.episode_seconds / self.control_dt))
        self.action_dim = {"actuators": 8 if self.tilting else 4,
                           "wrench": 6 if self.tilting else 4, "rates": 4}[c.action]
        self.obs_dim = 25 + (4 if self.tilting else 0)
        self.ref_kind = REFERENCES.code("helix") if c.task == "track" else -1
        # the kernel's own reference: a setpoint at the arena's centre, so that its
        # position error limit is the arena and its checks fail a vehicle that leaves it
        Rk = np.zeros(L.NRP)
        Rk[L.RP_POS0:L.RP_POS0 + 3] = CENTRE
        self._Rk = Rk[None]
        self._D = np.zeros((1, L.NDP))
        limits = make_limits(math.cos(math.radians(c.flip_deg)), False, 10**15,
                             max_position_error=c.arena_radius, max_speed=c.max_speed,
                             ground_z=c.ground_z)
        X = np.tile(self._initial_state(CENTRE, np.zeros(3), np.zeros(3), np.zeros(3)),
                    (n, 1))
        self.stepper = Stepper(X, np.tile(self.P0, (n, 1)), np.tile(self.C0, (n, 1)),
                               np.tile(Rk, (n, 1)), np.zeros((n, L.NDP)),
                               REFERENCES.code("setpoint"), self.dt, self.ctrl_every, limits,
                               parallel=c.parallel)
        self.k = 0                                   # the kernel's plant step
        self.steps = np.zeros(n, dtype=np.int64)     # control steps of each episode
        self.task_R = np.zeros((n, L.NRP))           # each episode's reference / target
        self.x = X.copy()                            # each vehicle's state after the step

    # --- resets ---------------------------------------------------------------------------

    def _initial_state(self, p: np.ndarray, v: np.ndarray, euler: np.ndarray,
                       omega: np.ndarray) -> np.ndarray:
        """The state (``layout.STATE``) at position ``p`` (m), velocity ``v`` (m/s), Euler
        ZYX angles ``euler`` (rad), body rates ``omega`` (rad/s), rotors at hover speed."""
        return Initial(position=tuple(p), velocity=tuple(v), attitude=tuple(euler),
                       body_rates=tuple(omega)).state(self.scenario.vehicle)

    def _draw(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One episode's initial state, plant parameters and reference vector (the target
        position, or the helix), drawn from ``rng`` in a fixed order (``docs/envs.md``)."""
        P = (derive(perturbed_params(self.scenario, 1, rng, **self._spreads))[0]
             if self._spreads else self.P0)
        R = np.zeros(L.NRP)
        zero = np.zeros(3)
        task = self.config.task
        if task == "hover":
            u = rng.uniform(-1.0, 1.0, 15)
            target = CENTRE + u[0:3]
            euler = np.array([0.5 * u[9], 0.5 * u[10], math.pi * u[11]])
            x = self._initial_state(target + u[3:6], u[6:9], euler, u[12:15])
        elif task == "waypoint":
            u = rng.uniform(-1.0, 1.0, 5)
            p0 = CENTRE + u[0:3]
            d = rng.normal(size=3)
            target = p0 + (2.5 + 1.5 * u[4]) * d / np.linalg.norm(d)
            x = self._initial_state(p0, zero, np.array([0.0, 0.0, math.pi * u[3]]), zero)
        else:
            u = rng.uniform(-1.0, 1.0, 6)
            target = CENTRE + u[0:3]
            R[H.RP_RADIUS] = 1.5 + 0.5 * u[3]
            R[H.RP_RATE] = (0.4 + 0.4 * abs(u[4])) * (1.0 if u[4] >= 0.0 else -1.0)
            R[H.RP_CLIMB] = 0.2 * u[5]
            x = self._initial_state(target, zero, zero, zero)
        R[L.RP_POS0:L.RP_POS0 + 3] = target
        return x, P, R

    def reset(self, index: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start new episodes for fleet members ``index``, member ``index[j]`` drawing from
        ``rngs[j]``."""
        index = np.asarray(index, dtype=np.int64)
        if not len(index):
            return
        draws = [self._draw(rng) for rng in rngs]
        X = np.array([d[0] for d in draws])
        P = np.array([d[1] for d in draws])
        m = len(index)
        self.stepper.refill(index, X, P, np.tile(self.C0, (m, 1)), np.tile(self._Rk, (m, 1)),
                            np.tile(self._D, (m, 1)))
        self.task_R[index] = [d[2] for d in draws]
        self.steps[index] = 0
        self.x[index] = X

    # --- what a step sees -----------------------------------------------------------------

    def reference(self, index: np.ndarray | slice = slice(None)
                  ) -> tuple[np.ndarray, np.ndarray]:
        """``(m, 3)`` reference positions (m) and velocities (m/s), world NED, of episodes
        ``index`` (default all), each at its own time."""
        R = self.task_R[index]
        if self.ref_kind < 0:
            return R[:, L.RP_POS0:L.RP_POS0 + 3], np.zeros((len(R), 3))
        r = reference_at(self.ref_kind, R, self.steps[index] * self.control_dt)
        return r[:, L.R_POS0:L.R_POS0 + 3], r[:, L.R_VEL0:L.R_VEL0 + 3]

    def observe(self, index: np.ndarray | slice = slice(None)
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(m, obs_dim)`` observations of episodes ``index`` (default all; see the class
        docstring), and their position and velocity errors (m, m/s) that the reward uses. A
        non-finite state (a vehicle that failed as ``nonfinite``) is observed with its
        non-finite values as 0."""
        x = self.x[index]
        if not np.isfinite(x).all():
            x = np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0)
        s = self.config.scaling
        p_ref, v_ref = self.reference(index)
        e_p = x[:, L.PX:L.PX + 3] - p_ref
        e_v = x[:, L.VX:L.VX + 3] - v_ref
        m = len(x)
        obs = np.empty((m, self.obs_dim))
        obs[:, 0:3] = e_p / s.position
        obs[:, 3:6] = e_v / s.velocity
        obs[:, 6:9] = v_ref / s.velocity
        rotation_matrices(x[:, L.QW:L.QZ + 1], out=obs[:, 9:18].reshape(m, 3, 3))
        obs[:, 18:21] = x[:, L.WX:L.WX + 3] / s.rate
        obs[:, 21:25] = x[:, L.ROTOR0:L.ROTOR0 + L.NROTORS] / self.n_max
        if self.tilting:
            obs[:, 25:29] = x[:, L.TILT0:L.TILT0 + L.NROTORS] / self.tilt_max
        return obs, e_p, e_v

    # --- actions --------------------------------------------------------------------------

    def check_action(self, a: Any, lead: tuple[int, ...]) -> np.ndarray:
        """``a`` as a float64 ``(n, action_dim)`` array, or a ``ValueError`` naming the
        environment, the expected shape and, in a fleet, the members whose action is bad
        (``lead``: ``()`` for a single env, ``(n,)`` for a vector env)."""
        shape = lead + (self.action_dim,)
        where = f"{self.config.name}: the action"
        try:
            b = np.asarray(a)
        except (TypeError, ValueError):
            b = np.empty(0, dtype=object)
        if b.dtype.kind not in "iuf":
            raise ValueError(f"{where} must be real numbers of shape {shape} in [-1, 1], got "
                             f"{type(a).__name__} of {b.dtype}")
        if b.shape != shape:
            raise ValueError(f"{where} must have shape {shape}, got {b.shape}")
        b = b.astype(np.float64).reshape(self.n, self.action_dim)
        finite = np.isfinite(b).all(axis=1)
        inside = (np.abs(b) <= 1.0).all(axis=1)
        for bad, what in ((~finite, "is not finite (NaN or inf)"),
                          (~inside, "lies outside [-1, 1]")):
            if bad.any():
                rows = np.flatnonzero(bad)
                who = f" of sub-environment(s) {rows[:10].tolist()}" if lead else ""
                raise ValueError(f"{where}{who} {what}; expected shape {shape} in [-1, 1]; "
                                 "no environment was stepped")
        return b

    def _rotor_speeds(self, a: np.ndarray) -> np.ndarray:
        """Rotor speed commands (rad/s) of normalised ones: -1 stopped, 0 hover, +1 the
        limit, linear between."""
        n_h = self.n_hover
        return np.where(a < 0.0, n_h * (1.0 + a), n_h + a * (self.n_max - n_h))

    def command(self, a: np.ndarray) -> Actuators | Wrench:
        """The command that the normalised actions ``a`` ``(n, action_dim)`` ask for."""
        level, n = self.config.action, self.n
        if level == "actuators":
            tilt = a[:, 4:8] * self.tilt_max if self.tilting else None
            return Actuators(rotor_speed=self._rotor_speeds(a[:, 0:4]), tilt=tilt)
        force = np.zeros((n, 3))
        if level == "wrench" and self.tilting:
            force[:, 0:2] = self.mg * a[:, 0:2]
            force[:, 2] = -self.mg * (1.0 + a[:, 2])
            return Wrench(force=force, moment=self.moment_scale * a[:, 3:6])
        force[:, 2] = -self.mg * (1.0 + a[:, 0])
        if level == "wrench":
            return Wrench(force=force, moment=self.moment_scale * a[:, 1:4])
        # rates: a proportional rate loop at the control rate, with gyroscopic
        # compensation: M = J K (omega_d - omega) + omega x J omega (nominal J)
        omega = self._omega()
        J = self.inertia
        moment = J * self.rate_gain * (a[:, 1:4] * self.rate_max - omega)
        p, q, r = omega.T
        moment[:, 0] += (J[2] - J[1]) * q * r        # omega x J omega, J diagonal
        moment[:, 1] += (J[0] - J[2]) * r * p
        moment[:, 2] += (J[1] - J[0]) * p * q
        return Wrench(force=force, moment=moment)

    # --- the step -------------------------------------------------------------------------

    def step(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                           np.ndarray]:
        """Fly every member one control period under the checked actions ``a``; returns
        ``(obs, reward, terminated, truncated, status)`` (``status``: kernel codes,
        ``STATUS_LABELS``; non-zero only where terminated)."""
        st = self.stepper
        st.command(command_rows(self.command(a), self.n, False))
        k1 = self.k + self.ctrl_every
        st.advance(self.k, k1, False)
        self.k = k1
        self.steps += 1
        live = st.live()
        x = st.ga.region("state")
        x[~live] = st.X[~live]        # a retired vehicle's state is its failing one
        self.x = x
        obs, e_p, e_v = self.observe()
        w = self.config.reward
        R = obs[:, 9:18]
        om = self._omega()
        reward = (w.alive - w.position * np.sqrt(np.einsum("ij,ij->i", e_p, e_p))
                  - w.velocity * np.sqrt(np.einsum("ij,ij->i", e_v, e_v))
                  - w.tilt * (1.0 - R[:, 8]) - w.rate * np.sqrt(np.einsum("ij,ij->i", om, om))
                  - w.action * np.einsum("ij,ij->i", a, a) / self.action_dim)
        terminated = ~live
        reward[terminated] = -w.crash
        truncated = (self.steps >= self.max_steps) & live
        status = np.where(terminated, st.status, 0)
        return obs, reward, terminated, truncated, status

    def _omega(self) -> np.ndarray:
        """``(n, 3)`` body rates (rad/s), a non-finite value as 0."""
        om = self.x[:, L.WX:L.WX + 3]
        return om if np.isfinite(om).all() else np.nan_to_num(om, nan=0.0, posinf=0.0,
                                                                neginf=0.0)
