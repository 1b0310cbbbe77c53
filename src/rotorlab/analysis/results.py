"""The README's results table, produced by running the scenarios (``make results``).

``python -m rotorlab.analysis.results --markdown`` prints the table; the README holds the
same text between the markers ``<!-- results:begin -->`` and ``<!-- results:end -->``, and
a test checks that they agree.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..scenarios.scenario import Scenario, load_scenario
from ..sim.simulate import SimResult, simulate
from .metrics import compute_metrics

Row = tuple[str, str, str, str]


def _run(sc: Scenario) -> tuple[SimResult, dict[str, Any]]:
    res = simulate(sc, progress=False)
    return res, compute_metrics(res)


def _worst(m: dict[str, Any], axes: tuple[str, ...], key: str) -> float:
    vals = [m[a][key] for a in axes]
    return math.inf if any(v is None for v in vals) else max(vals)


def position_error_after(res: SimResult, t0: float) -> float | None:
    """The largest position error (m) of run ``res`` at its samples from ``t0`` (s) on;
    ``None`` for a run that ended before ``t0``."""
    sel = res.t >= t0
    if not sel.any():
        return None
    return float(np.max(np.linalg.norm(res.position[sel] - res.position_ref[sel], axis=1)))


def _err_after(res: SimResult, t0: float) -> float:
    e = position_error_after(res, t0)
    assert e is not None, f"{res.scenario.name} ended before {t0} s"
    return e


def _att_err_after(res: SimResult, t0: float) -> float:
    sel = res.t >= t0
    e = np.degrees(res.euler[sel] - res.r[sel, 9:12])
    e[:, 2] = (e[:, 2] + 180.0) % 360.0 - 180.0
    return float(np.max(np.abs(e)))


def paper1_rows() -> list[Row]:
    """Paper 1 (conventional quadrotor, backstepping SMC)."""
    rows: list[Row] = []
    for name in ("smc-attitude", "smc-attitude-motor"):
        res, m = _run(load_scenario(name))
        ang = ("phi", "theta", "psi")
        rows.append((name, "settling time roll / pitch / yaw (2 %)",
                     " / ".join(f"{m[a]['settling_time_s']:.2f} s" for a in ang),
                     "all angles settle quickly"))
        rows.append((name, "largest angle error after 2.5 s",
                     f"{_att_err_after(res, 2.5):.3f} deg", "-"))
    for name in ("smc-waypoint", "smc-waypoint-motor"):
        res, m = _run(load_scenario(name))
        fe = float(np.linalg.norm(res.position[-1] - res.r[-1, 0:3]))
        rows.append((name, "final position error", f"{fe * 100:.4f} cm", "(x/y loop not in paper)"))
        rows.append((name, "settling time x / y / z", " / ".join(
            f"{m[a]['settling_time_s']:.2f} s" for a in ("x", "y", "z")), "-"))
    for name in ("smc-helix", "smc-helix-motor"):
        res, m = _run(load_scenario(name))
        rows.append((name, f"tracking RMSE from {m['tracking']['start_s']:g} s",
                     f"{m['tracking']['position_rmse_m']:.4f} m", "-"))
    return rows


def paper2_rows() -> list[Row]:
    """Paper 2 (tilt-rotor, LQR after nonlinear separation)."""
    rows: list[Row] = []
    res, m = _run(load_scenario("tilt-stabilize"))
    axes = ("x", "y", "z", "phi", "theta", "psi")
    rows.append(("tilt-stabilize", "settling time x / y / z / phi / theta / psi (2 %)",
                 " / ".join(f"{m[a]['settling_time_s']:.2f}" for a in axes) + " s",
                 "about 2 s"))
    rows.append(("tilt-stabilize", "overshoot x / y / z / phi / theta / psi",
                 " / ".join(f"{m[a]['overshoot_pct']:.2f}" for a in axes) + " %",
                 "almost none"))
    rows.append(("tilt-stabilize", "final error (position, attitude)",
                 f"{np.linalg.norm(res.position[-1] - res.r[-1, 0:3]):.1e} m, "
                 f"{_att_err_after(res, 9.99):.1e} deg", "hovers at the target pose"))
    rows.append(("tilt-stabilize", "peak rotor speed, peak tilt",
                 f"{m['peak_rotor_speed_rad_s']:.0f} rad/s, {m['peak_tilt_deg']:.1f} deg"
                 + (f" ({', '.join(m['allocation_flags'])})" if m["allocation_flags"] else ""),
                 "-"))
    for name in ("tilt-circle", "tilt-circle-ff"):
        res, m = _run(load_scenario(name))
        rows.append((name, "position error max after 8 s / RMSE from 5 s",
                     f"{_err_after(res, 8.0):.4f} m / {m['tracking']['position_rmse_m']:.4f} m",
                     "tracks well" if name == "tilt-circle" else "(feed-forward: not in paper)"))
        rows.append((name, "attitude error max after 3 s", f"{_att_err_after(res, 3.0):.3f} deg",
                     "attitude held"))
        rows.append((name, "peak rotor speed, peak tilt",
                     f"{m['peak_rotor_speed_rad_s']:.0f} rad/s, {m['peak_tilt_deg']:.1f} deg",
                     "-"))
    res, m = _run(load_scenario("tilt-attitude-square"))
    steps = m["attitude_steps"]
    rows.append(("tilt-attitude-square", f"worst settling of the {len(steps)} attitude steps",
                 f"{max(s['settling_time_s'] for s in steps):.2f} s",
                 "tracks fast, no oscillation"))
    rows.append(("tilt-attitude-square", "worst overshoot of the attitude steps",
                 f"{max(s['overshoot_pct'] for s in steps):.2f} %", "-"))
    rows.append(("tilt-attitude-square", "position error max after 3 s",
                 f"{_err_after(res, 3.0) * 100:.2f} cm", "holds the point"))
    rows.append(("tilt-attitude-square", "peak rotor speed, peak tilt",
                 f"{m['peak_rotor_speed_rad_s']:.0f} rad/s, {m['peak_tilt_deg']:.1f} deg", "-"))
    base = load_scenario("tilt-stabilize")
    for label, sets in (("arm 0.20 m", {"vehicle_overrides.arm_length": 0.2}),
                        ("arm 0.25 m", {"vehicle_overrides.arm_length": 0.25}),
                        ("arm 0.30 m", {"vehicle_overrides.arm_length": 0.3}),
                        ("I_zz 0.571 (printed)", {"vehicle_overrides.izz": 0.571}),
                        ("I_zz 0.0571", {"vehicle_overrides.izz": 0.0571})):
        res, m = _run(base.with_values(**sets))
        rows.append((f"tilt-stabilize, {label}",
                     "worst settling time (position / attitude), worst overshoot",
                     f"{_worst(m, ('x', 'y', 'z'), 'settling_time_s'):.2f} s / "
                     f"{_worst(m, ('phi', 'theta', 'psi'), 'settling_time_s'):.2f} s, "
                     f"{_worst(m, axes, 'overshoot_pct'):.2f} %", "about 2 s"))
    return rows


def markdown_table(rows: list[Row]) -> str:
    """Rows as a Markdown table."""
    out = ["| scenario | metric | rotorlab | paper's claim |", "| --- | --- | --- | --- |"]
    out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(out)


def results_markdown() -> str:
    """The whole results section body (both papers)."""
    return ("Paper 1 (conventional quadrotor, backstepping sliding-mode control, k = 5, q = 1, "
            "alpha = 3):\n\n" + markdown_table(paper1_rows()) +
            "\n\nPaper 2 (tilt-rotor, LQR with the weights of eq. 25, arm 0.25 m unless "
            "stated):\n\n" + markdown_table(paper2_rows()))


def main() -> None:
    """Print the results table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--markdown", action="store_true", help="Markdown (the default)")
    ap.parse_args()
    print(results_markdown())


if __name__ == "__main__":
    main()
