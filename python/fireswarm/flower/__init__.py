"""FL-DDPG across processes on Flower (issue 11; SPEC §6): each UAV's learner a Flower
ClientApp on its own SuperNode, the federation a Flower strategy, the fleet stepped by one
world process that every node reaches over gRPC.

- :mod:`.settings` — the run's settings, from the Flower run config;
- :mod:`.strategy` — :class:`~.strategy.FireswarmStrategy`: ``fedavg``, ``weighted`` and the
  robust rules' rounds computed by fireswarm's own federation code, logged like ``federation.jsonl``;
- :mod:`.apps` — the ServerApp and the ClientApp;
- :mod:`.launch` — one command for a SuperLink, N SuperNodes, the world and ``flwr run``
  (``python -m fireswarm flower``).

The Flower app itself (``pyproject.toml`` as Flower expects, and its two components) is in
``app/``; it imports this package, which must be installed where the SuperLink and the
SuperNodes run.
"""
