//! The library alone, without the command line: a request becomes a run folder whose typed
//! records read back, the same seed gives the same run, and bad input writes nothing.

use fireswarm_experiment::{files, Experiment, InputError, Method, RunRequest, Summary, Timing};

/// A short weighted FL-DDPG run on the 3-UAV built-in: two 60-step training episodes.
fn tiny(seed: u64) -> RunRequest {
    RunRequest {
        set: vec!["env.duration_s=60".into(), "ddpg.warmup_steps=50".into()],
        seed,
        episodes: Some(2),
        eval_episodes: Some(1),
        ..RunRequest::new("paper-3uav", Method::Weighted)
    }
}

#[test]
fn a_request_trains_evaluates_and_leaves_a_folder_whose_records_read_back() {
    let root = tempfile::tempdir().unwrap();
    let experiment = Experiment::load(&tiny(3)).unwrap();
    assert_eq!(experiment.learn.unwrap().train.episodes, 2, "--episodes is a typed field");
    let out = root.path().join("run");
    let outcome = experiment.run(&out, false, true).unwrap();
    assert_eq!(outcome.dir, out);
    for f in
        [files::CONFIG, files::SUMMARY, files::TIMING, files::TRAJECTORIES, files::FRONTS, files::METRICS]
    {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert!(out.join(files::FEDERATION).is_file() && out.join(files::CHECKPOINT).is_file());
    let summary = Summary::read(&out).unwrap();
    assert_eq!(summary, outcome.summary);
    assert_eq!(
        (summary.method, summary.seed, summary.n_uavs, summary.episodes.len()),
        (Method::Weighted, 3, 3, 1)
    );
    assert_eq!(Timing::read(&out).unwrap().training_env_steps, 120);

    // The same seed again: the same evaluation (training included), to the bit.
    let again = Experiment::load(&tiny(3)).unwrap().run(&root.path().join("again"), false, true).unwrap();
    assert_eq!(again.summary, summary);
}

#[test]
fn validation_keeps_the_best_learners_and_eval_flies_them() {
    let root = tempfile::tempdir().unwrap();
    let mut request = RunRequest { episodes: Some(4), ..tiny(5) };
    request.set.extend(
        [
            "train.select=\"validation\"",
            "train.validate_every=2",
            "train.validate_from=0.25",
            "train.validate_episodes=1",
        ]
        .map(String::from),
    );
    let out = root.path().join("run");
    let outcome = Experiment::load(&request).unwrap().run(&out, false, true).unwrap();
    let csv = std::fs::read_to_string(out.join(files::VALIDATION)).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    // From episode 1 (a quarter of 4) on, every second episode, and after the last.
    assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), ["2", "4"], "{csv}");
    assert_eq!(rows[0][6], "1", "the first validation is the best so far: {csv}");
    assert!(out.join(files::SELECTED).is_file());
    assert!(
        outcome.summary.departures_from_paper.iter().any(|d| d.contains("validation")),
        "{:?}",
        outcome.summary.departures_from_paper
    );
    // `fireswarm eval` flies the learners the run evaluated: the selected ones.
    let record = fireswarm_experiment::experiment::reevaluate(&out, None, None, false, true).unwrap();
    assert_eq!(record.eval, outcome.summary.eval);
    assert_eq!(record.learners.as_deref(), Some(files::SELECTED));
    // `--last` flies the last learners: what the run flies without its selection.
    let last = fireswarm_experiment::experiment::reevaluate(&out, None, None, true, true).unwrap();
    assert_eq!(last.learners.as_deref(), Some(files::CHECKPOINT));
    std::fs::remove_file(out.join(files::SELECTED)).unwrap();
    let unselected = fireswarm_experiment::experiment::reevaluate(&out, None, None, false, true).unwrap();
    assert_eq!(last.episodes, unselected.episodes);
    // Bad values name their key.
    let mut bad = tiny(5);
    bad.set.push("train.validate_from=1.5".into());
    let e = Experiment::load(&bad).unwrap_err();
    assert!(e.to_string().contains("train.validate_from"), "{e}");
}

#[test]
fn a_key_that_conflicts_with_the_method_is_bad_input_and_writes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let mut request = tiny(0);
    request.set.push("federation.rule=fedavg".into());
    let e = Experiment::load(&request).unwrap_err();
    assert!(e.downcast_ref::<InputError>().is_some(), "{e}");
    assert!(e.to_string().contains("federation.rule"), "{e}");
    let e = Experiment::load(&RunRequest { episodes: Some(0), ..tiny(0) }).unwrap_err();
    assert!(e.to_string().contains("--episodes"), "{e}");
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0);
}

#[test]
fn a_geometric_run_has_no_learner_sections() {
    let request = RunRequest { eval_episodes: Some(1), ..RunRequest::new("paper-3uav", Method::Geometric) };
    let e = Experiment::load(&request).unwrap();
    assert!(e.learn.is_none());
    let toml = e.scenario.to_toml();
    assert!(
        !toml.contains("[ddpg]") && !toml.contains("[train]") && !toml.contains("[federation]"),
        "{toml}"
    );
}

#[test]
fn a_comparison_runs_in_process_and_tabulates_over_seeds() {
    use fireswarm_experiment::comparison::{compare, CompareRequest, Job};
    let root = tempfile::tempdir().unwrap();
    let request = CompareRequest {
        scenario: "paper-3uav".into(),
        set: vec!["env.duration_s=40".into(), "eval.episodes=1".into(), "ddpg.warmup_steps=20".into()],
        methods: vec![Method::Geometric, Method::Ddpg],
        seeds: 2,
        first_seed: 5,
        episodes: Some(1),
        jobs: Some(2),
        variants: Vec::new(),
        out: Some(root.path().join("cmp")),
        resume: false,
        quiet: true,
    };
    // The runner a Python front end would give: the library's own run, in this process.
    let runner = |job: &Job| {
        Experiment::load(&job.run)
            .and_then(|e| e.run(&job.dir, job.resume, true))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let out = compare(&request, &runner).unwrap();
    let text = std::fs::read_to_string(out.join(files::RESULTS_JSON)).unwrap();
    let results: serde_json::Value = serde_json::from_str(&text).unwrap();
    // `resume` on the finished comparison re-tabulates from its runs without flying any.
    let again = CompareRequest { resume: true, ..request.clone() };
    let no_runs = |job: &Job| -> Result<(), String> { Err(format!("flew {:?} again", job.dir)) };
    compare(&again, &no_runs).unwrap();
    assert_eq!(std::fs::read_to_string(out.join(files::RESULTS_JSON)).unwrap(), text);
    assert_eq!(results["seeds"], serde_json::json!([5, 6]));
    assert_eq!(results["runs"].as_array().unwrap().len(), 4);
    let ddpg = Summary::read(&out.join(files::RUNS).join("ddpg-seed6")).unwrap();
    assert_eq!((ddpg.method, ddpg.seed), (Method::Ddpg, 6));
    assert!(std::fs::read_to_string(out.join(files::RESULTS_MD)).unwrap().contains("| ddpg |"));
}
