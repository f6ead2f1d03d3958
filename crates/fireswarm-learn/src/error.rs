//! Errors of the learning crate.

/// What can go wrong in a learner.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// The tensor backend failed.
    #[error("tensor backend: {0}")]
    Backend(#[from] candle_core::Error),
    /// A restored tensor is missing, of the wrong shape, or not finite.
    #[error("tensor `{name}`: {reason}")]
    BadTensor {
        /// Its name.
        name: String,
        /// Why it was refused.
        reason: String,
    },
    /// Inputs of the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Length {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A checkpoint file could not be written or read.
    #[error("checkpoint {}: {reason}", path.display())]
    Checkpoint {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
    /// A setting that does not fit the learner (e.g. a scope naming a missing head).
    #[error("{key}: {reason}")]
    Config {
        /// The setting.
        key: String,
        /// Why it was refused.
        reason: String,
    },
    /// The environment refused a step.
    #[error("environment: {0}")]
    Env(String),
}
