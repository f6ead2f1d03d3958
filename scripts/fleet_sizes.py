"""Tabulates the suite evaluations of a comparison's runs at every fleet size flown.

    python3 scripts/fleet_sizes.py COMPARISON_DIR SUITE

reads COMPARISON_DIR/runs/*/eval-SUITE.json and eval-SUITE-<M>uav.json (written by
`fireswarm eval RUN --suite SUITE --set fleet.n_uavs=M`) and prints, per method and fleet
size, the pooled tracking error, spacing CV and burned fraction with the geometric
controller's beside them, the spacing CV around the fire (the pairs beside each other in
bearing from the burned area's centroid, whatever the neighbour rule; blank in evaluations
written before it was measured), the near misses and the fires whose reward is at least the
geometric controller's, as a Markdown table: the mean over seeds and each seed's figure.
"""

import json
import pathlib
import re
import sys


def main(comparison: str, suite: str) -> None:
    rows = {}
    for f in sorted(pathlib.Path(comparison, "runs").glob(f"*/eval-{suite}*.json")):
        m = re.fullmatch(rf"eval-{re.escape(suite)}(?:-(\d+)uav)?\.json", f.name)
        if not m:
            continue
        r = json.loads(f.read_text())
        p = r["pooled"]
        key = (r["method"], r["n_uavs"])
        rows.setdefault(key, []).append(
            (
                r["seed"],
                p["tracking_error_m"][0]["mean"],
                p["spacing_cv"][0]["mean"],
                p["burned_fraction"][0]["mean"],
                p["tracking_error_m"][1]["mean"],
                p["spacing_cv"][1]["mean"],
                p["near_misses"],
                p["reward_at_least_geometric"],
                len(r["fires"]),
                p.get("spacing_cv_around", [None, None])[0],
                p.get("spacing_cv_around", [None, None])[1],
            )
        )
    print("| method | UAVs | tracking (m) | spacing CV | burned | geometric: tracking, CV | CV around the fire (geometric) | near misses | fires won | per seed: tracking / CV |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    mean = lambda v: sum(v) / len(v)

    def around(runs):
        mine, theirs = [r[9] for r in runs], [r[10] for r in runs]
        if None in mine:
            return ""
        return f"{mean([m['mean'] for m in mine]):.3f} ({mean([g['mean'] for g in theirs]):.3f})"

    for (method, n), runs in sorted(rows.items()):
        col = lambda k: [r[k] for r in runs]
        seeds = ", ".join(f"s{r[0]} {r[1]:.1f} / {r[2]:.3f}" for r in sorted(runs))
        print(
            f"| {method} | {n} | {mean(col(1)):.1f} (worst {max(col(1)):.1f}) | {mean(col(2)):.3f} (worst {max(col(2)):.3f}) "
            f"| {mean(col(3)):.3f} | {mean(col(4)):.1f}, {mean(col(5)):.3f} | {around(runs)} | {sum(col(6))} "
            f"| {sum(col(7))} / {sum(col(8))} | {seeds} |"
        )


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
