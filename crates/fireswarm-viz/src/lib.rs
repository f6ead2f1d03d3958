//! The pictures of fireswarm, drawn from a run's data — never from live state — so that every
//! picture can be drawn again from a run folder: the static plots (PNG + SVG: trajectories
//! over the fronts, speed and heading profiles, normalised cumulative rewards, bars with 95 %
//! intervals), the training curves (one run's diagnostics, bands over seeds), the replay web
//! page, the replay GIF, and single frames (the Python environment's `rgb_array`).
//!
//! - [`style`]: colours, font, axes and lines every chart shares;
//! - [`plots`] and [`curves`]: the static pictures;
//! - [`frame`]: one RGB picture of the world; [`replay`]: the page; [`animation`]: the GIF.
//!
//! Nothing here trains, flies or names a run folder's files: the experiment crate reads the
//! folder and hands the data (or the files' paths) over.

pub mod animation;
pub mod curves;
pub mod frame;
pub mod plots;
pub mod replay;
pub mod style;
