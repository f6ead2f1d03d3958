//! The `fireswarm` binary end to end: every command on a small scenario, and bad input.

use std::{path::Path, process::Command};

const SMALL: &str = r#"
name = "small"
[fire]
nx = 101
ny = 101
cell_m = 20.0
ignition = { x_m = 1000.0, y_m = 1000.0, radius_m = 100.0 }
spread = { model = "elliptical", head_mps = 1.0, midflame_wind_mps = 5.0, wind_deg = 30.0 }
[fleet]
n_uavs = 4
start_x_m = 500.0
start_y_m = 1000.0
[env]
start_s = 100.0
duration_s = 200.0
d_des = "coverage"
[eval]
episodes = 2
"#;

/// `SMALL` on fires drawn per episode (`[draw]`): three training fires flown in turn.
const SMALL_DRAWN: &str = r#"
name = "small"
[fire]
nx = 101
ny = 101
cell_m = 20.0
[draw]
pool = 3
head_mps = [0.5, 1.0]
start_distance_m = [100.0, 200.0]
margin_m = 350.0
[fleet]
n_uavs = 4
[env]
start_s = 100.0
duration_s = 200.0
d_des = "coverage"
[eval]
episodes = 2
"#;

fn fireswarm<S: AsRef<std::ffi::OsStr>>(args: &[S], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fireswarm")).args(args).current_dir(cwd).output().unwrap()
}

/// Waits until the staging folder `.NAME.partial-*` in `dir` is `ready`, while `child` (the
/// command writing it) still runs: the moment to kill it.
fn wait_for_partial(dir: &Path, name: &str, child: &mut std::process::Child, ready: impl Fn(&Path) -> bool) {
    let prefix = format!(".{name}.partial-");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    loop {
        let partial = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .find(|e| e.file_name().to_string_lossy().starts_with(&prefix));
        if partial.is_some_and(|p| ready(&p.path())) {
            return;
        }
        assert!(std::time::Instant::now() < deadline, "the command never got going");
        assert!(child.try_wait().unwrap().is_none(), "the command finished before it could be killed");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

fn text(o: &std::process::Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

#[test]
fn run_writes_a_complete_run_folder_and_is_reproducible() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let o = fireswarm(
        &["run", "small.toml", "--method", "geometric", "--seed", "3", "--out", "a", "--quiet"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let dir = tmp.path().join("a");
    for f in [
        "config.toml",
        "summary.json",
        "trajectories.csv",
        "fronts.geojson",
        "trajectories.png",
        "trajectories.svg",
        "profiles.png",
        "profiles.svg",
        "reward.png",
        "reward.svg",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["method"], "geometric");
    assert_eq!(summary["seed"], 3);
    assert_eq!(summary["n_uavs"], 4);
    assert!(summary["d_des_m"].as_f64().unwrap() > 0.0);
    for key in [
        "spacing_mean_m",
        "spacing_std_m",
        "spacing_cv",
        "spacing_cv_around",
        "tracking_error_m",
        "burned_fraction",
        "avg_episode_reward",
    ] {
        assert!(summary["eval"][key].as_f64().unwrap().is_finite(), "{key}");
    }
    assert_eq!(summary["eval"]["episodes"], 2);
    // The resolved config is a valid scenario with every default written out.
    let resolved = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(resolved.contains("tangent_weight"));
    let o = fireswarm(&["check", "a/config.toml"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));

    // Same seed, same files; the folder is replaced in place.
    let o = fireswarm(&["run", "small.toml", "--seed", "3", "--out", "b", "--quiet"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    for f in ["summary.json", "trajectories.csv"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(tmp.path().join("b").join(f)).unwrap(),
            "{f}"
        );
    }
    let o = fireswarm(&["run", "small.toml", "--seed", "3", "--out", "a", "--quiet"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));

    // `eval` reproduces the run's evaluation.
    let o = fireswarm(&["eval", "a", "--quiet"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let eval: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(eval["eval"], summary["eval"]);
    // A geometric run has no learners to take the last of.
    let o = fireswarm(&["eval", "a", "--last", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--last"), "{}", text(&o));

    // Plots are redrawn from the files alone.
    std::fs::remove_file(dir.join("reward.png")).unwrap();
    let o = fireswarm(&["plot", "a"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(dir.join("reward.png").is_file());
}

#[test]
fn fire_prints_json_statistics_and_writes_contours() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("fire.toml"),
        "[fire]\nnx = 101\nny = 101\ncell_m = 20.0\nspread = { model = \"isotropic\", rate_mps = 1.0 }\n",
    )
    .unwrap();
    let o = fireswarm(
        &["fire", "fire.toml", "--times", "100,200", "--json", "--out", "f", "--quiet"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let stats: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let stats = stats.as_array().unwrap();
    assert_eq!(stats.len(), 2);
    for key in ["t_s", "burned_area_m2", "perimeter_m", "head_m", "back_m", "flank_m"] {
        assert!(stats[1][key].is_number(), "{key}");
    }
    // 50 m ignition + 200 s at 1 m/s.
    assert!((stats[1]["head_m"].as_f64().unwrap() - 250.0).abs() < 3.0);
    let geo: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("f/fronts.geojson")).unwrap()).unwrap();
    assert_eq!(geo["type"], "FeatureCollection");
    assert_eq!(geo["features"].as_array().unwrap().len(), 2);
    assert_eq!(geo["features"][0]["geometry"]["type"], "MultiLineString");
    assert!(tmp.path().join("f/fronts.png").is_file());
}

#[test]
fn bad_input_exits_2_names_file_key_and_reason_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("unknown.toml", "[fire]\ncolour = 1\n", "fire.colour"),
        ("type.toml", "[fleet]\nn_uavs = \"five\"\n", "fleet.n_uavs"),
        ("cell.toml", "[fire]\ncell_m = -10.0\n", "fire.cell_m"),
        ("outside.toml", "[fire]\nignition = { x_m = 99999.0, y_m = 10.0 }\n", "fire.ignition.x_m"),
        ("raster.toml", "[fire]\narrival = \"missing.asc\"\n", "missing.asc"),
    ];
    for (file, body, key) in cases {
        std::fs::write(tmp.path().join(file), body).unwrap();
        for cmd in ["check", "run", "fire"] {
            let o = fireswarm(
                &[cmd, file, "--out", "out", "--quiet"][..if cmd == "check" { 2 } else { 5 }],
                tmp.path(),
            );
            assert_eq!(o.status.code(), Some(2), "{cmd} {file}: {}", text(&o));
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains(file) && err.contains(key), "{cmd} {file}: {err}");
        }
    }
    // `check` validates the learner sections too.
    std::fs::write(tmp.path().join("ddpg.toml"), "[ddpg]\nbatchsize = 2\n").unwrap();
    let o = fireswarm(&["check", "ddpg.toml"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ddpg.batchsize"), "{}", text(&o));
    std::fs::remove_file(tmp.path().join("ddpg.toml")).unwrap();

    // A folder named like a built-in (e.g. a run folder) does not hide the built-in.
    std::fs::create_dir(tmp.path().join("paper-3uav")).unwrap();
    let o = fireswarm(&["check", "paper-3uav"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    std::fs::remove_dir(tmp.path().join("paper-3uav")).unwrap();
    // `check` says what each per-UAV table changes.
    let o = fireswarm(
        &[
            "check",
            "paper-3uav",
            "--set",
            "fleet.uav=[{agent=1, v_max_mps=18.0}]",
            "--set",
            "federation.faulty=[{agent=2, kind=\"liar\"}]",
        ],
        tmp.path(),
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("fleet.uav: UAV 1: v_max_mps = 18.0"), "{}", text(&o));
    assert!(out.contains("federation.faulty: client 2: ") && out.contains("kind = \"liar\""), "{out}");
    let o = fireswarm(&["run", "no-such-builtin", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = fireswarm(&["run", "paper-3uav", "--set", "env.dt_s=-1", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("env.dt_s"));
    let o = fireswarm(&["fire", "paper-3uav", "--times", "100,-5", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // Defects found by a review (issue 9): each once panicked, allocated without bound, or
    // exited 0 with a bad or ignored key.
    for (method, set, key) in [
        ("geometric", "env.duration_s=1e300", "env.duration_s"),
        ("geometric", "env.duration_s=1e7", "env.duration_s"),
        ("geometric", "ddpg.gama=0.9", "ddpg.gama"),
        ("geometric", "federation.sigma=0", "federation.sigma"),
        ("fedavg", "federation.rule=weighted", "federation.rule"),
        ("ddpg", "ddpg.mixer=vdn", "ddpg.mixer"),
        ("ddpg", "ddpg.buffer=100000000000", "ddpg.buffer"),
    ] {
        let o = fireswarm(&["run", "paper-3uav", "--method", method, "--set", set, "--quiet"], tmp.path());
        assert_eq!(o.status.code(), Some(2), "{method} {set}: {}", text(&o));
        assert!(String::from_utf8_lossy(&o.stderr).contains(key), "{method} {set}: {}", text(&o));
    }
    let o = fireswarm(
        &["run", "paper-3uav", "--set", "fire.nx=20000", "--set", "fire.ny=20000", "--quiet"],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("memory budget"), "{}", text(&o));
    let o = fireswarm(
        &["check", "paper-3uav", "--method", "fedavg", "--set", "federation.rule=weighted"],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(2), "check refuses what run refuses: {}", text(&o));
    // A folder that is not a run folder is never replaced.
    std::fs::create_dir(tmp.path().join("mine")).unwrap();
    std::fs::write(tmp.path().join("mine/notes.txt"), "keep").unwrap();
    std::fs::write(tmp.path().join("ok.toml"), SMALL).unwrap();
    let o = fireswarm(&["run", "ok.toml", "--out", "mine", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // Nothing was written anywhere but the scenario files and `mine`.
    let mut names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["cell.toml", "mine", "ok.toml", "outside.toml", "raster.toml", "type.toml", "unknown.toml"]
    );
    assert_eq!(std::fs::read_dir(tmp.path().join("mine")).unwrap().count(), 1);
}

#[test]
fn ddpg_trains_checkpoints_evaluates_and_is_reproducible() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let args = |out: &str| {
        vec![
            "run".to_string(),
            "small.toml".into(),
            "--method".into(),
            "ddpg".into(),
            "--seed".into(),
            "5".into(),
            "--episodes".into(),
            "3".into(),
            "--set".into(),
            "ddpg.warmup_steps=100".into(),
            "--set".into(),
            "ddpg.batch=16".into(),
            "--set".into(),
            "train.checkpoint_every=2".into(),
            "--out".into(),
            out.into(),
            "--quiet".into(),
        ]
    };
    let run = |out: &str| {
        let a = args(out);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        fireswarm(&a, tmp.path())
    };
    let o = run("a");
    assert!(o.status.success(), "{}", text(&o));
    let dir = tmp.path().join("a");
    for f in
        ["metrics.csv", "checkpoints/latest.safetensors", "summary.json", "trajectories.png", "config.toml"]
    {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let lines: Vec<&str> = metrics.lines().collect();
    assert_eq!(lines.len(), 4, "a header and one row per training episode");
    assert!(lines[0]
        .starts_with("episode,steps,env_steps,return_uav1,return_uav2,return_uav3,return_uav4,team_return"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["method"], "ddpg");
    assert!(summary["eval"]["spacing_cv"].as_f64().unwrap().is_finite());
    let resolved = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(resolved.contains("[ddpg]") && resolved.contains("warmup_steps = 100"), "{resolved}");

    // Same seed, same summary, same learning curve (but for the wall-time column).
    let o = run("b");
    assert!(o.status.success(), "{}", text(&o));
    let b = tmp.path().join("b");
    assert_eq!(
        std::fs::read(dir.join("summary.json")).unwrap(),
        std::fs::read(b.join("summary.json")).unwrap()
    );
    let strip = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&dir.join("metrics.csv")), strip(&b.join("metrics.csv")));

    // The TensorBoard event file holds the same per-episode scalars. CI installs the
    // `tensorboard` package and points FIRESWARM_TB_PYTHON at its interpreter (see .ci/run).
    let events = dir.join("events.out.tfevents.fireswarm");
    assert!(events.is_file());
    match std::env::var("FIRESWARM_TB_PYTHON") {
        Ok(python) => {
            let script = "import sys\n\
                from tensorboard.backend.event_processing.event_accumulator import EventAccumulator\n\
                ea = EventAccumulator(sys.argv[1]); ea.Reload()\n\
                print(' '.join(f'{s.step}:{s.value!r}' for s in ea.Scalars('train/team_return')))\n";
            let o = Command::new(python).args(["-c", script, events.to_str().unwrap()]).output().unwrap();
            assert!(o.status.success(), "{}", text(&o));
            let read: Vec<(i64, f32)> = String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .map(|p| {
                    let (s, v) = p.split_once(':').unwrap();
                    (s.parse().unwrap(), v.parse().unwrap())
                })
                .collect();
            let expected: Vec<(i64, f32)> = lines[1..]
                .iter()
                .map(|l| {
                    let cols: Vec<&str> = l.split(',').collect();
                    (cols[0].parse().unwrap(), cols[7].parse::<f64>().unwrap() as f32)
                })
                .collect();
            assert_eq!(read, expected, "TensorBoard reads back what metrics.csv says");
        }
        Err(_) => eprintln!("FIRESWARM_TB_PYTHON not set: the TensorBoard read-back check ran in CI only"),
    }

    // `eval` restores the checkpoint and reproduces the run's evaluation exactly.
    let o = fireswarm(&["eval", "a", "--quiet"], tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let eval: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("eval.json")).unwrap()).unwrap();
    assert_eq!(eval["eval"], summary["eval"]);
    // A corrupt checkpoint is refused with its path (the learners the run kept and evaluated).
    std::fs::write(dir.join("checkpoints/selected.safetensors"), b"garbage").unwrap();
    let o = fireswarm(&["eval", "a", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("selected.safetensors"), "{}", text(&o));

    // A bad learner setting is bad input.
    let o =
        fireswarm(&["run", "small.toml", "--method", "ddpg", "--set", "ddpg.gamma=2", "--quiet"], tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ddpg.gamma"));
    let o = fireswarm(
        &["run", "small.toml", "--method", "ddpg", "--set", "ddpg.batchsize=2", "--quiet"],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ddpg.batchsize"), "{}", text(&o));
}

#[test]
fn a_killed_training_run_resumes_to_the_same_result() {
    killed_training_run_resumes(SMALL);
}

#[test]
fn a_killed_training_run_on_drawn_fires_resumes_to_the_same_result() {
    killed_training_run_resumes(SMALL_DRAWN);
}

fn killed_training_run_resumes(scenario: &str) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), scenario).unwrap();
    let args = |out: &str, resume: bool| {
        let mut a: Vec<String> = [
            "run",
            "small.toml",
            "--method",
            "ddpg",
            "--seed",
            "9",
            "--episodes",
            "8",
            "--set",
            "ddpg.warmup_steps=100",
            "--set",
            "ddpg.batch=16",
            "--set",
            "train.checkpoint_every=1",
            // The kept learners and their validations resume too.
            "--set",
            "train.select=\"validation\"",
            "--set",
            "train.validate_every=1",
            "--set",
            "train.validate_from=0",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.push(out.into());
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let o = fireswarm(&args("whole", false), tmp.path());
    assert!(o.status.success(), "{}", text(&o));

    // Start, wait until a few episodes are checkpointed, and kill -9 in the middle.
    let mut child = Command::new(env!("CARGO_BIN_EXE_fireswarm"))
        .args(args("cut", false))
        .current_dir(tmp.path())
        .spawn()
        .unwrap();
    wait_for_partial(tmp.path(), "cut", &mut child, |p| {
        std::fs::read_to_string(p.join("metrics.csv")).unwrap_or_default().lines().count() >= 4
    });
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!tmp.path().join("cut").exists(), "a killed run leaves no run folder");

    let o = fireswarm(&args("cut", true), tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let read = |d: &str, f: &str| std::fs::read(tmp.path().join(d).join(f)).unwrap();
    assert_eq!(read("whole", "summary.json"), read("cut", "summary.json"));
    assert_eq!(read("whole", "trajectories.csv"), read("cut", "trajectories.csv"));
    assert_eq!(read("whole", "validation.csv"), read("cut", "validation.csv"));
    let strip = |d: &str| {
        String::from_utf8(read(d, "metrics.csv"))
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(strip("whole"), strip("cut"), "every episode once, as in the uninterrupted run");

    // Resuming a run that was started with another configuration is refused.
    let other = tmp.path().join(".other.partial-1");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("config.toml"), "name = \"something else\"\n").unwrap();
    let o = fireswarm(&args("other", true), tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different configuration"), "{}", text(&o));
}

#[test]
fn compare_runs_every_method_on_every_seed_and_tabulates_them() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let common = [
        "compare",
        "small.toml",
        "--seeds",
        "2",
        "--episodes",
        "2",
        "--set",
        "ddpg.warmup_steps=100",
        "--set",
        "ddpg.batch=16",
        "--set",
        "eval.episodes=1",
        "--quiet",
    ];
    // Bad input: refused before any run, nothing written.
    let mut bad = common.to_vec();
    bad.extend(["--set", "federation.tau_g=1.5", "--out", "bad"]);
    let o = fireswarm(&bad, tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("federation.tau_g"), "{}", text(&o));
    assert!(!tmp.path().join("bad").exists());

    let mut args = common.to_vec();
    args.extend(["--out", "cmp"]);
    let o = fireswarm(&args, tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let dir = tmp.path().join("cmp");
    for f in
        ["results.json", "results.md", "spacing_cv.png", "compare_trajectories.svg", "compare_rewards.png"]
    {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let methods: Vec<&str> =
        results["methods"].as_array().unwrap().iter().map(|m| m["method"].as_str().unwrap()).collect();
    assert_eq!(methods, ["geometric", "ddpg", "fedavg", "weighted", "vdn", "shared"]);
    assert_eq!(results["runs"].as_array().unwrap().len(), 12);
    for m in results["methods"].as_array().unwrap() {
        let cv = &m["spacing_cv"];
        assert!(cv["mean"].as_f64().unwrap() > 0.0 && cv["half_width"].as_f64().unwrap().is_finite(), "{m}");
    }
    // Each run is the same as `fireswarm run` with that method and seed.
    let run = |method: &str, seed: &str| {
        let summary = dir.join(format!("runs/{method}-seed{seed}/summary.json"));
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
        (s["method"].as_str().unwrap().to_string(), s["seed"].as_u64().unwrap())
    };
    assert_eq!(run("vdn", "1"), ("vdn".to_string(), 1));
    // Federated runs log their rounds: one per training episode by default.
    let rounds = std::fs::read_to_string(dir.join("runs/weighted-seed0/federation.jsonl")).unwrap();
    assert_eq!(rounds.lines().count(), 2);
    let round: serde_json::Value = serde_json::from_str(rounds.lines().next().unwrap()).unwrap();
    let weights: f64 = round["weights"].as_array().unwrap().iter().map(|w| w.as_f64().unwrap()).sum();
    assert!((weights - 1.0).abs() < 1e-9 && round["included"].as_array().unwrap().len() == 4, "{round}");
    assert!(!dir.join("runs/ddpg-seed0/federation.jsonl").exists());
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    assert!(md.contains("| weighted |") && md.contains("±"), "{md}");
}

#[test]
fn compare_sweeps_config_variants() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let args = |variants: &[&str], out: &str| {
        let mut a: Vec<String> =
            ["compare", "small.toml", "--methods", "geometric,ddpg", "--seeds", "2", "--episodes", "2"]
                .map(String::from)
                .to_vec();
        a.extend(
            ["--set", "ddpg.warmup_steps=100", "--set", "ddpg.batch=16", "--quiet", "--out", out]
                .map(String::from),
        );
        for v in variants {
            a.extend(["--variant".to_string(), v.to_string()]);
        }
        a
    };
    // A bad key inside a variant is refused up front, naming it; nothing is written.
    let o = fireswarm(&args(&["ok:", "bad:ddpg.gama=0.9"], "bad"), tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("gama"), "{}", text(&o));
    let o = fireswarm(&args(&["a b:env.shield_m=1"], "bad"), tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(!tmp.path().join("bad").exists());

    let o =
        fireswarm(&args(&["base:", "wide:env.shield_m=60;geometric.separation_m=60"], "sweep"), tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let dir = tmp.path().join("sweep");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let rows: Vec<String> = results["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| format!("{}/{}", m["variant"].as_str().unwrap(), m["method"].as_str().unwrap()))
        .collect();
    assert_eq!(rows, ["base/geometric", "base/ddpg", "wide/geometric", "wide/ddpg"]);
    // Each variant's runs carry its overrides, and only its own.
    let config = |run: &str| std::fs::read_to_string(dir.join("runs").join(run).join("config.toml")).unwrap();
    assert!(config("wide-ddpg-seed1").contains("shield_m = 60.0"));
    assert!(config("base-ddpg-seed1").contains("shield_m = 0.0"));
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    assert!(md.contains("| wide/ddpg |") && md.contains("near miss"), "{md}");
    assert!(dir.join("learning_bands.png").is_file());
}

#[test]
fn a_killed_comparison_resumes_to_the_same_results() {
    use std::os::unix::process::CommandExt;
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let args = |out: &str, resume: bool| {
        let mut a: Vec<String> = [
            "compare",
            "small.toml",
            "--methods",
            "geometric,ddpg",
            "--seeds",
            "2",
            "--episodes",
            "20",
            "--jobs",
            "1",
            "--set",
            "ddpg.warmup_steps=100",
            "--set",
            "ddpg.batch=16",
            "--set",
            "eval.episodes=1",
            "--quiet",
            "--out",
            out,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let o = fireswarm(&args("whole", false), tmp.path());
    assert!(o.status.success(), "{}", text(&o));

    // Kill the comparison and its run processes (one process group) once the first learning
    // run has finished and the second has started.
    let mut child = Command::new(env!("CARGO_BIN_EXE_fireswarm"))
        .args(args("cut", false))
        .current_dir(tmp.path())
        .process_group(0)
        .spawn()
        .unwrap();
    wait_for_partial(tmp.path(), "cut", &mut child, |p| p.join("runs/ddpg-seed0/summary.json").is_file());
    let group = format!("-{}", child.id());
    assert!(Command::new("kill").args(["-9", "--", &group]).status().unwrap().success());
    child.wait().unwrap();
    assert!(!tmp.path().join("cut").exists(), "an interrupted comparison is not in place");

    // A different request is refused; the same one continues and ends with the same results.
    let mut other = args("cut", true);
    other[5] = "3".into(); // --seeds 3
    let o = fireswarm(&other, tmp.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let resumed_at = std::time::SystemTime::now();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let o = fireswarm(&args("cut", true), tmp.path());
    assert!(o.status.success(), "{}", text(&o));
    let written = |run: &str| {
        let summary = tmp.path().join("cut/runs").join(run).join("summary.json");
        std::fs::metadata(summary).unwrap().modified().unwrap()
    };
    assert!(written("ddpg-seed0") < resumed_at, "a finished run is kept, not run again");
    assert!(written("ddpg-seed1") > resumed_at, "the interrupted run is run by the resumed comparison");
    let results = |dir: &str| {
        let text = std::fs::read_to_string(tmp.path().join(dir).join("results.json")).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        // Timings differ between any two runs; everything else must not.
        for row in v["runs"].as_array_mut().unwrap() {
            row.as_object_mut().unwrap().retain(|k, _| k != "cpu_s_per_env_step" && k != "training_wall_s");
        }
        for m in v["methods"].as_array_mut().unwrap() {
            m.as_object_mut().unwrap().remove("cpu_s_per_env_step");
        }
        v
    };
    assert_eq!(results("cut"), results("whole"));
}

/// The processes whose command line holds `needle` (Linux: `/proc/PID/cmdline`).
#[cfg(target_os = "linux")]
fn processes_with(needle: &str) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| e.file_name().to_string_lossy().parse::<u32>().ok())
        .filter(|pid| {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            String::from_utf8_lossy(&cmdline).contains(needle)
        })
        .collect()
}

/// A signal to the comparison alone (a scheduler's SIGTERM) stops its runs too, and leaves the
/// staging folder that `compare --resume` continues (resuming is tested above).
#[test]
#[cfg(target_os = "linux")]
fn the_runs_of_a_killed_comparison_stop_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    // A budget of minutes: the run cannot end by itself within the test's 10 s.
    let args = [
        "compare",
        "small.toml",
        "--methods",
        "ddpg",
        "--seeds",
        "1",
        "--episodes",
        "5000",
        "--quiet",
        "--out",
        "alone",
    ];
    let mut child =
        Command::new(env!("CARGO_BIN_EXE_fireswarm")).args(args).current_dir(tmp.path()).spawn().unwrap();
    // The run's `--out` is inside the comparison's staging folder; no other test uses the name.
    let needle = ".alone.partial-";
    wait_for_partial(tmp.path(), "alone", &mut child, |_| !processes_with(needle).is_empty());
    assert!(Command::new("kill").arg(child.id().to_string()).status().unwrap().success());
    child.wait().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while !processes_with(needle).is_empty() {
        assert!(std::time::Instant::now() < deadline, "a run outlived its comparison by 10 s");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let staged = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().starts_with(needle));
    assert!(staged, "the staging folder is kept for `--resume`");
}

#[test]
fn fire_drawn_shows_a_pool_fire_and_is_refused_without_draw() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("drawn.toml"), SMALL_DRAWN).unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let fire = |extra: &[&str]| {
        let mut a = vec!["fire", "--times", "100,200", "--json", "--quiet"];
        a.extend_from_slice(extra);
        fireswarm(&a, tmp.path())
    };
    let a = fire(&["drawn.toml", "--drawn", "1"]);
    assert!(a.status.success(), "{}", text(&a));
    let b = fire(&["drawn.toml", "--drawn", "2"]);
    assert_ne!(a.stdout, b.stdout, "two fires of the pool");
    for bad in [&["drawn.toml", "--drawn", "3"][..], &["small.toml", "--drawn", "1"]] {
        let o = fire(bad);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--drawn"), "{}", text(&o));
    }
}
