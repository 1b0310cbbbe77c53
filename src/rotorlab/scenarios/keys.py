"""The scenario file's reference: every key with its unit, default and allowed values,
generated from the declarations that loading and validation use, so that it cannot drift.

* Tables of config dataclasses (``[model]``, ``[controller]`` of each registered type,
  ``[reference]``, ``[[disturbances]]``, ``[initial]``, ``[limits]``, ``[metrics]``,
  ``[output]``) come from their fields (``config.describe``: key, type, unit, default) and
  the ``Attributes:`` section of the class docstring.
* The allowed values are asked of the validation itself: each key is set, alone, to a
  value of the wrong kind, to -1 and to 0, and the config's own ``__post_init__`` says
  whether it accepts them (a name that is not one of the choices is answered with the list
  of choices). Checks that relate two keys (``tracking_start`` below ``duration``, say) are
  in the key's description, not in this column.
* The vehicle's keys come from the preset reader's key lists and units (``rotorlab.params``),
  the top-level keys from the scenario reader's (``scenario._TOP``).

``rotorlab keys`` prints it; the documentation site's "Scenario file reference" page is it.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from typing import Any, Iterator

from .. import config as cfg
from .. import params as prm
from ..control.base import CONTROLLERS
from ..disturbances.base import DISTURBANCES
from ..errors import ConfigError
from ..geometry import LAYOUTS
from ..references.base import REFERENCES
from . import scenario as scn
from ..control.constrained import Allocation
from ..sensors import Sensors
from .objects import Initial, Limits, Metrics, Output, Scenario

_TOP_DOCS = {
    "name": ("string", "", "required", "the scenario's name (the output folder's default name)"),
    "description": ("string", "", '""', "one line shown by `rotorlab list`"),
    "notes": ("string", "", '""', "free text kept in the written scenario.toml"),
    "base": ("string", "", "none", "a built-in scenario name or a file (relative to this "
             "one) whose keys this file starts from; its tables are merged key by key"),
    "vehicle": ("string or table", "", "required", "a preset name (`rotorlab params NAME`), "
                "a preset file, or an inline table with the preset file's keys"),
    "vehicle_overrides": ("table", "", "none", "preset keys replaced for this scenario "
                          "(table below)"),
    "duration": ("float", "s", "required", "simulated time"),
    "dt": ("float", "s", None, "plant (RK4) step"),
    "control_rate": ("float", "Hz", "1 / dt", "controller updates per second; the command is "
                     "held in between (the control period must be a whole number of dt)"),
    "model": ("table", "", "", "which terms the plant includes (table below)"),
    "controller": ("table", "", "required", "a registered controller by `type` (tables "
                   "below)"),
    "reference": ("table", "", "type = \"setpoint\"", "a registered reference by `type`"),
    "disturbances": ("array of tables", "", "none", "`[[disturbances]]`, each a registered "
                     "disturbance by `type`"),
    "initial": ("table", "", "", "the initial state"),
    "limits": ("table", "", "", "when a run fails, and how actuators saturate"),
    "metrics": ("table", "", "", "how metrics.json is computed"),
    "output": ("table", "", "", "what is recorded"),
    "allocation": ("table", "", "", "how the controller's wrench becomes rotor speeds and "
                   "tilts (table below)"),
    "sensors": ("table", "", "none", "noise, bias and delay of what the controller measures "
                "(table below)"),
}
"""Top-level keys: (type, unit, default, description); the default ``None`` is read from
:class:`Scenario`."""

_BAD_NAME = "\x00not-a-choice"
_CHOICES = re.compile(r"must be one of (.*), got ")


@dataclasses.dataclass(frozen=True)
class Key:
    """One documented key: dotted name, type, unit, default (as written in a file), allowed
    values and description."""

    key: str
    type: str
    unit: str
    default: str
    allowed: str
    doc: str


@dataclasses.dataclass(frozen=True)
class Section:
    """One table of the file: its heading, a sentence about it and its keys."""

    title: str
    about: str
    keys: tuple[Key, ...]


_ENTRY = re.compile(r"(?:^|\n|(?<=\.) {2,})([A-Za-z_]\w*(?:, [A-Za-z_]\w*)*): +")


def _field_docs(cls: type) -> dict[str, str]:
    """Field name -> description, from the ``Attributes:`` (or ``Args:``) section of the
    class docstring (Google style: ``name: text``, continuation lines indented deeper;
    ``a, b: text`` documents both; two entries may share a line after a full stop and two
    spaces)."""
    lines = (cls.__doc__ or "").expandtabs().splitlines()
    for i, line in enumerate(lines):
        if line.strip() in ("Attributes:", "Args:"):
            break
    else:
        return {}
    base = len(line) - len(line.lstrip())
    indent, flat = None, ""
    for entry in lines[i + 1:]:
        if not entry.strip():
            continue
        ind = len(entry) - len(entry.lstrip())
        if ind <= base:
            break
        indent = ind if indent is None else indent
        flat += ("\n" if ind == indent else " ") + entry.strip()
    marks = list(_ENTRY.finditer(flat.lstrip("\n")))
    flat = flat.lstrip("\n")
    out: dict[str, str] = {}
    for m, nxt in zip(marks, marks[1:] + [None]):
        doc = flat[m.end():nxt.start() if nxt else len(flat)].strip()
        for n in m.group(1).split(", "):
            out[n] = doc
    return out


def _show(v: Any, deg: bool) -> str:
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        v = cfg.degrees_exact(v) if deg else v
        return "inf" if v == math.inf else repr(v)
    if isinstance(v, tuple):
        return "[" + ", ".join(_show(e, deg) for e in v) + "]"
    return str(v)


def _accepts(example: Any, name: str, value: Any) -> tuple[bool, str]:
    try:
        dataclasses.replace(example, **{name: value})
    except ConfigError as e:
        return False, e.problem
    return True, ""


def _allowed(example: Any, f: dataclasses.Field, tp: Any) -> str:  # type: ignore[type-arg]
    """What validation accepts for field ``f`` alone: asked of ``example`` (a valid config)
    with that field replaced (``dataclasses.replace`` runs ``__post_init__``)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        if args[:1] == (str,):
            return "a list of strings"
        default = f.default if f.default is not dataclasses.MISSING else ()
        n = len(default) if isinstance(default, tuple) else 0
        return f"{n} numbers" if n else "a list of numbers"
    if tp is bool:
        return "true or false"
    if example is None:
        return "-"
    kinds = set(args) if args else {tp}
    parts = []
    if str in kinds:
        ok, msg = _accepts(example, f.name, _BAD_NAME)
        m = _CHOICES.search(msg)
        if not ok and m:
            parts.append(" or ".join(f'"{c}"' for c in m.group(1).split(", ")))
        elif ok:
            parts.append("any string")
        else:
            parts.append(msg.split(", got ")[0])
    if kinds & {float, int}:
        whole = float not in kinds
        word = "whole number" if whole else "number"
        neg_ok, _ = _accepts(example, f.name, -1 if whole else -1.0)
        zero_ok, _ = _accepts(example, f.name, 0 if whole else 0.0)
        parts.append(f"any {word}" if neg_ok else f"{word} >= 0" if zero_ok else
                     f"{word} > 0")
    if type(None) in kinds:
        parts.append("none (leave the key out)")
    return ", or ".join(parts)


def config_keys(cls: type, prefix: str = "", skip: tuple[str, ...] = (),
                example: Any = None, defaults: Any = None) -> Iterator[Key]:
    """Every key of config dataclass ``cls``'s table, sub-tables flattened (``gains.k``);
    ``example``: a valid instance to ask the validation of (default: ``cls()`` when every
    field has a default; without one the allowed values are not given); ``defaults``: the
    instance whose values are the defaults (a sub-table's: its field's default in the
    parent; default: each field's own)."""
    hints = typing.get_type_hints(cls)
    docs = _field_docs(cls)
    if example is None:
        try:
            example = cls()
        except (TypeError, ConfigError):    # a required field, or no valid default set
            pass
    for f, row in zip([f for f in dataclasses.fields(cls) if f.init], cfg.describe(cls)):
        if f.name in skip:
            continue
        tp = hints[f.name]
        sub_tp = cfg.config_type(tp)
        if sub_tp is not None:
            sub = (getattr(defaults, f.name) if defaults is not None else
                   f.default if f.default is not dataclasses.MISSING else None)
            yield from config_keys(sub_tp, f"{prefix}{f.name}.",
                                   example=getattr(example, f.name, None)
                                   or _example_of(sub_tp), defaults=sub)
            continue
        deg = bool(f.metadata.get("deg"))
        if defaults is not None:
            default = _show(getattr(defaults, f.name), deg)
        elif f.default_factory is not dataclasses.MISSING:    # type: ignore[misc]
            default = _show(f.default_factory(), deg)          # type: ignore[misc]
        elif f.default is dataclasses.MISSING:
            default = "required"
        else:
            default = _show(f.default, deg)
        yield Key(prefix + row["key"], _type_name(tp), row["unit"], default,
                  _allowed(example, f, tp), row["doc"] or docs.get(f.name, ""))


def _example_of(cls: type) -> Any:
    """A valid instance of config dataclass ``cls`` with every required number 1, else with
    every optional number 1 too (an optional sub-table that no built-in scenario has), or
    ``None``."""
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init]
    required = {f.name: 1.0 for f in fields
                if f.default is dataclasses.MISSING and hints[f.name] is float}
    # then with every optional number given too (a table that needs some of them)
    optional = {f.name: 1.0 for f in fields if hints[f.name] == float | None}
    for kwargs in (required, {**required, **optional}):
        try:
            return cls(**kwargs)
        except (TypeError, ConfigError):
            pass
    return None


def _examples() -> dict[type, Any]:
    """A valid instance of each plug-in config class the built-in scenarios use."""
    out: dict[type, Any] = {}
    for name in scn.builtin_names():
        sc = scn.load_scenario(name)
        for c in (sc.controller, sc.reference, *sc.disturbances):
            out.setdefault(type(c), c)
    return out


def _type_name(tp: Any) -> str:
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        return "list"
    if args:
        return " or ".join(_type_name(a) for a in args if a is not type(None))
    return {float: "float", int: "integer", bool: "boolean", str: "string"}.get(
        tp, getattr(tp, "__name__", str(tp)))


def _vehicle_keys(prefix: str, names: tuple[str, ...]) -> tuple[Key, ...]:
    docs = _field_docs(prm.VehicleParams) | _field_docs(prm.MotorParams)
    docs["arm_length"] = "distance from the centre of mass to each rotor's hub"
    rows = []
    for k in names:
        if k == "layout":
            allowed = " or ".join(f'"{n}"' for n in LAYOUTS)
            tp, unit = "string", ""
        else:
            tp, unit = "float", prm.UNITS.get(k, "")
            allowed = ("number > 0" if k in prm._POSITIVE + prm.MOTOR_POSITIVE else
                       "number >= 0")
            if k == "tilt_max_deg":
                allowed += ", below 90"
        rows.append(Key(prefix + k, tp, unit, "required" if prefix == "vehicle." else
                        "the preset's", allowed,
                        docs.get(k) or docs.get(k.removesuffix("_deg"), "")))
    return tuple(rows)


def _typed_sections(table: str, registry: Any, array: bool,
                    examples: dict[type, Any]) -> Iterator[Section]:
    head = f"[[{table}]]" if array else f"[{table}]"
    for spec in registry:
        about = (spec.description or "").rstrip(".")
        about = about[:1].upper() + about[1:] + "." if about else ""
        if getattr(spec, "vehicles", None):
            about += f" Vehicles: {', '.join(spec.vehicles)}."
        yield Section(f'{head} type = "{spec.name}"', about,
                      tuple(config_keys(spec.config, skip=("type",),
                                        example=examples.get(spec.config))))


def sections() -> list[Section]:
    """Every table of a scenario file, in the order a file usually has them."""
    sc_fields = {f.name: f for f in dataclasses.fields(Scenario)}
    top = []
    for k in scn._TOP:
        tp, unit, default, doc = _TOP_DOCS[k]
        if default is None:
            default = _show(sc_fields[k].default, False)
        top.append(Key(k, tp, unit, default, "", doc))
    out = [Section("Top level", "Keys outside any table.", tuple(top)),
           Section("[vehicle] (a preset file, or the scenario's inline vehicle table)",
                   "A preset file holds `name`, `description`, `source`, a `[vehicle]` "
                   "table with every key below and, for a vehicle with DC motors, a "
                   "`[motor]` table.",
                   _vehicle_keys("vehicle.", prm._VEHICLE_KEYS)
                   + _vehicle_keys("motor.", prm._MOTOR_KEYS)),
           Section("[vehicle_overrides]", "Any of these replaces the preset's value.",
                   _vehicle_keys("vehicle_overrides.", scn._VEH_OVERRIDE)),
           Section("[model]", "Which terms the plant includes.",
                   tuple(config_keys(prm.ModelOptions)))]
    examples = _examples()
    out += list(_typed_sections("controller", CONTROLLERS, False, examples))
    out += list(_typed_sections("reference", REFERENCES, False, examples))
    out += list(_typed_sections("disturbances", DISTURBANCES, True, examples))
    for cls, title in ((Initial, "[initial]"), (Limits, "[limits]"), (Metrics, "[metrics]"),
                       (Output, "[output]"), (Allocation, "[allocation]"),
                       (Sensors, "[sensors]")):
        out.append(Section(title, (cls.__doc__ or "").strip().split("\n\n")[0].replace(
            "\n", " "), tuple(config_keys(cls))))
    return out


_ROLE = re.compile(r":\w+:`~?([^`]+)`")


def _cell(s: str) -> str:
    """Table cell text: reST roles and double backticks as markdown code."""
    s = _ROLE.sub(r"`\1`", s).replace("``", "`")
    return s.replace("|", "\\|").replace("\n", " ") or "-"


def reference_markdown() -> str:
    """The scenario file reference as one markdown page."""
    lines = ["# Scenario file reference", "",
             "Every key a scenario file (TOML) can hold, with its unit, its default and the "
             "values the validation accepts. This page is generated from the same "
             "declarations that loading and validation use (`rotorlab keys` prints it), so "
             "it is always the version you have. Keys ending in `_deg` are in degrees; "
             "every other angle is in radians. Frames: world NED, body FRD.", ""]
    for s in sections():
        lines += [f"## {s.title}", "", s.about, "",
                  "| key | type | unit | default | allowed | description |",
                  "| --- | --- | --- | --- | --- | --- |"]
        lines += [f"| `{k.key}` | {_cell(k.type)} | {_cell(k.unit)} | {_cell(k.default)} | "
                  f"{_cell(k.allowed)} | {_cell(k.doc)} |" for k in s.keys]
        lines.append("")
    return "\n".join(lines)
