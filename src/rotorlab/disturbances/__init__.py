"""Disturbances acting on the plant, one plug-in module each (``base.DISTURBANCES``).

Importing this package registers the built-in ones.
"""

from __future__ import annotations

from . import dryden, aero, wrench, ground  # noqa: F401  (registration, in this order)
from .base import (DISTURBANCES, DisturbanceSpec, pack_disturbances, prepare_rows,
                   register_disturbance, spec_of)
from .aero import Aero
from .dryden import Dryden
from .ground import GroundEffect
from .wrench import ScheduledWrench

__all__ = ["Aero", "DISTURBANCES", "DisturbanceSpec", "Dryden", "GroundEffect",
           "ScheduledWrench", "pack_disturbances", "prepare_rows", "register_disturbance",
           "spec_of"]
