"""Operating points and linear models of the plant: trim (``trim``), the plant linearised
about an operating point (``linearize``) and the closed loop with a controller in it
(``linearize_closed_loop``). World NED, body FRD, Euler ZYX, SI units
(``docs/conventions.md``); ``docs/linear.md`` describes the API.

Pure Python on top of the compiled plant and control laws: nothing here is compiled, and
nothing below this package imports it. ``operating_point``: the trim; ``linearization``: the
linear models."""

from __future__ import annotations

from .linearization import LinearModel, linearize, linearize_closed_loop
from .operating_point import OperatingPoint, trim

__all__ = ["LinearModel", "OperatingPoint", "linearize", "linearize_closed_loop", "trim"]
