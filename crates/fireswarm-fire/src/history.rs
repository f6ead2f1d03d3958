//! A fire history: signed-distance snapshots of `Phi` at fixed times, computed once per
//! scenario and shared (read-only) by every episode, with sampling at any point and time.

use std::sync::OnceLock;

use serde::Serialize;

use crate::{
    config::FireModel,
    contour,
    front_loop::FrontLoop,
    grid::Grid,
    levelset::LevelSet,
    snapshot::{put_u64, FillClock, Reader, Redistancing, Snapshot},
};

/// The first bytes of [`FireHistory::to_bytes`]: its format's name and version (the version
/// moves with the layout).
const STORED_MAGIC: &[u8; 8] = b"FSFIRE01";

/// `Phi`, its gradient and the front tangent at one point and time (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FireSample {
    /// Signed distance to the front, metres: < 0 burned, > 0 unburned.
    pub phi_m: f64,
    /// `(Phi_x, Phi_y)`; unit length away from ridges of the distance function.
    pub grad: (f64, f64),
    /// `T = (-Phi_y, Phi_x) / |grad Phi|` (paper eq. 2, counter-clockwise); `(0, 0)` where the
    /// gradient vanishes, so that it is finite everywhere.
    pub tangent: (f64, f64),
}

/// The point and direction that head, back and flank distances are measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Ignition centre, metres.
    pub centre: (f64, f64),
    /// Unit vector the fire is pushed toward.
    pub wind_dir: (f64, f64),
}

/// Statistics of the front at one time, as `fireswarm fire` prints them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FireStats {
    /// Time since ignition, seconds.
    pub t_s: f64,
    /// Area inside the front, m².
    pub burned_area_m2: f64,
    /// Length of the front, metres.
    pub perimeter_m: f64,
    /// From the ignition centre to the front along the wind, metres.
    pub head_m: Option<f64>,
    /// From the ignition centre to the front against the wind, metres.
    pub back_m: Option<f64>,
    /// Half-width of the burned area across the wind, metres: the mean, over both sides, of the
    /// farthest front point from the wind axis through the ignition centre.
    pub flank_m: Option<f64>,
}

/// `Phi` at a sequence of times.
#[derive(Debug, Clone)]
pub struct FireHistory {
    grid: Grid,
    times_s: Vec<f64>,
    snapshots: Vec<Snapshot>,
    /// What a node beyond the grid's reach of the front holds: `±` more than any distance on it.
    far_m: f64,
    /// What computing the snapshots' distances on demand has cost so far.
    fill_clock: FillClock,
    perimeter_m: Vec<f64>,
    reference: Option<Reference>,
    /// The burned area's centroid per snapshot, x and y, computed on first use.
    centroids_m: OnceLock<(Vec<f64>, Vec<f64>)>,
    /// The front's longest loop per snapshot, computed on first use.
    loops: OnceLock<Vec<Option<FrontLoop>>>,
}

impl FireHistory {
    /// Builds the history of `model` at `times_s` (ascending, >= 0). `progress` is told the
    /// fraction done after each snapshot.
    pub fn compute(model: &FireModel, times_s: &[f64], progress: &mut dyn FnMut(f64)) -> Self {
        Self::compute_with(model, times_s, progress, Redistancing::OnDemand)
    }

    /// [`Self::compute`] with the snapshots' distances computed as `how` says: on demand (what
    /// `compute` does) or over the whole grid at store time (the reference).
    pub fn compute_with(
        model: &FireModel,
        times_s: &[f64],
        progress: &mut dyn FnMut(f64),
        how: Redistancing,
    ) -> Self {
        assert!(!times_s.is_empty(), "a history needs at least one time");
        assert!(times_s.windows(2).all(|w| w[0] < w[1]), "times must ascend");
        let grid = *model.grid();
        let mut snapshots = Vec::with_capacity(times_s.len());
        let mut perimeter_m = Vec::with_capacity(times_s.len());
        let t_end = *times_s.last().unwrap();
        let far = grid.width_m().hypot(grid.height_m()) + grid.cell_m;
        let mut store = |phi: &[f64], keep_m: f64| {
            let (snapshot, perimeter) = Snapshot::store(&grid, phi, keep_m, far, how);
            snapshots.push(snapshot);
            perimeter_m.push(perimeter);
        };
        let reference = match model {
            FireModel::Simulated { grid, shape, shifts, fuel, ignitions, numerics } => {
                let phi0 = initial_phi(grid, ignitions);
                let mut ls = LevelSet::new(*grid, *shape, *numerics, phi0).with_shifts(shifts.clone());
                if let Some(fuel) = fuel {
                    ls = ls.with_rate_field(fuel.field(grid).into());
                }
                for &t in times_s {
                    ls.advance_to(t);
                    ls.reinitialise();
                    // The solver's values inside the burned area are not a distance: for a
                    // spreading front the viscosity solution keeps the ignition's depth
                    // (Phi(x, t) = min over the reachable ball of Phi_0), a plateau at about
                    // -radius_m, and the band keeps it. The stored snapshot gives the exact
                    // distance everywhere but within two cells of the front, where the solver's
                    // values (and so the front itself) are kept (`snapshot.rs`); the solver's
                    // state is untouched.
                    store(ls.phi(), 2.0 * grid.cell_m);
                    progress(t / t_end.max(1e-9));
                }
                Some(Reference { centre: (ignitions[0].x_m, ignitions[0].y_m), wind_dir: shape.wind_dir })
            }
            FireModel::Arrival { arrival_s, .. } => {
                for &t in times_s {
                    // Finite stand-in for "never": far in the future, so crossings hug burned nodes.
                    let phi: Vec<f64> =
                        arrival_s.iter().map(|&a| if a.is_finite() { a - t } else { t_end + 1e7 }).collect();
                    store(&phi, 0.0);
                    progress(t / t_end.max(1e-9));
                }
                None
            }
        };
        Self {
            grid,
            times_s: times_s.to_vec(),
            snapshots,
            far_m: far,
            fill_clock: FillClock::default(),
            perimeter_m,
            reference,
            centroids_m: OnceLock::new(),
            loops: OnceLock::new(),
        }
    }

    /// The history in a compact binary form, for a cache on disk: the front, the signs and
    /// the values fixed when each snapshot was stored (a few MB for a drawn fire; the
    /// distances computed on demand are not kept). [`Self::from_bytes`] gives back a history
    /// that answers every question to the bit.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(STORED_MAGIC);
        let g = self.grid;
        put_u64(&mut out, g.nx as u64);
        put_u64(&mut out, g.ny as u64);
        for v in [g.cell_m, g.x0_m, g.y0_m, self.far_m] {
            put_u64(&mut out, v.to_bits());
        }
        put_u64(&mut out, self.times_s.len() as u64);
        for (&t, &p) in self.times_s.iter().zip(&self.perimeter_m) {
            put_u64(&mut out, t.to_bits());
            put_u64(&mut out, p.to_bits());
        }
        match self.reference {
            None => put_u64(&mut out, 0),
            Some(r) => {
                put_u64(&mut out, 1);
                for v in [r.centre.0, r.centre.1, r.wind_dir.0, r.wind_dir.1] {
                    put_u64(&mut out, v.to_bits());
                }
            }
        }
        self.snapshots.iter().for_each(|s| s.write(&mut out));
        out
    }

    /// A history written by [`Self::to_bytes`]; `None` if the bytes are not one (truncated,
    /// another format, values that make no sense).
    pub fn from_bytes(bytes: &[u8]) -> Option<Self> {
        let mut r = Reader(bytes);
        if r.take(STORED_MAGIC.len())? != STORED_MAGIC {
            return None;
        }
        let (nx, ny) = (usize::try_from(r.u64()?).ok()?, usize::try_from(r.u64()?).ok()?);
        let (cell_m, x0_m, y0_m, far_m) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        let sane = (crate::grid::MIN_NODES..=crate::grid::MAX_NODES).contains(&nx)
            && (crate::grid::MIN_NODES..=crate::grid::MAX_NODES).contains(&ny)
            && [cell_m, x0_m, y0_m, far_m].iter().all(|v| v.is_finite())
            && cell_m > 0.0;
        if !sane {
            return None;
        }
        let grid = Grid { nx, ny, cell_m, x0_m, y0_m };
        let n = r.len(16)?;
        let (mut times_s, mut perimeter_m) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            times_s.push(r.f64()?);
            perimeter_m.push(r.f64()?);
        }
        if n == 0 || !times_s.windows(2).all(|w| w[0] < w[1]) || !perimeter_m.iter().all(|p| p.is_finite()) {
            return None;
        }
        let reference = match r.u64()? {
            0 => None,
            1 => Some(Reference { centre: (r.f64()?, r.f64()?), wind_dir: (r.f64()?, r.f64()?) }),
            _ => return None,
        };
        let snapshots = (0..n).map(|_| Snapshot::read(&mut r, &grid, far_m)).collect::<Option<Vec<_>>>()?;
        if !r.0.is_empty() {
            return None;
        }
        Some(Self {
            grid,
            times_s,
            snapshots,
            far_m,
            fill_clock: FillClock::default(),
            perimeter_m,
            reference,
            centroids_m: OnceLock::new(),
            loops: OnceLock::new(),
        })
    }

    /// Snapshot times `start, start + every, ...` up to and including `end`.
    pub fn times(start_s: f64, end_s: f64, every_s: f64) -> Vec<f64> {
        let n = ((end_s - start_s) / every_s + 1e-9).floor().max(0.0) as usize;
        let mut t: Vec<f64> = (0..=n).map(|k| start_s + k as f64 * every_s).collect();
        if *t.last().unwrap() < end_s - 1e-9 {
            t.push(end_s);
        }
        t
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Times of the snapshots, seconds.
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The snapshot `k` as `f64` values: every node's (computing the distances no read has
    /// needed yet, the whole grid's).
    pub fn snapshot(&self, k: usize) -> Vec<f64> {
        self.snapshots[k].values_f64(&self.grid, &self.fill_clock)
    }

    /// Snapshot `k`'s values with the same front, areas and signs as [`Self::snapshot`] but
    /// `±` a far distance away from the front: what contours and statistics read, without
    /// computing a distance.
    fn contour_values(&self, k: usize) -> Vec<f64> {
        self.snapshots[k].raw_f64(&self.grid)
    }

    /// How many of the snapshots' tiles of distances have been computed, of how many (they
    /// are computed when first read).
    pub fn tiles_filled(&self) -> (usize, usize) {
        self.snapshots.iter().map(|s| s.tiles_filled()).fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    }

    /// Seconds spent so far computing the snapshots' distances on demand (on any thread):
    /// with the time [`Self::compute`] took, what this fire has cost.
    pub fn fill_seconds(&self) -> f64 {
        self.fill_clock.seconds()
    }

    /// Head/back/flank reference, when the fire was simulated from an ignition.
    pub fn reference(&self) -> Option<Reference> {
        self.reference
    }

    /// Snapshot pair and weight of the later one for time `t` (clamped to the stored span).
    #[inline]
    fn bracket(&self, t_s: f64) -> (usize, usize, f64) {
        let ts = &self.times_s;
        if ts.len() == 1 || t_s <= ts[0] {
            return (0, 0, 0.0);
        }
        let last = ts.len() - 1;
        if t_s >= ts[last] {
            return (last, last, 0.0);
        }
        let k = ts.partition_point(|&x| x <= t_s) - 1;
        (k, k + 1, (t_s - ts[k]) / (ts[k + 1] - ts[k]))
    }

    /// Front length at time `t`, metres, interpolated between snapshots.
    pub fn perimeter_at(&self, t_s: f64) -> f64 {
        self.interpolate(&self.perimeter_m, t_s)
    }

    /// A per-snapshot quantity (one value per entry of [`Self::times_s`]) at time `t`, linear
    /// between snapshots as every other quantity of the history.
    pub fn interpolate(&self, per_snapshot: &[f64], t_s: f64) -> f64 {
        assert_eq!(per_snapshot.len(), self.times_s.len(), "one value per snapshot");
        let (a, b, w) = self.bracket(t_s);
        (1.0 - w) * per_snapshot[a] + w * per_snapshot[b]
    }

    /// The burned area's centroid at time `t`, metres, linear between snapshots (the grid's
    /// centre at a snapshot with nothing burned): what the `angular` neighbour rule and the
    /// spacing measured around the fire order UAVs by.
    pub fn centroid_at(&self, t_s: f64) -> (f64, f64) {
        let (x, y) = self.centroids_m.get_or_init(|| {
            let g = self.grid;
            let middle = (g.x0_m + 0.5 * g.width_m(), g.y0_m + 0.5 * g.height_m());
            self.burned_centroids().into_iter().map(|c| c.unwrap_or(middle)).unzip()
        });
        (self.interpolate(x, t_s), self.interpolate(y, t_s))
    }

    /// Where along the front the point nearest `(x, y)` lies at time `t`, as a share of the
    /// front's length counter-clockwise from a point of its own, in `[0, 1)`: what the `along`
    /// neighbour rule orders UAVs by and measures their gaps in. The front is the longest loop
    /// of the snapshot nearest `t` (a share's origin moves between snapshots; differences of
    /// shares at one time do not). `None` when that snapshot has no front.
    pub fn front_share_at(&self, x_m: f64, y_m: f64, t_s: f64) -> Option<f64> {
        let loops = self.loops.get_or_init(|| {
            (0..self.times_s.len())
                .map(|k| {
                    let lines = self.front(k);
                    let longest =
                        lines.iter().max_by(|a, b| polyline_length(a).total_cmp(&polyline_length(b)))?;
                    FrontLoop::new(longest)
                })
                .collect()
        });
        let (a, b, w) = self.bracket(t_s);
        loops[if w < 0.5 { a } else { b }].as_ref().map(|l| l.fraction_at(x_m, y_m))
    }

    /// For every snapshot, the centroid of the burned area (the mean position of the nodes
    /// where `Phi < 0`), metres: the centre UAVs are ordered around under the `angular`
    /// neighbour rule. `None` for a snapshot with nothing burned.
    pub fn burned_centroids(&self) -> Vec<Option<(f64, f64)>> {
        let g = self.grid;
        self.snapshots
            .iter()
            .map(|snapshot| {
                let (mut sx, mut sy, mut count) = (0.0, 0.0, 0usize);
                for j in 0..g.ny {
                    for i in 0..g.nx {
                        if snapshot.burned(g.index(i, j)) {
                            sx += i as f64;
                            sy += j as f64;
                            count += 1;
                        }
                    }
                }
                (count > 0).then(|| {
                    let c = count as f64;
                    (g.x0_m + sx / c * g.cell_m, g.y0_m + sy / c * g.cell_m)
                })
            })
            .collect()
    }

    /// For every snapshot, the mean distance between consecutive points of `n` points spread
    /// evenly by arc length along the front (its longest polyline, closed), averaged over
    /// where the first point sits: the spacing `n` UAVs evenly spread on this front have.
    /// On a circle it is `2 R sin(π/n)`; on an elongated front it is shorter. `None` for a
    /// snapshot without a front.
    pub fn equal_arc_chords_m(&self, n: usize) -> Vec<Option<f64>> {
        (0..self.times_s.len())
            .map(|k| {
                let lines = self.front(k);
                let longest =
                    lines.iter().max_by(|a, b| polyline_length(a).total_cmp(&polyline_length(b)))?;
                mean_equal_arc_chord(longest, n)
            })
            .collect()
    }

    /// `Phi`, `grad Phi` and `T` at `(x, y)` and time `t`: bilinear in space (the gradient from
    /// central differences at the cell's corners), linear in time. Points outside the grid
    /// are clamped onto it.
    #[inline]
    pub fn sample(&self, x_m: f64, y_m: f64, t_s: f64) -> FireSample {
        let (a, b, w) = self.bracket(t_s);
        let (pa, gxa, gya) = self.sample_snapshot(a, x_m, y_m);
        let (phi_m, gx, gy) = if w > 0.0 {
            let (pb, gxb, gyb) = self.sample_snapshot(b, x_m, y_m);
            (pa + w * (pb - pa), gxa + w * (gxb - gxa), gya + w * (gyb - gya))
        } else {
            (pa, gxa, gya)
        };
        let norm = gx.hypot(gy);
        let tangent = if norm > 1e-9 { (-gy / norm, gx / norm) } else { (0.0, 0.0) };
        FireSample { phi_m, grad: (gx, gy), tangent }
    }

    #[inline]
    fn sample_snapshot(&self, k: usize, x_m: f64, y_m: f64) -> (f64, f64, f64) {
        let g = &self.grid;
        let (i, j, fx, fy) = g.locate(x_m, y_m);
        // The cell's tile holds its corners' stencils too.
        let (f, i0, j0, w) = self.snapshots[k].tile_of_cell(g, i, j, &self.fill_clock);
        let at = |i: usize, j: usize| f[(j - j0) * w + (i - i0)] as f64;
        let inv2h = 0.5 / g.cell_m;
        // Value and central-difference gradient at node (i, j), one-sided at the edges.
        let node = |i: usize, j: usize| {
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(g.nx - 1));
            let (jd, ju) = (j.saturating_sub(1), (j + 1).min(g.ny - 1));
            let sx = 2.0 / (ir - il) as f64;
            let sy = 2.0 / (ju - jd) as f64;
            (at(i, j), (at(ir, j) - at(il, j)) * inv2h * sx, (at(i, ju) - at(i, jd)) * inv2h * sy)
        };
        let c = [node(i, j), node(i + 1, j), node(i, j + 1), node(i + 1, j + 1)];
        let w = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
        let mut out = (0.0, 0.0, 0.0);
        for (v, w) in c.iter().zip(w) {
            out.0 += w * v.0;
            out.1 += w * v.1;
            out.2 += w * v.2;
        }
        out
    }

    /// Statistics of snapshot `k`.
    pub fn stats(&self, k: usize) -> FireStats {
        let phi = self.contour_values(k);
        let g = &self.grid;
        let (mut head_m, mut back_m, mut flank_m) = (None, None, None);
        if let Some(r) = self.reference {
            let (wx, wy) = r.wind_dir;
            head_m = ray_to_front(g, &phi, r.centre, (wx, wy));
            back_m = ray_to_front(g, &phi, r.centre, (-wx, -wy));
            let segs = contour::segments(g, &phi);
            if !segs.is_empty() {
                let (mut left, mut right) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
                for (_, s) in &segs {
                    for (x, y) in [(s[0], s[1]), (s[2], s[3])] {
                        let across = -(x - r.centre.0) * wy + (y - r.centre.1) * wx;
                        left = left.max(across);
                        right = right.max(-across);
                    }
                }
                flank_m = Some(0.5 * (left + right));
            }
        }
        FireStats {
            t_s: self.times_s[k],
            burned_area_m2: contour::negative_area(g, &phi),
            perimeter_m: self.perimeter_m[k],
            head_m,
            back_m,
            flank_m,
        }
    }

    /// The front at snapshot `k` as polylines, metres.
    pub fn front(&self, k: usize) -> Vec<Vec<(f64, f64)>> {
        contour::polylines(&self.grid, &self.contour_values(k))
    }
}

/// Length of a polyline, closed: the last point is joined to the first.
fn polyline_length(line: &[(f64, f64)]) -> f64 {
    let n = line.len();
    (0..n)
        .map(|m| {
            let (p, q) = (line[m], line[(m + 1) % n]);
            (q.0 - p.0).hypot(q.1 - p.1)
        })
        .sum()
}

/// See [`FireHistory::equal_arc_chords_m`]; the first point's place is sampled at 64 evenly
/// spaced offsets within one arc of `perimeter / n`.
fn mean_equal_arc_chord(line: &[(f64, f64)], n: usize) -> Option<f64> {
    const PHASES: usize = 64;
    let m = line.len();
    if n < 2 || m < 2 {
        return None;
    }
    // Cumulative arc length at each vertex, closing segment last.
    let mut arc = Vec::with_capacity(m + 1);
    arc.push(0.0);
    for k in 0..m {
        let (p, q) = (line[k], line[(k + 1) % m]);
        arc.push(arc[k] + (q.0 - p.0).hypot(q.1 - p.1));
    }
    let perimeter = arc[m];
    if perimeter <= 0.0 || perimeter.is_nan() {
        return None;
    }
    let at = |s: f64| {
        let s = s.rem_euclid(perimeter);
        let seg = (arc.partition_point(|&a| a <= s) - 1).min(m - 1);
        let (p, q) = (line[seg], line[(seg + 1) % m]);
        let len = arc[seg + 1] - arc[seg];
        let w = if len > 0.0 { (s - arc[seg]) / len } else { 0.0 };
        (p.0 + w * (q.0 - p.0), p.1 + w * (q.1 - p.1))
    };
    let step = perimeter / n as f64;
    let mut total = 0.0;
    for phase in 0..PHASES {
        let start = phase as f64 / PHASES as f64 * step;
        let points: Vec<(f64, f64)> = (0..n).map(|k| at(start + k as f64 * step)).collect();
        for k in 0..n {
            let (p, q) = (points[k], points[(k + 1) % n]);
            total += (q.0 - p.0).hypot(q.1 - p.1);
        }
    }
    Some(total / (PHASES * n) as f64)
}

/// `Phi` at t = 0: the distance to the union of the ignition disks.
pub fn initial_phi(grid: &Grid, ignitions: &[crate::config::Ignition]) -> Vec<f64> {
    (0..grid.len())
        .map(|k| {
            let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
            ignitions
                .iter()
                .map(|ig| (x - ig.x_m).hypot(y - ig.y_m) - ig.radius_m)
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Distance from `from` along `dir` to the first point where bilinear `Phi` turns >= 0;
/// `None` if `from` is not burned or the ray leaves the grid first.
fn ray_to_front(grid: &Grid, phi: &[f64], from: (f64, f64), dir: (f64, f64)) -> Option<f64> {
    let at = |s: f64| grid.bilinear(phi, from.0 + s * dir.0, from.1 + s * dir.1);
    if at(0.0) >= 0.0 {
        return None;
    }
    let step = 0.5 * grid.cell_m;
    let (mut lo, mut hi) = (0.0, step);
    while at(hi) < 0.0 {
        lo = hi;
        hi += step;
        if !grid.contains(from.0 + hi * dir.0, from.1 + hi * dir.1) {
            return None;
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if at(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse(a: f64, b: f64, vertices: usize) -> Vec<(f64, f64)> {
        (0..vertices)
            .map(|k| {
                let t = k as f64 / vertices as f64 * std::f64::consts::TAU;
                (a * t.cos(), b * t.sin())
            })
            .collect()
    }

    #[test]
    fn a_history_read_back_from_its_bytes_answers_to_the_bit_and_bad_bytes_are_refused() {
        let cfg: crate::FireConfig = toml::from_str(
            r#"
            nx = 90
            ny = 80
            cell_m = 10.0
            spread = { model = "elliptical", head_mps = 1.2, midflame_wind_mps = 6.0, wind_deg = 30.0 }
            "#,
        )
        .unwrap();
        let model = cfg.validate(std::path::Path::new(".")).unwrap();
        let history = FireHistory::compute(&model, &[0.0, 60.0, 120.0], &mut |_| {});
        // A read before writing fills a tile; the bytes do not hold it.
        history.sample(300.0, 200.0, 90.0);
        let bytes = history.to_bytes();
        let back = FireHistory::from_bytes(&bytes).expect("its own bytes");
        assert_eq!(back.tiles_filled().0, 0);
        for k in 0..3 {
            assert_eq!(back.snapshot(k), history.snapshot(k));
            assert_eq!(back.stats(k), history.stats(k));
            assert_eq!(back.front(k), history.front(k));
        }
        assert_eq!(back.times_s(), history.times_s());
        assert_eq!(back.reference(), history.reference());
        assert_eq!(back.sample(512.3, 401.7, 77.0), history.sample(512.3, 401.7, 77.0));
        assert_eq!(back.to_bytes(), bytes);
        // Cut short, grown, or of another format: refused, never a wrong history.
        assert!(FireHistory::from_bytes(&bytes[..bytes.len() - 1]).is_none());
        assert!(FireHistory::from_bytes(&[&bytes[..], &[0]].concat()).is_none());
        assert!(FireHistory::from_bytes(&[b"FSFIRE00", &bytes[8..]].concat()).is_none());
        assert!(FireHistory::from_bytes(&[]).is_none());
    }

    #[test]
    fn equal_arc_chords_on_a_circle_are_the_coverage_chord() {
        let r = 400.0;
        let circle = ellipse(r, r, 2000);
        for n in [2, 3, 5, 20] {
            let chord = mean_equal_arc_chord(&circle, n).unwrap();
            let exact = 2.0 * r * (std::f64::consts::PI / n as f64).sin();
            assert!((chord / exact - 1.0).abs() < 1e-4, "n = {n}: {chord} vs {exact}");
        }
        assert_eq!(mean_equal_arc_chord(&circle, 1), None);
    }

    #[test]
    fn equal_arc_chords_on_an_elongated_front_are_shorter_than_the_coverage_chord() {
        let flat = ellipse(900.0, 250.0, 4000);
        let perimeter = polyline_length(&flat);
        for n in [3, 5] {
            let coverage = perimeter / std::f64::consts::PI * (std::f64::consts::PI / n as f64).sin();
            let chord = mean_equal_arc_chord(&flat, n).unwrap();
            // Each chord is shorter than its arc, perimeter / n, and here shorter than the
            // circle's chord too: the ones across the ellipse's ends cut its corners.
            assert!(chord < coverage && chord > 0.5 * coverage, "n = {n}: {chord} vs coverage {coverage}");
        }
        // Where the first point sits does not matter on a circle; a repeated closing vertex
        // (closed polylines end where they start) changes nothing.
        let mut closed = ellipse(300.0, 300.0, 500);
        let plain = mean_equal_arc_chord(&closed, 4).unwrap();
        closed.push(closed[0]);
        assert!((mean_equal_arc_chord(&closed, 4).unwrap() - plain).abs() < 1e-9);
    }
}
