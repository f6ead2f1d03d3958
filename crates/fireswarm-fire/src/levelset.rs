//! The level-set solver: `Phi_t + H(grad Phi) = 0` with `H = |grad Phi| S(n)`.
//!
//! Space: fifth-order WENO one-sided derivatives (Jiang & Peng, 2000) combined with the
//! Roe scheme with Lax–Friedrichs entropy fix (Osher & Shu, 1991): along each axis where the
//! characteristic velocity `dH/dp` keeps one sign over the stencil's gradients, the upwind
//! derivative is taken with no added dissipation; where it changes sign, the Lax–Friedrichs
//! flux with the bounds of [`SpreadShape::characteristic_bounds`]. Plain Lax–Friedrichs
//! everywhere loses several metres at the sharp head of a wind-driven fire. Time: the three-stage TVD Runge–Kutta
//! scheme of Shu & Osher (1988) with `dt <= cfl / (alpha_x / dx + alpha_y / dy)`.
//! Only nodes within a narrow band of the front are advanced (Adalsteinsson & Sethian,
//! 1995). Every `reinit_every` steps the nodes outside the band get their exact distance to
//! the front ([`crate::distance::redistance`]) and the band is rebuilt around the front's new position.
//! Inside the band the solver's own values are kept; they are a distance outside the burned
//! area but not inside it (there the viscosity solution keeps the ignition's depth), so the
//! stored history re-distances everything beyond two cells of the front
//! ([`crate::FireHistory::compute`]): the reward needs a true distance on both sides. For a spreading front with this
//! convex, homogeneous Hamiltonian the exact solution stays a distance function outside the
//! burned area, and the scheme keeps `|grad Phi|` near 1 there by itself (a test checks it);
//! re-distancing the band as well was measured to slow the head of the 900 s test fire by 4–5
//! m, because the head is moved by values upwind of it, inside the burned area, and the
//! contour's chords are off there by `h² κ / 8` at every pass.

use serde::{Deserialize, Serialize};

use crate::{distance::redistance_within, grid::Grid, spread::SpreadShape};

/// Numerical settings of the level-set solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsConfig {
    /// Courant number of the sub-step, in (0, 1]. Default 0.5.
    pub cfl: f64,
    /// Steps between two re-distancing passes. Default 10.
    pub reinit_every: usize,
    /// Half-width of the band of advanced nodes, in cells. Default 12. It must hold the
    /// front's travel between two rebuilds (at most `cfl * reinit_every` cells) plus the
    /// 3-cell stencil and a margin: `band_cells >= ceil(cfl * reinit_every) + 4`.
    pub band_cells: usize,
}

impl Default for NumericsConfig {
    fn default() -> Self {
        Self { cfl: 0.5, reinit_every: 10, band_cells: 16 }
    }
}

/// A level-set function on a grid, advanced in time.
#[derive(Debug, Clone)]
pub struct LevelSet {
    grid: Grid,
    shape: SpreadShape,
    numerics: NumericsConfig,
    phi: Vec<f64>,
    stage: [Vec<f64>; 2],
    rate: Vec<f64>,
    band: Vec<u32>,
    time_s: f64,
    steps_since_reinit: usize,
    far_m: f64,
}

/// WENO5 approximation of a one-sided derivative from five consecutive differences
/// (divided by the cell size), ordered away from the upwind side. The nonlinear weights
/// `w_k ∝ d_k / (S_k + eps)²` are formed over a common denominator, so one division is enough.
#[inline(always)]
fn weno5(v1: f64, v2: f64, v3: f64, v4: f64, v5: f64) -> f64 {
    let p1 = v1 / 3.0 - 7.0 * v2 / 6.0 + 11.0 * v3 / 6.0;
    let p2 = -v2 / 6.0 + 5.0 * v3 / 6.0 + v4 / 3.0;
    let p3 = v3 / 3.0 + 5.0 * v4 / 6.0 - v5 / 6.0;
    let s1 = 13.0 / 12.0 * (v1 - 2.0 * v2 + v3).powi(2) + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3).powi(2);
    let s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4).powi(2) + 0.25 * (v2 - v4).powi(2);
    let s3 = 13.0 / 12.0 * (v3 - 2.0 * v4 + v5).powi(2) + 0.25 * (3.0 * v3 - 4.0 * v4 + v5).powi(2);
    let max_sq = (v1 * v1).max(v2 * v2).max(v3 * v3).max(v4 * v4).max(v5 * v5);
    // Osher & Fedkiw's eps, with a floor that keeps the products below clear of underflow.
    let eps = 1e-6 * max_sq + 1e-20;
    let (q1, q2, q3) = ((s1 + eps).powi(2), (s2 + eps).powi(2), (s3 + eps).powi(2));
    let a1 = 0.1 * q2 * q3;
    let a2 = 0.6 * q1 * q3;
    let a3 = 0.3 * q1 * q2;
    (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
}

/// Backward and forward WENO5 derivatives from the seven values `f[-3..=3]` around a node.
#[inline(always)]
fn weno_pair(f: [f64; 7], inv_h: f64) -> (f64, f64) {
    let d: [f64; 6] = std::array::from_fn(|k| (f[k + 1] - f[k]) * inv_h);
    // d[k] is the difference between f[k-3+1] and f[k-3]; d[2] is backward, d[3] forward.
    let minus = weno5(d[0], d[1], d[2], d[3], d[4]);
    let plus = weno5(d[5], d[4], d[3], d[2], d[1]);
    (minus, plus)
}

impl LevelSet {
    /// A level set whose initial `Phi` is `phi0` (any function with the front as its zero
    /// contour; it is re-distanced first).
    pub fn new(grid: Grid, shape: SpreadShape, numerics: NumericsConfig, phi0: Vec<f64>) -> Self {
        assert_eq!(phi0.len(), grid.len(), "phi0 must have one value per node");
        let far_m = grid.width_m().hypot(grid.height_m()) + grid.cell_m;
        let mut ls = Self {
            grid,
            shape,
            numerics,
            stage: [phi0.clone(), phi0.clone()],
            rate: vec![0.0; grid.len()],
            phi: phi0,
            band: Vec::new(),
            time_s: 0.0,
            steps_since_reinit: 0,
            far_m,
        };
        ls.reinitialise();
        ls
    }

    /// Current `Phi`, one value per node.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Largest stable sub-step, seconds.
    pub fn max_dt_s(&self) -> f64 {
        let (ax, ay) = self.shape.characteristic_bounds();
        self.numerics.cfl * self.grid.cell_m / (ax + ay).max(1e-12)
    }

    /// Re-distances `Phi` over the whole grid and rebuilds the narrow band.
    pub fn reinitialise(&mut self) {
        let width = self.numerics.band_cells as f64 * self.grid.cell_m;
        // The band keeps the solver's own values (see the module docs); at t = 0 the initial
        // function may be anything, so all of it is re-distanced.
        let keep_m = if self.time_s > 0.0 { width } else { 0.0 };
        // The solver reads nodes up to 3 cells beyond its band; farther ones only need their
        // sign (the stored history re-distances the whole grid itself), so the sweeps cover
        // the front's box widened by the band and a margin: a small fire on a large grid
        // costs what it would on a small one.
        let reach_m = width + 8.0 * self.grid.cell_m;
        redistance_within(&self.grid, &mut self.phi, self.far_m, keep_m, Some(reach_m));
        self.band.clear();
        self.band.extend(self.phi.iter().enumerate().filter(|(_, p)| p.abs() < width).map(|(k, _)| k as u32));
        for s in &mut self.stage {
            s.copy_from_slice(&self.phi);
        }
        self.steps_since_reinit = 0;
    }

    /// Advances to time `t_s` in CFL-bounded sub-steps (the last one shortened to land on it).
    pub fn advance_to(&mut self, t_s: f64) {
        let dt_max = self.max_dt_s();
        while self.time_s < t_s - 1e-9 {
            let dt = dt_max.min(t_s - self.time_s);
            self.step(dt);
        }
    }

    /// One TVD Runge–Kutta step of `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let [s1, s2] = &mut self.stage;
        // phi1 = phi + dt L(phi)
        Self::rate_of_change(&self.grid, &self.shape, &self.band, &self.phi, &mut self.rate);
        for &k in &self.band {
            let k = k as usize;
            s1[k] = self.phi[k] + dt * self.rate[k];
        }
        // phi2 = 3/4 phi + 1/4 (phi1 + dt L(phi1))
        Self::rate_of_change(&self.grid, &self.shape, &self.band, s1, &mut self.rate);
        for &k in &self.band {
            let k = k as usize;
            s2[k] = 0.75 * self.phi[k] + 0.25 * (s1[k] + dt * self.rate[k]);
        }
        // phi = 1/3 phi + 2/3 (phi2 + dt L(phi2))
        Self::rate_of_change(&self.grid, &self.shape, &self.band, s2, &mut self.rate);
        for &k in &self.band {
            let k = k as usize;
            self.phi[k] = self.phi[k] / 3.0 + 2.0 / 3.0 * (s2[k] + dt * self.rate[k]);
        }
        self.time_s += dt;
        self.steps_since_reinit += 1;
        if self.steps_since_reinit >= self.numerics.reinit_every {
            self.reinitialise();
        }
    }

    /// `-H_LF(grad Phi)` at every band node.
    fn rate_of_change(grid: &Grid, shape: &SpreadShape, band: &[u32], phi: &[f64], out: &mut [f64]) {
        let (nx, ny) = (grid.nx, grid.ny);
        let inv_h = 1.0 / grid.cell_m;
        let (ax, ay) = shape.characteristic_bounds();
        for &k in band {
            let k = k as usize;
            let (i, j) = (k % nx, k / nx);
            let (fx, fy): ([f64; 7], [f64; 7]) = if i >= 3 && i + 3 < nx && j >= 3 && j + 3 < ny {
                (std::array::from_fn(|m| phi[k + m - 3]), std::array::from_fn(|m| phi[k + (m * nx) - 3 * nx]))
            } else {
                // Near the domain edge: constant extrapolation (zero normal derivative).
                let clamp = |a: isize, n: usize| a.clamp(0, n as isize - 1) as usize;
                (
                    std::array::from_fn(|m| phi[j * nx + clamp(i as isize + m as isize - 3, nx)]),
                    std::array::from_fn(|m| phi[clamp(j as isize + m as isize - 3, ny) * nx + i]),
                )
            };
            let (pm, pp) = weno_pair(fx, inv_h);
            let (qm, qp) = weno_pair(fy, inv_h);
            out[k] = -roe_fix(shape, (ax, ay), pm, pp, qm, qp);
        }
    }
}

/// The Roe-fix numerical Hamiltonian from backward/forward derivatives `(pm, pp)` along x and
/// `(qm, qp)` along y.
#[inline(always)]
fn roe_fix(shape: &SpreadShape, (ax, ay): (f64, f64), pm: f64, pp: f64, qm: f64, qp: f64) -> f64 {
    // Along each axis: does dH/dp keep one sign (strictly) at all four corners?
    let (mut x_pos, mut x_neg, mut y_pos, mut y_neg) = (true, true, true, true);
    for (p, q) in [(pm, qm), (pm, qp), (pp, qm), (pp, qp)] {
        match shape.hamiltonian_gradient_signs(p, q) {
            Some((sx, sy)) => {
                x_pos &= sx > 0;
                x_neg &= sx < 0;
                y_pos &= sy > 0;
                y_neg &= sy < 0;
            }
            None => (x_pos, x_neg, y_pos, y_neg) = (false, false, false, false),
        }
    }
    let (p, dissipation_x) = if x_pos {
        (pm, 0.0)
    } else if x_neg {
        (pp, 0.0)
    } else {
        (0.5 * (pm + pp), 0.5 * ax * (pp - pm))
    };
    let (q, dissipation_y) = if y_pos {
        (qm, 0.0)
    } else if y_neg {
        (qp, 0.0)
    } else {
        (0.5 * (qm + qp), 0.5 * ay * (qp - qm))
    };
    shape.hamiltonian(p, q) - dissipation_x - dissipation_y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weno_is_finite_on_flat_data() {
        assert_eq!(weno_pair([2.0; 7], 1.0), (0.0, 0.0));
    }

    #[test]
    fn weno_is_exact_on_quadratics() {
        // f(x) = x², h = 1, at x = 0: both one-sided derivatives are exactly 0 for a parabola
        // sampled symmetrically; for f = x² + 3x they are 3.
        let f: [f64; 7] = std::array::from_fn(|m| {
            let x = m as f64 - 3.0;
            x * x + 3.0 * x
        });
        let (m, p) = weno_pair(f, 1.0);
        assert!((m - 3.0).abs() < 1e-9 && (p - 3.0).abs() < 1e-9, "{m} {p}");
    }

    #[test]
    fn a_plane_front_moves_at_the_normal_speed() {
        let grid = Grid { nx: 60, ny: 40, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let shape = SpreadShape::elliptical(1.2, 6.0, 0.0);
        let phi0 = (0..grid.len()).map(|k| grid.node_xy(k % grid.nx, 0).0 - 50.0).collect();
        let mut ls = LevelSet::new(grid, shape, NumericsConfig::default(), phi0);
        ls.advance_to(100.0);
        // The front started at x = 50 m and runs with the wind at 1.2 m/s: x = 170 m.
        let phi = ls.phi();
        let k = grid.index(30, 20);
        assert!((phi[k] - (150.0 - 170.0)).abs() < 0.01, "{}", phi[k]);
    }
}
