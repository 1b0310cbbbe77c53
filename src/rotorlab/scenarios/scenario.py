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
import dataclasses
import functools
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from .. import config as cfg
from ..control.base import CONTROLLERS
from ..control.constrained import Allocation
from ..disturbances.base import DISTURBANCES
from ..errors import ConfigError
from ..params import (ModelOptions, VehicleParams, check_keys, check_nesting, check_number,
                      parse_toml, preset_dict,
                      read_toml, vehicle_from_dict, vehicle_to_dict)
from ..references.base import REFERENCES
from ..sensors import Sensors
from .objects import MAX_COUNT, Initial, Limits, Metrics, Output, Scenario

_TOP = ("name", "description", "base", "vehicle", "duration", "dt", "control_rate",
        "vehicle_overrides", "model", "controller", "reference", "disturbances", "initial",
        "limits", "metrics", "output", "allocation", "sensors", "notes")
_VEH_OVERRIDE = ("mass", "g", "ixx", "iyy", "izz", "k_f", "k_m", "j_rotor", "j_tilt",
                 "arm_length", "rotor_speed_max", "tilt_max_deg", "tilt_rate_max",
                 "rotor_tau", "servo_tau", "servo_wn", "servo_zeta")

__all__ = ["MAX_COUNT", "Initial", "Limits", "Metrics", "Output", "Scenario", "builtin_flying",
           "builtin_names",
           "load_raw", "load_scenario", "parse_set", "resolve", "resolved_tables",
           "scenario_with", "to_toml"]


# ----------------------------------------------------------------------------- loading


def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""
    files = resources.files("rotorlab") / "scenarios"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


@functools.lru_cache(maxsize=None)
def _builtin(name: str) -> Scenario:
    return load_scenario(name)


def builtin_flying(controller: str, kind: str, *, first: tuple[str, ...] = (),
                   level_start: bool = False, moving_setpoint: bool = False
                   ) -> Scenario | None:
    """The first built-in scenario (those named in ``first``, then all in name order) that
    flies controller ``controller`` on a vehicle of kind ``kind`` (``"tilt_rotor"`` or
    ``"conventional"``), optionally starting level and flying to a setpoint away from the
    origin; ``None`` if there is none. Each built-in scenario is loaded once a process."""
    from ..control.base import vehicle_kind

    for n in (*first, *builtin_names()):
        s = _builtin(n)
        if s.controller_kind != controller or vehicle_kind(s.vehicle) != kind:
            continue
        if level_start and any(s.initial.attitude):
            continue
        if moving_setpoint and not (s.reference_kind == "setpoint" and any(
                p != 0.0 for p in getattr(s.reference, "position", ()))):
            continue
        return s
    return None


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
    given: dict[str, str] = {}  # dotted key -> the command-line source that set it
    for item in sets:
        k, v = parse_set(item)
        if k == "base":
            raise ConfigError("--set", "base", "inheritance cannot be set from the command "
                              "line: write `base = ...` in a scenario file")
        _set_path(raw, k, v, "--set")
        given[k] = "--set"
    for k, v in (("duration", duration), ("dt", dt)):
        if v is not None:
            raw[k] = v
            given[k] = f"--{k}"
    try:
        return resolve(raw, src)
    except ConfigError as e:
        if e.source in (src, f"{src} (vehicle_overrides)"):
            blame = _given_source(e.key, given)
            if blame is not None:
                raise ConfigError(blame, e.key, e.problem) from None
        raise


def _given_source(key: str, given: Mapping[str, str]) -> str | None:
    """The command-line source of the value a problem at ``key`` is about: the option that
    set ``key`` itself, a table holding it (``--set controller={...}``) or an entry of it
    (``controller.q_position[2]``); the latest option wins, as it did when applied."""
    found = None
    for k, source in given.items():
        if key == k or key.startswith((k + ".", k + "[")):
            found = source
    return found


# ----------------------------------------------------------------------------- validation


def _table(src: str, raw: Mapping[str, Any], key: str) -> dict[str, Any]:
    t = raw.get(key, {})
    if not isinstance(t, dict):
        raise ConfigError(src, key, "must be a table")
    return t


def _vehicle(raw: Mapping[str, Any], src: str) -> tuple[VehicleParams, str]:
    """The vehicle: a preset (name or path) or an inline table, then ``vehicle_overrides``;
    and the preset's name (empty for an inline vehicle)."""
    spec = raw.get("vehicle")
    over = _table(src, raw, "vehicle_overrides")
    check_keys(src, "vehicle_overrides.", over, _VEH_OVERRIDE)
    if isinstance(spec, dict):       # inline: what scenario.toml holds for a Python vehicle
        data = {k: v for k, v in spec.items() if k in ("name", "source", "motor")}
        data["vehicle"] = {k: v for k, v in spec.items() if k not in data}
        data.setdefault("name", "inline")
        name, psrc = "", f"{src} (vehicle)"
    elif isinstance(spec, str):
        if not spec.strip():
            raise ConfigError(src, "vehicle", "is empty: give a preset name (e.g. \"paper2\"), "
                              "a preset file or a table")
        name = spec
        beside = Path(src).parent / spec
        if spec.endswith(".toml") and not Path(spec).is_absolute() and beside.is_file():
            spec = str(beside)  # a preset path is relative to the scenario file
        try:
            data, psrc = preset_dict(spec)
        except ConfigError as e:
            if e.source not in (spec, str(Path(spec))):  # found, but the file is broken
                raise
            # not found, a folder, unreadable: the scenario's "vehicle" key named it
            raise ConfigError(src, "vehicle", f"{name!r}: {e.problem}") from None
    else:
        raise ConfigError(src, "vehicle", "missing preset name (e.g. \"paper2\") or table")
    data = copy.deepcopy(data)
    if over:
        if not isinstance(data.get("vehicle"), dict):
            raise ConfigError(psrc, "vehicle", "must be a table")
        data["vehicle"].update(over)
    if not over:
        return vehicle_from_dict(data, psrc), name
    try:
        return vehicle_from_dict(data, f"{src} (vehicle_overrides)"), name
    except ConfigError as e:
        # a value the overrides gave is named as the key that gave it
        field = e.key[len("vehicle."):] if e.key.startswith("vehicle.") else ""
        if field.split("[", 1)[0] in over:
            raise ConfigError(src, "vehicle_overrides." + field, e.problem) from None
        raise


def _typed(raw: Mapping[str, Any], src: str, key: str, registry: Any,
           default: str | None) -> tuple[Any, Any]:
    t = _table(src, raw, key)
    kind = t.get("type", default)
    spec = registry.get(kind, src, f"{key}.type")
    return spec, cfg.from_table(spec.config, t, src, key + ".", skip=("type",))


def _disturbances(raw: Mapping[str, Any], src: str) -> tuple[Any, ...]:
    items = raw.get("disturbances", [])
    if not isinstance(items, list):
        raise ConfigError(src, "disturbances", "must be an array of tables "
                          "([[disturbances]])")
    out = []
    for i, t in enumerate(items):
        key = f"disturbances[{i}]"
        if not isinstance(t, dict):
            raise ConfigError(src, key, "must be a table")
        spec = DISTURBANCES.get(t.get("type"), src, f"{key}.type")
        out.append(cfg.from_table(spec.config, t, src, key + ".", skip=("type",)))
    return tuple(out)


def _prefix_of(owner: str, sc_parts: Mapping[str, Any]) -> tuple[str, type | None]:
    # the TOML table (and config class) of a class whose __post_init__ found the problem
    for prefix, obj in sc_parts.items():
        if type(obj).__name__ == owner:
            return prefix, type(obj)
    return "", None


def _remap(e: ConfigError, src: str, parts: Mapping[str, Any]) -> ConfigError:
    """A problem found by an object's own checks, named as the file's key."""
    if e.source == "Scenario":
        return ConfigError(src, e.key, e.problem)
    prefix, cls = _prefix_of(e.source, parts)
    if cls is None:
        return e
    key = e.key
    if dataclasses.is_dataclass(cls):
        for f in dataclasses.fields(cls):
            if key == f.name or key.startswith(f.name + "["):
                key = cfg.toml_key(f) + key[len(f.name):]
    return ConfigError(src, prefix + key, e.problem)


def resolve(raw: dict[str, Any], src: str) -> Scenario:
    """Validate a scenario's TOML tables and build the :class:`Scenario`."""
    check_keys(src, "", raw, _TOP)
    for k in ("name", "vehicle", "duration", "controller"):
        if k not in raw:
            raise ConfigError(src, k, "missing key")
    for k in ("notes", "name", "description"):
        if not isinstance(raw.get(k, ""), str):
            raise ConfigError(src, k, "must be a string")
    vehicle, preset = _vehicle(raw, src)
    model = cfg.from_table(ModelOptions, _table(src, raw, "model"), src, "model.")
    cspec, controller = _typed(raw, src, "controller", CONTROLLERS, None)
    cspec.check_vehicle(vehicle, src, "controller.type")
    _, reference = _typed(raw, src, "reference", REFERENCES, "setpoint")
    parts: dict[str, Any] = {
        "model.": model, "controller.": controller, "reference.": reference,
        "initial.": cfg.from_table(Initial, _table(src, raw, "initial"), src, "initial."),
        "limits.": cfg.from_table(Limits, _table(src, raw, "limits"), src, "limits."),
        "metrics.": cfg.from_table(Metrics, _table(src, raw, "metrics"), src, "metrics."),
        "output.": cfg.from_table(Output, _table(src, raw, "output"), src, "output."),
        "allocation.": cfg.from_table(Allocation, _table(src, raw, "allocation"), src,
                                      "allocation."),
        "sensors.": cfg.from_table(Sensors, _table(src, raw, "sensors"), src, "sensors."),
    }
    disturbances = _disturbances(raw, src)
    for i, d in enumerate(disturbances):
        parts[f"disturbances[{i}]."] = d
    timing = {k: cfg._number(src, k, raw[k]) for k in ("duration", "dt", "control_rate")
              if k in raw}
    try:
        return Scenario(
            vehicle=vehicle, model=model, controller=controller, reference=reference,
            disturbances=disturbances, initial=parts["initial."], limits=parts["limits."],
            metrics=parts["metrics."], output=parts["output."],
            allocation=parts["allocation."], sensors=parts["sensors."], **timing,
            name=str(raw["name"]), description=str(raw.get("description", "")),
            notes=str(raw.get("notes", "")), vehicle_source=preset)
    except ConfigError as e:
        raise _remap(e, src, parts) from None


def resolved_tables(sc: Scenario) -> dict[str, Any]:
    """Every setting of the scenario, defaults and vehicle values included: loading this
    back (``scenario.toml``) repeats the run exactly."""
    v = sc.vehicle
    d: dict[str, Any] = {"name": sc.name, "description": sc.description}
    if sc.notes:
        d["notes"] = sc.notes
    d.update({"duration": sc.duration, "dt": sc.dt, "control_rate": sc.control_rate})
    vd = vehicle_to_dict(v)
    try:
        from_preset = vehicle_from_dict(preset_dict(sc.vehicle_source)[0], "") if (
            sc.vehicle_source) else None
    except ConfigError:
        from_preset = None
    if from_preset is not None and (from_preset.layout, from_preset.motor,
                                    from_preset.geometry.arm_angles) == (
                                        v.layout, v.motor, v.geometry.arm_angles):
        d["vehicle"] = sc.vehicle_source
        d["vehicle_overrides"] = {k: (math.degrees(v.tilt_max) if k == "tilt_max_deg" else
                                      v.arm_length if k == "arm_length" else getattr(v, k))
                                  for k in _VEH_OVERRIDE}
    else:                                  # a vehicle of its own: written out whole
        inline = {"name": vd["name"], "source": vd["source"], **vd["vehicle"]}
        if "motor" in vd:
            inline["motor"] = vd["motor"]
        d["vehicle"] = inline
    d["model"] = cfg.to_table(sc.model)
    d["controller"] = {"type": sc.controller_kind, **cfg.to_table(sc.controller)}
    d["reference"] = {"type": sc.reference_kind, **cfg.to_table(sc.reference)}
    if sc.disturbances:
        d["disturbances"] = [{"type": _dist_name(c), **cfg.to_table(c)}
                             for c in sc.disturbances]
    d["initial"] = cfg.to_table(sc.initial)
    d["limits"] = cfg.to_table(sc.limits)
    d["metrics"] = cfg.to_table(sc.metrics)
    d["output"] = {"sample_period": sc.sample_period}
    d["allocation"] = cfg.to_table(sc.allocation)
    if sc.sensors != Sensors():
        d["sensors"] = cfg.to_table(sc.sensors)
    return d


def _dist_name(config: Any) -> str:
    from ..disturbances.base import spec_of

    return spec_of(config).name


def scenario_with(sc: Scenario, sets: Mapping[str, Any]) -> Scenario:
    """``sc`` re-resolved from its own tables with dotted-key overrides (``with_values``)."""
    raw = resolved_tables(sc)
    for k, v in sets.items():
        _set_path(raw, k, v, "(override)")
    src = f"{sc.name} (override)"
    return resolve(raw, src)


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


def _tables(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(e, Mapping) for e in v)


def to_toml(data: Mapping[str, Any], _prefix: str = "") -> str:
    """Write nested tables of scalars and lists as TOML (what ``scenario.toml`` holds); a
    list of tables is an array of tables (``[[name]]``)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items()
             if not isinstance(v, Mapping) and not _tables(v)]
    for k, v in data.items():
        name = f"{_prefix}{k}"
        if isinstance(v, Mapping):
            body = to_toml(v, name + ".")
            lines.append(f"\n[{name}]\n{body}" if body else f"\n[{name}]")
        elif _tables(v):
            for item in v:
                body = to_toml(item, name + ".")
                lines.append(f"\n[[{name}]]\n{body}" if body else f"\n[[{name}]]")
    return "\n".join(lines).strip("\n")
