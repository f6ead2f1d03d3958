//! Replays from run folders: the page holds every step of the episode with the reward split
//! into the terms that sum to it, the GIF has a frame per `every` steps, and bad folders are
//! refused naming the file without writing anything.

#![cfg(feature = "pictures")]

use std::path::Path;

use fireswarm_experiment::{
    evaluation::fire_history, files, replay::RunEpisode, Experiment, InputError, Method, RunRequest,
};
use fireswarm_viz::{
    animation::{encode, GifOptions},
    plots::read_trajectories,
    replay::Replay,
};

/// A 60-step, 2-episode geometric run of the 3-UAV built-in.
fn tiny_run(out: &Path) {
    let request = RunRequest {
        set: vec!["env.duration_s=60".into()],
        eval_episodes: Some(2),
        ..RunRequest::new("paper-3uav", Method::Geometric)
    };
    Experiment::load(&request).unwrap().run(out, false, true).unwrap();
}

/// The JSON the page carries.
fn page_data(html: &str) -> serde_json::Value {
    let start = html.find("type=\"application/json\">").unwrap() + "type=\"application/json\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap()
}

#[test]
fn the_page_holds_every_step_and_the_reward_terms_sum_to_the_reward() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    tiny_run(&dir);
    let run = RunEpisode::read(&dir, 1).unwrap();
    let fire = fire_history(&run.scenario, true);
    let d_collision_m = run.scenario.config.env.d_collision_m;
    let html = Replay::new("t".into(), vec![run.panel()], &fire, d_collision_m).html().unwrap();
    assert!(!html.contains("/*REPLAY_DATA*/") && !html.contains("http"), "inline data, nothing fetched");
    let data = page_data(&html);
    let p = &data["panels"][0];
    let rows: Vec<_> = read_trajectories(&dir.join(files::TRAJECTORIES))
        .unwrap()
        .into_iter()
        .filter(|r| r.episode == 1)
        .collect();
    let n = 3;
    assert_eq!(p["t"].as_array().unwrap().len(), 60);
    assert_eq!(p["x"].as_array().unwrap().len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        let at = |f: &str| p[f][k].as_f64().unwrap();
        assert!((at("x") - r.x_m).abs() <= 0.05 && (at("y") - r.y_m).abs() <= 0.05, "row {k}");
        assert!((at("phi") - r.phi_m).abs() <= 0.005);
        assert_eq!(k / n, r.step - 1);
        // Paper eq. 10: reward = -(g1|Phi| + g2 e + g3 sum|d - d_des| + burned), each rounded to 0.01.
        let terms: f64 = (0..4).map(|t| p["terms"][t][k].as_f64().unwrap()).sum();
        assert!((terms + r.reward).abs() < 0.05, "row {k}: terms {terms} vs reward {}", r.reward);
    }
    let front_times = data["fronts"]["t"].as_array().unwrap();
    assert!(front_times.first().unwrap().as_f64().unwrap() <= rows[0].t_s);
    assert!(front_times.last().unwrap().as_f64().unwrap() >= rows.last().unwrap().t_s);

    let opts = GifOptions { fps: 5, width: 160, every: 7 };
    let bytes = encode(&run.panel(), &fire, opts).unwrap();
    let mut dec = gif::DecodeOptions::new().read_info(bytes.as_slice()).unwrap();
    assert_eq!(dec.width(), 160);
    let mut frames = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, 20);
        frames += 1;
    }
    // Steps 0, 7, ..., 56 and the last one.
    assert_eq!(frames, 10);
}

#[test]
fn bad_folders_are_refused_naming_the_file_and_nothing_is_written() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    tiny_run(&dir);
    let refused = |d: &Path, episode: usize, says: &str| {
        let e = RunEpisode::read(d, episode).err().unwrap_or_else(|| panic!("{} read", d.display()));
        assert!(e.downcast_ref::<InputError>().is_some(), "{e}");
        assert!(e.to_string().contains(says), "{e}");
    };
    refused(root.path(), 0, "not a run folder");
    refused(&dir, 2, "has episodes 0 to 1");
    let csv = std::fs::read_to_string(dir.join(files::TRAJECTORIES)).unwrap();
    // Cut in the middle of a row, then at a row boundary.
    std::fs::write(dir.join(files::TRAJECTORIES), &csv[..csv.len() - 20]).unwrap();
    refused(&dir, 1, "trajectories.csv");
    let whole_rows: String = csv.lines().take(100).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join(files::TRAJECTORIES), whole_rows).unwrap();
    refused(&dir, 1, "truncated");
    std::fs::remove_file(dir.join(files::TRAJECTORIES)).unwrap();
    refused(&dir, 0, "trajectories.csv: missing");
    assert!(!std::fs::read_dir(&dir).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("replay")));
}

#[test]
fn the_page_hides_a_uav_that_left_and_says_when_it_left() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    let request = RunRequest {
        set: vec!["env.duration_s=60".into(), "roster=[{agent = 1, leave_s = 20.0}]".into()],
        eval_episodes: Some(1),
        ..RunRequest::new("paper-3uav", Method::Geometric)
    };
    Experiment::load(&request).unwrap().run(&dir, false, true).unwrap();
    let p = RunEpisode::read(&dir, 0).unwrap().panel();
    let n = 3;
    // Before step 20 every UAV flies in the ring 0 -> 1 -> 2 -> 0; from it, 0 -> 2 -> 0.
    assert_eq!(p.next[18 * n..19 * n], [1, 2, 0]);
    assert_eq!(p.next[19 * n..20 * n], [2, -1, 0]);
    assert!(
        p.events.iter().any(|(s, e)| *s == 19 && e.contains("UAV 1 leaves the fleet (2 in flight)")),
        "{:?}",
        p.events
    );
    // A UAV not in flight earns nothing, and its terms are none.
    assert!((19 * n..p.reward.len()).step_by(n).all(|k| p.reward[k + 1] == 0.0 && p.terms[2][k + 1] == 0.0));
}
