"""Checks shared by every public config dataclass (``__post_init__``) and the Python API.

Each check takes the ``source`` (the class or function name) and the ``key`` (the field or
argument) for its :class:`~rotorlab.errors.ConfigError`, so that ``str()`` is one line such
as ``VehicleParams: mass: must be positive, got -1``. Numbers may be Python or numpy
scalars (``numbers.Real``; ``bool`` and ``numpy.bool_`` are refused as numbers) and come back
as ``float``, so a frozen dataclass can store exactly what the kernels will read.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping, Set
from typing import Any

import numpy as np

from .errors import ConfigError


def show(value: Any) -> str:
    """A value as an error message shows it: numbers plainly (``-1``, ``0.5``, also for
    numpy scalars), anything else by ``repr``."""
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    return repr(value)


def is_number(value: Any) -> bool:
    """True for a real Python or numpy scalar that is not a boolean."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def real(source: str, key: str, value: Any, *, positive: bool = False,
         nonneg: bool = False, below: float | None = None,
         below_text: str | None = None) -> float:
    """``value`` as a finite ``float``, else a ``ConfigError(source, key, ...)``.

    Args:
        positive: refuse ``<= 0``.  nonneg: refuse ``< 0``.
        below: refuse ``>= below`` (in the value's unit); ``below_text`` is how the message
            names the bound (default: the number).
    """
    if not is_number(value):
        raise ConfigError(source, key, f"must be a number, got {show(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond the range of a double (~1.8e308)
        raise ConfigError(source, key, f"is too large: an integer of about "
                          f"{int(int(value).bit_length() * math.log10(2)) + 1} digits (the "
                          "largest number is about 1.8e308)") from None
    if not math.isfinite(v):
        raise ConfigError(source, key, f"must be finite, got {show(value)}")
    if positive and v <= 0.0:
        raise ConfigError(source, key, f"must be positive, got {show(value)}")
    if nonneg and v < 0.0:
        raise ConfigError(source, key, f"must not be negative, got {show(value)}")
    if below is not None and v >= below:
        raise ConfigError(source, key,
                          f"must be below {below_text or show(below)}, got {show(value)}")
    return v


def integer(source: str, key: str, value: Any, *, nonneg: bool = False) -> int:
    """``value`` as an ``int`` (Python or numpy integer, not ``bool``), else a
    ``ConfigError``."""
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)):
        raise ConfigError(source, key, f"must be an integer, got {show(value)}")
    v = int(value)
    if nonneg and v < 0:
        raise ConfigError(source, key, f"must not be negative, got {show(value)}")
    return v


def flag(source: str, key: str, value: Any) -> bool:
    """``value`` as a ``bool`` (Python or numpy boolean; numbers are refused so that a
    mistyped ``1`` or ``"no"`` does not pass), else a ``ConfigError``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(source, key, f"must be True or False, got {show(value)}")
    return bool(value)


def choice(source: str, key: str, value: Any, options: Iterable[str]) -> str:
    """``value`` if it is one of ``options`` (a tuple or the keys of a mapping), else a
    ``ConfigError`` listing them."""
    opts = tuple(options.keys() if isinstance(options, Mapping) else options)
    if not isinstance(value, str) or value not in opts:
        raise ConfigError(source, key, f"must be one of {', '.join(opts)}, got {show(value)}")
    return value


def text(source: str, key: str, value: Any) -> str:
    """``value`` if it is a ``str``, else a ``ConfigError``."""
    if not isinstance(value, str):
        raise ConfigError(source, key, f"must be a string, got {show(value)}")
    return value


def instance(source: str, key: str, value: Any, cls: type | tuple[type, ...],
             what: str) -> Any:
    """``value`` if it is an instance of ``cls`` (``what`` names it in the message), else a
    ``ConfigError``."""
    if not isinstance(value, cls):
        raise ConfigError(source, key, f"must be {what}, got {type(value).__name__}")
    return value


def vector(source: str, key: str, value: Any, n: int, *, positive: bool = False,
           nonneg: bool = False) -> tuple[float, ...]:
    """A sequence (tuple, list, 1-D array) of exactly ``n`` finite numbers as a tuple of
    ``float``; entry ``i`` is named ``key[i]`` when it is wrong. A set is refused: it
    iterates in hash order, not in the order its numbers were written."""
    if isinstance(value, Set):      # its order is not the order it was written in
        raise ConfigError(source, key, f"must be a sequence of {n} numbers in order, got a "
                                       f"{type(value).__name__}, which has no order")
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        raise ConfigError(source, key, f"must be a sequence of {n} numbers, got {show(value)}")
    if isinstance(value, np.ndarray) and value.ndim != 1:
        raise ConfigError(source, key, f"must be a sequence of {n} numbers, got an array of "
                                       f"shape {value.shape}")
    if len(value) != n:
        raise ConfigError(source, key, f"must have {n} entries, got {len(value)}")
    return tuple(real(source, f"{key}[{i}]", e, positive=positive, nonneg=nonneg)
                 for i, e in enumerate(value))


def store(obj: Any, name: str, value: Any) -> None:
    """Set field ``name`` of a frozen dataclass instance (in ``__post_init__``)."""
    object.__setattr__(obj, name, value)
