"""ClientApp: one UAV's learner on its own SuperNode (fireswarm.flower.apps)."""

from fireswarm.flower.apps import client_app as app

__all__ = ["app"]
