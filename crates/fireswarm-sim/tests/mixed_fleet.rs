//! Mixed fleets (`[[fleet.uav]]`): each UAV flies its own airframe, senses through its own
//! errors and loses its actuator at its drawn time, while the reward and the metrics stay of
//! the true state.

use std::{path::Path, sync::Arc};

use fireswarm_sim::{policy::Geometric, rollout::play_episode, FireSwarmEnv, Scenario};

/// The small isotropic fire of `tests/env.rs`, three UAVs, and `extra` appended.
const SMALL: &str = r#"
[fire]
nx = 101
ny = 101
cell_m = 20.0
ignition = { x_m = 1000.0, y_m = 1000.0, radius_m = 100.0 }
spread = { model = "isotropic", rate_mps = 1.0 }
[fleet]
n_uavs = 3
start_x_m = 500.0
start_y_m = 1000.0
[env]
start_s = 100.0
duration_s = 600.0
d_des = 150.0
"#;

fn small(extra: &str) -> (Scenario, FireSwarmEnv) {
    small_with(extra, &[])
}

fn small_with(extra: &str, set: &[&str]) -> (Scenario, FireSwarmEnv) {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s =
        Scenario::from_toml_with(&format!("{SMALL}{extra}"), "small", "small", Path::new("."), &set).unwrap();
    let env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
    (s, env)
}

#[test]
fn each_uav_flies_its_own_speed_range() {
    let (_, mut env) = small("[[fleet.uav]]\nagent = 1\nv_min_mps = 20\nv_max_mps = 32\n");
    env.reset(0);
    assert_eq!(env.uavs()[1].speed_mps, 20.0, "the fleet's 18 m/s, clamped into its own range");
    assert_eq!(env.uavs()[0].speed_mps, 18.0);
    for (v, want) in [(1.0, [25.0, 32.0, 25.0]), (-1.0, [12.0, 20.0, 12.0])] {
        for _ in 0..60 {
            env.step(&[[0.0, 0.0, v, 1.0, 1.0]; 3]).unwrap();
        }
        let speeds: Vec<f64> = env.uavs().iter().map(|u| u.speed_mps).collect();
        for (got, want) in speeds.iter().zip(want) {
            assert!((got - want).abs() < 1e-9, "v_d = {v}: {speeds:?}, expected {want:?}");
        }
        // The speed observation is of its own range: 1 at its own v_max.
        if v == 1.0 {
            let obs = env.output().observations;
            let dim = env.obs_dim();
            assert!((0..3).all(|i| (obs[i * dim + 2] - 1.0).abs() < 1e-6), "{obs:?}");
        }
    }
}

#[test]
fn an_actuator_fault_halves_the_turn_rate_from_its_drawn_time() {
    // Without the tangent's weight the correction is the heading set-point: east, north, west
    // and south in turn, a square flown with 90° turns at the saturated rate. Far apart, so
    // that the UAVs never meet.
    let set = ["fleet.spacing_m=300", "uav.tangent_weight=0"];
    let (_, mut env) = small_with("[[fleet.uav]]\nagent = 2\nfault_at_s = [150, 250]\n", &set);
    env.reset(3);
    let fault_s = env.fault_time_s(2).expect("a drawn time");
    assert!((150.0..=250.0).contains(&fault_s) && env.fault_time_s(0).is_none());
    let dt = 1.0;
    let mut rates = vec![];
    for step in 0..400 {
        let t = step as f64 * dt;
        let before: Vec<f64> = env.uavs().iter().map(|u| u.heading_rad).collect();
        let [a0, a1] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]][(step / 15) % 4];
        env.step(&[[a0, a1, 0.0, 1.0, 1.0]; 3]).unwrap();
        let turned =
            |i: usize| fireswarm_sim::uav::wrap_angle(env.uavs()[i].heading_rad - before[i]).abs() / dt;
        rates.push((t, turned(0), turned(2)));
    }
    let max_rate = |from: f64, to: f64, k: usize| {
        rates
            .iter()
            .filter(|r| r.0 >= from && r.0 < to)
            .map(|r| if k == 0 { r.1 } else { r.2 })
            .fold(0.0, f64::max)
    };
    assert!(max_rate(0.0, 1e9, 0) <= 0.5 + 1e-9);
    assert!(
        (max_rate(0.0, fault_s - 1.0, 2) - 0.5).abs() < 1e-6,
        "before: {}",
        max_rate(0.0, fault_s - 1.0, 2)
    );
    assert!(max_rate(fault_s, 1e9, 2) <= 0.25 + 1e-9, "after: {}", max_rate(fault_s, 1e9, 2));
}

#[test]
fn a_biased_front_reading_flies_the_bias_off_the_true_front_and_the_metrics_see_it() {
    let fly = |extra: &str| {
        let (s, mut env) = small(extra);
        play_episode(&mut env, &mut Geometric::new(s.config.geometric), 0, s.config.eval, 0, &mut |_| {})
            .unwrap()
    };
    let truth = fly("");
    let bias = "phi_bias_m = 40\n";
    let biased = fly(&format!(
        "[[fleet.uav]]\nagent = 0\n{bias}[[fleet.uav]]\nagent = 1\n{bias}[[fleet.uav]]\nagent = 2\n{bias}"
    ));
    // Each UAV believes itself 40 m farther out than it is and flies onto the front it reads:
    // 40 m inside the true one, which the tracking error (of the truth) reports.
    assert!(truth.tracking_error_m < 15.0, "{}", truth.tracking_error_m);
    assert!(
        (biased.tracking_error_m - 40.0).abs() < 12.0,
        "tracking {} m with a 40 m bias (truth {})",
        biased.tracking_error_m,
        truth.tracking_error_m
    );
}

#[test]
fn own_views_differ_only_for_the_listed_uav_and_the_same_seed_draws_the_same_noise() {
    let extra = "[[fleet.uav]]\nagent = 1\nposition_noise_m = 5\nphi_noise_m = 3\ndirection_noise_deg = 10\n";
    let (s, mut env) = small(extra);
    env.reset(5);
    for _ in 0..20 {
        env.step(&[[0.0, 0.0, 0.0, 1.0, 1.0]; 3]).unwrap();
    }
    assert_eq!((env.view_uavs()[0], env.view_samples()[0]), (env.uavs()[0], env.samples()[0]));
    assert_eq!((env.view_uavs()[2], env.view_samples()[2]), (env.uavs()[2], env.samples()[2]));
    let (seen, true_) = (env.view_uavs()[1], env.uavs()[1]);
    assert!(seen.x_m != true_.x_m && seen.heading_rad == true_.heading_rad);
    assert!(env.view_samples()[1].phi_m != env.samples()[1].phi_m);
    assert!((env.view_distance(0, 1) - env.distance(0, 1)).abs() > 0.0);
    assert_eq!(env.view_distance(0, 2), env.distance(0, 2));

    let run = |seed| {
        let mut env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
        let mut rows = Vec::new();
        play_episode(&mut env, &mut Geometric::new(s.config.geometric), seed, s.config.eval, 0, &mut |r| {
            rows.push((r.x_m.to_bits(), r.y_m.to_bits()))
        })
        .unwrap();
        rows
    };
    assert_eq!(run(4), run(4));
    assert_ne!(run(4), run(5));
}

#[test]
fn bad_entries_name_their_key() {
    for (extra, key) in [
        ("[[fleet.uav]]\nagent = 3\n", "fleet.uav[0].agent"),
        ("[[fleet.uav]]\nagent = 0\nv_max_mps = 5\n", "fleet.uav[0].v_max_mps"),
        ("[[fleet.uav]]\nagent = 0\nposition_noise_m = -2\n", "fleet.uav[0].position_noise_m"),
        ("[[fleet.uav]]\nagent = 0\nfault_at_s = [10, 5]\n", "fleet.uav[0].fault_at_s"),
        ("[[fleet.uav]]\nagent = 0\nturn = 1\n", "turn"),
    ] {
        let err = Scenario::from_toml(&format!("{SMALL}{extra}"), "small", "small", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{extra}: {err}");
    }
}
