"""Per-seed figures of a `fireswarm compare` folder: what the "Per seed" lines of docs/results.md and the
ablation table's weight columns read.

One line per run (`<variant>-<method>-seed<k>`): tracking error, spacing CV, average episode
reward (millions), near misses and departures over the evaluation episodes, the smallest
separation, and, for federated runs, the largest weight of a round and the effective number
of clients (the exponential of the weights' entropy), each averaged over the second half of
the rounds in `federation.jsonl`. Standard library only.

    python3 scripts/seed_table.py CMP [...]
"""
import glob
import json
import math
import os
import sys


def federation(path):
    """(mean largest weight, mean effective clients) over the second half of the rounds."""
    rounds = [json.loads(line) for line in open(path) if line.strip()]
    rounds = [r for r in rounds if r.get("weights")]
    late = rounds[len(rounds) // 2 :]
    if not late:
        return None
    largest = sum(max(r["weights"]) for r in late) / len(late)
    effective = sum(math.exp(-sum(w * math.log(w) for w in r["weights"] if w > 0)) for r in late) / len(late)
    return largest, effective


def main(folders):
    for folder in folders:
        print(f"# {folder}")
        print("run | tracking m | CV | reward M | near misses | departures | min sep m | largest w | eff. clients")
        for run in sorted(glob.glob(os.path.join(folder, "runs", "*", "summary.json"))):
            name = os.path.basename(os.path.dirname(run))
            e = json.load(open(run))["eval"]
            fed = os.path.join(os.path.dirname(run), "federation.jsonl")
            w = federation(fed) if os.path.exists(fed) else None
            weights = f"{w[0]:.3f} | {w[1]:.2f}" if w else "— | —"
            print(
                f"{name} | {e['tracking_error_m']:.1f} | {e['spacing_cv']:.3f} | "
                f"{e['avg_episode_reward'] / 1e6:.2f} | {e['near_misses']} | {e['left_domain']} | "
                f"{e['min_separation_m']:.1f} | {weights}"
            )


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
