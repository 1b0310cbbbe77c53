"""``rotorlab`` command line: list, run, montecarlo, sweep, compare, keys, params, design,
trim, linearize, bench, animate, report.

Exit codes: 0 success; 1 an internal error (a bug: one line, the traceback with
``ROTORLAB_DEBUG=1``); 2 bad input (one line on stderr naming the file, the key and what is
wrong); 3 the simulation failed (its files are still written); 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import re
import sys
import time
import traceback
import warnings
from typing import Any, Iterator, Sequence

from . import __version__
from .errors import LINE_PREFIX, MAX_MESSAGE, ConfigError, shorten

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_SIM_FAILED = 0, 1, 2, 3
EXIT_INTERRUPTED = 130
DEBUG_ENV = "ROTORLAB_DEBUG"


def _say(message: str) -> None:
    """One line on stderr: ``rotorlab: MESSAGE``, escaped and shortened."""
    sys.stderr.write(f"{LINE_PREFIX}{shorten(message, MAX_MESSAGE)}\n")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        _say(message)
        raise SystemExit(EXIT_BAD_INPUT)


@contextlib.contextmanager
def _checking_input() -> Iterator[None]:
    """Around loading and validation: a warning raised there (scipy's RuntimeWarning on
    absurd LQR weights, say) must not print before the one error line of a rejected input.
    Warnings are held; on success each is written as one line, on an error dropped."""
    with warnings.catch_warnings(record=True) as held:
        yield
    for w in held:
        _say(f"warning: {w.category.__name__}: {w.message}")


@contextlib.contextmanager
def _held_warnings() -> Iterator[None]:
    """Around the simulation and the writing of its files: a warning is written as one
    line (``rotorlab: warning: ...``) at the end, once per text, never as Python's two
    lines with a file name and the source line."""
    with warnings.catch_warnings(record=True) as held:
        warnings.simplefilter("always")
        yield
    seen = set()
    for w in held:
        text = f"warning: {w.category.__name__}: {w.message}"
        if text not in seen:
            seen.add(text)
            _say(text)


def _resource_source(args: argparse.Namespace) -> str:
    """Whom to blame for a run too long or too large: the last command-line option that set
    the duration, the step or the sampling, else the scenario as the user named it."""
    given = [("--set", k.split("=", 1)[0].strip()) for k in (args.set or [])]
    given += [("--dt", "dt")] * (args.dt is not None)
    given += [("--duration", "duration")] * (args.duration is not None)
    timing = ("duration", "dt", "output.sample_period", "output", "control_rate")
    blamed = [opt for opt, key in given if key in timing]
    return blamed[-1] if blamed else args.scenario


def _cmd_list(args: argparse.Namespace) -> int:
    from .scenarios.scenario import builtin_names, load_raw

    names = builtin_names()
    width = max(len(n) for n in names)
    for n in names:
        raw, _ = load_raw(n)
        print(f"{n:<{width}}  {raw.get('description', '')}")
    return EXIT_OK


def _cmd_keys(args: argparse.Namespace) -> int:
    from .scenarios.keys import reference_markdown

    print(reference_markdown())
    return EXIT_OK


def _summary_rows(metrics: dict[str, Any]) -> list[tuple[str, str, str, str, str]]:
    rows = []
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        m = metrics[ax]
        angle = ax in ("phi", "theta", "psi")
        conv = math.degrees if angle else (lambda v: v)
        unit = "deg" if angle else "m"

        def f(v: Any, fmt: str, c: Any = lambda v: v) -> str:
            return "-" if v is None else format(c(v), fmt)
        rows.append((ax, f(m["settling_time_s"], ".3f"), f(m["overshoot_pct"], ".2f"),
                     f(m["final_error"], ".2e", conv) + f" {unit}",
                     f(m["rmse"], ".2e", conv) + (f" {unit}" if m["rmse"] is not None else "")))
    return rows


def print_summary(metrics: dict[str, Any]) -> None:
    """The short summary table of a run."""
    print(f"scenario {metrics['scenario']}: {metrics['status']} ({metrics['message']})")
    print(f"  {'axis':<6}{'settle [s]':>11}{'overshoot %':>13}{'final error':>16}"
          f"{'rmse':>16}")
    for ax, st, ov, fe, rm in _summary_rows(metrics):
        print(f"  {ax:<6}{st:>11}{ov:>13}{fe:>16}{rm:>16}")
    extra = [f"peak rotor speed {metrics['peak_rotor_speed_rad_s']:.1f} rad/s"]
    if metrics.get("peak_tilt_deg"):
        extra.append(f"peak tilt {metrics['peak_tilt_deg']:.2f} deg")
    if metrics.get("tracking", {}).get("position_rmse_m") is not None:
        extra.append(f"tracking RMSE {metrics['tracking']['position_rmse_m']:.4f} m")
    if metrics["allocation_flags"]:
        extra.append("limits hit: " + ", ".join(metrics["allocation_flags"]))
    if metrics.get("time_saturated_s"):
        extra.append(f"allocation ({metrics['allocation']['method']}) saturated for "
                     f"{metrics['time_saturated_s']:.3f} s")
    print("  " + "; ".join(extra))


def default_out(name: str) -> str:
    """``out/NAME``, with NAME made a plain folder name (a scenario's name may hold ``/``,
    ``..`` or control characters)."""
    safe = re.sub(r"[^A-Za-z0-9._+-]", "_", name).lstrip(".") or "scenario"
    return os.path.join("out", safe)


def _cmd_run(args: argparse.Namespace) -> int:
    from .analysis.metrics import compute_metrics
    from .analysis.output import check_formats, check_out_dir
    from .scenarios.scenario import load_scenario
    from .sim.resources import check_resources
    from .sim.simulate import simulate

    with _checking_input():
        sc = load_scenario(args.scenario, args.set or [], duration=args.duration, dt=args.dt)
        try:
            check_resources(sc, force=args.force)
        except ConfigError as e:  # its source is the scenario's name, which may be anything
            if e.source != sc.name:
                raise
            raise ConfigError(_resource_source(args), e.key, e.problem) from None
        out = args.out if args.out is not None else default_out(sc.name)
        formats = check_formats(args.formats)
        check_out_dir(out)  # before the simulation, so that no long run is lost
    with _held_warnings():  # nothing of numpy's or matplotlib's reaches stderr raw
        t0 = time.perf_counter()
        res = simulate(sc)
        wall = time.perf_counter() - t0
        res.write(out, plots=not args.no_plots, formats=formats)
        metrics = compute_metrics(res)
    print_summary(metrics)
    print(f"  simulated {res.steps} steps in {wall:.3f} s; files in {out}/")
    if not res.ok:
        _say(f"simulation failed {metrics['message']}")
        return EXIT_SIM_FAILED
    return EXIT_OK


def _cmd_params(args: argparse.Namespace) -> int:
    from .params import UNITS, inertia_warnings, load_preset, preset_dict

    with _checking_input():
        v = load_preset(args.name)
        data, src = preset_dict(args.name)
    print(f"{v.name}: {data.get('description', '')}")
    print(f"  source: {v.source}")
    for table in ("vehicle", "motor"):
        if table not in data:
            continue
        print(f"  [{table}]")
        for k, val in data[table].items():
            print(f"    {k:<16} {val!s:>12}  {UNITS.get(k, '')}")
    print(f"  derived: hover rotor speed {v.hover_rotor_speed:.2f} rad/s")
    for w in inertia_warnings(v):
        print(f"  note: {w}")
    return EXIT_OK


def _fmt_matrix(rows: list[list[float]], fmt: str = "12.4e") -> str:
    return "\n".join("    " + " ".join(format(x, fmt) for x in r) for r in rows)


_DESIGN_COMMON = ("scenario", "controller", "allocation_matrix", "lqr_gains", "lqr_states",
                  "lqr_inputs", "closed_loop_poles", "hover", "hover_at_reference_attitude",
                  "params")


def _cmd_design(args: argparse.Namespace) -> int:
    from .control.design import design_report
    from .scenarios.scenario import load_scenario

    with _checking_input():
        sc = load_scenario(args.scenario, args.set or [])
        if args.wrench_set and args.json:
            raise ConfigError("rotorlab design", "--json", "give --json or --wrench-set, "
                              "not both (--wrench-set writes its data to wrench_set.json)")
        if args.out is not None and not args.wrench_set:
            raise ConfigError("rotorlab design", "--out", "applies to --wrench-set only")
    if args.wrench_set:
        from .control.wrench_set import wrench_set

        ws = wrench_set(sc.vehicle)
        out = args.out if args.out is not None else default_out(f"{sc.name}-wrench-set")
        with _held_warnings():
            for path in ws.write(out):
                print(path)
        return EXIT_OK
    rep = design_report(sc)
    if args.json:
        print(json.dumps(rep, indent=2))
        return EXIT_OK
    print(f"design of {rep['scenario']} ({rep['controller']})")
    print("  allocation matrix A (rows Fx Fy Fz Mx My Mz, FRD; columns N_l1 N_v1 ... N_l4 N_v4)")
    print(_fmt_matrix(rep["allocation_matrix"]))
    if rep["lqr_gains"] is not None:
        for k, K in rep["lqr_gains"].items():
            print(f"  LQR gain K_{k} ({len(K)}x{len(K[0])}; rows "
                  f"{' '.join(rep['lqr_inputs'][k])}; columns {' '.join(rep['lqr_states'][k])})")
            print(_fmt_matrix(K, "10.4f"))
    else:
        own = {k: v for k, v in rep.items() if k not in _DESIGN_COMMON}
        if own:
            print(f"  {rep['controller']}: {json.dumps(own)}")
    for k, poles in rep["closed_loop_poles"].items():
        print(f"  closed-loop poles ({k}): " + ", ".join(
            f"{re:.3f}{im:+.3f}j" for re, im in poles))
    h = rep["hover"]
    print("  hover (level): rotor speed " + ", ".join(f"{n:.2f}" for n in h["rotor_speed_rad_s"])
          + " rad/s; tilt " + ", ".join(f"{a:.4f}" for a in h["tilt_rad"]) + " rad")
    h = rep["hover_at_reference_attitude"]
    print(f"  hover at {h['attitude_deg']} deg: rotor speed "
          + ", ".join(f"{n:.2f}" for n in h["rotor_speed_rad_s"]) + " rad/s; tilt "
          + ", ".join(f"{a:.4f}" for a in h["tilt_rad"]) + " rad")
    return EXIT_OK


def _finite(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def _plant_and_pose(args: argparse.Namespace) -> tuple[Any, Any, Any, list[float],
                                                        list[float]]:
    """``(scenario or None, vehicle, model, position m, attitude rad)`` of ``trim`` and
    ``linearize``: a preset at the origin, level, or a scenario at its reference's base
    pose; ``--position`` and ``--attitude-deg`` replace the pose (with ``--closed-loop``
    the reference's too)."""
    from . import layout as L
    from .params import ModelOptions, load_preset, preset_names
    from .scenarios.scenario import load_scenario

    sets = getattr(args, "set", None) or []
    if args.target in preset_names():
        if sets:
            raise ConfigError("--set", sets[0].split("=", 1)[0].strip(), "changes a "
                              f"scenario, and {args.target} is a vehicle preset")
        sc, vehicle, model = None, load_preset(args.target), ModelOptions()
        position, attitude = [0.0] * 3, [0.0] * 3
    else:
        sc = load_scenario(args.target, sets)
        vehicle, model = sc.vehicle, sc.model
        Rp = sc.reference_params
        position = Rp[L.RP_POS0:L.RP_POS0 + 3].tolist()
        attitude = Rp[L.RP_ATT0:L.RP_ATT0 + 3].tolist()
    if getattr(args, "position", None) is not None:
        position = list(args.position)
    if getattr(args, "attitude_deg", None) is not None:
        attitude = [math.radians(a) for a in args.attitude_deg]
    return sc, vehicle, model, position, attitude


def _fmt_row(values: Sequence[float], fmt: str) -> str:
    return " ".join(format(v, fmt) for v in values)


def _cmd_trim(args: argparse.Namespace) -> int:
    from .linear import trim

    with _checking_input():
        _, vehicle, model, position, attitude = _plant_and_pose(args)
        op = trim(vehicle, model, position, attitude)
    if args.json:
        print(json.dumps(op.to_dict(), indent=2))
        return EXIT_OK
    print(f"trim of {op.vehicle} (rotors {model.rotor_model}, servos {model.servo_model}) "
          f"at position [{_fmt_row(op.position, 'g')}] m (NED), attitude "
          f"[{_fmt_row([math.degrees(a) for a in op.attitude], '.6g')}] deg (ZYX)")
    print(f"  rotor speed n1..n4   {_fmt_row(op.rotor_speed, '10.4f')} rad/s")
    print(f"  tilt alpha1..alpha4  {_fmt_row([math.degrees(a) for a in op.tilt], '10.4f')} deg")
    print(f"  body force Fx Fy Fz  {_fmt_row(op.wrench[:3], '10.4f')} N (FRD)")
    print(f"  body moment Mx My Mz {_fmt_row(op.wrench[3:], '10.2e')} N m (FRD)")
    print(f"  largest |dx/dt| at the trim: {op.residual:.2e}")
    return EXIT_OK


def _cmd_linearize(args: argparse.Namespace) -> int:
    from .linear import linearize, linearize_closed_loop, trim

    if args.closed_loop and args.inputs is not None:
        _say("--inputs does not apply with --closed-loop (its inputs are the reference)")
        return EXIT_BAD_INPUT
    with _checking_input():
        sc, vehicle, model, position, attitude = _plant_and_pose(args)
        op = trim(vehicle, model, position, attitude)
        if args.closed_loop:
            if sc is None:
                raise ConfigError(args.target, "--closed-loop", "needs a scenario (a "
                                  "controller and a reference), not a vehicle preset")
            # the reference holds the operating pose (--position, --attitude-deg move both)
            ref = dataclasses.replace(sc.reference, position=tuple(op.position),
                                      attitude=tuple(op.attitude))
            lm = linearize_closed_loop(dataclasses.replace(sc, reference=ref), op)
        else:
            lm = linearize(vehicle, model, op, inputs=args.inputs or "actuators")
    paths = lm.write(args.out) if args.out is not None else []
    if args.json:
        print(json.dumps(lm.to_dict(), indent=2))
        return EXIT_OK
    what = f"closed loop with {lm.controller}" if lm.controller else "plant"
    print(f"linear model of the {what} ({lm.vehicle}) at position "
          f"[{_fmt_row(op.position, 'g')}] m, attitude "
          f"[{_fmt_row([math.degrees(a) for a in op.attitude], '.6g')}] deg")
    print(f"  states ({len(lm.state_names)}): {' '.join(lm.state_names)}")
    print(f"  inputs ({len(lm.input_names)}, {lm.inputs}): {' '.join(lm.input_names)}")
    print("  poles: " + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in lm.poles()))
    print(f"  largest |dxi/dt| at the operating point: {lm.residual:.2e}")
    if paths:
        print(f"  files: {', '.join(paths)}")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from .bench import benched_controller, run_bench

    if sum((args.controller is not None, args.env, args.dryden, args.allocation)) > 1:
        with _checking_input():
            raise ConfigError("rotorlab bench", "--env", "give one of --env, --controller, "
                              "--dryden and --allocation")
    if args.controller is not None:
        with _checking_input():
            benched_controller(args.controller)
    return run_bench(quick=args.quick, as_json=args.json, env=args.env,
                     controller=args.controller, dryden=args.dryden,
                     allocation=args.allocation)


def _cmd_animate(args: argparse.Namespace) -> int:
    from .analysis.animate import animate

    with _held_warnings():
        path = animate(args.out_dir, args.format, speed=args.speed, fps=args.fps)
    print(path)
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    from .analysis.report import report

    with _held_warnings():
        path = report(args.out_dir, open_browser=args.open)
    print(path)
    return EXIT_OK


def _assignments(source: str, items: Sequence[str] | None, example: str) -> dict[str, str]:
    """``{KEY: VALUE}`` of repeated ``--vary`` / ``--grid`` options (``KEY=VALUE``); a key
    given twice or none at all is bad input."""
    from .sim.uncertainty import parse_assignment

    out: dict[str, str] = {}
    for text in items or []:
        key, value = parse_assignment(source, text)
        if key in out:
            raise ConfigError(source, key, "given twice")
        out[key] = value
    if not out:
        raise ConfigError(source, "(none)", f"give at least one, e.g. {source} {example}")
    return out


def _study_scenario(args: argparse.Namespace) -> Any:
    from .scenarios.scenario import load_scenario

    return load_scenario(args.scenario, args.set or [], duration=args.duration, dt=args.dt)


def _print_study(study: Any, wall: float, out: str) -> None:
    s = study.summary
    counts = ", ".join(f"{k} {v}" for k, v in s["status_counts"].items())
    print(f"{s['study']} of {s['scenario']}: {s['vehicles']} vehicles, success rate "
          f"{s['success_rate']:.3f} ({counts})")
    print(f"  {'metric':<26}{'p5':>12}{'p50':>12}{'p95':>12}  unit")
    for k, m in s["metrics"].items():
        if m["n"]:
            print(f"  {k:<26}{m['p5']:>12.4g}{m['p50']:>12.4g}{m['p95']:>12.4g}  {m['unit']}")
    where = f" on {s['ran_on']}" if "ran_on" in s else ""
    print(f"  flown{where} in {wall:.2f} s; files in {out}/")


def _cmd_study(args: argparse.Namespace, option: str, example: str,
               run: Any) -> int:
    """``montecarlo`` and ``sweep``: load and check everything (the scenario, each
    ``option`` KEY=VALUE, the output folder) before ``run(scenario, {KEY: VALUE})`` flies,
    then write the folder and print the summary."""
    from .analysis.output import check_out_dir

    with _checking_input():
        sc = _study_scenario(args)
        if getattr(args, "wind", None):
            from .studies.wind import with_wind
            with_wind(sc, args.wind, seed=args.seed)    # checked before anything flies
        given = _assignments(option, getattr(args, option[2:]), example)
        out = args.out if args.out is not None else default_out(f"{sc.name}-{args.command}")
        check_out_dir(out)
    with _held_warnings():
        t0 = time.perf_counter()
        study = run(sc, given)
        wall = time.perf_counter() - t0
        study.write(out, plots=not args.no_plots)
    _print_study(study, wall, out)
    return EXIT_OK


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from .studies.montecarlo import montecarlo

    return _cmd_study(args, "--vary", "mass=normal:rel:0.05", lambda sc, vary: montecarlo(
        sc, args.n, seed=args.seed, vary=vary, redesign=args.redesign,
        sample_period=args.sample_period, source="--vary", wind=args.wind or ()))


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .studies.sweep import sweep

    return _cmd_study(args, "--grid", "mass=1.2:1.6:5", lambda sc, grid: sweep(
        sc, grid, scheduler=args.scheduler, redesign=args.redesign,
        sample_period=args.sample_period, source="--grid",
        connect_timeout=args.connect_timeout))


def _cmd_compare(args: argparse.Namespace) -> int:
    from .analysis.output import check_out_dir
    from .studies.compare import check_controllers, compare

    with _checking_input():
        sc = _study_scenario(args)
        if args.wind:
            from .studies.wind import with_wind
            sc = with_wind(sc, args.wind, seed=args.seed or 0)
        names = check_controllers(args.controllers)
        for option, given in (("--vary", args.vary), ("--seed", args.seed)):
            if given is not None and not args.montecarlo:
                raise ConfigError(option, option[2:], "applies to a Monte Carlo only: give "
                                  "--montecarlo N too")
        vary = _assignments("--vary", args.vary, "mass=uniform:rel:-0.15:0.15") if (
            args.vary) else None
        out = args.out if args.out is not None else default_out(f"{sc.name}-compare")
        check_out_dir(out)
    with _held_warnings():
        c = compare(sc, names, montecarlo=args.montecarlo or 0, seed=args.seed or 0,
                    vary=vary, source="--vary")
        c.write(out, plots=not args.no_plots)
    print(c.to_markdown(), end="")
    print(f"files in {out}/")
    return EXIT_OK


def _positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
    return v


def _scenario_options(s: argparse.ArgumentParser, default_out: str) -> None:
    """The options ``run``, ``montecarlo`` and ``sweep`` share: the scenario, where its
    files go, its overrides, and whether to draw figures."""
    s.add_argument("scenario", metavar="NAME_OR_PATH")
    s.add_argument("--out", metavar="DIR", help=f"output folder (default {default_out})")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario key (dotted path), repeatable")
    s.add_argument("--duration", type=float, metavar="S", help="simulated time, s")
    s.add_argument("--dt", type=float, metavar="S", help="integration step, s")
    s.add_argument("--no-plots", action="store_true", help="skip the PNG figures")


def _wind_option(s: argparse.ArgumentParser) -> None:
    s.add_argument("--wind", action="append", metavar="MODEL:KEY=VALUE,...",
                   help="wind on every vehicle, repeatable (one per model): "
                        "constant:north=,east=,down= (m/s, NED), gust:north=,east=,down=,"
                        "start=,duration= (s), dryden:intensity=,altitude=,airspeed=,"
                        "heading_deg=,seed= (seed: default --seed); drag=C (N/(m/s)) sets "
                        "the aero drag it acts through (docs/montecarlo.md)")


def _study_options(s: argparse.ArgumentParser) -> None:
    """The options ``montecarlo`` and ``sweep`` share."""
    _scenario_options(s, "out/NAME-STUDY")
    s.add_argument("--sample-period", type=_finite, metavar="S",
                   help="s between the samples the metrics are taken from (default 0.01, "
                        "or the scenario's when coarser)")
    s.add_argument("--redesign", action="store_true",
                   help="design each vehicle's controller for its own parameters (default: "
                        "the nominal vehicle's controller for all)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``rotorlab`` command."""
    p = _Parser(prog="rotorlab", description="Model, control and simulate quadrotors "
                "(conventional and tilt-rotor).")
    p.add_argument("--version", action="version", version=f"rotorlab {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("list", help="built-in scenarios")
    s.set_defaults(func=_cmd_list)
    s = sub.add_parser("run", help="run a built-in scenario or a scenario TOML file")
    _scenario_options(s, "out/NAME")
    s.add_argument("--formats", default="csv", metavar="LIST",
                   help="trajectory file formats, comma-separated: csv, npz, mat, parquet "
                        "(default csv)")
    s.add_argument("--force", action="store_true",
                   help="run even above the step and memory limits (ROTORLAB_MAX_MEMORY_GB)")
    s.set_defaults(func=_cmd_run)
    s = sub.add_parser("keys", help="every scenario-file key with its unit, default and "
                       "allowed values (markdown)")
    s.set_defaults(func=_cmd_keys)
    s = sub.add_parser(
        "montecarlo", help="many vehicles with uncertain parameters: a table of metrics",
        description="Fly N vehicles of a scenario, each with its parameters drawn from "
        "--vary, on the batch kernel; write vehicles.csv (and .parquet with pyarrow), "
        "summary.json and figures (docs/montecarlo.md). Wind, gusts, turbulence and drag come "
        "from the scenario's [[disturbances]] (types aero, dryden) or --wind; sensor noise "
        "does not exist yet.")
    _study_options(s)
    s.add_argument("--n", type=_positive_int, required=True, metavar="N",
                   help="number of vehicles")
    s.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    s.add_argument("--vary", action="append", metavar="KEY=DIST",
                   help="a parameter and its distribution, repeatable: uniform:rel|abs:LO:HI "
                        "or normal:rel|abs:SIGMA, e.g. mass=normal:rel:0.05, "
                        "izz=uniform:rel:-0.2:0.2 (keys: packed parameter names, SI, rad)")
    _wind_option(s)
    s.set_defaults(func=_cmd_montecarlo)
    s = sub.add_parser(
        "sweep", help="a grid of parameter values, on Dask: a table of metrics",
        description="Fly every combination of the --grid values, chunks of vehicles as "
        "tasks on Dask (an in-process LocalCluster, or --scheduler); write vehicles.csv, "
        "summary.json and figures, a heatmap for two keys (docs/montecarlo.md). Without "
        "dask installed it runs locally and says so.")
    _study_options(s)
    s.add_argument("--grid", action="append", metavar="KEY=START:STOP:N",
                   help="N values from START to STOP of a parameter, repeatable (rows: "
                        "every combination, the first key slowest)")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default: an "
                        "in-process LocalCluster")
    s.add_argument("--connect-timeout", type=_finite, default=10.0, metavar="S",
                   help="s to wait for --scheduler (default 10)")
    s.set_defaults(func=_cmd_sweep)
    s = sub.add_parser(
        "compare", help="several controllers on the same scenario: one metrics table",
        description="Fly a scenario with each of --controllers (same vehicle, reference, "
        "disturbances and initial state; with --montecarlo, the same drawn vehicles), "
        "write comparison.csv, comparison.md and overlay plots of position, attitude and "
        "actuators. A controller that cannot fly the vehicle is skipped with the reason.")
    _scenario_options(s, "out/NAME-compare")
    s.add_argument("--controllers", required=True, metavar="LIST",
                   help="registered controllers, comma-separated (e.g. lqr,smc)")
    s.add_argument("--montecarlo", type=_positive_int, metavar="N",
                   help="also fly N vehicles with --vary drawn (default: mass uniform "
                        "within +-15 %%), each controller designed for the nominal one")
    s.add_argument("--seed", type=int, metavar="S",
                   help="with --montecarlo: random seed (default 0)")
    s.add_argument("--vary", action="append", metavar="KEY=DIST",
                   help="with --montecarlo: a parameter and its distribution, repeatable "
                        "(as rotorlab montecarlo)")
    _wind_option(s)
    s.set_defaults(func=_cmd_compare)
    s = sub.add_parser("params", help="print a vehicle preset with units")
    s.add_argument("name", metavar="NAME")
    s.set_defaults(func=_cmd_params)
    s = sub.add_parser("design", help="print a scenario's controller design")
    s.add_argument("scenario", metavar="NAME_OR_PATH")
    s.add_argument("--set", action="append", metavar="KEY=VALUE")
    s.add_argument("--json", action="store_true", help="one JSON object")
    s.add_argument("--wrench-set", action="store_true",
                   help="draw 2-D slices of the vehicle's attainable force set (moment 0) "
                        "and moment set (hover force) at level hover: PNGs and "
                        "wrench_set.json in --out")
    s.add_argument("--out", metavar="DIR",
                   help="with --wrench-set: output folder (default out/NAME-wrench-set)")
    s.set_defaults(func=_cmd_design)
    for name, help_ in (("trim", "the rotor speeds and tilts that hold a vehicle at a pose"),
                        ("linearize", "a scenario's plant or closed loop, linearised")):
        s = sub.add_parser(name, help=help_)
        s.add_argument("target", metavar="SCENARIO_OR_PRESET",
                       help="a vehicle preset (level, at the origin) or a scenario (at its "
                            "reference's base pose)")
        s.add_argument("--position", nargs=3, type=_finite, metavar=("X", "Y", "Z"),
                       help="m, world NED")
        s.add_argument("--attitude-deg", nargs=3, type=_finite,
                       metavar=("PHI", "THETA", "PSI"), help="Euler ZYX, deg")
        s.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a scenario key (dotted path), repeatable")
        s.add_argument("--json", action="store_true", help="one JSON object")
        s.set_defaults(func=_cmd_trim)
    s.add_argument("--inputs", choices=("actuators", "wrench"),
                   help="actuator commands (default) or the body wrench")
    s.add_argument("--closed-loop", action="store_true",
                   help="with the scenario's controller in the loop (inputs: the reference)")
    s.add_argument("--out", metavar="DIR",
                   help="write linear_model.npz, linear_model.md and poles.csv there")
    s.set_defaults(func=_cmd_linearize)
    s = sub.add_parser("bench", help="measure simulation speed against a numpy baseline")
    s.add_argument("--json", action="store_true", help="one JSON object")
    s.add_argument("--quick", action="store_true", help="a few seconds, smaller workloads")
    s.add_argument("--env", action="store_true",
                   help="the Gymnasium environments' env-steps/s (needs rotorlab[gym])")
    s.add_argument("--controller", metavar="NAME",
                   help="only the 10,000-vehicle batch of this registered controller, beside "
                        "the numpy baseline of each vehicle's paper controller")
    s.add_argument("--dryden", action="store_true",
                   help="only the turbulence workload: 10,000 tilt-rotors with drag and "
                        "Dryden turbulence beside the undisturbed batch, and the whole 10 s "
                        "scenario with them")
    s.add_argument("--allocation", action="store_true",
                   help="only the allocation workload: 10,000 tilt-rotors with the "
                        "constrained allocation beside pinv_clip, toward random targets and "
                        "over the whole tilt-stabilize scenario")
    s.set_defaults(func=_cmd_bench)
    s = sub.add_parser("animate", help="a 3D animation of a run's output folder")
    s.add_argument("out_dir", metavar="OUT_DIR", help="a run's output folder (rotorlab run "
                   "--out)")
    s.add_argument("--format", default="gif", metavar="gif|mp4",
                   help="gif (Pillow) or mp4 (needs ffmpeg); default gif")
    s.add_argument("--speed", type=float, default=1.0, metavar="X",
                   help="simulated seconds per second of animation (default 1)")
    s.add_argument("--fps", type=float, default=20.0, metavar="N",
                   help="frames per second (default 20)")
    s.set_defaults(func=_cmd_animate)
    s = sub.add_parser("report", help="one self-contained HTML page of a run's output folder")
    s.add_argument("out_dir", metavar="OUT_DIR", help="a run's output folder (rotorlab run "
                   "--out)")
    s.add_argument("--open", action="store_true", help="open the page in a web browser")
    s.set_defaults(func=_cmd_report)
    return p


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "").strip() not in ("", "0")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code. Whatever happens, the user sees one line on
    stderr, never a traceback (unless ``ROTORLAB_DEBUG=1`` asks for it)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ConfigError as e:
        sys.stderr.write(f"{LINE_PREFIX}{e}\n")
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt:
        _say("interrupted")
        return EXIT_INTERRUPTED
    except MemoryError:
        _say("out of memory: shorten the duration or record less often "
             "(output.sample_period)")
        return EXIT_INTERNAL
    except Exception as e:  # the last resort: a bug
        if _debug():
            traceback.print_exc()
        text = shorten(str(e), 120)
        sys.stderr.write(f"{LINE_PREFIX}internal error: {type(e).__name__}: {text} (please "
                         f"report this; set {DEBUG_ENV}=1 for the traceback)\n")
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
