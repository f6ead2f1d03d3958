"""The federation server's maths from Python: the paper's weights, clients left out by name."""

import numpy as np
import pytest

from fireswarm import federation

T = {"actor.head.v_d.weight": (2, 3), "actor.head.v_d.bias": (3,)}


def client(value: float) -> dict:
    return {name: np.full(shape, value, dtype=np.float32) for name, shape in T.items()}


def test_weighted_round_is_the_papers_performance_weighted_mean():
    devs = [0.1, 0.4, 0.9]
    glob, report = federation.round(T, [client(1.0), client(2.0), client(4.0)], devs, rule="weighted", sigma=0.5)
    w = np.exp(-np.array(devs) / 0.5)
    w /= w.sum()
    np.testing.assert_allclose(report["weights"], w, rtol=1e-12)
    assert report["included"] == [0, 1, 2] and report["excluded"] == []
    expected = np.float32(w @ np.array([1.0, 2.0, 4.0]))
    for name, shape in T.items():
        assert glob[name].shape == shape and glob[name].dtype == np.float32
        np.testing.assert_array_equal(glob[name], np.full(shape, expected, dtype=np.float32))


def test_fedavg_weights_by_samples_and_bad_clients_are_left_out_with_the_reason():
    bad = client(3.0)
    bad["actor.head.v_d.bias"][1] = np.nan
    misshapen = {**client(1.0), "actor.head.v_d.weight": np.zeros((3, 2), dtype=np.float32)}
    missing = {"actor.head.v_d.weight": np.zeros((2, 3), dtype=np.float32)}
    clients = [client(1.0), bad, misshapen, missing, client(3.0)]
    glob, report = federation.round(T, clients, [100, 100, 100, 100, 300], rule="fedavg")
    assert report["included"] == [0, 4]
    reasons = dict(report["excluded"])
    assert "non-finite" in reasons[1] and "shape" in reasons[2] and "missing" in reasons[3]
    np.testing.assert_allclose(report["weights"], [0.25, 0, 0, 0, 0.75])
    np.testing.assert_array_equal(glob["actor.head.v_d.bias"], np.full(3, 2.5, dtype=np.float32))


def test_no_valid_client_skips_the_round_and_blend_moves_part_way():
    glob, report = federation.round(T, [client(np.nan)], [0.2])
    assert glob is None and report["skipped"] == "no valid client"
    # Finite uploads whose mean is too large to blend toward (5 000 > 1 000) change nothing either.
    glob, report = federation.round(T, [client(1.0), client(1e4)], [1, 1], rule="fedavg")
    assert glob is None and "too large" in report["skipped"] and report["included"] == [0, 1]
    out = federation.blend(np.zeros(4), np.ones(4), 0.25)
    np.testing.assert_array_equal(out, np.full(4, 0.25, dtype=np.float32))
    assert federation.scope_includes("paper", "actor.head.v_d.weight")
    assert not federation.scope_includes("paper", "actor.head.heading.weight")
    with pytest.raises(ValueError, match="sigma"):
        federation.log_weights([0.1], "weighted", sigma=0.0)
    with pytest.raises(ValueError, match="rule"):
        federation.log_weights([0.1], "mean")
    with pytest.raises(ValueError, match="trim"):
        federation.round(T, [client(1.0)], [1.0], rule="trimmed_mean", trim=0.5)


def test_robust_rules_ignore_the_inputs_and_bound_an_outlier():
    clients = [client(1.0), client(2.0), client(1e30), client(3.0), client(2.5)]
    # Whatever the inputs say (here one client claims a far larger replay), every client counts alike.
    glob, report = federation.round(T, clients, [100, 100, 1e9, 100, 100], rule="median")
    np.testing.assert_array_equal(glob["actor.head.v_d.bias"], np.full(3, 2.5, dtype=np.float32))
    assert report["weights"][4] == 1.0 and report["weights"][2] == 0.0
    glob, report = federation.round(T, clients, [1.0] * 5, rule="trimmed_mean", trim=0.2)
    # 1e30 and 1 dropped at each coordinate: the mean of 2, 2.5 and 3.
    np.testing.assert_array_equal(glob["actor.head.v_d.weight"], np.full((2, 3), 2.5, dtype=np.float32))
    glob, report = federation.round(T, clients, [1.0] * 5, rule="krum", krum_f=1)
    # Scores over the 2 nearest: client 4 (2.5) is 0.5 from both 2 and 3.
    assert report["weights"] == [0.0, 0.0, 0.0, 0.0, 1.0] and len(report["scores"]) == 5
    np.testing.assert_array_equal(glob["actor.head.v_d.bias"], client(2.5)["actor.head.v_d.bias"])
    glob, report = federation.round(T, clients[:4], [1.0] * 4, rule="krum", krum_f=1)
    assert glob is None and "at least 5" in report["skipped"]
