"""The Flower ServerApp and ClientApp of a federated run across processes.

ClientApp (one per SuperNode, one UAV each): a ``train`` message loads the node's learner
from its checkpoint (or builds it as ``fireswarm run`` does), blends toward the global
parameters if the last round included it, flies the round's episodes through the world,
checkpoints itself and replies with its scoped parameters and deviation statistic. A
``query`` message after the last round returns the learner's state.

ServerApp: runs :class:`~.strategy.FireswarmStrategy` for as many rounds as the episodes
need, collects the learners and evaluates them into the run folder ``out``, as ``fireswarm
run`` writes its own (``summary.json`` and the rest), with the round log as
``federation.jsonl``.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from pathlib import Path

from flwr.app import ArrayRecord, Context, Message, MetricRecord, RecordDict
from flwr.clientapp import ClientApp
from flwr.serverapp import Grid, ServerApp

import fireswarm
from fireswarm.node import fly_episode

from .settings import NodeSettings, Settings
from .strategy import ARRAYS, CONFIG, METRICS, FireswarmStrategy, from_record, to_record

client_app = ClientApp()
server_app = ServerApp()


def _learner(s: Settings, node: NodeSettings) -> tuple["fireswarm.UavLearner", Path]:
    learner = fireswarm.UavLearner(s.scenario, s.method, s.seed, node.agent, list(s.overrides))
    path = Path(node.state_dir) / f"uav_{node.agent}.safetensors"
    if path.exists():
        learner.load(path)
    return learner, path


def _blend_in(learner: "fireswarm.UavLearner", msg: Message, agent: int, path: Path) -> None:
    """Blends toward the last round's global parameters if that round included this UAV;
    checkpoints at once, so a restart keeps the blend."""
    arrays = msg.content.array_records.get(ARRAYS)
    blend = list(msg.content.config_records[CONFIG].get("blend", []))
    if arrays and agent in blend:
        learner.apply_global(from_record(arrays))
        learner.save(path)


@client_app.train()
def train(msg: Message, context: Context) -> Message:
    s = Settings.from_run_config(context.run_config)
    node = NodeSettings.from_node_config(context.node_config)
    Path(node.state_dir).mkdir(parents=True, exist_ok=True)
    learner, path = _learner(s, node)
    _blend_in(learner, msg, node.agent, path)
    cfg = msg.content.config_records[CONFIG]
    first, count = int(cfg["first-episode"]), int(cfg["episodes"])
    link = fireswarm.WorldLink(node.world or s.world, node.agent)
    started = time.perf_counter()
    returns = [fly_episode(learner, link, e)["return"] for e in range(first, first + count)]
    flown_s = time.perf_counter() - started
    if learner.federation_json() is not None:
        # The round's number (from 0), for the faults this client may inject into its upload.
        params, deviation, replay = learner.round_message(int(cfg["server-round"]) - 1)
    else:
        params, deviation, replay = {}, math.nan, math.nan
    learner.save(path)
    metrics = MetricRecord(
        {
            "agent": node.agent,
            "deviation": deviation,
            "replay": replay,
            "env-steps": learner.env_steps,
            "return": sum(returns) / max(len(returns), 1),
            "fly-s": flown_s,
        }
    )
    return Message(RecordDict({ARRAYS: to_record(params), METRICS: metrics}), reply_to=msg)


@client_app.query()
def query(msg: Message, context: Context) -> Message:
    s = Settings.from_run_config(context.run_config)
    node = NodeSettings.from_node_config(context.node_config)
    learner, path = _learner(s, node)
    _blend_in(learner, msg, node.agent, path)
    state = learner.state()
    return Message(RecordDict({ARRAYS: to_record(state), METRICS: MetricRecord({"agent": node.agent})}), reply_to=msg)


@server_app.main()
def main(grid: Grid, context: Context) -> None:
    s = Settings.from_run_config(context.run_config)
    if not s.out:
        raise ValueError("run config `out`: the run folder to write (e.g. --run-config \"out='runs/flower'\")")
    out = Path(s.out)
    probe = fireswarm.UavLearner(s.scenario, s.method, s.seed, 0, list(s.overrides))
    fed = json.loads(probe.federation_json() or "null")
    template = {k: tuple(v.shape) for k, v in probe.round_message()[0].items()} if fed else {}
    episodes = s.episodes or probe.episodes
    log = out.parent / f"{out.name}.federation.jsonl"
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text("")
    strategy = FireswarmStrategy(
        probe.n_agents, episodes, fed, template, log=log, min_nodes=s.min_nodes, timeout_s=s.round_timeout_s
    )
    result = strategy.start(
        grid, initial_arrays=ArrayRecord(), num_rounds=strategy.num_rounds, timeout=s.round_timeout_s
    )
    states = strategy.collect(grid, result.arrays if fed else ArrayRecord())
    learners = [states[a] for a in range(probe.n_agents)]
    # `episodes` as flown: the run folder records the training it stands for.
    run = fireswarm.evaluate_learners(
        s.scenario, s.method, s.seed, learners, out, overrides=list(s.overrides), episodes=episodes if s.episodes else None
    )
    shutil.move(str(log), run.path / fireswarm.FILES["federation"])
    print(f"fireswarm flower: {len(strategy.rounds)} rounds; run folder {run.path}")
