"""One world process stepping the fleet, each UAV's learner flying through its own gRPC link
(threads here, processes on nodes in the Flower app) with rounds between episodes: the
learners and their evaluation equal `fireswarm run`'s to the bit, also when a node restarts
from its checkpoint."""

import json
import threading

import numpy as np
import pytest

import fireswarm
from fireswarm.node import fly_episode
from conftest import APART

SEED, EPISODES = 2, 2


def fly_linked(scenario, method, tmp_path, restart=None):
    """Trains one learner per UAV through a world on loopback, a round after every episode;
    UAV `restart` (if any) is replaced after episode 0 by a new learner loaded from its
    checkpoint. Returns the learners and the world's episode records."""
    over = fireswarm.as_overrides(APART)
    world = fireswarm.WorldServer(
        scenario, method, SEED, overrides=over, episodes=EPISODES, log=str(tmp_path / "world.jsonl")
    )
    n = json.loads(world.describe_json())["n_agents"]
    learners = [fireswarm.UavLearner(scenario, method, SEED, i, over) for i in range(n)]
    fed = json.loads(learners[0].federation_json() or "null")
    # Between episodes every UAV waits for the round (first wait) and its result (second).
    barrier = threading.Barrier(n + 1, timeout=120)
    errors = []

    def uav(i):
        try:
            link = fireswarm.WorldLink(world.address, i)
            for ep in range(EPISODES):
                fly_episode(learners[i], link, ep)
                barrier.wait()
                barrier.wait()
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)
            barrier.abort()

    threads = [threading.Thread(target=uav, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for ep in range(EPISODES):
        barrier.wait()
        if fed is not None:
            glob, report = fireswarm.federation.hold_round(
                [lr.round_message() for lr in learners], rule=fed["rule"], sigma=fed["sigma"]
            )
            for i in report["included"]:
                learners[i].apply_global(glob)
        if restart is not None and ep == 0:
            path = tmp_path / f"uav_{restart}.safetensors"
            learners[restart].save(path)
            fresh = fireswarm.UavLearner(scenario, method, SEED + 1, restart, over)
            fresh.load(path)
            learners[restart] = fresh
        barrier.wait()
    for t in threads:
        t.join()
    assert not errors, errors
    assert world.wait(timeout_s=10)
    records = json.loads(world.records_json())
    world.stop()
    return learners, records


@pytest.mark.parametrize("method", ["weighted", "fedavg"])
def test_learners_on_world_links_equal_the_run(small, tmp_path, method):
    run = fireswarm.run(small, method=method, seed=SEED, episodes=EPISODES, out=tmp_path / "r", overrides=APART)
    learners, records = fly_linked(small, method, tmp_path, restart=1 if method == "weighted" else None)
    assert [r["episode"] for r in records] == list(range(EPISODES))
    assert all(r["events"] == [] for r in records), records
    lines = (tmp_path / "world.jsonl").read_text().splitlines()
    assert [json.loads(line) for line in lines] == records
    apart = fireswarm.evaluate_learners(
        small, method, SEED, learners, tmp_path / "apart", overrides=APART
    )
    assert (apart.path / "summary.json").read_bytes() == (run.path / "summary.json").read_bytes()


def test_a_checkpoint_of_another_uav_is_refused(small, tmp_path):
    a = fireswarm.UavLearner(small, "weighted", 0, 0)
    b = fireswarm.UavLearner(small, "weighted", 0, 1)
    a.save(tmp_path / "a.safetensors")
    before = b.state()
    with pytest.raises(ValueError, match="agent 0 of 4"):
        b.load(tmp_path / "a.safetensors")
    after = b.state()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    with pytest.raises(ValueError, match="no such file"):
        b.load(tmp_path / "missing.safetensors")


def test_a_world_refuses_bad_settings(small):
    with pytest.raises(ValueError, match="on their own"):
        fireswarm.WorldServer(small, "vdn", 0)
    with pytest.raises(ValueError, match="step_timeout_s"):
        fireswarm.WorldServer(small, "ddpg", 0, step_timeout_s=0.0)
    with pytest.raises(ValueError, match="not HOST:PORT"):
        fireswarm.WorldServer(small, "ddpg", 0, address="nowhere")
