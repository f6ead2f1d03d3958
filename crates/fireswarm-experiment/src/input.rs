//! Bad input: refused before any work starts, exit code 2.

use std::fmt;

use fireswarm_sim::ConfigError;

/// An error in what the user gave (scenario, flag, folder), not in the work itself.
#[derive(Debug)]
pub enum InputError {
    /// A configuration value refused: file, key and reason (every crate's validation of a
    /// scenario or run configuration ends here).
    Config(ConfigError),
    /// Anything else: a flag, a folder, a file that cannot be read.
    Other(String),
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::Config(e) => e.fmt(f),
            InputError::Other(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for InputError {}

/// Wraps any displayable error as an [`InputError`].
pub fn bad(e: impl fmt::Display) -> anyhow::Error {
    anyhow::Error::new(InputError::Other(e.to_string()))
}

/// A refused configuration value as an [`InputError`].
pub fn invalid(e: ConfigError) -> anyhow::Error {
    anyhow::Error::new(InputError::Config(e))
}
