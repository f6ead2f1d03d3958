"""A comparison's runs as tasks on a Ray cluster (``fireswarm.compare(..., engine="ray")``).

Each (variant, method, seed) run is one Ray task: a worker flies it into a temporary folder
on its own host and sends the folder back packed; the driver unpacks it where the comparison
expects it and tabulates as a local comparison does, so the same seeds give the same
``results.json`` (timings aside). A task whose worker or node dies is retried by Ray on
another node (``max_retries``); a run is written only once its task has returned, so a lost
attempt leaves nothing behind and no run is counted twice. A run that fails with an error
(bad input, say) is not retried: the comparison reports it.

Cluster (docs/python.md, "Sweeps on Ray"): ``ray start --head`` on one host, ``ray start --address
HEAD:6379`` on the others, the package installed on every host, then
``fireswarm.compare(..., engine="ray", address="auto")`` on the head (or ``python -m
fireswarm compare ... --engine ray``).
"""

from __future__ import annotations

import io
import os
import shutil
import tarfile
import tempfile
from pathlib import Path
from typing import Any

# System failures (a dead worker process or node) are retried this many times.
MAX_RETRIES = 3


def _fly(job: dict[str, Any]) -> bytes:
    """On a worker: the run, packed as an uncompressed tar of its folder's files. It is flown
    in a temporary folder under ``FIRESWARM_RAY_SCRATCH`` (a node's environment variable;
    default: the system's temporary folder)."""
    from . import _fireswarm

    scratch = os.environ.get("FIRESWARM_RAY_SCRATCH") or None
    with tempfile.TemporaryDirectory(prefix="fireswarm-ray-", dir=scratch) as tmp:
        out = Path(tmp) / "run"
        _fireswarm.run(
            job["scenario"], job["method"], job["seed"], str(out), list(job["set"]),
            episodes=job["episodes"], eval_episodes=job["eval_episodes"], quiet=True,
        )  # fmt: skip
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w") as tar:
            tar.add(out, arcname=".")
        return buf.getvalue()


def _unpack(packed: bytes, target: Path) -> None:
    """Writes a returned run to ``target`` through a sibling folder and one rename."""
    staging = target.with_name(target.name + ".ray-partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(packed), mode="r") as tar:
        try:
            tar.extractall(staging, filter="data")
        except TypeError:  # Python before 3.10.12 has no extraction filters
            tar.extractall(staging)
    shutil.rmtree(target, ignore_errors=True)
    staging.rename(target)


class RayRunner:
    """Runs comparison jobs as Ray tasks. Connects to ``address`` (``None``: a cluster this
    process already joined, else ``"auto"``)."""

    def __init__(self, address: str | None = None, num_cpus_per_run: float = 1.0):
        import ray

        if not ray.is_initialized():
            ray.init(address=address or "auto", log_to_driver=False)
        self._ray = ray
        self._task = ray.remote(num_cpus=num_cpus_per_run, max_retries=MAX_RETRIES, retry_exceptions=False)(_fly)

    def __call__(self, job: dict[str, Any]) -> None:
        # An interrupted run is flown again from the start on whatever node takes it (its
        # checkpoints are on the driver, not where the task lands).
        ref = self._task.remote({k: job[k] for k in ("scenario", "method", "seed", "set", "episodes", "eval_episodes")})
        try:
            packed = self._ray.get(ref)
        except self._ray.exceptions.RayTaskError as e:
            raise RuntimeError(str(e.cause) if getattr(e, "cause", None) else str(e)) from None
        _unpack(packed, Path(job["dir"]))
