//! Errors of the simulation crate.

use std::path::PathBuf;

/// What can go wrong loading a scenario or stepping the environment.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario file is not valid TOML of the expected shape, or a value is refused.
    #[error("{file}: key `{key}`: {reason}")]
    Scenario {
        /// The file (or `builtin:NAME`).
        file: String,
        /// Dotted key.
        key: String,
        /// Why.
        reason: String,
    },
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
    /// `step` was called after the episode ended, or before `reset`.
    #[error("the episode is over: call reset first")]
    EpisodeOver,
}
