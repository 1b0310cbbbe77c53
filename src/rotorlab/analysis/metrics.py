"""Metrics of a run: per-axis step response (settling time, overshoot), final error,
tracking RMSE, actuator peaks. Positions in m, angles in rad (SI) unless a key says ``_deg``.

Step segments: the run is cut wherever the reference of an axis jumps (a setpoint at t = 0,
each edge of a square wave) and where it starts to move after a hold (a shaped step:
``[reference.shaping]``). In a segment whose reference is constant, or moves and then holds
to the segment's end, the step is ``target - value at the segment start`` (the target: the
reference at the segment's end); the settling time is measured from the segment
start to the last time the axis is outside ``band * |step|`` of the target (null when the
step is below 1e-9 or the axis never settles), the overshoot is the largest excursion past
the target in the step's direction, in % of the step. An axis's figures are the worst of
its steps. RMSE is over the tracking phase (from ``tracking_start``) when the reference
moves, null otherwise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import layout as L
from ..control.allocation import FLAG_NAMES
from ..layout import S_FLAGS

AXES = ("x", "y", "z", "phi", "theta", "psi")


def _segments(ref: np.ndarray, t: np.ndarray,
              rate: np.ndarray | None = None) -> list[tuple[int, int]]:
    """Index ranges ``[a, b)`` of one axis's steps: cut after each jump of the reference (a
    change larger by 1e-6 than its own rate ``rate``, per s, explains over the sample; none
    given: no rate) and where it starts to move after a hold (a shaped step starts there)."""
    d = np.diff(ref)
    smooth = 0.0 if rate is None else 0.5 * (rate[1:] + rate[:-1]) * np.diff(t)
    jump = np.abs(d - smooth) > 1e-6
    held = np.concatenate([[True], d[:-1] == 0.0])[:len(d)]
    starts = (d != 0.0) & ~jump & held
    cuts = sorted({0, len(ref)} | {int(j) + 1 for j in np.nonzero(jump)[0]}
                  | {int(j) for j in np.nonzero(starts)[0]})
    return [(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]


def step_metrics(t: np.ndarray, y: np.ndarray, ref: np.ndarray, band: float,
                 wrap: bool = False, rate: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Step-response figures of every step of one axis: a segment whose reference is
    constant, or moves and then holds (a shaped step: its target is the hold, and the step
    and the settling time count from the start of the motion). ``rate``: the reference's
    own rate (per s), which tells a shaped step's motion from jumps."""
    out = []
    for a, b in _segments(ref, t, rate):
        seg_ref = ref[a:b]
        target = seg_ref[0]
        if np.ptp(seg_ref) > 1e-12:
            h = b - 1           # the hold at the end of the segment, if any
            while h > a and ref[h - 1] == ref[b - 1]:
                h -= 1
            if b - h < 2:
                continue        # a reference that moves to the end: no step
            target = seg_ref[-1]
        e = y[a:b] - target
        if wrap:
            e = (e + math.pi) % (2 * math.pi) - math.pi
        step = -e[0]
        if abs(step) < 1e-9:
            continue
        # Python floats: a huge band overflows to inf (everything inside) without numpy's
        # RuntimeWarning on stderr
        outside = np.nonzero(np.abs(e) > float(band) * abs(float(step)))[0]
        if len(outside) == 0:
            settle: float | None = 0.0
        elif outside[-1] == len(e) - 1:
            settle = None
        else:
            settle = float(t[a + outside[-1] + 1] - t[a])
        over = max(0.0, float(np.max(e * math.copysign(1.0, step)))) / abs(step) * 100.0
        out.append({"t_start_s": float(t[a]), "step": float(step), "target": float(target),
                    "settling_time_s": settle, "settled": settle is not None,
                    "overshoot_pct": over})
    return out


def failure_message(result: Any) -> str:
    """``result.message``, with advice that fits the scenario. An over-speed with
    ``limits.rotor_saturation = "clip"`` is not a command above the limit (those are
    clipped) but a rotor *spinning* above it: started there (``initial.rotor_speed``, or the
    hover speed of a vehicle too heavy for its ``rotor_speed_max``) or carried past it by
    its rotor model. The status text's advice to set "clip" would send the user in a circle."""
    sc = result.scenario
    if result.status.label != "rotor_overspeed" or sc.limits.rotor_saturation != "clip":
        return str(result.message)
    head = str(result.message).split(": ", 1)[0]  # "at t = ... s"
    v = sc.vehicle
    nmax = v.rotor_speed_max
    start = sc.initial.rotor_speed
    n0 = v.hover_rotor_speed if start == "hover" else float(start)
    if n0 > nmax * (1.0 + 1e-6):
        why = (f"it started at {n0:.4g} rad/s (initial.rotor_speed = {start!r}); lower "
               f"that or raise rotor_speed_max")
    else:
        why = (f"the {sc.model.rotor_model} rotor model carried it there; raise the limit "
               f"or ask less of the controller")
    return (f"{head}: a rotor spun above rotor_speed_max = {nmax:.4g} rad/s though "
            f"rotor_saturation = \"clip\" clips its commands: {why}")


def compute_metrics(result: Any) -> dict[str, Any]:
    """``metrics.json`` of a :class:`~rotorlab.sim.simulate.SimResult`."""
    sc = result.scenario
    t = result.t
    eul = result.euler
    values = np.column_stack([result.position, eul]) if len(t) else np.zeros((0, 6))
    refs = np.concatenate([result.position_ref, result.euler_ref], axis=-1)
    rates = np.concatenate([result.velocity_ref, result.euler_rate_ref], axis=-1)
    moving = sc.tracking_start is not None
    m: dict[str, Any] = {"status": result.status.label, "message": failure_message(result),
                         "scenario": sc.name, "duration_s": sc.duration,
                         "simulated_s": float(t[-1]) if len(t) else 0.0,
                         "steps": int(result.steps)}
    all_steps = []
    for j, name in enumerate(AXES):
        if len(t) == 0:
            m[name] = {"settling_time_s": None, "overshoot_pct": None, "final_error": None,
                       "rmse": None}
            continue
        wrap = name == "psi"
        err = values[:, j] - refs[:, j]
        if wrap:
            err = (err + math.pi) % (2 * math.pi) - math.pi
        steps = step_metrics(t, values[:, j], refs[:, j], sc.settle_band, wrap,
                             rates[:, j])
        for s in steps:
            s["axis"] = name
        all_steps += steps
        ax: dict[str, Any] = {
            "settling_time_s": None, "overshoot_pct": None, "settled": None,
            "final_error": float(err[-1]), "max_abs_error": float(np.max(np.abs(err))),
            "rmse": None}
        if steps:
            ax["settled"] = all(s["settled"] for s in steps)
            ax["settling_time_s"] = (max(s["settling_time_s"] for s in steps)
                                     if ax["settled"] else None)
            ax["overshoot_pct"] = max(s["overshoot_pct"] for s in steps)
        if moving:
            sel = t >= sc.tracking_start
            if np.any(sel):
                ax["rmse"] = float(np.sqrt(np.mean(err[sel] ** 2)))
        m[name] = ax
    if moving:
        sel = t >= sc.tracking_start
        pe = np.linalg.norm(values[sel, :3] - refs[sel, :3], axis=1)
        # a run that ended (or failed) before the tracking phase has no tracking figures
        m["tracking"] = {"start_s": sc.tracking_start,
                         "position_rmse_m": float(np.sqrt(np.mean(pe ** 2))) if len(pe) else None,
                         "position_error_max_m": float(np.max(pe)) if len(pe) else None}
    if sc.reference_kind == "attitude_square":
        m["attitude_steps"] = [s for s in all_steps if s["axis"] in ("phi", "theta", "psi")]
    x = result.x
    m["peak_rotor_speed_rad_s"] = float(np.max(x[:, L.ROTOR0:L.ROTOR0 + 4])) if len(t) else None
    m["peak_tilt_deg"] = (float(np.degrees(np.max(np.abs(x[:, L.TILT0:L.TILT0 + 4]))))
                          if len(t) else None)
    flags = int(result.summary[S_FLAGS])
    m["allocation_flags"] = [n for bit, n in FLAG_NAMES.items() if flags & bit]
    m["allocation"] = allocation_metrics(result)
    m["time_saturated_s"] = m["allocation"]["time_saturated_s"]
    return m


def allocation_metrics(result: Any) -> dict[str, Any]:
    """The allocation's figures of a run: its method, the controller updates whose
    allocation was not ``unconstrained`` (from the kernels' count of every update) and the
    time they cover (updates times the control period, s), and, over the recorded samples
    (``layout.ALLOC_NAMES``), the most active-set iterations and the largest force and
    moment errors of the command against the wrench asked for (N, N m)."""
    sc = result.scenario
    n_sat = int(result.summary[L.S_SATURATED])
    out: dict[str, Any] = {"method": sc.allocation.method, "saturated_updates": n_sat,
                           "time_saturated_s": n_sat / sc.control_rate}
    names = tuple(result.aux_names)
    aux = result.aux
    for key, col, unit in (("max_iterations", "alloc_iterations", ""),
                           ("max_force_error", "alloc_force_error", "_N"),
                           ("max_moment_error", "alloc_moment_error", "_Nm")):
        vals = aux[:, names.index(col)] if col in names and len(aux) else np.zeros(0)
        v = float(np.nanmax(vals)) if vals.size else None
        out[key + unit] = int(v) if (v is not None and col == "alloc_iterations") else v
    return out
