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
//!
//! The rate may vary in time and space (SPEC §10: `R(x, t, n)`): the spread shape changes at
//! given times (a wind shift; sub-steps end on each shift), and a per-node multiplier `m(x) >= 0`
//! scales the Hamiltonian (fuels): `H(x, p) = m(x) H(p)`. At a node `m` is a constant factor,
//! so the numerical Hamiltonian is `m_k` times the unscaled one (its upwind choices are the
//! same, its Lax–Friedrichs dissipation the local bound `m_k alpha`), and the CFL step uses the
//! largest `m`. Without either the solver computes what it did before, to the bit.

use std::sync::Arc;

use rayon::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{contour::NodeBox, distance::Redistancer, grid::Grid, rate::rate_of_change, spread::SpreadShape};

/// Numerical settings of the level-set solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsConfig {
    /// Courant number of the sub-step, in (0, 1]. Default 0.5.
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 1))]
    pub cfl: f64,
    /// Steps between two re-distancing passes. Default 10.
    #[schemars(range(min = 1))]
    pub reinit_every: usize,
    /// Half-width of the band of advanced nodes, in cells. Default 16. It must hold the
    /// front's travel between two rebuilds (at most `cfl * reinit_every` cells) plus the
    /// 3-cell stencil and a margin: `band_cells >= ceil(cfl * reinit_every) + 4` (checked);
    /// the accuracy tests need 12 at the default `cfl` and `reinit_every` (`|grad Phi|`
    /// drifts beyond 0.05 near the front with 11).
    pub band_cells: usize,
    /// Threads that evaluate the band's rate: 1 (the default: a run of `fireswarm compare`
    /// already keeps every core busy), 0 for one per core, at most 256. Each node's rate
    /// depends on the previous stage alone, so the fire is the same to the bit on any number.
    /// Two gave 1.06x on the accuracy case, 1.4x on a 3 600 s fire on 2000 x 2000 (the performance page): re-distancing stays on one thread.
    #[schemars(range(max = MAX_THREADS))]
    pub threads: usize,
}

/// Most threads `NumericsConfig::threads` may ask for.
pub const MAX_THREADS: usize = 256;

impl Default for NumericsConfig {
    fn default() -> Self {
        Self { cfl: 0.5, reinit_every: 10, band_cells: 16, threads: 1 }
    }
}

/// Band nodes per piece of work when the rate runs on several threads: large enough that a
/// piece costs well more than handing it to a thread.
const NODES_PER_TASK: usize = 1024;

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
    /// `None`: the band's rate runs on the calling thread.
    pool: Option<Arc<rayon::ThreadPool>>,
    time_s: f64,
    steps_since_reinit: usize,
    far_m: f64,
    redistancer: Redistancer,
    /// The box the last re-distancing swept (`None`: the whole grid next time).
    swept: Option<NodeBox>,
    /// Shape changes still to come: `(time_s, shape)`, ascending.
    shifts: Vec<(f64, SpreadShape)>,
    /// Rate multiplier per node and its largest value, if the rate varies in space.
    multiplier: Option<(Arc<[f64]>, f64)>,
}

impl LevelSet {
    /// A level set whose initial `Phi` is `phi0` (any function with the front as its zero
    /// contour; it is re-distanced first).
    pub fn new(grid: Grid, shape: SpreadShape, numerics: NumericsConfig, phi0: Vec<f64>) -> Self {
        assert_eq!(phi0.len(), grid.len(), "phi0 must have one value per node");
        let far_m = grid.width_m().hypot(grid.height_m()) + grid.cell_m;
        // A pool that cannot be built (the OS refuses threads) leaves the work on this
        // thread: the same fire, only slower.
        let pool = (numerics.threads != 1)
            .then(|| rayon::ThreadPoolBuilder::new().num_threads(numerics.threads).build().ok())
            .flatten()
            .map(Arc::new);
        let mut ls = Self {
            grid,
            shape,
            numerics,
            stage: [phi0.clone(), phi0.clone()],
            rate: Vec::new(),
            phi: phi0,
            band: Vec::new(),
            pool,
            time_s: 0.0,
            steps_since_reinit: 0,
            far_m,
            redistancer: Redistancer::default(),
            swept: None,
            shifts: Vec::new(),
            multiplier: None,
        };
        ls.reinitialise();
        ls
    }

    /// The same level set with the spread shape changing to `shape` at each `(time_s,
    /// shape)` of `shifts` (a wind shift; times ascending and ahead of the current time).
    ///
    /// # Panics
    /// If a time is not finite, not ahead of the current time, or not ascending.
    pub fn with_shifts(mut self, shifts: Vec<(f64, SpreadShape)>) -> Self {
        let mut last = self.time_s;
        for &(t, _) in &shifts {
            assert!(t.is_finite() && t > last, "shift times must be finite and ascending");
            last = t;
        }
        self.shifts = shifts;
        self
    }

    /// The same level set with the rate multiplied by `field[k] >= 0` at node `k` (fuels:
    /// 0 does not burn, 1 is the shape's rate).
    ///
    /// # Panics
    /// If the field's length is not the grid's or a value is negative or not finite.
    pub fn with_rate_field(mut self, field: Arc<[f64]>) -> Self {
        assert_eq!(field.len(), self.grid.len(), "one multiplier per node");
        assert!(field.iter().all(|m| m.is_finite() && *m >= 0.0), "multipliers must be finite and >= 0");
        let max = field.iter().copied().fold(0.0, f64::max);
        self.multiplier = Some((field, max));
        self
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

    /// Largest stable sub-step, seconds, of the current shape (and the largest multiplier).
    pub fn max_dt_s(&self) -> f64 {
        let (ax, ay) = self.shape.characteristic_bounds();
        let speed = match &self.multiplier {
            Some((_, max)) => (ax + ay) * max,
            None => ax + ay,
        };
        self.numerics.cfl * self.grid.cell_m / speed.max(1e-12)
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
        // Between two passes only the band changed, and it lies inside the last swept box.
        let since = self.swept.take();
        let swept = self.redistancer.run(&self.grid, &mut self.phi, self.far_m, keep_m, Some(reach_m), since);
        self.swept = swept.clone();
        // Outside the swept box every node is `±far_m`, beyond the band (`far_m` exceeds any
        // distance on the grid), and nothing reads it: the band and its 3-cell stencils lie
        // inside, `reach_m` from the front. So only the box is scanned for the band and copied
        // into the stages, which on a large grid were most of the time.
        let nx = self.grid.nx;
        let (cols, rows) = swept.unwrap_or((0..nx, 0..self.grid.ny));
        self.band.clear();
        for j in rows.clone() {
            let row = j * nx;
            self.band
                .extend(cols.clone().filter(|&i| self.phi[row + i].abs() < width).map(|i| (row + i) as u32));
        }
        self.rate.resize(self.band.len(), 0.0);
        for s in &mut self.stage {
            for j in rows.clone() {
                let (a, b) = (j * nx + cols.start, j * nx + cols.end);
                s[a..b].copy_from_slice(&self.phi[a..b]);
            }
        }
        self.steps_since_reinit = 0;
    }

    /// Advances to time `t_s` in CFL-bounded sub-steps (the last one shortened to land on it;
    /// one before a shift likewise ends on the shift, after which the new shape spreads).
    pub fn advance_to(&mut self, t_s: f64) {
        let run = |ls: &mut Self| {
            let mut dt_max = ls.max_dt_s();
            while ls.time_s < t_s - 1e-9 {
                while ls.shifts.first().is_some_and(|&(at, _)| ls.time_s >= at - 1e-9) {
                    ls.shape = ls.shifts.remove(0).1;
                    dt_max = ls.max_dt_s();
                }
                let mut dt = dt_max.min(t_s - ls.time_s);
                if let Some(&(at, _)) = ls.shifts.first() {
                    dt = dt.min(at - ls.time_s);
                }
                ls.step(dt);
            }
        };
        // The whole loop runs on one of the pool's threads, so that every band evaluation
        // starts from a worker (cheap) rather than handing a job in from outside the pool and
        // sleeping until it is done (two thread wake-ups per call, as long as the call itself
        // on the 400 x 400 case).
        match self.pool.clone() {
            Some(pool) => pool.install(|| run(self)),
            None => run(self),
        }
    }

    /// The band's rate of change of `phi` into `self.rate` (`rate[i]` for node `band[i]`).
    #[allow(clippy::too_many_arguments)]
    fn band_rate(
        grid: &Grid,
        shape: &SpreadShape,
        multiplier: Option<&[f64]>,
        band: &[u32],
        pool: Option<&rayon::ThreadPool>,
        phi: &[f64],
        rate: &mut [f64],
    ) {
        match pool {
            Some(pool) if band.len() > NODES_PER_TASK => pool.install(|| {
                band.par_chunks(NODES_PER_TASK)
                    .zip(rate.par_chunks_mut(NODES_PER_TASK))
                    .for_each(|(band, rate)| rate_of_change(grid, shape, band, phi, rate))
            }),
            _ => rate_of_change(grid, shape, band, phi, rate),
        }
        if let Some(m) = multiplier {
            for (r, &k) in rate.iter_mut().zip(band) {
                *r *= m[k as usize];
            }
        }
    }

    /// One TVD Runge–Kutta step of `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let [s1, s2] = &mut self.stage;
        let (grid, shape, band, pool) = (&self.grid, &self.shape, &self.band, self.pool.as_deref());
        let m = self.multiplier.as_ref().map(|(m, _)| &m[..]);
        let rate = &mut self.rate;
        // phi1 = phi + dt L(phi)
        Self::band_rate(grid, shape, m, band, pool, &self.phi, rate);
        for (&k, r) in band.iter().zip(rate.iter()) {
            let k = k as usize;
            s1[k] = self.phi[k] + dt * r;
        }
        // phi2 = 3/4 phi + 1/4 (phi1 + dt L(phi1))
        Self::band_rate(grid, shape, m, band, pool, s1, rate);
        for (&k, r) in band.iter().zip(rate.iter()) {
            let k = k as usize;
            s2[k] = 0.75 * self.phi[k] + 0.25 * (s1[k] + dt * r);
        }
        // phi = 1/3 phi + 2/3 (phi2 + dt L(phi2))
        Self::band_rate(grid, shape, m, band, pool, s2, rate);
        for (&k, r) in band.iter().zip(rate.iter()) {
            let k = k as usize;
            self.phi[k] = self.phi[k] / 3.0 + 2.0 / 3.0 * (s2[k] + dt * r);
        }
        self.time_s += dt;
        self.steps_since_reinit += 1;
        if self.steps_since_reinit >= self.numerics.reinit_every {
            self.reinitialise();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn the_fire_is_the_same_to_the_bit_on_two_threads() {
        let grid = Grid { nx: 160, ny: 140, cell_m: 5.0, x0_m: 0.0, y0_m: 0.0 };
        let shape = SpreadShape::elliptical(1.33, 6.0, 30.0);
        let phi0: Vec<f64> = (0..grid.len())
            .map(|k| {
                let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
                (x - 300.0).hypot(y - 330.0) - 90.0
            })
            .collect();
        let run = |threads| {
            let mut ls =
                LevelSet::new(grid, shape, NumericsConfig { threads, ..Default::default() }, phi0.clone());
            assert!(ls.band.len() > 2 * NODES_PER_TASK, "the band is cut into pieces: {}", ls.band.len());
            ls.advance_to(120.0);
            ls.phi
        };
        let (one, two) = (run(1), run(2));
        assert!(one.iter().zip(&two).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
