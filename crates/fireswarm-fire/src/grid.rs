//! The regular grid on which the level-set function lives, and the limits every grid is held
//! to (a scenario's `[fire]` and an imported raster alike).

/// Fewest grid nodes along an axis.
pub const MIN_NODES: usize = 8;
/// Most grid nodes along an axis.
pub const MAX_NODES: usize = 20_000;
/// Smallest grid cell, metres.
pub const MIN_CELL_M: f64 = 0.01;
/// Largest grid cell, metres (a 20 000-node side then spans 200 000 km; beyond it distances
/// overflow into non-finite numbers).
pub const MAX_CELL_M: f64 = 10_000.0;
/// Largest |coordinate| of a raster's corner, metres (projected coordinates are well inside).
pub const MAX_COORD_M: f64 = 1e9;

/// A regular grid of `nx * ny` nodes spaced `cell_m` apart.
///
/// Node `(i, j)` sits at `(x0_m + i * cell_m, y0_m + j * cell_m)`; values are stored row by
/// row (`j * nx + i`), so `+x` is the fast axis. For a scenario built from an ignition the
/// origin is the lower-left corner of the domain (`(0, 0)`); for an imported raster it is the
/// centre of the raster's lower-left cell, in the raster's own coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Node spacing, metres.
    pub cell_m: f64,
    /// x of node (0, 0), metres.
    pub x0_m: f64,
    /// y of node (0, 0), metres.
    pub y0_m: f64,
}

impl Grid {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True when the grid has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of node `(i, j)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Position of node `(i, j)`, metres.
    #[inline]
    pub fn node_xy(&self, i: usize, j: usize) -> (f64, f64) {
        (self.x0_m + i as f64 * self.cell_m, self.y0_m + j as f64 * self.cell_m)
    }

    /// Width of the node span along x, metres.
    pub fn width_m(&self) -> f64 {
        (self.nx.saturating_sub(1)) as f64 * self.cell_m
    }

    /// Height of the node span along y, metres.
    pub fn height_m(&self) -> f64 {
        (self.ny.saturating_sub(1)) as f64 * self.cell_m
    }

    /// Whether `(x, y)` lies inside the node span (boundary included).
    pub fn contains(&self, x_m: f64, y_m: f64) -> bool {
        let (u, v) = ((x_m - self.x0_m) / self.cell_m, (y_m - self.y0_m) / self.cell_m);
        u >= 0.0 && v >= 0.0 && u <= (self.nx - 1) as f64 && v <= (self.ny - 1) as f64
    }

    /// The cell holding `(x, y)` and the fractional position inside it, with the point
    /// clamped onto the grid first: `(i, j, fx, fy)` with `0 <= fx, fy <= 1`.
    #[inline]
    pub fn locate(&self, x_m: f64, y_m: f64) -> (usize, usize, f64, f64) {
        let u = ((x_m - self.x0_m) / self.cell_m).clamp(0.0, (self.nx - 1) as f64);
        let v = ((y_m - self.y0_m) / self.cell_m).clamp(0.0, (self.ny - 1) as f64);
        let i = (u as usize).min(self.nx - 2);
        let j = (v as usize).min(self.ny - 2);
        (i, j, u - i as f64, v - j as f64)
    }

    /// Bilinear interpolation of node values `f` at `(x, y)` (clamped onto the grid).
    #[inline]
    pub fn bilinear<T: Copy + Into<f64>>(&self, f: &[T], x_m: f64, y_m: f64) -> f64 {
        let (i, j, fx, fy) = self.locate(x_m, y_m);
        let k = self.index(i, j);
        let (f00, f10) = (f[k].into(), f[k + 1].into());
        let (f01, f11) = (f[k + self.nx].into(), f[k + self.nx + 1].into());
        (1.0 - fy) * ((1.0 - fx) * f00 + fx * f10) + fy * ((1.0 - fx) * f01 + fx * f11)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        Grid { nx: 5, ny: 4, cell_m: 2.0, x0_m: 10.0, y0_m: -4.0 }
    }

    #[test]
    fn bilinear_reproduces_linear_functions_exactly() {
        let g = grid();
        let f: Vec<f64> = (0..g.len())
            .map(|k| {
                let (x, y) = g.node_xy(k % g.nx, k / g.nx);
                3.0 * x - 2.0 * y + 1.0
            })
            .collect();
        for &(x, y) in &[(10.0, -4.0), (13.3, -1.7), (18.0, 2.0), (11.0, 1.99)] {
            assert!((g.bilinear(&f, x, y) - (3.0 * x - 2.0 * y + 1.0)).abs() < 1e-12);
        }
    }

    #[test]
    fn locate_clamps_points_outside() {
        let g = grid();
        assert_eq!(g.locate(-100.0, -100.0), (0, 0, 0.0, 0.0));
        let (i, j, fx, fy) = g.locate(1e9, 1e9);
        assert_eq!((i, j, fx, fy), (3, 2, 1.0, 1.0));
        assert!(g.contains(18.0, 2.0) && !g.contains(18.1, 2.0));
    }
}
