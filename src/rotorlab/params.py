"""Vehicle parameters and model options: frozen, validated dataclasses with units, presets
shipped as TOML files inside the package, and packing into the kernels' flat vector.

Every key of a preset maps onto a field here; a missing key, an unknown key or an impossible
value raises :class:`~rotorlab.errors.ConfigError` naming the file and the key. Built from
Python, every dataclass checks itself in ``__post_init__`` and raises the same one-line
``ConfigError`` with the class name as its source (``VehicleParams: mass: must be positive,
got -1``); numbers may be Python or numpy scalars and are stored as ``float``.
"""

from __future__ import annotations

import math
import sys
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import layout as L
from . import validation as V
from .errors import ConfigError
from .geometry import LAYOUTS, RotorGeometry, layout_geometry

# --------------------------------------------------------------------------- vehicle


@dataclass(frozen=True)
class MotorParams:
    """DC motor of paper 1 eq. 13: ``dn/dt = b V - beta0 - beta1 n - beta2 n^2``.

    Attributes:
        b: input gain, rad/s^2 per V.  beta0: friction, rad/s^2.  beta1: 1/s.
        beta2: rad^-1.  voltage_max: supply voltage limit, V.

    ``b`` and ``voltage_max`` must be positive, the betas non-negative (as in a preset).
    """

    b: float
    beta0: float
    beta1: float
    beta2: float
    voltage_max: float

    def __post_init__(self) -> None:
        src = type(self).__name__
        for name in MOTOR_POSITIVE + MOTOR_NON_NEGATIVE:
            V.store(self, name, V.real(src, name, getattr(self, name),
                                       positive=name in MOTOR_POSITIVE,
                                       nonneg=name in MOTOR_NON_NEGATIVE))


MOTOR_POSITIVE = ("b", "voltage_max")
MOTOR_NON_NEGATIVE = ("beta0", "beta1", "beta2")


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of one vehicle, SI units.

    Attributes:
        name: preset name.
        mass: total mass m, kg.
        g: gravity, m/s^2 (acts along +z of NED).
        ixx, iyy, izz: principal moments of inertia about body x, y, z (FRD), kg m^2.
        k_f: thrust coefficient, N/(rad/s)^2 (paper 1 ``K_p``).
        k_m: drag-torque coefficient, N m/(rad/s)^2 (paper 1 ``K_d``).
        j_rotor: rotor inertia about its spin axis, kg m^2 (paper 1 ``J_r``, paper 2 ``J_p``).
        j_tilt: inertia of a tilting rotor group about its arm, kg m^2 (paper 2 ``J_alpha``).
        geometry: rotor layout (arm length in m, arm angles in rad, spin signs).
        layout: name of the layout in :data:`rotorlab.geometry.LAYOUTS`.
        rotor_speed_max: rotor speed limit, rad/s.
        tilt_max: tilt-angle limit, rad (0 for fixed rotors).
        tilt_rate_max: tilt-rate limit of the servos, rad/s.
        rotor_tau: time constant of the first-order rotor model, s.
        servo_tau: time constant of the first-order servo model, s.
        servo_wn, servo_zeta: natural frequency (rad/s) and damping of the second-order servo.
        motor: DC motor constants, or ``None`` when the vehicle has none.
        source: where the numbers come from.

    Checked on construction as a preset is, with one difference: ``k_f`` and ``k_m`` may be
    zero here (a plant without rotor thrust and drag, which the conservation tests use; a
    preset file needs them positive). ``j_rotor``, ``j_tilt`` and ``tilt_max`` must not be
    negative (``tilt_max`` below pi/2), every other number must be positive; ``layout`` must
    name an entry of ``LAYOUTS``.
    """

    name: str
    mass: float
    g: float
    ixx: float
    iyy: float
    izz: float
    k_f: float
    k_m: float
    j_rotor: float
    j_tilt: float
    geometry: RotorGeometry
    layout: str
    rotor_speed_max: float
    tilt_max: float
    tilt_rate_max: float
    rotor_tau: float
    servo_tau: float
    servo_wn: float
    servo_zeta: float
    motor: MotorParams | None = None
    source: str = ""

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.text(src, "name", self.name)
        V.text(src, "source", self.source)
        for name in VEHICLE_POSITIVE + VEHICLE_NON_NEGATIVE:
            V.store(self, name, V.real(src, name, getattr(self, name),
                                       positive=name in VEHICLE_POSITIVE,
                                       nonneg=name in VEHICLE_NON_NEGATIVE))
        V.real(src, "tilt_max", self.tilt_max, below=math.pi / 2,
               below_text="pi/2 rad (90 deg)")
        V.instance(src, "geometry", self.geometry, RotorGeometry, "a RotorGeometry")
        V.choice(src, "layout", self.layout, LAYOUTS)
        if self.motor is not None:
            V.instance(src, "motor", self.motor, MotorParams, "a MotorParams or None")

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at which four vertical rotors carry the weight, rad/s."""
        return math.sqrt(self.mass * self.g / (4.0 * self.k_f))

    @property
    def inertia(self) -> np.ndarray:
        """Inertia matrix ``diag(ixx, iyy, izz)``, kg m^2."""
        return np.diag([self.ixx, self.iyy, self.izz])

    @property
    def arm_length(self) -> float:
        """Arm length ``l``, m."""
        return self.geometry.arm_length

    def with_values(self, **changes: Any) -> "VehicleParams":
        """A copy with some fields changed; ``arm_length`` (m) changes the geometry. Every
        value is checked as on construction (``ConfigError``)."""
        if "arm_length" in changes:
            g = self.geometry
            try:
                changes["geometry"] = RotorGeometry(changes.pop("arm_length"), g.arm_angles,
                                                    g.spins)
            except ConfigError as e:  # name the argument the caller gave
                raise ConfigError(type(self).__name__, "arm_length", e.problem) from None
        return replace(self, **changes)


VEHICLE_POSITIVE = ("mass", "g", "ixx", "iyy", "izz", "rotor_speed_max", "tilt_rate_max",
                    "rotor_tau", "servo_tau", "servo_wn", "servo_zeta")
VEHICLE_NON_NEGATIVE = ("k_f", "k_m", "j_rotor", "j_tilt", "tilt_max")


# --------------------------------------------------------------------------- model options

MODEL_VARIANTS = ("full", "simplified")


@dataclass(frozen=True)
class ModelOptions:
    """Which terms the plant includes and how the actuators behave.

    Attributes:
        variant: ``"full"`` (Newton-Euler rigid body with quaternion kinematics) or
            ``"simplified"`` (the papers' eq. 9: small-angle kinematics ``dTheta/dt = Omega``,
            attitude integrated from the Euler rates).
        rigid_coupling: include ``omega x I omega`` (paper 1 eq. 9 keeps it, paper 2 eq. 9
            drops it).
        gyroscopic: include the rotors' gyroscopic torque (``J_r`` / ``J_p``).
        servo_reaction: include the tilt servos' reaction torque ``-J_alpha d2alpha/dt2``.
        rotor_model: ``"ideal"``, ``"first_order"`` or ``"dc_motor"``.
        servo_model: ``"ideal"``, ``"first_order"`` or ``"second_order"``.
        motor_speed_gain: proportional gain of the rotor-speed loop that drives the DC motor,
            V per rad/s, on top of the steady-state inversion (0: inversion alone).
        rotor_group_inertia: the exact rotor groups (docs/equations.md): the tilt-dependent
            inertia ``I(alpha)``, the tilt groups' gyroscopic term, the rotors'
            ``J_p (e_z . omega)`` momentum and ``J_p dn/dt`` reaction. ``ixx, iyy, izz`` are
            then the whole vehicle's with every tilt at zero. Off by default.

    A name outside the lists above, a flag that is not a boolean or a negative or non-finite
    gain raises ``ConfigError``; so does ``rotor_group_inertia`` with the ``simplified``
    variant or with ``rigid_coupling``, ``gyroscopic`` or ``servo_reaction`` off (the exact
    model is the whole angular-momentum balance, not one term of it).
    """

    variant: str = "full"
    rigid_coupling: bool = True
    gyroscopic: bool = True
    servo_reaction: bool = True
    rotor_model: str = "ideal"
    servo_model: str = "ideal"
    motor_speed_gain: float = 0.05
    rotor_group_inertia: bool = False

    def __post_init__(self) -> None:
        src = type(self).__name__
        V.choice(src, "variant", self.variant, MODEL_VARIANTS)
        for name in ("rigid_coupling", "gyroscopic", "servo_reaction", "rotor_group_inertia"):
            V.store(self, name, V.flag(src, name, getattr(self, name)))
        if self.rotor_group_inertia:
            if self.variant != "full":
                raise ConfigError(src, "rotor_group_inertia", "needs variant 'full' (the "
                                  f"exact rotor groups have no small-angle form), got "
                                  f"{self.variant!r}")
            off = [k for k in ("rigid_coupling", "gyroscopic", "servo_reaction")
                   if not getattr(self, k)]
            if off:
                raise ConfigError(src, "rotor_group_inertia", f"needs {' and '.join(off)} "
                                  "on (the exact model is the whole angular-momentum "
                                  "balance)")
        V.choice(src, "rotor_model", self.rotor_model, L.ROTOR_MODELS)
        V.choice(src, "servo_model", self.servo_model, L.SERVO_MODELS)
        V.store(self, "motor_speed_gain",
                V.real(src, "motor_speed_gain", self.motor_speed_gain, nonneg=True))


def pack(vehicle: VehicleParams, model: ModelOptions) -> np.ndarray:
    """The kernels' flat parameter vector (layout ``rotorlab.layout.PARAM_NAMES``).

    Raises ``ConfigError`` when the two do not fit together: ``rotor_model="dc_motor"``
    needs a vehicle with a ``motor``."""
    V.instance("pack", "vehicle", vehicle, VehicleParams, "a VehicleParams")
    V.instance("pack", "model", model, ModelOptions, "a ModelOptions")
    if model.rotor_model == "dc_motor" and vehicle.motor is None:
        raise ConfigError("ModelOptions", "rotor_model",
                          f"'dc_motor' needs a vehicle with a motor; {vehicle.name!r} has none "
                          "(VehicleParams.motor is None)")
    P = np.zeros(L.NP)
    g = vehicle.geometry
    P[L.P_MASS], P[L.P_G] = vehicle.mass, vehicle.g
    P[L.P_IXX], P[L.P_IYY], P[L.P_IZZ] = vehicle.ixx, vehicle.iyy, vehicle.izz
    P[L.P_KF], P[L.P_KM], P[L.P_ARM] = vehicle.k_f, vehicle.k_m, g.arm_length
    P[L.P_JR], P[L.P_JA] = vehicle.j_rotor, vehicle.j_tilt
    P[L.P_ARM_ANGLE0:L.P_ARM_ANGLE0 + 4] = g.arm_angles
    P[L.P_SPIN0:L.P_SPIN0 + 4] = g.spins
    P[L.P_NMAX], P[L.P_TILT_MAX] = vehicle.rotor_speed_max, vehicle.tilt_max
    P[L.P_TILT_RATE_MAX] = vehicle.tilt_rate_max
    if vehicle.motor is not None:
        m = vehicle.motor
        P[L.P_MB], P[L.P_MBETA0], P[L.P_MBETA1], P[L.P_MBETA2] = m.b, m.beta0, m.beta1, m.beta2
        P[L.P_VMAX] = m.voltage_max
    P[L.P_MKW] = model.motor_speed_gain
    P[L.P_ROTOR_TAU], P[L.P_SERVO_TAU] = vehicle.rotor_tau, vehicle.servo_tau
    P[L.P_SERVO_WN], P[L.P_SERVO_ZETA] = vehicle.servo_wn, vehicle.servo_zeta
    P[L.P_SMALL_ANGLE] = 1.0 if model.variant == "simplified" else 0.0
    P[L.P_RIGID_COUPLING] = float(model.rigid_coupling)
    P[L.P_GYRO] = float(model.gyroscopic)
    P[L.P_SERVO_REACTION] = float(model.servo_reaction)
    P[L.P_ROTOR_MODEL] = L.ROTOR_MODELS[model.rotor_model]
    P[L.P_SERVO_MODEL] = L.SERVO_MODELS[model.servo_model]
    P[L.P_ROTOR_GROUP] = float(model.rotor_group_inertia)
    if model.rotor_group_inertia:
        ib = np.linalg.eigvalsh(base_inertia(vehicle)).min()
        if not ib > 0.0:
            raise ConfigError("ModelOptions", "rotor_group_inertia",
                              f"{vehicle.name!r}: ixx, iyy, izz leave no inertia for the "
                              f"body without its rotor groups (j_tilt, j_rotor too large; "
                              f"smallest principal moment {ib:g} kg m^2)")
    return derive(P)


def base_inertia(vehicle: VehicleParams) -> np.ndarray:
    """``I_b``, kg m^2: the inertia about the centre of mass of everything but the tilt
    groups' ``J_alpha`` and the rotors' ``J_p`` (their masses included), by the convention
    of ``ModelOptions.rotor_group_inertia``: ``diag(ixx, iyy, izz)`` is the whole vehicle
    with every tilt at zero, so
    ``I_b = diag(ixx, iyy, izz) - sum_i (J_alpha e_x,i e_x,i^T + J_p e_z e_z^T)``."""
    a = np.asarray(vehicle.geometry.arm_angles)
    ex = np.stack([np.cos(a), np.sin(a), np.zeros(4)], axis=1)
    return (vehicle.inertia - vehicle.j_tilt * ex.T @ ex
            - 4.0 * vehicle.j_rotor * np.diag([0.0, 0.0, 1.0]))


def derive(P: np.ndarray) -> np.ndarray:
    """Fill the derived slots (``layout.DERIVED0:NP``) of a packed parameter vector or of
    each row of a ``(B, NP)`` array, in place, from the arm angles: their cosines and sines,
    so the hot loop needs no trig for them. Returns ``P``."""
    a = P[..., L.P_ARM_ANGLE0:L.P_ARM_ANGLE0 + 4]
    P[..., L.P_ARM_COS0:L.P_ARM_COS0 + 4] = np.cos(a)
    P[..., L.P_ARM_SIN0:L.P_ARM_SIN0 + 4] = np.sin(a)
    return P


# --------------------------------------------------------------------------- TOML loading

UNITS: dict[str, str] = {
    "mass": "kg", "g": "m/s^2", "ixx": "kg m^2", "iyy": "kg m^2", "izz": "kg m^2",
    "k_f": "N/(rad/s)^2", "k_m": "N m/(rad/s)^2", "j_rotor": "kg m^2", "j_tilt": "kg m^2",
    "arm_length": "m", "layout": "", "rotor_speed_max": "rad/s", "tilt_max_deg": "deg",
    "tilt_rate_max": "rad/s", "rotor_tau": "s", "servo_tau": "s", "servo_wn": "rad/s",
    "servo_zeta": "-", "b": "rad/s^2/V", "beta0": "rad/s^2", "beta1": "1/s",
    "beta2": "1/rad", "voltage_max": "V",
}
"""Unit of every preset key (SI; ``_deg`` keys in degrees)."""

_POSITIVE = ("mass", "g", "ixx", "iyy", "izz", "k_f", "k_m", "arm_length",
             "rotor_speed_max", "tilt_rate_max", "rotor_tau", "servo_tau", "servo_wn",
             "servo_zeta")
_NON_NEGATIVE = ("j_rotor", "j_tilt", "tilt_max_deg")
_VEHICLE_KEYS = _POSITIVE + _NON_NEGATIVE + ("layout",)
_MOTOR_KEYS = ("b", "beta0", "beta1", "beta2", "voltage_max")
_PRESET_TOP = ("name", "description", "source", "vehicle", "motor")


def check_number(src: str, key: str, value: Any, *, positive: bool = False,
                 nonneg: bool = False) -> float:
    """A finite number from a TOML value (positive or non-negative if asked), else a
    ``ConfigError`` naming ``src`` and ``key`` (``validation.real``)."""
    return V.real(src, key, value, positive=positive, nonneg=nonneg)


def _number(src: str, key: str, value: Any, *, positive: bool) -> float:
    return check_number(src, key, value, positive=positive, nonneg=not positive)


def check_keys(src: str, prefix: str, table: Mapping[str, Any], allowed: tuple[str, ...],
               required: tuple[str, ...] = ()) -> None:
    """Reject unknown and missing keys of one TOML table, naming ``prefix.key``."""
    for k in table:
        if k not in allowed:
            raise ConfigError(src, prefix + k, f"unknown key (allowed: {', '.join(allowed)})")
    for k in required:
        if k not in table:
            raise ConfigError(src, prefix + k, "missing key")


def vehicle_from_dict(data: Mapping[str, Any], src: str) -> VehicleParams:
    """Build and validate a :class:`VehicleParams` from a preset's parsed TOML."""
    check_keys(src, "", data, _PRESET_TOP, ("name", "vehicle"))
    veh = data["vehicle"]
    if not isinstance(veh, Mapping):
        raise ConfigError(src, "vehicle", "must be a table")
    check_keys(src, "vehicle.", veh, _VEHICLE_KEYS, _VEHICLE_KEYS)
    v = {k: _number(src, "vehicle." + k, veh[k], positive=True) for k in _POSITIVE}
    v.update({k: _number(src, "vehicle." + k, veh[k], positive=False) for k in _NON_NEGATIVE})
    lay = veh["layout"]
    if lay not in LAYOUTS:
        raise ConfigError(src, "vehicle.layout",
                          f"unknown layout {lay!r} (known: {', '.join(LAYOUTS)})")
    if v["tilt_max_deg"] >= 90.0:
        raise ConfigError(src, "vehicle.tilt_max_deg", "must be below 90 deg")
    motor = None
    if "motor" in data:
        mt = data["motor"]
        if not isinstance(mt, Mapping):
            raise ConfigError(src, "motor", "must be a table")
        check_keys(src, "motor.", mt, _MOTOR_KEYS, _MOTOR_KEYS)
        mv = {k: _number(src, "motor." + k, mt[k], positive=k in ("b", "voltage_max"))
              for k in _MOTOR_KEYS}
        with _as_toml_key(src, "motor."):
            motor = MotorParams(**mv)
    with _as_toml_key(src, "vehicle."):
        geometry = layout_geometry(lay, v["arm_length"])
        return VehicleParams(
            name=str(data["name"]), mass=v["mass"], g=v["g"], ixx=v["ixx"], iyy=v["iyy"],
            izz=v["izz"], k_f=v["k_f"], k_m=v["k_m"], j_rotor=v["j_rotor"],
            j_tilt=v["j_tilt"], geometry=geometry, layout=lay,
            rotor_speed_max=v["rotor_speed_max"], tilt_max=math.radians(v["tilt_max_deg"]),
            tilt_rate_max=v["tilt_rate_max"], rotor_tau=v["rotor_tau"],
            servo_tau=v["servo_tau"], servo_wn=v["servo_wn"], servo_zeta=v["servo_zeta"],
            motor=motor, source=str(data.get("source", "")))


# dataclass field -> the preset key that sets it, where the two names differ
_FIELD_TO_TOML = {"tilt_max": "tilt_max_deg", "arm_angles": "layout", "spins": "layout",
                  "geometry": "layout", "name": "name", "source": "source"}
_TOP_LEVEL = ("name", "source")


@contextmanager
def _as_toml_key(src: str, prefix: str) -> Iterator[None]:
    """Re-raise a ``ConfigError`` of a dataclass constructor (source: the class name) as one
    naming the preset ``src`` and its TOML key ``prefix + key``. The TOML checks run first;
    this catches what only the dataclasses check, so the user still sees file and key."""
    try:
        yield
    except ConfigError as e:
        if e.source not in ("MotorParams", "VehicleParams", "RotorGeometry",
                            "layout_geometry"):
            raise
        field = e.key.split("[", 1)[0]
        key = _FIELD_TO_TOML.get(field, field)
        if e.source == "layout_geometry":
            key = "layout"
        raise ConfigError(src, key if key in _TOP_LEVEL else prefix + key,
                          e.problem) from None


def vehicle_to_dict(v: VehicleParams) -> dict[str, Any]:
    """Inverse of :func:`vehicle_from_dict` (what ``scenario.toml`` and ``params`` show)."""
    d: dict[str, Any] = {"name": v.name, "source": v.source, "vehicle": {
        "mass": v.mass, "g": v.g, "ixx": v.ixx, "iyy": v.iyy, "izz": v.izz, "k_f": v.k_f,
        "k_m": v.k_m, "j_rotor": v.j_rotor, "j_tilt": v.j_tilt,
        "arm_length": v.geometry.arm_length, "layout": v.layout,
        "rotor_speed_max": v.rotor_speed_max, "tilt_max_deg": math.degrees(v.tilt_max),
        "tilt_rate_max": v.tilt_rate_max, "rotor_tau": v.rotor_tau,
        "servo_tau": v.servo_tau, "servo_wn": v.servo_wn, "servo_zeta": v.servo_zeta}}
    if v.motor is not None:
        d["motor"] = {f.name: getattr(v.motor, f.name) for f in fields(v.motor)}
    return d


def preset_names() -> list[str]:
    """Names of the presets shipped in ``rotorlab/presets``."""
    files = resources.files("rotorlab") / "presets"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


MAX_NESTING = 16
"""Deepest nesting of tables and arrays a TOML input may have (a scenario needs 3)."""


def read_toml(name_or_path: str, folder: str, what: str, builtin_what: str, file_key: str,
              builtin_key: str) -> tuple[dict[str, Any], str]:
    """Parsed TOML of a file path (a name ending in ``.toml`` or an existing path) or of a
    built-in ``rotorlab/<folder>/<name>.toml``, and its source name for error lines.

    Whatever the file system or the file's bytes do (no permission, a folder, a name too
    long, not UTF-8, not TOML, numbers or nesting beyond what Python reads), the result is
    this or a :class:`ConfigError`.
    """
    try:
        path = Path(name_or_path)
        if path.suffix == ".toml" or path.exists():
            src = str(path)
            if path.is_dir():
                raise ConfigError(src, file_key, f"is a folder, not a {what} file")
            if not path.is_file():
                raise ConfigError(src, file_key, f"no such {what} file")
            data = path.read_bytes()
        else:
            folder_res = resources.files("rotorlab") / folder
            res = folder_res / f"{name_or_path}.toml"
            if not res.is_file():
                known = sorted(p.name[:-5] for p in folder_res.iterdir()
                               if p.name.endswith(".toml"))
                raise ConfigError(name_or_path, builtin_key,
                                  f"no such {builtin_what} (known: {', '.join(known)})")
            src, data = f"{folder}/{name_or_path}.toml", res.read_bytes()
    except OSError as e:  # no permission, name too long, a loop of links, ...
        raise ConfigError(name_or_path, file_key,
                          f"cannot read the {what} file: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ConfigError(src, "(file)", f"is not UTF-8 text (TOML must be): byte "
                          f"0x{data[e.start]:02x} on line {line}") from None
    return parse_toml(text, src, "(syntax)"), src


def parse_toml(text: str, src: str, key: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, or a :class:`ConfigError` naming ``src`` and ``key``
    (``key`` for a syntax error; the dotted key for one nested too deeply)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(src, key, str(e)) from None
    except RecursionError:  # tomllib recurses once per level of [[[...]]] or {a = {...}}
        raise ConfigError(src, key, f"arrays or tables nested deeper than {MAX_NESTING} "
                          "levels") from None
    except ValueError as e:  # int("1" * 5000): Python reads at most 4300 digits
        problem = str(e).split(";")[0]
        if "integer string conversion" in problem:
            problem = (f"an integer has more digits than Python reads "
                       f"({sys.get_int_max_str_digits()}); the largest number is about "
                       "1.8e308")
        raise ConfigError(src, key, problem) from None
    check_nesting(src, data)
    return data


def check_nesting(src: str, data: Any, prefix: str = "") -> None:
    """Reject tables and arrays nested deeper than :data:`MAX_NESTING` (the validation and
    ``copy.deepcopy`` recurse into them), naming the dotted key of the first one."""
    nested = (dict, list)
    stack: list[tuple[Any, str, int]] = [(data, prefix, 0)] if isinstance(data, nested) else []
    while stack:  # holds only tables and arrays (a million numbers are not pushed)
        node, key, depth = stack.pop()
        if depth > MAX_NESTING:
            raise ConfigError(src, key or "(file)", f"arrays or tables nested deeper than "
                              f"{MAX_NESTING} levels")
        if isinstance(node, dict):
            stack.extend((v, f"{key}.{k}" if key else str(k), depth + 1)
                         for k, v in node.items() if isinstance(v, nested))
        else:
            stack.extend((v, key, depth + 1) for v in node if isinstance(v, nested))


def preset_dict(name: str) -> tuple[dict[str, Any], str]:
    """Parsed TOML of a shipped preset or a preset file path, and its source name."""
    return read_toml(name, "presets", "preset", "preset", "vehicle", "vehicle")


def load_preset(name: str) -> VehicleParams:
    """Load a shipped preset (``paper1``, ``paper2``) or a preset TOML file by path."""
    data, src = preset_dict(name)
    return vehicle_from_dict(data, src)


def inertia_warnings(v: VehicleParams) -> list[str]:
    """Physical-plausibility notes that are not errors (a printed paper value may break them)."""
    out = []
    i = sorted((v.ixx, v.iyy, v.izz))
    if i[0] + i[1] < i[2]:
        out.append(f"inertia breaks the triangle inequality ({i[0]:g} + {i[1]:g} < {i[2]:g}): "
                   "no rigid body has it")
    return out
