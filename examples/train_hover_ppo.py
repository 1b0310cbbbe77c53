"""Train PPO (stable-baselines3) to hover paper 1's quadrotor: ``rotorlab/QuadHover-v0``
with the collective-thrust + body-rates action (the rate loop of ``docs/envs.md``).

Not part of the test suite, and not trained to a result in this repository: the suite
only checks that this file compiles. Needs ``pip install 'rotorlab[gym]' stable-baselines3``
(stable-baselines3 brings PyTorch).

stable-baselines3 steps its own ``VecEnv`` API (same-step autoreset, terminal observations
in ``info``), not Gymnasium's ``VectorEnv``, so this uses its ``make_vec_env`` over the
single env; the batch-kernel vector env (``gymnasium.make_vec(env_id, num_envs=N)``)
serves learners written against Gymnasium's vector API.

    python examples/train_hover_ppo.py --steps 200000 --envs 8 --out out/ppo_hover
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200_000, help="environment steps")
    ap.add_argument("--envs", type=int, default=8, help="parallel environments")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/ppo_hover", help="folder for the trained policy")
    args = ap.parse_args()

    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import rotorlab  # noqa: F401  (registers the environments)

    env_id = "rotorlab/QuadHover-v0"
    venv = make_vec_env(env_id, n_envs=args.envs, seed=args.seed,
                        env_kwargs={"action": "rates"})
    model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, gamma=0.99,
                learning_rate=3e-4, seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.steps)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "policy")

    # evaluate: mean return and final position error over 10 seeded episodes
    env = gym.make(env_id, action="rates")
    returns, errors = [], []
    for seed in range(10):
        obs, _ = env.reset(seed=1000 + seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(action)
            total += r
            done = term or trunc
        returns.append(total)
        errors.append(float(np.linalg.norm(obs[0:3]) * 2.0))   # scaling.position = 2 m
    print(f"mean return {np.mean(returns):.1f}, final position error {np.mean(errors):.3f} m "
          f"(mean of 10 episodes)")


if __name__ == "__main__":
    main()
