"""Config dataclasses to and from TOML tables, by one set of rules.

Every plug-in's config (and the model options) is a frozen dataclass that validates itself
in ``__post_init__``. Its TOML table is derived from its fields:

* a ``float``/``int``/``bool``/``str`` field is a key of the same name;
* a field with ``metadata={"deg": True}`` holds radians and is written in degrees under
  the key ``<name>_deg`` (files use degrees only where a key says ``_deg``);
* a ``tuple[float, ...]`` field is a list of numbers; a field whose type is another config
  dataclass is a sub-table, and one of type ``C | None`` (default ``None``) an optional
  sub-table;
* ``metadata={"unit": ..., "doc": ...}`` documents the key (``"deg_unit"``: the unit of a
  ``deg`` field's key when it is not plain degrees, such as ``deg/s``).

``from_table`` rejects unknown keys, checks types, and reports any problem, including those
found by ``__post_init__``, as a ``ConfigError`` naming the file and the dotted key, so the
Python path and the TOML path give the same one-line error.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from typing import Any, Mapping

from .errors import ConfigError
from .validation import real, show


def toml_key(f: dataclasses.Field) -> str:  # type: ignore[type-arg]
    """The TOML key of field ``f``."""
    return f.name + "_deg" if f.metadata.get("deg") else f.name


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_config(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def config_type(tp: Any) -> Any:
    """The config dataclass a field of type ``tp`` holds as a sub-table: ``tp`` itself, or
    ``C`` of an optional ``C | None`` (no sub-table, the default ``None``, when the file
    leaves it out); ``None`` for a field that is not a sub-table."""
    if _is_config(tp):
        return tp
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and _is_config(args[0]):
            return args[0]
    return None


def _number(src: str, key: str, v: Any) -> float:
    return real(src, key, v)


def _value(src: str, key: str, tp: Any, v: Any, deg: bool, allow_inf: bool = False) -> Any:
    origin = typing.get_origin(tp)
    if tp is bool:
        if not isinstance(v, bool):
            raise ConfigError(src, key, f"must be true or false, got {v!r}")
        return v
    if tp is str:
        if not isinstance(v, str):
            raise ConfigError(src, key, f"must be a string, got {v!r}")
        return v
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise ConfigError(src, key, f"must be a whole number, got {v!r}")
        return int(v)
    if tp is float:
        if isinstance(v, float) and v == math.inf and allow_inf:
            return v
        x = _number(src, key, v)
        return math.radians(x) if deg else x
    if origin is tuple and typing.get_args(tp)[:1] == (str,):
        if not isinstance(v, list) or not all(isinstance(e, str) for e in v):
            raise ConfigError(src, key, f"must be a list of strings, got {v!r}")
        return tuple(v)
    if origin is tuple:
        if not isinstance(v, list):
            raise ConfigError(src, key, f"must be a list of numbers, got {v!r}")
        xs = tuple(_number(src, f"{key}[{i}]", e) for i, e in enumerate(v))
        return tuple(math.radians(x) for x in xs) if deg else xs
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        for a in args:     # the member the value's own type names, else the first
            if (a is str and isinstance(v, str)) or (a in (int, float) and isinstance(
                    v, numbers.Real) and not isinstance(v, bool)):
                return _value(src, key, a, v, deg, allow_inf)
        return _value(src, key, args[0], v, deg, allow_inf)
    raise TypeError(f"no TOML rule for a field of type {tp!r}")


def from_table(cls: type, table: Mapping[str, Any], src: str, prefix: str = "",
               skip: tuple[str, ...] = (), base: Any = None) -> Any:
    """An instance of config dataclass ``cls`` from a TOML table; keys in ``skip`` (e.g.
    ``type``) are allowed and ignored; missing keys take ``base``'s values when given, else
    the field's default (a sub-table overrides the keys it names of the field's default)."""
    hints = _hints(cls)
    fields = {toml_key(f): f for f in dataclasses.fields(cls) if f.init}
    for k in table:
        if k not in fields and k not in skip:
            raise ConfigError(src, prefix + k, "unknown key (allowed: "
                              f"{', '.join(list(skip) + list(fields))})")
    kwargs = {}
    for key, f in fields.items():
        tp = hints[f.name]
        sub = config_type(tp)
        if key in table and sub is not None:
            if not isinstance(table[key], Mapping):
                raise ConfigError(src, prefix + key, "must be a table")
            sub_base = getattr(base, f.name) if base is not None else (
                f.default if f.default is not dataclasses.MISSING else None)
            kwargs[f.name] = from_table(sub, table[key], src, prefix + key + ".",
                                        base=sub_base)
        elif key in table:
            kwargs[f.name] = _value(src, prefix + key, tp, table[key],
                                    bool(f.metadata.get("deg")),
                                    bool(f.metadata.get("allow_inf")))
        elif base is not None:
            kwargs[f.name] = getattr(base, f.name)
        elif (f.default is dataclasses.MISSING
              and f.default_factory is dataclasses.MISSING):  # type: ignore[misc]
            raise ConfigError(src, prefix + key, "missing key")
    try:
        return cls(**kwargs)
    except ConfigError as e:
        if e.source == cls.__name__:        # found by cls.__post_init__
            raise ConfigError(src, prefix + file_key(cls, e.key),
                              _in_file_terms(cls, e, table, kwargs)) from None
        raise


def _in_file_terms(cls: type, e: ConfigError, table: Mapping[str, Any],
                   kwargs: Mapping[str, Any]) -> str:
    """``e.problem`` in the file's terms. ``cls.__post_init__`` names the Python fields and
    checks a degree key's radians, so each field it names becomes its TOML key
    (``angular_speed_max`` -> ``angular_speed_max_deg``, also in sub-tables:
    ``_renamed_fields``), and the refused degree key's value is shown as the file gave it
    (``got -3.0``, not ``got -0.05235987755982988``)."""
    problem = e.problem
    for f in dataclasses.fields(cls):
        if f.name == e.key and f.metadata.get("deg") and toml_key(f) in table:
            problem = problem.replace(f"got {show(kwargs[f.name])}",
                                      f"got {show(table[toml_key(f)])}")
    for name, key in _renamed_fields(cls).items():
        problem = re.sub(rf"\b{name}\b", key, problem)
    return problem


def _renamed_fields(cls: type) -> dict[str, str]:
    """The fields of ``cls`` and of its sub-tables' dataclasses whose TOML key is not their
    name: ``{name: toml key}``; only names with an underscore, which a message's prose does
    not use as words (``amplitude`` may be the word, ``angular_speed_max`` is the field)."""
    out: dict[str, str] = {}
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if toml_key(f) != f.name and "_" in f.name:
            out[f.name] = toml_key(f)
        sub = config_type(hints[f.name])
        if sub is not None:
            out.update(_renamed_fields(sub))
    return out


def file_key(cls: type, key: str) -> str:
    """The TOML spelling of a field path of config dataclass ``cls`` (``"amplitude"``,
    ``"position[1]"``, ``"shaping.angular_speed_max"``): each field's ``toml_key``, through
    sub-tables; a part that names no field is kept as it is."""
    head, dot, rest = key.partition(".")
    for f in dataclasses.fields(cls):
        if head == f.name or head.startswith(f.name + "["):
            out = toml_key(f) + head[len(f.name):]
            sub = config_type(_hints(cls)[f.name])
            if dot and sub is not None:
                return out + "." + file_key(sub, rest)
            return out + dot + rest
    return key


def degrees_exact(rad: float) -> float:
    """Degrees of ``rad`` written with the fewest digits that read back (``radians``) to
    exactly ``rad``: 30.0 rather than 29.999999999999996."""
    d = math.degrees(rad)
    for digits in range(16):
        c = round(d, digits)
        if math.radians(c) == rad:
            return c
    # degrees() and radians() each round: the value that reads back may be a few ulps
    # from d (2.977147881628022 deg, read and written, was 2.9771478816280226)
    lo = hi = d
    for _ in range(8):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        for c in (lo, hi):
            if math.radians(c) == rad:
                return c
    return d  # no float in degrees reads back to rad exactly


def to_table(obj: Any) -> dict[str, Any]:
    """The TOML table of a config dataclass (every field, defaults included)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        v = getattr(obj, f.name)
        deg = bool(f.metadata.get("deg"))
        if dataclasses.is_dataclass(v):
            out[toml_key(f)] = to_table(v)
        elif isinstance(v, tuple) and all(isinstance(e, str) for e in v):
            out[toml_key(f)] = list(v)
        elif isinstance(v, tuple):
            out[toml_key(f)] = [degrees_exact(x) if deg else float(x) for x in v]
        elif v is None:
            continue
        elif isinstance(v, float) and deg:
            out[toml_key(f)] = degrees_exact(v)
        else:
            out[toml_key(f)] = v
    return out


def describe(cls: type) -> list[dict[str, Any]]:
    """Every key of ``cls``'s table: name, type, unit, default and doc (for the docs)."""
    hints = _hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = (f.default if f.default is not dataclasses.MISSING else None)
        rows.append({"key": toml_key(f), "type": getattr(hints[f.name], "__name__",
                                                          str(hints[f.name])),
                     "unit": f.metadata.get("deg_unit", "deg") if f.metadata.get("deg")
                     else f.metadata.get("unit", ""),
                     "default": default, "doc": f.metadata.get("doc", "")})
    return rows
