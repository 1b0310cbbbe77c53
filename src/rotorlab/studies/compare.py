"""Controllers compared: every controller flies the same vehicle, reference, disturbances,
initial state and (with a Monte Carlo) the same drawn vehicles.

Each named controller is a registered one (``rotorlab.CONTROLLERS``). Its settings are the
scenario's own when the scenario names that controller; otherwise those of the first
built-in scenario that flies it on the same kind of vehicle towards a position, else its
config's defaults (``settings_for``). A controller that cannot fly the vehicle, or that is
not a feedback law (``open_loop``, or ``external``, which needs an entry point), is skipped
with the reason.

Per controller, from the nominal run (``analysis.metrics.compute_metrics``): the status,
the worst 2 % settling time and overshoot of x, y, z, the final and largest position error
(m, world NED), the largest attitude error (deg) and the peak rotor speed (rad/s); with a
Monte Carlo (``montecarlo=N``, ``vary``), its success rate and the p50 and p95 of the final
and largest position errors over the vehicles that completed.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from ..control.base import CONTROLLERS, vehicle_kind
from ..errors import ConfigError
from ..scenarios.objects import Scenario
from ..scenarios.scenario import builtin_flying, builtin_names, load_scenario
from ..sim.results import SimResult
from ..sim.simulate import simulate
from .runs import StudyResult, scenario_of

NOT_FEEDBACK = {"open_loop": "open loop: constant actuator commands, no feedback",
                "external": "a Python controller needs an entry point: give a scenario "
                            "with [controller] type = \"external\""}
"""Registered controllers that ``compare`` does not fly on its own, and why."""

COLUMNS: dict[str, tuple[str, str]] = {
    "status": ("-", "how the nominal run ended"),
    "settling_time_s": ("s", "worst 2 % settling time of x, y, z (none: not settled)"),
    "overshoot_pct": ("%", "worst overshoot of x, y, z"),
    "final_position_error_m": ("m", "position error at the end"),
    "position_error_max_m": ("m", "largest position error"),
    "attitude_error_max_deg": ("deg", "largest error of roll, pitch or yaw"),
    "peak_rotor_speed_rad_s": ("rad/s", "largest rotor speed"),
    "mc_success_rate": ("-", "Monte Carlo: share of vehicles whose run completed"),
    "mc_final_position_error_p50_m": ("m", "Monte Carlo: median final position error"),
    "mc_final_position_error_p95_m": ("m", "Monte Carlo: p95 of the final position error"),
    "mc_position_error_max_p95_m": ("m", "Monte Carlo: p95 of the largest position error"),
}
"""Columns of ``comparison.csv``: ``name: (unit, meaning)``; the ``mc_`` ones only with a
Monte Carlo."""


def settings_for(name: str, sc: Scenario) -> Any:
    """The config controller ``name`` flies ``sc`` with (module docstring)."""
    spec = CONTROLLERS.get(name, "compare", "--controllers")
    if sc.controller_kind == name:
        return sc.controller
    o = builtin_flying(name, vehicle_kind(sc.vehicle), moving_setpoint=True)
    return spec.config() if o is None else o.controller


def check_controllers(names: Sequence[str] | str, source: str = "--controllers") -> list[str]:
    """The controller names (a list or ``"a,b"``), each registered, none twice; else one
    ``ConfigError`` listing the known ones."""
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",")]
    names = list(names)
    known = CONTROLLERS.names()
    if not names or any(not isinstance(n, str) or not n for n in names):
        raise ConfigError(source, "controllers", f"give one or more of {', '.join(known)}, "
                          "comma-separated")
    for n in names:
        if n not in known:
            raise ConfigError(source, "controllers", f"unknown controller {n!r} (known: "
                              f"{', '.join(known)})")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(source, "controllers", f"{', '.join(dup)} given twice")
    return names


@dataclass
class Comparison:
    """The controllers' runs on one scenario.

    Attributes:
        scenario: the scenario every controller flew (with the scenario's own controller).
        rows: per controller flown, in the order given: the :data:`COLUMNS` values.
        skipped: controller -> why it did not fly.
        runs: controller -> its nominal :class:`~rotorlab.SimResult`.
        studies: controller -> its Monte Carlo (empty without one).
        montecarlo: the Monte Carlo's inputs (``n``, ``seed``, ``vary``), or empty.
    """

    scenario: Scenario
    rows: dict[str, dict[str, Any]]
    skipped: dict[str, str]
    runs: dict[str, SimResult] = field(repr=False)
    studies: dict[str, StudyResult] = field(default_factory=dict, repr=False)
    montecarlo: dict[str, Any] = field(default_factory=dict)

    def columns(self) -> list[str]:
        """The columns of the table: the ``mc_`` ones only with a Monte Carlo."""
        return [c for c in COLUMNS if self.studies or not c.startswith("mc_")]

    def to_csv(self) -> str:
        """``comparison.csv``: one row per controller flown, SI units as :data:`COLUMNS`."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["controller"] + self.columns())
        for name, r in self.rows.items():
            w.writerow([name] + ["" if r[c] is None else r[c] for c in self.columns()])
        return buf.getvalue()

    def to_markdown(self) -> str:
        """``comparison.md``: the table, then the controllers skipped and why."""
        cols = self.columns()
        head = [f"{c} ({COLUMNS[c][0]})" if COLUMNS[c][0] != "-" else c for c in cols]
        lines = ["| controller | " + " | ".join(head) + " |",
                 "| --- |" + " --- |" * len(cols)]
        for name, r in self.rows.items():
            lines.append(f"| {name} | " + " | ".join(_fmt(r[c]) for c in cols) + " |")
        for name, why in self.skipped.items():
            lines.append(f"\nskipped {name}: {why}")
        return "\n".join(lines) + "\n"

    def write(self, out_dir: str, plots: bool = True) -> list[str]:
        """Write ``comparison.csv``, ``comparison.md`` and, with ``plots``, the overlays of
        position, attitude and actuators (``comparison_*.png``) into ``out_dir``, replacing
        its previous set as a whole; returns the paths."""
        from ..analysis.output import write_folder

        return write_folder(out_dir, lambda tmp: self._write_files(tmp, plots))

    def _write_files(self, folder: str, plots: bool) -> list[str]:
        paths = []
        for name, text in (("comparison.csv", self.to_csv()),
                           ("comparison.md", self.to_markdown())):
            path = os.path.join(folder, name)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            paths.append(path)
        if plots and self.runs:
            paths += _overlays(self, folder)
        return paths


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        return "-"
    return f"{v:.4g}"


def _row(res: SimResult) -> dict[str, Any]:
    from ..analysis.metrics import compute_metrics

    m = compute_metrics(res)
    pos = ("x", "y", "z")
    settle = [m[a]["settling_time_s"] for a in pos if m[a]["settling_time_s"] is not None]
    unsettled = any(m[a]["settled"] is False for a in pos)
    over = [m[a]["overshoot_pct"] for a in pos if m[a]["overshoot_pct"] is not None]
    err = np.linalg.norm(res.position - res.position_ref, axis=1)
    att = [m[a]["max_abs_error"] for a in ("phi", "theta", "psi")]
    return {"status": res.status.label,
            "settling_time_s": None if unsettled or not settle else max(settle),
            "overshoot_pct": max(over) if over else None,
            "final_position_error_m": float(err[-1]) if len(err) else None,
            "position_error_max_m": float(err.max()) if len(err) else None,
            "attitude_error_max_deg": math.degrees(max(att)) if len(err) else None,
            "peak_rotor_speed_rad_s": float(np.max(res.rotor_speed)) if len(err) else None}


def compare(scenario: Scenario | str, controllers: Sequence[str] | str, *,
            montecarlo: int = 0, seed: int = 0, vary: Mapping[str, str] | None = None,
            source: str = "compare") -> Comparison:
    """Fly ``scenario`` with each of ``controllers`` (names, or ``"lqr,smc"``).

    Args:
        scenario: a ``Scenario`` or a built-in scenario's name or file.
        controllers: registered controller names; an unknown one raises ``ConfigError``
            listing the known ones.
        montecarlo: with ``N > 0``, also fly ``N`` vehicles whose parameters ``vary``
            (``rotorlab.studies.montecarlo``'s grammar; default ``mass`` uniform within
            +-15 %) drawn from ``seed``: the same vehicles for every controller, each
            controller designed for the nominal vehicle.
        source: the name bad ``vary`` input is reported under (the CLI passes ``--vary``).

    Everything is checked before anything flies.

    Returns:
        a :class:`Comparison`.
    """
    from ..sim.uncertainty import draw, parse
    from .montecarlo import montecarlo as fly_montecarlo

    src = "compare"
    sc = scenario_of(scenario, src)
    names = check_controllers(controllers)
    if isinstance(montecarlo, bool) or not isinstance(montecarlo, int) or montecarlo < 0:
        raise ConfigError(src, "montecarlo", f"must be a whole number >= 0, got "
                          f"{montecarlo!r}")
    vary = dict(vary) if vary else {"mass": "uniform:rel:-0.15:0.15"}
    if montecarlo:     # the draws, checked as the Monte Carlo will make them
        draw(source, sc.params, montecarlo, np.random.default_rng(seed),
             {k: parse(source, k, d) for k, d in vary.items()})
    kind = vehicle_kind(sc.vehicle)
    rows: dict[str, dict[str, Any]] = {}
    skipped: dict[str, str] = {}
    runs: dict[str, SimResult] = {}
    studies: dict[str, StudyResult] = {}
    for name in names:
        spec = CONTROLLERS.get(name)
        if name in NOT_FEEDBACK and sc.controller_kind != name:
            skipped[name] = NOT_FEEDBACK[name]
            continue
        if kind not in spec.vehicles:
            skipped[name] = (f"flies {' and '.join(spec.vehicles)} vehicles; this one is "
                             f"{kind}")
            continue
        s = replace(sc, controller=settings_for(name, sc))
        runs[name] = simulate(s)
        rows[name] = _row(runs[name])
        if montecarlo:
            st = fly_montecarlo(s, montecarlo, seed=seed, vary=vary, source=source)
            studies[name] = st
            met = st.summary["metrics"]
            rows[name].update({
                "mc_success_rate": st.summary["success_rate"],
                "mc_final_position_error_p50_m": met["final_position_error_m"]["p50"],
                "mc_final_position_error_p95_m": met["final_position_error_m"]["p95"],
                "mc_position_error_max_p95_m": met["position_error_max_m"]["p95"]})
    mc = {"n": montecarlo, "seed": seed, "vary": vary} if montecarlo else {}
    return Comparison(sc, rows, skipped, runs, studies, mc)


def _overlays(c: Comparison, folder: str) -> list[str]:
    """``comparison_position.png``, ``comparison_attitude.png``,
    ``comparison_actuators.png``: every controller's run over the same axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    first = next(iter(c.runs.values()))
    panels = {
        "position": (("x", "y", "z"), "m (world NED)",
                     lambda r: r.position, lambda r: r.position_ref, 1.0),
        "attitude": (("roll", "pitch", "yaw"), "deg",
                     lambda r: r.euler, lambda r: r.euler_ref, math.degrees(1.0)),
    }
    tilting = vehicle_kind(c.scenario.vehicle) == "tilt_rotor"
    for what, (labels, unit, value, ref, scale) in panels.items():
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.5))
        for k, ax in enumerate(axes):
            for name, r in c.runs.items():
                ax.plot(r.t, value(r)[:, k] * scale, label=name)
            ax.plot(first.t, ref(first)[:, k] * scale, "k--", lw=0.8, label="reference")
            ax.set_ylabel(f"{labels[k]}, {unit}")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, ncol=len(c.runs) + 1)
        axes[-1].set_xlabel("t, s")
        fig.suptitle(f"{c.scenario.name}: {what}")
        paths.append(_save(plt, fig, folder, f"comparison_{what}.png"))
    rows = 2 if tilting else 1
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(8, 2.6 * rows + 1), squeeze=False)
    for name, r in c.runs.items():
        line = axes[0, 0].plot(r.t, r.rotor_speed, lw=0.8)
        line[0].set_label(name)
        if tilting:
            axes[1, 0].plot(r.t, np.degrees(r.tilt), lw=0.8, color=line[0].get_color())
    axes[0, 0].set_ylabel("rotor speeds, rad/s")
    axes[0, 0].legend(fontsize=8)
    if tilting:
        axes[1, 0].set_ylabel("tilts, deg")
    axes[-1, 0].set_xlabel("t, s")
    fig.suptitle(f"{c.scenario.name}: actuators (each controller's four rotors in one colour)")
    paths.append(_save(plt, fig, folder, "comparison_actuators.png"))
    return paths


def _save(plt: Any, fig: Any, folder: str, name: str) -> str:
    path = os.path.join(folder, name)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path

