"""Agent-updates per second of a CleanRL-style PyTorch DDPG update, one thread, on the sizes of
`cargo bench -p fireswarm-learn --bench ddpg`: actor obs -> 64 -> 64 -> 5, critic
(obs + 5) -> 64 -> 64 -> 1, batch 64, Adam 3e-4, tau 0.01, with obs = 5 + N - 1. N agents are
N separate modules updated one after the other, as independent learners are usually written.

    python3 -m venv /tmp/torchenv && /tmp/torchenv/bin/pip install torch
    /tmp/torchenv/bin/python bench/pytorch_ddpg.py
"""
import time

import torch
import torch.nn as nn

torch.set_num_threads(1)


def mlp(i, o):
    return nn.Sequential(nn.Linear(i, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, o))


class Agent:
    def __init__(self, obs):
        self.actor, self.critic = mlp(obs, 5), mlp(obs + 5, 1)
        self.actor_t, self.critic_t = mlp(obs, 5), mlp(obs + 5, 1)
        self.actor_t.load_state_dict(self.actor.state_dict())
        self.critic_t.load_state_dict(self.critic.state_dict())
        self.a_opt = torch.optim.Adam(self.actor.parameters(), lr=3e-4)
        self.c_opt = torch.optim.Adam(self.critic.parameters(), lr=3e-4)

    def update(self, s, a, r, s2, nd):
        with torch.no_grad():
            y = r + 0.99 * nd * self.critic_t(torch.cat([s2, torch.tanh(self.actor_t(s2))], 1))
        q = self.critic(torch.cat([s, a], 1))
        loss = ((q - y) ** 2).mean()
        self.c_opt.zero_grad()
        loss.backward()
        self.c_opt.step()
        actor_loss = -self.critic(torch.cat([s, torch.tanh(self.actor(s))], 1)).mean()
        self.a_opt.zero_grad()
        actor_loss.backward()
        self.a_opt.step()
        with torch.no_grad():
            for net, tgt in ((self.actor, self.actor_t), (self.critic, self.critic_t)):
                for p, t in zip(net.parameters(), tgt.parameters()):
                    t.lerp_(p, 0.01)


for n in (1, 3, 5):
    obs = 5 + n - 1
    agents = [Agent(obs) for _ in range(n)]
    batch = [(torch.randn(64, obs), torch.rand(64, 5), torch.randn(64, 1), torch.randn(64, obs), torch.ones(64, 1))
             for _ in range(n)]
    for _ in range(50):
        for ag, b in zip(agents, batch):
            ag.update(*b)
    rounds = 400
    t0 = time.perf_counter()
    for _ in range(rounds):
        for ag, b in zip(agents, batch):
            ag.update(*b)
    dt = (time.perf_counter() - t0) / rounds
    print(f"{n} agents: {dt * 1e3:.2f} ms per round of updates, {n / dt:.0f} agent-updates/s (torch {torch.__version__})")
