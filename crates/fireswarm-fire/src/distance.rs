//! Re-distancing: turn any function whose zero contour is the front into the signed distance
//! to that contour, over the whole grid.
//!
//! The contour is taken as marching-squares segments (so the front does not move by more
//! than the interpolation error), exact point-to-segment distances are seeded at the corners
//! of the cells that hold a segment, and the index of the nearest segment is propagated over
//! the grid by two raster sweeps (the vector distance transform of Danielsson, 1980, with
//! segments in place of pixels). Every node ends with the exact distance to the segment it
//! holds; that segment is the nearest one except in rare, far-from-front configurations,
//! where the error is a fraction of a cell.

use crate::{
    contour::{self, NodeBox},
    grid::Grid,
};

#[inline]
pub(crate) fn point_segment_distance_sq(px: f64, py: f64, s: &contour::Segment) -> f64 {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let len_sq = dx * dx + dy * dy;
    let t = if len_sq > 0.0 { (((px - s[0]) * dx + (py - s[1]) * dy) / len_sq).clamp(0.0, 1.0) } else { 0.0 };
    let (ex, ey) = (s[0] + t * dx - px, s[1] + t * dy - py);
    ex * ex + ey * ey
}

/// Replaces `phi` by the signed distance to its own zero contour, keeping its sign.
///
/// Nodes with `|phi| < keep_m` keep their values: the solver keeps its narrow band (see
/// [`crate::levelset`]), an imported raster keeps none (`keep_m = 0`). Where there is no
/// front at all, every node gets `±far_m` with its sign.
pub fn redistance(grid: &Grid, phi: &mut [f64], far_m: f64, keep_m: f64) {
    redistance_within(grid, phi, far_m, keep_m, None)
}

/// [`redistance`] limited to the box around the front widened by `reach_m` on every side
/// (`None`: the whole grid); the nodes outside it get `±far_m`. Only the box is swept, so a
/// small fire on a large grid costs what it would on a small one. A node nearer the front
/// than `reach_m` less a few cells gets what [`redistance`] gives it (the sweeps carry each
/// node's nearest segment from its neighbours, and for such a node those lie between it and
/// the front, inside the box).
pub fn redistance_within(grid: &Grid, phi: &mut [f64], far_m: f64, keep_m: f64, reach_m: Option<f64>) {
    Redistancer::default().run(grid, phi, far_m, keep_m, reach_m, None);
}

/// [`redistance_within`] with its two grid-sized scratch arrays kept between calls: the
/// solver re-distances every few steps, and fresh arrays cost a fill of the whole grid (and
/// its page faults) each time, however small the fire. Only the box a call swept is reset
/// after it, so a call costs what its box costs.
#[derive(Debug, Clone, Default)]
pub(crate) struct Redistancer {
    nearest: Vec<u32>,
    dist_sq: Vec<f64>,
}

impl Redistancer {
    /// What [`redistance_within`] does, to the bit. Returns the swept box of nodes, `(columns,
    /// rows)`, or `None` where there was no front (and nothing was swept): every node outside
    /// the box is now `±far_m` or was kept.
    ///
    /// `since`: the box the previous call returned, when `phi` has changed only inside it
    /// since (the solver's band). Then neither the front's search nor the pass that sets the
    /// far nodes covers the whole grid, only that box and the new one: every crossing still
    /// lies in the old box, and everything outside both is `±far_m` already.
    pub(crate) fn run(
        &mut self,
        grid: &Grid,
        phi: &mut [f64],
        far_m: f64,
        keep_m: f64,
        reach_m: Option<f64>,
        since: Option<NodeBox>,
    ) -> Option<NodeBox> {
        let segs = match &since {
            Some(old) => contour::segments_within(grid, phi, old.clone()),
            None => contour::segments(grid, phi),
        };
        let n = grid.len();
        if self.nearest.len() != n {
            self.nearest = vec![u32::MAX; n];
            self.dist_sq = vec![f64::INFINITY; n];
        }
        let (nearest, dist_sq) = (&mut self.nearest[..], &mut self.dist_sq[..]);
        let nx = grid.nx;
        // The swept box, in node indices [i0, i1) x [j0, j1); without a front, no box.
        let (mut i0, mut i1, mut j0, mut j1) = (0isize, grid.nx as isize, 0isize, grid.ny as isize);
        if segs.is_empty() {
            (i1, j1) = (0, 0);
        } else if let Some(reach) = reach_m {
            let pad = (reach / grid.cell_m).ceil() as isize + 1;
            let (mut lo_i, mut hi_i, mut lo_j, mut hi_j) = (isize::MAX, isize::MIN, isize::MAX, isize::MIN);
            for (cell, _) in &segs {
                let (i, j) = ((cell % nx) as isize, (cell / nx) as isize);
                (lo_i, hi_i, lo_j, hi_j) = (lo_i.min(i), hi_i.max(i + 1), lo_j.min(j), hi_j.max(j + 1));
            }
            i0 = (lo_i - pad).max(0);
            i1 = (hi_i + pad + 1).min(grid.nx as isize);
            j0 = (lo_j - pad).max(0);
            j1 = (hi_j + pad + 1).min(grid.ny as isize);
        }

        let offer = |k: usize, s: u32, nearest: &mut [u32], dist_sq: &mut [f64]| {
            let (x, y) = grid.node_xy(k % nx, k / nx);
            let d = point_segment_distance_sq(x, y, &segs[s as usize].1);
            if d < dist_sq[k] {
                dist_sq[k] = d;
                nearest[k] = s;
            }
        };
        // Every seeded node lies in the box: the box holds every segment's cell and more.
        for (s, (cell, _)) in segs.iter().enumerate() {
            for k in [*cell, cell + 1, cell + nx, cell + nx + 1] {
                offer(k, s as u32, nearest, dist_sq);
            }
        }

        let nxi = grid.nx as isize;
        let visit = |i: isize, j: isize, from: &[(isize, isize)], nearest: &mut [u32], d: &mut [f64]| {
            let k = (j * nxi + i) as usize;
            for &(di, dj) in from {
                let (a, b) = (i + di, j + dj);
                if a < i0 || b < j0 || a >= i1 || b >= j1 {
                    continue;
                }
                let s = nearest[(b * nxi + a) as usize];
                if s != u32::MAX && s != nearest[k] {
                    offer(k, s, nearest, d);
                }
            }
        };
        const DOWN: [(isize, isize); 4] = [(-1, 0), (-1, -1), (0, -1), (1, -1)];
        const UP: [(isize, isize); 4] = [(1, 0), (1, 1), (0, 1), (-1, 1)];
        for j in j0..j1 {
            for i in i0..i1 {
                visit(i, j, &DOWN, nearest, dist_sq);
            }
            for i in (i0..i1).rev() {
                visit(i, j, &[(1, 0)], nearest, dist_sq);
            }
        }
        for j in (j0..j1).rev() {
            for i in (i0..i1).rev() {
                visit(i, j, &UP, nearest, dist_sq);
            }
            for i in i0..i1 {
                visit(i, j, &[(-1, 0)], nearest, dist_sq);
            }
        }

        // Written as selects, not an early return, so that the passes over whole rows
        // outside the box (most of a large grid) vectorise.
        let set = |p: &mut f64, magnitude: f64| {
            let signed = if *p < 0.0 { -magnitude } else { magnitude };
            *p = if p.abs() < keep_m { *p } else { signed };
        };
        let (i0, i1, j0, j1) = (i0 as usize, i1 as usize, j0 as usize, j1 as usize);
        // The nodes that may need `±far_m`: the whole grid, or both boxes' union.
        let (cols, rows) = match since {
            Some((c, r)) if i0 < i1 && j0 < j1 => {
                (c.start.min(i0)..c.end.max(i1), r.start.min(j0)..r.end.max(j1))
            }
            Some(old) => old,
            None => (0..nx, 0..grid.ny),
        };
        for j in rows {
            let row = &mut phi[j * nx..(j + 1) * nx];
            if !(j0..j1).contains(&j) {
                row[cols.clone()].iter_mut().for_each(|p| set(p, far_m));
                continue;
            }
            row[cols.start..i0.max(cols.start)].iter_mut().for_each(|p| set(p, far_m));
            row[i1.min(cols.end)..cols.end].iter_mut().for_each(|p| set(p, far_m));
            let k0 = j * nx;
            for (i, p) in row.iter_mut().enumerate().take(i1).skip(i0) {
                let k = k0 + i;
                let d = dist_sq[k];
                set(p, if d.is_finite() { d.sqrt().min(far_m) } else { far_m });
                // Leave the scratch arrays as new for the next call.
                dist_sq[k] = f64::INFINITY;
                nearest[k] = u32::MAX;
            }
        }
        (!segs.is_empty()).then_some((i0..i1, j0..j1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_distorted_circle_becomes_its_distance_function() {
        let g = Grid { nx: 121, ny: 101, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let (cx, cy, r) = (301.0, 248.0, 120.0);
        // Same zero set as the circle's distance, but three times as steep and curved.
        let mut phi: Vec<f64> = (0..g.len())
            .map(|k| {
                let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                let d = (x - cx).hypot(y - cy) - r;
                3.0 * d + d * d / 100.0
            })
            .collect();
        redistance(&g, &mut phi, 1e4, 0.0);
        let (mut near, mut worst): (f64, f64) = (0.0, 0.0);
        for (k, p) in phi.iter().enumerate() {
            let (x, y) = g.node_xy(k % g.nx, k / g.nx);
            let exact = (x - cx).hypot(y - cy) - r;
            if exact.abs() < 10.0 {
                near = near.max((p - exact).abs());
            }
            worst = worst.max((p - exact).abs());
        }
        // Near the front the error is that of the chords and of linear crossings on this
        // curved function (a few cm); farther away the sweeps may keep a segment that is
        // not quite the nearest, which costs a few percent of a cell.
        assert!(near < 0.06, "error within two cells of the front {near} m");
        assert!(worst < 0.25, "worst error {worst} m");
    }

    #[test]
    fn a_limited_sweep_gives_the_full_one_near_the_front_and_far_outside_its_box() {
        let g = Grid { nx: 200, ny: 160, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        // An off-centre, stretched fire: its box leaves most of the grid outside.
        let phi0: Vec<f64> = (0..g.len())
            .map(|k| {
                let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                ((x - 300.0) / 1.8).hypot(y - 250.0) - 60.0
            })
            .collect();
        let (far, reach) = (1e4, 100.0);
        let mut full = phi0.clone();
        redistance(&g, &mut full, far, 0.0);
        let mut limited = phi0.clone();
        redistance_within(&g, &mut limited, far, 0.0, Some(reach));
        let mut outside = 0;
        for k in 0..g.len() {
            if full[k].abs() < reach - 3.0 * g.cell_m {
                assert_eq!(limited[k].to_bits(), full[k].to_bits(), "node {k}");
            } else if limited[k].abs() == far {
                assert_eq!(limited[k].signum(), phi0[k].signum());
                outside += 1;
            }
        }
        assert!(outside > g.len() / 2, "most of the grid is outside the box: {outside}");
        let mut whole = phi0.clone();
        redistance_within(&g, &mut whole, far, 0.0, None);
        assert!(whole.iter().zip(&full).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn a_pass_that_knows_the_last_box_equals_a_fresh_one_over_the_whole_grid() {
        let g = Grid { nx: 220, ny: 180, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let circle = |r: f64| -> Vec<f64> {
            (0..g.len())
                .map(|k| {
                    let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                    ((x - 400.0) / 1.4).hypot(y - 420.0) - r
                })
                .collect()
        };
        let (far, keep, reach) = (1e4, 40.0, 80.0);
        let mut phi = circle(70.0);
        let mut kept = Redistancer::default();
        let first = kept.run(&g, &mut phi, far, 0.0, Some(reach), None).expect("a front");
        // What the solver does between two passes: the band (inside the box) moves outward.
        let (cols, rows) = first.clone();
        let grown = circle(85.0);
        for j in rows {
            for i in cols.clone() {
                let k = j * g.nx + i;
                if phi[k].abs() < keep {
                    phi[k] = grown[k];
                }
            }
        }
        let mut fresh = phi.clone();
        let fresh_box = Redistancer::default().run(&g, &mut fresh, far, keep, Some(reach), None);
        let second = kept.run(&g, &mut phi, far, keep, Some(reach), Some(first));
        assert_eq!(second, fresh_box);
        assert!(phi.iter().zip(&fresh).all(|(a, b)| a.to_bits() == b.to_bits()));
        // And the scratch arrays were left as new: a third pass from scratch agrees too.
        let mut again = fresh.clone();
        kept.run(&g, &mut again, far, keep, Some(reach), None);
        let mut reference = fresh.clone();
        Redistancer::default().run(&g, &mut reference, far, keep, Some(reach), None);
        assert!(again.iter().zip(&reference).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn without_a_front_every_node_is_far() {
        let g = Grid { nx: 10, ny: 10, cell_m: 1.0, x0_m: 0.0, y0_m: 0.0 };
        let mut phi = vec![-3.0; g.len()];
        redistance(&g, &mut phi, 99.0, 0.0);
        assert!(phi.iter().all(|&p| p == -99.0));
    }
}
