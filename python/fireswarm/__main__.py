"""``python -m fireswarm run|compare|world|flower ...``: the runs and comparisons of the Python
API from a shell, with the Ray engine (``compare ... --engine ray --address HEAD:6379``) that
the Rust command line does not have; the world process of a federated run across processes
(``world``) and the whole run on Flower on this machine (``flower``)."""

from __future__ import annotations

import argparse
import json
import sys

from . import runs


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fireswarm")
    sub = p.add_subparsers(dest="command", required=True)
    for name in ("run", "compare"):
        s = sub.add_parser(name)
        s.add_argument("scenario", nargs="?", default="paper-5uav")
        s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
        s.add_argument("--episodes", type=int)
        s.add_argument("--out")
    r = sub.choices["run"]
    r.add_argument("--method", default="geometric")
    r.add_argument("--seed", type=int, default=0)
    c = sub.choices["compare"]
    c.add_argument("--methods", default=",".join(runs.COMPARED))
    c.add_argument("--seeds", type=int, default=5)
    c.add_argument("--first-seed", type=int, default=0)
    c.add_argument("--variant", action="append", default=[], metavar="NAME:KEY=VALUE;...")
    c.add_argument("--jobs", type=int)
    c.add_argument("--resume", action="store_true")
    c.add_argument("--engine", choices=["local", "ray"], default="local")
    c.add_argument("--address", help="Ray cluster address (default: auto)")
    w = sub.add_parser("world", help="serve the fleet's world to UAV nodes over gRPC until its episodes are flown")
    w.add_argument("scenario", nargs="?", default="paper-3uav")
    w.add_argument("--method", default="weighted")
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--episodes", type=int, help="default: the scenario's train.episodes")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    w.add_argument("--listen", default="127.0.0.1:9700", metavar="HOST:PORT")
    w.add_argument("--step-timeout-s", type=float, default=5.0)
    w.add_argument("--join-timeout-s", type=float, default=60.0)
    w.add_argument("--log", help="world.jsonl: one line per flown episode")
    f = sub.add_parser("flower", help="a federated run on Flower on this machine: SuperLink, one SuperNode per UAV, the world, flwr run")
    f.add_argument("scenario", nargs="?", default="paper-3uav")
    f.add_argument("--method", default="weighted")
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--episodes", type=int, default=0, help="default: the scenario's train.episodes")
    f.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    f.add_argument("--out", required=True, help="the run folder (as fireswarm run --out)")
    f.add_argument("--work", help="certificates, keys, node checkpoints, logs (default: OUT.flower)")
    f.add_argument("--insecure", action="store_true", help="no TLS and no node authentication (not for real networks)")
    f.add_argument("--round-timeout-s", type=float, default=600.0)
    f.add_argument("--step-timeout-s", type=float, default=30.0)
    a = p.parse_args(argv)
    try:
        if a.command == "world":
            return serve_world(a)
        if a.command == "flower":
            return run_flower(a)
        if a.command == "run":
            out = runs.run(a.scenario, a.method, a.seed, episodes=a.episodes, out=a.out, overrides=a.set)
            print(json.dumps(out.eval, indent=2))
            print(f"wrote {out.path}")
        else:
            cmp = runs.compare(
                a.scenario,
                methods=a.methods,
                seeds=a.seeds,
                first_seed=a.first_seed,
                episodes=a.episodes,
                overrides=a.set,
                variants=a.variant,
                out=a.out,
                jobs=a.jobs,
                resume=a.resume,
                engine=a.engine,
                address=a.address,
            )
            print((cmp.path / runs.FILES["results_md"]).read_text(), end="")
            print(f"wrote {cmp.path}")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def serve_world(a: argparse.Namespace) -> int:
    from . import WorldServer

    world = WorldServer(
        a.scenario, a.method, a.seed, address=a.listen, overrides=a.set, episodes=a.episodes,
        step_timeout_s=a.step_timeout_s, join_timeout_s=a.join_timeout_s, log=a.log,
    )  # fmt: skip
    print(f"world {world.describe_json()} listening on {world.address}", flush=True)
    world.wait()
    flown = len(json.loads(world.records_json()))
    world.stop()
    print(f"world: every episode flown ({flown})", flush=True)
    return 0


def run_flower(a: argparse.Namespace) -> int:
    from pathlib import Path

    from . import UavLearner
    from .flower.launch import launch
    from .flower.settings import Settings

    out = Path(a.out).resolve()
    if out.exists():
        raise ValueError(f"--out {out}: exists already")
    probe = UavLearner(a.scenario, a.method, a.seed, 0, a.set)
    episodes = a.episodes or probe.episodes
    s = Settings(
        scenario=str(Path(a.scenario).resolve()) if Path(a.scenario).is_file() else a.scenario,
        method=a.method, seed=a.seed, episodes=a.episodes, overrides=tuple(a.set), world="",
        out=str(out), round_timeout_s=a.round_timeout_s, min_nodes=0,
    )  # fmt: skip
    work = Path(a.work) if a.work else out.parent / f"{out.name}.flower"
    launch(s, probe.n_agents, episodes, work, secure=not a.insecure, step_timeout_s=a.step_timeout_s)
    print((out / runs.FILES["summary"]).read_text(), end="")
    print(f"wrote {out} (processes' logs in {work / 'logs'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
