"""The healthy UAVs of a comparison with faulty clients, tabulated (docs/results-faults.md).

    python3 scripts/fault_table.py COMPARE_DIR [COMPARE_DIR ...]

For every run under COMPARE_DIR/runs (named VARIANT-METHOD-seedS by `fireswarm compare`), the
faulty agents are those its config.toml lists in `[[federation.faulty]]`; the healthy UAVs
are the others. Prints one markdown row per variant and method, means over seeds with the
95 % Student-t half-width: the healthy UAVs' tracking error (the metric's window, from
trajectories.csv as scripts/healthy_uavs.py reads it), the fleet's spacing CV, the healthy
UAVs' mean return (the paper's reward, millions), the healthy tracking's ratio to that of
the same UAVs and seeds in the same method's `clean` variant (from any COMPARE_DIR given),
near misses, and from federation.jsonl the faulty clients' mean share of the global model over the rounds, the
rounds that changed nothing and the uploads left out (non-finite ones among them). A run
with a non-finite metric stops the script with its name. The geometric controller is
tabulated once (its `clean` runs). The per-seed values follow.
"""

import json
import math
import pathlib
import re
import statistics
import sys
import tomllib

from healthy_uavs import tracking

# Two-sided 95 % Student-t quantiles by degrees of freedom (as fireswarm-sim's stats.rs).
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def interval(values: list[float], digits: int, unit: float = 1.0) -> str:
    m = statistics.fmean(values) / unit
    if len(values) < 2:
        return f"{m:.{digits}f}"
    h = T95[len(values) - 1] * statistics.stdev(values) / math.sqrt(len(values)) / unit
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def faulty_of(run: pathlib.Path) -> set[int]:
    config = tomllib.loads((run / "config.toml").read_text())
    return {f["agent"] for f in config.get("federation", {}).get("faulty", [])}


def one_run(run: pathlib.Path) -> dict:
    faulty = faulty_of(run)
    summary = json.loads((run / "summary.json").read_text())
    n = summary["n_uavs"]
    healthy = [a for a in range(n) if a not in faulty]
    episodes = summary["episodes"]
    track = [h for h, _ in tracking(run, faulty)]
    out = {
        "run": run,
        "faulty": faulty,
        "tracking": statistics.fmean(track),
        "cv": statistics.fmean(e["spacing_cv"] for e in episodes),
        "reward": statistics.fmean(statistics.fmean(e["returns"][a] for a in healthy) for e in episodes),
        "near": sum(e["near_misses"] for e in episodes),
        "faulty_weight": None,
        "skipped": 0,
        "excluded": 0,
        "non_finite": 0,
    }
    bad = [k for k in ("tracking", "cv", "reward") if not isinstance(out[k], float) or not math.isfinite(out[k])]
    if bad:
        sys.exit(f"{run}: non-finite {', '.join(bad)}")
    log = run / "federation.jsonl"
    if log.exists():
        shares = []
        for line in log.read_text().splitlines():
            r = json.loads(line)
            if r.get("skipped"):
                out["skipped"] += 1
            for _, reason in r.get("excluded", []):
                out["excluded"] += 1
                out["non_finite"] += "finite" in reason
            if faulty and r.get("weights"):
                shares.append(sum(r["weights"][a] for a in faulty))
        if shares:
            out["faulty_weight"] = statistics.fmean(shares)
    return out


def compare_runs(dirs: list[str]):
    """`(variant, method, seed, run folder)` of every finished run under each DIR/runs, as
    `fireswarm compare` names them (VARIANT-METHOD-seedS)."""
    for d in dirs:
        for run in sorted(pathlib.Path(d, "runs").iterdir()):
            m = re.fullmatch(r"(.*)-([a-z_]+)-seed(\d+)", run.name)
            if m and (run / "summary.json").exists():
                yield m.group(1), m.group(2), int(m.group(3)), run


def main(dirs: list[str]) -> None:
    rows: dict[tuple[str, str], list[tuple[int, dict]]] = {}
    for variant, method, seed, run in compare_runs(dirs):
        if method == "geometric" and variant != "clean":
            continue  # no server to be faulty to: the same runs in every variant
        rows.setdefault((variant, method), []).append((seed, one_run(run)))
    print("| variant | method | healthy tracking (m) | spacing CV | healthy reward (M) | ÷ clean | near misses | faulty clients' weight | rounds skipped | uploads left out |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    clean = {m: {s: r["run"] for s, r in runs} for (v, m), runs in rows.items() if v == "clean"}
    for (variant, method), runs in rows.items():
        col = lambda k: [r[k] for _, r in runs]
        weights = [w for w in col("faulty_weight") if w is not None]
        weight = f"{statistics.fmean(weights):.3f}" if weights else "—"
        ratio = "—"
        if method in clean and all(s in clean[method] for s, _ in runs):
            # The same UAVs of the same seeds in the fault-free run.
            base = [statistics.fmean(h for h, _ in tracking(clean[method][s], r["faulty"])) for s, r in runs]
            ratio = f"{statistics.fmean(col('tracking')) / statistics.fmean(base):.2f}"
        print(
            f"| {variant} | {method} | {interval(col('tracking'), 1)} | {interval(col('cv'), 3)} | "
            f"{interval(col('reward'), 2, 1e6)} | {ratio} | {sum(col('near'))} | {weight} | {sum(col('skipped'))} | "
            f"{sum(col('excluded'))} ({sum(col('non_finite'))} non-finite) |"
        )
    print()
    print("Per seed (healthy tracking m, CV):")
    for (variant, method), runs in rows.items():
        cells = ", ".join(f"{s}: {r['tracking']:.1f}, {r['cv']:.3f}" for s, r in sorted(runs))
        print(f"- {variant} {method}: {cells}")


if __name__ == "__main__":
    main(sys.argv[1:])
