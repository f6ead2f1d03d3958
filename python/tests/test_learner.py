"""One learner per UAV, each on its own, with rounds held by a Python server: the same
learners, to the bit, as the in-process `fireswarm run --method weighted` trains (issue 11's
core: one implementation of the maths)."""

import json

import numpy as np
import pytest

import fireswarm
from conftest import APART

SEED, EPISODES = 2, 2


def fly_apart(scenario, method, extra=None):
    """Trains the fleet's learners one per UAV, the world stepped here, rounds after every
    episode; returns the learners."""
    over = fireswarm.as_overrides({**APART, **(extra or {})})
    env = fireswarm.Env(scenario, over, training_for=method)
    learners = [fireswarm.UavLearner(scenario, method, SEED, i, over) for i in range(env.n_agents)]
    fed = json.loads(learners[0].federation_json() or "null")
    for ep in range(EPISODES):
        obs = env.reset(fireswarm.derive_seed(SEED, f"train/{ep}"))
        for lr in learners:
            lr.begin_episode()
        while True:
            actions = np.stack([lr.act(obs[i]) for i, lr in enumerate(learners)])
            nxt, rewards, term, trunc, info = env.step(actions.astype(np.float64))
            for i, lr in enumerate(learners):
                lr.observe(obs[i], actions[i], rewards[i], nxt[i], term, info["spacing_error"][i])
            obs = nxt
            if term or trunc:
                break
        if fed is not None:
            glob, report = fireswarm.federation.hold_round(
                [lr.round_message() for lr in learners], rule=fed["rule"], sigma=fed["sigma"]
            )
            for i in report["included"]:
                learners[i].apply_global(glob)
    return learners


def test_the_evenness_term_is_in_the_rewards_of_a_training_env(small, tmp_path):
    """`training_for` gives the rewards `fireswarm run` trains on, `train.evenness` included:
    learners trained apart on them equal the run's to the bit, and the term changes them."""
    extra = {"train.evenness": 7.0}
    over = {**APART, **extra}
    run = fireswarm.run(small, method="ddpg", seed=SEED, episodes=EPISODES, out=tmp_path / "r", overrides=over)
    team = fireswarm.read_checkpoint(str(run.path / "checkpoints" / "latest.safetensors"))
    for i, lr in enumerate(fly_apart(small, "ddpg", extra)):
        for name, value in lr.state().items():
            expect = team[name] if name.startswith("adam.step.") else team[name][i : i + 1]
            np.testing.assert_array_equal(value, expect, err_msg=f"UAV {i}, {name}")
    plain = fly_apart(small, "ddpg")[0].state()["actor.l1.weight"]
    assert not np.array_equal(plain, team["actor.l1.weight"][0:1]), "the term must change what is learned"


@pytest.mark.parametrize("method", ["weighted", "ddpg"])
def test_learners_trained_apart_equal_the_runs_learners(small, tmp_path, method):
    run = fireswarm.run(small, method=method, seed=SEED, episodes=EPISODES, out=tmp_path / "r", overrides=APART)
    team = fireswarm.read_checkpoint(str(run.path / "checkpoints" / "latest.safetensors"))
    learners = fly_apart(small, method)
    for i, lr in enumerate(learners):
        own = lr.state()
        for name, value in own.items():
            expect = team[name] if name.startswith("adam.step.") else team[name][i : i + 1]
            np.testing.assert_array_equal(value, expect, err_msg=f"UAV {i}, {name}")
    assert learners[0].env_steps == run.metrics["env_steps"][-1]
    # Evaluated and written as the run writes its folder: the same summary, to the bit.
    apart = fireswarm.evaluate_learners(small, method, SEED, learners, tmp_path / "apart", overrides=APART)
    assert apart.summary == run.summary
    assert (apart.path / "summary.json").read_bytes() == (run.path / "summary.json").read_bytes()


def test_a_uav_learner_refuses_bad_input(small):
    with pytest.raises(ValueError, match="vdn"):
        fireswarm.UavLearner(small, "vdn", 0, 0)
    with pytest.raises(ValueError, match="agent"):
        fireswarm.UavLearner(small, "ddpg", 0, 9)
    # Learners trained apart cannot be chosen on validation episodes flown as a team.
    with pytest.raises(ValueError, match="train.select"):
        fireswarm.UavLearner(small, "ddpg", 0, 0, ['train.select="validation"'])
    # A server of learners trained apart has only their reports, not the world's record.
    with pytest.raises(ValueError, match="federation.deviation"):
        fireswarm.UavLearner(small, "weighted", 0, 0, ['federation.deviation="verified"'])
    lr = fireswarm.UavLearner(small, "ddpg", 0, 0)
    with pytest.raises(ValueError, match="expected"):
        lr.act(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="federation"):
        lr.round_message()
    with pytest.raises(ValueError, match="learners for a fleet"):
        fireswarm.evaluate_learners(small, "ddpg", 0, [lr], "unused")
