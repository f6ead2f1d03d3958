//! Run folders written before `config.toml` and `summary.json` carried a format version
//! (committed fixtures, made by the binary of that time: a finished weighted run, and the same
//! run's staging folder as a kill after its second of four episodes would leave it) still
//! re-evaluate and resume.

use std::path::Path;

use fireswarm_experiment::{
    config::FORMAT,
    evaluation::EvalSummary,
    experiment::{reevaluate, EvalOptions},
    files, Experiment, Method, RunRequest, Summary,
};
use fireswarm_sim::EpisodeMetrics;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/before-format-version");

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// `eval` and `episodes` without the figures measured since the fixtures were written
/// (`spacing_cv_around`, which reads as 0 from them), after checking that they were measured.
fn as_of_the_fixtures(
    mut eval: EvalSummary,
    mut episodes: Vec<EpisodeMetrics>,
) -> (EvalSummary, Vec<EpisodeMetrics>) {
    assert!(eval.spacing_cv_around > 0.0, "measured today: {eval:?}");
    eval.spacing_cv_around = 0.0;
    episodes.iter_mut().for_each(|e| e.spacing_cv_around = 0.0);
    (eval, episodes)
}

/// The request the fixtures were made with (`fireswarm run paper-3uav --method weighted
/// --seed 11 --episodes 4 --set …`).
fn request() -> RunRequest {
    RunRequest {
        set: [
            "env.duration_s=60",
            "ddpg.warmup_steps=50",
            "ddpg.hidden=16",
            "eval.episodes=2",
            "train.checkpoint_every=2",
            "train.select=\"last\"",
        ]
        .map(String::from)
        .to_vec(),
        seed: 11,
        episodes: Some(4),
        ..RunRequest::new("paper-3uav", Method::Weighted)
    }
}

#[test]
fn an_old_run_folder_re_evaluates_to_its_summary() {
    let root = tempfile::tempdir().unwrap();
    let run = root.path().join("run");
    copy_dir(&Path::new(FIXTURES).join("run"), &run);
    let summary = Summary::read(&run).unwrap();
    let record = reevaluate(&run, &EvalOptions::default(), true).unwrap();
    assert_eq!(as_of_the_fixtures(record.eval, record.episodes), (summary.eval, summary.episodes));
}

#[test]
fn an_old_interrupted_run_resumes_to_the_uninterrupted_result() {
    let root = tempfile::tempdir().unwrap();
    copy_dir(&Path::new(FIXTURES).join("interrupted"), &root.path().join(".cut.partial-1"));
    let out = root.path().join("cut");
    let outcome = Experiment::load(&request()).unwrap().run(&out, true, true).unwrap();
    let whole = Summary::read(&Path::new(FIXTURES).join("run")).unwrap();
    assert_eq!(whole.format, 0, "the fixture was written before the format was recorded");
    let (eval, episodes) = as_of_the_fixtures(outcome.summary.eval, outcome.summary.episodes);
    assert_eq!(
        Summary { eval, episodes, ..outcome.summary },
        Summary { format: FORMAT, ..whole },
        "resumed from episode 2 of 4, as the uninterrupted run"
    );
    assert!(!root.path().join(".cut.partial-1").exists());
    let config = std::fs::read_to_string(out.join(files::CONFIG)).unwrap();
    assert!(config.starts_with(&format!("format = {FORMAT}\n")), "rewritten in today's format: {config}");

    // Another request is refused, saying why, and the interrupted run stays for a right one.
    copy_dir(&Path::new(FIXTURES).join("interrupted"), &root.path().join(".other.partial-1"));
    let mut other = request();
    other.episodes = Some(5);
    let e = Experiment::load(&other).unwrap().run(&root.path().join("other"), true, true).unwrap_err();
    assert!(e.to_string().contains("different configuration"), "{e}");
}

#[test]
fn a_folder_of_a_newer_format_is_refused_naming_both() {
    let root = tempfile::tempdir().unwrap();
    let run = root.path().join("run");
    copy_dir(&Path::new(FIXTURES).join("run"), &run);
    let config = std::fs::read_to_string(run.join(files::CONFIG)).unwrap();
    std::fs::write(run.join(files::CONFIG), format!("format = {}\n{config}", FORMAT + 1)).unwrap();
    let e = reevaluate(&run, &EvalOptions::default(), true).unwrap_err().to_string();
    assert!(e.contains("newer") && e.contains(&format!("up to {FORMAT}")), "{e}");
}
