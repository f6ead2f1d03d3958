"""Scenarios with ``[draw]`` from Python: every episode on a fire of the run's training pool,
picked by the episode's seed, the same in a vector copy and a single environment."""

import numpy as np

import fireswarm

# wildfires-5uav on a coarse grid and a short episode, with a pool of three fires.
DRAWN = ["fire.nx=200", "fire.ny=200", "fire.cell_m=20.0", "env.duration_s=30.0", "draw.pool=3"]


def test_episodes_fly_drawn_fires_picked_by_their_seed():
    env = fireswarm.Env("wildfires-5uav", DRAWN)
    starts = {tuple(env.reset(seed)[0, :2]) for seed in range(6)}
    assert len(starts) == 6, "each seed starts the fleet elsewhere"
    again = fireswarm.Env("wildfires-5uav", DRAWN)
    np.testing.assert_array_equal(env.reset(3), again.reset(3))
    # Another run seed's pool holds other fires, so the same episode seed starts elsewhere.
    other = fireswarm.Env("wildfires-5uav", DRAWN, fire_seed=1)
    assert not np.array_equal(env.reset(3), other.reset(3))


def test_a_vector_copy_flies_what_a_single_env_flies_on_drawn_fires():
    v = fireswarm.VectorEnv("wildfires-5uav", 2, DRAWN)
    obs = v.reset(5)
    single = fireswarm.Env("wildfires-5uav", DRAWN)
    np.testing.assert_array_equal(obs[1], single.reset(fireswarm.derive_seed(5, "vector/1/0")))
    a = np.full((2, 5, 5), 0.5)
    for _ in range(30):
        obs, rewards, _, trunc = v.step(a)
        o1, r1, *_ = single.step(a[1])
        if trunc[1]:
            break
        np.testing.assert_array_equal(obs[1], o1)
        np.testing.assert_array_equal(rewards[1], r1)


def test_parallel_env_takes_the_fire_seed():
    from fireswarm.parallel import parallel_env

    a = parallel_env("wildfires-5uav", overrides=DRAWN, fire_seed=2)
    b = parallel_env("wildfires-5uav", overrides=DRAWN, fire_seed=2)
    oa, _ = a.reset(seed=9)
    ob, _ = b.reset(seed=9)
    for agent in a.possible_agents:
        np.testing.assert_array_equal(oa[agent], ob[agent])
