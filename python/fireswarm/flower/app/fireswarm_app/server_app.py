"""ServerApp: the federation server of a fireswarm run (fireswarm.flower.apps)."""

from fireswarm.flower.apps import server_app as app

__all__ = ["app"]
