//! Run folders written before `config.toml` and `summary.json` carried a format version
//! (committed fixtures, made by the binary of that time: a finished weighted run, and the same
//! run's staging folder as a kill after its second of four episodes would leave it) still
//! re-evaluate and resume.
//!
//! The fixtures' figures were computed on the fire of their time. Since the fire's snapshots are
//! re-distanced on demand (exact nearest-segment distances where the fleet reads them, issue 41)
//! Φ moved by up to 0.14 m where UAVs fly, so today's figures match theirs to a relative 1e-3
//! (the largest gap: 1.9e-4, a spacing CV), not to the bit; every count, flag and string still
//! matches exactly. The bits of today's runs are pinned by `golden.rs`.

use std::path::Path;

use fireswarm_experiment::{
    config::FORMAT,
    evaluation::EvalSummary,
    experiment::{reevaluate, EvalOptions},
    files, Experiment, Method, RunRequest, Summary,
};
use fireswarm_sim::EpisodeMetrics;
use serde::Serialize;
use serde_json::Value;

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

/// Relative agreement of a figure computed today with the fixture's (see the module doc).
const FIXTURE_FIGURES_TOLERANCE: f64 = 1e-3;

/// Whether `today` matches `fixture`: the same shape and every string, flag and integer
/// equal; floating-point figures within [`FIXTURE_FIGURES_TOLERANCE`]. The first difference, by
/// its path, when not.
fn differs(today: &Value, fixture: &Value, path: &str) -> Option<String> {
    match (today, fixture) {
        (Value::Number(a), Value::Number(b)) if a.is_f64() || b.is_f64() => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let scale = a.abs().max(b.abs()).max(1e-9);
            ((a - b).abs() > FIXTURE_FIGURES_TOLERANCE * scale).then(|| format!("{path}: {a} against {b}"))
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            a.iter().zip(b).enumerate().find_map(|(i, (a, b))| differs(a, b, &format!("{path}[{i}]")))
        }
        (Value::Object(a), Value::Object(b)) if a.len() == b.len() => {
            a.iter().find_map(|(k, v)| match b.get(k) {
                Some(w) => differs(v, w, &format!("{path}.{k}")),
                None => Some(format!("{path}.{k}: absent from the fixture")),
            })
        }
        _ => (today != fixture).then(|| format!("{path}: {today} against {fixture}")),
    }
}

fn assert_matches_fixture(today: &impl Serialize, fixture: &impl Serialize, what: &str) {
    let (today, fixture) = (serde_json::to_value(today).unwrap(), serde_json::to_value(fixture).unwrap());
    if let Some(difference) = differs(&today, &fixture, "") {
        panic!("{what}: {difference}");
    }
}

#[test]
fn the_fixture_comparison_sees_a_figure_move_and_a_count_change() {
    let figures = serde_json::json!({"reward": -512818.1, "near_misses": 0, "event": null});
    assert_eq!(
        differs(&figures, &serde_json::json!({"reward": -512819.3, "near_misses": 0, "event": null}), ""),
        None
    );
    assert!(differs(
        &figures,
        &serde_json::json!({"reward": -513818.1, "near_misses": 0, "event": null}),
        ""
    )
    .is_some());
    assert!(differs(
        &figures,
        &serde_json::json!({"reward": -512818.1, "near_misses": 1, "event": null}),
        ""
    )
    .is_some());
    assert!(differs(
        &figures,
        &serde_json::json!({"reward": -512818.1, "near_misses": 0, "event": "left"}),
        ""
    )
    .is_some());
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
    assert_matches_fixture(
        &as_of_the_fixtures(record.eval, record.episodes),
        &(summary.eval, summary.episodes),
        "re-evaluated",
    );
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
    assert_matches_fixture(
        &Summary { eval, episodes, ..outcome.summary },
        &Summary { format: FORMAT, ..whole },
        "resumed from episode 2 of 4, as the uninterrupted run",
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
