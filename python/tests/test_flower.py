"""The federated run on Flower as separate processes on loopback — a SuperLink with TLS and
SuperNode authentication, three SuperNodes (one UAV learner each), the world process, `flwr
run` — against the in-process run: the same algorithm to the bit; a node without a
registered key refused; a node killed mid-run leaves its round to the others and rejoins
from its checkpoint."""

import dataclasses
import hashlib
import json
import time
from pathlib import Path

import numpy as np
import pytest

import fireswarm
from fireswarm.flower.launch import Federation, launch
from fireswarm.flower.settings import Settings
from conftest import APART, QUICK

SEED = 2
N = 3
# The SHA-256 of the Flower run's summary.json, pinned before the configuration refactoring
# of the Rust crates (crates/fireswarm-experiment/tests/golden.rs pins the in-process runs'),
# taken without its `format` and `spacing_cv_around` lines, the fields added since.
SUMMARY_SHA256 = {
    "weighted": "781dbea6448d1d7632b0572fe24ff411f1dd574586ad243aa3bcbecaa4e5ce94",
    "fedavg": "1a41d150f9013ec9c4a9f23c4da7ebb244a4293a6dc6651ca949924dd4f0dd36",
}


def settings(small, method, out, episodes, round_timeout_s=120.0):
    over = tuple(fireswarm.as_overrides(APART)) + (f"fleet.n_uavs={N}",)
    return Settings(
        scenario=small, method=method, seed=SEED, episodes=episodes, overrides=over, world="",
        out=str(out), round_timeout_s=round_timeout_s, min_nodes=0,
    )  # fmt: skip


def lines(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


@pytest.mark.parametrize("method", ["weighted", "fedavg", "median", "krum"])
def test_a_flower_run_equals_the_in_process_run(small, tmp_path, method):
    s = settings(small, method, tmp_path / "flower", episodes=2)
    if method == "krum":
        # Three clients: Krum can assume no faulty one (it needs 2f + 3).
        s = dataclasses.replace(s, overrides=s.overrides + ("federation.krum_f=0",))
    if method == "median":
        # A faulty client, its noise injected by its own ClientApp as the trainer injects it.
        s = dataclasses.replace(s, overrides=s.overrides + ('federation.faulty=[{agent = 1, kind = "random"}]',))
    out = launch(s, N, 2, tmp_path / "work")
    ref = fireswarm.run(small, method=method, seed=SEED, episodes=2, out=tmp_path / "ref", overrides=list(s.overrides))
    assert (out / "summary.json").read_bytes() == (ref.path / "summary.json").read_bytes()
    text = (out / "summary.json").read_text()
    assert '  "format": 1,\n' in text
    if method in SUMMARY_SHA256:
        pinned = text.replace('  "format": 1,\n', "", 1)
        pinned = "".join(line for line in pinned.splitlines(keepends=True) if '"spacing_cv_around"' not in line)
        digest = hashlib.sha256(pinned.encode()).hexdigest()
        assert digest == SUMMARY_SHA256[method]
    rounds, ref_rounds = lines(out / "federation.jsonl"), lines(ref.path / "federation.jsonl")
    assert [r["weights"] for r in rounds] == [r["weights"] for r in ref_rounds]
    assert [r.get("scores") for r in rounds] == [r.get("scores") for r in ref_rounds]
    if method == "krum":
        assert all(sorted(r["weights"]) == [0.0, 0.0, 1.0] and len(r["scores"]) == N for r in rounds), rounds
    if method == "median":
        assert all(r["faulty"] == [1] for r in ref_rounds) and [r["faulty"] for r in rounds] == [[1], [1]], rounds
        assert json.loads(text)["departures_from_paper"].count("faulty client: UAV 1 uploads `random` from round 0") == 1
    assert [r["inputs"] for r in rounds] == [r["inputs"] for r in ref_rounds]
    assert all(r["included"] == list(range(N)) and r["missing"] == [] for r in rounds), rounds
    assert all(r["bytes"]["up"] > 0 for r in rounds)
    assert all(r["events"] == [] for r in lines(tmp_path / "work" / "world.jsonl"))


def test_a_flower_run_on_drawn_fires_equals_the_in_process_run(tmp_path):
    drawn = str(Path(__file__).parent / "small_drawn.toml")
    s = settings(drawn, "weighted", tmp_path / "flower", episodes=2)
    out = launch(s, N, 2, tmp_path / "work")
    ref = fireswarm.run(drawn, method="weighted", seed=SEED, episodes=2, out=tmp_path / "ref", overrides=list(s.overrides))
    assert (out / "summary.json").read_bytes() == (ref.path / "summary.json").read_bytes()


def test_a_node_whose_key_is_not_registered_is_refused(tmp_path):
    fed = Federation(tmp_path / "work")
    try:
        fed.start_superlink()
        assert "https://127.0.0.1" in fed.log("superlink"), "the Fleet API runs over TLS"
        member, public = fed.node_key(0)
        fed.register(public)
        stranger, _ = fed.node_key("stranger")
        refused = fed.start_node(1, stranger, "127.0.0.1:1")
        assert refused.wait(timeout=120) != 0
        assert "No SuperNode found with the given public key" in fed.log("superlink")
        # The registered key is let in (the refusal is about the key, not the setup).
        fed.start_node(0, member, "127.0.0.1:1")
        deadline = time.monotonic() + 60
        while "Activated node_id" not in fed.log("superlink"):
            assert time.monotonic() < deadline, fed.log("superlink")[-2000:]
            assert fed.procs["uav_0"].poll() is None, fed.log("uav_0")[-2000:]
            time.sleep(0.2)
    finally:
        fed.stop()


def test_a_killed_node_leaves_its_round_to_the_others_and_rejoins_from_its_checkpoint(small, tmp_path):
    episodes = 5
    out = tmp_path / "flower"
    # A round without UAV 2 holds the world's wait for it to join its episode (join_timeout_s)
    # before the others' episode itself: 25 s left the others under 7 s, which a loaded 2-core
    # CI machine once missed.
    s = settings(small, "weighted", out, episodes, round_timeout_s=45.0)
    log = out.parent / f"{out.name}.federation.jsonl"
    world_log = tmp_path / "work" / "world.jsonl"
    seen = {"killed": False, "restarted": False}

    def watch(fed):
        # UAV 2's node is killed once round 1 is logged, wherever round 2 finds it (waiting for
        # its message, or flying, or already done with the episode), and restarted only once
        # the world has flown an episode without it: what the world and the rounds say then
        # does not depend on when the kill landed.
        if not seen["killed"]:
            if log.exists() and log.read_text().strip():
                fed.kill("uav_2")
                seen["killed"] = True
        elif not seen["restarted"] and world_log.exists():
            said = [e for r in lines(world_log) for e in r["events"] if e["uav"] == 2]
            if any("last set-points" in e["event"] for e in said):
                fed.restart_node(2)
                seen["restarted"] = True

    launch(s, N, episodes, tmp_path / "work", step_timeout_s=3.0, join_timeout_s=15.0, watch=watch)
    assert seen["killed"] and seen["restarted"], seen
    rounds = lines(out / "federation.jsonl")
    assert len(rounds) == episodes
    # A round after the first went on without UAV 2; the others were never lost.
    without = [r for r in rounds if 2 in r["missing"]]
    assert without and without[0]["round"] >= 1, rounds
    assert without[0]["included"] == [0, 1], rounds
    assert all({0, 1} <= set(r["included"]) for r in rounds), rounds
    # Restarted from its checkpoint, it is back in the last round.
    assert rounds[-1]["included"] == [0, 1, 2], rounds[-1]
    world = lines(world_log)
    said = [e for r in world for e in r["events"] if e["uav"] == 2]
    assert any("last set-points" in e["event"] for e in said), world
    assert any(e["event"] == "joined again" for e in said), world
    assert json.loads((out / "summary.json").read_text())["method"] == "weighted"


def test_the_strategy_leaves_out_bad_replies_with_the_reason_as_in_process(small):
    from flwr.app import ArrayRecord, ConfigRecord, Error, Message, MessageType, MetricRecord, RecordDict

    from flwr.supercore.task_identity import TaskIdentity

    from fireswarm.flower.strategy import FireswarmStrategy, to_record

    # Messages made outside a Flower process need the identity a ServerApp process has.
    TaskIdentity.run_id, TaskIdentity.task_id, TaskIdentity.node_id = 1, 1, 0
    over = fireswarm.as_overrides(QUICK)
    learners = [fireswarm.UavLearner(small, "weighted", SEED, i, over) for i in range(4)]
    fed = json.loads(learners[0].federation_json())
    template = {k: v.shape for k, v in learners[0].round_message()[0].items()}
    strategy = FireswarmStrategy(4, 2, fed, template)
    sent = Message(RecordDict({"config": ConfigRecord({"server-round": 1})}), dst_node_id=7, message_type=MessageType.TRAIN)

    def reply(agent, params, deviation=0.5):
        metrics = MetricRecord({"agent": agent, "deviation": deviation, "replay": 10.0})
        return Message(RecordDict({"arrays": to_record(params), "metrics": metrics}), dst_node_id=0, message_type=MessageType.TRAIN)

    good = learners[0].round_message()[0]
    nan = {k: np.full_like(v, np.nan) if i == 0 else v for i, (k, v) in enumerate(good.items())}
    short = {k: v[:1] for k, v in good.items()}
    failed = Message(Error(code=0, reason="ClientApp crashed"), reply_to=sent)
    glob, _ = strategy.aggregate_train(1, [reply(0, good), reply(1, nan), reply(2, short), failed])
    line = strategy.rounds[-1]
    assert line["included"] == [0] and strategy.blend == [0]
    reasons = {e.get("agent", "node"): e["reason"] for e in line["excluded"]}
    assert "non-finite" in reasons[1] or "finite" in reasons[1], reasons
    assert "shape" in reasons[2], reasons
    assert "ClientApp crashed" in reasons["node"], reasons
    assert line["missing"] == [3]
    assert glob is not None and set(glob) == set(template)


def test_the_apps_run_config_is_generated_from_the_settings_defaults():
    from fireswarm.flower.settings import app_config_toml

    app = Path(fireswarm.__file__).parent / "flower" / "app" / "pyproject.toml"
    text = app.read_text()
    assert text.rstrip().endswith(app_config_toml().rstrip()), (
        "python/fireswarm/flower/app/pyproject.toml's [tool.flwr.app.config] differs from "
        "settings.DEFAULTS: paste `python -m fireswarm.flower.settings` over it"
    )
