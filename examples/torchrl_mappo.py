"""Train the fleet with TorchRL's multi-agent PPO (MAPPO: decentralised actors with shared
parameters, a centralised critic) on fireswarm's PettingZoo environment, through TorchRL's
``PettingZooWrapper``.

    target/py/bin/python examples/torchrl_mappo.py --frames 200000   # docs/python.md

The wrapper groups the UAVs as ``"uav"``: observations ``(batch, n_agents, obs_dim)``, actions
``(batch, n_agents, 5)``. Rewards are scaled by ``--reward-scale`` for the value head (the
paper's reward is metres per step, SPEC §4). Evaluation flies one episode with the actor's
mean action and reports the metrics that ``fireswarm run`` reports.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, SamplerWithoutReplacement, TensorDictReplayBuffer
from torchrl.envs import RewardScaling, TransformedEnv
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

import fireswarm


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="paper-3uav")
    p.add_argument("--frames", type=int, default=200_000, help="environment steps of training")
    p.add_argument("--frames-per-batch", type=int, default=2_000)
    p.add_argument("--reward-scale", type=float, default=1e-4)
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = p.parse_args()
    torch.manual_seed(a.seed)

    env = TransformedEnv(
        PettingZooWrapper(env=fireswarm.parallel_env(a.scenario, overrides=a.set), use_mask=False),
        RewardScaling(loc=0.0, scale=a.reward_scale, in_keys=[("uav", "reward")]),
    )
    env.set_seed(a.seed)
    n_agents = env.full_action_spec["uav", "action"].shape[0]
    obs_dim = env.observation_spec["uav", "observation"].shape[-1]
    spec = env.full_action_spec["uav", "action"]
    low, high = spec.space.low.float(), spec.space.high.float()

    actor_net = nn.Sequential(
        MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=2 * 5,
            n_agents=n_agents,
            centralised=False,
            share_params=True,
            depth=2,
            num_cells=64,
            activation_class=nn.Tanh,
        ),
        NormalParamExtractor(),
    )
    policy = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=[("uav", "observation")], out_keys=[("uav", "loc"), ("uav", "scale")]),
        in_keys=[("uav", "loc"), ("uav", "scale")],
        out_keys=[("uav", "action")],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": low, "high": high},
        return_log_prob=True,
    )
    critic = TensorDictModule(
        MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=1,
            n_agents=n_agents,
            centralised=True,
            share_params=True,
            depth=2,
            num_cells=64,
            activation_class=nn.Tanh,
        ),
        in_keys=[("uav", "observation")],
        out_keys=[("uav", "state_value")],
    )
    collector = Collector(
        env, policy, frames_per_batch=a.frames_per_batch, total_frames=a.frames, auto_register_policy_transforms=False
    )
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(a.frames_per_batch), sampler=SamplerWithoutReplacement(), batch_size=500
    )
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, entropy_coeff=1e-3, normalize_advantage=False)
    loss.set_keys(
        reward=("uav", "reward"),
        action=("uav", "action"),
        value=("uav", "state_value"),
        done=("uav", "done"),
        terminated=("uav", "terminated"),
    )
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.9)
    optim = torch.optim.Adam(loss.parameters(), 3e-4)

    for k, batch in enumerate(collector):
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params, target_params=loss.target_critic_network_params)
        buffer.extend(batch.reshape(-1))
        for _ in range(4):
            for _ in range(a.frames_per_batch // 500):
                out = loss(buffer.sample())
                total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                optim.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
                optim.step()
        collector.update_policy_weights_()
        r = batch["next", "uav", "reward"].mean().item() / a.reward_scale
        print(f"batch {k}: {batch.numel()} steps, mean reward {r:.4g}", flush=True)

    # One episode with the actor's mean action, measured as `fireswarm run` measures.
    test = fireswarm.parallel_env(a.scenario, overrides=a.set)
    obs, _ = test.reset(seed=fireswarm.derive_seed(a.seed, "eval/0"))
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        while test.agents:
            o = torch.as_tensor(np.stack([obs[ag] for ag in test.agents]))
            td = TensorDict({"uav": TensorDict({"observation": o}, batch_size=[n_agents])}, batch_size=[])
            act = policy(td)["uav", "action"].double().numpy()
            obs, *_ = test.step(dict(zip(test.agents, act)))
    m = test.episode_metrics()
    print(
        f"{a.scenario}, {a.frames} steps of MAPPO: tracking {m['tracking_error_m']:.1f} m, "
        f"spacing cv {m['spacing_cv']:.3f}, near misses {m['near_misses']}"
    )


if __name__ == "__main__":
    main()
