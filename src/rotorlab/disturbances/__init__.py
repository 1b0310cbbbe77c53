"""Disturbances acting on the plant, one plug-in module each (``base.DISTURBANCES``).

Importing this package registers the built-in ones.
"""

from __future__ import annotations

from . import wrench  # noqa: F401  (registration)
from .base import (DISTURBANCES, DisturbanceSpec, pack_disturbances, register_disturbance,
                   spec_of)
from .wrench import ScheduledWrench

__all__ = ["DISTURBANCES", "DisturbanceSpec", "ScheduledWrench", "pack_disturbances",
           "register_disturbance", "spec_of"]
