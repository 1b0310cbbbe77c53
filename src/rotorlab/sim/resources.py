"""What a run will cost, estimated before it starts, and the limits a run must stay within.

A run of ``duration / dt`` plant steps records every ``sample_every``-th step into arrays of
``RECORD_COLUMNS`` doubles (state, command, reference, diagnostics), allocated up front. A
typo in ``duration``, ``dt`` or ``control_rate`` can ask for a billion steps (minutes of
silent work) or hundreds of GB of recording (the machine swaps or the process is killed).
:func:`check_resources` refuses such a scenario with one :class:`ConfigError` line giving
the estimate, before anything is allocated; ``force=True`` (``rotorlab run --force``) runs
it anyway, within what the kernels can count at all.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from .. import layout as L
from ..errors import ConfigError

RECORD_COLUMNS = L.NX + L.NU + L.NR + L.NREC_AUX
"""Doubles recorded per sample: state, command, reference, controller diagnostics."""

MAX_MEMORY_ENV = "ROTORLAB_MAX_MEMORY_GB"
"""Environment variable with the recording limit in GB (1e9 bytes)."""

DEFAULT_MAX_MEMORY_GB = 2.0
"""Recording limit when :data:`MAX_MEMORY_ENV` is not set, GB."""

MAX_STEPS = 100_000_000
"""Most plant steps a run may take without ``force``: about a minute at the 0.4-0.55 us per
step measured for one vehicle (1e6 steps of tilt-stabilize and smc-attitude), where 1e9
steps would take 7-9 minutes."""



@dataclass(frozen=True)
class Estimate:
    """What a scenario's run costs.

    Attributes:
        steps: plant steps (``duration / dt``).
        samples: recorded samples (``steps / sample_every`` plus the first and a failing
            one).
        bytes: memory of the recording, bytes (``samples * RECORD_COLUMNS * 8``).
    """

    steps: int
    samples: int
    bytes: int


def max_memory_gb() -> float:
    """The recording limit in GB: :data:`MAX_MEMORY_ENV` if set, else the default."""
    text = os.environ.get(MAX_MEMORY_ENV)
    if text is None or not text.strip():
        return DEFAULT_MAX_MEMORY_GB
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0.0):
        raise ConfigError(MAX_MEMORY_ENV, "(environment)",
                          f"must be a positive number of GB, got {text!r}")
    return v


def _gb(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.3g} GB"


def estimate(scenario: Any) -> Estimate:
    """Steps, samples and recording memory of a resolved scenario's run (a ``Scenario``
    has already refused counts beyond ``scenarios.objects.MAX_COUNT``)."""
    sc = scenario
    samples = sc.n_steps // sc.sample_every + 2
    return Estimate(steps=sc.n_steps, samples=samples, bytes=samples * RECORD_COLUMNS * 8)


def check_resources(scenario: Any, force: bool = False) -> Estimate:
    """Estimate a resolved scenario's run and refuse it, with one :class:`ConfigError`
    line giving the estimate, when its recording would exceed :func:`max_memory_gb` or its
    step count :data:`MAX_STEPS`. With ``force`` only what cannot be computed at all is
    refused. Returns the estimate."""
    est = estimate(scenario)
    if force:
        return est
    src = scenario.name
    limit = max_memory_gb()
    if est.bytes > limit * 1e9:
        raise ConfigError(src, "output.sample_period", f"the recording would take "
                          f"{_gb(est.bytes)} ({est.samples:.3g} samples x {RECORD_COLUMNS} "
                          f"columns x 8 bytes), above the limit of {limit:g} GB "
                          f"({MAX_MEMORY_ENV}): sample less often, shorten the duration, or "
                          "use --force")
    if est.steps > MAX_STEPS:
        raise ConfigError(src, "duration", f"duration {scenario.duration:g} s / dt "
                          f"{scenario.dt:g} s = {est.steps:.3g} plant steps, above the limit "
                          f"of {MAX_STEPS:.3g}: use a longer dt, a shorter duration, or --force")
    return est
