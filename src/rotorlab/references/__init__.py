"""Reference trajectories, one plug-in module each: position (world NED, m) and attitude
(Euler ZYX, rad) with their first and second time derivatives (``layout.REFERENCE``).

Importing this package registers the built-in references (``base.REFERENCES``).
"""

from __future__ import annotations

from . import attitude_square, circle, helix, setpoint  # noqa: F401  (registration)
from .attitude_square import AttitudeSquare
from ..layout import NRP
from .base import REFERENCES, ReferenceBase, ReferenceSpec, register_reference, spec_of
from .circle import Circle
from .helix import Helix
from .setpoint import Setpoint
from .shaping import MinJerk

REF_SETPOINT = REFERENCES.code("setpoint")
"""Kernel code of the setpoint reference (codes follow registration order)."""

__all__ = ["AttitudeSquare", "Circle", "Helix", "MinJerk", "NRP", "REFERENCES", "REF_SETPOINT",
           "ReferenceBase", "ReferenceSpec", "Setpoint", "register_reference", "spec_of"]
