"""The spacing of a fleet that loses a UAV mid-episode, over time, as an SVG line chart.

    python3 scripts/leave_figure.py [--around] OUT.svg AGENT LEAVE_S LABEL=TRAJECTORIES.csv ...

For each trajectories file (episode 0; a run's `trajectories.csv`, or the `FIRE/trajectories.csv`
that `fireswarm eval RUN --suite NAME` writes), the spacing CV of the ring of the UAVs in flight
over the 60 s before each step, as the episode metrics measure it (each ring pair's distance
averaged over the window first, SPEC §4), and their mean over `d_des`. Windows that straddle
the departure (whose pairs change) are left out. Prints, per file, the worst CV from
LEAVE_S + 120 s on and the range of the mean spacing over `d_des` there.

With `--around`, each UAV's pair is the next UAV around the fire (counter-clockwise bearing
from the burned area's centroid, as under `env.neighbours = "angular"`) instead of the next
by index: the centroid is that of the fronts stored in the `fronts.geojson` beside the
trajectories (the area inside the longest front line), linear in time between them, so the
pairs can differ from the run's own for two UAVs at nearly the same bearing.
"""

import json

import csv
import math
import pathlib
import sys

WINDOW = 60  # steps of 1 s: 10 % of a 600 s episode


def area_centroid(line):
    a = cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(line, line[1:] + line[:1]):
        c = x0 * y1 - x1 * y0
        a, cx, cy = a + c, cx + (x0 + x1) * c, cy + (y0 + y1) * c
    return cx / (3 * a), cy / (3 * a)


def front_centroids(path):
    """(t_s, (x, y)) of each front stored beside the trajectories file, by time."""
    fronts = json.load(open(pathlib.Path(path).with_name("fronts.geojson")))

    def lines(c):
        return [c] if isinstance(c[0][0], (int, float)) else [l for x in c for l in lines(x)]

    out = []
    for f in fronts["features"]:
        longest = max(lines(f["geometry"]["coordinates"]), key=len)
        out.append((f["properties"]["t_s"], area_centroid([tuple(p[:2]) for p in longest])))
    return sorted(out)


def centroid_at(centroids, t):
    if t <= centroids[0][0]:
        return centroids[0][1]
    for (t0, c0), (t1, c1) in zip(centroids, centroids[1:]):
        if t <= t1:
            w = (t - t0) / (t1 - t0)
            return tuple(a + w * (b - a) for a, b in zip(c0, c1))
    return centroids[-1][1]


def series(path, agent, leave_s, around=False):
    steps = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            if int(row["episode"]) != 0:
                continue
            steps.setdefault(int(row["step"]), {})[int(row["agent"])] = row
    centroids = front_centroids(path) if around else None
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
        order = flying
        if around:
            cx, cy = centroid_at(centroids, t)
            order = sorted(flying, key=lambda i: (math.atan2(pos[i][1] - cy, pos[i][0] - cx), i))
        nxt = {order[k]: order[(k + 1) % len(order)] for k in range(len(order))}
        # One pair per UAV in flight, in index order: (i, the next by index or around the fire).
        d = [math.dist(pos[i], pos[nxt[i]]) for i in flying]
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
    around = "--around" in argv
    argv = [a for a in argv if a != "--around"]
    if len(argv) < 5:
        sys.exit(__doc__)
    out, agent, leave_s = argv[1], int(argv[2]), float(argv[3])
    curves = []
    for spec in argv[4:]:
        label, path = spec.split("=", 1)
        c = series(path, agent, leave_s, around)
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
