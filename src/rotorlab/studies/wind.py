"""Wind for a study from one line of text: ``--wind MODEL:KEY=VALUE,KEY=VALUE`` (repeatable,
each model at most once), mapped to the scenario's disturbance configs.

Grammar (every key optional; units SI, world NED, angles in degrees)::

    constant:north=N,east=E,down=D[,drag=C]
        the aero disturbance's constant wind (the air's velocity, m/s, world NED:
        a wind from the west blowing east is east=5)
    gust:north=N,east=E,down=D,start=S,duration=S[,drag=C]
        the aero disturbance's 1-cosine gust: its peak per axis (m/s), its start and
        length (s)
    dryden:intensity=S,altitude=H,airspeed=V,heading_deg=A,seed=K,vehicle=B[,drag=C]
        a dryden disturbance (``disturbances.dryden``): sigma_w (m/s), altitude (m),
        the speed the turbulence moves past the vehicle (m/s), its direction (deg from
        north), the stream's seed (default: the study's seed) and vehicle number (default
        -1: each vehicle's index in the study)

``drag=C`` sets the aero disturbance's linear body drag to ``C`` N/(m/s) on each body
axis. A wind acts on the vehicle through the aero disturbance's drag: a scenario without
one needs ``drag=``; with one, its drag is kept (``drag=`` replaces its linear part). The
keys not given keep the scenario's values (the aero disturbance's, or ``Dryden``'s
defaults). Bad input is one ``ConfigError("--wind", "MODEL.KEY", ...)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from ..disturbances.aero import Aero
from ..disturbances.dryden import Dryden
from ..errors import ConfigError
from ..scenarios.objects import Scenario
from ..sim.uncertainty import finite_number

MODELS: dict[str, tuple[str, ...]] = {
    "constant": ("north", "east", "down", "drag"),
    "gust": ("north", "east", "down", "start", "duration", "drag"),
    "dryden": ("intensity", "altitude", "airspeed", "heading_deg", "seed", "vehicle",
               "drag"),
}
"""Each wind model and the keys it takes."""

USAGE = ("MODEL:KEY=VALUE,... with MODEL constant, gust or dryden, e.g. "
         "dryden:intensity=1.0,seed=3,drag=0.2")


def parse_wind(source: str, text: str) -> tuple[str, dict[str, float]]:
    """``(model, {key: value})`` of one wind spec (the module's grammar), checked against
    the model's keys; ``ConfigError(source, ...)`` otherwise."""
    if not isinstance(text, str):
        raise ConfigError(source, "wind", f"must be text such as {USAGE}, got "
                          f"{type(text).__name__}")
    model, _, rest = text.strip().partition(":")
    model = model.strip()
    if model not in MODELS:
        raise ConfigError(source, model or "(empty)", f"unknown wind model {model!r} (known: "
                          f"{', '.join(MODELS)}; {USAGE})")
    values: dict[str, float] = {}
    for item in (p for p in rest.split(",") if p.strip()):
        key, sep, value = (s.strip() for s in item.partition("="))
        where = f"{model}.{key}"
        if not sep or not key:
            raise ConfigError(source, model, f"{item.strip()!r} must be KEY=VALUE ({USAGE})")
        if key not in MODELS[model]:
            raise ConfigError(source, where, f"not a key of the {model} wind (keys: "
                              f"{', '.join(MODELS[model])})")
        if key in values:
            raise ConfigError(source, where, "given twice")
        v = finite_number(source, where, value)
        if key in ("seed", "vehicle") and v != int(v):
            raise ConfigError(source, where, f"must be a whole number, got {value!r}")
        if key == "drag" and v < 0.0:
            raise ConfigError(source, where, f"must not be negative, got {value!r}")
        values[key] = v
    return model, values


_KEYS = {"wind": "constant", "gust": "gust", "gust_start": "gust.start",
         "gust_duration": "gust.duration", "body_linear": "drag",
         "heading": "dryden.heading_deg"}
"""The spec key of a config field (a Dryden field not here is ``dryden.<field>``)."""


def _built(source: str, cls: type, base: Any, **changes: Any) -> Any:
    """``base`` (or a new ``cls``) with ``changes``; its ConfigError as ``source``'s, named
    by the spec's key."""
    try:
        return dataclasses.replace(base, **changes) if base is not None else cls(**changes)
    except ConfigError as e:
        key = _KEYS.get(e.key.split("[")[0], f"dryden.{e.key}")
        raise ConfigError(source, key, e.problem) from None


def with_wind(scenario: Scenario, winds: str | Sequence[str], *, seed: int = 0,
              source: str = "--wind") -> Scenario:
    """``scenario`` with the wind specs ``winds`` (the module's grammar) in its
    disturbances: the aero disturbance's wind and gust set, a dryden disturbance added
    (``seed``: its seed when the spec gives none). Bad input raises ``ConfigError``."""
    specs = [winds] if isinstance(winds, str) else list(winds)
    parsed: dict[str, dict[str, float]] = {}
    for text in specs:
        model, values = parse_wind(source, text)
        if model in parsed:
            raise ConfigError(source, model, f"the {model} wind is given twice")
        parsed[model] = values
    others = [d for d in scenario.disturbances if not isinstance(d, (Aero, Dryden))]
    aero = next((d for d in scenario.disturbances if isinstance(d, Aero)), None)
    dryden = next((d for d in scenario.disturbances if isinstance(d, Dryden)), None)
    drag = [v["drag"] for v in parsed.values() if "drag" in v]
    if len(set(drag)) > 1:
        raise ConfigError(source, "drag", f"different drag= in two winds: {drag}")
    if aero is None and not drag:
        raise ConfigError(source, next(iter(parsed), "wind"), "the scenario has no aero "
                          "disturbance for the wind to act through: give drag=C (linear "
                          "body drag, N/(m/s)) or add a [[disturbances]] of type \"aero\"")
    changes: dict[str, Any] = {}
    if drag:
        changes["body_linear"] = (drag[0],) * 3
    for model, keys in (("constant", "wind"), ("gust", "gust")):
        if model in parsed:
            v = parsed[model]
            old = getattr(aero, keys) if aero is not None else (0.0, 0.0, 0.0)
            changes[keys] = tuple(v.get(k, old[i]) for i, k in
                                  enumerate(("north", "east", "down")))
            if model == "gust":
                for k, field in (("start", "gust_start"), ("duration", "gust_duration")):
                    if k in v:
                        changes[field] = v[k]
    aero = _built(source, Aero, aero, **changes)
    if "dryden" in parsed:
        v = dict(parsed["dryden"])
        v.pop("drag", None)
        kw: dict[str, Any] = {k: v[k] for k in ("intensity", "altitude", "airspeed")
                              if k in v}
        if "heading_deg" in v:
            kw["heading"] = math.radians(v["heading_deg"])
        kw["seed"] = int(v.get("seed", dryden.seed if dryden is not None else seed))
        if "vehicle" in v:
            kw["vehicle"] = int(v["vehicle"])
        dryden = _built(source, Dryden, dryden, **kw)
    dist = (*(d for d in (dryden, aero) if d is not None), *others)
    return dataclasses.replace(scenario, disturbances=dist)


__all__ = ["MODELS", "parse_wind", "with_wind"]
