//! The names of the files in run and comparison folders, in one place (docs/getting-started.md, "The run folder").

/// The resolved scenario, every default written out (written first).
pub const CONFIG: &str = "config.toml";
/// The evaluation: [`crate::records::Summary`].
pub const SUMMARY: &str = "summary.json";
/// Wall and CPU times: [`crate::records::Timing`].
pub const TIMING: &str = "timing.json";
/// Every evaluation step of every UAV (`fireswarm_sim::rollout::TrajectoryRow`).
pub const TRAJECTORIES: &str = "trajectories.csv";
/// Fire fronts at six times of the episode (GeoJSON).
pub const FRONTS: &str = "fronts.geojson";
/// `fireswarm fire --out`'s front statistics at every snapshot.
pub const FIRE_STATS: &str = "stats.json";
/// One row per training episode ([`crate::training_log::columns`]).
pub const METRICS: &str = "metrics.csv";
/// One line per federation round.
pub const FEDERATION: &str = "federation.jsonl";
/// The TensorBoard event file (further ones after a resume get a numeric suffix).
pub const EVENTS: &str = "events.out.tfevents.fireswarm";
/// The learners' last checkpoint, relative to the run folder.
pub const CHECKPOINT: &str = "checkpoints/latest.safetensors";
/// The learners `train.select = "validation"` kept, relative to the run folder (what the
/// run and `fireswarm eval` evaluate when it exists).
pub const SELECTED: &str = "checkpoints/selected.safetensors";
/// One row per validation of `train.select = "validation"`.
pub const VALIDATION: &str = "validation.csv";
/// `fireswarm eval`'s re-evaluation: [`crate::records::EvalRecord`].
pub const EVAL: &str = "eval.json";
/// A comparison's request (what `--resume` must match).
pub const COMPARE: &str = "compare.json";
/// A comparison's table over seeds, as JSON and as markdown.
pub const RESULTS_JSON: &str = "results.json";
/// See [`RESULTS_JSON`].
pub const RESULTS_MD: &str = "results.md";
/// A comparison's run folders.
pub const RUNS: &str = "runs";

/// Every name above by its constant's name in lower case (`summary` for [`SUMMARY`]): what
/// the Python package reads instead of spelling the names again.
pub const ALL: [(&str, &str); 17] = [
    ("config", CONFIG),
    ("summary", SUMMARY),
    ("timing", TIMING),
    ("trajectories", TRAJECTORIES),
    ("fronts", FRONTS),
    ("fire_stats", FIRE_STATS),
    ("metrics", METRICS),
    ("federation", FEDERATION),
    ("events", EVENTS),
    ("checkpoint", CHECKPOINT),
    ("selected", SELECTED),
    ("validation", VALIDATION),
    ("eval", EVAL),
    ("compare", COMPARE),
    ("results_json", RESULTS_JSON),
    ("results_md", RESULTS_MD),
    ("runs", RUNS),
];

/// The files of run folder `dir` its pictures are drawn from.
#[cfg(feature = "pictures")]
pub fn pictures_of(dir: &std::path::Path) -> fireswarm_viz::plots::RunFiles {
    fireswarm_viz::plots::RunFiles {
        fronts: dir.join(FRONTS),
        trajectories: dir.join(TRAJECTORIES),
        metrics: Some(dir.join(METRICS)),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_name_is_listed_once() {
        let text = include_str!("files.rs");
        let consts = text.lines().filter(|l| l.starts_with("pub const ") && l.contains(": &str =")).count();
        assert_eq!(consts, super::ALL.len(), "a file name constant missing from ALL");
        let mut names: Vec<&str> = super::ALL.iter().map(|e| e.1).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), super::ALL.len());
    }
}
