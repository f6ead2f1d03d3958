"""Experiment (a) of issue 27 tabulated: fleets whose UAVs differ (docs/results-faults.md).

    python3 scripts/mixed_table.py COMPARE_DIR [COMPARE_DIR ...]

For every run under COMPARE_DIR/runs (named VARIANT-METHOD-seedS by `fireswarm compare`; a
variant `LEVEL_verified` of `weighted` is read as level LEVEL, method `weighted (verified)`),
prints three markdown tables, means over seeds with the 95 % Student-t half-width:

1. the fleet: tracking error of all UAVs (summary.json's, the true state), spacing CV, the
   mean paper reward per UAV (millions), tracking over the same method's `clean` run of the
   same seeds, near misses;
2. each UAV's own tracking error (the metric's window, from trajectories.csv), to see which
   UAVs fly worse and whether the others pay for them;
3. from federation.jsonl, each client's mean share of the global model over the rounds and,
   under `weighted`, the mean spacing deviation (÷ d_des) each was weighed by (`inputs`:
   what it measured and reported, or the world's record under `verified`).

The geometric controller is the same in every variant that changes no airframe or sensor, but
here each level changes the fleet, so it is tabulated per level. A non-finite metric stops the
script with the run's name.
"""

import json
import math
import pathlib
import statistics
import sys

from fault_table import compare_runs, interval
from healthy_uavs import per_agent_tracking

LEVELS = ["clean", "mild", "moderate", "severe"]


def one_run(run: pathlib.Path) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    episodes = summary["episodes"]
    n = summary["n_uavs"]
    per_episode = per_agent_tracking(run)
    out = {
        "tracking": statistics.fmean(e["tracking_error_m"] for e in episodes),
        "cv": statistics.fmean(e["spacing_cv"] for e in episodes),
        "reward": statistics.fmean(statistics.fmean(e["returns"]) for e in episodes),
        "near": sum(e["near_misses"] for e in episodes),
        "n": n,
        "uav": [statistics.fmean(ep[a] for ep in per_episode) for a in range(n)],
        "share": None,
        "inputs": None,
    }
    values = [out["tracking"], out["cv"], out["reward"], *out["uav"]]
    if not all(math.isfinite(v) for v in values):
        sys.exit(f"{run}: a non-finite metric")
    log = run / "federation.jsonl"
    if log.exists():
        rounds = [json.loads(line) for line in log.read_text().splitlines()]
        rounds = [r for r in rounds if r.get("weights") and not r.get("skipped")]
        if rounds:
            out["share"] = [statistics.fmean(r["weights"][a] for r in rounds) for a in range(n)]
            out["inputs"] = [statistics.fmean(r["inputs"][a] for r in rounds) for a in range(n)]
    return out


def main(dirs: list[str]) -> None:
    rows: dict[tuple[str, str], dict[int, dict]] = {}
    for variant, method, seed, run in compare_runs(dirs):
        if variant.endswith("_verified"):
            variant, method = variant.removesuffix("_verified"), f"{method} (verified)"
        rows.setdefault((variant, method), {})[seed] = one_run(run)
    order = sorted(rows, key=lambda k: (LEVELS.index(k[0]) if k[0] in LEVELS else len(LEVELS), k[0]))
    clean = {m: runs for (v, m), runs in rows.items() if v == "clean"}
    # `weighted (verified)` is `weighted` where every UAV senses truly: its clean run is weighted's.
    base_of = lambda method: clean.get(method) or clean.get(method.removesuffix(" (verified)"))

    print("| level | method | tracking (m) | spacing CV | reward per UAV (M) | ÷ clean | near misses |")
    print("|---|---|---|---|---|---|---|")
    for key in order:
        runs = rows[key]
        col = lambda k: [r[k] for r in runs.values()]
        ratio = "—"
        base = base_of(key[1])
        if base and all(s in base for s in runs):
            ratio = f"{statistics.fmean(col('tracking')) / statistics.fmean(base[s]['tracking'] for s in runs):.2f}"
        print(
            f"| {key[0]} | {key[1]} | {interval(col('tracking'), 1)} | {interval(col('cv'), 3)} | "
            f"{interval(col('reward'), 2, 1e6)} | {ratio} | {sum(col('near'))} |"
        )

    n = max(r["n"] for runs in rows.values() for r in runs.values())
    print()
    print("| level | method | " + " | ".join(f"UAV {a} (m)" for a in range(n)) + " |")
    print("|---|---|" + "---|" * n)
    for key in order:
        runs = list(rows[key].values())
        cells = [f"{statistics.fmean(r['uav'][a] for r in runs):.1f}" for a in range(n)]
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")

    print()
    print("| level | method | " + " | ".join(f"UAV {a} share" for a in range(n)) + " | spacing deviations weighed by (÷ d_des) |")
    print("|---|---|" + "---|" * (n + 1))
    for key in order:
        runs = [r for r in rows[key].values() if r["share"] is not None]
        if not runs:
            continue
        cells = [f"{statistics.fmean(r['share'][a] for r in runs):.3f}" for a in range(n)]
        inputs = "—"
        if key[1].startswith("weighted"):
            inputs = " / ".join(f"{statistics.fmean(r['inputs'][a] for r in runs):.2f}" for a in range(n))
        print(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + f" | {inputs} |")

    print()
    print("Per seed (tracking m, CV):")
    for key in order:
        cells = ", ".join(f"{s}: {r['tracking']:.1f}, {r['cv']:.3f}" for s, r in sorted(rows[key].items()))
        print(f"- {key[0]} {key[1]}: {cells}")


if __name__ == "__main__":
    main(sys.argv[1:])
