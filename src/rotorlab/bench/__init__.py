"""``rotorlab bench``: simulation speed of both vehicles with their paper controllers (RK4,
dt 1 ms, controller every step), against the plain numpy implementation of the same closed
loops in ``rotorlab.bench.numpy_baseline``, measured in the same run.

Workloads: one vehicle through the scenario (steps/s); batches of 1, 100 and 10,000 vehicles
with random targets (vehicle-steps/s, all cores); peak memory of a 10,000-vehicle batch that
keeps only summary values (measured in a fresh child process, as its peak resident set). The
numpy baseline runs fewer steps (its rate per step does not depend on the run's length).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from types import ModuleType
from typing import Any

import numpy as np

from . import numpy_baseline
from .. import layout as L
from ..errors import ConfigError

BATCHES = (1, 100, 10000)
VEHICLES = {"tilt": "tilt-stabilize", "conventional": "smc-waypoint"}
# steps of each workload: (rotorlab, numpy) per batch size; "single" is the 10 s scenario
STEPS = {False: {"single": (10000, 1000), 1: (10000, 1000), 100: (2000, 200), 10000: (200, 20)},
         True: {"single": (2000, 200), 1: (2000, 200), 100: (200, 20), 10000: (20, 3)}}


def _best(f: Any, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


BASELINES = {"tilt": "paper 2's LQR with pseudo-inverse allocation on the tilt-rotor",
             "conventional": "paper 1's SMC through the mixer on the conventional vehicle"}
"""What the numpy baseline's loop of each vehicle is (it has no other controllers)."""


def _rotorlab_rate(sc: Any, rng: np.random.Generator, b: int, n: int) -> tuple[float, int]:
    """Vehicle-steps/s of ``b`` vehicles of scenario ``sc`` with random targets over ``n``
    steps (best of 3 after a warm-up run), and how many vehicles ended ``ok``."""
    from ..sim.batch import prepare_batch, random_targets

    s = sc.with_values(duration=n * sc.dt, **{"output.sample_period": sc.dt})
    job = prepare_batch(s, b, references=random_targets(s, b, rng))
    ok = int(job.run().ok.sum())  # compile / warm
    return b * n / _best(job.run, 3), ok


def _numpy_rate(kind: str, sc: Any, base: ModuleType, rng: np.random.Generator, b: int,
                n: int) -> float:
    """Vehicle-steps/s of the numpy baseline's loop of vehicle ``kind`` (``BASELINES``)
    with the controller settings of scenario ``sc`` (an LQR on the tilt-rotor, an SMC on
    the conventional vehicle)."""
    from ..control.allocation import allocation_pinv, mixer_inverse
    from ..sim.batch import random_targets

    P = sc.params
    ctrl = sc.controller
    X0 = np.tile(sc.x0, (b, 1))
    R = random_targets(sc, b, rng)
    if kind == "tilt":
        Kp, Kt = ctrl.gains(sc.vehicle.mass, sc.vehicle.ixx, sc.vehicle.iyy, sc.vehicle.izz)
        A_pinv = allocation_pinv(P)

        def run() -> None:
            base.simulate_tilt_lqr(X0, P, Kp, Kt, A_pinv, R[:, 0:3], R[:, 3:6], sc.dt, n)
    else:
        M_inv = mixer_inverse(P)

        def run() -> None:
            base.simulate_conventional_smc(
                X0, P, M_inv, R[:, 0:3], R[:, 3:6], sc.dt, n, mode=ctrl.mode,
                att_gains=(ctrl.attitude.k, ctrl.attitude.q, ctrl.attitude.alpha),
                alt_gains=(ctrl.altitude.k, ctrl.altitude.q, ctrl.altitude.alpha),
                xy_gains=(ctrl.xy.k, ctrl.xy.q, ctrl.xy.alpha),
                boundary_layer=ctrl.boundary_layer, max_tilt=ctrl.max_tilt)
    return b * n / _best(run, 2)


def _numpy_own_rate(sc: Any, base: ModuleType, rng: np.random.Generator, b: int,
                    n: int) -> float:
    """Vehicle-steps/s of the numpy baseline's own version of scenario ``sc``'s controller
    (``NUMPY_OWN``: the PID or the SE(3) controller) on its vehicle, random targets."""
    from ..sim.batch import random_targets

    P = sc.params
    X0 = np.tile(sc.x0, (b, 1))
    R = random_targets(sc, b, rng)
    if sc.controller_kind == "pid":
        C = base.pid_setup(P, sc.controller, 1.0 / sc.control_rate)

        def run() -> None:
            base.simulate_pid(X0, P, C, R[:, 0:3], R[:, 3:6], sc.dt, n)
    else:
        kw = base.se3_setup(P, sc.controller)

        def run() -> None:
            base.simulate_conventional_se3(X0, P, pos_ref=R[:, 0:3], att_ref=R[:, 3:6],
                                           dt=sc.dt, n_steps=n, **kw)
    return b * n / _best(run, 2)


NUMPY_OWN = {"pid": "the same cascaded PID in numpy (numpy_baseline.simulate_pid)",
             "se3": "the same SE(3) controller in numpy "
                    "(numpy_baseline.simulate_conventional_se3)"}
"""Controllers the numpy baseline has its own version of (the others are measured against
the baseline's paper controller of the vehicle, ``BASELINES``)."""


def _workload(kind: str, quick: bool, base: ModuleType) -> dict[str, Any]:
    from ..scenarios.scenario import load_scenario
    from ..sim.batch import prepare_batch

    sc = load_scenario(VEHICLES[kind])
    rng = np.random.default_rng(0)
    steps = STEPS[quick]

    def rotorlab_rate(b: int, n: int) -> float:
        return _rotorlab_rate(sc, rng, b, n)[0]

    def numpy_rate(b: int, n: int) -> float:
        return _numpy_rate(kind, sc, base, rng, b, n)

    n1, nb1 = steps["single"]
    single = prepare_batch(sc.with_values(duration=n1 * sc.dt), 1)
    single.run()
    out: dict[str, Any] = {"scenario": sc.name, "single_steps_per_s": n1 / _best(single.run, 5),
                           "numpy_single_steps_per_s": numpy_rate(1, nb1)}
    out["batch_vehicle_steps_per_s"] = {}
    out["numpy_batch_vehicle_steps_per_s"] = {}
    for b in BATCHES:
        nr, nn = steps[b]
        out["batch_vehicle_steps_per_s"][str(b)] = rotorlab_rate(b, nr)
        out["numpy_batch_vehicle_steps_per_s"][str(b)] = numpy_rate(b, nn)
    out["ratio_single"] = out["single_steps_per_s"] / out["numpy_single_steps_per_s"]
    out["ratio_batch"] = {k: out["batch_vehicle_steps_per_s"][k] /
                          out["numpy_batch_vehicle_steps_per_s"][k] for k in map(str, BATCHES)}
    out.update(_peak_memory(sc.name, 0.05 if quick else 1.0))
    out["cpu_count"] = os.cpu_count()
    return out


_MEMORY_CHILD = """
import resource, sys, numpy as np
def peak_mb():
    # VmHWM: this program's own peak resident set. ru_maxrss is no good here: Linux carries
    # it over from the parent through fork and exec, so it reports the bench's own peak.
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
def status_mb(key):
    # a line of /proc/self/status in MB (-1 where there is none)
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return -1.0
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.batch import simulate_batch, random_targets
from rotorlab.layout import LANES
sc = load_scenario(sys.argv[1], duration=float(sys.argv[2]))
# load the kernel the batch runs (two groups: the parallel one) before measuring "before"
simulate_batch(load_scenario(sys.argv[1], duration=0.01), 2 * LANES)
before = peak_mb()
b = simulate_batch(sc, 10000, references=random_targets(sc, 10000, np.random.default_rng(0)))
after = peak_mb()
print(before, after, int(b.ok.sum()), status_mb("RssAnon"), status_mb("RssFile"))
"""


def _peak_memory(name: str, duration: float) -> dict[str, Any]:
    """Peak resident memory (MB) of a fresh process running a 10,000-vehicle summary batch,
    and after the batch its private (anonymous) memory and its resident pages of mapped
    files. The peak counts those file pages too, mostly of the LLVM library (179 MB), and how
    many of them are resident depends on the page cache: the same code read 52 MB more in a
    venv installed minutes before than in an older one. The batch kernel must be in the disk
    cache already (``bench`` has run it by then): a child that compiles it peaks at the
    compiler's memory (about 600 MB)."""
    r = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, name, str(duration)],
                       capture_output=True, text=True, check=True)
    before, after, ok, anon, files = r.stdout.split()
    return {"peak_memory_mb": float(after), "memory_before_batch_mb": float(before),
            "memory_batch_duration_s": duration, "memory_batch_ok": int(ok),
            "memory_private_mb": float(anon), "memory_mapped_files_mb": float(files)}


def _own_controller(quick: bool) -> dict[str, Any]:
    """Your own controller in the loop: paper 2's LQR in numpy (``control.numpy_lqr``) as a
    Python callable at 100 Hz over 1,000 tilt-rotors (128 with ``quick``) with 1 kHz physics,
    beside the compiled LQR on the same batch at the same rates, measured in the same run."""
    from ..control.numpy_lqr import NumpyLQR
    from ..scenarios.scenario import load_scenario
    from ..sim.batch import prepare_batch, random_targets

    b, n = (128, 200) if quick else (1000, 1000)
    sc = load_scenario(VEHICLES["tilt"]).with_values(duration=n * 1e-3, control_rate=100.0)
    R = random_targets(sc, b, np.random.default_rng(0))
    own = prepare_batch(sc, b, references=R, controller=NumpyLQR(sc.vehicle))
    compiled = prepare_batch(sc, b, references=R)
    for job in (own, compiled):
        job.run()  # compile / warm
    rate_own = b * n / _best(own.run, 3)
    rate_compiled = b * n / _best(compiled.run, 3)
    return {"vehicles": b, "steps": n, "control_rate_hz": 100.0, "physics_rate_hz": 1000.0,
            "own_vehicle_steps_per_s": rate_own,
            "compiled_vehicle_steps_per_s": rate_compiled,
            "ratio_own_to_compiled": rate_own / rate_compiled}


AERO = dict(body_linear=(0.1, 0.1, 0.1), body_quadratic=(0.05, 0.05, 0.05),
            rotor_drag=1e-4, wind=(2.0, 1.0, 0.0), gust=(0.0, 1.0, 0.0), gust_start=0.05,
            gust_duration=0.1)
"""The ``aero`` disturbance of the aerodynamics workload: body drag, rotor drag, a wind and
a gust that starts within the shortest timed run."""


def _aero(quick: bool) -> dict[str, Any]:
    """10,000 tilt-rotors (tilt-stabilize, random targets) with and without the ``aero``
    disturbance on every vehicle, timed in the same run."""
    from ..disturbances import Aero, pack_disturbances
    from ..scenarios.scenario import load_scenario
    from ..sim.batch import prepare_batch, random_targets

    b, n = 10000, STEPS[quick][10000][0]
    sc = load_scenario(VEHICLES["tilt"])
    s = sc.with_values(duration=n * sc.dt, **{"output.sample_period": sc.dt})
    R = random_targets(s, b, np.random.default_rng(0))
    D = np.tile(pack_disturbances((Aero(**AERO),)), (b, 1))
    plain = prepare_batch(s, b, references=R)
    aero = prepare_batch(s, b, references=R, disturbances=D)
    plain.run()
    aero.run()  # compile / warm
    rate_plain = b * n / _best(plain.run, 3)
    rate_aero = b * n / _best(aero.run, 3)
    return {"vehicles": b, "scenario": sc.name, "disturbance": {"type": "aero", **AERO},
            "plain_vehicle_steps_per_s": rate_plain, "aero_vehicle_steps_per_s": rate_aero,
            "ratio_aero_to_plain": rate_aero / rate_plain}


def allocation_bench(quick: bool = False) -> dict[str, Any]:
    """10,000 tilt-rotors with the paper's ``pinv_clip`` allocation and with the
    ``constrained`` one, timed in the same run, two ways: the first 200 steps toward random
    targets (most updates saturated: the worst case, where every update runs the active-set
    solver), and the whole tilt-stabilize scenario (1 s with ``quick``), where the rotors
    saturate only at the start; with the share of controller updates each found saturated."""
    from ..scenarios.scenario import load_scenario, scenario_with
    from ..sim.batch import prepare_batch, random_targets

    b, n = 10000, STEPS[quick][10000][0]
    sc = load_scenario(VEHICLES["tilt"])
    con_sc = scenario_with(sc, {"allocation.method": "constrained"})
    s = sc.with_values(duration=n * sc.dt, **{"output.sample_period": sc.dt})
    R = random_targets(s, b, np.random.default_rng(0))
    out: dict[str, Any] = {"vehicles": b, "scenario": sc.name}
    duration = 1.0 if quick else sc.duration
    # both allocations compile and warm on a short run of the same kernels (the whole
    # scenario's warm-up used to fly it all once more per allocation)
    for warm in (sc, con_sc):
        prepare_batch(warm.with_values(duration=20 * sc.dt), b).run()
    for label, plain, con, repeat in (
            ("random_targets", prepare_batch(s, b, references=R),
             prepare_batch(con_sc.with_values(duration=s.duration,
                                              **{"output.sample_period": sc.dt}), b,
                           references=R), 3),
            ("whole_scenario", prepare_batch(sc.with_values(duration=duration), b),
             prepare_batch(con_sc.with_values(duration=duration), b), 1)):
        steps = int(round(plain.n_steps))
        last: dict[str, Any] = {}

        def run_con() -> None:
            last["result"] = con.run()
        rate_plain = b * steps / _best(plain.run, repeat)
        rate_con = b * steps / _best(run_con, repeat)
        updates = b * (steps // con.control_every)
        out[label] = {"steps": steps, "pinv_clip_vehicle_steps_per_s": rate_plain,
                      "constrained_vehicle_steps_per_s": rate_con,
                      "ratio_constrained_to_pinv_clip": rate_con / rate_plain,
                      "saturated_update_share":
                          float(last["result"].summary[:, L.S_SATURATED].sum()) / updates}
    return out


DRYDEN = dict(intensity=1.0, altitude=10.0, airspeed=5.0, seed=1)
"""The ``dryden`` turbulence of the turbulence workload (beside ``AERO``'s drag)."""


def dryden_bench(quick: bool = False) -> dict[str, Any]:
    """10,000 tilt-rotors (tilt-stabilize) with ``AERO``'s drag and ``DRYDEN``'s turbulence
    on every vehicle: vehicle-steps/s beside the same batch undisturbed and with the drag
    alone (random targets, timed in the same run), and the wall time of the whole scenario
    (1 s with ``quick``) with them, keeping the summary only; and the machine's load
    averages (1, 5, 15 min) before the run."""
    from ..disturbances import Aero, Dryden, pack_disturbances
    from ..scenarios.scenario import load_scenario
    from ..sim.batch import prepare_batch, random_targets

    load = os.getloadavg()
    b, n = 10000, STEPS[quick][10000][0]
    sc = load_scenario(VEHICLES["tilt"])
    s = sc.with_values(duration=n * sc.dt, **{"output.sample_period": sc.dt})
    R = random_targets(s, b, np.random.default_rng(0))
    drag = np.tile(pack_disturbances((Aero(**AERO),)), (b, 1))
    D = np.tile(pack_disturbances((Aero(**AERO), Dryden(**DRYDEN))), (b, 1))
    jobs = {k: prepare_batch(s, b, references=R, disturbances=d)
            for k, d in (("plain", None), ("drag", drag), ("dryden", D))}
    for job in jobs.values():
        job.run()  # compile / warm
    rates = {k: b * n / _best(job.run, 3) for k, job in jobs.items()}
    duration = 1.0 if quick else sc.duration
    full = prepare_batch(sc.with_values(duration=duration), b, disturbances=D)
    t0 = time.perf_counter()
    done = full.run()
    wall = time.perf_counter() - t0
    return {"vehicles": b, "scenario": sc.name, "load_average": list(load),
            "disturbances": {"aero": AERO, "dryden": DRYDEN},
            "plain_vehicle_steps_per_s": rates["plain"],
            "drag_vehicle_steps_per_s": rates["drag"],
            "dryden_vehicle_steps_per_s": rates["dryden"],
            "ratio_dryden_to_plain": rates["dryden"] / rates["plain"],
            "full_run_duration_s": duration, "full_run_wall_s": wall,
            "full_run_ok": int(np.sum(done.status == 0))}


def _print_dryden(d: dict[str, Any]) -> None:
    print(f"turbulence (drag, wind and gust as the aerodynamics workload, plus Dryden), "
          f"{d['vehicles']} tilt-rotors; load average "
          + ", ".join(f"{x:.2f}" for x in d["load_average"]))
    print(f"  {d['dryden_vehicle_steps_per_s']:.4g} vehicle-steps/s; drag alone "
          f"{d['drag_vehicle_steps_per_s']:.4g}; undisturbed "
          f"{d['plain_vehicle_steps_per_s']:.4g} (ratio {d['ratio_dryden_to_plain']:.2f})")
    print(f"  the whole {d['full_run_duration_s']:g} s of {d['scenario']} with them: "
          f"{d['full_run_wall_s']:.1f} s wall ({d['full_run_ok']} of {d['vehicles']} ok)")


ENV_SIZES = (1, 64, 1024)
ENV_WORKLOADS = {"quad": ("rotorlab/QuadHover-v0", "rates"),
                 "tilt": ("rotorlab/TiltHover-v0", "wrench")}


def _env_rate(env: Any, n: int, steps: int, repeat: int) -> float:
    """Env-steps/s of a vector env of ``n`` sub-envs under small random actions (the same
    ones every repeat; episodes that end are reset as the env's autoreset does)."""
    rng = np.random.default_rng(0)
    shape = env.action_space.shape
    actions = rng.uniform(-0.1, 0.1, (steps,) + shape).astype(np.float32)
    env.reset(seed=0)
    for a in actions[:3]:
        env.step(a)                  # compile / warm

    def run() -> None:
        for a in actions:
            env.step(a)
    return n * steps / _best(run, repeat)


def env_bench(quick: bool = False) -> dict[str, Any]:
    """Env-steps/s of the Gymnasium environments (``rotorlab.envs``) at 100 Hz control and
    1 kHz physics: the batch-kernel vector env for ``ENV_SIZES`` sub-envs (and 1024 on all
    threads), beside
    Gymnasium's ``SyncVectorEnv`` over the single env (``gymnasium.make``, its default
    wrappers included) at 64 and 1024, measured in the same run; per vehicle
    (``ENV_WORKLOADS``: the hover task)."""
    try:
        import gymnasium as gym
    except ImportError:
        raise ConfigError("rotorlab bench --env", "gymnasium",
                          "needs gymnasium: pip install 'rotorlab[gym]'") from None
    from ..envs import ENV_IDS, register_envs
    from ..envs.env import RotorlabVectorEnv

    register_envs()
    out: dict[str, Any] = {"control_rate_hz": 100.0, "physics_rate_hz": 1000.0,
                           "cpu_count": os.cpu_count(), "quick": quick}
    for vehicle, (env_id, action) in ENV_WORKLOADS.items():
        r: dict[str, Any] = {"env_id": env_id, "action": action, "vector_env_steps_per_s": {},
                             "sync_env_steps_per_s": {}}
        for n in ENV_SIZES:
            steps = (50 if quick else 300) if n < 1024 else (10 if quick else 100)
            env = RotorlabVectorEnv(n, **ENV_IDS[env_id], action=action)
            r["vector_env_steps_per_s"][str(n)] = _env_rate(env, n, steps, 3)
        # what the kernel alone allows: the same vehicles' control periods (fresh
        # episodes, hover actions) without the numpy around them (actions, observations,
        # rewards, resets)
        fleet, best = env.fleet, float("inf")
        for _ in range(3):
            env.reset(seed=0)
            env.step(np.zeros(env.action_space.shape, np.float32))
            t0 = time.perf_counter()
            for _ in range(20):
                fleet.stepper.advance(fleet.k, fleet.k + fleet.ctrl_every, False)
                fleet.k += fleet.ctrl_every
            best = min(best, time.perf_counter() - t0)
        r["kernel_only_env_steps_per_s_1024"] = 1024 * 20 / best
        # the largest batch on all of numba's threads too (by default a period of 1,024
        # vehicles is too little work to wake them: sim.external.PARALLEL_WORK)
        env = RotorlabVectorEnv(1024, **ENV_IDS[env_id], action=action, parallel=True)
        r["vector_env_steps_per_s_all_threads_1024"] = _env_rate(
            env, 1024, 10 if quick else 100, 3)
        for n in (64, 1024):
            steps = (5 if quick else 20) if n == 1024 else (10 if quick else 50)
            sync = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, action=action)
                                             for _ in range(n)])
            r["sync_env_steps_per_s"][str(n)] = _env_rate(sync, n, steps, 2)
            sync.close()
        r["ratio_1024_to_sync"] = (r["vector_env_steps_per_s"]["1024"]
                                   / r["sync_env_steps_per_s"]["1024"])
        out[vehicle] = r
    return out


def _print_env(res: dict[str, Any]) -> None:
    print(f"Gymnasium environments, {res['control_rate_hz']:.0f} Hz control, "
          f"{res['physics_rate_hz']:.0f} Hz physics (RK4), {res['cpu_count']} CPUs; "
          "env-steps/s")
    for vehicle in ENV_WORKLOADS:
        r = res[vehicle]
        print(f"  {r['env_id']} (action={r['action']})")
        for n, rate in r["vector_env_steps_per_s"].items():
            print(f"    {'vector env, N=' + n:<34}{rate:>12.4g}")
        print(f"    {'vector env, N=1024, all threads':<34}"
              f"{r['vector_env_steps_per_s_all_threads_1024']:>12.4g}")
        print(f"    {'kernel alone, N=1024':<34}{r['kernel_only_env_steps_per_s_1024']:>12.4g}")
        for n, rate in r["sync_env_steps_per_s"].items():
            print(f"    {'SyncVectorEnv, N=' + n:<34}{rate:>12.4g}")
        print(f"    vector env / SyncVectorEnv at N=1024: {r['ratio_1024_to_sync']:.1f}x")


def bench(quick: bool = False) -> dict[str, Any]:
    """Run every workload; the tilt-rotor's figures at the top level, the conventional
    vehicle's under ``"conventional"``, your own controller's under ``"own_controller"``,
    the aerodynamics workload's under ``"aero"``, the turbulence workload's under
    ``"dryden"``, the constrained allocation's under ``"allocation"``."""
    base = numpy_baseline
    res = _workload("tilt", quick, base)
    res["conventional"] = _workload("conventional", quick, base)
    res["own_controller"] = _own_controller(quick)
    res["aero"] = _aero(quick)
    res["dryden"] = dryden_bench(quick)
    res["allocation"] = allocation_bench(quick)
    res["quick"] = quick
    return res


def _controller_scenario(name: str, kind: str) -> Any:
    """A scenario flying controller ``name`` on vehicle ``kind``: the bench's own scenario
    of that vehicle if it uses the controller, else the first built-in one that does from a
    level start (without its disturbances, which the paper controller's workload does not
    have), else the bench's scenario with the controller's default config."""
    import dataclasses

    from ..control.base import CONTROLLERS
    from ..scenarios.scenario import builtin_flying, load_scenario

    s = builtin_flying(name, "tilt_rotor" if kind == "tilt" else kind,
                       first=(VEHICLES[kind],), level_start=True)
    if s is not None:
        return s if not s.disturbances else dataclasses.replace(
            s, name=f"{s.name} without disturbances", disturbances=())
    sc = load_scenario(VEHICLES[kind])
    return dataclasses.replace(sc, name=f"{sc.name} with {name} defaults",
                               controller=CONTROLLERS.get(name).config())


def benched_controller(name: str) -> Any:
    """The spec of the compiled controller ``name``, else a ``ConfigError`` (key
    ``--controller``)."""
    from ..control.base import CONTROLLERS

    spec = CONTROLLERS.get(name, "rotorlab bench", "--controller")
    if name == "external":
        raise ConfigError("rotorlab bench", "--controller", "a Python controller runs "
                          "outside the compiled loop: time simulate_batch with your callable")
    return spec


def controller_bench(name: str, quick: bool = False) -> dict[str, Any]:
    """The 10,000-vehicle batch rate (vehicle-steps/s, random targets, all cores) of
    controller ``name`` on each vehicle it flies, beside the numpy baseline's own version
    of the controller where it has one (``NUMPY_OWN``: the PID, the SE(3) controller), else
    its loop of that vehicle (``BASELINES``: paper 2's LQR or paper 1's SMC, named in the
    output), and the compiled paper controller of the bench's own scenario, measured in the
    same run. ``ConfigError`` for an unknown controller or one outside the kernel."""
    from ..scenarios.scenario import load_scenario

    spec = benched_controller(name)
    base = numpy_baseline
    b = BATCHES[-1]
    n, nn = STEPS[quick][b]
    out: dict[str, Any] = {"controller": name, "vehicles": b, "steps": n,
                           "cpu_count": os.cpu_count(), "quick": quick}
    for kind in ("tilt", "conventional"):
        if ("tilt_rotor" if kind == "tilt" else kind) not in spec.vehicles:
            continue
        rng = np.random.default_rng(0)
        sc = _controller_scenario(name, kind)
        paper = load_scenario(VEHICLES[kind])
        rate, ok = _rotorlab_rate(sc, rng, b, n)
        paper_rate, _ = _rotorlab_rate(paper, rng, b, n)
        if name in NUMPY_OWN and sc.controller_kind == name:
            numpy, baseline = _numpy_own_rate(sc, base, rng, b, nn), NUMPY_OWN[name]
        else:
            numpy, baseline = _numpy_rate(kind, paper, base, rng, b, nn), BASELINES[kind]
        out[kind] = {"scenario": sc.name, "batch_vehicle_steps_per_s": rate, "ok": ok,
                     "numpy_baseline": baseline,
                     "numpy_batch_vehicle_steps_per_s": numpy, "ratio_to_numpy": rate / numpy,
                     "paper_controller": f"{paper.controller_kind} ({paper.name})",
                     "paper_batch_vehicle_steps_per_s": paper_rate,
                     "ratio_to_paper_controller": rate / paper_rate}
    return out


def _print_controller(res: dict[str, Any]) -> None:
    print(f"controller {res['controller']}: batch of {res['vehicles']:,} vehicles, "
          f"{res['steps']} steps, RK4 dt 1 ms, {res['cpu_count']} CPUs (vehicle-steps/s)")
    for kind in ("tilt", "conventional"):
        if kind in res:
            r = res[kind]
            print(f"  {kind} ({r['scenario']}): {r['batch_vehicle_steps_per_s']:.4g} "
                  f"({r['ok']} of {res['vehicles']} ok)")
            print(f"    numpy baseline, {r['numpy_baseline']}: "
                  f"{r['numpy_batch_vehicle_steps_per_s']:.4g}, ratio {r['ratio_to_numpy']:.1f}")
            print(f"    compiled {r['paper_controller']}: "
                  f"{r['paper_batch_vehicle_steps_per_s']:.4g}, ratio "
                  f"{r['ratio_to_paper_controller']:.2f}")


def _print(res: dict[str, Any]) -> None:
    for label, r in (("tilt-rotor + LQR + allocation", res),
                     ("conventional + SMC", res["conventional"])):
        print(f"{label} ({r['scenario']}), RK4 dt 1 ms, {r['cpu_count']} CPUs")
        print(f"  {'workload':<22}{'rotorlab':>14}{'numpy':>14}{'ratio':>9}")
        print(f"  {'single (steps/s)':<22}{r['single_steps_per_s']:>14.4g}"
              f"{r['numpy_single_steps_per_s']:>14.4g}{r['ratio_single']:>9.1f}")
        for b in map(str, BATCHES):
            print(f"  {'batch ' + b + ' (veh-steps/s)':<22}"
                  f"{r['batch_vehicle_steps_per_s'][b]:>14.4g}"
                  f"{r['numpy_batch_vehicle_steps_per_s'][b]:>14.4g}{r['ratio_batch'][b]:>9.1f}")
        print(f"  peak memory, 10,000 vehicles, summary only: {r['peak_memory_mb']:.0f} MB "
              f"({r['memory_before_batch_mb']:.0f} MB before the batch; after it "
              f"{r['memory_private_mb']:.0f} MB private, "
              f"{r['memory_mapped_files_mb']:.0f} MB of mapped files)")
    o = res["own_controller"]
    print(f"own controller in the loop (numpy LQR, a Python callable at "
          f"{o['control_rate_hz']:.0f} Hz, physics {o['physics_rate_hz']:.0f} Hz, "
          f"{o['vehicles']} tilt-rotors)")
    print(f"  {o['own_vehicle_steps_per_s']:.4g} vehicle-steps/s; the compiled LQR on the same "
          f"batch {o['compiled_vehicle_steps_per_s']:.4g} (ratio "
          f"{o['ratio_own_to_compiled']:.2f})")
    a = res["aero"]
    print(f"aerodynamics (body and rotor drag, wind and a gust on every vehicle), "
          f"{a['vehicles']} tilt-rotors")
    print(f"  {a['aero_vehicle_steps_per_s']:.4g} vehicle-steps/s; without it "
          f"{a['plain_vehicle_steps_per_s']:.4g} (ratio {a['ratio_aero_to_plain']:.2f})")
    _print_dryden(res["dryden"])
    _print_allocation(res["allocation"])


def _print_allocation(c: dict[str, Any]) -> None:
    print(f"constrained allocation beside pinv_clip, {c['vehicles']} tilt-rotors")
    for label, what in (("random_targets", "random targets"),
                        ("whole_scenario", f"the whole {c['scenario']}")):
        r = c[label]
        print(f"  {what}, {r['steps']} steps ({100 * r['saturated_update_share']:.1f} % of "
              f"updates saturated): {r['constrained_vehicle_steps_per_s']:.4g} "
              f"vehicle-steps/s; pinv_clip {r['pinv_clip_vehicle_steps_per_s']:.4g} (ratio "
              f"{r['ratio_constrained_to_pinv_clip']:.2f})")


def run_bench(quick: bool = False, as_json: bool = False, env: bool = False,
              controller: str | None = None, dryden: bool = False,
              allocation: bool = False) -> int:
    """CLI entry: print the figures (or one JSON object) of every workload; with ``env``,
    the Gymnasium environments' (``env_bench``); with ``controller``, that controller's
    batch (``controller_bench``); with ``dryden``, the turbulence workload alone
    (``dryden_bench``); with ``allocation``, the allocation workload alone; returns the
    exit code."""
    if env:
        res, show = env_bench(quick), _print_env
    elif dryden:
        res, show = dryden_bench(quick), _print_dryden
    elif allocation:
        res, show = allocation_bench(quick), _print_allocation
    elif controller is not None:
        res, show = controller_bench(controller, quick), _print_controller
    else:
        res, show = bench(quick), _print
    if as_json:
        print(json.dumps(res))
    else:
        show(res)
    return 0
