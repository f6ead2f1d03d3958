"""Runs and comparisons from Python: the same folders and records as the command line."""

import json

import numpy as np
import pytest

import fireswarm
from conftest import QUICK


def test_run_returns_the_summary_and_folder_as_python_objects(small, tmp_path):
    r = fireswarm.run(small, method="ddpg", seed=1, episodes=2, out=tmp_path / "d", overrides=QUICK)
    assert r.summary["method"] == "ddpg" and r.summary["seed"] == 1
    assert r.summary == json.loads((tmp_path / "d" / "summary.json").read_text())
    assert np.isfinite(r.eval["tracking_error_m"])
    np.testing.assert_array_equal(r.metrics["episode"], [0, 1])
    assert r.trajectories["x_m"].dtype == np.float64
    again = fireswarm.load_run(tmp_path / "d")
    assert again.summary == r.summary


def test_bad_input_raises_value_error_naming_the_key_and_writes_nothing(small, tmp_path):
    with pytest.raises(ValueError, match="ddpg.gamma"):
        fireswarm.run(small, method="ddpg", out=tmp_path / "bad", overrides={"ddpg.gamma": 2.0})
    with pytest.raises(ValueError, match="method"):
        fireswarm.run(small, method="dqn", out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


def test_load_run_names_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="not a folder"):
        fireswarm.load_run(tmp_path / "missing")
    (tmp_path / "r").mkdir()
    with pytest.raises(ValueError, match="summary.json"):
        fireswarm.load_run(tmp_path / "r")


def test_truncated_trajectories_are_reported(small, tmp_path):
    r = fireswarm.run(small, method="geometric", out=tmp_path / "g", eval_episodes=1)
    p = tmp_path / "g" / "trajectories.csv"
    p.write_text(p.read_text()[:-40])
    with pytest.raises(ValueError, match="trajectories.csv: line"):
        fireswarm.load_run(r.path).trajectories


def test_compare_in_process_tabulates_every_method_and_seed(small, tmp_path):
    c = fireswarm.compare(small, methods=["geometric", "ddpg"], seeds=2, episodes=2, overrides=QUICK, out=tmp_path / "c")
    rows = {(m["method"]) for m in c.results["methods"]}
    assert rows == {"geometric", "ddpg"}
    assert c.run("ddpg", 1).summary["seed"] == 1


def test_compare_defaults_to_the_command_lines_methods_without_the_robust_rules():
    import inspect

    default = inspect.signature(fireswarm.compare).parameters["methods"].default
    assert tuple(default) == fireswarm.COMPARED
    assert fireswarm.COMPARED == fireswarm.METHODS[: len(fireswarm.COMPARED)]
    assert {"geometric", "weighted", "shared"} <= set(fireswarm.COMPARED)
    assert not {"median", "trimmed_mean", "krum"} & set(fireswarm.COMPARED)


def test_federation_names_are_the_scenario_files_names():
    from fireswarm import _fireswarm

    assert _fireswarm.round_input("trimmed_mean", 3.0, 7.0) == 7.0
    with pytest.raises(ValueError, match="rule: `trimmedmean`.*trimmed_mean"):
        _fireswarm.round_input("trimmedmean", 3.0, 7.0)


def test_replay_writes_a_page_and_a_gif_of_a_run_and_of_a_comparison(small, tmp_path):
    r = fireswarm.run(small, method="geometric", out=tmp_path / "g", eval_episodes=2)
    page, gif = fireswarm.replay(r, episode=1, out=tmp_path / "g.html", gif=tmp_path / "g.gif", width=120)
    assert page.read_text().startswith("<!DOCTYPE html>") and gif.read_bytes()[:6] == b"GIF89a"
    # The default page lies in the run folder.
    assert fireswarm.replay(r.path) == [r.path / "replay-episode0.html"]
    c = fireswarm.compare(small, methods=["geometric", "ddpg"], seeds=1, episodes=1, overrides=QUICK, out=tmp_path / "c")
    (side,) = fireswarm.replay(c.path, seed=0)
    assert side == c.path / "replay-seed0-episode0.html" and side.read_text().count('"label"') == 2
    with pytest.raises(ValueError, match="has episodes 0 to 1"):
        fireswarm.replay(r, episode=5, out=tmp_path / "none.html")
    with pytest.raises(ValueError, match="--gif"):
        fireswarm.replay(c.path, gif=tmp_path / "none.gif")
    assert not (tmp_path / "none.html").exists() and not (tmp_path / "none.gif").exists()


def test_a_shared_policy_on_ring_observations_runs_from_python(small, tmp_path):
    ring = {**QUICK, "env.neighbour_obs": "ring"}
    r = fireswarm.run(small, method="shared", seed=2, episodes=2, out=tmp_path / "s", overrides=ring)
    assert r.summary["method"] == "shared" and np.isfinite(r.eval["tracking_error_m"])
    assert "observations of the two ring neighbours" in " ".join(r.summary["departures_from_paper"])
    assert 'sharing = "all"' in (tmp_path / "s" / "config.toml").read_text()
