//! Bad input: refused before any work starts, exit code 2.

use std::fmt;

/// An error in what the user gave (scenario, flag, folder), not in the work itself.
#[derive(Debug)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Wraps any displayable error as an [`InputError`].
pub fn bad(e: impl fmt::Display) -> anyhow::Error {
    anyhow::Error::new(InputError(e.to_string()))
}

/// Loads a scenario (file or built-in) with `--set` overrides; any refusal is bad input.
pub fn scenario(spec: &str, set: &[String]) -> anyhow::Result<fireswarm_sim::Scenario> {
    fireswarm_sim::Scenario::load(spec, set).map_err(bad)
}
