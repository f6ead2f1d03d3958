"""What flying across processes costs (docs/flower.md):

    target/py/bin/python python/bench/bench_federated.py [--episodes 6]

The same training (the test scenario python/tests/small.toml with 3 UAVs, `weighted`, the
run's DDPG settings, a round after every episode) three ways:

- in process: ``fireswarm.run`` (its ``timing.json``);
- world link: the world process's gRPC server in this process, one thread per UAV learner
  on its own link, rounds held here between episodes (``fireswarm.federation.hold_round``);
- Flower: ``python -m fireswarm flower``'s processes (SuperLink with TLS and node
  authentication, 3 SuperNodes, the world), per round from its ``federation.jsonl``.

Per episode: the wall time of the steps; per round: the server's aggregation alone, and for
Flower the whole round (messages out, ClientApp start, flying, replies).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import threading
import time
from pathlib import Path

import fireswarm
from fireswarm.flower.launch import launch
from fireswarm.flower.settings import Settings
from fireswarm.node import fly_episode

SCENARIO = str(Path(__file__).resolve().parents[1] / "tests" / "small.toml")
OVERRIDES = ["fleet.n_uavs=3"]
SEED = 100


def in_process(episodes: int, tmp: Path) -> dict[str, float]:
    run = fireswarm.run(SCENARIO, "weighted", SEED, episodes=episodes, out=tmp / "inproc", overrides=OVERRIDES)
    t = json.loads((run.path / "timing.json").read_text())
    return {"episode_s": t["training_s"] / episodes, "steps": t["training_env_steps"] / episodes}


def linked(episodes: int) -> dict[str, float]:
    world = fireswarm.WorldServer(SCENARIO, "weighted", SEED, overrides=OVERRIDES, episodes=episodes)
    n = json.loads(world.describe_json())["n_agents"]
    learners = [fireswarm.UavLearner(SCENARIO, "weighted", SEED, i, OVERRIDES) for i in range(n)]
    fed = json.loads(learners[0].federation_json())
    barrier = threading.Barrier(n + 1)
    flown: list[float] = []
    rounds: list[float] = []

    def uav(i: int) -> None:
        link = fireswarm.WorldLink(world.address, i)
        for ep in range(episodes):
            barrier.wait()
            fly_episode(learners[i], link, ep)
            barrier.wait()
            barrier.wait()

    threads = [threading.Thread(target=uav, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for _ in range(episodes):
        barrier.wait()
        t0 = time.perf_counter()
        barrier.wait()
        flown.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        glob, report = fireswarm.federation.hold_round(
            [lr.round_message() for lr in learners], rule=fed["rule"], sigma=fed["sigma"]
        )
        for i in report["included"]:
            learners[i].apply_global(glob)
        rounds.append(time.perf_counter() - t0)
        barrier.wait()
    for t in threads:
        t.join()
    steps = statistics.mean(r["steps"] for r in json.loads(world.records_json()))
    world.stop()
    return {"episode_s": statistics.median(flown), "round_s": statistics.median(rounds), "steps": steps}


def flower(episodes: int, tmp: Path) -> dict[str, float]:
    out = tmp / "flower"
    s = Settings(
        scenario=SCENARIO, method="weighted", seed=SEED, episodes=episodes, overrides=tuple(OVERRIDES),
        world="", out=str(out), round_timeout_s=600.0, min_nodes=0,
    )  # fmt: skip
    launch(s, 3, episodes, tmp / "work")
    rounds = [json.loads(line) for line in (out / "federation.jsonl").read_text().splitlines()]
    world = [json.loads(line) for line in (tmp / "work" / "world.jsonl").read_text().splitlines()]
    return {
        # From the world's start of each episode to its last step: the nodes' start-up and
        # their wait for each other at the episode's start are in round_s, not here.
        "episode_s": statistics.median(r["wall_s"] for r in world),
        "round_s": statistics.median(r["wall_s"] for r in rounds),
        "steps": statistics.mean(r["steps"] for r in world),
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=6)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rows = {
            "in process": in_process(a.episodes, tmp),
            "world link (threads)": linked(a.episodes),
            "Flower (processes, TLS)": flower(a.episodes, tmp),
        }
    print(f"{a.episodes} episodes of {SCENARIO} with 3 UAVs, weighted, a round after every episode")
    print("| how | steps per episode | episode, s | µs per step | round, s |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        per_step = 1e6 * r["episode_s"] / r["steps"]
        round_s = f"{r['round_s']:.4f}" if "round_s" in r else "—"
        print(f"| {name} | {r['steps']:.0f} | {r['episode_s']:.3f} | {per_step:.0f} | {round_s} |")


if __name__ == "__main__":
    main()
