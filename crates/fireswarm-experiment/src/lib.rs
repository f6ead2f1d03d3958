//! One fireswarm experiment, from its config to its run folder: the layer between the front
//! ends (the `fireswarm` command line, the Python package, the Flower app) and the crates
//! below (fire, sim, learn, and viz for the pictures).
//!
//! - [`Experiment`]: a run request checked and resolved (scenario, method, seed, learner
//!   sections) — [`Experiment::run`] trains, evaluates and writes the folder;
//! - [`config`]: the typed `[ddpg]`, `[train]`, `[federation]` sections for a method;
//! - [`train`], [`fleet_env`], [`policy`], [`evaluation`]: the training driver, the env adapter,
//!   the learned policy and the evaluation episodes;
//! - [`records`], [`files`], [`training_log`]: the run folder's typed records, file names and
//!   `metrics.csv` columns; with the `pictures` feature (on by default) the run's plots are
//!   drawn from those files by `fireswarm_viz`, and `replay` reads an episode back for the
//!   replay page and GIF.
//!
//! ```no_run
//! use fireswarm_experiment::{Experiment, Method, RunRequest, Summary};
//!
//! let request = RunRequest { seed: 1, episodes: Some(50), ..RunRequest::new("paper-3uav", Method::Weighted) };
//! let outcome = Experiment::load(&request)?.run("runs/demo".as_ref(), false, true)?;
//! println!("{:.1} m", outcome.summary.eval.tracking_error_m);
//! let again = Summary::read("runs/demo".as_ref())?; // the same record, to the bit
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! The learner backend is chosen in [`backend`] alone. Bad input is an [`InputError`]
//! (the command line's exit code 2), naming the file or flag, the key and the reason.

pub mod assign;
pub mod backend;
pub mod comparison;
pub mod config;
pub mod evaluation;
pub mod experiment;
pub mod files;
pub mod fire_cache;
pub mod fleet_env;
pub mod input;
pub mod keys;
pub mod method;
pub mod policy;
pub mod progress;
pub mod records;
#[cfg(feature = "pictures")]
pub mod replay;
pub mod rundir;
pub mod selection;
pub mod suite;
pub mod tensorboard;
pub mod train;
pub mod training_log;

pub use config::LearnConfig;
pub use experiment::{Experiment, RunOutcome, RunRequest};
pub use input::InputError;
pub use method::Method;
pub use records::{EvalRecord, Summary, Timing};
