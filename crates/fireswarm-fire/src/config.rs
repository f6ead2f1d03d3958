//! The `[fire]` section of a scenario file, and its validation into a [`FireModel`].

use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use crate::grid::{MAX_CELL_M, MAX_COORD_M, MAX_NODES, MIN_CELL_M, MIN_NODES};
use crate::{
    asc::read_asc, error::FireError, geotiff::read_geotiff, grid::Grid, levelset::NumericsConfig,
    spread::SpreadShape,
};

/// One circular ignition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Ignition {
    /// Centre x, metres from the domain's lower-left corner.
    pub x_m: f64,
    /// Centre y, metres from the domain's lower-left corner.
    pub y_m: f64,
    /// Radius already burned at t = 0, metres. Default 50.
    #[serde(default = "default_radius")]
    pub radius_m: f64,
}

fn default_radius() -> f64 {
    50.0
}

/// One ignition or several (their fronts merge as they grow).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged, expecting = "expected an ignition table { x_m, y_m, radius_m } or an array of such tables")]
pub enum Ignitions {
    /// `ignition = { x_m = .., y_m = .. }`
    One(Ignition),
    /// `ignition = [{ .. }, { .. }]`
    Many(Vec<Ignition>),
}

impl Ignitions {
    /// All ignitions as a slice.
    pub fn as_slice(&self) -> &[Ignition] {
        match self {
            Ignitions::One(i) => std::slice::from_ref(i),
            Ignitions::Many(v) => v,
        }
    }
}

/// How fast the front spreads (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum SpreadConfig {
    /// The same rate in every direction (paper eq. 3).
    Isotropic {
        /// Spread rate, m/s.
        rate_mps: f64,
    },
    /// The wind-driven ellipse of Anderson (1983); see [`SpreadShape::elliptical`].
    Elliptical {
        /// Head (downwind) rate, m/s. Default 1.33 (Kilmore East, paper Table 1).
        #[serde(default = "default_head")]
        head_mps: f64,
        /// Mid-flame wind speed, m/s. Default 7 (paper Table 1: 5.1–9.2).
        #[serde(default = "default_wind")]
        midflame_wind_mps: f64,
        /// Direction the fire is pushed toward, degrees counter-clockwise from +x (east).
        /// Default 45.
        #[serde(default = "default_wind_deg")]
        wind_deg: f64,
    },
}

fn default_head() -> f64 {
    1.33
}
fn default_wind() -> f64 {
    7.0
}
fn default_wind_deg() -> f64 {
    45.0
}

impl Default for SpreadConfig {
    fn default() -> Self {
        SpreadConfig::Elliptical {
            head_mps: default_head(),
            midflame_wind_mps: default_wind(),
            wind_deg: default_wind_deg(),
        }
    }
}

/// A change of the wind during the fire (an elliptical spread only): from `t_s` on, the
/// front spreads toward `wind_deg`, with the speeds given here or those before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindShift {
    /// When, seconds of fire time; later than the shift before.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub t_s: f64,
    /// The new direction the fire is pushed toward, degrees counter-clockwise from +x.
    pub wind_deg: f64,
    /// The new mid-flame wind speed, m/s; when not given, the speed before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0))]
    pub midflame_wind_mps: Option<f64>,
    /// The new head rate, m/s; when not given, the rate before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub head_mps: Option<f64>,
}

/// Spatially varying spread (fuels): a rate multiplier at every node (SPEC §10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum FuelConfig {
    /// Smooth random patches: `1 + Σ a_k exp(−|x − c_k|² / 2 r²)`, clamped to `[low, high]`,
    /// with `count` centres `c_k` uniform on the grid and strengths `a_k` uniform in
    /// `[low − 1, high − 1]`, all drawn from `seed`.
    Patches {
        /// Number of patches.
        #[schemars(range(min = 1, max = MAX_PATCHES))]
        count: usize,
        /// Their width `r`, metres.
        #[schemars(extend("exclusiveMinimum" = 0))]
        radius_m: f64,
        /// Lowest multiplier (0 does not burn).
        #[schemars(range(min = 0, max = 1))]
        low: f64,
        /// Highest multiplier.
        #[schemars(range(min = 1, max = MAX_MULTIPLIER))]
        high: f64,
        /// Seed of the patches' places and strengths.
        seed: u64,
    },
    /// A raster of multipliers (GeoTIFF `.tif`/`.tiff`, or ESRI ASCII), its lower-left cell
    /// centre placed on the fire grid's origin and sampled bilinearly at every node (the edge
    /// value beyond it); no-data cells do not burn (0). Relative paths are taken from the
    /// scenario file's folder.
    Raster {
        /// The file.
        path: PathBuf,
    },
}

/// Most fuel patches.
pub const MAX_PATCHES: usize = 1000;
/// Largest rate multiplier of a fuel field.
pub const MAX_MULTIPLIER: f64 = 10.0;

impl FuelConfig {
    /// Checks the values and reads a raster (its own size, not the grid's); `base_dir`
    /// resolves a raster's relative path.
    fn load(&self, base_dir: &Path) -> Result<Fuel, FireError> {
        match self {
            &FuelConfig::Patches { count, radius_m, low, high, seed } => {
                if !(1..=MAX_PATCHES).contains(&count) {
                    return Err(FireError::config(
                        "fire.fuel.count",
                        format!("must be between 1 and {MAX_PATCHES}, got {count}"),
                    ));
                }
                finite_positive("fire.fuel.radius_m", radius_m)?;
                if !(low.is_finite() && (0.0..=1.0).contains(&low)) {
                    return Err(FireError::config("fire.fuel.low", format!("must be in [0, 1], got {low}")));
                }
                if !(high.is_finite() && (1.0..=MAX_MULTIPLIER).contains(&high)) {
                    return Err(FireError::config(
                        "fire.fuel.high",
                        format!("must be in [1, {MAX_MULTIPLIER}], got {high}"),
                    ));
                }
                Ok(Fuel::Patches { count, radius_m, low, high, seed })
            }
            FuelConfig::Raster { path } => {
                let full = if path.is_absolute() { path.clone() } else { base_dir.join(path) };
                let raster = read_raster(&full)?;
                let mut values = Vec::with_capacity(raster.values.len());
                for v in &raster.values {
                    match *v {
                        None => values.push(0.0),
                        Some(m) if m.is_finite() && (0.0..=MAX_MULTIPLIER).contains(&m) => values.push(m),
                        Some(m) => {
                            return Err(FireError::Raster {
                                path: full,
                                line: None,
                                reason: format!("multiplier {m} outside [0, {MAX_MULTIPLIER}]"),
                            })
                        }
                    }
                }
                Ok(Fuel::Raster { grid: raster.grid, values: values.into() })
            }
        }
    }
}

/// A checked fuel field, not yet laid on the fire grid: that takes a value per node, and is
/// done when the history is computed (after the scenario's memory budget has been checked).
#[derive(Debug, Clone)]
pub enum Fuel {
    /// [`FuelConfig::Patches`].
    Patches {
        /// Number of patches.
        count: usize,
        /// Their width, metres.
        radius_m: f64,
        /// Lowest multiplier.
        low: f64,
        /// Highest multiplier.
        high: f64,
        /// Seed of their places and strengths.
        seed: u64,
    },
    /// [`FuelConfig::Raster`]'s multipliers (no-data as 0) on the raster's own grid.
    Raster {
        /// The raster's grid, in its own coordinates.
        grid: Grid,
        /// One multiplier per raster node.
        values: std::sync::Arc<[f64]>,
    },
}

impl Fuel {
    /// The largest multiplier the field can hold.
    pub fn max_multiplier(&self) -> f64 {
        match self {
            Fuel::Patches { high, .. } => *high,
            Fuel::Raster { values, .. } => values.iter().copied().fold(0.0, f64::max),
        }
    }

    /// The multiplier at every node of `grid`.
    pub fn field(&self, grid: &Grid) -> Vec<f64> {
        match self {
            &Fuel::Patches { count, radius_m, low, high, seed } => {
                patches(grid, count, radius_m, low, high, seed)
            }
            Fuel::Raster { grid: r, values } => (0..grid.len())
                .map(|k| {
                    // The raster's south-west cell centre on the grid's origin; the edge value beyond it.
                    let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
                    let (rx, ry) = (r.x0_m + (x - grid.x0_m), r.y0_m + (y - grid.y0_m));
                    let clamp = |v: f64, lo: f64, span: f64| v.clamp(lo, lo + span);
                    r.bilinear(values, clamp(rx, r.x0_m, r.width_m()), clamp(ry, r.y0_m, r.height_m()))
                })
                .collect(),
        }
    }
}

/// Smooth random patches on `grid` (see [`FuelConfig::Patches`]).
fn patches(grid: &Grid, count: usize, radius_m: f64, low: f64, high: f64, seed: u64) -> Vec<f64> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let patches: Vec<(f64, f64, f64)> = (0..count)
        .map(|_| {
            let x = grid.x0_m + rng.random_range(0.0..=1.0) * grid.width_m();
            let y = grid.y0_m + rng.random_range(0.0..=1.0) * grid.height_m();
            (x, y, rng.random_range((low - 1.0)..=(high - 1.0)))
        })
        .collect();
    let inv = 1.0 / (2.0 * radius_m * radius_m);
    (0..grid.len())
        .map(|k| {
            let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
            let bumps: f64 = patches
                .iter()
                .map(|&(cx, cy, a)| a * (-((x - cx).powi(2) + (y - cy).powi(2)) * inv).exp())
                .sum();
            (1.0 + bumps).clamp(low, high)
        })
        .collect()
}

/// A raster by its extension: GeoTIFF (`.tif`, `.tiff`) or ESRI ASCII.
fn read_raster(path: &Path) -> Result<crate::asc::Raster, FireError> {
    let geotiff = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("tif") || e.eq_ignore_ascii_case("tiff"));
    if geotiff {
        read_geotiff(path)
    } else {
        read_asc(path)
    }
}

/// Unit of the values of an arrival-time raster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Minutes (what FARSITE and FlamMap write). The default.
    #[default]
    Min,
    /// Hours.
    H,
}

impl TimeUnit {
    fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Min => 60.0,
            TimeUnit::H => 3600.0,
        }
    }
}

/// The `[fire]` section. Either a simulated fire (`nx`, `ny`, `cell_m`, `ignition`, `spread`,
/// all with defaults) or an imported one (`arrival`, which then sets the grid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FireConfig {
    /// Grid nodes along x. Default 400.
    #[schemars(range(min = MIN_NODES, max = MAX_NODES))]
    pub nx: Option<usize>,
    /// Grid nodes along y. Default 400.
    #[schemars(range(min = MIN_NODES, max = MAX_NODES))]
    pub ny: Option<usize>,
    /// Grid spacing, metres. Default 10.
    #[schemars(range(min = MIN_CELL_M, max = MAX_CELL_M))]
    pub cell_m: Option<f64>,
    /// Ignition(s). Default: one of radius 50 m at the centre of the domain.
    pub ignition: Option<Ignitions>,
    /// Spread model. Default: elliptical, 1.33 m/s head, 7 m/s mid-flame wind toward 45°.
    pub spread: Option<SpreadConfig>,
    /// Wind shifts during the fire, in time order (an elliptical spread only). Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wind_shifts: Vec<WindShift>,
    /// Spatially varying spread (fuels). Default none: the same rate everywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fuel: Option<FuelConfig>,
    /// Time-of-arrival raster to use instead of simulating: GeoTIFF (`.tif`, `.tiff`) or ESRI
    /// ASCII (any other name); relative paths are taken from the scenario file's folder.
    pub arrival: Option<PathBuf>,
    /// Unit of the raster's values. Default `min`.
    #[serde(default)]
    pub arrival_unit: TimeUnit,
    /// Interval between stored snapshots of `Phi`, seconds. Default 10.
    #[serde(default = "default_snapshot")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub snapshot_s: f64,
    /// Solver settings.
    #[serde(default)]
    pub numerics: NumericsConfig,
}

fn default_snapshot() -> f64 {
    10.0
}

impl Default for FireConfig {
    fn default() -> Self {
        Self {
            nx: None,
            ny: None,
            cell_m: None,
            ignition: None,
            spread: None,
            wind_shifts: Vec::new(),
            fuel: None,
            arrival: None,
            arrival_unit: TimeUnit::default(),
            snapshot_s: default_snapshot(),
            numerics: NumericsConfig::default(),
        }
    }
}

/// A validated fire: what to simulate, or the arrival times to read a history from.
#[derive(Debug, Clone)]
pub enum FireModel {
    /// A level-set simulation.
    Simulated {
        /// The grid (origin at (0, 0)).
        grid: Grid,
        /// Spread shape.
        shape: SpreadShape,
        /// The shape after each wind shift: `(time_s, shape)`, ascending.
        shifts: Vec<(f64, SpreadShape)>,
        /// The fuel field (a rate multiplier per node), if the rate varies in space.
        fuel: Option<Fuel>,
        /// Ignitions, at least one, all inside the grid.
        ignitions: Vec<Ignition>,
        /// Solver settings.
        numerics: NumericsConfig,
    },
    /// Arrival times from a raster, seconds; `f64::INFINITY` where the fire never arrives.
    Arrival {
        /// The raster's grid, in its own coordinates.
        grid: Grid,
        /// Arrival time per node, seconds.
        arrival_s: Vec<f64>,
        /// Where it came from.
        path: PathBuf,
    },
}

impl FireModel {
    /// The fastest normal speed the front can have anywhere at any time, m/s (none for an
    /// imported fire): the bound on the solver's work.
    pub fn max_rate_mps(&self) -> Option<f64> {
        let FireModel::Simulated { shape, shifts, fuel, .. } = self else { return None };
        let rate = shifts.iter().map(|(_, s)| s.max_rate_mps()).fold(shape.max_rate_mps(), f64::max);
        let m = fuel.as_ref().map_or(1.0, Fuel::max_multiplier);
        Some(rate * m)
    }

    /// The grid of the fire.
    pub fn grid(&self) -> &Grid {
        match self {
            FireModel::Simulated { grid, .. } | FireModel::Arrival { grid, .. } => grid,
        }
    }
}

/// Most threads for the band's rate (`fire.numerics.threads`).
pub const MAX_THREADS: usize = crate::levelset::MAX_THREADS;

fn finite_positive(key: &str, v: f64) -> Result<f64, FireError> {
    if !v.is_finite() || v <= 0.0 {
        return Err(FireError::config(key, format!("must be a finite number > 0, got {v}")));
    }
    Ok(v)
}

fn finite_non_negative(key: &str, v: f64) -> Result<f64, FireError> {
    if !v.is_finite() || v < 0.0 {
        return Err(FireError::config(key, format!("must be a finite number >= 0, got {v}")));
    }
    Ok(v)
}

impl FireConfig {
    /// The same section with every default written out (for the resolved `config.toml` of a
    /// run). An imported fire is left as it is: its raster sets the grid.
    pub fn with_defaults(&self) -> FireConfig {
        if self.arrival.is_some() {
            return self.clone();
        }
        let grid = self.with_grid_defaults();
        let (nx, ny, cell_m) = (grid.nx.unwrap_or(400), grid.ny.unwrap_or(400), grid.cell_m.unwrap_or(10.0));
        let centre = Ignition {
            x_m: (nx.max(1) - 1) as f64 * cell_m / 2.0,
            y_m: (ny.max(1) - 1) as f64 * cell_m / 2.0,
            radius_m: default_radius(),
        };
        FireConfig {
            ignition: Some(self.ignition.clone().unwrap_or(Ignitions::One(centre))),
            spread: Some(self.spread.unwrap_or_default()),
            ..grid
        }
    }

    /// The same section with the grid's defaults written out and nothing else (for a scenario
    /// whose ignition and spread are drawn per episode).
    pub fn with_grid_defaults(&self) -> FireConfig {
        if self.arrival.is_some() {
            return self.clone();
        }
        FireConfig {
            nx: Some(self.nx.unwrap_or(400)),
            ny: Some(self.ny.unwrap_or(400)),
            cell_m: Some(self.cell_m.unwrap_or(10.0)),
            ..self.clone()
        }
    }

    /// Checks every value and, for an imported fire, reads the raster. `base_dir` resolves a
    /// relative `arrival` path.
    pub fn validate(&self, base_dir: &Path) -> Result<FireModel, FireError> {
        finite_positive("fire.snapshot_s", self.snapshot_s)?;
        let n = &self.numerics;
        if !(n.cfl > 0.0 && n.cfl <= 1.0) {
            return Err(FireError::config("fire.numerics.cfl", format!("must be in (0, 1], got {}", n.cfl)));
        }
        if n.reinit_every == 0 {
            return Err(FireError::config("fire.numerics.reinit_every", "must be >= 1"));
        }
        let travel = (n.cfl * n.reinit_every as f64).ceil() as usize;
        if n.band_cells < travel + 4 {
            return Err(FireError::config(
                "fire.numerics.band_cells",
                format!(
                    "must be >= ceil(cfl * reinit_every) + 4 = {} so that the front stays in the band, got {}",
                    travel + 4,
                    n.band_cells
                ),
            ));
        }
        if n.threads > MAX_THREADS {
            return Err(FireError::config(
                "fire.numerics.threads",
                format!("must be at most {MAX_THREADS}, got {}", n.threads),
            ));
        }
        if let Some(path) = &self.arrival {
            for (key, given) in [
                ("fire.nx", self.nx.is_some()),
                ("fire.ny", self.ny.is_some()),
                ("fire.cell_m", self.cell_m.is_some()),
                ("fire.ignition", self.ignition.is_some()),
                ("fire.spread", self.spread.is_some()),
                ("fire.wind_shifts", !self.wind_shifts.is_empty()),
                ("fire.fuel", self.fuel.is_some()),
            ] {
                if given {
                    return Err(FireError::config(
                        key,
                        "cannot be given with `fire.arrival`: the raster sets the fire",
                    ));
                }
            }
            let full = if path.is_absolute() { path.clone() } else { base_dir.join(path) };
            let raster = read_raster(&full)?;
            let unit = self.arrival_unit.seconds();
            let mut arrival_s = Vec::with_capacity(raster.values.len());
            for v in &raster.values {
                match v {
                    None => arrival_s.push(f64::INFINITY),
                    Some(t) if *t < 0.0 => {
                        return Err(FireError::Raster {
                            path: full,
                            line: None,
                            reason: format!("negative arrival time {t} (mark unburned cells as no-data)"),
                        })
                    }
                    Some(t) => arrival_s.push(t * unit),
                }
            }
            return Ok(FireModel::Arrival { grid: raster.grid, arrival_s, path: full });
        }

        let nx = self.nx.unwrap_or(400);
        let ny = self.ny.unwrap_or(400);
        for (key, v) in [("fire.nx", nx), ("fire.ny", ny)] {
            if !(MIN_NODES..=MAX_NODES).contains(&v) {
                return Err(FireError::config(
                    key,
                    format!("must be between {MIN_NODES} and {MAX_NODES}, got {v}"),
                ));
            }
        }
        let cell_m = finite_positive("fire.cell_m", self.cell_m.unwrap_or(10.0))?;
        if !(MIN_CELL_M..=MAX_CELL_M).contains(&cell_m) {
            return Err(FireError::config(
                "fire.cell_m",
                format!("must be between {MIN_CELL_M} and {MAX_CELL_M} m, got {cell_m}"),
            ));
        }
        let grid = Grid { nx, ny, cell_m, x0_m: 0.0, y0_m: 0.0 };
        let ignitions = match &self.ignition {
            Some(i) => i.as_slice().to_vec(),
            None => vec![Ignition { x_m: grid.width_m() / 2.0, y_m: grid.height_m() / 2.0, radius_m: 50.0 }],
        };
        if ignitions.is_empty() {
            return Err(FireError::config("fire.ignition", "needs at least one ignition"));
        }
        for (k, ig) in ignitions.iter().enumerate() {
            let key = |f: &str| {
                if ignitions.len() == 1 {
                    format!("fire.ignition.{f}")
                } else {
                    format!("fire.ignition[{k}].{f}")
                }
            };
            finite_positive(&key("radius_m"), ig.radius_m)?;
            if !ig.x_m.is_finite() || !ig.y_m.is_finite() || !grid.contains(ig.x_m, ig.y_m) {
                return Err(FireError::config(
                    &key("x_m"),
                    format!(
                        "ignition ({}, {}) is outside the grid [0, {}] x [0, {}] m",
                        ig.x_m,
                        ig.y_m,
                        grid.width_m(),
                        grid.height_m()
                    ),
                ));
            }
        }
        let elliptical = |key: &dyn Fn(&str) -> String, head_mps: f64, wind_mps: f64, wind_deg: f64| {
            let head = finite_positive(&key("head_mps"), head_mps)?;
            let wind = finite_non_negative(&key("midflame_wind_mps"), wind_mps)?;
            if !wind_deg.is_finite() {
                return Err(FireError::config(&key("wind_deg"), "must be finite"));
            }
            Ok(SpreadShape::elliptical(head, wind, wind_deg))
        };
        let (shape, mut now) = match self.spread.unwrap_or_default() {
            SpreadConfig::Isotropic { rate_mps } => {
                if !self.wind_shifts.is_empty() {
                    return Err(FireError::config(
                        "fire.wind_shifts",
                        "needs an elliptical spread (an isotropic fire has no wind)",
                    ));
                }
                (SpreadShape::isotropic(finite_positive("fire.spread.rate_mps", rate_mps)?), (0.0, 0.0))
            }
            SpreadConfig::Elliptical { head_mps, midflame_wind_mps, wind_deg } => (
                elliptical(&|f| format!("fire.spread.{f}"), head_mps, midflame_wind_mps, wind_deg)?,
                (head_mps, midflame_wind_mps),
            ),
        };
        let mut shifts = Vec::with_capacity(self.wind_shifts.len());
        let mut last_s = 0.0;
        for (k, w) in self.wind_shifts.iter().enumerate() {
            let key = |f: &str| format!("fire.wind_shifts[{k}].{f}");
            if !(w.t_s.is_finite() && w.t_s > last_s) {
                return Err(FireError::config(
                    &key("t_s"),
                    format!("must be finite and later than {last_s} s (the shift before), got {}", w.t_s),
                ));
            }
            last_s = w.t_s;
            now = (w.head_mps.unwrap_or(now.0), w.midflame_wind_mps.unwrap_or(now.1));
            shifts.push((w.t_s, elliptical(&key, now.0, now.1, w.wind_deg)?));
        }
        let fuel = self.fuel.as_ref().map(|f| f.load(base_dir)).transpose()?;
        Ok(FireModel::Simulated { grid, shape, shifts, fuel, ignitions, numerics: self.numerics })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<FireConfig, toml::de::Error> {
        toml::from_str(text)
    }

    #[test]
    fn wind_shifts_reach_the_model_in_order_with_the_speeds_before() {
        let cfg = parse(
            r#"
            spread = { model = "elliptical", head_mps = 1.2, midflame_wind_mps = 6.0, wind_deg = 0.0 }
            wind_shifts = [{ t_s = 300.0, wind_deg = 90.0 }, { t_s = 600.0, wind_deg = 180.0, head_mps = 0.8 }]
            "#,
        )
        .unwrap();
        let FireModel::Simulated { shifts, .. } = cfg.validate(Path::new(".")).unwrap() else { panic!() };
        assert_eq!(shifts.len(), 2);
        assert_eq!(shifts[0], (300.0, SpreadShape::elliptical(1.2, 6.0, 90.0)));
        assert_eq!(shifts[1], (600.0, SpreadShape::elliptical(0.8, 6.0, 180.0)));
        let err = |text: &str| parse(text).unwrap().validate(Path::new(".")).unwrap_err().to_string();
        let e = err("wind_shifts = [{ t_s = 300.0, wind_deg = 90.0 }, { t_s = 200.0, wind_deg = 0.0 }]");
        assert!(e.contains("fire.wind_shifts[1].t_s") && e.contains("later than 300"), "{e}");
        let e = err("spread = { model = \"isotropic\", rate_mps = 1.0 }\nwind_shifts = [{ t_s = 1.0, wind_deg = 0.0 }]");
        assert!(e.contains("fire.wind_shifts") && e.contains("elliptical"), "{e}");
        let e = err("wind_shifts = [{ t_s = 10.0, wind_deg = 0.0, midflame_wind_mps = -1.0 }]");
        assert!(e.contains("fire.wind_shifts[0].midflame_wind_mps"), "{e}");
    }

    #[test]
    fn fuel_patches_are_a_seeded_field_within_their_bounds() {
        let text = |seed: u64| {
            format!("nx = 101\nny = 101\nfuel = {{ model = \"patches\", count = 6, radius_m = 150.0, low = 0.4, high = 1.6, seed = {seed} }}")
        };
        let field = |seed: u64| {
            let FireModel::Simulated { grid, fuel, .. } =
                parse(&text(seed)).unwrap().validate(Path::new(".")).unwrap()
            else {
                panic!()
            };
            fuel.unwrap().field(&grid)
        };
        let (a, b) = (field(3), field(4));
        assert_eq!(a, field(3), "the same seed, the same field");
        assert_ne!(a, b);
        assert!(a.iter().all(|m| (0.4..=1.6).contains(m)));
        assert!(a.iter().any(|&m| m < 0.9) && a.iter().any(|&m| m > 1.1), "patches both ways");
        let err = |text: &str| parse(text).unwrap().validate(Path::new(".")).unwrap_err().to_string();
        let e = err(
            "fuel = { model = \"patches\", count = 6, radius_m = 150.0, low = 1.2, high = 1.6, seed = 0 }",
        );
        assert!(e.contains("fire.fuel.low"), "{e}");
        let e = err(
            "fuel = { model = \"patches\", count = 0, radius_m = 150.0, low = 0.5, high = 1.6, seed = 0 }",
        );
        assert!(e.contains("fire.fuel.count"), "{e}");
    }

    #[test]
    fn a_fuel_raster_is_placed_on_the_grid_and_no_data_does_not_burn() {
        let dir = tempfile::tempdir().unwrap();
        // 3 x 2 cells of 100 m, georeferenced far away: west column 0.5, then 1 and 2; one
        // no-data cell (north-east).
        let text =
            "ncols 3\nnrows 2\nxllcorner 500000\nyllcorner 4000000\ncellsize 100\nNODATA_value -9999\n\
                    0.5 1.0 -9999\n0.5 1.0 2.0\n";
        std::fs::write(dir.path().join("fuel.asc"), text).unwrap();
        let cfg =
            parse("nx = 31\nny = 31\ncell_m = 10.0\nfuel = { model = \"raster\", path = \"fuel.asc\" }")
                .unwrap();
        let FireModel::Simulated { grid, fuel, .. } = cfg.validate(dir.path()).unwrap() else { panic!() };
        let m = fuel.unwrap().field(&grid);
        let at = |i: usize, j: usize| m[grid.index(i, j)];
        // The raster's south-west cell centre is the grid's origin; beyond it, the edge value.
        assert_eq!(at(0, 0), 0.5);
        assert_eq!(at(10, 0), 1.0);
        assert_eq!(at(20, 0), 2.0);
        assert_eq!(at(30, 0), 2.0);
        assert!((at(5, 0) - 0.75).abs() < 1e-12, "bilinear between the cells");
        assert_eq!(at(20, 10), 0.0, "no-data does not burn");
        std::fs::write(dir.path().join("bad.asc"), text.replace("2.0", "20.0")).unwrap();
        let cfg = parse("nx = 31\nny = 31\nfuel = { model = \"raster\", path = \"bad.asc\" }").unwrap();
        let e = cfg.validate(dir.path()).unwrap_err().to_string();
        assert!(e.contains("bad.asc") && e.contains("multiplier 20"), "{e}");
    }

    #[test]
    fn the_documented_example_parses_and_validates() {
        let cfg = parse(
            r#"
            nx = 400
            ny = 400
            cell_m = 10.0
            ignition = { x_m = 2000.0, y_m = 2000.0, radius_m = 50.0 }
            spread = { model = "elliptical", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = 45.0 }
            "#,
        )
        .unwrap();
        let FireModel::Simulated { shape, ignitions, .. } = cfg.validate(Path::new(".")).unwrap() else {
            panic!("expected a simulated fire");
        };
        assert_eq!(ignitions.len(), 1);
        assert!((shape.head_mps - 1.33).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = parse("cell_m = -10.0").unwrap().validate(Path::new(".")).unwrap_err().to_string();
        assert!(e.contains("fire.cell_m") && e.contains("> 0"), "{e}");
        let e = parse("[numerics]\nreinit_every = 40").unwrap().validate(Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("fire.numerics.band_cells"), "{e}");
        let e = parse("[numerics]\nthreads = 1000").unwrap().validate(Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("fire.numerics.threads"), "{e}");
        let e = parse("ignition = { x_m = 9000.0, y_m = 10.0 }")
            .unwrap()
            .validate(Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("fire.ignition.x_m") && e.contains("outside"), "{e}");
        assert!(parse("spread = { model = \"isotropic\", rate = 1.0 }").is_err());
        assert!(parse("colour = 3").is_err());
        let e = parse("arrival = \"x.asc\"\nnx = 10").unwrap().validate(Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("fire.nx"));
        let e = parse("arrival = \"missing.asc\"").unwrap().validate(Path::new("/nonexistent")).unwrap_err();
        assert!(e.to_string().contains("missing.asc"), "{e}");
    }
}
