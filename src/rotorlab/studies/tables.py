"""The README's comparison tables (``make results``; ``python -m rotorlab.studies.tables``):
every registered feedback controller on each vehicle's scenario, nominal, under a lateral
gust and over a +-15 % mass Monte Carlo, through :func:`~rotorlab.studies.compare.compare`.
``tests/test_readme.py`` checks that the README holds what this prints."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import layout as L

from ..analysis.results import position_error_after
from ..control.base import CONTROLLERS
from ..scenarios.scenario import load_scenario
from ..sim.results import SimResult
from .compare import NOT_FEEDBACK, compare
README_CASES = {"tilt-rotor": "tilt-stabilize", "conventional quadrotor": "smc-waypoint"}
"""The scenario each vehicle's README comparison flies."""
GUST = {"force": (0.0, 2.0, 0.0), "t_start": 3.0, "t_end": 3.5}
"""The README's lateral gust: 2 N along world y (east) from 3 s to 3.5 s."""
README_MC = 100
"""Vehicles of the README's +-15 % mass Monte Carlo (seed 0)."""


def _error_after(res: SimResult, t0: float) -> str:
    """``position_error_after`` as the table shows it: ``-`` for a run that ended before
    ``t0``."""
    e = position_error_after(res, t0)
    return "-" if e is None else f"{e:.3g}"


def readme_markdown() -> str:
    """The README's comparison tables: for each vehicle (:data:`README_CASES`), every
    registered feedback controller that flies it, nominal, under the lateral gust
    :data:`GUST` and over :data:`README_MC` vehicles with mass uniform within +-15 %
    (``tests/test_readme.py`` checks the README's copy)."""
    from ..disturbances.wrench import ScheduledWrench

    names = [n for n in CONTROLLERS.names() if n not in NOT_FEEDBACK]
    out = []
    for vehicle, scenario in README_CASES.items():
        sc = load_scenario(scenario)
        nominal = compare(sc, names, montecarlo=README_MC, seed=0,
                          vary={"mass": "uniform:rel:-0.15:0.15"})
        gust = compare(replace(sc, disturbances=sc.disturbances + (ScheduledWrench(**GUST),)),
                       list(nominal.rows))
        out += [f"{vehicle.capitalize()}, `{scenario}` ({sc.duration:g} s):", "",
                "| controller | nominal: status, settling (s), final error (m) | "
                "2 N gust at 3-3.5 s: largest error after 3 s (m), final error (m) | "
                f"mass +-15 % ({README_MC} vehicles): completed, final error p50 / p95 (m) |",
                "| --- | --- | --- | --- |"]
        for name, r in nominal.rows.items():
            g = gust.rows[name]
            settle = "-" if r["settling_time_s"] is None else f"{r['settling_time_s']:.2f}"
            p50, p95 = (r["mc_final_position_error_p50_m"], r["mc_final_position_error_p95_m"])
            mc = (f"{r['mc_success_rate']:.0%}, " + ("-" if p50 is None else
                                                      f"{p50:.2g} / {p95:.2g}"))
            out.append(f"| {name} | {r['status']}, {settle}, {r['final_position_error_m']:.2g}"
                       f" | {_error_after(gust.runs[name], GUST['t_start'])}, "
                       f"{g['final_position_error_m']:.2g} | {mc} |")
        for name, why in nominal.skipped.items():
            out.append(f"\n{name}: skipped ({why})")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


ALLOCATION_CASES = ("tilt-step-20m", "tilt-attitude-60", "lqr-waypoint-20m")
"""The scenarios of the README's allocation table: steps past what the rotors give at once."""
SHAPING = {"reference.shaping.type": "min_jerk", "reference.shaping.speed_max": 5.0,
           "reference.shaping.acceleration_max": 2.0}
"""The table's shaping of a setpoint: a min-jerk path at 5 m/s and 2 m/s^2 at most."""
SHAPING_ATTITUDE = {"reference.shaping.type": "min_jerk",
                    "reference.shaping.angular_speed_max_deg": 60.0,
                    "reference.shaping.angular_acceleration_max_deg": 60.0}
"""The table's shaping of attitude steps: min-jerk steps at 60 deg/s and 60 deg/s^2 at
most."""
SHAPINGS = {"setpoint": SHAPING, "attitude_square": SHAPING_ATTITUDE}
"""The table's shaping of each reference kind that can be shaped."""
ALLOCATION_VARIANTS = {"pinv_clip": ("pinv_clip", False),
                       "pinv_clip, shaped": ("pinv_clip", True),
                       "constrained": ("constrained", False),
                       "constrained, shaped": ("constrained", True)}
"""Each row's allocation method and whether its reference is shaped."""


def allocation_sets(variant: str, reference_kind: str) -> dict[str, object]:
    """The ``--set`` overrides of the scenario file for an allocation-table row: the method
    when it is not the paper's, and the kind's :data:`SHAPINGS` when the row is shaped
    (``KeyError`` for a kind that has none)."""
    method, shaped = ALLOCATION_VARIANTS[variant]
    sets: dict[str, object] = {} if method == "pinv_clip" else {"allocation.method": method}
    if shaped:
        sets.update(SHAPINGS[reference_kind])
    return sets


def allocation_markdown() -> str:
    """The README's allocation table: each of :data:`ALLOCATION_CASES` flown with each of
    :data:`ALLOCATION_VARIANTS` (``rotorlab run NAME --set KEY=VALUE ...``): the status
    (and the time of a failure), the time the allocation was saturated, the final position
    error and the largest attitude error (the angle between the attitude and its reference) (``tests/test_readme.py`` checks the README's copy)."""
    from ..analysis.metrics import compute_metrics
    from ..scenarios.scenario import scenario_with
    from ..sim.simulate import simulate

    out = ["| scenario | allocation | status | time saturated (s) | final position error (m) "
           "| largest attitude error (deg) |", "| --- | --- | --- | --- | --- | --- |"]
    for case in ALLOCATION_CASES:
        base = load_scenario(case)
        for variant, (_, shaped) in ALLOCATION_VARIANTS.items():
            if shaped and base.reference_kind not in SHAPINGS:
                continue                # no shaping for this kind of reference
            sets = allocation_sets(variant, base.reference_kind)
            res = simulate(scenario_with(base, sets) if sets else base)
            m = compute_metrics(res)
            status = m["status"] if res.status.label == "ok" else (
                f"{m['status']} at {m['simulated_s']:.2f} s")
            final = np.linalg.norm(res.position[-1] - res.position_ref[-1])
            att = np.degrees(res.summary[L.S_ATT_MAX])
            out.append(f"| `{case}` | {variant} | {status} | {m['time_saturated_s']:.3f} | "
                       f"{final:.2g} | {att:.3g} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(readme_markdown(), end="")
    print()
    print(allocation_markdown(), end="")
