"""Controllers, one plug-in module each (``base.CONTROLLERS``), and the allocation they
share. Importing this package registers the built-in controllers, in this order (their
kernel codes follow it)."""

from __future__ import annotations

from . import external, lqi, lqr, open_loop, smc  # noqa: F401  (registration)
from . import pid, se3  # noqa: F401  (registered after the others: their codes stay)
from .base import CONTROLLERS, ControllerSpec, register_controller, spec_of, vehicle_kind

__all__ = ["CONTROLLERS", "ControllerSpec", "register_controller", "spec_of", "vehicle_kind"]
