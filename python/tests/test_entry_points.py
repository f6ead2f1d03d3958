"""The Python entry points hold the command line's standard: bad input raises ValueError or
TypeError naming what is wrong, nothing aborts the interpreter, and a PyTorch policy's float32
actions (or integers, or a strided view) simply work."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import fireswarm


def test_a_vector_env_too_large_for_memory_is_refused_before_allocating(small):
    with pytest.raises(ValueError, match=r"num_envs: .*memory budget"):
        fireswarm.VectorEnv(small, 10**9)
    with pytest.raises(ValueError, match="width"):
        env = fireswarm.Env(small)
        env.reset(0)
        env.render(10**7)


@pytest.mark.parametrize("convert", [
    lambda a: a.astype(np.float32),
    lambda a: np.round(a).astype(np.int64),
    lambda a: a.astype(bool),
    lambda a: np.asfortranarray(a),
    lambda a: np.concatenate([a, a], axis=-1)[..., ::2],  # a strided view
    lambda a: a.tolist(),
])
def test_step_takes_any_real_array_of_the_right_shape(small, convert):
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 1, size=(2, 4, 5))
    v, w = fireswarm.VectorEnv(small, 2), fireswarm.VectorEnv(small, 2)
    v.reset(5), w.reset(5)
    converted = convert(a)
    expected = np.asarray(converted, dtype=np.float64)
    for got, want in zip(v.step(converted), w.step(expected)):
        np.testing.assert_array_equal(got, want)
    e, f = fireswarm.Env(small), fireswarm.Env(small)
    e.reset(5), f.reset(5)
    one = convert(a)[0]
    np.testing.assert_array_equal(e.step(one)[0], f.step(np.asarray(one, dtype=np.float64))[0])


def test_step_refuses_what_is_not_a_real_number(small):
    v = fireswarm.VectorEnv(small, 1)
    v.reset(0)
    with pytest.raises(TypeError, match="real-valued"):
        v.step(np.zeros((1, 4, 5), dtype=complex))
    with pytest.raises(TypeError, match="real-valued"):
        v.step(np.full((1, 4, 5), "x"))
    bad = np.zeros((1, 4, 5), dtype=np.float32)
    bad[0, 2, 1] = np.nan
    with pytest.raises(ValueError, match="a1"):
        v.step(bad)


@pytest.mark.parametrize("override, words", [
    ({"env.extra_obs": ["phi", "phi"]}, ["env.extra_obs", "twice"]),
    ({"env.d_des": "nonsense"}, ["env.d_des", "coverage", "chord", "metres"]),
    ({"federation.scope": ["paper"]}, ["federation.scope", '"paper"', '"actor"', '"all"']),
    ({"env.action_frame": 3}, ["env.action_frame", '"world"', '"front"']),
])
def test_bad_values_are_named_with_what_is_accepted(small, override, words):
    for make in (
        lambda: fireswarm.Env(small, fireswarm.as_overrides(override)),
        lambda: fireswarm.VectorEnv(small, 1, fireswarm.as_overrides(override)),
        lambda: fireswarm.parallel_env(small, overrides=override),
    ):
        with pytest.raises(ValueError) as info:
            make()
        for word in words:
            assert word in str(info.value), str(info.value)


# The fuzz: keys a user touches, with values of every kind, valid or not.
KEYS = ["fleet.n_uavs", "env.d_des", "env.extra_obs", "env.dt_s", "env.duration_s", "env.substeps",
        "fire.nx", "fire.cell_m", "fire.snapshot_s", "uav.v_min_mps", "eval.episodes", "ddpg.buffer",
        "ddpg.batch", "ddpg.gamma", "federation.scope", "federation.tau_g", "train.select"]
VALUES = st.one_of(
    st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
    st.sampled_from(["coverage", "chord", "phi", "gaps", "paper", "last", "", "nonsense"]),
    st.lists(st.sampled_from(["phi", "gaps", "heading", "nope", 3]), max_size=3),
)
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(
    overrides=st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=3),
    num_envs=st.one_of(st.integers(0, 4), st.integers(10**6, 10**15)),
)
def test_fuzz_constructors_refuse_or_build(small, overrides, num_envs, monkeypatch):
    # A small budget keeps what is accepted small: the fuzz is about what is refused.
    monkeypatch.setenv("FIRESWARM_MEMORY_GB", "1")
    for make in (
        lambda: fireswarm.Env(small, fireswarm.as_overrides(overrides)),
        lambda: fireswarm.VectorEnv(small, num_envs, fireswarm.as_overrides(overrides)),
    ):
        try:
            make()
        except ValueError as e:
            assert "`" in str(e) or ":" in str(e), str(e)


ACTIONS = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.float16, np.int8, np.int64, np.uint16, bool]),
    shape=st.sampled_from([(2, 4, 5), (2, 4, 4), (1, 4, 5), (2, 5), (8,)]),
)


@FUZZ
@given(actions=ACTIONS)
def test_fuzz_step_refuses_or_steps(small, actions):
    v = fireswarm.VectorEnv(small, 2)
    v.reset(1)
    try:
        obs, rewards, _, _ = v.step(actions)
    except ValueError as e:
        assert "actions" in str(e) or "a0" in str(e) or "finite" in str(e), str(e)
        return
    assert actions.shape == (2, 4, 5) and np.all(np.isfinite(actions.astype(np.float64)))
    assert np.isfinite(rewards).all()
