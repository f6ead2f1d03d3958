"""Train one shared SB3 policy for every UAV (parameter sharing) through SuperSuit, then fly it
once without noise and compare it with the geometric controller on the same seed.

    target/py/bin/python examples/sb3_supersuit.py --timesteps 200000   # docs/python.md

SuperSuit turns the PettingZoo ``ParallelEnv`` into a vector env whose "environments" are the
UAVs; SB3's PPO trains on it like on a single-agent task. Any SB3 algorithm for Box actions
(SAC, TD3, A2C) drops in for PPO.
"""

from __future__ import annotations

import argparse

import numpy as np
import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

import fireswarm


def fly(env: fireswarm.ParallelEnv, act, seed: int) -> str:
    """One episode, with the metrics `fireswarm run` reports."""
    obs, _ = env.reset(seed=seed)
    while env.agents:
        obs, *_ = env.step(act(obs))
    m = env.episode_metrics()
    return (
        f"tracking {m['tracking_error_m']:.1f} m, spacing cv {m['spacing_cv']:.3f}, "
        f"avg reward {m['team_return'] / len(m['returns']):.3g}, near misses {m['near_misses']}"
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="paper-3uav")
    p.add_argument("--timesteps", type=int, default=200_000, help="agent-steps of training")
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = p.parse_args()

    env = fireswarm.parallel_env(a.scenario, overrides=a.set)
    # The reward is in metres and thousands per step (SPEC §4): scaled for PPO's value head.
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")
    from stable_baselines3.common.vec_env import VecNormalize

    vec = VecNormalize(vec, norm_obs=True, norm_reward=True)
    # SuperSuit's vector env has no `seed()`, which `PPO(seed=...)` calls: seed torch and numpy
    # here, and the environment through its first reset.
    set_random_seed(a.seed)
    vec.seed = lambda seed=None: [None]
    model = PPO("MlpPolicy", vec, n_steps=512, batch_size=256, verbose=0)
    model.learn(total_timesteps=a.timesteps)

    test = fireswarm.parallel_env(a.scenario, overrides=a.set)

    def learned(obs):
        o = vec.normalize_obs(np.stack([obs[ag] for ag in test.agents]))
        actions, _ = model.predict(o, deterministic=True)
        return dict(zip(test.agents, actions.astype(np.float64)))

    def geometric(_obs):
        g = test.core.geometric_actions()
        return dict(zip(test.agents, g))

    seed = fireswarm.derive_seed(a.seed, "eval/0")
    print(f"{a.scenario}, {a.timesteps} agent-steps of PPO (shared policy)")
    print("  ppo      ", fly(test, learned, seed))
    print("  geometric", fly(test, geometric, seed))


if __name__ == "__main__":
    main()
