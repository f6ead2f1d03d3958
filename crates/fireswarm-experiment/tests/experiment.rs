//! The library alone, without the command line: a request becomes a run folder whose typed
//! records read back, the same seed gives the same run, and bad input writes nothing.

use fireswarm_experiment::{
    experiment::EvalOptions, files, Experiment, InputError, Method, RunRequest, Summary, Timing,
};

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
    assert_eq!(experiment.learn.as_ref().unwrap().train.episodes, 2, "--episodes is a typed field");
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
fn every_robust_rule_trains_a_fleet_and_logs_what_it_did_with_each_upload() {
    let root = tempfile::tempdir().unwrap();
    for method in [Method::Median, Method::TrimmedMean, Method::Krum] {
        let mut request = RunRequest { method, ..tiny(3) };
        request.set.push("federation.krum_f=0".into());
        let out = root.path().join(method.name());
        let outcome = Experiment::load(&request).unwrap().run(&out, false, true).unwrap();
        assert_eq!(outcome.summary.method, method);
        let log = std::fs::read_to_string(out.join(files::FEDERATION)).unwrap();
        let rounds: Vec<serde_json::Value> = log.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(rounds.len(), 2, "{log}");
        for r in &rounds {
            let weights: Vec<f64> =
                r["weights"].as_array().unwrap().iter().map(|w| w.as_f64().unwrap()).collect();
            assert!((weights.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{method}: {r}");
            assert_eq!(r["scores"].is_array(), method == Method::Krum, "{method}: {r}");
            assert!(r["skipped"].is_null(), "{method}: {r}");
        }
    }
}

#[test]
fn faulty_clients_under_a_method_without_a_server_are_named_as_ignored() {
    for (method, ignored) in
        [(Method::Geometric, true), (Method::Ddpg, true), (Method::Shared, true), (Method::Fedavg, false)]
    {
        let mut request = RunRequest { method, ..tiny(3) };
        request.set.push("federation.faulty=[{agent=1, kind=\"random\"}]".into());
        let experiment = Experiment::load(&request).unwrap();
        let named = experiment.unused.iter().any(|u| u.contains("federation.faulty ignored"));
        assert_eq!(named, ignored, "{method}: {:?}", experiment.unused);
    }
    assert!(Experiment::load(&RunRequest { method: Method::Ddpg, ..tiny(3) }).unwrap().unused.is_empty());
}

#[test]
fn a_uav_with_a_bad_position_fix_reports_its_own_deviation_and_verified_weights_see_the_true_one() {
    let root = tempfile::tempdir().unwrap();
    let inputs = |name: &str, extra: &[&str]| {
        let mut request = tiny(3);
        request.set.extend(extra.iter().map(|s| s.to_string()));
        let out = root.path().join(name);
        Experiment::load(&request).unwrap().run(&out, false, true).unwrap();
        let log = std::fs::read_to_string(out.join(files::FEDERATION)).unwrap();
        log.lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["inputs"].clone())
            .collect::<Vec<_>>()
    };
    let bad_fix = "fleet.uav=[{agent=1, position_bias_m=60, position_noise_m=10}]";
    let reported = inputs("reported", &[bad_fix]);
    let verified = inputs("verified", &[bad_fix, "federation.deviation=\"verified\""]);
    // The first round's inputs are of the same flight (nothing federated yet): UAV 1 and its
    // two neighbours measure distances to its believed position, the world the true ones.
    let (r, v) = (&reported[0], &verified[0]);
    assert_ne!(r[1], v[1], "{r} vs {v}");
    // Without sensing errors the two are the same run.
    assert_eq!(inputs("clean", &[]), inputs("clean-verified", &["federation.deviation=\"verified\""]));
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
    let record = fireswarm_experiment::experiment::reevaluate(&out, &EvalOptions::default(), true).unwrap();
    assert_eq!(record.eval, outcome.summary.eval);
    assert_eq!(record.learners.as_deref(), Some(files::SELECTED));
    // `--last` flies the last learners: what the run flies without its selection.
    let last = fireswarm_experiment::experiment::reevaluate(
        &out,
        &EvalOptions { last: true, ..EvalOptions::default() },
        true,
    )
    .unwrap();
    assert_eq!(last.learners.as_deref(), Some(files::CHECKPOINT));
    std::fs::remove_file(out.join(files::SELECTED)).unwrap();
    let unselected =
        fireswarm_experiment::experiment::reevaluate(&out, &EvalOptions::default(), true).unwrap();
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
        suite: None,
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

/// A short weighted run on `wildfires-5uav` (a coarse grid, one-minute episodes) whose
/// training pool holds three fires.
fn drawn(seed: u64) -> RunRequest {
    RunRequest {
        set: [
            "fire.nx=200",
            "fire.ny=200",
            "fire.cell_m=20.0",
            "env.duration_s=60",
            "draw.pool=3",
            "ddpg.warmup_steps=50",
        ]
        .map(String::from)
        .to_vec(),
        seed,
        episodes: Some(4),
        eval_episodes: Some(2),
        ..RunRequest::new("wildfires-5uav", Method::Weighted)
    }
}

#[test]
fn training_on_drawn_fires_flies_the_whole_pool_and_repeats_itself() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("run");
    let outcome = Experiment::load(&drawn(2)).unwrap().run(&out, false, true).unwrap();
    let timing = Timing::read(&out).unwrap();
    assert_eq!(
        timing.training_fires, 6,
        "four episodes on a pool of three fires, and model selection's three validation fires"
    );
    assert!(timing.training_fires_s > 0.0);
    // Each evaluation episode on its own fire: the fronts differ, so the spacings do.
    let d: Vec<f64> = outcome.summary.episodes.iter().map(|m| m.d_des_m).collect();
    assert_ne!(d[0], d[1]);
    let again = Experiment::load(&drawn(2)).unwrap().run(&root.path().join("again"), false, true).unwrap();
    assert_eq!(again.summary, outcome.summary, "the same seed, the same fires and run");
    let other = Experiment::load(&drawn(3)).unwrap().run(&root.path().join("other"), false, true).unwrap();
    assert_ne!(other.summary.episodes[0].d_des_m, d[0], "another seed, other fires");
}

#[test]
fn eval_set_flies_another_fire_and_refuses_what_would_change_the_learners() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("run");
    let outcome = Experiment::load(&tiny(4)).unwrap().run(&out, false, true).unwrap();
    let eval = |set: &[&str]| {
        let opts = EvalOptions { set: set.iter().map(|s| s.to_string()).collect(), ..EvalOptions::default() };
        fireswarm_experiment::experiment::reevaluate(&out, &opts, true)
    };
    // Its own fire again: the run's evaluation.
    assert_eq!(eval(&[]).unwrap().episodes, outcome.summary.episodes);
    // The same learners on another fire and start.
    let other = eval(&["fire.spread.wind_deg=200.0", "fleet.start_y_m=1600.0"]).unwrap();
    assert_ne!(other.episodes, outcome.summary.episodes);
    assert_eq!(other.set.len(), 2, "eval.json names what it changed");
    for (key, why) in [
        ("fleet.n_uavs=5", "trained with 3 UAVs"),
        ("env.extra_obs=[]", "learners' shapes"),
        ("env.neighbour_obs=\"ring\"", "learners' shapes"),
        ("ddpg.tau=0.1", "learner setting"),
        ("uav.v_max_mps=30.0", "copy the run folder"),
    ] {
        let e = eval(&[key]).unwrap_err().to_string();
        assert!(e.contains(key.split('=').next().unwrap()) && e.contains(why), "{key}: {e}");
    }
}

#[test]
fn learners_that_observe_their_ring_neighbours_fly_any_fleet_size() {
    let root = tempfile::tempdir().unwrap();
    let eval = |dir: &std::path::Path, set: &[&str]| {
        let opts = EvalOptions { set: set.iter().map(|s| s.to_string()).collect(), ..EvalOptions::default() };
        fireswarm_experiment::experiment::reevaluate(dir, &opts, true).unwrap()
    };
    for method in [Method::Ddpg, Method::Shared] {
        let mut request = RunRequest { method, ..tiny(6) };
        request.set.push("env.neighbour_obs=\"ring\"".into());
        if method == Method::Shared {
            // Learners train on the whole fleet.
            let mut with_roster = request.clone();
            with_roster.set.push("roster=[{agent = 1, leave_s = 30.0}]".into());
            let Err(e) = Experiment::load(&with_roster) else { panic!("a roster in training is refused") };
            let e = e.to_string();
            assert!(e.contains("roster") && e.contains("fireswarm eval"), "{e}");
        }
        let out = root.path().join(method.name());
        let outcome = Experiment::load(&request).unwrap().run(&out, false, true).unwrap();
        // Its own fleet: the run's evaluation; each UAV its own learner whatever the rule.
        assert_eq!(eval(&out, &[]).episodes, outcome.summary.episodes);
        for m in [1, 2, 5] {
            let r = eval(&out, &[&format!("fleet.n_uavs={m}")]);
            assert_eq!(r.episodes[0].returns.len(), m, "{method}: {m} UAVs flown");
            assert!(r.eval.tracking_error_m.is_finite());
        }
        // A UAV leaving mid-episode, flown by the trained fleet.
        let leave = eval(&out, &["roster=[{agent = 1, leave_s = 30.0}]"]);
        assert_ne!(leave.episodes, outcome.summary.episodes);
        assert_eq!(leave.episodes[0].returns.len(), 3);
        let cyclic = eval(&out, &["fleet.n_uavs=5"]);
        let mean = eval(&out, &["fleet.n_uavs=5", "eval.assign=\"mean\""]);
        if method == Method::Shared {
            assert_eq!(mean.episodes, cyclic.episodes, "one shared network: the mean is itself");
        } else {
            assert_ne!(mean.episodes, cyclic.episodes, "the mean of three networks is another one");
        }
    }
}

#[test]
fn a_shared_policy_trains_on_fleet_sizes_drawn_per_episode() {
    let root = tempfile::tempdir().unwrap();
    let request = |method: Method, extra: &[&str]| {
        let mut r = RunRequest { method, episodes: Some(6), ..tiny(8) };
        r.set.extend(["fleet.n_uavs=6", "fleet.spacing_m=40.0", "train.fleet_sizes=[2,6]"].map(String::from));
        r.set.extend(extra.iter().map(|s| s.to_string()));
        r
    };
    let ring = "env.neighbour_obs=\"ring\"";
    let out = root.path().join("run");
    let outcome =
        Experiment::load(&request(Method::Shared, &[ring])).unwrap().run(&out, false, true).unwrap();
    // metrics.csv: the UAVs out of flight in an episode earn nothing; the rest do.
    let csv = std::fs::read_to_string(out.join(files::METRICS)).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let returns: Vec<usize> =
        (1..=6).map(|k| header.iter().position(|c| *c == format!("return_uav{k}")).unwrap()).collect();
    let mut sizes = Vec::new();
    for line in csv.lines().skip(1) {
        let cells: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let flying = returns.iter().take_while(|&&c| cells[c] != 0.0).count();
        assert!((2..=6).contains(&flying), "{line}");
        assert!(returns[flying..].iter().all(|&c| cells[c] == 0.0), "the first M fly: {line}");
        sizes.push(flying);
    }
    assert!(sizes.iter().any(|&m| m != sizes[0]), "sizes are drawn per episode: {sizes:?}");
    // Evaluation flies the whole fleet.
    assert!(outcome.summary.episodes[0].returns.iter().all(|&r| r != 0.0));
    let again = Experiment::load(&request(Method::Shared, &[ring]))
        .unwrap()
        .run(&root.path().join("again"), false, true)
        .unwrap();
    assert_eq!(again.summary, outcome.summary, "the same seed draws the same sizes");
    for (method, extra, why) in [
        (Method::Weighted, vec![ring], "needs --method shared"),
        (Method::Shared, vec![], "needs env.neighbour_obs"),
        (Method::Shared, vec![ring, "train.fleet_sizes=[2,7]"], "more than the fleet flies"),
        (Method::Shared, vec![ring, "train.fleet_sizes=[4,3]"], "1 <= low <= high"),
    ] {
        let Err(e) = Experiment::load(&request(method, &extra)) else { panic!("{extra:?} is refused") };
        let e = e.to_string();
        assert!(e.contains("train.fleet_sizes") && e.contains(why), "{e}");
    }
}

#[test]
fn a_drawn_suite_is_flown_fire_by_fire_beside_the_geometric_controller() {
    use fireswarm_experiment::{experiment::evaluate_suite, suite};
    let root = tempfile::tempdir().unwrap();
    let file = root.path().join("held-out.toml");
    let set: Vec<String> = drawn(0).set;
    // A suite of the coarse wildfires-5uav: its grid written into each fire.
    let scenario = root.path().join("wildfires.toml");
    let base = fireswarm_sim::Scenario::load("wildfires-5uav", &set[..5]).unwrap();
    std::fs::write(&scenario, base.to_toml()).unwrap();
    let drawn_suite = suite::write_drawn(scenario.to_str().unwrap(), 9000, 2, "held-out", &file).unwrap();
    let again =
        suite::write_drawn(scenario.to_str().unwrap(), 9000, 2, "held-out", &root.path().join("b.toml"))
            .unwrap();
    assert_eq!(drawn_suite, again, "a suite is its seed's");
    let read = suite::Suite::find(file.to_str().unwrap()).unwrap();
    assert_eq!(read.file, drawn_suite, "a suite file reads back as written");

    let out = root.path().join("run");
    Experiment::load(&drawn(1)).unwrap().run(&out, false, true).unwrap();
    let record = evaluate_suite(&out, &read, &EvalOptions::default(), true).unwrap();
    assert_eq!(record.fires.len(), 2);
    assert!(out.join("eval-held-out.json").is_file());
    // Every fire's first episode on one page.
    assert!(out.join("eval-held-out").join("compare_trajectories.png").is_file());
    assert!(out.join("eval-held-out").join("drawn-1").join(files::TRAJECTORIES).is_file());
    for f in &record.fires {
        assert_eq!(f.policy.episodes, 2);
        assert!(f.geometric.tracking_error_m.is_finite());
    }
    assert_ne!(record.fires[0].geometric, record.fires[1].geometric, "two fires, two results");
    let e = suite::Suite::find("no-such-suite").unwrap_err().to_string();
    assert!(e.contains("no-such-suite"), "{e}");
}

#[test]
fn a_comparison_on_a_suite_tables_every_method_beside_the_geometric_controller() {
    use fireswarm_experiment::{
        comparison::{compare, CompareRequest, Job},
        suite,
    };
    let root = tempfile::tempdir().unwrap();
    let set: Vec<String> = drawn(0).set;
    let scenario = root.path().join("wildfires.toml");
    std::fs::write(&scenario, fireswarm_sim::Scenario::load("wildfires-5uav", &set[..5]).unwrap().to_toml())
        .unwrap();
    let file = root.path().join("tiny-suite.toml");
    suite::write_drawn(scenario.to_str().unwrap(), 9001, 2, "tiny", &file).unwrap();
    let request = CompareRequest {
        scenario: scenario.display().to_string(),
        set: vec!["eval.episodes=1".into(), "ddpg.warmup_steps=50".into()],
        methods: vec![Method::Geometric, Method::Ddpg],
        seeds: 1,
        first_seed: 0,
        episodes: Some(1),
        jobs: Some(2),
        variants: Vec::new(),
        out: Some(root.path().join("cmp")),
        resume: false,
        quiet: true,
        suite: Some(file.display().to_string()),
    };
    let runner = |job: &Job| {
        Experiment::load(&job.run)
            .and_then(|e| e.run(&job.dir, job.resume, true))
            .map(|_| ())
            .map_err(|e| format!("{e:#}"))
    };
    let out = compare(&request, &runner).unwrap();
    let table = std::fs::read_to_string(out.join("suite-tiny.md")).unwrap();
    assert!(table.contains("| geometric |") && table.contains("| ddpg |"), "{table}");
    // Per fire: the geometric run's column is the geometric controller's beside it, and it
    // ties the geometric controller's reward on its one seed.
    let per_fire = &table[table.find("## Per fire").expect("a per-fire section")..];
    let tracking =
        &per_fire[per_fire.find("### Tracking error").unwrap()..per_fire.find("### Spacing CV").unwrap()];
    assert!(tracking.contains("| fire | geometric | ddpg | geometric beside |"), "{tracking}");
    for fire in ["drawn-0", "drawn-1"] {
        let row = tracking.lines().find(|l| l.starts_with(&format!("| {fire} |"))).expect("a row per fire");
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], cells[4], "{row}");
    }
    let wins = &per_fire[per_fire.find("### Seeds with").unwrap()..];
    assert!(wins.lines().any(|l| l.starts_with("| drawn-1 | 1 / 1 |")), "{wins}");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(files::RESULTS_JSON)).unwrap()).unwrap();
    let rows = results["suite"]["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // The geometric run flies what the geometric controller beside it flies.
    let geometric = rows.iter().find(|r| r["method"] == "geometric").unwrap();
    assert_eq!(geometric["tracking_error_m"], geometric["geometric_tracking_error_m"]);
    assert_eq!(geometric["reward_at_least_geometric"], 1.0);
    // A run inside the comparison (its suite fires shared with the other runs, or read from
    // the fire cache) writes what the same run writes alone, then flown on the suite alone.
    let inside = out.join("runs").join("ddpg-seed0");
    let alone = root.path().join("alone");
    let job = RunRequest {
        scenario: request.scenario.clone(),
        set: request.set.clone(),
        seed: 0,
        episodes: Some(1),
        ..RunRequest::new(&request.scenario, Method::Ddpg)
    };
    Experiment::load(&job).unwrap().run(&alone, false, true).unwrap();
    fireswarm_experiment::experiment::evaluate_suite(
        &alone,
        &suite::Suite::find(file.to_str().unwrap()).unwrap(),
        &EvalOptions::default(),
        true,
    )
    .unwrap();
    for name in [files::SUMMARY, files::TRAJECTORIES, "eval-tiny.json"] {
        let (a, b) = (std::fs::read(inside.join(name)).unwrap(), std::fs::read(alone.join(name)).unwrap());
        assert!(a == b, "{name} differs inside the comparison and alone");
    }
    // A suite that does not exist is refused before any run.
    let bad =
        CompareRequest { suite: Some("no-such-suite".into()), out: Some(root.path().join("bad")), ..request };
    assert!(compare(&bad, &runner).is_err());
    assert!(!root.path().join("bad").exists());
}

/// The suites that ship under scenarios/suites/ read, and every fire of them flies with
/// `wildfires-5uav`'s fleet (a raster is found beside its suite, starts lie on the grid).
#[test]
fn every_shipped_suite_loads_and_its_fires_validate() {
    use fireswarm_experiment::suite::Suite;
    let base = fireswarm_sim::Scenario::builtin("wildfires-5uav").unwrap();
    for (name, fires) in [("wildfires-tuning-v1", 10), ("wildfires-heldout-v1", 23)] {
        let suite = Suite::find(name).unwrap();
        assert_eq!((suite.file.name.as_str(), suite.file.fires.len()), (name, fires));
        for k in 0..fires {
            let s = suite.scenario(k, &base).unwrap_or_else(|e| panic!("{name} fire {k}: {e:#}"));
            assert!(s.config.draw.is_none());
        }
    }
}
