"""Studies over many vehicles on the batch kernel: Monte Carlo over uncertain parameters
(:func:`montecarlo`) and parameter sweeps on Dask (:func:`sweep`), each a
:class:`StudyResult` of one row per vehicle (``docs/montecarlo.md``), and controllers
compared on one scenario (:func:`compare`, a :class:`Comparison`).

Imports flow one way: ``studies`` -> ``sim`` -> ``models``.
"""

from __future__ import annotations

from .compare import Comparison, compare
from .montecarlo import montecarlo
from .runs import METRICS, StudyResult
from .sweep import sweep

__all__ = ["METRICS", "Comparison", "StudyResult", "compare", "montecarlo", "sweep"]
