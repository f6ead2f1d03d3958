//! `[draw]`: a distribution of fires and fleet starts (SPEC §10). With it, every episode flies
//! a fire drawn from the run's seed streams — wind direction and speed, head rate, ignitions,
//! wind shifts during the episode, fuel patches — and starts the fleet at a drawn side,
//! distance and heading relative to that fire, so that a learner is judged on fires it has not
//! seen rather than on a repeat of the one it trained on.
//!
//! Draws are bounded so that nothing leaves the grid: the burned set of a convex spread shape
//! from a disk, with wind shifts, is the disk ⊕ t₁E₁ ⊕ (t−t₁)E₂ ⊕ … (Hopf–Lax), whose bounding
//! box is the sum of the parts' (a support function is additive under ⊕); a fuel field no
//! faster than `m` everywhere keeps the fire inside the same sum scaled by `m`. The ignition is
//! placed where that box, widened by `margin_m`, fits on the grid at the episode's end.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use fireswarm_fire::{
    spread::SpreadShape, FireConfig, FireHistory, FireModel, Fuel, FuelConfig, Ignition, Ignitions,
    SpreadConfig, WindShift,
};

use crate::{error::ConfigError, uav::wrap_angle};

/// Most fires in a pool.
pub const MAX_POOL: usize = 10_000;
/// Most ignitions or wind shifts a fire may draw.
pub const MAX_PER_FIRE: usize = 20;

/// The `[draw]` section: ranges `[low, high]` (inclusive) that each fire and start is drawn
/// from, uniformly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DrawConfig {
    /// Distinct training fires per run, drawn from the run's seed and computed when first
    /// flown; training episode `e` flies fire `e mod pool` (each fire's history is about
    /// 4 bytes per grid node and snapshot). Evaluation and validation draw their own fires
    /// from streams training never touches. Default 50.
    #[schemars(range(min = 1, max = MAX_POOL))]
    pub pool: usize,
    /// Direction the fire is pushed toward, degrees counter-clockwise from +x. Default
    /// [0, 360].
    pub wind_deg: [f64; 2],
    /// Mid-flame wind speed, m/s. Default [5, 10].
    pub midflame_wind_mps: [f64; 2],
    /// Head (downwind) spread rate, m/s. Default [1.0, 1.5].
    pub head_mps: [f64; 2],
    /// Number of ignitions. Each one after the first overlaps the first (its centre within
    /// the sum of the two radii), so they burn as one front from the start. Default [1, 2].
    pub ignitions: [usize; 2],
    /// Radius of each ignition, metres. Default [30, 80].
    pub ignition_radius_m: [f64; 2],
    /// Number of wind shifts. Default [0, 2].
    pub shifts: [usize; 2],
    /// When each shift comes, as a fraction of the episode (0 its start, 1 its end).
    /// Default [0.1, 0.9].
    pub shift_when: [f64; 2],
    /// How far each shift turns the wind, degrees (positive counter-clockwise). Default
    /// [-90, 90].
    pub shift_deg: [f64; 2],
    /// Number of fuel patches (see `fire.fuel`'s `patches`); 0 keeps the scenario's
    /// `fire.fuel` (none, or a raster). Default [0, 12].
    pub fuel_patches: [usize; 2],
    /// Width of the fuel patches, metres. Default [150, 400].
    pub fuel_radius_m: [f64; 2],
    /// The fuel patches' lowest and highest rate multiplier (fixed, not drawn). Default
    /// [0.6, 1.4].
    pub fuel_multiplier: [f64; 2],
    /// Side of the fire the fleet starts on: the bearing from the first ignition, degrees
    /// counter-clockwise from the direction the wind pushes the fire (0: ahead of the head,
    /// 180: behind the back). Default [0, 360].
    pub start_side_deg: [f64; 2],
    /// The fleet's distance from the front at `env.start_s`, metres. Default [150, 400].
    pub start_distance_m: [f64; 2],
    /// The fleet's heading, degrees from straight at the first ignition. Default [-30, 30].
    pub start_heading_deg: [f64; 2],
    /// Room kept between the grid's edge and the fire at the episode's end (and the fleet's
    /// start), metres. Default 600.
    #[schemars(range(min = 0))]
    pub margin_m: f64,
}

impl Default for DrawConfig {
    fn default() -> Self {
        Self {
            pool: 50,
            wind_deg: [0.0, 360.0],
            midflame_wind_mps: [5.0, 10.0],
            head_mps: [1.0, 1.5],
            ignitions: [1, 2],
            ignition_radius_m: [30.0, 80.0],
            shifts: [0, 2],
            shift_when: [0.1, 0.9],
            shift_deg: [-90.0, 90.0],
            fuel_patches: [0, 12],
            fuel_radius_m: [150.0, 400.0],
            fuel_multiplier: [0.6, 1.4],
            start_side_deg: [0.0, 360.0],
            start_distance_m: [150.0, 400.0],
            start_heading_deg: [-30.0, 30.0],
            margin_m: 600.0,
        }
    }
}

/// One drawn fire: as a `[fire]` section (what a suite or a report writes) and validated.
#[derive(Debug, Clone)]
pub struct DrawnFire {
    /// The concrete `[fire]` section.
    pub config: FireConfig,
    /// The same, ready to compute.
    pub model: FireModel,
}

/// Where the fleet's starting line is centred and where it heads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Centre of the line, metres.
    pub x_m: f64,
    /// Centre of the line, metres.
    pub y_m: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading_rad: f64,
}

fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

fn count(rng: &mut ChaCha8Rng, [lo, hi]: [usize; 2]) -> usize {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

/// The times the episode covers: `(start_s, end_s)`.
pub type Window = (f64, f64);

impl DrawConfig {
    /// Checks every range against `base` (the scenario's `[fire]`, already validated into
    /// `model`), the episode `window` and a fleet of `n` UAVs `spacing_m` apart with
    /// `jitter_m`: the largest fire the ranges allow, and the fleet's start, must fit on the
    /// grid with `margin_m` to spare.
    pub fn validate(
        &self,
        base: &FireConfig,
        model: &FireModel,
        window: Window,
        line_half_m: f64,
    ) -> Result<(), ConfigError> {
        let FireModel::Simulated { grid, fuel, .. } = model else {
            return Err(ConfigError::key(
                "fire.arrival",
                "cannot be given with [draw]: [draw] simulates its fires",
            ));
        };
        for (key, given) in [
            ("fire.spread", base.spread.is_some()),
            ("fire.ignition", base.ignition.is_some()),
            ("fire.wind_shifts", !base.wind_shifts.is_empty()),
        ] {
            if given {
                return Err(ConfigError::key(
                    key,
                    "cannot be given with [draw]: [draw] draws it for every fire",
                ));
            }
        }
        if !(1..=MAX_POOL).contains(&self.pool) {
            return Err(ConfigError::key(
                "draw.pool",
                format!("must be between 1 and {MAX_POOL}, got {}", self.pool),
            ));
        }
        let range = |key: &str, [lo, hi]: [f64; 2], min: f64, max: f64| -> Result<(), ConfigError> {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(ConfigError::key(
                    format!("draw.{key}"),
                    format!("must be [low, high] with finite low <= high, got [{lo}, {hi}]"),
                ));
            }
            if lo < min || hi > max {
                return Err(ConfigError::key(
                    format!("draw.{key}"),
                    format!("must lie within [{min}, {max}], got [{lo}, {hi}]"),
                ));
            }
            Ok(())
        };
        let angle = 1e4;
        range("wind_deg", self.wind_deg, -angle, angle)?;
        range("midflame_wind_mps", self.midflame_wind_mps, 0.0, 100.0)?;
        range("head_mps", self.head_mps, 1e-3, 100.0)?;
        range("ignition_radius_m", self.ignition_radius_m, 1e-3, 1e5)?;
        range("shift_when", self.shift_when, 0.0, 1.0)?;
        range("shift_deg", self.shift_deg, -360.0, 360.0)?;
        range("fuel_radius_m", self.fuel_radius_m, 1e-3, 1e6)?;
        range("fuel_multiplier", self.fuel_multiplier, 0.0, fireswarm_fire::config::MAX_MULTIPLIER)?;
        let [low, high] = self.fuel_multiplier;
        if low > 1.0 || high < 1.0 {
            return Err(ConfigError::key(
                "draw.fuel_multiplier",
                format!("must have low <= 1 <= high (1 is the base rate), got [{low}, {high}]"),
            ));
        }
        range("start_side_deg", self.start_side_deg, -angle, angle)?;
        range("start_distance_m", self.start_distance_m, 0.0, 1e5)?;
        range("start_heading_deg", self.start_heading_deg, -180.0, 180.0)?;
        let counts = |key: &str, [lo, hi]: [usize; 2], min: usize, max: usize| -> Result<(), ConfigError> {
            if lo > hi || lo < min || hi > max {
                return Err(ConfigError::key(
                    format!("draw.{key}"),
                    format!("must be [low, high] with {min} <= low <= high <= {max}, got [{lo}, {hi}]"),
                ));
            }
            Ok(())
        };
        counts("ignitions", self.ignitions, 1, MAX_PER_FIRE)?;
        counts("shifts", self.shifts, 0, MAX_PER_FIRE)?;
        counts("fuel_patches", self.fuel_patches, 0, fireswarm_fire::config::MAX_PATCHES)?;
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return Err(ConfigError::key(
                "draw.margin_m",
                format!("must be a finite number >= 0, got {}", self.margin_m),
            ));
        }
        let start_room = self.start_distance_m[1] + line_half_m;
        if self.margin_m < start_room {
            return Err(ConfigError::key(
                "draw.margin_m",
                format!(
                    "must be at least the farthest start ({} m from the front) plus half the fleet's \
                     starting line with its jitter ({line_half_m:.0} m) = {start_room:.0} m, so that the fleet \
                     starts on the grid; got {}",
                    self.start_distance_m[1], self.margin_m
                ),
            ));
        }
        // The largest fire: every part's ellipse no longer than its major axis (head + back)
        // per second, the back rate largest at the lowest wind; the ignitions' union within
        // three radii of the first.
        let m = self.max_multiplier(fuel.as_ref());
        let head = self.head_mps[1];
        let back = SpreadShape::elliptical(head, self.midflame_wind_mps[0], 0.0).back_mps;
        let ignitions = if self.ignitions[1] > 1 { 3.0 } else { 1.0 } * self.ignition_radius_m[1];
        let extent = 2.0 * ignitions + m * window.1 * (head + back) + 2.0 * self.margin_m;
        let room = grid.width_m().min(grid.height_m());
        if extent > room {
            return Err(ConfigError::key(
                "draw.head_mps",
                format!(
                    "the largest fire these ranges allow, with draw.margin_m on both sides, spans \
                     {extent:.0} m by {} s, more than the grid's {room:.0} m: lower draw.head_mps, \
                     draw.fuel_multiplier or draw.margin_m, or enlarge the grid",
                    window.1
                ),
            ));
        }
        Ok(())
    }

    /// The fastest normal speed a drawn fire can have, m/s (the bound on the solver's work).
    pub fn max_rate_mps(&self, base_fuel: Option<&Fuel>) -> f64 {
        self.head_mps[1] * self.max_multiplier(base_fuel)
    }

    fn max_multiplier(&self, base_fuel: Option<&Fuel>) -> f64 {
        let base = base_fuel.map_or(1.0, Fuel::max_multiplier);
        if self.fuel_patches[1] > 0 {
            base.max(self.fuel_multiplier[1])
        } else {
            base
        }
    }

    /// The fire of `seed` on the grid, numerics and (when no patches are drawn) fuel of
    /// `base`, for an episode covering `window`. The draws come in a fixed order: wind, head
    /// rate, shifts, ignitions, fuel, then the first ignition's place.
    pub fn fire(&self, base: &FireConfig, model: &FireModel, window: Window, seed: u64) -> DrawnFire {
        let FireModel::Simulated { grid, fuel: base_fuel, numerics, .. } = model else {
            panic!("a [draw] scenario's base fire is simulated (checked by validate)");
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let wind_deg = uniform(&mut rng, self.wind_deg);
        let wind_mps = uniform(&mut rng, self.midflame_wind_mps);
        let head_mps = uniform(&mut rng, self.head_mps);
        let shape = SpreadShape::elliptical(head_mps, wind_mps, wind_deg);

        let n_shifts = count(&mut rng, self.shifts);
        let mut when: Vec<f64> = (0..n_shifts).map(|_| uniform(&mut rng, self.shift_when)).collect();
        when.sort_by(f64::total_cmp);
        let (start_s, end_s) = window;
        let mut direction = wind_deg;
        let mut wind_shifts = Vec::with_capacity(n_shifts);
        let mut shifts = Vec::with_capacity(n_shifts);
        let mut last_t = 0.0;
        for f in when {
            direction += uniform(&mut rng, self.shift_deg);
            // Strictly later than the one before (a shift's time must ascend).
            let t_s = (start_s + f * (end_s - start_s)).max(last_t + 1e-3);
            last_t = t_s;
            wind_shifts.push(WindShift { t_s, wind_deg: direction, midflame_wind_mps: None, head_mps: None });
            shifts.push((t_s, SpreadShape::elliptical(head_mps, wind_mps, direction)));
        }

        let n_ignitions = count(&mut rng, self.ignitions);
        let radii: Vec<f64> = (0..n_ignitions).map(|_| uniform(&mut rng, self.ignition_radius_m)).collect();
        let mut offsets = vec![(0.0, 0.0)];
        for &r in &radii[1..] {
            let bearing = rng.random_range(0.0..std::f64::consts::TAU);
            let d = rng.random_range(0.0..=1.0) * (radii[0] + r);
            offsets.push((d * bearing.cos(), d * bearing.sin()));
        }

        let n_patches = count(&mut rng, self.fuel_patches);
        let (fuel_config, fuel) = if n_patches > 0 {
            let radius_m = uniform(&mut rng, self.fuel_radius_m);
            let [low, high] = self.fuel_multiplier;
            // Within i64, so that the drawn fire can be written as TOML.
            let seed = rng.random::<u64>() >> 1;
            (
                Some(FuelConfig::Patches { count: n_patches, radius_m, low, high, seed }),
                Some(Fuel::Patches { count: n_patches, radius_m, low, high, seed }),
            )
        } else {
            (base.fuel.clone(), base_fuel.clone())
        };

        // The bounding box of the burned set at the episode's end, from the first ignition.
        let m = fuel.as_ref().map_or(1.0, Fuel::max_multiplier);
        let mut parts = vec![(shifts.first().map_or(end_s, |s| s.0.min(end_s)), shape)];
        for (k, &(t, s)) in shifts.iter().enumerate() {
            if t < end_s {
                let next = shifts.get(k + 1).map_or(end_s, |n| n.0.min(end_s));
                parts.push((next - t, s));
            }
        }
        let reach = |n: (f64, f64)| m * parts.iter().map(|(dt, s)| dt * s.hamiltonian(n.0, n.1)).sum::<f64>();
        let side = |n: (f64, f64)| {
            offsets.iter().zip(&radii).map(|(o, r)| o.0 * n.0 + o.1 * n.1 + r).fold(f64::MIN, f64::max)
                + reach(n)
        };
        let margin = self.margin_m;
        let place = |rng: &mut ChaCha8Rng, minus: f64, plus: f64, length: f64| {
            let (lo, hi) = (margin + minus, length - margin - plus);
            // Validation keeps lo <= hi for every draw; the centre if rounding says otherwise.
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                0.5 * (lo + hi)
            }
        };
        let cx = place(&mut rng, side((-1.0, 0.0)), side((1.0, 0.0)), grid.width_m());
        let cy = place(&mut rng, side((0.0, -1.0)), side((0.0, 1.0)), grid.height_m());
        let ignitions: Vec<Ignition> = offsets
            .iter()
            .zip(&radii)
            .map(|(o, &radius_m)| Ignition { x_m: cx + o.0, y_m: cy + o.1, radius_m })
            .collect();

        let config = FireConfig {
            ignition: Some(if ignitions.len() == 1 {
                Ignitions::One(ignitions[0])
            } else {
                Ignitions::Many(ignitions.clone())
            }),
            spread: Some(SpreadConfig::Elliptical { head_mps, midflame_wind_mps: wind_mps, wind_deg }),
            wind_shifts,
            fuel: fuel_config,
            ..base.clone()
        };
        let model = FireModel::Simulated { grid: *grid, shape, shifts, fuel, ignitions, numerics: *numerics };
        DrawnFire { config, model }
    }

    /// The fleet's start for the episode of `seed` on `fire` at `start_s`: a side of the fire
    /// (relative to its first wind), a distance from the front there, a heading offset from
    /// straight at the first ignition.
    pub fn start(&self, fire: &FireHistory, start_s: f64, seed: u64) -> Start {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let side = uniform(&mut rng, self.start_side_deg).to_radians();
        let distance = uniform(&mut rng, self.start_distance_m);
        let offset = uniform(&mut rng, self.start_heading_deg).to_radians();
        let reference = fire.reference().expect("a drawn fire is simulated");
        let (cx, cy) = reference.centre;
        let wind = reference.wind_dir.1.atan2(reference.wind_dir.0);
        let (ux, uy) = ((wind + side).cos(), (wind + side).sin());
        // Out along the bearing until the front is `distance` behind; Φ grows by about one
        // metre per metre outside the fire.
        let grid = *fire.grid();
        let phi = |r: f64| fire.sample(cx + r * ux, cy + r * uy, start_s).phi_m;
        let step = grid.cell_m;
        let mut r = 0.0;
        let far = grid.width_m().hypot(grid.height_m());
        while r < far && phi(r) < distance && grid.contains(cx + (r + step) * ux, cy + (r + step) * uy) {
            r += step;
        }
        let (before, at) = (phi((r - step).max(0.0)), phi(r));
        if r > 0.0 && at > before && at >= distance {
            r -= step * (at - distance) / (at - before);
        }
        let (x_m, y_m) = (cx + r * ux, cy + r * uy);
        let heading_rad = wrap_angle((cy - y_m).atan2(cx - x_m) + offset);
        Start { x_m, y_m, heading_rad }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> (FireConfig, FireModel) {
        let cfg = FireConfig::default();
        let model = cfg.validate(std::path::Path::new(".")).unwrap();
        (cfg, model)
    }

    #[test]
    fn the_defaults_fit_the_default_grid_and_draws_repeat() {
        let (cfg, model) = base();
        let draw = DrawConfig::default();
        draw.validate(&cfg, &model, (300.0, 900.0), 150.0).unwrap();
        let a = draw.fire(&cfg, &model, (300.0, 900.0), 7);
        let b = draw.fire(&cfg, &model, (300.0, 900.0), 7);
        assert_eq!(a.config, b.config);
        assert_ne!(a.config, draw.fire(&cfg, &model, (300.0, 900.0), 8).config);
    }

    /// The bound is the exact Hopf–Lax box for a uniform fuel: drawn fires (their ignitions
    /// placed by it) stay `margin_m` inside the grid at the episode's end, computed.
    #[test]
    fn drawn_fires_stay_inside_the_margin() {
        let cfg: FireConfig = toml::from_str("nx = 160\nny = 160\ncell_m = 25.0").unwrap();
        let model = cfg.validate(std::path::Path::new(".")).unwrap();
        let draw = DrawConfig { fuel_patches: [0, 0], margin_m: 400.0, ..DrawConfig::default() };
        draw.validate(&cfg, &model, (300.0, 900.0), 0.0).unwrap();
        for seed in 0..4 {
            let fire = draw.fire(&cfg, &model, (300.0, 900.0), seed);
            let history = FireHistory::compute(&fire.model, &[900.0], &mut |_| {});
            let grid = *history.grid();
            for (i, j) in [(0, 0), (grid.nx - 1, 0), (0, grid.ny - 1), (grid.nx - 1, grid.ny - 1)] {
                let (x, y) = grid.node_xy(i, j);
                assert!(history.sample(x, y, 900.0).phi_m > 0.0);
            }
            // Every node within margin_m - 2 cells of the edge is unburned.
            let inner = 400.0 - 2.0 * grid.cell_m;
            for k in 0..grid.len() {
                let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
                let edge = x.min(y).min(grid.width_m() - x).min(grid.height_m() - y);
                if edge < inner {
                    assert!(
                        history.snapshot(0)[k] > 0.0,
                        "seed {seed}: burned at ({x}, {y}), {edge} m from the edge"
                    );
                }
            }
        }
    }

    #[test]
    fn a_start_lies_its_distance_from_the_front_and_heads_at_the_fire() {
        let (cfg, model) = base();
        let draw = DrawConfig { start_heading_deg: [0.0, 0.0], ..DrawConfig::default() };
        let fire = draw.fire(&cfg, &model, (300.0, 900.0), 3);
        let history = FireHistory::compute(&fire.model, &[300.0], &mut |_| {});
        for seed in 0..5 {
            let start = draw.start(&history, 300.0, seed);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let _side = uniform(&mut rng, draw.start_side_deg);
            let distance = uniform(&mut rng, draw.start_distance_m);
            let phi = history.sample(start.x_m, start.y_m, 300.0).phi_m;
            assert!((phi - distance).abs() < 3.0, "Φ {phi} for a start {distance} m out");
            let c = history.reference().unwrap().centre;
            let toward = (c.1 - start.y_m).atan2(c.0 - start.x_m);
            assert!(wrap_angle(toward - start.heading_rad).abs() < 1e-9);
        }
    }

    #[test]
    fn ranges_that_cannot_fit_are_refused_naming_the_key() {
        let (cfg, model) = base();
        let fast = DrawConfig { head_mps: [1.0, 4.0], ..DrawConfig::default() };
        let e = fast.validate(&cfg, &model, (300.0, 900.0), 150.0).unwrap_err();
        assert_eq!(e.key, "draw.head_mps");
        let close = DrawConfig { margin_m: 100.0, ..DrawConfig::default() };
        assert_eq!(close.validate(&cfg, &model, (300.0, 900.0), 150.0).unwrap_err().key, "draw.margin_m");
        let backwards = DrawConfig { midflame_wind_mps: [9.0, 5.0], ..DrawConfig::default() };
        assert_eq!(
            backwards.validate(&cfg, &model, (300.0, 900.0), 150.0).unwrap_err().key,
            "draw.midflame_wind_mps"
        );
        let given = FireConfig { spread: Some(SpreadConfig::default()), ..cfg.clone() };
        assert_eq!(
            DrawConfig::default().validate(&given, &model, (300.0, 900.0), 150.0).unwrap_err().key,
            "fire.spread"
        );
    }
}
