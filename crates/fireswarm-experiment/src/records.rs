//! The typed records of a run folder: what `fireswarm run` writes and `compare`, `eval`,
//! `plot` (and a user's own code) read back. Reading refuses a missing, unreadable or
//! malformed file naming it and the reason; no value falls back to a silent default.

use std::path::Path;

use fireswarm_sim::metrics::EpisodeMetrics;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::{evaluation::EvalSummary, files, input::bad, Method};

/// `summary.json`: the evaluation of a run (SPEC §4 metrics), per episode and averaged.
/// Fields are in alphabetical order, as the file lists them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Desired spacing, metres, averaged over the evaluation episodes.
    pub d_des_m: f64,
    /// What the run does that the paper does not, in words.
    pub departures_from_paper: Vec<String>,
    /// Every evaluation episode.
    pub episodes: Vec<EpisodeMetrics>,
    /// Means over the episodes.
    pub eval: EvalSummary,
    /// The folder's format ([`crate::config::FORMAT`]; 0, or absent, for a folder written
    /// before the format was recorded).
    #[serde(default)]
    pub format: u32,
    /// The method flown.
    pub method: Method,
    /// Fleet size.
    pub n_uavs: usize,
    /// The scenario's name.
    pub scenario: String,
    /// The run's seed.
    pub seed: u64,
}

impl Summary {
    /// Refuses a summary written by a newer format than this build reads, naming both.
    pub fn check_format(&self, dir: &Path) -> anyhow::Result<()> {
        if self.format > crate::config::FORMAT {
            return Err(bad(format!(
                "{}: format {} is newer than this fireswarm reads (up to {}): use a newer build",
                dir.join(files::SUMMARY).display(),
                self.format,
                crate::config::FORMAT
            )));
        }
        Ok(())
    }
}

/// `timing.json`: where a run's time went (wall-clock seconds unless named CPU).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Agent-steps of the evaluation.
    pub agent_steps: usize,
    /// `agent_steps / evaluation_s`.
    pub agent_steps_per_s: f64,
    /// Evaluation.
    pub evaluation_s: f64,
    /// Computing the fire history (near 0 when the fire cache had it).
    pub fire_history_s: f64,
    /// CPU time of this process's training (of this attempt only, after a resume).
    pub training_cpu_s: f64,
    /// Environment steps trained (0 for the geometric controller).
    pub training_env_steps: usize,
    /// Training.
    pub training_s: f64,
    /// Distinct fires training flew, model selection's validation fires included (computed
    /// when first flown; 0 on a scenario's one fire, whose cost is `fire_history_s`).
    #[serde(default)]
    pub training_fires: usize,
    /// Seconds spent computing them, inside `training_s`: their solves, and the distances
    /// their snapshots computed when first read.
    #[serde(default)]
    pub training_fires_s: f64,
}

/// `eval.json`: `fireswarm eval`'s re-evaluation of a saved run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalRecord {
    /// Every evaluation episode.
    pub episodes: Vec<EpisodeMetrics>,
    /// Means over the episodes.
    pub eval: EvalSummary,
    /// The method flown.
    pub method: Method,
    /// The evaluation seed.
    pub seed: u64,
    /// The learners flown: their checkpoint, relative to the run folder (none for the
    /// geometric controller).
    #[serde(default)]
    pub learners: Option<String>,
    /// The `--set` overrides flown (the fire, the fleet's start), if any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
}

/// One line of `federation.jsonl`, as far as the tables read it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RoundBytes {
    /// Parameter bytes exchanged in the round.
    pub bytes: f64,
}

macro_rules! record_file {
    ($t:ty, $name:expr) => {
        impl $t {
            /// The file's name in a run folder.
            pub const FILE: &'static str = $name;

            /// Reads it from run folder `dir`.
            pub fn read(dir: &Path) -> anyhow::Result<Self> {
                read_json(&dir.join(Self::FILE))
            }

            /// Writes it into `dir`, whole or not at all.
            pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
                write_json(&dir.join(Self::FILE), self)
            }
        }
    };
}

record_file!(Summary, files::SUMMARY);
record_file!(Timing, files::TIMING);
record_file!(EvalRecord, files::EVAL);

/// A JSON record, refused as bad input naming the file and what is wrong.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// Writes `value` as pretty JSON through a temporary file and a rename. Keys are sorted (the
/// files' layout since they were first written).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    write_atomic(path, &serde_json::to_vec_pretty(&serde_json::to_value(value)?)?)
}

/// Writes `bytes` to `path` whole or not at all: a temporary file beside it (`PATH.tmp`),
/// then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| anyhow::anyhow!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

/// Parameter bytes of every federation round in run folder `dir` (none without federation).
pub fn round_bytes(dir: &Path) -> anyhow::Result<Vec<f64>> {
    let path = dir.join(files::FEDERATION);
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    text.lines()
        .enumerate()
        .map(|(k, line)| {
            serde_json::from_str::<RoundBytes>(line)
                .map(|r| r.bytes)
                .map_err(|e| bad(format!("{}: line {}: {e}", path.display(), k + 1)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_summary_reads_back_what_was_written_with_a_single_uav_null() {
        let dir = tempfile::tempdir().unwrap();
        let m = EpisodeMetrics {
            steps: 3,
            returns: vec![-1.0],
            team_return: -1.0,
            pair_distances_m: vec![],
            spacing_mean_m: 0.0,
            spacing_std_m: 0.0,
            spacing_cv: 0.0,
            spacing_cv_around: 0.0,
            d_des_m: 100.0,
            tracking_error_m: 2.0,
            burned_fraction: 0.0,
            coverage: 0.5,
            near_misses: 0,
            min_separation_m: f64::INFINITY,
            avoided_steps: 0,
            event: None,
        };
        let s = Summary {
            d_des_m: 100.0,
            departures_from_paper: vec![],
            eval: crate::evaluation::summarise(std::slice::from_ref(&m), 1),
            episodes: vec![m],
            format: crate::config::FORMAT,
            method: Method::Geometric,
            n_uavs: 1,
            scenario: "one".into(),
            seed: 7,
        };
        s.write(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(files::SUMMARY)).unwrap();
        assert!(text.contains("\"min_separation_m\": null"), "{text}");
        assert_eq!(Summary::read(dir.path()).unwrap(), s);
    }

    #[test]
    fn a_truncated_or_missing_record_is_bad_input_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let e = Timing::read(dir.path()).unwrap_err();
        assert!(e.downcast_ref::<crate::InputError>().is_some() && e.to_string().contains("timing.json"));
        std::fs::write(dir.path().join(files::TIMING), "{\"agent_steps\": 3").unwrap();
        let e = Timing::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("timing.json") && e.contains("EOF"), "{e}");
        std::fs::write(dir.path().join(files::TIMING), "{\"agent_steps\": 3}").unwrap();
        let e = Timing::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("missing field"), "{e}");
    }
}
