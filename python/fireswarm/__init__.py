"""fireswarm: a fleet of fixed-wing UAVs tracking a wind-driven wildfire front in formation.

The core is Rust (the ``fireswarm._fireswarm`` extension module); this package gives it to
Python users:

- :func:`parallel_env` — the environment as a PettingZoo ``ParallelEnv`` (agents ``uav_0`` …);
- :class:`VectorEnv` — many copies stepped as one numpy array, with auto-reset;
- :func:`run`, :func:`compare`, :func:`load_run` — runs and comparisons exactly as the
  ``fireswarm`` command line makes them, and their folders read back as numpy columns;
- :mod:`fireswarm.ray_engine` — a comparison's runs as tasks on a Ray cluster;
- :mod:`fireswarm.federation` — the federation server's rounds, the trainer's own code;
  :class:`UavLearner` — one UAV's learner on its own, learning what it learns in a run;
  :class:`WorldServer` / :class:`WorldLink` — the world process that steps the fleet in
  lock-step over gRPC and a UAV node's link to it (:mod:`fireswarm.node` flies an episode).

Scenario keys are overridden with a dict (``{"fleet.n_uavs": 8}``) or ``"KEY=VALUE"`` strings,
as ``--set`` does on the command line; a bad key or value raises ``ValueError`` naming it.
"""

from . import federation
from ._fireswarm import (
    Env,
    UavLearner,
    VectorEnv,
    WorldLink,
    WorldServer,
    __version__,
    builtin_scenarios,
    derive_seed,
    read_checkpoint,
)
from .overrides import as_overrides
from .parallel import ParallelEnv, parallel_env
from .runs import COMPARED, FILES, METHODS, Run, compare, evaluate_learners, load_run, replay, run

__all__ = [
    "COMPARED",
    "Env",
    "FILES",
    "METHODS",
    "ParallelEnv",
    "Run",
    "UavLearner",
    "VectorEnv",
    "WorldLink",
    "WorldServer",
    "__version__",
    "as_overrides",
    "builtin_scenarios",
    "compare",
    "derive_seed",
    "evaluate_learners",
    "replay",
    "federation",
    "load_run",
    "parallel_env",
    "read_checkpoint",
    "run",
]
