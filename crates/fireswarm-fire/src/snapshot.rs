//! One stored snapshot of `Phi`: the front and every node's sign fixed when it is stored, each
//! other node's distance to the front computed the first time a read needs its tile.
//!
//! Why on demand: a drawn fire stores 61 snapshots and an episode's UAVs read a few hundred
//! metres of each, near the front. Re-distancing every snapshot over the whole grid was 60 %
//! of a drawn fire's cost (issue 41); a tile of 8 × 8 cells costs tens of microseconds when
//! first read and nothing after. Everything that needs only the front or the signs (contours,
//! perimeter, burned area, centroids, head and back) reads the fixed values and never fills a
//! tile.
//!
//! A node's value is a pure function of the snapshot, so the order in which tiles are filled
//! (which episode, which thread) changes no bit:
//! - within `keep_m` of the front (the solver's narrow band near it) and at every corner of a
//!   cell the front crosses, the value fixed at store time: the solver's own within `keep_m`,
//!   the distance elsewhere;
//! - anywhere else, the exact distance to the nearest segment of the front, signed by the
//!   solver's sign, at most `far_m`. The whole-grid sweep ([`crate::distance::redistance`])
//!   gives the same to the bit wherever its sweeps found the nearest segment, and more
//!   elsewhere (by a fraction of a cell, rarely, far from the front).

use std::{
    sync::{
        atomic::{AtomicU64, Ordering},
        OnceLock,
    },
    time::Instant,
};

use crate::{
    contour::{self, Segment},
    distance::{point_segment_distance_sq, redistance},
    grid::Grid,
};

/// Cells per side of a tile.
const TILE: usize = 8;

/// A tile's node values: the nodes of its cells and of their central-difference stencils
/// (one node before, two after), so that a sample anywhere in its cells reads one tile.
type Tile = Box<[f32]>;

/// See the module docs.
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    /// One bit per node: `Phi < 0` (burned).
    burned: Vec<u64>,
    /// Values fixed at store time, sorted by node: the kept band and the crossing cells' corners.
    fixed: Vec<(u32, f32)>,
    /// The front's marching-squares segments, which the other nodes' distances are measured to.
    front: Vec<Segment>,
    far_m: f64,
    tiles_x: usize,
    tiles: Vec<OnceLock<Tile>>,
}

/// Time spent filling tiles, nanoseconds: a fire's cost is the solver's and this, wherever
/// and whenever a read spends it.
#[derive(Debug, Default)]
pub(crate) struct FillClock(AtomicU64);

impl Clone for FillClock {
    fn clone(&self) -> Self {
        Self(AtomicU64::new(self.0.load(Ordering::Relaxed)))
    }
}

impl FillClock {
    /// Seconds spent so far.
    pub(crate) fn seconds(&self) -> f64 {
        self.0.load(Ordering::Relaxed) as f64 * 1e-9
    }
}

/// How a fire history stores its snapshots: the distances away from the front computed
/// per tile when first read, or all of them up front.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Redistancing {
    /// Each tile's distances computed when first read (the default).
    OnDemand,
    /// Every node re-distanced at store time by the whole-grid sweep: what every snapshot
    /// cost before tiles were filled on demand; the reference the tests compare against.
    WholeGrid,
}

impl Snapshot {
    /// The snapshot of the solver's `phi`, and the front's length (metres) as
    /// [`contour::contour_length`] of the re-distanced values gives it.
    pub(crate) fn store(grid: &Grid, phi: &[f64], keep_m: f64, far_m: f64, how: Redistancing) -> (Self, f64) {
        let front: Vec<(usize, Segment)> = contour::segments(grid, phi);
        let mut burned = vec![0u64; grid.len().div_ceil(64)];
        let mut fixed: Vec<(u32, f32)> = Vec::new();
        for (k, &p) in phi.iter().enumerate() {
            if p < 0.0 {
                burned[k / 64] |= 1 << (k % 64);
            }
        }
        let tiles_x = (grid.nx - 1).div_ceil(TILE);
        let tiles_y = (grid.ny - 1).div_ceil(TILE);
        let mut snapshot = Self {
            burned,
            fixed: Vec::new(),
            front: front.iter().map(|(_, s)| *s).collect(),
            far_m,
            tiles_x,
            tiles: (0..tiles_x * tiles_y).map(|_| OnceLock::new()).collect(),
        };
        let corners = |cell: usize| [cell, cell + 1, cell + grid.nx, cell + grid.nx + 1];
        let perimeter = match how {
            Redistancing::OnDemand => {
                // The kept band, then the crossing cells' corners outside it (rarely any: the
                // solver's values are a distance near the front).
                fixed.extend(
                    phi.iter()
                        .enumerate()
                        .filter(|(_, p)| p.abs() < keep_m)
                        .map(|(k, &p)| (k as u32, p as f32)),
                );
                let mut outside: Vec<usize> = front
                    .iter()
                    .flat_map(|&(cell, _)| corners(cell))
                    .filter(|&k| phi[k].abs() >= keep_m)
                    .collect();
                outside.sort_unstable();
                outside.dedup();
                // Every segment, with no bound to stop the scan (rarely more than a few nodes).
                let every: Vec<(f64, Segment)> = snapshot.front.iter().map(|s| (0.0, *s)).collect();
                let outside: Vec<(usize, f64)> = outside
                    .into_iter()
                    .map(|k| (k, snapshot.distance(grid, k % grid.nx, k / grid.nx, (0.0, 0.0), &every)))
                    .collect();
                fixed.extend(outside.iter().map(|&(k, d)| (k as u32, d as f32)));
                fixed.sort_unstable_by_key(|e| e.0);
                snapshot.fixed = fixed;
                if outside.is_empty() {
                    // The re-distanced values' contour is the solver's: the same segments in
                    // the same order.
                    front.iter().map(|(_, s)| (s[2] - s[0]).hypot(s[3] - s[1])).sum()
                } else {
                    // Measured on the values in full precision, as the length always was.
                    let mut raw: Vec<f64> = phi
                        .iter()
                        .map(|&p| {
                            if p.abs() < keep_m {
                                p
                            } else if p < 0.0 {
                                -far_m
                            } else {
                                far_m
                            }
                        })
                        .collect();
                    for (k, d) in outside {
                        raw[k] = d;
                    }
                    contour::contour_length(grid, &raw)
                }
            }
            Redistancing::WholeGrid => {
                let mut swept = phi.to_vec();
                redistance(grid, &mut swept, far_m, keep_m);
                let mut fixed: Vec<(u32, f32)> = phi
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.abs() < keep_m)
                    .map(|(k, _)| k as u32)
                    .chain(front.iter().flat_map(|&(cell, _)| corners(cell)).map(|k| k as u32))
                    .map(|k| (k, swept[k as usize] as f32))
                    .collect();
                fixed.sort_unstable_by_key(|e| e.0);
                fixed.dedup_by_key(|e| e.0);
                snapshot.fixed = fixed;
                let swept_ref = &swept;
                for t in 0..snapshot.tiles.len() {
                    let (cols, rows) = snapshot.tile_nodes(grid, t % tiles_x, t / tiles_x);
                    let tile: Tile = rows
                        .flat_map(|j| cols.clone().map(move |i| swept_ref[j * grid.nx + i] as f32))
                        .collect();
                    snapshot.tiles[t].set(tile).expect("a new tile");
                }
                contour::contour_length(grid, &swept)
            }
        };
        (snapshot, perimeter)
    }

    /// The nodes of tile `(ti, tj)`: `(columns, rows)`.
    fn tile_nodes(
        &self,
        grid: &Grid,
        ti: usize,
        tj: usize,
    ) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let (i0, j0) = (ti * TILE, tj * TILE);
        (
            (i0.saturating_sub(1)..(i0 + TILE + 2).min(grid.nx)),
            (j0.saturating_sub(1)..(j0 + TILE + 2).min(grid.ny)),
        )
    }

    fn is_burned(&self, k: usize) -> bool {
        self.burned[k / 64] >> (k % 64) & 1 == 1
    }

    fn fixed_at(&self, k: usize) -> Option<f32> {
        self.fixed.binary_search_by_key(&(k as u32), |e| e.0).ok().map(|at| self.fixed[at].1)
    }

    /// The signed distance of node `(i, j)` to the nearest of `candidates`, at most `far_m`.
    /// The signed distance of node `(i, j)` to the nearest of `candidates`: segments with
    /// their distance to the tile's centre `centre`, nearest first. A segment `d` from the
    /// centre is at least `d - |node - centre|` from the node, so the scan stops once that
    /// bound passes the nearest so far: the same minimum as a scan of them all, to the bit.
    fn distance(
        &self,
        grid: &Grid,
        i: usize,
        j: usize,
        centre: (f64, f64),
        candidates: &[(f64, Segment)],
    ) -> f64 {
        let (x, y) = grid.node_xy(i, j);
        let off_centre = (x - centre.0).hypot(y - centre.1);
        let mut d_sq = f64::INFINITY;
        for (from_centre, s) in candidates {
            // A hair of slack for the rounding of the bound itself.
            let bound = from_centre - off_centre;
            if bound > 0.0 && bound * bound > d_sq * (1.0 + 1e-9) + 1e-9 {
                break;
            }
            d_sq = d_sq.min(point_segment_distance_sq(x, y, s));
        }
        let magnitude = if d_sq.is_finite() { d_sq.sqrt().min(self.far_m) } else { self.far_m };
        if self.is_burned(grid.index(i, j)) {
            -magnitude
        } else {
            magnitude
        }
    }

    /// Tile `(ti, tj)`'s values, their first column and row, and its width.
    #[inline]
    pub(crate) fn tile(
        &self,
        grid: &Grid,
        ti: usize,
        tj: usize,
        clock: &FillClock,
    ) -> (&[f32], usize, usize, usize) {
        let (cols, rows) = self.tile_nodes(grid, ti, tj);
        let values = self.tiles[tj * self.tiles_x + ti].get_or_init(|| {
            let started = Instant::now();
            let tile = self.fill(grid, &cols, &rows);
            clock.0.fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
            tile
        });
        (values, cols.start, rows.start, cols.len())
    }

    /// The tile cell `(i, j)` lies in (`i < nx - 1`, `j < ny - 1`).
    #[inline]
    pub(crate) fn tile_of_cell(
        &self,
        grid: &Grid,
        i: usize,
        j: usize,
        clock: &FillClock,
    ) -> (&[f32], usize, usize, usize) {
        self.tile(grid, i / TILE, j / TILE, clock)
    }

    fn fill(&self, grid: &Grid, cols: &std::ops::Range<usize>, rows: &std::ops::Range<usize>) -> Tile {
        // Every node of the box is nearer some segment than the box's centre's nearest plus
        // the half-diagonal `r`, so its nearest segment lies within `d_c + 2 r` of the centre.
        let (lo, hi) = (grid.node_xy(cols.start, rows.start), grid.node_xy(cols.end - 1, rows.end - 1));
        let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
        let r = 0.5 * (hi.0 - lo.0).hypot(hi.1 - lo.1);
        let from_centre: Vec<f64> =
            self.front.iter().map(|s| point_segment_distance_sq(cx, cy, s).sqrt()).collect();
        let d_c = from_centre.iter().copied().fold(f64::INFINITY, f64::min);
        // A hair of slack for rounding in the bound itself.
        let reach = d_c + 2.0 * r + 1e-6 * (1.0 + d_c);
        let mut candidates: Vec<(f64, Segment)> =
            self.front.iter().zip(&from_centre).filter(|(_, &d)| d <= reach).map(|(s, &d)| (d, *s)).collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows.clone()
            .flat_map(|j| cols.clone().map(move |i| (i, j)))
            .map(|(i, j)| match self.fixed_at(grid.index(i, j)) {
                Some(v) => v,
                None => self.distance(grid, i, j, (cx, cy), &candidates) as f32,
            })
            .collect()
    }

    /// The values every contour and sign reads: the fixed ones, `±far_m` elsewhere (the same
    /// segments, areas and signs as the full values).
    pub(crate) fn raw_f64(&self, grid: &Grid) -> Vec<f64> {
        let mut out: Vec<f64> =
            (0..grid.len()).map(|k| if self.is_burned(k) { -self.far_m } else { self.far_m }).collect();
        for &(k, v) in &self.fixed {
            out[k as usize] = v as f64;
        }
        out
    }

    /// Every node's value (fills every tile).
    pub(crate) fn values_f64(&self, grid: &Grid, clock: &FillClock) -> Vec<f64> {
        let mut out = vec![0.0; grid.len()];
        for tj in 0..self.tiles.len() / self.tiles_x {
            for ti in 0..self.tiles_x {
                let (values, i0, j0, w) = self.tile(grid, ti, tj, clock);
                for (n, &v) in values.iter().enumerate() {
                    out[(j0 + n / w) * grid.nx + i0 + n % w] = v as f64;
                }
            }
        }
        out
    }

    /// Appends the stored form (what [`Self::read`] reads; no tile, those are recomputed).
    pub(crate) fn write(&self, out: &mut Vec<u8>) {
        put_u64(out, self.burned.len() as u64);
        self.burned.iter().for_each(|w| put_u64(out, *w));
        put_u64(out, self.fixed.len() as u64);
        for &(k, v) in &self.fixed {
            out.extend_from_slice(&k.to_le_bytes());
            out.extend_from_slice(&v.to_le_bytes());
        }
        put_u64(out, self.front.len() as u64);
        self.front.iter().flatten().for_each(|v| put_u64(out, v.to_bits()));
    }

    /// A snapshot of `grid` written by [`Self::write`]; `None` if the bytes do not hold one.
    pub(crate) fn read(bytes: &mut Reader<'_>, grid: &Grid, far_m: f64) -> Option<Self> {
        let words = bytes.len(8)?;
        if words != grid.len().div_ceil(64) {
            return None;
        }
        let burned = (0..words).map(|_| bytes.u64()).collect::<Option<Vec<_>>>()?;
        let n_fixed = bytes.len(8)?;
        let fixed = (0..n_fixed)
            .map(|_| {
                let k = u32::from_le_bytes(bytes.take(4)?.try_into().ok()?);
                let v = f32::from_le_bytes(bytes.take(4)?.try_into().ok()?);
                ((k as usize) < grid.len() && v.is_finite()).then_some((k, v))
            })
            .collect::<Option<Vec<_>>>()?;
        if !fixed.windows(2).all(|w| w[0].0 < w[1].0) {
            return None;
        }
        let n_front = bytes.len(32)?;
        let front = (0..n_front)
            .map(|_| {
                let s = [bytes.f64()?, bytes.f64()?, bytes.f64()?, bytes.f64()?];
                s.iter().all(|v| v.is_finite()).then_some(s)
            })
            .collect::<Option<Vec<_>>>()?;
        let tiles_x = (grid.nx - 1).div_ceil(TILE);
        let tiles_y = (grid.ny - 1).div_ceil(TILE);
        Some(Self {
            burned,
            fixed,
            front,
            far_m,
            tiles_x,
            tiles: (0..tiles_x * tiles_y).map(|_| OnceLock::new()).collect(),
        })
    }

    /// Whether node `k` is burned (`Phi < 0`).
    pub(crate) fn burned(&self, k: usize) -> bool {
        self.is_burned(k)
    }

    /// How many tiles have been filled, of how many.
    pub(crate) fn tiles_filled(&self) -> (usize, usize) {
        (self.tiles.iter().filter(|t| t.get().is_some()).count(), self.tiles.len())
    }
}

pub(crate) fn put_u64(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Reads what [`Snapshot::write`] and the history's stored form put down, refusing short input.
pub(crate) struct Reader<'a>(pub(crate) &'a [u8]);

impl Reader<'_> {
    pub(crate) fn take(&mut self, n: usize) -> Option<&[u8]> {
        if self.0.len() < n {
            return None;
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(head)
    }

    pub(crate) fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }

    pub(crate) fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }

    /// A count of items of `size` bytes each that the rest of the input can hold.
    pub(crate) fn len(&mut self, size: usize) -> Option<usize> {
        let n = usize::try_from(self.u64()?).ok()?;
        (n.checked_mul(size)? <= self.0.len()).then_some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse_phi(g: &Grid) -> Vec<f64> {
        // Steep and curved: the same front as an ellipse's, not a distance away from it.
        (0..g.len())
            .map(|k| {
                let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                let d = ((x - 330.0) / 1.7).hypot(y - 260.0) - 90.0;
                2.0 * d + d * d / 150.0
            })
            .collect()
    }

    #[test]
    fn on_demand_values_are_the_swept_ones_and_a_read_fills_one_tile() {
        let g = Grid { nx: 141, ny: 113, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let phi = ellipse_phi(&g);
        let (far, keep) = (1e4, 0.0);
        let (lazy, p_lazy) = Snapshot::store(&g, &phi, keep, far, Redistancing::OnDemand);
        let (swept, p_swept) = Snapshot::store(&g, &phi, keep, far, Redistancing::WholeGrid);
        assert_eq!(lazy.tiles_filled().0, 0, "nothing is filled at store time");
        let clock = FillClock::default();
        let (values, ..) = lazy.tile_of_cell(&g, 40, 30, &clock);
        assert!(values.iter().all(|v| v.is_finite()));
        assert_eq!(lazy.tiles_filled().0, 1);
        // The sweep keeps a segment that is not quite the nearest here and there, never a
        // nearer one: the exact values are at most its, and within a fraction of a cell.
        let (a, b) = (lazy.values_f64(&g, &clock), swept.values_f64(&g, &clock));
        let mut same = 0;
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.signum(), y.signum());
            assert!(x.abs() <= y.abs() + 1e-4 && y.abs() - x.abs() < 0.2 * g.cell_m, "{x} vs {y}");
            same += usize::from(x.to_bits() == y.to_bits());
        }
        assert!(same > a.len() * 9 / 10, "most nodes to the bit: {same} of {}", a.len());
        // The contours are the same: the crossing cells' corners are fixed in both.
        assert!((p_lazy - p_swept).abs() < 1e-9 * p_swept, "{p_lazy} vs {p_swept}");
        assert_eq!(contour::segments(&g, &lazy.raw_f64(&g)), contour::segments(&g, &b));
    }

    #[test]
    fn a_tile_holds_the_nearest_of_every_segment_to_the_bit() {
        // Two fires, one far off the other: the far tiles' candidates are many, and the scan
        // that stops at the bound must still find the very nearest.
        let g = Grid { nx: 160, ny: 120, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let phi: Vec<f64> = ellipse_phi(&g)
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                p.min((x - 700.0).hypot(y - 480.0) - 40.0)
            })
            .collect();
        let far = 1e4;
        let (snapshot, _) = Snapshot::store(&g, &phi, 0.0, far, Redistancing::OnDemand);
        let values = snapshot.values_f64(&g, &FillClock::default());
        let mut checked = 0;
        for (k, &v) in values.iter().enumerate() {
            if snapshot.fixed_at(k).is_some() {
                continue;
            }
            let (x, y) = g.node_xy(k % g.nx, k / g.nx);
            let d_sq = snapshot
                .front
                .iter()
                .map(|s| point_segment_distance_sq(x, y, s))
                .fold(f64::INFINITY, f64::min);
            let exact = d_sq.sqrt().min(far) as f32;
            assert_eq!(v.abs() as f32, exact, "node {k}");
            checked += 1;
        }
        assert!(checked > g.len() / 2, "{checked}");
    }

    #[test]
    fn the_solver_band_is_kept_and_without_a_front_every_other_node_is_far() {
        let g = Grid { nx: 30, ny: 20, cell_m: 1.0, x0_m: 0.0, y0_m: 0.0 };
        let phi: Vec<f64> = (0..g.len()).map(|k| 0.5 + (k % 7) as f64).collect();
        let (s, perimeter) = Snapshot::store(&g, &phi, 3.0, 99.0, Redistancing::OnDemand);
        assert_eq!(perimeter, 0.0);
        for (k, v) in s.values_f64(&g, &FillClock::default()).into_iter().enumerate() {
            assert_eq!(v, if phi[k] < 3.0 { phi[k] as f32 as f64 } else { 99.0 }, "node {k}");
        }
    }
}
