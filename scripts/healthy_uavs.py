"""Tracking error of the healthy UAVs only, from a run's evaluation trajectories.

    python3 scripts/healthy_uavs.py RUN_DIR [FAULTY_AGENTS]

FAULTY_AGENTS is a comma-separated list of UAV indices (e.g. `1,3`); without it, the faulty
clients named in RUN_DIR/config.toml (`[[federation.faulty]]`) are left out. Prints, per
evaluation episode and on the mean, the tracking error of the other UAVs as the episode
metrics measure it (SPEC §4: the mean |Phi| at the UAVs over the last 10 % of the episode),
and that of every UAV beside it.
"""

import csv
import pathlib
import sys
import tomllib

WINDOW_FRACTION = 0.1  # as `eval.window_fraction` defaults


def faulty_of(run: pathlib.Path) -> list[int]:
    config = tomllib.loads((run / "config.toml").read_text())
    return [f["agent"] for f in config.get("federation", {}).get("faulty", [])]


def window_samples(run: pathlib.Path) -> list[dict[int, list[float]]]:
    """Per evaluation episode, each UAV's |Phi| samples in the metric's window."""
    episodes: dict[int, dict[int, list[tuple[int, float]]]] = {}
    with open(run / "trajectories.csv") as f:
        for row in csv.DictReader(f):
            per = episodes.setdefault(int(row["episode"]), {})
            per.setdefault(int(row["agent"]), []).append((int(row["step"]), abs(float(row["phi_m"]))))
    out = []
    for e in sorted(episodes):
        steps = max(s for rows in episodes[e].values() for s, _ in rows)
        first = steps - max(1, round(WINDOW_FRACTION * steps)) + 1
        window = {a: [p for s, p in rows if s >= first] for a, rows in episodes[e].items()}
        out.append(dict(sorted(window.items())))
    return out


def per_agent_tracking(run: pathlib.Path) -> list[dict[int, float]]:
    """Per evaluation episode, each UAV's mean |Phi| over the metric's window."""
    return [{a: sum(w) / len(w) for a, w in per.items() if w} for per in window_samples(run)]


def tracking(run: pathlib.Path, faulty: set[int]) -> list[tuple[float, float]]:
    """Per evaluation episode, the healthy UAVs' tracking error and every UAV's."""
    out = []
    for window in window_samples(run):
        mean = lambda agents: sum(sum(window[a]) for a in agents) / sum(len(window[a]) for a in agents)
        out.append((mean([a for a in window if a not in faulty]), mean(list(window))))
    return out


def main(run: str, agents: str | None = None) -> None:
    path = pathlib.Path(run)
    faulty = {int(a) for a in agents.split(",")} if agents else set(faulty_of(path))
    rows = tracking(path, faulty)
    for e, (h, a) in enumerate(rows):
        print(f"episode {e}: healthy {h:.1f} m, all {a:.1f} m")
    n = len(rows)
    print(
        f"{path.name}: healthy UAVs (all but {sorted(faulty) or 'none'}) {sum(h for h, _ in rows) / n:.1f} m, "
        f"all {sum(a for _, a in rows) / n:.1f} m over {n} episodes"
    )


if __name__ == "__main__":
    main(*sys.argv[1:3])
