//! # fireswarm-fire
//!
//! A wildfire front as the zero level set of a signed distance `Phi(x, y, t)` (SPEC §2):
//! `Phi < 0` burned, `Phi > 0` unburned. The front spreads with `Phi_t + R(n) |grad Phi| = 0`,
//! `R` isotropic or the wind-driven ellipse of Anderson (1983); the solver is WENO5 +
//! Lax–Friedrichs + TVD Runge–Kutta on a narrow band, re-distanced periodically
//! ([`levelset`]). A [`FireHistory`] stores snapshots once per scenario and answers
//! `Phi`, `grad Phi` and the tangent at any point and time. A history can also be read from a
//! time-of-arrival raster, ESRI ASCII ([`asc`], FARSITE/FlamMap) or GeoTIFF ([`geotiff`],
//! ELMFIRE, pyretechnics, GDAL), and fronts exported as GeoJSON ([`export`]).
//!
//! This crate knows nothing of UAVs or learning.
//!
//! ```
//! use fireswarm_fire::{FireConfig, FireHistory};
//!
//! let cfg: FireConfig = toml::from_str(r#"
//!     nx = 80
//!     ny = 80
//!     cell_m = 10.0
//!     spread = { model = "isotropic", rate_mps = 1.0 }
//! "#).unwrap();
//! let model = cfg.validate(std::path::Path::new(".")).unwrap();
//! let history = FireHistory::compute(&model, &[0.0, 100.0], &mut |_| {});
//! // The 50 m ignition disk at the centre has grown to 150 m.
//! let s = history.sample(395.0 + 150.0, 395.0, 100.0);
//! assert!(s.phi_m.abs() < 1.0);
//! let stats = history.stats(1);
//! assert!((stats.head_m.unwrap() - 150.0).abs() < 1.0);
//! ```

pub mod asc;
pub mod config;
pub mod contour;
pub mod distance;
pub mod error;
pub mod export;
pub mod front_loop;
pub mod geotiff;
pub mod grid;
pub mod history;
pub mod levelset;
mod rate;
mod snapshot;
pub mod spread;

pub use config::{
    FireConfig, FireModel, Fuel, FuelConfig, Ignition, Ignitions, SpreadConfig, TimeUnit, WindShift,
};
pub use error::FireError;
pub use grid::Grid;
pub use history::{FireHistory, FireSample, FireStats, Reference};
pub use levelset::{LevelSet, NumericsConfig};
pub use snapshot::Redistancing;

/// A fingerprint of this crate's sources: what a history cached on disk is keyed by beside
/// its fire, so that a changed solver never reads an old one.
pub const SOURCE_FINGERPRINT: &str = env!("FIRESWARM_FIRE_SOURCE");
pub use spread::SpreadShape;
