"""rotorlab: modelling, control and simulation of conventional and tilt-rotor quadrotors.

World NED, body FRD, Euler ZYX, SI units (see the README's Conventions).
"""

from __future__ import annotations

from .control.lqr import LQRConfig, closed_loop_poles, lqr_gain
from .control.smc import SMCConfig, SMCGains
from .errors import ConfigError
from .geometry import (RotorGeometry, conventional_mixer, paper1_mixer, tilt_effectiveness,
                       wrench_matrix)
from .params import ModelOptions, VehicleParams, load_preset, pack
from .scenarios.scenario import Scenario, builtin_names, load_scenario
from .sim.batch import BatchResult, perturbed_params, random_targets, simulate_batch
from .sim.simulate import SimResult, Status, simulate

__version__ = "0.1.0"

__all__ = [
    "BatchResult", "ConfigError", "LQRConfig", "ModelOptions", "RotorGeometry", "SMCConfig",
    "SMCGains", "Scenario", "SimResult", "Status", "VehicleParams", "builtin_names",
    "closed_loop_poles", "conventional_mixer", "load_preset", "load_scenario", "lqr_gain",
    "pack", "paper1_mixer", "perturbed_params", "random_targets", "simulate",
    "simulate_batch", "tilt_effectiveness", "wrench_matrix",
]
