"""rotorlab: modelling, control and simulation of conventional and tilt-rotor quadrotors.

World NED, body FRD, Euler ZYX, SI units (``docs/conventions.md``).

    >>> import rotorlab as rl
    >>> res = rl.simulate(rl.load_preset("paper2"), rl.LQRConfig(),
    ...                   rl.Setpoint(position=(1.0, 0.0, -2.0)), duration=3.0)
    >>> res.status
    <Status.OK: 'the run completed'>
"""

from __future__ import annotations

from .analysis.animate import animate
from .analysis.report import report
from .control import CONTROLLERS, ControllerSpec, register_controller
from .control.external import External
from .control.lqi import LQIConfig
from .control.lqr import LQRConfig, closed_loop_poles, lqr_gain
from .control.open_loop import OpenLoop
from .control.pid import PIDConfig
from .control.se3 import SE3Config
from .control.smc import SMCConfig, SMCGains
from .disturbances import (DISTURBANCES, Aero, DisturbanceSpec, Dryden, GroundEffect,
                           ScheduledWrench, pack_disturbances, register_disturbance)
from .errors import ConfigError
from .geometry import (RotorGeometry, conventional_mixer, paper1_mixer, tilt_effectiveness,
                       wrench_matrix)
from .linear import LinearModel, OperatingPoint, linearize, linearize_closed_loop, trim
from .params import ModelOptions, MotorParams, VehicleParams, load_preset, pack
from .references import (REFERENCES, AttitudeSquare, Circle, Helix, MinJerk, ReferenceSpec,
                         Setpoint, register_reference)
from .scenarios.objects import Initial, Limits, Metrics, Output, Scenario
from .sensors import Sensors
from .scenarios.scenario import builtin_names, load_scenario
from .sim.batch import BatchResult, perturbed_params, random_targets, simulate_batch
from .sim.external import Actuators, Observation, Wrench
from .sim.results import SimResult, Status
from .studies import Comparison, StudyResult, compare, montecarlo, sweep
from .sim.simulate import simulate
from .control.constrained import Allocation
from .control.wrench_set import WrenchSet, WrenchSlice, wrench_set

__version__ = "0.1.0"

__all__ = [
    "Actuators", "Aero", "Allocation", "AttitudeSquare", "BatchResult", "CONTROLLERS", "Circle", "ConfigError",
    "ControllerSpec", "DISTURBANCES", "DisturbanceSpec", "Dryden", "External", "GroundEffect",
    "Helix", "Initial", "LQIConfig", "LQRConfig", "Limits", "LinearModel", "Metrics", "MinJerk",
    "ModelOptions", "MotorParams", "Observation", "OpenLoop", "OperatingPoint", "Output",
    "PIDConfig", "SE3Config", "REFERENCES", "ReferenceSpec",
    "RotorGeometry", "SMCConfig", "SMCGains", "Scenario", "ScheduledWrench", "Sensors", "Setpoint",
    "SimResult", "Status", "StudyResult", "VehicleParams", "Wrench", "animate", "builtin_names",
    "closed_loop_poles", "compare", "Comparison", "conventional_mixer", "linearize", "linearize_closed_loop",
    "load_preset", "load_scenario", "lqr_gain", "montecarlo", "pack", "pack_disturbances", "paper1_mixer",
    "perturbed_params", "random_targets", "register_controller", "register_disturbance",
    "register_reference", "report", "simulate", "simulate_batch", "sweep", "tilt_effectiveness",
    "trim", "wrench_matrix", "wrench_set", "WrenchSet", "WrenchSlice",
]

# the Gymnasium environments (rotorlab.envs), registered when gymnasium is imported
from .envs import register_when_imported as _register_envs  # noqa: E402

_register_envs()
