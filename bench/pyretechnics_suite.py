"""Fires from another fire code, for the held-out suite: arrival-time rasters computed with
pyretechnics (Rothermel spread on real fuel models, its own level-set solver) and written as
ESRI ASCII rasters, minutes, beside the suite file. Three fires, each 400 x 400 cells of 10 m
grown for 16 minutes from one cell at the centre, head rates calibrated as in
bench/pyretechnics_case.py so that the base case runs at about 1.3 m/s:

- pyre-wind-shift: short grass (fuel model 1), flat, wind from the south-west (fire runs
  toward 45 degrees) for 8 minutes, then from the north-west (toward 315 degrees);
- pyre-fuel-patches: smooth patches of short grass (1), tall grass (3) and timber litter (8),
  flat, wind from the west;
- pyre-terrain: short grass on a Gaussian hill 250 m high north-east of the ignition, wind from
  the south.

For each it prints a `[[fires]]` entry (the raster and the fleet's start: 250 m out from the
front at 5 minutes on a fixed side, heading at the ignition) to paste into the suite file.

    python3 -m venv /tmp/pyre && /tmp/pyre/bin/pip install pyretechnics==2026.10.20
    /tmp/pyre/bin/python bench/pyretechnics_suite.py scenarios/suites/rasters
"""
import sys
from pathlib import Path

import numpy as np
import pyretechnics.eulerian_level_set as els
from pyretechnics.space_time_cube import SpaceTimeCube

import pyre_cubes  # bench/, beside this script

# Grown for 16 minutes, so that the front at the episode's end (15 minutes) is inside the raster.
N, CELL, MINUTES, BAND = 400, 10.0, 16.0, 4.0
SHAPE = (4, N, N)  # four 4-minute bands
rng = np.random.default_rng(25)


def cubes(adjust, **kw):
    return pyre_cubes.cubes(SHAPE, adjust, **kw)


def arrival(c):
    state = els.SpreadState((SHAPE[0], N, N)).ignite_cell((N // 2, N // 2))
    els.spread_fire_with_phi_field(c, state, (BAND, CELL, CELL), 0.0, MINUTES)
    return np.asarray(state.get_full_matrices(["time_of_arrival"])["time_of_arrival"], dtype=float)


def head_m(toa):
    ys, xs = np.nonzero(np.isfinite(toa))
    return np.hypot(xs - N // 2, ys - N // 2).max() * CELL


# Rows: is row 0 the south (y grows with the row) or the north? Wind from the south tells.
toa = arrival(cubes(1.0, upwind=180.0))
ys, _ = np.nonzero(np.isfinite(toa))
north_is_up = ys.mean() > N // 2  # the fire ran toward larger rows: rows grow northward
adjust = 1.3 * MINUTES * 60.0 / head_m(arrival(cubes(1.0)))

# Fuel patches: a smooth random field cut into three fuel models.
field = np.zeros((N, N))
yy, xx = np.mgrid[0:N, 0:N] * CELL
for _ in range(14):
    cx, cy, r = rng.uniform(0, N * CELL), rng.uniform(0, N * CELL), rng.uniform(150, 400)
    field += rng.uniform(-1, 1) * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * r * r))
patches = np.where(field > 0.25, 3, np.where(field < -0.25, 8, 1)).astype(np.float32)

# A hill north-east of the ignition (rows as pyretechnics reads them).
sign = 1.0 if north_is_up else -1.0
hx, hy = N // 2 * CELL + 500.0, N // 2 * CELL + sign * 500.0
z = 250.0 * np.exp(-((xx - hx) ** 2 + (yy - hy) ** 2) / (2 * 400.0**2))
dz_dy, dz_dx = np.gradient(z, CELL)
dz_dn = sign * dz_dy  # toward the north
slope = np.hypot(dz_dx, dz_dn).astype(np.float32)  # rise/run
# Aspect: the downhill direction, degrees clockwise from north.
aspect = (np.degrees(np.arctan2(-dz_dx, -dz_dn)) % 360.0).astype(np.float32)

shift = cubes(adjust)
shift["upwind_direction"] = SpaceTimeCube(SHAPE, np.array([225.0, 225.0, 315.0, 315.0], dtype=np.float32))
fires = {
    "pyre-wind-shift": (shift, 200.0, "short grass, flat; the wind turns from toward 45 deg to toward 315 deg at 8 min"),
    "pyre-fuel-patches": (
        cubes(adjust, fuel=patches, upwind=270.0),
        120.0,
        "patches of short grass (1), tall grass (3) and timber litter (8), flat, wind from the west (toward 0 deg)",
    ),
    "pyre-terrain": (
        cubes(adjust, upwind=180.0, slope=slope, aspect=aspect),
        300.0,
        "short grass on a 250 m hill north-east of the ignition, wind from the south (toward 90 deg)",
    ),
}

out = Path(sys.argv[1] if len(sys.argv) > 1 else "scenarios/suites/rasters")
out.mkdir(parents=True, exist_ok=True)
for name, (c, bearing_deg, about) in fires.items():
    toa = arrival(c)
    # ESRI ASCII: the first row is the north; node centres from (0, 0).
    rows = toa[::-1] if north_is_up else toa
    text = [f"ncols {N}", f"nrows {N}", "xllcenter 0", "yllcenter 0", f"cellsize {CELL}", "NODATA_value -9999"]
    text += [" ".join("-9999" if not np.isfinite(v) else f"{v:.3f}" for v in row) for row in rows]
    (out / f"{name}.asc").write_text("\n".join(text) + "\n")
    # In the raster's coordinates (y north): burned by 5 minutes, its centroid, a start 250 m out.
    north = toa if north_is_up else toa[::-1]
    by, bx = np.nonzero(north <= 5.0)
    px, py = bx * CELL, by * CELL
    c0 = (px.mean(), py.mean())
    u = (np.cos(np.radians(bearing_deg)), np.sin(np.radians(bearing_deg)))
    r = 0.0
    while np.min(np.hypot(px - (c0[0] + r * u[0]), py - (c0[1] + r * u[1]))) < 250.0:
        r += CELL
    sx, sy = c0[0] + r * u[0], c0[1] + r * u[1]
    heading = np.degrees(np.arctan2(c0[1] - sy, c0[0] - sx))
    print(f'[[fires]]\nname = "{name}"\nabout = "pyretechnics 2026.10.20: {about}"\n'
          f'fire = {{ arrival = "rasters/{name}.asc", arrival_unit = "min" }}\n'
          f"start = {{ x_m = {sx:.1f}, y_m = {sy:.1f}, heading_deg = {heading:.1f} }}\n")
