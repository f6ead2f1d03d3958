"""The environment as a PettingZoo ``ParallelEnv`` (SPEC §4): every UAV acts at every step.

Agents are ``uav_0`` … ``uav_{n-1}``. An action is five numbers ``[a0, a1, v_d, K_phi, K_v]``
(heading correction and speed set-point in [-1, 1], gains in [0, 1]), float64 so that a
policy's actions reach the Rust environment unrounded; observations are float32, exactly the
Rust environment's. Every agent ends together: a UAV leaving the domain terminates the
episode for all (and, with ``env.on_collision = "terminate"``, a collision); the time limit
truncates it. With a ``[[roster]]`` (UAVs that join and leave mid-episode), ``agents`` holds
the UAVs in flight: one that leaves is terminated in the step it leaves and then gone, one
that joins appears in the step it joins (PettingZoo's agents may come and go); a step's
actions are those of the agents in flight before it. ``infos[agent]`` holds ``phi_m`` (signed distance to the front), the reward's
terms, ``near_miss``, ``avoided`` and the step's ``event`` (``None``, or a dict such as
``{"event": "left_domain", "agent": 1}``).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv as _PettingZooParallelEnv

from ._fireswarm import Env, agent_info_keys
from .overrides import Overrides, as_overrides

# The per-agent arrays of a step's info, as the Rust environment names them.
_INFO_ARRAYS = tuple(agent_info_keys())


class ParallelEnv(_PettingZooParallelEnv):
    """fireswarm's environment for PettingZoo users (and, through their wrappers, SB3,
    BenchMARL, TorchRL, RLlib)."""

    metadata = {"render_modes": ["rgb_array"], "name": "fireswarm_v0", "is_parallelizable": True, "render_fps": 10}

    def __init__(
        self,
        scenario: str = "paper-5uav",
        overrides: Overrides = None,
        render_mode: str | None = None,
        render_width: int = 400,
        fire_seed: int = 0,
    ):
        """``fire_seed``: on a scenario with ``[draw]``, the run seed whose training fires the
        episodes fly (``fireswarm run --seed fire_seed``'s pool); ``reset(seed)`` picks one."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: `{render_mode}`: expected None or 'rgb_array'")
        self._args = (scenario, as_overrides(overrides), render_mode, render_width, fire_seed)
        self._env = Env(scenario, self._args[1], fire_seed=fire_seed)
        self.render_mode = render_mode
        self.render_width = render_width
        self.possible_agents = [f"uav_{i}" for i in range(self._env.n_agents)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        low, high = self._env.observation_bounds()
        obs_space = spaces.Box(low=low, high=high, dtype=np.float32)
        a_low, a_high = Env.action_bounds()
        self._action_low, self._action_high = a_low, a_high
        self._obs_spaces = {a: obs_space for a in self.possible_agents}
        self._act_spaces = {a: spaces.Box(low=a_low, high=a_high, dtype=np.float64) for a in self.possible_agents}
        n = self._env.n_agents
        self.state_space = spaces.Box(low=np.tile(low, n), high=np.tile(high, n), dtype=np.float32)
        self._obs = np.zeros((n, self._env.obs_dim), dtype=np.float32)
        self._rng = np.random.default_rng()

    def __reduce__(self):
        # A pickled (or deep-copied) environment is a new one of the same scenario, not the
        # episode in progress: SuperSuit, Ray and multiprocessing make their copies this way.
        return (ParallelEnv, self._args)

    @property
    def core(self) -> Env:
        """The Rust environment underneath (UAV states, geometric actions, the domain)."""
        return self._env

    @property
    def max_cycles(self) -> int:
        return self._env.max_steps

    @max_cycles.setter
    def max_cycles(self, _value: int) -> None:
        # The episode length is the scenario's (env.duration_s / env.dt_s); PettingZoo's API
        # test sets this attribute, which changes nothing here.
        pass

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Starts an episode. Without a seed, the next episode's seed is drawn from the last
        seeded one (so a seeded sequence of resets repeats)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            episode_seed = int(seed)
        else:
            episode_seed = int(self._rng.integers(0, 2**63 - 1))
        self._obs = self._env.reset(episode_seed)
        self.agents = self._flying()
        observations = {a: self._obs[i] for i, a in enumerate(self.agents)}
        infos: dict[str, dict[str, Any]] = {a: {} for a in self.agents}
        return observations, infos

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step after the episode ended: call reset() first")
        agents = self.agents
        try:
            batch = np.array([actions[a] for a in agents], dtype=np.float64)
        except KeyError:
            missing = [a for a in agents if a not in actions]
            raise ValueError(f"actions: no action for {', '.join(missing)} (every UAV acts at every step)") from None
        except ValueError:
            batch = None  # ragged: named below
        if batch is None or batch.shape != (len(agents), 5):
            for a in agents:
                if np.shape(actions[a]) not in ((5,), (1, 5)):
                    raise ValueError(
                        f"actions[{a}]: expected 5 numbers [a0, a1, v_d, K_phi, K_v], got shape {np.shape(actions[a])}"
                    )
            if batch is None:
                raise ValueError("actions: expected 5 numbers per agent")
            batch = batch.reshape(len(agents), 5)
        if len(actions) != len(agents):
            unknown = sorted(set(actions) - set(agents))
            raise ValueError(f"actions: unknown agent `{unknown[0]}` (agents are {agents[0]}…)")
        n = len(self.possible_agents)
        if len(agents) < n:
            # UAVs not in flight (a roster) act with zeros, which the environment ignores.
            full = np.zeros((n, 5), dtype=np.float64)
            full[[self._index[a] for a in agents]] = batch
            batch = full
        obs, rewards, terminated, truncated, info = self._env.step(batch)
        self._obs = obs
        flying = self._flying()
        # Those in flight before the step (the one that left among them) and after it (the
        # one that joined).
        seen = agents + [a for a in flying if a not in agents]
        left = set(agents) - set(flying)
        at = [self._index[a] for a in seen]
        observations = {a: obs[i] for a, i in zip(seen, at)}
        reward = {a: float(rewards[i]) for a, i in zip(seen, at)}
        terms = {a: bool(terminated) or a in left for a in seen}
        truncs = dict.fromkeys(seen, bool(truncated))
        shared = {"event": info["event"], "min_separation_m": info["min_separation_m"]}
        columns = {k: info[k].tolist() for k in _INFO_ARRAYS}
        infos = {a: {**{k: columns[k][i] for k in _INFO_ARRAYS}, **shared} for a, i in zip(seen, at)}
        self.agents = [] if terminated or truncated else flying
        return observations, reward, terms, truncs, infos

    def _flying(self) -> list[str]:
        return [a for a, f in zip(self.possible_agents, self._env.in_flight) if f]

    def episode_metrics(self) -> dict[str, Any]:
        """The episode's metrics so far, computed as evaluation computes them (docs/environment.md,
        "Metrics"): ``tracking_error_m`` and ``spacing_cv`` over the episode's last
        ``eval.window_fraction``, ``near_misses``, ``min_separation_m``, ``coverage``, ..."""
        return json.loads(self._env.episode_metrics_json())

    def state(self) -> np.ndarray:
        """Every agent's observation, concatenated in agent order (for centralised critics)."""
        return self._obs.reshape(-1).copy()

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: the domain as ``(height, width, 3)`` uint8 — burned
        area, front (orange) and the UAVs in the plots' colours with a heading tick."""
        if self.render_mode is None:
            return None
        return self._env.render(self.render_width)

    def close(self) -> None:
        pass


def parallel_env(
    scenario: str = "paper-5uav",
    overrides: Overrides = None,
    render_mode: str | None = None,
    **kwargs: Any,
) -> ParallelEnv:
    """A PettingZoo ``ParallelEnv`` of ``scenario`` (a built-in name or a scenario file) with
    ``overrides`` (``{"fleet.n_uavs": 8}``)."""
    return ParallelEnv(scenario, overrides=overrides, render_mode=render_mode, **kwargs)
