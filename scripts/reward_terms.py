"""Where a comparison's paper reward (eq. 10) comes from, per method: the mean per UAV and step
of its |Φ| term, its burned-ground term and the rest (heading/speed set-point tracking and the
spacing term, dominated by the spacing), from the first episode of every fire each run flew on
a suite (`eval-SUITE/FIRE/trajectories.csv`) and, beside each run, the geometric controller's
(the comparison's geometric runs fly the same episodes).

    python3 scripts/reward_terms.py CMP_FOLDER SUITE [G1 C_BURNED]

G1 and C_BURNED are the scenario's `reward.g1` and `reward.c_burned` (default 20 and 100).
Standard library only.
"""
import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path


LATE_S = 120.0  # the last column: the rest after the episode's first two minutes


def terms(path, g1, c_burned):
    """Means per UAV and step over one trajectories.csv: (reward, g1·|Φ|, burned term, the
    rest after the first LATE_S seconds)."""
    reward, phi, burned, n, late, n_late, t0 = 0.0, 0.0, 0.0, 0, 0.0, 0, None
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            p, r, t = float(row["phi_m"]), float(row["reward"]), float(row["t_s"])
            t0 = t if t0 is None else t0
            reward += r
            phi += g1 * abs(p)
            burned += c_burned if p < 0.0 else 0.0
            n += 1
            if t - t0 >= LATE_S:
                late += r + g1 * abs(p) + (c_burned if p < 0.0 else 0.0)
                n_late += 1
    return reward / n, phi / n, burned / n, late / max(n_late, 1)


def main():
    if len(sys.argv) not in (3, 5):
        sys.exit(__doc__)
    folder, suite = Path(sys.argv[1]), sys.argv[2]
    g1, c_burned = (float(sys.argv[3]), float(sys.argv[4])) if len(sys.argv) == 5 else (20.0, 100.0)
    per_method = defaultdict(list)
    for run in sorted((folder / "runs").iterdir()):
        flights = run / f"eval-{suite}"
        if not flights.is_dir():
            continue
        method = run.name.rsplit("-seed", 1)[0]
        for fire in sorted(p for p in flights.iterdir() if (p / "trajectories.csv").is_file()):
            per_method[method].append(terms(fire / "trajectories.csv", g1, c_burned))
    if not per_method:
        sys.exit(f"{folder}: no run flew the suite {suite}")
    print(
        "| method | reward per UAV-step | −g1·|Φ| | −burned | −rest (tracking + spacing) "
        f"| −rest after the first {LATE_S:.0f} s | flights |"
    )
    print("|---|---|---|---|---|---|---|")
    for method, rows in per_method.items():
        r, p, b, late = (statistics.fmean(x[i] for x in rows) for i in range(4))
        print(f"| {method} | {r:.0f} | {-p:.0f} | {-b:.0f} | {r + p + b:.0f} | {late:.0f} | {len(rows)} |")


if __name__ == "__main__":
    main()
