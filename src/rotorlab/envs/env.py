"""The Gymnasium classes: :class:`RotorlabEnv` (one episode) and :class:`RotorlabVectorEnv`
(``num_envs`` episodes advanced by one kernel call per step). Both are a ``core.Fleet``
(of one, of ``num_envs``); ``docs/envs.md`` describes spaces, rewards and episodes."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .core import EnvConfig, Fleet, STATUS_LABELS


def _spaces(fleet: Fleet) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    obs = gym.spaces.Box(-np.inf, np.inf, (fleet.obs_dim,), np.float64)
    act = gym.spaces.Box(-1.0, 1.0, (fleet.action_dim,), np.float32)
    return obs, act


class RotorlabEnv(gym.Env):
    """One vehicle, one task (``EnvConfig``'s keywords: ``vehicle``, ``task``, ``action``,
    ``reward``, ``randomize``, ...). Observations float64 (``core.Fleet``), actions
    float32 in ``[-1, 1]``; ``info``: ``status`` (``"ok"``, or why the episode terminated)
    and ``t`` (episode time, s)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, **kwargs: Any) -> None:
        self.config = EnvConfig(**kwargs)
        self.fleet = Fleet(self.config, 1)
        self.observation_space, self.action_space = _spaces(self.fleet)
        self._done = True

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.fleet.reset(np.zeros(1, dtype=np.int64), [self.np_random])
        self._done = False
        return self.fleet.observe()[0][0], {"status": "ok", "t": 0.0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = self.fleet.check_action(action, ())
        if self._done:
            raise RuntimeError(f"{self.config.name}: the episode has ended; call reset()")
        obs, reward, term, trunc, status = self.fleet.step(a)
        self._done = bool(term[0] or trunc[0])
        info = {"status": STATUS_LABELS[int(status[0])],
                "t": float(self.fleet.steps[0] * self.fleet.control_dt)}
        return obs[0], float(reward[0]), bool(term[0]), bool(trunc[0]), info


class RotorlabVectorEnv(VectorEnv):
    """``num_envs`` independent episodes of one configuration, flown together by the batch
    kernel: one kernel call advances them all by one control period.

    Autoreset: ``NEXT_STEP`` (Gymnasium 1.x's default): the step after a sub-environment
    terminates or truncates resets it, ignoring its action there, and returns its first
    observation with reward 0. A bad action (wrong shape, NaN or inf, outside ``[-1, 1]``)
    is refused: ``ValueError`` naming the sub-environments, and no sub-environment is
    stepped. ``info["status"]``: kernel status codes, 0 unless terminated
    (``core.STATUS_LABELS``); ``info["_status"]``: its mask, all true."""

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.config = EnvConfig(**kwargs)
        self.num_envs = int(num_envs)
        self.fleet = Fleet(self.config, self.num_envs)
        self.single_observation_space, self.single_action_space = _spaces(self.fleet)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._all = np.arange(self.num_envs)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment; ``seed``: an int (sub-environment ``i`` gets
        ``seed + i``, as ``SyncVectorEnv`` seeds its envs), one seed per sub-environment,
        or ``None``: each goes on drawing from its own generator (a ``None`` in the list
        too)."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{self.config.name}: reset(seed=...) takes an int or "
                                 f"{self.num_envs} seeds, got {len(seeds)}")
        if seeds[0] is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        self._rngs = [rng if s is None else seeding.np_random(s)[0]
                      for rng, s in zip(self._rngs, seeds)]
        self.fleet.reset(self._all, self._rngs)
        self._autoreset[:] = False
        return self.fleet.observe()[0], {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        a = self.fleet.check_action(actions, (self.num_envs,))
        again = self._autoreset.copy()
        if again.any():
            a = a.copy()
            a[again] = 0.0               # ignored: these sub-environments restart below
        obs, reward, term, trunc, status = self.fleet.step(a)
        if again.any():
            idx = np.flatnonzero(again)
            self.fleet.reset(idx, [self._rngs[i] for i in idx])
            obs[idx] = self.fleet.observe(idx)[0]
            reward[idx] = 0.0
            term[idx] = trunc[idx] = False
            status[idx] = 0
        self._autoreset = term | trunc
        return obs, reward, term, trunc, {"status": status,
                                         "_status": np.ones(self.num_envs, dtype=bool)}
