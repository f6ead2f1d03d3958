"""A UAV node's side of a federated run across processes (issue 11): its learner
(:class:`fireswarm.UavLearner`) flies training episodes through its link to the world process
(:class:`fireswarm.WorldLink`), seeing only its own observations and rewards."""

from __future__ import annotations

from typing import Any


def fly_episode(learner: Any, link: Any, episode: int) -> dict[str, float]:
    """Flies and learns from episode ``episode`` of the world's schedule; returns its
    ``steps``, ``return`` (the sum of this UAV's rewards) and whether it was ``terminated``."""
    obs = link.reset(episode)
    learner.begin_episode()
    total, step = 0.0, 0
    while True:
        action = learner.act(obs)
        next_obs, reward, terminated, truncated, deviation = link.step(episode, step, action)
        learner.observe(obs, action, reward, next_obs, terminated, deviation)
        total += reward
        obs, step = next_obs, step + 1
        if terminated or truncated:
            return {"steps": step, "return": total, "terminated": float(terminated)}
