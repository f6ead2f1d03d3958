//! Errors of the fire crate.

use std::path::PathBuf;

/// What can go wrong when setting up or importing a fire.
#[derive(Debug, thiserror::Error)]
pub enum FireError {
    /// A configuration value is out of range or inconsistent.
    #[error("key `{key}`: {reason}")]
    Config {
        /// Dotted key, e.g. `fire.cell_m`.
        key: String,
        /// Why the value was refused.
        reason: String,
    },
    /// A time-of-arrival raster could not be read or makes no sense.
    #[error("raster {}{}: {reason}", path.display(), line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Raster {
        /// The raster file.
        path: PathBuf,
        /// 1-based line of the problem, when known.
        line: Option<usize>,
        /// Why it was refused.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl FireError {
    pub(crate) fn config(key: &str, reason: impl Into<String>) -> Self {
        Self::Config { key: key.to_string(), reason: reason.into() }
    }
}
