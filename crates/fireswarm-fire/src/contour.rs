//! Marching squares on the node values of a [`Grid`]: the front `{f = 0}` as line segments,
//! joined into polylines for export, and the area and length it encloses.
//!
//! Values are read as bilinear inside each cell, crossings are found by linear interpolation
//! along cell edges, and saddle cells are resolved with the cell-centre average, so the
//! contour is the one a reader of the raster expects. `f < 0` is the inside (burned).

use std::collections::HashMap;

use crate::grid::Grid;

/// One piece of the front inside one cell: `[x1, y1, x2, y2]` in metres.
pub type Segment = [f64; 4];

/// Where a crossing lies: on the edge from node `(i, j)` toward `+x` (`horizontal`) or `+y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct EdgeId {
    i: u32,
    j: u32,
    horizontal: bool,
}

/// The cells that can hold a piece of the contour: those with a corner `< 0`, i.e. within
/// one cell of the box of the negative nodes, as `(i0..i1, j0..j1)` of cell corners; `None`
/// if no node is negative. Scanning only these visits the same crossing cells in the same
/// order as the whole grid: a small fire on a large grid costs what it would on a small one.
/// `within`: look for negative nodes in this box of nodes only (see [`segments_within`]).
fn cells_near_negatives(
    grid: &Grid,
    f: &[f64],
    within: Option<NodeBox>,
) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let nx = grid.nx;
    if nx < 2 || grid.ny < 2 {
        return None;
    }
    let (cols, rows) = within.unwrap_or((0..nx, 0..grid.ny));
    let row = |j: usize| &f[j * nx + cols.start..j * nx + cols.end];
    // In blocks of 16 with no early exit inside one, so that the scan vectorises.
    let negative_rows: Vec<usize> = rows
        .filter(|&j| row(j).chunks(16).any(|block| block.iter().fold(false, |neg, &x| neg | (x < 0.0))))
        .collect();
    let (&first, &last) = (negative_rows.first()?, negative_rows.last()?);
    let (mut lo, mut hi) = (nx, 0);
    for &j in &negative_rows {
        lo = lo.min(row(j).iter().position(|&x| x < 0.0).map_or(nx, |i| cols.start + i));
        hi = hi.max(row(j).iter().rposition(|&x| x < 0.0).map_or(0, |i| cols.start + i));
    }
    // A cell (i, j) has corners i..=i+1, j..=j+1.
    Some((lo.saturating_sub(1)..hi.min(nx - 2) + 1, first.saturating_sub(1)..last.min(grid.ny - 2) + 1))
}

/// A box of nodes, `(columns, rows)`.
pub(crate) type NodeBox = (std::ops::Range<usize>, std::ops::Range<usize>);

/// Calls `emit(cell_index, segment, edges)` for every piece of the zero contour of `f`.
fn march(grid: &Grid, f: &[f64], within: Option<NodeBox>, mut emit: impl FnMut(usize, Segment, [EdgeId; 2])) {
    let (nx, h) = (grid.nx, grid.cell_m);
    let Some((cols, rows)) = cells_near_negatives(grid, f, within) else { return };
    for j in rows {
        for i in cols.clone() {
            let k = grid.index(i, j);
            let v = [f[k], f[k + 1], f[k + nx + 1], f[k + nx]]; // 00, 10, 11, 01
            let neg = v.map(|x| x < 0.0);
            if neg.iter().all(|&b| b) || neg.iter().all(|&b| !b) {
                continue;
            }
            let (x0, y0) = grid.node_xy(i, j);
            // Edges in order bottom, right, top, left; each from corner `a` to corner `b`.
            const EDGES: [(usize, usize); 4] = [(0, 1), (1, 2), (3, 2), (0, 3)];
            let mut points = [(0.0, 0.0); 4];
            let mut ids = [EdgeId { i: 0, j: 0, horizontal: true }; 4];
            let mut has = [false; 4];
            for (e, &(a, b)) in EDGES.iter().enumerate() {
                if neg[a] == neg[b] {
                    continue;
                }
                let t = v[a] / (v[a] - v[b]);
                let corner = |c: usize| match c {
                    0 => (0.0, 0.0),
                    1 => (1.0, 0.0),
                    2 => (1.0, 1.0),
                    _ => (0.0, 1.0),
                };
                let (pa, pb) = (corner(a), corner(b));
                points[e] = (x0 + h * (pa.0 + t * (pb.0 - pa.0)), y0 + h * (pa.1 + t * (pb.1 - pa.1)));
                ids[e] = match e {
                    0 => EdgeId { i: i as u32, j: j as u32, horizontal: true },
                    1 => EdgeId { i: i as u32 + 1, j: j as u32, horizontal: false },
                    2 => EdgeId { i: i as u32, j: j as u32 + 1, horizontal: true },
                    _ => EdgeId { i: i as u32, j: j as u32, horizontal: false },
                };
                has[e] = true;
            }
            let seg =
                |a: usize, b: usize| ([points[a].0, points[a].1, points[b].0, points[b].1], [ids[a], ids[b]]);
            if has.iter().all(|&b| b) {
                // Saddle: the centre decides which corners are joined.
                let centre_neg = v.iter().sum::<f64>() < 0.0;
                let pairs = if centre_neg == neg[1] { [(3, 0), (1, 2)] } else { [(0, 1), (2, 3)] };
                for (a, b) in pairs {
                    let (s, e) = seg(a, b);
                    emit(k, s, e);
                }
            } else {
                let mut it = (0..4).filter(|&e| has[e]);
                let (a, b) = (it.next().unwrap(), it.next().unwrap());
                let (s, e) = seg(a, b);
                emit(k, s, e);
            }
        }
    }
}

/// Every segment of the zero contour of `f`, with the index of the cell (its lower-left node)
/// that holds it.
pub fn segments(grid: &Grid, f: &[f64]) -> Vec<(usize, Segment)> {
    let mut out = Vec::new();
    march(grid, f, None, |k, s, _| out.push((k, s)));
    out
}

/// [`segments`], looking only inside `within`, a box of nodes that holds every crossing cell
/// with its four corners: the same segments in the same order, without a pass over the
/// whole grid. The solver knows such a box: its front stays well inside the last
/// re-distancing's box between two passes.
pub(crate) fn segments_within(grid: &Grid, f: &[f64], within: NodeBox) -> Vec<(usize, Segment)> {
    let mut out = Vec::new();
    march(grid, f, Some(within), |k, s, _| out.push((k, s)));
    out
}

/// Length of the zero contour of `f`, metres.
pub fn contour_length(grid: &Grid, f: &[f64]) -> f64 {
    let mut total = 0.0;
    march(grid, f, None, |_, s, _| total += (s[2] - s[0]).hypot(s[3] - s[1]));
    total
}

/// Area of `{f < 0}`, m²: per cell, the polygon cut off by the marching-squares contour.
pub fn negative_area(grid: &Grid, f: &[f64]) -> f64 {
    let (nx, ny, h) = (grid.nx, grid.ny, grid.cell_m);
    let mut total = 0.0;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let k = grid.index(i, j);
            let v = [f[k], f[k + 1], f[k + nx + 1], f[k + nx]];
            let n_neg = v.iter().filter(|&&x| x < 0.0).count();
            if n_neg == 0 {
                continue;
            }
            if n_neg == 4 {
                total += h * h;
                continue;
            }
            // Walk the corners counter-clockwise, keeping inside corners and crossings.
            const CORNERS: [(f64, f64); 4] = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            let mut poly = [(0.0, 0.0); 8];
            let mut n = 0;
            for c in 0..4 {
                let d = (c + 1) % 4;
                if v[c] < 0.0 {
                    poly[n] = CORNERS[c];
                    n += 1;
                }
                if (v[c] < 0.0) != (v[d] < 0.0) {
                    let t = v[c] / (v[c] - v[d]);
                    let (a, b) = (CORNERS[c], CORNERS[d]);
                    poly[n] = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                    n += 1;
                }
            }
            let mut twice_area = 0.0;
            for m in 0..n {
                let (p, q) = (poly[m], poly[(m + 1) % n]);
                twice_area += p.0 * q.1 - q.0 * p.1;
            }
            total += 0.5 * twice_area.abs() * h * h;
        }
    }
    total
}

/// The zero contour of `f` as polylines (closed ones end where they start), for export.
pub fn polylines(grid: &Grid, f: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut segs: Vec<(Segment, [EdgeId; 2])> = Vec::new();
    march(grid, f, None, |_, s, e| segs.push((s, e)));
    // Each crossing point is shared by at most two segments (the cells on either side).
    let mut at: HashMap<EdgeId, Vec<usize>> = HashMap::with_capacity(segs.len() * 2);
    for (n, (_, ids)) in segs.iter().enumerate() {
        for id in ids {
            at.entry(*id).or_default().push(n);
        }
    }
    let mut used = vec![false; segs.len()];
    let mut lines = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let (s, ids) = segs[start];
        // Grow forward from the segment's second end, then backward from its first.
        let mut forward = vec![(s[0], s[1]), (s[2], s[3])];
        let mut backward = Vec::new();
        for (end, out) in [(ids[1], &mut forward), (ids[0], &mut backward)] {
            let mut edge = end;
            while let Some(&next) = at[&edge].iter().find(|&&m| !used[m]) {
                used[next] = true;
                let (ns, nids) = segs[next];
                let (p, other) =
                    if nids[0] == edge { ((ns[2], ns[3]), nids[1]) } else { ((ns[0], ns[1]), nids[0]) };
                out.push(p);
                edge = other;
            }
        }
        backward.reverse();
        backward.extend(forward);
        lines.push(backward);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(grid: &Grid, cx: f64, cy: f64, r: f64) -> Vec<f64> {
        (0..grid.len())
            .map(|k| {
                let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
                (x - cx).hypot(y - cy) - r
            })
            .collect()
    }

    fn grid() -> Grid {
        Grid { nx: 101, ny: 101, cell_m: 2.0, x0_m: 0.0, y0_m: 0.0 }
    }

    #[test]
    fn circle_area_and_length_are_second_order_accurate() {
        let g = grid();
        let f = circle(&g, 100.3, 99.1, 60.0);
        let area = negative_area(&g, &f);
        let exact = std::f64::consts::PI * 3600.0;
        assert!((area / exact - 1.0).abs() < 1e-3, "area {area} vs {exact}");
        let len = contour_length(&g, &f);
        assert!((len / (2.0 * std::f64::consts::PI * 60.0) - 1.0).abs() < 1e-3, "length {len}");
    }

    #[test]
    fn circle_contour_joins_into_one_closed_polyline() {
        let g = grid();
        let f = circle(&g, 100.3, 99.1, 60.0);
        let lines = polylines(&g, &f);
        assert_eq!(lines.len(), 1);
        let line = &lines[0];
        assert_eq!(line.first(), line.last());
        for &(x, y) in line {
            assert!(((x - 100.3).hypot(y - 99.1) - 60.0).abs() < 0.05);
        }
    }

    #[test]
    fn two_disjoint_fires_give_two_polylines_and_additive_area() {
        let g = grid();
        let a = circle(&g, 50.0, 50.0, 20.0);
        let b = circle(&g, 150.0, 150.0, 30.0);
        let f: Vec<f64> = a.iter().zip(&b).map(|(p, q)| p.min(*q)).collect();
        assert_eq!(polylines(&g, &f).len(), 2);
        let sum = negative_area(&g, &a) + negative_area(&g, &b);
        assert!((negative_area(&g, &f) - sum).abs() < 1e-9);
    }

    /// Fires against the grid's edges and corners: the scan limited to the negatives' box
    /// still finds a segment in every cell whose corners differ in sign (none is a saddle).
    #[test]
    fn fires_at_the_edges_cut_every_crossing_cell() {
        let g = grid();
        let (far_x, far_y) = g.node_xy(g.nx - 1, g.ny - 1);
        for (cx, cy) in [(0.0, 0.0), (far_x, far_y), (0.0, far_y), (far_x / 2.0, 0.0)] {
            let f = circle(&g, cx, cy, 35.0);
            let mixed = (0..g.ny - 1)
                .flat_map(|j| (0..g.nx - 1).map(move |i| (i, j)))
                .filter(|&(i, j)| {
                    let k = g.index(i, j);
                    let neg = [f[k], f[k + 1], f[k + g.nx], f[k + g.nx + 1]].map(|v| v < 0.0);
                    neg.contains(&true) && neg.contains(&false)
                })
                .count();
            assert!(mixed > 0);
            assert_eq!(segments(&g, &f).len(), mixed, "fire at ({cx}, {cy})");
        }
    }

    #[test]
    fn no_front_means_no_segment() {
        let g = grid();
        let f = vec![1.0; g.len()];
        assert!(segments(&g, &f).is_empty());
        assert_eq!(negative_area(&g, &f), 0.0);
        let burned = vec![-1.0; g.len()];
        assert_eq!(negative_area(&g, &burned), 200.0 * 200.0);
    }
}
