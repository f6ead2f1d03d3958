//! Run folders written before `config.toml` and `summary.json` carried a format version
//! (committed fixtures, made by the binary of that time: a finished weighted run, and the same
//! run's staging folder as a kill after its second of four episodes would leave it) still
//! re-evaluate and resume.

use std::path::Path;

use fireswarm_experiment::{experiment::reevaluate, Experiment, Method, RunRequest, Summary};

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
    let record = reevaluate(&run, None, None, false, true).unwrap();
    assert_eq!(record.eval, summary.eval);
    assert_eq!(record.episodes, summary.episodes);
}

#[test]
fn an_old_interrupted_run_resumes_to_the_uninterrupted_result() {
    let root = tempfile::tempdir().unwrap();
    copy_dir(&Path::new(FIXTURES).join("interrupted"), &root.path().join(".cut.partial-1"));
    let out = root.path().join("cut");
    let outcome = Experiment::load(&request()).unwrap().run(&out, true, true).unwrap();
    let whole = Summary::read(&Path::new(FIXTURES).join("run")).unwrap();
    assert_eq!(outcome.summary, whole, "resumed from episode 2 of 4, as the uninterrupted run");
    assert!(!root.path().join(".cut.partial-1").exists());
}
