"""The vector environment: shapes, auto-reset, the same episodes as single environments."""

import numpy as np
import pytest

import fireswarm


def test_vector_steps_every_copy_and_resets_ended_ones(small):
    v = fireswarm.VectorEnv(small, 3, ["env.duration_s=20.0"])
    obs = v.reset(7)
    assert obs.shape == (3, 4, v.obs_dim) and obs.dtype == np.float32
    actions = np.zeros((3, 4, 5))
    actions[..., 3:] = 1.0
    for step in range(1, 21):
        obs, rewards, term, trunc = v.step(actions)
        assert rewards.shape == (3, 4) and term.shape == (3,) and trunc.shape == (3,)
    assert trunc.all(), "20 one-second steps truncate a 20 s episode"
    np.testing.assert_array_equal(v.final_lengths(), [20, 20, 20])
    assert np.isfinite(v.final_returns()).all()
    # The returned observations are the next episodes' first; the ended ones are kept.
    assert not np.array_equal(obs, v.final_observations())


def test_each_copy_plays_what_a_single_env_plays_from_its_seed(small):
    v = fireswarm.VectorEnv(small, 2)
    obs = v.reset(11)
    single = fireswarm.Env(small)
    first = single.reset(fireswarm.derive_seed(11, "vector/1/0"))
    np.testing.assert_array_equal(obs[1], first)
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(0, 1, size=(2, 4, 5))
        obs, rewards, _, _ = v.step(a)
        o1, r1, *_ = single.step(a[1])
        np.testing.assert_array_equal(obs[1], o1)
        np.testing.assert_array_equal(rewards[1], r1)


def test_vector_refuses_bad_shapes_and_values(small):
    v = fireswarm.VectorEnv(small, 2)
    with pytest.raises(ValueError, match="reset"):
        v.step(np.zeros((2, 4, 5)))
    v.reset(0)
    with pytest.raises(ValueError, match=r"\(2, 4, 5\)"):
        v.step(np.zeros((2, 5, 5)))
    bad = np.zeros((2, 4, 5))
    bad[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="a0"):
        v.step(bad)
    with pytest.raises(ValueError, match="num_envs"):
        fireswarm.VectorEnv(small, 0)
