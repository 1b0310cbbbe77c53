"""What a run is made of, as validated, frozen objects: the :class:`Scenario` and its parts
(:class:`Initial`, :class:`Limits`, :class:`Metrics`, :class:`Output`).

A scenario file resolves into exactly these objects (``scenario.resolve``), and
``rotorlab.simulate(vehicle, controller, reference, ...)`` builds the same ones from
Python: there is one path into a run. Each object checks itself in ``__post_init__`` and
raises a one-line ``ConfigError`` naming the class (or, from a file, the file) and the key.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import layout as L
from ..control.base import ControllerSpec, set_allocation
from ..control.constrained import Allocation
from ..control.base import spec_of as controller_spec
from ..disturbances.base import pack_disturbances
from ..errors import ConfigError
from ..params import ModelOptions, VehicleParams, pack
from ..references.base import ReferenceSpec
from ..references.base import spec_of as reference_spec
from ..sensors import Sensors
from ..validation import choice, is_number, real, vector


@dataclass(frozen=True)
class Initial:
    """The initial state.

    Attributes:
        position: m, world NED.  velocity: m/s, world NED.
        attitude: Euler ZYX ``[phi, theta, psi]``, rad (``attitude_deg`` in files).
        body_rates: ``[p, q, r]``, rad/s, body FRD.
        rotor_speed: rad/s for every rotor, or ``"hover"``: the speed at which four vertical
            rotors carry the weight.
        tilt: tilt of each rotor, rad (``tilt_deg`` in files).
    """

    position: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m"})
    velocity: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"unit": "m/s"})
    attitude: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata={"deg": True})
    body_rates: tuple[float, ...] = field(default=(0.0, 0.0, 0.0),
                                          metadata={"unit": "rad/s"})
    rotor_speed: float | str = field(default="hover", metadata={"unit": "rad/s"})
    tilt: tuple[float, ...] = field(default=(0.0,) * L.NROTORS, metadata={"deg": True})

    def __post_init__(self) -> None:
        n = "Initial"
        for k in ("position", "velocity", "attitude", "body_rates"):
            object.__setattr__(self, k, vector(n, k, getattr(self, k), 3))
        object.__setattr__(self, "tilt", vector(n, "tilt", self.tilt, L.NROTORS))
        if isinstance(self.rotor_speed, str):
            choice(n, "rotor_speed", self.rotor_speed, ("hover",))
        else:
            object.__setattr__(self, "rotor_speed", real(n, "rotor_speed",
                                                               self.rotor_speed,
                                                               nonneg=True))

    def state(self, vehicle: VehicleParams) -> np.ndarray:
        """The state vector (``layout.STATE``) of ``vehicle`` starting here."""
        from ..frames import euler_to_quat

        x = np.zeros(L.NX)
        x[L.PX:L.PX + 3] = self.position
        x[L.VX:L.VX + 3] = self.velocity
        x[L.QW:L.QZ + 1] = euler_to_quat(*self.attitude)
        x[L.WX:L.WX + 3] = self.body_rates
        if self.rotor_speed == "hover":
            x[L.ROTOR0:L.ROTOR0 + L.NROTORS] = vehicle.hover_rotor_speed
        else:
            if float(self.rotor_speed) > vehicle.rotor_speed_max:
                raise ConfigError("Initial", "rotor_speed", "above the vehicle's "
                                  f"rotor_speed_max ({vehicle.rotor_speed_max:g} rad/s)")
            x[L.ROTOR0:L.ROTOR0 + L.NROTORS] = float(self.rotor_speed)
        if np.any(np.abs(self.tilt) > vehicle.tilt_max + 1e-12):
            raise ConfigError("Initial", "tilt", "beyond the vehicle's tilt_max "
                              f"({math.degrees(vehicle.tilt_max):g} deg)")
        x[L.TILT0:L.TILT0 + L.NROTORS] = self.tilt
        return x


@dataclass(frozen=True)
class Limits:
    """When a run fails.

    Attributes:
        flip: largest tilt of body z from world z before the run fails, rad (``flip_deg``).
        rotor_saturation: ``"clip"`` (a rotor command above the limit is clipped) or
            ``"fail"`` (it ends the run with status ``rotor_overspeed``).
        max_position_error_m: largest distance from the reference's position before the run
            fails with status ``diverged``, m (``inf``: no limit). Default (``None``):
            ``Scenario.max_position_error``, ``max(50 m, 10 x (the distance from the initial
            position to the reference's base position + the reference's radius, if it has
            one))``: generous enough for any run that tracks, small enough that a lost
            vehicle is caught within seconds rather than reported ``ok`` kilometres away.
        max_speed_m_s: largest speed before the run fails with status ``diverged``, m/s
            (``inf``: no limit; default ``None``: ``DEFAULT_MAX_SPEED``, 100 m/s, beyond any
            multirotor's flight envelope).
        ground_z_m: the ground plane, world NED z, m: a vehicle with ``z > ground_z_m`` is
            below it and the run ends with status ``crashed`` (default ``None``: no ground;
            the papers' scenarios fly without one).
    """

    flip: float = field(default=math.radians(120.0), metadata={"deg": True})
    rotor_saturation: str = field(default="clip", metadata={"doc": "clip or fail"})
    max_position_error_m: float | None = field(
        default=None, metadata={"unit": "m", "allow_inf": True,
                                "doc": "default max(50, 10 x initial distance to the "
                                       "reference (+ its radius)); inf: no limit"})
    max_speed_m_s: float | None = field(
        default=None, metadata={"unit": "m/s", "allow_inf": True,
                                "doc": "default 100 m/s; inf: no limit"})
    ground_z_m: float | None = field(
        default=None, metadata={"unit": "m", "doc": "world NED z of the ground; default "
                                                    "none"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "flip", real("Limits", "flip", self.flip,
                                                    positive=True))
        choice("Limits", "rotor_saturation", self.rotor_saturation, ("clip", "fail"))
        for k in ("max_position_error_m", "max_speed_m_s"):
            v = getattr(self, k)
            if v is not None:
                if is_number(v) and float(v) == math.inf:
                    v = math.inf
                else:
                    v = real("Limits", k, v, positive=True)
                object.__setattr__(self, k, v)
        if self.ground_z_m is not None:
            object.__setattr__(self, "ground_z_m", real("Limits", "ground_z_m",
                                                        self.ground_z_m))


DEFAULT_MAX_SPEED = 100.0
"""m/s: the speed limit of a run whose ``limits.max_speed_m_s`` is not given."""
DEFAULT_POSITION_ERROR_FLOOR = 50.0
"""m: the smallest default position error limit (``Limits.max_position_error_m``)."""
DEFAULT_POSITION_ERROR_FACTOR = 10.0
"""The default position error limit's multiple of the initial distance to the reference."""


def default_position_error(distance: float) -> float:
    """The default ``limits.max_position_error_m`` of a run whose vehicle starts
    ``distance`` m from its reference (its base position, plus its radius if it moves)."""
    lim = max(DEFAULT_POSITION_ERROR_FLOOR, DEFAULT_POSITION_ERROR_FACTOR * distance)
    return min(lim, sys.float_info.max)    # finite: a reference 1e308 away still has one


@dataclass(frozen=True)
class Metrics:
    """How a run is scored.

    Attributes:
        tracking_start: start of the tracking phase for the RMSE, s (default: the
            reference's ``t_start`` when it moves continuously, else no tracking phase).
        settle_band: settling band as a fraction of the step size.
    """

    tracking_start: float | None = field(default=None, metadata={"unit": "s"})
    settle_band: float = 0.02

    def __post_init__(self) -> None:
        if self.tracking_start is not None:
            object.__setattr__(self, "tracking_start", real(
                "Metrics", "tracking_start", self.tracking_start, nonneg=True))
        object.__setattr__(self, "settle_band", real("Metrics", "settle_band",
                                                           self.settle_band, positive=True))


@dataclass(frozen=True)
class Output:
    """What a run records.

    Attributes:
        sample_period: time between recorded samples, s (a whole multiple of ``dt``;
            default: the multiple of ``dt`` nearest 5 ms).
    """

    sample_period: float | None = field(default=None, metadata={"unit": "s"})

    def __post_init__(self) -> None:
        if self.sample_period is not None:
            object.__setattr__(self, "sample_period", real(
                "Output", "sample_period", self.sample_period, positive=True))


MAX_COUNT = 2**53
"""Most plant steps a duration, controller period or sample period may span: beyond it a
count is no longer exact in a double, and near 2^63 it no longer fits the kernels'
integers (``--duration 1e308``, ``dt = 5e-324``, ``control_rate = 1e-300``)."""


def count_of(owner: str, key: str, period: float, dt: float) -> float:
    """``period / dt``, steps of ``dt`` in ``period``, when at most ``MAX_COUNT``, else a
    ``ConfigError`` giving the count."""
    n = period / dt
    if not n <= MAX_COUNT:  # also inf
        what = key if key == "duration" else f"the period of {key}"
        raise ConfigError(owner, key, f"{what} ({period:g} s) / dt ({dt:g} s) = {n:.3g} "
                          f"steps, more than can be counted ({MAX_COUNT:.3g})")
    return n


def steps_of(owner: str, key: str, period: float, dt: float) -> int:
    """``period / dt`` when it is a whole number from 1 to ``MAX_COUNT``, else a
    ``ConfigError``."""
    n = count_of(owner, key, period, dt)
    if not math.isfinite(n) or abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
        raise ConfigError(owner, key, f"must be a whole multiple of dt = {dt:g} s")
    return int(round(n))


@dataclass(frozen=True)
class Scenario:
    """One run, fully resolved: vehicle, model, controller, reference, disturbances, initial
    state, timing, limits, metrics and output.

    Attributes:
        vehicle: the plant's parameters.  model: which terms the plant includes.
        controller: the config of a registered controller (e.g. ``LQRConfig``).
        reference: the config of a registered reference (e.g. ``Setpoint``).
        disturbances: configs of registered disturbances (at most one of each kind).
        initial: the initial state.
        duration: simulated time, s.  dt: plant step, s.
        control_rate: controller updates per second, Hz (default ``1 / dt``); the command
            is held between updates.
        limits, metrics, output: see those classes.
        allocation: how the controller's wrench becomes commands
            (``control.constrained.Allocation``: ``pinv_clip``, the default, or
            ``constrained``).
        sensors: what the controller measures (``rotorlab.sensors.Sensors``: noise, bias,
            delay; the default measures the truth).
        name, description, notes: identification.
        vehicle_source: the preset the vehicle came from (a name or a path; empty for a
            vehicle built in Python), for writing ``scenario.toml``.
    """

    vehicle: VehicleParams
    controller: Any
    reference: Any
    model: ModelOptions = field(default_factory=ModelOptions)
    disturbances: tuple[Any, ...] = ()
    initial: Initial = field(default_factory=Initial)
    duration: float = 10.0
    dt: float = 1e-3
    control_rate: float | None = None
    limits: Limits = field(default_factory=Limits)
    metrics: Metrics = field(default_factory=Metrics)
    output: Output = field(default_factory=Output)
    allocation: Allocation = field(default_factory=Allocation)
    sensors: Sensors = field(default_factory=Sensors)
    name: str = "custom"
    description: str = ""
    notes: str = ""
    vehicle_source: str = ""

    def __post_init__(self) -> None:
        n = "Scenario"
        for k, cls in (("vehicle", VehicleParams), ("model", ModelOptions),
                       ("initial", Initial), ("limits", Limits), ("metrics", Metrics),
                       ("output", Output), ("allocation", Allocation),
                       ("sensors", Sensors)):
            if not isinstance(getattr(self, k), cls):
                raise ConfigError(n, k, f"must be a {cls.__name__}, got "
                                  f"{type(getattr(self, k)).__name__}")
        for k in ("name", "description", "notes", "vehicle_source"):
            if not isinstance(getattr(self, k), str):
                raise ConfigError(n, k, "must be a string")
        spec = controller_spec(self.controller)
        spec.check_vehicle(self.vehicle, n, "controller")
        if spec.check is not None:
            spec.check(self.controller, self.vehicle)
        reference_spec(self.reference)
        if not isinstance(self.disturbances, (list, tuple)):
            raise ConfigError(n, "disturbances", "must be a list or tuple of disturbance "
                              f"configs, got {type(self.disturbances).__name__}")
        dist = tuple(self.disturbances)
        object.__setattr__(self, "disturbances", dist)
        pack_disturbances(dist, n)
        if self.model.rotor_model == "dc_motor" and self.vehicle.motor is None:
            raise ConfigError(n, "model.rotor_model",
                              f"the vehicle {self.vehicle.name} has no motor constants")
        duration = real(n, "duration", self.duration, positive=True)
        dt = real(n, "dt", self.dt, positive=True)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "dt", dt)
        if dt > duration:
            raise ConfigError(n, "dt", "is longer than the duration")
        if not math.isfinite(1.0 / dt):  # 1/dt is the default control rate
            raise ConfigError(n, "dt", f"{dt:g} s is too small to compute with")
        rate = 1.0 / dt if self.control_rate is None else real(
            n, "control_rate", self.control_rate, positive=True)
        object.__setattr__(self, "control_rate", rate)
        steps_of(n, "control_rate", 1.0 / rate, dt)
        steps = count_of(n, "duration", duration, dt)
        if abs(steps - round(steps)) > 1e-6 * steps:
            raise ConfigError(n, "duration", f"must be a whole multiple of dt = {dt:g} s")
        every = steps_of(n, "output.sample_period", self.sample_period, dt)
        if round(steps) % every:
            raise ConfigError(n, "output.sample_period",
                              f"must divide the duration {duration:g} s into whole samples")
        self.initial.state(self.vehicle)    # rotor speed and tilts within the limits
        if self.allocation.method != "pinv_clip":
            if spec.name in ("open_loop", "external"):
                raise ConfigError(n, "allocation.method",
                                  f"the {spec.name} controller's commands do not all come "
                                  "from a wrench: only pinv_clip allocates them")
            if spec.name == "smc" and self.vehicle.tilt_max > 0.0:
                raise ConfigError(n, "allocation.method",
                                  "the smc controller flies a tilt-rotor with its tilts held "
                                  "at 0, through the conventional mixer: only pinv_clip")
            self.allocation.check_hover(self.vehicle, n)
        if self.sensors.active and spec.name in ("open_loop", "external"):
            raise ConfigError(n, "sensors", f"the {spec.name} controller does not read the "
                              "state in the compiled loop (" + (
                                  "it plays its commands" if spec.name == "open_loop" else
                                  "a Python controller observes the true state") +
                              "): sensors apply to the compiled feedback controllers only")

    # --- what the kernels take -----------------------------------------------------------
    @property
    def controller_spec(self) -> ControllerSpec:
        """The controller's plug-in declaration."""
        return controller_spec(self.controller)

    @property
    def reference_spec(self) -> ReferenceSpec:
        """The reference's plug-in declaration."""
        return reference_spec(self.reference)

    @property
    def controller_kind(self) -> str:
        """The controller's TOML type name."""
        return self.controller_spec.name

    @property
    def reference_kind(self) -> str:
        """The reference's TOML type name."""
        return self.reference_spec.name

    @property
    def params(self) -> np.ndarray:
        """Packed parameter vector of the vehicle and model (``layout.PARAMS``)."""
        return pack(self.vehicle, self.model)

    @property
    def reference_params(self) -> np.ndarray:
        """The reference's parameter vector (``layout.REF_PARAMS``), for a vehicle that
        starts at the initial pose."""
        return self.reference_spec.pack(self.reference, start=self.reference_start)

    @property
    def reference_start(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Where the reference's shaped segment starts, if it has one: the initial
        ``(position, attitude)``, m (world NED) and rad (Euler ZYX)."""
        return self.initial.position, self.initial.attitude

    @property
    def disturbance_params(self) -> np.ndarray:
        """The disturbances' parameter vector (``layout.NDP``), the sensors' slots
        (``layout.SENSOR_PARAMS``) last."""
        D = pack_disturbances(self.disturbances)
        self.sensors.pack(D)
        return D

    def controller_vector(self, P: np.ndarray | None = None) -> np.ndarray:
        """The controller vector designed for plant parameters ``P`` (default: the
        scenario's vehicle), with the scenario's control period (``layout.CM_PERIOD``, s),
        which a controller with integrators integrates over."""
        P = self.params if P is None else P
        C = self.controller_spec.pack(self.controller, P)
        C[L.CM_PERIOD] = 1.0 / self.control_rate
        return set_allocation(C, self.allocation, P)

    @property
    def x0(self) -> np.ndarray:
        """Initial state vector."""
        return self.initial.state(self.vehicle)

    @property
    def n_steps(self) -> int:
        """Number of plant steps."""
        return int(round(self.duration / self.dt))

    @property
    def control_every(self) -> int:
        """Plant steps per controller update."""
        return steps_of("Scenario", "control_rate", 1.0 / self.control_rate, self.dt)

    @property
    def sample_period(self) -> float:
        """Time between recorded samples, s."""
        if self.output.sample_period is not None:
            return self.output.sample_period
        return self.dt * max(1, round(0.005 / self.dt))

    @property
    def sample_every(self) -> int:
        """Plant steps per recorded sample."""
        return steps_of("Scenario", "output.sample_period", self.sample_period, self.dt)

    @property
    def flip_limit(self) -> float:
        """Largest tilt of body z from world z before the run fails, rad."""
        return self.limits.flip

    @property
    def reference_extent(self) -> float:
        """How far the reference moves from its base position, m: its ``radius`` if it has
        one (a circle, a helix), else 0."""
        r = getattr(self.reference, "radius", 0.0)
        return abs(float(r)) if is_number(r) else 0.0

    @property
    def max_position_error(self) -> float:
        """Largest position error before the run fails as ``diverged``, m
        (``limits.max_position_error_m``, default ``default_position_error``)."""
        if self.limits.max_position_error_m is not None:
            return self.limits.max_position_error_m
        d = math.dist(self.initial.position, self.reference.position)
        return default_position_error(d + self.reference_extent)

    @property
    def max_speed(self) -> float:
        """Largest speed before the run fails as ``diverged``, m/s."""
        s = self.limits.max_speed_m_s
        return DEFAULT_MAX_SPEED if s is None else s

    @property
    def ground_z(self) -> float:
        """World NED z of the ground plane, m (``inf``: no ground)."""
        g = self.limits.ground_z_m
        return math.inf if g is None else g

    @property
    def overspeed_fails(self) -> bool:
        """A clipped rotor command ends the run."""
        return self.limits.rotor_saturation == "fail"

    @property
    def tracking_start(self) -> float | None:
        """Start of the tracking phase for the RMSE, s (``None``: no tracking phase)."""
        if self.metrics.tracking_start is not None:
            return self.metrics.tracking_start
        return self.reference.t_start if self.reference_spec.tracks else None

    @property
    def settle_band(self) -> float:
        """Settling band as a fraction of the step size."""
        return self.metrics.settle_band

    def with_values(self, **sets: Any) -> "Scenario":
        """The scenario with dotted-key overrides as a scenario file takes them, e.g.
        ``with_values(**{"vehicle_overrides.arm_length": 0.3, "duration": 5.0})``."""
        from .scenario import scenario_with

        return scenario_with(self, sets)

