"""Disturbances acting on the plant, one plug-in module each (``base.DISTURBANCES``).

Importing this package registers the built-in ones.
"""

from __future__ import annotations

from . import aero, wrench  # noqa: F401  (registration)
from .base import (DISTURBANCES, DisturbanceSpec, pack_disturbances, register_disturbance,
                   spec_of)
from .aero import Aero
from .wrench import ScheduledWrench

__all__ = ["Aero", "DISTURBANCES", "DisturbanceSpec", "ScheduledWrench", "pack_disturbances",
           "register_disturbance", "spec_of"]
