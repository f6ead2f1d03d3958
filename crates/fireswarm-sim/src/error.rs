//! Errors of the simulation crate.

use std::path::PathBuf;

/// A refused configuration value: the file it came from, its dotted key and why. Every
/// crate's validation of a scenario or run configuration ends in this one type (the learner
/// and fire crates give the key and the reason; the loader that read the file adds it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: key `{key}`: {reason}")]
pub struct ConfigError {
    /// The file (`builtin:NAME`, or `--set` for an override); empty until the loader names it.
    pub file: String,
    /// Dotted key, e.g. `fire.cell_m`.
    pub key: String,
    /// Why it was refused.
    pub reason: String,
}

impl ConfigError {
    /// `key` refused for `reason`, in `file`.
    pub fn new(file: impl Into<String>, key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { file: file.into(), key: key.into(), reason: reason.into() }
    }

    /// `key` refused for `reason`; the file is named later ([`ConfigError::in_file`]).
    pub fn key(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::new("", key, reason)
    }

    /// The same refusal, in `file`.
    pub fn in_file(self, file: impl Into<String>) -> Self {
        Self { file: file.into(), ..self }
    }
}

/// What can go wrong loading a scenario or stepping the environment.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario file is not valid TOML of the expected shape, or a value is refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The scenario file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// No built-in scenario has this name.
    #[error("no scenario file or built-in scenario named `{0}` (built-ins: {1})")]
    UnknownScenario(String, String),
    /// An action holds NaN or an infinity.
    #[error("action of agent {agent}, component {component} ({name}), is not finite: {value}")]
    NonFiniteAction {
        /// Agent index.
        agent: usize,
        /// Component index in [a0, a1, v_d, K_phi, K_v].
        component: usize,
        /// Component name.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// `step` got a different number of actions than there are agents.
    #[error("expected {expected} actions, got {got}")]
    ActionCount {
        /// Number of agents.
        expected: usize,
        /// Number of actions given.
        got: usize,
    },
    /// `fly_first` asked for a fleet of a size the environment cannot fly.
    #[error("cannot fly {m} of the fleet's {n} UAVs: {reason}")]
    FleetSize {
        /// UAVs asked to fly.
        m: usize,
        /// The fleet's size.
        n: usize,
        /// Why not.
        reason: &'static str,
    },
    /// `select_fire` asked for a fire the environment does not have.
    #[error("{0}")]
    NoSuchFire(String),
    /// `step` was called after the episode ended, or before `reset`.
    #[error("the episode is over: call reset first")]
    EpisodeOver,
}
