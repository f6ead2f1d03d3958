"""The settings of a federated run on Flower, read from the Flower run config (the app's
``[tool.flwr.app.config]``, overridden by ``flwr run --run-config``) and a node's config."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

#: The run config keys and their defaults: the one place they are written. The app's
#: ``[tool.flwr.app.config]`` (app/pyproject.toml, a static file ``flwr run`` reads) is
#: generated from it — ``python -m fireswarm.flower.settings`` prints the section, and a test
#: fails when the committed file differs.
DEFAULTS: dict[str, Any] = {
    "scenario": "paper-3uav",
    "method": "weighted",
    "seed": 0,
    # 0: the scenario's `train.episodes`.
    "episodes": 0,
    # `KEY=VALUE` scenario overrides, separated by `;` (as `fireswarm run --set`).
    "overrides": "",
    # The world process every node flies through (a node's `world` overrides it).
    "world": "127.0.0.1:9700",
    # The run folder the ServerApp writes after training (as `fireswarm run --out`).
    "out": "",
    # How long a round waits for the nodes' replies, seconds.
    "round-timeout-s": 600.0,
    # Nodes a round needs connected before it starts; 0: the whole fleet.
    "min-nodes": 0,
}


def _check(key: str, value: Any, kind: type) -> Any:
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise ValueError(f"run config `{key}`: {value!r} is not {kind.__name__}")
    if kind is float and not math.isfinite(value):
        raise ValueError(f"run config `{key}`: {value!r} is not a finite number")
    return value


@dataclass(frozen=True)
class Settings:
    """What both apps need to know of the run."""

    scenario: str
    method: str
    seed: int
    episodes: int
    overrides: tuple[str, ...]
    world: str
    out: str
    round_timeout_s: float
    min_nodes: int

    @classmethod
    def from_run_config(cls, run_config: Mapping[str, Any]) -> "Settings":
        """Reads and checks every key; an unknown key or a wrong type is refused by name."""
        unknown = sorted(set(run_config) - set(DEFAULTS))
        if unknown:
            raise ValueError(f"run config: unknown key(s) {unknown}; known: {sorted(DEFAULTS)}")
        c = {**DEFAULTS, **run_config}
        s = cls(
            scenario=_check("scenario", c["scenario"], str),
            method=_check("method", c["method"], str),
            seed=_check("seed", c["seed"], int),
            episodes=_check("episodes", c["episodes"], int),
            overrides=tuple(o.strip() for o in _check("overrides", c["overrides"], str).split(";") if o.strip()),
            world=_check("world", c["world"], str),
            out=_check("out", c["out"], str),
            round_timeout_s=_check("round-timeout-s", c["round-timeout-s"], float),
            min_nodes=_check("min-nodes", c["min-nodes"], int),
        )
        if s.seed < 0 or s.episodes < 0 or s.min_nodes < 0 or s.round_timeout_s <= 0:
            raise ValueError(f"run config: seed, episodes, min-nodes must be >= 0 and round-timeout-s > 0: {s}")
        return s

    def run_config(self) -> dict[str, Any]:
        """As a Flower run config (for ``flwr run --run-config``)."""
        return {
            "scenario": self.scenario,
            "method": self.method,
            "seed": self.seed,
            "episodes": self.episodes,
            # Flower's run-config strings cannot hold escaped quotes: TOML strings in the
            # overrides travel as literal ('single-quoted') strings, which mean the same.
            "overrides": ";".join(o.replace('"', "'") for o in self.overrides),
            "world": self.world,
            "out": self.out,
            "round-timeout-s": self.round_timeout_s,
            "min-nodes": self.min_nodes,
        }


@dataclass(frozen=True)
class NodeSettings:
    """A SuperNode's own settings (``flower-supernode --node-config``): which UAV it flies,
    where it keeps its checkpoint, and (optionally) its own address of the world."""

    agent: int
    state_dir: str
    world: str | None

    @classmethod
    def from_node_config(cls, node_config: Mapping[str, Any]) -> "NodeSettings":
        for key in ("agent", "state-dir"):
            if key not in node_config:
                raise ValueError(f"node config: `{key}` missing (flower-supernode --node-config \"agent=0 state-dir='…'\")")
        agent = node_config["agent"]
        if not isinstance(agent, int) or isinstance(agent, bool) or agent < 0:
            raise ValueError(f"node config `agent`: {agent!r} is not a UAV index")
        world = node_config.get("world")
        return cls(agent=agent, state_dir=str(node_config["state-dir"]), world=None if world is None else str(world))


def app_config_toml() -> str:
    """``[tool.flwr.app.config]`` of app/pyproject.toml, from :data:`DEFAULTS`."""
    def value(v: Any) -> str:
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        return repr(v)

    return "[tool.flwr.app.config]\n" + "".join(f"{k} = {value(v)}\n" for k, v in DEFAULTS.items())


if __name__ == "__main__":
    print(app_config_toml(), end="")
