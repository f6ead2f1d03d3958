"""Agent-steps per second from Python, random actions (docs/performance.md):

    target/py/bin/python python/bench/bench_env.py [--seconds 5]

- ``VectorEnv``: ``num_envs`` copies stepped as one (num_envs, n_agents, 5) array;
- ``parallel_env``: PettingZoo dicts, one step of one environment per call.

Both for paper-5uav as built in (shield and collision avoidance on) and as the paper's
environment (``--set``s that docs/tuning-log.md lists). Actions are uniform in each component's
range, drawn ahead in a pool of 64 batches so that numpy's generator is not what is timed.
One thread: the environment runs on one core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fireswarm

PAPER_ENV = {"env.extra_obs": [], "env.action_frame": "world", "env.shield_m": 0.0, "env.avoid_horizon_s": 0.0}


def _timed(step, seconds: float) -> tuple[int, float]:
    calls, t0 = 0, time.perf_counter()
    while True:
        for _ in range(50):
            step(calls)
            calls += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return calls, dt


def bench_vector(scenario, overrides, num_envs, seconds):
    v = fireswarm.VectorEnv(scenario, num_envs, fireswarm.as_overrides(overrides))
    v.reset(0)
    lo, hi = fireswarm.Env.action_bounds()
    pool = np.random.default_rng(0).uniform(lo, hi, size=(64, num_envs, v.n_agents, 5))
    calls, dt = _timed(lambda k: v.step(pool[k % 64]), seconds)
    return calls * num_envs * v.n_agents / dt


def bench_parallel(scenario, overrides, seconds):
    env = fireswarm.parallel_env(scenario, overrides=overrides)
    env.reset(seed=0)
    lo, hi = fireswarm.Env.action_bounds()
    rng = np.random.default_rng(0)
    pool = [{a: rng.uniform(lo, hi) for a in env.possible_agents} for _ in range(64)]
    n = len(env.possible_agents)

    def step(k):
        if not env.agents:
            env.reset()
        env.step(pool[k % 64])

    calls, dt = _timed(step, seconds)
    return calls * n / dt


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--num-envs", type=int, default=64)
    a = p.parse_args()
    print(f"fireswarm {fireswarm.__version__}, random actions, {a.seconds:g} s each")
    for label, over in (("paper-5uav as built in", None), ("paper-5uav, the paper's environment", PAPER_ENV)):
        vec = bench_vector("paper-5uav", over, a.num_envs, a.seconds)
        par = bench_parallel("paper-5uav", over, a.seconds)
        print(f"{label}: VectorEnv({a.num_envs}) {vec / 1e6:.2f} M agent-steps/s; parallel_env {par / 1e3:.0f} k agent-steps/s")


if __name__ == "__main__":
    main()
