"""The federation as a Flower strategy: ``fedavg``, ``weighted`` (the paper's eq. 12, with
σ and log-sum-exp) and the robust rules ``median``, ``trimmed_mean`` and ``krum`` over the scopes ``paper``/``actor``/``all``, the weights and the average
computed by fireswarm's own federation code (:func:`fireswarm.federation.hold_round`), so a
round here equals the in-process one to the bit.

Round ``r`` (from 1) flies episodes ``[(r-1)·K, r·K)`` of the world's schedule, ``K`` the
run's ``federation.round_every``, then averages. The global parameters reach the nodes with
the next round's message (or the final collection), and only the clients included in the
round blend toward them — as the in-process trainer does right after its round.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from flwr.app import Array, ArrayRecord, ConfigRecord, Message, MessageType, MetricRecord, RecordDict
from flwr.serverapp import Grid
from flwr.serverapp.strategy import Strategy

from .. import federation

#: Message content keys.
ARRAYS, CONFIG, METRICS = "arrays", "config", "metrics"


def to_record(arrays: dict[str, np.ndarray] | None) -> ArrayRecord:
    """``{name: float32 array}`` as an ArrayRecord, in name order."""
    return ArrayRecord({k: Array(np.ascontiguousarray(arrays[k], dtype=np.float32)) for k in sorted(arrays or {})})


def from_record(record: ArrayRecord) -> dict[str, np.ndarray]:
    """An ArrayRecord as ``{name: array}``."""
    return {k: a.numpy() for k, a in record.items()}


def record_bytes(record: ArrayRecord) -> int:
    """Bytes of the arrays' data in ``record`` (what the parameters take on the wire)."""
    return sum(len(a.data) for a in record.values())


class FireswarmStrategy(Strategy):
    """One UAV learner per node; the server's round as in ``fireswarm run``.

    ``fed`` is the run's ``[federation]`` section (``UavLearner.federation_json()``), ``None``
    for independent learners (``ddpg``: rounds only pace the episodes). ``template`` names
    the federated parameters and their shapes. Every round is appended to ``log`` as one
    JSON line."""

    def __init__(
        self,
        n_agents: int,
        episodes: int,
        fed: dict[str, Any] | None,
        template: dict[str, tuple[int, ...]],
        log: Path | None = None,
        min_nodes: int = 0,
        timeout_s: float = 600.0,
    ) -> None:
        if fed is not None and fed.get("round_unit") != "episodes":
            raise ValueError(
                f"federation.round_unit = {fed.get('round_unit')!r}: rounds across processes are held between "
                "episodes (`episodes`)"
            )
        self.n_agents = n_agents
        self.episodes = episodes
        self.fed = fed
        self.every = int(fed["round_every"]) if fed is not None else 1
        self.template = template
        self.log = log
        self.min_nodes = min_nodes or n_agents
        self.timeout_s = timeout_s
        #: The clients included in the last round (they blend toward its global parameters).
        self.blend: list[int] = []
        #: One dict per round, as logged.
        self.rounds: list[dict[str, Any]] = []
        self._sent: dict[str, Any] = {}

    @property
    def num_rounds(self) -> int:
        """Rounds that cover every episode."""
        return math.ceil(self.episodes / self.every)

    def episodes_of(self, server_round: int) -> tuple[int, int]:
        """``(first, count)`` of the episodes round ``server_round`` (from 1) flies."""
        first = (server_round - 1) * self.every
        return first, min(self.every, self.episodes - first)

    def wait_for_nodes(self, grid: Grid, at_least: int) -> list[int]:
        """The connected nodes, once at least ``at_least`` are (or the timeout has passed)."""
        deadline = time.monotonic() + self.timeout_s
        while len(nodes := sorted(grid.get_node_ids())) < at_least and time.monotonic() < deadline:
            time.sleep(0.5)
        return nodes

    def messages(self, grid: Grid, kind: str, arrays: ArrayRecord, config: ConfigRecord, at_least: int) -> list[Message]:
        nodes = self.wait_for_nodes(grid, at_least)
        content = RecordDict({ARRAYS: arrays, CONFIG: config})
        group = str(config.get("server-round", "final"))
        self._sent = {"nodes": nodes, "bytes": record_bytes(arrays) * len(nodes), "at": time.perf_counter()}
        return [Message(content, dst_node_id=n, message_type=kind, group_id=group) for n in nodes]

    def configure_train(self, server_round: int, arrays: ArrayRecord, config: ConfigRecord, grid: Grid) -> Iterable[Message]:
        first, count = self.episodes_of(server_round)
        cfg = ConfigRecord({"server-round": server_round, "first-episode": first, "episodes": count, "blend": self.blend})
        # The first round starts with the whole fleet: the world waits for everyone's first episode.
        at_least = self.n_agents if server_round == 1 else self.min_nodes
        return self.messages(grid, MessageType.TRAIN, arrays, cfg, at_least)

    def aggregate_train(self, server_round: int, replies: Iterable[Message]) -> tuple[ArrayRecord | None, MetricRecord | None]:
        replies = list(replies)
        first, count = self.episodes_of(server_round)
        got: dict[int, tuple[dict[str, np.ndarray], float, float]] = {}
        excluded: list[dict[str, Any]] = []
        flown: dict[int, float] = {}
        up = 0
        for m in replies:
            node = m.metadata.src_node_id
            if m.has_error():
                excluded.append({"node": node, "reason": f"error reply: {m.error.reason}"})
                continue
            metrics = m.content.metric_records.get(METRICS)
            agent = int(metrics["agent"]) if metrics is not None and "agent" in metrics else -1
            if not 0 <= agent < self.n_agents or agent in got:
                excluded.append({"node": node, "reason": f"agent {agent}: not a UAV of the fleet, or twice"})
                continue
            record = m.content.array_records.get(ARRAYS, ArrayRecord())
            up += record_bytes(record)
            try:
                params = from_record(record)
            except Exception as e:  # noqa: BLE001 - a malformed array is a reason to leave it out
                excluded.append({"agent": agent, "node": node, "reason": f"unreadable parameters: {e}"})
                continue
            got[agent] = (params, float(metrics["deviation"]), float(metrics["replay"]))
            flown[agent] = float(metrics.get("fly-s", math.nan))
        answered = {e.get("agent") for e in excluded} | set(got)
        missing = [a for a in range(self.n_agents) if a not in answered]
        order = sorted(got)
        line: dict[str, Any] = {
            "round": server_round - 1,
            "episodes": [first, first + count],
            "clients": order,
            "missing": missing,
        }
        glob = None
        if self.fed is None or count < self.every:
            # Independent learners, or a last partial round the in-process trainer does not hold.
            self.blend = []
            line.update(included=[], excluded=excluded, weights=[], skipped="no round")
        else:
            rule = self.fed["rule"]
            glob, report = federation.hold_round(
                [got[a] for a in order],
                rule=rule,
                sigma=self.fed["sigma"],
                template=self.template,
                trim=self.fed["trim"],
                krum_f=self.fed["krum_f"],
            )
            excluded += [{"agent": order[i], "reason": why} for i, why in report["excluded"]]
            self.blend = [order[i] for i in report["included"]]
            line.update(
                inputs=[federation.round_input(got[a], rule) for a in order],
                weights=report["weights"],
                included=self.blend,
                excluded=excluded,
                skipped=report.get("skipped"),
            )
            if "scores" in report:
                line["scores"] = [[order[i], score] for i, score in report["scores"]]
            # The clients faulty in this round, as the in-process trainer lists them (each
            # ClientApp injects its own faults; the configuration says whose and from when).
            faulty = [f["agent"] for f in self.fed.get("faulty", []) if f["from_round"] <= server_round - 1]
            if faulty:
                line["faulty"] = faulty
        down = to_record(glob) if glob is not None else None
        # Parameter bytes actually sent: down with this round's messages (the last round's
        # global, to every node), up in the replies.
        line["bytes"] = {"down": self._sent.get("bytes", 0), "up": up}
        line["wall_s"] = time.perf_counter() - self._sent.get("at", time.perf_counter())
        # Each client's time flying the round's episodes (the rest of wall_s is Flower's).
        line["fly_s"] = [flown[a] for a in order]
        self.rounds.append(line)
        if self.log is not None:
            with open(self.log, "a") as f:
                f.write(json.dumps(line) + "\n")
        metrics = MetricRecord({"included": len(self.blend), "replies": len(replies), "bytes-up": up})
        return down, metrics

    def configure_evaluate(self, server_round: int, arrays: ArrayRecord, config: ConfigRecord, grid: Grid) -> Iterable[Message]:
        # The fleet is evaluated once, after training, by the ServerApp (as `fireswarm run`).
        return []

    def aggregate_evaluate(self, server_round: int, replies: Iterable[Message]) -> MetricRecord | None:
        return None

    def summary(self) -> None:
        rule = self.fed["rule"] if self.fed else "none (independent learners)"
        print(
            f"FireswarmStrategy: {self.n_agents} UAVs, {self.episodes} episodes, a round every {self.every}, "
            f"rule {rule}, at least {self.min_nodes} nodes per round"
        )

    def collect(self, grid: Grid, arrays: ArrayRecord) -> dict[int, dict[str, np.ndarray]]:
        """After the last round: every node applies the last global parameters (if it was
        included) and sends its learner's state; ``{agent: state}``."""
        cfg = ConfigRecord({"blend": self.blend})
        replies = grid.send_and_receive(
            self.messages(grid, MessageType.QUERY, arrays, cfg, self.n_agents), timeout=self.timeout_s
        )
        states: dict[int, dict[str, np.ndarray]] = {}
        problems = []
        for m in replies:
            if m.has_error():
                problems.append(f"node {m.metadata.src_node_id}: {m.error.reason}")
                continue
            agent = int(m.content.metric_records[METRICS]["agent"])
            states[agent] = from_record(m.content.array_records[ARRAYS])
        missing = [a for a in range(self.n_agents) if a not in states]
        if missing:
            raise RuntimeError(f"collecting the learners: no state from UAV(s) {missing}; {problems}")
        return states
