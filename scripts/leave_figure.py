"""The spacing of a fleet that loses a UAV mid-episode, over time, as an SVG line chart.

    python3 scripts/leave_figure.py OUT.svg AGENT LEAVE_S LABEL=TRAJECTORIES.csv ...

For each trajectories file (episode 0; a run's `trajectories.csv`, or the `FIRE/trajectories.csv`
that `fireswarm eval RUN --suite NAME` writes), the spacing CV of the ring of the UAVs in flight
over the 60 s before each step, as the episode metrics measure it (each ring pair's distance
averaged over the window first, SPEC §4), and their mean over `d_des`. Windows that straddle
the departure (whose pairs change) are left out. Prints, per file, the worst CV from
LEAVE_S + 120 s on and the range of the mean spacing over `d_des` there.
"""

import csv
import math
import sys

WINDOW = 60  # steps of 1 s: 10 % of a 600 s episode


def series(path, agent, leave_s):
    steps = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            if int(row["episode"]) != 0:
                continue
            steps.setdefault(int(row["step"]), {})[int(row["agent"])] = row
    t0 = None
    out = []
    pairs_hist = []
    for s in sorted(steps):
        rows = steps[s]
        n = len(rows)
        t = float(rows[0]["t_s"])
        t0 = t - s if t0 is None else t0  # fire time of the episode's start (1 s steps)
        gone = t - t0 >= leave_s
        flying = [i for i in range(n) if not (gone and i == agent)]
        pos = {i: (float(rows[i]["x_m"]), float(rows[i]["y_m"])) for i in flying}
        ring = [(flying[k], flying[(k + 1) % len(flying)]) for k in range(len(flying))]
        d = [math.dist(pos[a], pos[b]) for a, b in ring]
        pairs_hist.append((gone, d, float(rows[0]["d_des_m"])))
        window = pairs_hist[-WINDOW:]
        if len(window) < WINDOW or len({w[0] for w in window}) > 1:
            continue
        means = [sum(w[1][p] for w in window) / WINDOW for p in range(len(d))]
        m = sum(means) / len(means)
        std = math.sqrt(sum((x - m) ** 2 for x in means) / len(means))
        d_des = sum(w[2] for w in window) / WINDOW
        out.append((t - t0, std / m, m / d_des))
    return out


def svg(curves, leave_s, out):
    w, h, left, bottom, top = 640, 300, 50, 40, 20
    t_max = max(t for _, c in curves for t, _, _ in c)
    y_max = 0.5
    x = lambda t: left + (w - left - 10) * t / t_max
    y = lambda v: top + (h - top - bottom) * (1 - min(v, y_max) / y_max)
    colours = ["#444444", "#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">']
    parts.append(f'<rect width="{w}" height="{h}" fill="white"/>')
    for v in (0.0, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5):
        dash = ' stroke-dasharray="4 3"' if v == 0.15 else ""
        parts.append(f'<line x1="{left}" x2="{w - 10}" y1="{y(v):.1f}" y2="{y(v):.1f}" stroke="#ccc"{dash}/>')
        parts.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:.2f}</text>')
    for t in range(0, int(t_max) + 1, 100):
        parts.append(f'<text x="{x(t):.1f}" y="{h - bottom + 16}" text-anchor="middle">{t}</text>')
    parts.append(f'<text x="{(left + w) / 2}" y="{h - 6}" text-anchor="middle">seconds into the episode (window of 60 s ending then)</text>')
    for t, colour in ((leave_s, "#888"), (leave_s + 120, "#bbb")):
        parts.append(f'<line x1="{x(t):.1f}" x2="{x(t):.1f}" y1="{top}" y2="{h - bottom}" stroke="{colour}"/>')
    parts.append(f'<text x="{x(leave_s) + 4:.1f}" y="{top + 12}">a UAV leaves</text>')
    parts.append(f'<text x="{x(leave_s + 120) + 4:.1f}" y="{top + 26}">+120 s</text>')
    for k, (label, c) in enumerate(curves):
        colour = colours[k % len(colours)]
        for seg in (c_ for c_ in split(c, leave_s)):
            pts = " ".join(f"{x(t):.1f},{y(v):.1f}" for t, v, _ in seg)
            parts.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.6"/>')
        parts.append(f'<text x="{w - 14}" y="{top + 14 + 15 * k}" text-anchor="end" fill="{colour}">{label}</text>')
    parts.append(f'<text x="14" y="{top + (h - top - bottom) / 2}" transform="rotate(-90 14 {top + (h - top - bottom) / 2})" text-anchor="middle">spacing CV</text>')
    parts.append("</svg>")
    with open(out, "w") as f:
        f.write("\n".join(parts) + "\n")


def split(c, leave_s):
    before = [p for p in c if p[0] < leave_s]
    after = [p for p in c if p[0] >= leave_s]
    return [s for s in (before, after) if s]


def main(argv):
    if len(argv) < 5:
        sys.exit(__doc__)
    out, agent, leave_s = argv[1], int(argv[2]), float(argv[3])
    curves = []
    for spec in argv[4:]:
        label, path = spec.split("=", 1)
        c = series(path, agent, leave_s)
        after = [p for p in c if p[0] >= leave_s + 120]
        ratio = [p[2] for p in after]
        print(
            f"{label}: from {leave_s + 120:.0f} s on, worst CV {max(p[1] for p in after):.3f}, "
            f"mean spacing / d_des {min(ratio):.2f}-{max(ratio):.2f}"
        )
        curves.append((label, c))
    svg(curves, leave_s, out)


if __name__ == "__main__":
    main(sys.argv)
