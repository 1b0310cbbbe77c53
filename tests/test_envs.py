"""The Gymnasium environments (rotorlab.envs): registration, Gymnasium's own checker, the
vector env against single envs, bad actions, episodes' ends and the physics the actions
ask for, each held against a closed-form figure or an independent run."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import rotorlab  # noqa: E402,F401  (registers the environments)
from rotorlab import layout as L  # noqa: E402
from rotorlab.envs import ENV_IDS, register_envs  # noqa: E402
from rotorlab.envs.core import ACTIONS, CENTRE  # noqa: E402
from rotorlab.envs.env import RotorlabEnv, RotorlabVectorEnv  # noqa: E402

G = 9.81


def test_every_id_is_registered_by_import_rotorlab_and_made_by_gymnasium():
    assert len(ENV_IDS) == 6
    for env_id, kw in ENV_IDS.items():
        assert env_id in gym.envs.registry
        env = gym.make(env_id)
        assert env.unwrapped.config.vehicle == kw["vehicle"]
        assert env.unwrapped.config.task == kw["task"]
        vec = gym.make_vec(env_id, num_envs=3)
        assert isinstance(vec.unwrapped, RotorlabVectorEnv) and vec.num_envs == 3


def test_run_after_import_runs_its_callback_after_the_module_and_only_once(tmp_path,
                                                                         monkeypatch):
    """What registers the ids after ``import gymnasium`` without ``import rotorlab``
    importing it, on a module made here: not run before the import, run once after it
    (with the module complete), the module's own attributes intact, and the finder gone."""
    from rotorlab.envs import run_after_import

    (tmp_path / "rl_after_import_probe.py").write_text("VALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    seen: list = []

    def first() -> None:
        seen.append(sys.modules["rl_after_import_probe"].VALUE)

    run_after_import("rl_after_import_probe", first)
    run_after_import("rl_after_import_probe", first)                 # the same: once
    run_after_import("rl_after_import_probe", lambda: seen.append("other"))
    assert seen == []
    import rl_after_import_probe

    assert seen == [42, "other"] and rl_after_import_probe.VALUE == 42
    assert rl_after_import_probe.__spec__.loader.get_filename().endswith("probe.py")
    assert not any(getattr(f, "name", None) == "rl_after_import_probe"
                   for f in sys.meta_path)
    run_after_import("rl_after_import_probe", lambda: seen.append("now"))   # imported
    assert seen == [42, "other", "now"]
    monkeypatch.delitem(sys.modules, "rl_after_import_probe")


def test_register_envs_without_gymnasium_says_so_and_raises_nothing(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium.envs.registration", None)
    assert register_envs() is False


@pytest.mark.filterwarnings("ignore:.*observation space m..imum value is")
@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_gymnasium_check_env_passes_for_every_action_level(env_id):
    from gymnasium.utils.env_checker import check_env

    for action in ACTIONS[ENV_IDS[env_id]["vehicle"]]:
        check_env(gym.make(env_id, action=action).unwrapped, skip_render_check=True)


def test_vector_env_autoreset_mode_is_gymnasium_next_step():
    from gymnasium.vector import AutoresetMode

    assert RotorlabVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("kwargs, n", [
    (dict(vehicle="quad", task="hover", action="rates", arena_radius=3.0,
          episode_seconds=0.15), 66),           # two groups of lanes
    (dict(vehicle="tilt", task="track", action="actuators", episode_seconds=0.2,
          randomize={"mass": 0.2, "inertia": 0.1}), 5),
])
def test_vector_env_transitions_equal_single_envs_with_the_same_seeds(kwargs, n):
    """Against Gymnasium's own SyncVectorEnv over ``n`` single envs (its NEXT_STEP
    autoreset, its seeding ``seed + i``): observations and rewards to 1e-12, the flags and
    each episode's end status exactly."""
    from rotorlab.envs.core import STATUS_LABELS

    steps, seed = 30, 7
    vec = RotorlabVectorEnv(n, **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: RotorlabEnv(**kwargs) for _ in range(n)])
    dim = vec.single_action_space.shape[0]
    actions = np.random.default_rng(3).uniform(-1.0, 1.0, (steps, n, dim)).astype(np.float32)
    np.testing.assert_allclose(vec.reset(seed=seed)[0], sync.reset(seed=seed)[0], rtol=0,
                               atol=1e-12)
    ends = resets = 0
    for k, a in enumerate(actions):
        if k == 25:          # a reset without a seed: each goes on with its own generator
            np.testing.assert_allclose(vec.reset()[0], sync.reset()[0], rtol=0, atol=1e-12)
        o, r, te, tr, info = vec.step(a)
        eo, er, ete, etr, einfo = sync.step(a)
        np.testing.assert_allclose(o, eo, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r, er, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(te, ete)
        np.testing.assert_array_equal(tr, etr)
        for i in np.flatnonzero(te):
            assert STATUS_LABELS[int(info["status"][i])] == einfo["status"][i] != "ok"
        ends += int(te.sum() + tr.sum())
        resets += int(np.sum((r == 0.0) & ~te & ~tr))
    assert ends > 0 and resets > 0       # both paths of the autoreset were taken


def test_reset_with_a_seed_is_reproducible_and_seeds_differ():
    env = RotorlabEnv(vehicle="tilt", task="waypoint")
    a = np.full(6, 0.1, np.float32)
    o1 = env.reset(seed=11)[0]
    s1 = env.step(a)
    o2 = env.reset(seed=11)[0]
    s2 = env.step(a)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(s1[0], s2[0])
    assert s1[1] == s2[1]
    assert not np.array_equal(env.reset(seed=12)[0], o1)


@pytest.mark.parametrize("bad, what", [
    (np.zeros(3), "shape (4,)"), (np.zeros((1, 4)), "shape (4,)"),
    (np.array([0.0, np.nan, 0.0, 0.0]), "not finite"),
    (np.array([0.0, 1.5, 0.0, 0.0]), "outside [-1, 1]"),
    (np.array(["0", "0", "0", "0"]), "real numbers"), (None, "real numbers"),
])
def test_a_bad_action_is_a_value_error_naming_the_env_and_the_shape(bad, what):
    env = RotorlabEnv(vehicle="quad", task="hover")
    env.reset(seed=0)
    with pytest.raises(ValueError) as e:
        env.step(bad)
    msg = str(e.value)
    assert "rotorlab/QuadHover-v0" in msg and "(4,)" in msg and what in msg


def test_a_nan_action_of_one_sub_env_is_refused_and_poisons_no_other():
    kwargs = dict(vehicle="tilt", task="hover", action="wrench")
    vec, twin = RotorlabVectorEnv(4, **kwargs), RotorlabVectorEnv(4, **kwargs)
    vec.reset(seed=5)
    twin.reset(seed=5)
    bad = np.zeros((4, 6), np.float32)
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"sub-environment\(s\) \[2\].*\(4, 6\)"):
        vec.step(bad)
    with pytest.raises(ValueError, match=r"shape \(4, 6\)"):
        vec.step(np.zeros((3, 6)))
    good = np.full((4, 6), 0.05, np.float32)
    for _ in range(3):      # the refused calls changed nothing: the twin never saw them
        got, want = vec.step(good), twin.step(good)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
    assert np.isfinite(got[0]).all()


def _state(env):
    return env.unwrapped.fleet.x[0]


def test_hover_wrench_holds_and_extra_thrust_climbs_as_newton_says():
    """A level vehicle at rest: thrust m g holds it; (1 + a) m g accelerates it up at
    a g, so z(t) = z0 - a g t^2 / 2 (NED) exactly (RK4 of a constant acceleration)."""
    for vehicle, dim in (("quad", 4), ("tilt", 6)):
        env = RotorlabEnv(vehicle=vehicle, task="waypoint", action="wrench")
        env.reset(seed=1)
        z0 = _state(env)[L.PZ]
        for _ in range(10):
            env.step(np.zeros(dim, np.float32))
        assert abs(_state(env)[L.PZ] - z0) < 1e-9
        a = np.zeros(dim, np.float32)
        a[0 if vehicle == "quad" else 2] = 0.5
        for _ in range(20):
            env.step(a)
        assert _state(env)[L.PZ] - z0 == pytest.approx(-0.5 * 0.5 * G * 0.2 ** 2, abs=1e-9)


def test_domain_randomised_mass_sinks_under_the_nominal_hover_thrust():
    """Thrust m0 g on a vehicle of mass m: z'' = g (1 - m0 / m), NED."""
    env = RotorlabEnv(vehicle="quad", task="waypoint", action="wrench",
                      randomize={"mass": 0.3})
    env.reset(seed=4)
    m0 = env.unwrapped.fleet.scenario.vehicle.mass
    m = env.unwrapped.fleet.stepper.ga.region("params")[0, L.P_MASS]
    assert m != m0 and abs(m / m0 - 1.0) <= 0.3
    z0 = _state(env)[L.PZ]
    for _ in range(20):
        env.step(np.zeros(4, np.float32))
    assert _state(env)[L.PZ] - z0 == pytest.approx(0.5 * G * (1 - m0 / m) * 0.2 ** 2,
                                                   abs=1e-9)


def test_rates_action_rate_loop_follows_its_discrete_pole():
    """Roll-rate command a = 0.1 (0.6 rad/s) from rest: each 10 ms period the P loop
    (gain 20 1/s, moment held, gyroscopic term cancelled) removes 20 % of the error, so
    p_k = 0.6 (1 - 0.8^k); only the rotors' small gyroscopic coupling departs from it."""
    env = RotorlabEnv(vehicle="quad", task="waypoint", action="rates")
    env.reset(seed=2)
    for k in range(1, 21):
        env.step(np.array([0.0, 0.1, 0.0, 0.0], np.float32))
        p, q, r = _state(env)[L.WX:L.WX + 3]
        assert p == pytest.approx(0.6 * (1.0 - 0.8 ** k), abs=1e-6)
        assert abs(q) < 1e-5 and abs(r) < 1e-9


def test_zero_thrust_crashes_at_the_free_fall_time():
    env = RotorlabEnv(vehicle="quad", task="waypoint", action="wrench")
    env.reset(seed=3)
    h = -_state(env)[L.PZ]              # height above the ground plane z = 0
    for k in range(1, 500):
        obs, r, te, tr, info = env.step(np.array([-1.0, 0, 0, 0], np.float32))
        if te:
            break
    assert info["status"] == "crashed" and r == -100.0 and not tr
    assert (k - 1) * 0.01 <= math.sqrt(2 * h / G) <= k * 0.01
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4, np.float32))


def test_flip_and_leaving_the_arena_terminate_with_their_status():
    env = RotorlabEnv(vehicle="quad", task="waypoint", action="rates")
    env.reset(seed=0)
    for _ in range(200):
        obs, r, te, tr, info = env.step(np.array([0.0, 1.0, 0.0, 0.0], np.float32))
        if te:
            break
    assert info["status"] == "flip" and obs[17] < 0.0      # R33 < cos(90 deg)
    env = RotorlabEnv(vehicle="tilt", task="waypoint", action="wrench", arena_radius=6.0)
    env.reset(seed=0)
    for _ in range(500):
        obs, r, te, tr, info = env.step(np.array([0, 0, 1.0, 0, 0, 0], np.float32))
        if te:
            break
    assert info["status"] == "diverged"
    assert np.linalg.norm(_state(env)[L.PX:L.PX + 3] - CENTRE) > 6.0


def test_time_limit_truncates_without_terminating():
    env = RotorlabEnv(vehicle="tilt", task="track", episode_seconds=0.25)
    env.reset(seed=0)
    ends = [env.step(np.zeros(6, np.float32))[2:4] for _ in range(25)]
    assert ends[-1] == (False, True) and all(e == (False, False) for e in ends[:-1])


def test_reward_weights_are_the_documented_terms():
    """Only the position weight: the reward is minus the position error, which the
    observation holds scaled by 1 / scaling.position."""
    env = RotorlabEnv(vehicle="tilt", task="track", scaling={"position": 4.0},
                      reward={"alive": 0.0, "position": 2.0, "velocity": 0.0, "tilt": 0.0,
                              "rate": 0.0, "action": 0.0})
    env.reset(seed=9)
    for _ in range(5):
        obs, r, *_ = env.step(np.full(6, 0.2, np.float32))
        assert r == pytest.approx(-2.0 * np.linalg.norm(4.0 * obs[0:3]), rel=1e-12)


@pytest.mark.parametrize("kwargs, what", [
    (dict(reward={"speed": 1.0}), "unknown key"),
    (dict(control_rate=300.0), "must divide the plant's 1000 Hz"),
    (dict(vehicle="tilt", action="rates"), "must be one of"),
    (dict(task="loop"), "task must be one of"),
    (dict(episode_seconds=-1.0), "positive"),
])
def test_a_bad_setting_is_a_value_error_saying_what_is_allowed(kwargs, what):
    with pytest.raises(ValueError, match=what):
        RotorlabEnv(**kwargs)


def test_track_observation_follows_the_helix_reference():
    """Observation entries 6:9 are the helix's velocity, r w in x and y, -c in z."""
    env = RotorlabEnv(vehicle="tilt", task="track", scaling={"velocity": 1.0})
    env.reset(seed=6)
    from rotorlab.references import helix as H

    R = env.unwrapped.fleet.task_R[0]
    r, w, c = R[H.RP_RADIUS], R[H.RP_RATE], R[H.RP_CLIMB]
    for k in range(1, 4):
        obs = env.step(np.zeros(6, np.float32))[0]
        t = 0.01 * k
        np.testing.assert_allclose(obs[6:9], [r * w * math.cos(w * t), r * w * math.sin(w * t),
                                              -c], rtol=0, atol=1e-12)


def test_random_policy_smoke_2000_steps():
    env = gym.make("rotorlab/QuadHover-v0")
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    episodes = 0
    for _ in range(2000):
        obs, r, te, tr, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and np.isfinite(r)
        if te or tr:
            episodes += 1
            obs, _ = env.reset()
    assert episodes > 0


def test_the_ppo_example_compiles():
    import py_compile
    from pathlib import Path

    py_compile.compile(str(Path(__file__).parents[1] / "examples" / "train_hover_ppo.py"),
                       doraise=True)
