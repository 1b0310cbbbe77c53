"""Controllers, one plug-in module each (``base.CONTROLLERS``), and the allocation they
share. Importing this package registers the built-in controllers, in this order (their
kernel codes follow it)."""

from __future__ import annotations

from . import external, lqi, lqr, open_loop, smc  # noqa: F401  (registration)
from .base import CONTROLLERS, ControllerSpec, register_controller, spec_of, vehicle_kind

__all__ = ["CONTROLLERS", "ControllerSpec", "register_controller", "spec_of", "vehicle_kind"]
