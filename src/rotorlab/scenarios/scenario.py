"""Scenarios: TOML files naming a vehicle preset, model options, controller and gains,
reference, initial state, duration, step and control rate.

Built-in scenarios ship in this folder; a user's file is accepted by path. ``base = "NAME"``
starts from another scenario and overrides what the file gives. ``--set KEY=VALUE``
overrides any key (dotted path) with the same validation. Every table rejects unknown keys,
so nothing a user writes is silently ignored. Angles in files are in degrees where the key
ends in ``_deg``; everything else is SI.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import layout as L
from ..control.lqr import LQRConfig
from ..control.smc import SMC_MODES, SMCConfig, SMCGains
from ..errors import ConfigError
from ..params import (MODEL_VARIANTS, ModelOptions, VehicleParams, check_keys, check_nesting,
                      check_number, pack, parse_toml, preset_dict, read_toml,
                      vehicle_from_dict)
from ..references import NRP, REFERENCE_KINDS

_TOP = ("name", "description", "base", "vehicle", "duration", "dt", "control_rate",
        "vehicle_overrides", "model", "controller", "reference", "initial", "limits",
        "metrics", "output", "notes")
_MODEL = ("variant", "rigid_coupling", "gyroscopic", "servo_reaction", "rotor_model",
          "servo_model", "motor_speed_gain")
_CTRL_SMC = ("type", "mode", "boundary_layer", "max_tilt_deg", "attitude", "altitude", "xy")
_CTRL_LQR = ("type", "q_position", "r_position", "q_attitude", "r_attitude", "feedforward")
_GAINS = ("k", "q", "alpha")
_REF = ("type", "position", "attitude_deg", "t_start", "radius", "rate", "climb_rate",
        "period", "amplitude_deg", "axes")
_INITIAL = ("position", "velocity", "attitude_deg", "body_rates", "rotor_speed", "tilt_deg")
_LIMITS = ("flip_deg", "rotor_saturation")
_METRICS = ("tracking_start", "settle_band")
_OUTPUT = ("sample_period",)
_VEH_OVERRIDE = ("mass", "g", "ixx", "iyy", "izz", "k_f", "k_m", "j_rotor", "j_tilt",
                 "arm_length", "rotor_speed_max", "tilt_max_deg", "tilt_rate_max",
                 "rotor_tau", "servo_tau", "servo_wn", "servo_zeta")
_AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class Scenario:
    """A fully resolved scenario.

    Attributes:
        name, description: identification.
        vehicle: vehicle parameters after overrides.  model: model options.
        controller: ``SMCConfig`` or ``LQRConfig``.  controller_kind: ``"smc"``/``"lqr"``.
        reference_kind: a key of ``references.REFERENCE_KINDS``; reference: its vector.
        x0: initial state (``layout.NX``).
        duration (s), dt (s), control_every: plant steps per controller update.
        sample_every: plant steps per recorded sample.
        flip_limit: largest tilt of body z from world z before the run fails, rad.
        overspeed_fails: a rotor command above the limit ends the run (else it is clipped).
        tracking_start: start of the tracking phase for RMSE, s.
        settle_band: settling band as a fraction of the step size.
        raw: the resolved TOML tables (what ``scenario.toml`` holds).
    """

    name: str
    description: str
    vehicle: VehicleParams
    model: ModelOptions
    controller: SMCConfig | LQRConfig
    controller_kind: str
    reference_kind: str
    reference: np.ndarray
    x0: np.ndarray
    duration: float
    dt: float
    control_every: int
    sample_every: int
    flip_limit: float
    overspeed_fails: bool
    tracking_start: float | None
    settle_band: float
    raw: dict[str, Any]

    @property
    def params(self) -> np.ndarray:
        """Packed parameter vector of the vehicle and model."""
        return pack(self.vehicle, self.model)

    @property
    def n_steps(self) -> int:
        """Number of plant steps."""
        return int(round(self.duration / self.dt))

    def with_values(self, **sets: Any) -> "Scenario":
        """The scenario re-resolved with dotted-key overrides, e.g.
        ``with_values(**{"vehicle_overrides.arm_length": 0.3})``."""
        raw = copy.deepcopy(self.raw)
        for k, v in sets.items():
            _set_path(raw, k, v, "(override)")
        src = f"{self.name} (override)"
        check_step_counts(raw, src)
        return resolve(raw, src)


# ----------------------------------------------------------------------------- loading


def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""
    files = resources.files("rotorlab") / "scenarios"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def _read(name_or_path: str) -> tuple[dict[str, Any], str]:
    return read_toml(name_or_path, "scenarios", "scenario", "built-in scenario", "(file)",
                     "(scenario)")


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``over`` on top of ``base``, table by table. A controller or reference table of
    another type replaces the base's whole table (its keys would not apply)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        old = out.get(k)
        typed = k in ("controller", "reference")
        if isinstance(v, Mapping) and isinstance(old, dict) and not (
                typed and v.get("type", old.get("type")) != old.get("type")):
            out[k] = _merge(old, v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def load_raw(name_or_path: str, _depth: int = 0) -> tuple[dict[str, Any], str]:
    """The scenario's TOML after ``base`` inheritance, and its source name."""
    data, src = _read(name_or_path)
    if "base" in data:
        if _depth > 8:
            raise ConfigError(src, "base", "inheritance is too deep (a cycle?)")
        if not isinstance(data["base"], str):
            raise ConfigError(src, "base", "must be a scenario name")
        parent, _ = load_raw(data["base"], _depth + 1)
        data = _merge(parent, {k: v for k, v in data.items() if k != "base"})
    return data, src


def parse_set(item: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with VALUE read as one TOML value (bare words are strings).

    A VALUE that is TOML but more than one value (a newline, then another key), an integer
    longer than Python reads, nesting too deep or bytes that are not UTF-8 (from the command
    line) is a :class:`ConfigError`.
    """
    if "=" not in item:
        raise ConfigError("--set", item, "expected KEY=VALUE")
    key, text = item.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError("--set", item, "expected KEY=VALUE (the key is empty)")
    for part, what in ((key, "key"), (text, "value")):
        try:
            part.encode("utf-8")
        except UnicodeEncodeError:  # a byte of argv that is not UTF-8 (surrogateescape)
            raise ConfigError("--set", key, f"the {what} is not UTF-8 text") from None
    try:
        parsed = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return key, text.strip()
    except (RecursionError, ValueError):
        parsed = parse_toml(f"v = {text}", "--set", key)  # raises the one-line error
    if set(parsed) != {"v"}:
        raise ConfigError("--set", key, f"the value must be one TOML value, got {text!r}")
    check_nesting("--set", parsed["v"], key)
    return key, parsed["v"]


def _set_path(raw: dict[str, Any], key: str, value: Any, src: str) -> None:
    parts = key.split(".")
    if any(not p.strip() for p in parts):
        raise ConfigError(src, key, "empty part in the dotted key")
    node = raw
    for p in parts[:-1]:
        nxt = node.get(p)
        if nxt is None:
            nxt = node[p] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(src, key, f"{p} is not a table")
        node = nxt
    node[parts[-1]] = value


def load_scenario(name_or_path: str, sets: list[str] | tuple[str, ...] = (),
                  duration: float | None = None, dt: float | None = None) -> Scenario:
    """Load a built-in scenario by name or a user's file by path, apply ``--set`` items
    (``"KEY=VALUE"``) and the duration/dt shortcuts, and validate everything."""
    raw, src = load_raw(name_or_path)
    for item in sets:
        k, v = parse_set(item)
        if k == "base":
            raise ConfigError("--set", "base", "inheritance cannot be set from the command "
                              "line: write `base = ...` in a scenario file")
        _set_path(raw, k, v, "--set")
    if duration is not None:
        raw["duration"] = duration
    if dt is not None:
        raw["dt"] = dt
    check_step_counts(raw, src)
    return resolve(raw, src)


MAX_COUNT = 2**53
"""Most plant steps a duration, controller period or sample period may span: beyond it a
count is no longer exact in a double, and near 2^63 it no longer fits the kernels'
integers."""


def check_step_counts(raw: Mapping[str, Any], src: str) -> None:
    """Reject a duration, controller period or sample period of more than
    :data:`MAX_COUNT` steps of dt (``--duration 1e308``, ``dt = 5e-324``,
    ``control_rate = 1e-300``): the validation would overflow counting them. Values that
    are not positive finite numbers are left to :func:`resolve` to report."""
    def positive(key: str, value: Any) -> float | None:
        try:
            return check_number(src, key, value, positive=True)
        except ConfigError:
            return None

    dt = positive("dt", raw.get("dt", 1e-3))
    if dt is None:
        return
    if not math.isfinite(1.0 / dt):  # 1/dt is the default control rate
        raise ConfigError(src, "dt", f"{dt:g} s is too small to compute with")
    out = raw.get("output")
    periods = {"duration": positive("duration", raw.get("duration")),
               "output.sample_period": positive(
                   "output.sample_period",
                   out.get("sample_period") if isinstance(out, Mapping) else None)}
    rate = positive("control_rate", raw.get("control_rate"))
    if rate is not None:
        periods["control_rate"] = 1.0 / rate
    for key, period in periods.items():
        if period is None:
            continue
        n = period / dt
        if not n <= MAX_COUNT:  # also inf
            what = key if key == "duration" else f"the period of {key}"
            raise ConfigError(src, key, f"{what} ({period:g} s) / dt ({dt:g} s) = {n:.3g} "
                              f"steps, more than can be counted ({MAX_COUNT:.3g})")


# ----------------------------------------------------------------------------- validation


_num = check_number


def _vec(src: str, key: str, v: Any, n: int) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        raise ConfigError(src, key, f"must be a list of {n} numbers, got {v!r}")
    return np.array([_num(src, f"{key}[{i}]", e) for i, e in enumerate(v)])


def _bool(src: str, key: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise ConfigError(src, key, f"must be true or false, got {v!r}")
    return v


def _choice(src: str, key: str, v: Any, options: Any) -> str:
    if v not in options:
        raise ConfigError(src, key, f"must be one of {', '.join(options)}, got {v!r}")
    return str(v)


def _table(src: str, raw: Mapping[str, Any], key: str) -> dict[str, Any]:
    t = raw.get(key, {})
    if not isinstance(t, dict):
        raise ConfigError(src, key, "must be a table")
    return t


def _vehicle(raw: Mapping[str, Any], src: str) -> VehicleParams:
    if "vehicle" not in raw or not isinstance(raw["vehicle"], str):
        raise ConfigError(src, "vehicle", "missing preset name (e.g. \"paper2\")")
    name = raw["vehicle"]
    beside = Path(src).parent / name
    if name.endswith(".toml") and not Path(name).is_absolute() and beside.is_file():
        name = str(beside)  # a preset path is relative to the scenario file
    data, psrc = preset_dict(name)
    over = _table(src, raw, "vehicle_overrides")
    check_keys(src, "vehicle_overrides.", over, _VEH_OVERRIDE)
    data = copy.deepcopy(data)
    data["vehicle"].update(over)
    return vehicle_from_dict(data, psrc if not over else f"{src} (vehicle_overrides)")


def _model(raw: Mapping[str, Any], src: str) -> ModelOptions:
    t = _table(src, raw, "model")
    check_keys(src, "model.", t, _MODEL)
    d = ModelOptions()
    return ModelOptions(
        variant=_choice(src, "model.variant", t.get("variant", d.variant), MODEL_VARIANTS),
        rigid_coupling=_bool(src, "model.rigid_coupling",
                             t.get("rigid_coupling", d.rigid_coupling)),
        gyroscopic=_bool(src, "model.gyroscopic", t.get("gyroscopic", d.gyroscopic)),
        servo_reaction=_bool(src, "model.servo_reaction",
                             t.get("servo_reaction", d.servo_reaction)),
        rotor_model=_choice(src, "model.rotor_model", t.get("rotor_model", d.rotor_model),
                            L.ROTOR_MODELS),
        servo_model=_choice(src, "model.servo_model", t.get("servo_model", d.servo_model),
                            L.SERVO_MODELS),
        motor_speed_gain=_num(src, "model.motor_speed_gain",
                              t.get("motor_speed_gain", d.motor_speed_gain), nonneg=True))


def _gains(src: str, key: str, t: Any, default: SMCGains) -> SMCGains:
    if t is None:
        return default
    if not isinstance(t, dict):
        raise ConfigError(src, key, "must be a table with k, q, alpha")
    check_keys(src, key + ".", t, _GAINS)
    g = SMCGains(_num(src, key + ".k", t.get("k", default.k), positive=True),
                 _num(src, key + ".q", t.get("q", default.q), nonneg=True),
                 _num(src, key + ".alpha", t.get("alpha", default.alpha), positive=True))
    return g


def _controller(raw: Mapping[str, Any], src: str) -> tuple[str, SMCConfig | LQRConfig]:
    t = _table(src, raw, "controller")
    kind = _choice(src, "controller.type", t.get("type"), ("smc", "lqr"))
    if kind == "smc":
        check_keys(src, "controller.", t, _CTRL_SMC)
        d = SMCConfig()
        return kind, SMCConfig(
            mode=_choice(src, "controller.mode", t.get("mode", d.mode), SMC_MODES),
            attitude=_gains(src, "controller.attitude", t.get("attitude"), d.attitude),
            altitude=_gains(src, "controller.altitude", t.get("altitude"), d.altitude),
            xy=_gains(src, "controller.xy", t.get("xy"), d.xy),
            boundary_layer=_num(src, "controller.boundary_layer",
                                t.get("boundary_layer", d.boundary_layer), nonneg=True),
            max_tilt=math.radians(_num(src, "controller.max_tilt_deg",
                                       t.get("max_tilt_deg", math.degrees(d.max_tilt)),
                                       positive=True)))
    check_keys(src, "controller.", t, _CTRL_LQR)
    d2 = LQRConfig()

    def diag(key: str, default: tuple[float, ...], n: int, positive: bool) -> tuple[float, ...]:
        v = _vec(src, "controller." + key, t.get(key, list(default)), n)
        if positive and np.any(v <= 0):
            raise ConfigError(src, "controller." + key, "entries must be positive")
        if np.any(v < 0):
            raise ConfigError(src, "controller." + key, "entries must not be negative")
        return tuple(float(e) for e in v)

    return kind, LQRConfig(
        q_position=diag("q_position", d2.q_position, 6, False),
        r_position=diag("r_position", d2.r_position, 3, True),
        q_attitude=diag("q_attitude", d2.q_attitude, 6, False),
        r_attitude=diag("r_attitude", d2.r_attitude, 3, True),
        feedforward=_bool(src, "controller.feedforward", t.get("feedforward", d2.feedforward)))


def _reference(raw: Mapping[str, Any], src: str) -> tuple[str, np.ndarray]:
    t = _table(src, raw, "reference")
    check_keys(src, "reference.", t, _REF)
    kind = _choice(src, "reference.type", t.get("type", "setpoint"), REFERENCE_KINDS)
    allowed = {"setpoint": (), "helix": ("radius", "rate", "climb_rate"),
               "circle": ("radius", "period"),
               "attitude_square": ("amplitude_deg", "period", "axes")}[kind]
    for k in t:
        if k not in ("type", "position", "attitude_deg", "t_start") + allowed:
            raise ConfigError(src, "reference." + k, f"not used by a {kind} reference")
    Rp = np.zeros(NRP)
    Rp[0:3] = _vec(src, "reference.position", t.get("position", [0.0, 0.0, 0.0]), 3)
    Rp[3:6] = np.radians(_vec(src, "reference.attitude_deg",
                              t.get("attitude_deg", [0.0, 0.0, 0.0]), 3))
    Rp[6] = _num(src, "reference.t_start", t.get("t_start", 0.0), nonneg=True)
    for k in allowed:
        if k not in t:
            raise ConfigError(src, "reference." + k, f"missing key (a {kind} reference needs it)")
    if kind == "helix":
        Rp[7] = _num(src, "reference.radius", t["radius"], positive=True)
        Rp[8] = _num(src, "reference.rate", t["rate"])
        Rp[9] = _num(src, "reference.climb_rate", t["climb_rate"])
    elif kind == "circle":
        Rp[7] = _num(src, "reference.radius", t["radius"], positive=True)
        Rp[8] = _num(src, "reference.period", t["period"], positive=True)
    elif kind == "attitude_square":
        Rp[7] = math.radians(_num(src, "reference.amplitude_deg", t["amplitude_deg"],
                                  positive=True))
        Rp[8] = _num(src, "reference.period", t["period"], positive=True)
        axes = t["axes"]
        if not isinstance(axes, list) or not axes or any(a not in _AXES for a in axes):
            raise ConfigError(src, "reference.axes",
                              f"must be a non-empty list of {', '.join(_AXES)}")
        for a in axes:
            Rp[9 + _AXES.index(a)] = 1.0
    return kind, Rp


def _initial(raw: Mapping[str, Any], src: str, v: VehicleParams) -> np.ndarray:
    from ..frames import euler_to_quat

    t = _table(src, raw, "initial")
    check_keys(src, "initial.", t, _INITIAL)
    x = np.zeros(L.NX)
    x[L.PX:L.PX + 3] = _vec(src, "initial.position", t.get("position", [0.0] * 3), 3)
    x[L.VX:L.VX + 3] = _vec(src, "initial.velocity", t.get("velocity", [0.0] * 3), 3)
    att = np.radians(_vec(src, "initial.attitude_deg", t.get("attitude_deg", [0.0] * 3), 3))
    x[L.QW:L.QZ + 1] = euler_to_quat(att[0], att[1], att[2])
    x[L.WX:L.WX + 3] = _vec(src, "initial.body_rates", t.get("body_rates", [0.0] * 3), 3)
    rs = t.get("rotor_speed", "hover")
    if rs == "hover":
        x[L.ROTOR0:L.ROTOR0 + 4] = v.hover_rotor_speed
    else:
        n = _num(src, "initial.rotor_speed", rs, nonneg=True)
        if n > v.rotor_speed_max:
            raise ConfigError(src, "initial.rotor_speed", "above the vehicle's rotor_speed_max")
        x[L.ROTOR0:L.ROTOR0 + 4] = n
    tilt = np.radians(_vec(src, "initial.tilt_deg", t.get("tilt_deg", [0.0] * 4), 4))
    if np.any(np.abs(tilt) > v.tilt_max + 1e-12):
        raise ConfigError(src, "initial.tilt_deg", "beyond the vehicle's tilt_max_deg")
    x[L.TILT0:L.TILT0 + 4] = tilt
    return x


def _steps_of(src: str, key: str, period: float, dt: float) -> int:
    n = period / dt
    if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
        raise ConfigError(src, key, f"must be a whole multiple of dt = {dt:g} s")
    return int(round(n))


def resolve(raw: dict[str, Any], src: str) -> Scenario:
    """Validate a scenario's TOML tables and build the :class:`Scenario`."""
    check_keys(src, "", raw, _TOP)
    for k in ("name", "vehicle", "duration", "controller"):
        if k not in raw:
            raise ConfigError(src, k, "missing key")
    vehicle = _vehicle(raw, src)
    model = _model(raw, src)
    if model.rotor_model == "dc_motor" and vehicle.motor is None:
        raise ConfigError(src, "model.rotor_model", f"preset {vehicle.name} has no [motor]")
    kind, ctrl = _controller(raw, src)
    if isinstance(ctrl, LQRConfig):
        from ..control.lqr import attitude_model, lqr_gain, position_model

        for loop, plant, q, r in (
                ("position", position_model(vehicle.mass), ctrl.q_position, ctrl.r_position),
                ("attitude", attitude_model(vehicle.ixx, vehicle.iyy, vehicle.izz),
                 ctrl.q_attitude, ctrl.r_attitude)):
            try:
                lqr_gain(*plant, np.diag(q), np.diag(r))
            except (ValueError, np.linalg.LinAlgError) as e:
                raise ConfigError(src, f"controller.q_{loop}/r_{loop}", "these LQR weights "
                                  f"have no stabilising solution ({str(e).splitlines()[0]})"
                                  ) from None
    ref_kind, Rp = _reference(raw, src)
    x0 = _initial(raw, src, vehicle)
    duration = _num(src, "duration", raw["duration"], positive=True)
    dt = _num(src, "dt", raw.get("dt", 1e-3), positive=True)
    if dt > duration:
        raise ConfigError(src, "dt", "is longer than the duration")
    rate = _num(src, "control_rate", raw.get("control_rate", 1.0 / dt), positive=True)
    control_every = _steps_of(src, "control_rate", 1.0 / rate, dt)
    out = _table(src, raw, "output")
    check_keys(src, "output.", out, _OUTPUT)
    default_period = dt * max(1, round(0.005 / dt))
    sample_every = _steps_of(src, "output.sample_period",
                             _num(src, "output.sample_period",
                                  out.get("sample_period", default_period), positive=True), dt)
    n_steps = duration / dt
    if abs(n_steps - round(n_steps)) > 1e-6 * n_steps:
        raise ConfigError(src, "duration", f"must be a whole multiple of dt = {dt:g} s")
    if round(n_steps) % sample_every:
        raise ConfigError(src, "output.sample_period",
                          f"must divide the duration {duration:g} s into whole samples")
    lim = _table(src, raw, "limits")
    check_keys(src, "limits.", lim, _LIMITS)
    flip = math.radians(_num(src, "limits.flip_deg", lim.get("flip_deg", 120.0), positive=True))
    sat = _choice(src, "limits.rotor_saturation", lim.get("rotor_saturation", "clip"),
                  ("clip", "fail"))
    met = _table(src, raw, "metrics")
    check_keys(src, "metrics.", met, _METRICS)
    ts = met.get("tracking_start")
    tracking_start = (_num(src, "metrics.tracking_start", ts, nonneg=True) if ts is not None
                      else (float(Rp[6]) if ref_kind in ("helix", "circle") else None))
    band = _num(src, "metrics.settle_band", met.get("settle_band", 0.02), positive=True)
    for k in ("notes", "name", "description"):
        if not isinstance(raw.get(k, ""), str):
            raise ConfigError(src, k, "must be a string")
    return Scenario(
        name=str(raw["name"]), description=str(raw.get("description", "")), vehicle=vehicle,
        model=model, controller=ctrl, controller_kind=kind, reference_kind=ref_kind,
        reference=Rp, x0=x0, duration=duration, dt=dt, control_every=control_every,
        sample_every=sample_every, flip_limit=flip, overspeed_fails=sat == "fail",
        tracking_start=tracking_start, settle_band=band,
        raw={k: v for k, v in copy.deepcopy(raw).items() if k != "base"})


def resolved_tables(sc: Scenario) -> dict[str, Any]:
    """Every setting of the scenario, defaults and vehicle values included: loading this
    back (``scenario.toml``) repeats the run exactly."""
    v = sc.vehicle
    d: dict[str, Any] = {"name": sc.name, "description": sc.description,
                         "vehicle": sc.raw["vehicle"], "duration": sc.duration, "dt": sc.dt,
                         "control_rate": 1.0 / (sc.dt * sc.control_every)}
    if "notes" in sc.raw:
        d["notes"] = sc.raw["notes"]
    d["vehicle_overrides"] = {k: (math.degrees(v.tilt_max) if k == "tilt_max_deg" else
                                  v.arm_length if k == "arm_length" else getattr(v, k))
                              for k in _VEH_OVERRIDE}
    m = sc.model
    d["model"] = {k: getattr(m, k) for k in _MODEL}
    c = sc.controller
    if isinstance(c, SMCConfig):
        d["controller"] = {"type": "smc", "mode": c.mode, "boundary_layer": c.boundary_layer,
                           "max_tilt_deg": math.degrees(c.max_tilt)}
        for grp in ("attitude", "altitude", "xy"):
            g = getattr(c, grp)
            d["controller"][grp] = {"k": g.k, "q": g.q, "alpha": g.alpha}
    else:
        d["controller"] = {"type": "lqr", "q_position": list(c.q_position),
                           "r_position": list(c.r_position), "q_attitude": list(c.q_attitude),
                           "r_attitude": list(c.r_attitude), "feedforward": c.feedforward}
    Rp = sc.reference
    ref: dict[str, Any] = {"type": sc.reference_kind, "position": Rp[0:3].tolist(),
                           "attitude_deg": np.degrees(Rp[3:6]).tolist(), "t_start": Rp[6]}
    if sc.reference_kind == "helix":
        ref.update(radius=Rp[7], rate=Rp[8], climb_rate=Rp[9])
    elif sc.reference_kind == "circle":
        ref.update(radius=Rp[7], period=Rp[8])
    elif sc.reference_kind == "attitude_square":
        ref.update(amplitude_deg=math.degrees(Rp[7]), period=Rp[8],
                   axes=[a for i, a in enumerate(_AXES) if Rp[9 + i] != 0.0])
    d["reference"] = ref
    from ..frames import quat_to_euler
    x = sc.x0
    d["initial"] = {"position": x[0:3].tolist(), "velocity": x[3:6].tolist(),
                    "attitude_deg": np.degrees(quat_to_euler(*x[6:10])).tolist(),
                    "body_rates": x[10:13].tolist(), "rotor_speed": float(x[L.ROTOR0]),
                    "tilt_deg": np.degrees(x[L.TILT0:L.TILT0 + 4]).tolist()}
    if np.ptp(x[L.ROTOR0:L.ROTOR0 + 4]) > 0:
        raise ValueError("unequal initial rotor speeds cannot be written")
    d["limits"] = {"flip_deg": math.degrees(sc.flip_limit),
                   "rotor_saturation": "fail" if sc.overspeed_fails else "clip"}
    d["metrics"] = {"settle_band": sc.settle_band}
    if sc.tracking_start is not None:
        d["metrics"]["tracking_start"] = sc.tracking_start
    d["output"] = {"sample_period": sc.dt * sc.sample_every}
    return d


# ----------------------------------------------------------------------------- writing


_TOML_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r",
                 '"': '\\"', "\\": "\\\\"}


def _toml_string(v: str) -> str:
    """A TOML basic string: quote, backslash and every control character (U+0000-U+001F,
    U+007F) escaped as the TOML spec requires (short forms, else ``\\uXXXX``), so any
    string a scenario holds reads back as itself."""
    out = []
    for c in v:
        if c in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[c])
        elif c < " " or c == "\x7f":
            out.append(f"\\u{ord(c):04X}")
        elif "\ud800" <= c <= "\udfff":  # not a Unicode scalar value: TOML cannot hold it
            raise ValueError(f"cannot write the lone surrogate U+{ord(c):04X} as TOML")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(e) for e in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def to_toml(data: Mapping[str, Any], _prefix: str = "") -> str:
    """Write nested tables of scalars and lists as TOML (what ``scenario.toml`` holds)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    for k, v in data.items():
        if isinstance(v, Mapping):
            name = f"{_prefix}{k}"
            body = to_toml(v, name + ".")
            lines.append(f"\n[{name}]\n{body}" if body else f"\n[{name}]")
    return "\n".join(lines).strip("\n")
