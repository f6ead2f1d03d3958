"""``python -m fireswarm run|compare ...``: the runs and comparisons of the Python API from a
shell, with the Ray engine (``compare ... --engine ray --address HEAD:6379``) that the Rust
command line does not have."""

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
    c.add_argument("--methods", default=",".join(runs.METHODS))
    c.add_argument("--seeds", type=int, default=5)
    c.add_argument("--first-seed", type=int, default=0)
    c.add_argument("--variant", action="append", default=[], metavar="NAME:KEY=VALUE;...")
    c.add_argument("--jobs", type=int)
    c.add_argument("--resume", action="store_true")
    c.add_argument("--engine", choices=["local", "ray"], default="local")
    c.add_argument("--address", help="Ray cluster address (default: auto)")
    a = p.parse_args(argv)
    try:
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
            print((cmp.path / "results.md").read_text(), end="")
            print(f"wrote {cmp.path}")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
