"""Wall time of pyretechnics' level-set spread on a case sized like the fire benchmark.

400 x 400 cells of 10 m, a fire grown for 900 s from one ignited cell at the centre, uniform
short grass (fuel model 1), flat ground, wind blowing toward 45 degrees. pyretechnics computes
rates from fuels and weather (Rothermel with its own length-to-width model), so the shape
cannot be set to Anderson's ellipse; `weather_spread_adjustment` is calibrated first so that
the head runs at 1.33 m/s, then the calibrated run is timed (median of 3).

    python3 -m venv /tmp/pyre && /tmp/pyre/bin/pip install pyretechnics
    /tmp/pyre/bin/python bench/pyretechnics_case.py
"""
import statistics
import time

import numpy as np
import pyretechnics.eulerian_level_set as els

import pyre_cubes  # bench/, beside this script

N, CELL, MINUTES = 400, 10.0, 15.0
SHAPE = (2, N, N)


def run(adjust):
    cubes = pyre_cubes.cubes(SHAPE, adjust)
    state = els.SpreadState(SHAPE).ignite_cell((N // 2, N // 2))
    t0 = time.perf_counter()
    els.spread_fire_with_phi_field(cubes, state, (60.0, CELL, CELL), 0.0, MINUTES)
    wall = time.perf_counter() - t0
    burned = state.get_full_matrices(["phi"])["phi"] <= 0.0
    ys, xs = np.nonzero(burned)
    c = N // 2
    # Head distance toward 45 degrees (rows grow northward in pyretechnics' arrays? use both).
    d = ((xs - c) + (ys - c)) / np.sqrt(2.0) * CELL
    return wall, max(d.max(), (-d).max()) + 0.5 * CELL


wall, head = run(1.0)
adjust = 1.33 * 900.0 / head
walls = []
for _ in range(3):
    wall, head = run(adjust)
    walls.append(wall)
print(f"adjustment {adjust:.3f}: head {head:.0f} m after 900 s, wall {statistics.median(walls):.2f} s (median of 3)")
