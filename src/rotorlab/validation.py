"""Checks shared by every config dataclass's ``__post_init__``: each raises a
``ConfigError(owner, key, problem)`` whose ``str()`` is one line (``Owner: key: problem``).
Python numbers and numpy scalars are accepted alike; ``bool`` is not a number."""

from __future__ import annotations

import math
import numbers
from typing import Any, Iterable

import numpy as np

from .errors import ConfigError


def check_real(owner: str, key: str, v: Any, *, positive: bool = False,
               nonneg: bool = False) -> float:
    """``v`` as a finite float (positive or non-negative if asked)."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
        raise ConfigError(owner, key, f"must be a number, got {v!r}")
    try:
        x = float(v)
    except OverflowError:
        raise ConfigError(owner, key, "is too large for a 64-bit float") from None
    if not math.isfinite(x):
        raise ConfigError(owner, key, f"must be finite, got {v!r}")
    if positive and x <= 0.0:
        raise ConfigError(owner, key, f"must be positive, got {v!r}")
    if nonneg and x < 0.0:
        raise ConfigError(owner, key, f"must not be negative, got {v!r}")
    return x


def check_vector(owner: str, key: str, v: Any, n: int | None = None, *,
                 positive: bool = False, nonneg: bool = False) -> tuple[float, ...]:
    """``v`` as a tuple of finite floats (of length ``n`` when given)."""
    if isinstance(v, (str, bytes)) or not isinstance(v, (Iterable, np.ndarray)):
        raise ConfigError(owner, key, f"must be a list of numbers, got {v!r}")
    items = list(np.asarray(v).ravel()) if isinstance(v, np.ndarray) else list(v)
    if n is not None and len(items) != n:
        raise ConfigError(owner, key, f"must have {n} entries, got {len(items)}")
    return tuple(check_real(owner, f"{key}[{i}]", e, positive=positive, nonneg=nonneg)
                 for i, e in enumerate(items))


def check_choice(owner: str, key: str, v: Any, options: Iterable[str]) -> str:
    """``v`` when it is one of ``options``, else an error listing them."""
    opts = list(options)
    if not isinstance(v, str) or v not in opts:
        raise ConfigError(owner, key, f"must be one of {', '.join(opts)}, got {v!r}")
    return v


def check_bool(owner: str, key: str, v: Any) -> bool:
    """``v`` when it is a bool (numpy's too)."""
    if not isinstance(v, (bool, np.bool_)):
        raise ConfigError(owner, key, f"must be true or false, got {v!r}")
    return bool(v)
