"""Sweeps on a real Ray cluster on this machine: a head and two worker nodes, each its own
``ray start`` process. The cluster's comparison must equal the in-process one (timings
aside), and a worker node killed mid-run must leave nothing lost and nothing counted twice.

Skipped when Ray is not installed or another interface than loopback is up, unless
``FIRESWARM_REQUIRE_RAY=1`` (CI sets it)."""

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import fireswarm
from conftest import QUICK

try:
    import ray
    import ray._private.services
except ImportError:  # pragma: no cover - depends on the environment
    if os.environ.get("FIRESWARM_REQUIRE_RAY") == "1":
        raise
    pytest.skip("ray is not installed", allow_module_level=True)

# Ray turns 127.0.0.1 into the host's own address where it has another interface; the cluster
# must stay on loopback, so this module runs in a network namespace that has nothing else
# (scripts/test.sh: `unshare --net`).
if not ray._private.services.get_node_ip_address().startswith("127."):
    if os.environ.get("FIRESWARM_REQUIRE_RAY") == "1":
        raise RuntimeError("test_ray.py must run where loopback is the only interface (unshare --net)")
    pytest.skip("not in a loopback-only network namespace", allow_module_level=True)

RAY = str(Path(sys.executable).parent / "ray")
# Dead nodes noticed within a few seconds instead of Ray's default half minute.
FAST_HEALTH = {"RAY_health_check_period_ms": "500", "RAY_health_check_failure_threshold": "4"}
SWEEP = dict(methods=["geometric", "ddpg"], seeds=2, episodes=3, overrides=QUICK)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _strip_timings(results: dict) -> dict:
    timing = {"training_wall_s", "cpu_s_per_env_step"}
    out = dict(results)
    out["runs"] = [{k: v for k, v in r.items() if k not in timing} for r in results["runs"]]
    out["methods"] = [{k: v for k, v in m.items() if k not in timing} for m in results["methods"]]
    return out


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A head (no CPUs: it only schedules) and worker nodes `b` and `c` with one CPU each,
    each with its own scratch folder so that a test can see which node flies a run."""
    root = tmp_path_factory.mktemp("ray")
    port = _free_port()
    env = {**os.environ, **FAST_HEALTH}
    subprocess.run(
        [RAY, "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=0", "--include-dashboard=false", "--disable-usage-stats"],
        check=True,
        env=env,
        capture_output=True,
    )
    ray.init(address=f"127.0.0.1:{port}", log_to_driver=False)
    nodes = {}
    # One node at a time: nodes starting together on one host race for the same ports.
    for count, name in enumerate(("b", "c"), start=2):
        (root / name).mkdir()
        nodes[name] = subprocess.Popen(
            [RAY, "start", "--node-ip-address=127.0.0.1", f"--address=127.0.0.1:{port}", "--num-cpus=1", "--block"],
            env={**env, "FIRESWARM_RAY_SCRATCH": str(root / name)},
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        deadline = time.time() + 120
        while sum(1 for n in ray.nodes() if n["Alive"]) < count:
            assert time.time() < deadline, f"worker node {name} never joined"
            assert nodes[name].poll() is None, f"worker node {name} exited"
            time.sleep(0.2)
    yield {"address": f"127.0.0.1:{port}", "nodes": nodes, "root": root}
    ray.shutdown()
    for p in nodes.values():
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    subprocess.run([RAY, "stop", "--force"], capture_output=True, env=env)


@pytest.fixture(scope="module")
def local_results(small, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "cmp"
    return fireswarm.compare(small, out=out, **SWEEP).results


def test_a_sweep_on_the_cluster_equals_the_local_one(cluster, small, local_results, tmp_path):
    c = fireswarm.compare(small, out=tmp_path / "cmp", engine="ray", address=cluster["address"], **SWEEP)
    assert _strip_timings(c.results) == _strip_timings(local_results)
    assert (tmp_path / "cmp" / "runs" / "ddpg-seed1" / "checkpoints").is_dir(), "run folders come back whole"


def test_a_killed_worker_node_loses_nothing_and_counts_nothing_twice(cluster, small, local_results, tmp_path):
    box = {}
    driver = threading.Thread(
        target=lambda: box.update(
            c=fireswarm.compare(small, out=tmp_path / "cmp", engine="ray", address=cluster["address"], **SWEEP)
        )
    )
    driver.start()
    # Wait until node b is flying a run (in b's scratch folder), then kill it.
    b = cluster["root"] / "b"
    deadline = time.time() + 120
    while not any(p.name.startswith("fireswarm-ray-") for p in b.iterdir()):
        assert time.time() < deadline, "node b never got a run"
        time.sleep(0.05)
    os.killpg(cluster["nodes"]["b"].pid, signal.SIGKILL)
    driver.join(timeout=600)
    assert not driver.is_alive(), "the sweep did not finish after losing a node"
    results = box["c"].results
    assert len(results["runs"]) == 4
    assert _strip_timings(results) == _strip_timings(local_results)
