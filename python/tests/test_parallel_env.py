"""The PettingZoo environment: PettingZoo's own API and seed tests, real bounds, the same
trajectories as the Rust environment, and bad input refused with the key named."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import fireswarm


def test_passes_pettingzoo_parallel_api_test(small):
    parallel_api_test(fireswarm.parallel_env(small), num_cycles=300)


def test_passes_pettingzoo_parallel_seed_test(small):
    parallel_seed_test(lambda: fireswarm.parallel_env(small), num_cycles=100)


def test_builtin_paper_scenario_passes_the_api_test():
    parallel_api_test(fireswarm.parallel_env("paper-3uav"), num_cycles=50)


def test_spaces_have_the_actions_own_ranges_and_observations_stay_inside(small):
    env = fireswarm.parallel_env(small)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2", "uav_3"]
    a = env.action_space("uav_0")
    assert a.dtype == np.float64
    np.testing.assert_array_equal(a.low, [-1, -1, -1, 0, 0])
    np.testing.assert_array_equal(a.high, [1, 1, 1, 1, 1])
    obs, infos = env.reset(seed=5)
    space = env.observation_space("uav_0")
    assert space.shape == (env.core.obs_dim,) and space.dtype == np.float32
    for _ in range(100):
        assert all(space.contains(o) for o in obs.values())
        obs, *_ = env.step({ag: env.action_space(ag).sample() for ag in env.agents})
    assert env.state().shape == env.state_space.shape
    assert env.state_space.contains(env.state())


def test_infos_carry_phi_and_the_event(small):
    env = fireswarm.parallel_env(small)
    env.reset(seed=1)
    # Every UAV flies straight east at full speed: one leaves the 2 km domain.
    straight = np.array([1.0, 0.0, 1.0, 1.0, 1.0])
    for _ in range(400):
        _, _, term, trunc, infos = env.step({ag: straight for ag in env.agents})
        assert isinstance(infos["uav_0"]["phi_m"], float)
        if any(term.values()) or any(trunc.values()):
            break
    assert all(term.values()), "leaving the domain terminates every agent"
    assert infos["uav_0"]["event"]["event"] == "left_domain"
    assert env.agents == []


def test_same_trajectories_as_the_rust_run_for_the_same_seed_and_actions(small, tmp_path):
    # The geometric controller's first evaluation episode, flown by Rust (`fireswarm run`)...
    run = fireswarm.run(small, method="geometric", seed=3, eval_episodes=1, out=tmp_path / "g")
    t = run.trajectories
    # ...and again through the Python environment with the same seed and the same actions.
    env = fireswarm.parallel_env(small)
    env.reset(seed=fireswarm.derive_seed(3, "eval/0"))
    n, xs, ys = len(env.possible_agents), [], []
    while env.agents:
        actions = env.core.geometric_actions()
        env.step({ag: actions[i] for i, ag in enumerate(env.agents)})
        s = env.core.uav_states()
        xs.append(s[:, 0])
        ys.append(s[:, 1])
    assert len(xs) * n == len(t["x_m"])
    np.testing.assert_array_equal(np.concatenate(xs), t["x_m"])
    np.testing.assert_array_equal(np.concatenate(ys), t["y_m"])


def test_episode_metrics_are_what_the_rust_evaluation_reports(small, tmp_path):
    run = fireswarm.run(small, method="geometric", seed=4, out=tmp_path / "g")
    env = fireswarm.parallel_env(small)
    episodes = []
    for k in range(run.summary["eval"]["episodes"]):
        env.reset(seed=fireswarm.derive_seed(4, f"eval/{k}"))
        while env.agents:
            g = env.core.geometric_actions()
            env.step(dict(zip(env.agents, g)))
        episodes.append(env.episode_metrics())
    for key in ("tracking_error_m", "spacing_cv", "burned_fraction", "coverage"):
        assert np.mean([m[key] for m in episodes]) == pytest.approx(run.eval[key], rel=1e-12), key


def test_pickled_env_is_a_fresh_env_of_the_same_scenario(small):
    import pickle

    env = fireswarm.parallel_env(small, overrides={"fleet.n_uavs": 3})
    copy = pickle.loads(pickle.dumps(env))
    assert copy.possible_agents == ["uav_0", "uav_1", "uav_2"]
    np.testing.assert_array_equal(copy.reset(seed=2)[0]["uav_1"], env.reset(seed=2)[0]["uav_1"])


def test_render_draws_the_domain(small):
    env = fireswarm.parallel_env(small, render_mode="rgb_array", render_width=200)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (200, 200, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) >= 3, "burned area, front and UAVs"
    assert fireswarm.parallel_env(small).render() is None


@pytest.mark.parametrize(
    "overrides, key",
    [({"env.dt_s": -1.0}, "env.dt_s"), (["fleet.n_uavs=0"], "fleet.n_uavs"), ({"env.bogus": 1}, "bogus")],
)
def test_bad_overrides_raise_value_error_naming_the_key(small, overrides, key):
    with pytest.raises(ValueError, match=key):
        fireswarm.parallel_env(small, overrides=overrides)


def test_bad_actions_raise_value_error(small):
    env = fireswarm.parallel_env(small)
    env.reset(seed=0)
    good = {ag: np.zeros(5) for ag in env.agents}
    with pytest.raises(ValueError, match="K_phi"):
        env.step({**good, "uav_1": np.array([0, 0, 0, np.nan, 0])})
    with pytest.raises(ValueError, match="uav_2"):
        env.step({k: v for k, v in good.items() if k != "uav_2"})
    with pytest.raises(ValueError, match="5 numbers"):
        env.step({**good, "uav_0": np.zeros(3)})
    with pytest.raises(ValueError, match="5 numbers"):
        env.step({**good, "uav_0": ["a", "b", "c", "d", "e"]})
    with pytest.raises(ValueError, match="unknown agent"):
        env.step({**good, "uav_9": np.zeros(5)})
    with pytest.raises(ValueError, match="no scenario file or built-in"):
        fireswarm.parallel_env("no-such-scenario")


def test_uavs_that_leave_and_join_leave_and_join_the_agents_list(small):
    # UAV 1 lands after 30 s; UAV 3 takes off after 50 s (steps of 1 s).
    roster = [{"agent": 1, "leave_s": 30.0}, {"agent": 3, "join_s": 50.0}]
    env = fireswarm.parallel_env(small, overrides={"roster": roster})
    obs, _ = env.reset(seed=2)
    assert env.agents == ["uav_0", "uav_1", "uav_2"] and set(obs) == set(env.agents)
    for step in range(1, 61):
        before = list(env.agents)
        obs, rewards, terms, truncs, infos = env.step({a: env.action_space(a).sample() * 0 for a in env.agents})
        if step == 30:
            assert terms["uav_1"] and "uav_1" not in env.agents, "it ends its own episode as it leaves"
            assert not terms["uav_0"]
        if step == 50:
            assert "uav_3" in obs and "uav_3" not in before and not terms["uav_3"]
            assert env.agents == ["uav_0", "uav_2", "uav_3"]
    assert env.core.in_flight == [True, False, True, True]
    parallel_api_test(fireswarm.parallel_env(small, overrides={"roster": roster}), num_cycles=80)
