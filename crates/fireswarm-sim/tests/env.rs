//! End-to-end behaviour of the environment and the geometric controller.

use std::{path::Path, sync::Arc};

use fireswarm_sim::{
    policy::{Geometric, Policy},
    rollout::play_episode,
    scenario::GeometricConfig,
    Event, FireSwarmEnv, Scenario, SimError,
};

/// A small, fast scenario: a 2 km domain, isotropic fire, three UAVs.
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
duration_s = 300.0
d_des = 150.0
"#;

fn small(extra: &str) -> (Scenario, Arc<fireswarm_fire::FireHistory>) {
    let s = Scenario::from_toml(&format!("{SMALL}{extra}"), "small", "small", Path::new(".")).unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    (s, fire)
}

#[test]
fn same_seed_gives_bit_identical_trajectories() {
    let (s, fire) = small("");
    let run = |seed| {
        let mut env = FireSwarmEnv::new(&s, fire.clone());
        let mut rows = Vec::new();
        let mut policy = Geometric::new(s.config.geometric);
        play_episode(&mut env, &mut policy, seed, s.config.eval, 0, &mut |r| rows.push(r)).unwrap();
        rows.iter().map(|r| (r.x_m.to_bits(), r.y_m.to_bits(), r.reward.to_bits())).collect::<Vec<_>>()
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8));
}

#[test]
fn geometric_controller_reaches_the_front_and_spreads_out() {
    let (s, fire) = small("");
    let mut env = FireSwarmEnv::new(&s, fire);
    let mut policy = Geometric::new(s.config.geometric);
    let m = play_episode(&mut env, &mut policy, 1, s.config.eval, 0, &mut |_| {}).unwrap();
    assert_eq!(m.event, None, "no crash");
    assert_eq!(m.steps, 300);
    // The fleet starts 300 m from the front; by the end it flies on it.
    assert!(m.tracking_error_m < 15.0, "tracking error {} m", m.tracking_error_m);
    // Three UAVs are all neighbours; on a 400 m-radius front they cannot all be 150 m apart,
    // but the spacing error must be far below that of the tight starting line (60 m).
    assert!(m.spacing_mean_m > 100.0, "mean spacing {}", m.spacing_mean_m);
    assert!(m.coverage > 0.0);
}

#[test]
fn observations_have_the_documented_layout() {
    let (s, fire) = small("extra_obs = [\"phi\", \"heading\", \"bearings\"]\n");
    let mut env = FireSwarmEnv::new(&s, fire);
    assert_eq!(env.obs_dim(), 5 + 2 + 1 + 2 + 4);
    let obs = env.reset(3).to_vec();
    let u = env.uavs()[0];
    assert!((obs[0] as f64 - u.x_m / 2000.0).abs() < 1e-6);
    assert!((obs[2] as f64 - 18.0 / 25.0).abs() < 1e-6);
    // Distances to agents 1 then 2, over d_des.
    assert!((obs[5] as f64 - env.distance(0, 1) / 150.0).abs() < 1e-6);
    assert!((obs[6] as f64 - env.distance(0, 2) / 150.0).abs() < 1e-6);
    assert!(obs.iter().all(|v| v.is_finite()));
}

#[test]
fn gaps_are_along_front_offsets_to_both_index_neighbours() {
    let (s, fire) = small("extra_obs = [\"phi\", \"gaps\"]\n");
    let mut env = FireSwarmEnv::new(&s, fire);
    assert_eq!(env.obs_dim(), 5 + 2 + 1 + 2);
    let obs = env.reset(3).to_vec();
    let phi = env.samples()[1].phi_m;
    let want_phi = phi.signum() * (phi.abs() / fireswarm_sim::env::PHI_OBS_SCALE_M).ln_1p();
    let o = &obs[env.obs_dim()..2 * env.obs_dim()];
    assert!((o[7] as f64 - want_phi).abs() < 1e-6);
    let (u, t) = (env.uavs()[1], env.samples()[1].tangent);
    for (k, j) in [0usize, 2].into_iter().enumerate() {
        let v = env.uavs()[j];
        let gap = ((v.x_m - u.x_m) * t.0 + (v.y_m - u.y_m) * t.1) / 150.0;
        assert!((o[8 + k] as f64 - gap).abs() < 1e-5, "neighbour {j}");
    }
}

#[test]
fn reward_is_paper_eq_10_on_the_new_state() {
    let (s, fire) = small("");
    let mut env = FireSwarmEnv::new(&s, fire);
    env.reset(5);
    let actions = vec![[0.3, -0.2, 0.1, 0.5, 0.5]; 3];
    let out = env.step(&actions).unwrap();
    let (r, infos) = (out.rewards.to_vec(), out.infos.to_vec());
    for i in 0..3 {
        let u = env.uavs()[i];
        let info = infos[i];
        // Distances in metres (SPEC §4).
        let spacing: f64 = env.neighbours(i).map(|j| (env.distance(i, j) - 150.0).abs()).sum();
        let e = fireswarm_sim::uav::wrap_angle(info.heading_setpoint_rad - u.heading_rad).abs()
            / std::f64::consts::PI
            + (info.speed_setpoint_mps - u.speed_mps).abs() / 25.0;
        let burned = if info.phi_m < 0.0 { 100.0 } else { 0.0 };
        let want = -20.0 * info.phi_m.abs() - 20.0 * e - 20.0 * spacing - burned;
        assert!((info.spacing_error - spacing / 150.0).abs() < 1e-12, "federation's dev_i is relative");
        assert!((r[i] - want).abs() < 1e-9, "agent {i}: {} vs {want}", r[i]);
        // v_d = 0.1 maps onto 12 + 0.55 * 13 m/s.
        assert!((info.speed_setpoint_mps - (12.0 + 0.55 * 13.0)).abs() < 1e-12);
    }
}

/// The learning-only evenness term (`g_even`, `train.evenness`) takes `w |d_(i,i-1) -
/// d_(i,i+1)|` off each UAV's eq. 10 reward, on the same state, and nothing else.
#[test]
fn the_evenness_term_charges_each_uav_its_distance_from_midway() {
    let s = Scenario::from_toml(&SMALL.replace("n_uavs = 3", "n_uavs = 4"), "four", "four", Path::new("."))
        .unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let w = 3.5;
    let reward = fireswarm_sim::scenario::RewardConfig { g_even: w, ..s.config.reward };
    let (mut paper, mut even) =
        (FireSwarmEnv::new(&s, fire.clone()), FireSwarmEnv::with_reward(&s, fire, reward));
    let actions = vec![[0.3, -0.2, 0.1, 0.5, 0.5]; 4];
    paper.reset(5);
    even.reset(5);
    let (r0, r1) =
        (paper.step(&actions).unwrap().rewards.to_vec(), even.step(&actions).unwrap().rewards.to_vec());
    let mut charged = 0.0;
    for i in 0..4 {
        let d: Vec<f64> = even.neighbours(i).map(|j| even.distance(i, j)).collect();
        assert_eq!(d.len(), 2, "four UAVs: two neighbours each");
        let want = r0[i] - w * (d[0] - d[1]).abs();
        assert!((r1[i] - want).abs() < 1e-9, "agent {i}: {} vs {want}", r1[i]);
        charged += r0[i] - r1[i];
    }
    // The starting line is uneven along the ring (its ends are neighbours): the term bites.
    assert!(charged > 1.0, "charged {charged}");
}

#[test]
fn bad_actions_are_refused_and_episodes_end_properly() {
    let (s, fire) = small("");
    let mut env = FireSwarmEnv::new(&s, fire.clone());
    env.reset(0);
    let mut a = vec![[0.0; 5]; 3];
    a[1][3] = f64::NAN;
    let e = env.step(&a).unwrap_err();
    assert!(matches!(e, SimError::NonFiniteAction { agent: 1, component: 3, .. }), "{e}");
    assert!(matches!(env.step(&a[..2]), Err(SimError::ActionCount { expected: 3, got: 2 })));

    // Truncation at the time limit, not termination.
    let mut env = FireSwarmEnv::new(&s, fire.clone());
    let mut policy = Geometric::new(s.config.geometric);
    env.reset(0);
    let mut actions = vec![[0.0; 5]; 3];
    let mut steps = 0;
    loop {
        policy.act(&env, &mut actions);
        let out = env.step(&actions).unwrap();
        steps += 1;
        if out.truncated[0] {
            assert!(!out.terminated.iter().any(|&t| t));
            break;
        }
    }
    assert_eq!(steps, 300);
    assert!(matches!(env.step(&actions), Err(SimError::EpisodeOver)));

    // Flying west at full speed leaves the domain: terminated, with the event.
    let mut env = FireSwarmEnv::new(&s, fire.clone());
    env.reset(0);
    let west = [[-1.0, 0.0, 1.0, 1.0, 1.0]; 3];
    let event = loop {
        // Steer hard left of the tangent until the fleet flies out.
        let out = env.step(&west).unwrap();
        if out.terminated[0] {
            break out.event;
        }
        assert!(!out.truncated[0], "should have left the domain");
    };
    assert!(matches!(event, Some(Event::LeftDomain { .. })), "{event:?}");

    // Two UAVs started on top of each other: by default a near miss that is counted once
    // while they stay close, and the episode goes on ...
    let crowded = SMALL.replace("start_y_m = 1000.0", "start_y_m = 1000.0\nspacing_m = 0.0\njitter_m = 0.0");
    let scenario = |extra: &str| {
        Scenario::from_toml(&crowded.replace("[env]", &format!("[env]\n{extra}")), "c", "c", Path::new("."))
            .unwrap()
    };
    let mut env = FireSwarmEnv::new(&scenario(""), fire.clone());
    env.reset(0);
    // Pull the three apart in speed: 0 and 1 stay together, 2 slows down.
    let step = |env: &mut FireSwarmEnv| {
        let out = env
            .step(&[[0.0, 0.0, 1.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0, 1.0], [0.0, 0.0, -1.0, 1.0, 1.0]])
            .unwrap();
        (out.terminated[0], out.new_near_misses, out.min_separation_m, out.infos[2].near_miss)
    };
    assert!(!step(&mut env).0);
    let (mut counted, mut min_sep) = (0, f64::INFINITY);
    for _ in 0..20 {
        let (terminated, new, sep, _) = step(&mut env);
        assert!(!terminated);
        counted += new;
        min_sep = min_sep.min(sep);
    }
    assert_eq!(counted, 0, "pairs close from the start are not new near misses");
    assert!(min_sep < 5.0 && step(&mut env).2 < 5.0, "0 and 1 fly together");
    assert!(!step(&mut env).3, "2 has left them behind");
    // ... or, opted in, the end of the episode.
    let mut env = FireSwarmEnv::new(&scenario("on_collision = \"terminate\""), fire);
    env.reset(0);
    let out = env.step(&[[0.0; 5]; 3]).unwrap();
    assert!(out.terminated.iter().all(|&t| t));
    assert!(matches!(out.event, Some(Event::Collision { a: 0, b: 1, .. })));
}

#[test]
fn near_misses_are_counted_when_two_uavs_meet() {
    // Two UAVs 100 m apart across the x axis, steered by absolute headings (tangent weight 0):
    // one north, one south. Mirror images of each other, they meet on the line between them
    // once and fly on apart. Steps of 0.1 s at the slowest speed close at most 2.4 m a step,
    // so the 5 m near-miss zone cannot be stepped over.
    let text = SMALL
        .replace("n_uavs = 3", "n_uavs = 2\nspacing_m = 100.0\njitter_m = 0.0\nspeed_mps = 12.0")
        .replace("duration_s = 300.0", "duration_s = 30.0\ndt_s = 0.1\nsubsteps = 1")
        .replace("[env]", "[uav]\ntangent_weight = 0.0\n[env]");
    let s = Scenario::from_toml(&text, "meet", "meet", Path::new(".")).unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&s, fire);
    env.reset(0);
    let mut recorder = fireswarm_sim::EpisodeRecorder::new(&env, s.config.eval);
    let actions = [[0.0, 1.0, -1.0, 1.0, 1.0], [0.0, -1.0, -1.0, 1.0, 1.0]];
    let mut seen_close = 0;
    loop {
        let out = env.step(&actions).unwrap();
        seen_close += out.infos.iter().filter(|i| i.near_miss).count();
        let done = out.truncated[0] || out.terminated[0];
        assert!(!out.terminated[0], "a near miss does not end the episode by default");
        let out = env.output();
        recorder.record(&env, &out);
        if done {
            break;
        }
    }
    let m = recorder.finish(&env);
    assert_eq!(m.near_misses, 1, "one encounter, however many steps it lasts");
    assert!(seen_close >= 2, "both UAVs are flagged while close");
    assert!(m.min_separation_m < 5.0, "{}", m.min_separation_m);
    assert!(env.distance(0, 1) > 100.0, "they flew on apart");
}

#[test]
fn coverage_spacing_follows_the_growing_front() {
    let (_, fire) = small("");
    let text = SMALL.replace("d_des = 150.0", "d_des = \"coverage\"");
    let cov = Scenario::from_toml(&text, "c", "c", Path::new(".")).unwrap();
    let mut env = FireSwarmEnv::new(&cov, fire);
    env.reset(0);
    // At t = 100 s the front is a 200 m circle: R_eq = 200, d_des = 2 * 200 * sin(π/3).
    let want = 2.0 * 200.0 * (std::f64::consts::PI / 3.0).sin();
    assert!((env.d_des_m() / want - 1.0).abs() < 0.01, "{} vs {want}", env.d_des_m());
}

#[test]
fn chord_spacing_is_coverage_on_a_circle_and_shorter_on_an_elongated_front() {
    let (_, fire) = small("");
    let text = SMALL.replace("d_des = 150.0", "d_des = \"chord\"");
    let chord = Scenario::from_toml(&text, "c", "c", Path::new(".")).unwrap();
    let mut env = FireSwarmEnv::new(&chord, fire);
    env.reset(0);
    let want = 2.0 * 200.0 * (std::f64::consts::PI / 3.0).sin();
    assert!((env.d_des_m() / want - 1.0).abs() < 0.01, "{} vs {want}", env.d_des_m());
    // A wind-driven ellipse: the chords of three UAVs spread by arc cut across it.
    let windy = |rule: &str| {
        let text = SMALL.replace("d_des = 150.0", &format!("d_des = \"{rule}\"")).replace("start_s = 100.0", "start_s = 300.0").replace(
            "spread = { model = \"isotropic\", rate_mps = 1.0 }",
            "spread = { model = \"elliptical\", head_mps = 1.5, midflame_wind_mps = 8.0, wind_deg = 30.0 }",
        );
        let s = Scenario::from_toml(&text, "w", "w", Path::new(".")).unwrap();
        let mut env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
        env.reset(0);
        env.d_des_m()
    };
    let (coverage, chord) = (windy("coverage"), windy("chord"));
    assert!(chord < 0.97 * coverage && chord > 0.5 * coverage, "chord {chord} m, coverage {coverage} m");
}

#[test]
fn geometric_controller_keeps_a_large_fleet_from_colliding() {
    let set = [
        "fleet.n_uavs=12".to_string(),
        "env.d_des=coverage".to_string(),
        "env.on_collision=terminate".to_string(),
    ];
    let s = Scenario::from_toml_with(SMALL, "small", "small", Path::new("."), &set).unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&s, fire);
    let mut policy = Geometric::new(s.config.geometric);
    for seed in 0..3 {
        let m = play_episode(&mut env, &mut policy, seed, s.config.eval, 0, &mut |_| {}).unwrap();
        assert_eq!(m.event, None, "seed {seed}: {:?} after {} steps", m.event, m.steps);
    }
    // Without the separation term the same fleet collides on its way to the front.
    let mut policy =
        Geometric::new(fireswarm_sim::scenario::GeometricConfig { separation_m: 0.0, ..s.config.geometric });
    let crashed = (0..3)
        .filter(|&seed| {
            play_episode(&mut env, &mut policy, seed, s.config.eval, 0, &mut |_| {}).unwrap().event.is_some()
        })
        .count();
    assert!(crashed > 0, "the test should exercise the separation term");
}

/// Flies the tangent at one speed with full gains: twelve of them converge onto the front.
struct Tangent;

impl Policy for Tangent {
    fn act(&mut self, _env: &FireSwarmEnv, actions: &mut [fireswarm_sim::Action]) {
        actions.fill([0.0, 0.0, 0.0, 1.0, 1.0]);
    }
}

/// Twelve UAVs started 10 m apart on the small scenario, with `extra` overrides.
fn crowded(extra: &str) -> (Scenario, FireSwarmEnv) {
    let set = ["fleet.n_uavs=12".to_string(), "fleet.spacing_m=10".to_string(), extra.to_string()];
    let s = Scenario::from_toml_with(SMALL, "small", "small", Path::new("."), &set).unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let env = FireSwarmEnv::new(&s, fire);
    (s, env)
}

#[test]
fn the_shield_keeps_a_tangent_following_fleet_apart() {
    let near_misses = |shield: &str| {
        let (s, mut env) = crowded(&format!("env.shield_m={shield}"));
        (0..3)
            .map(|seed| play_episode(&mut env, &mut Tangent, seed, s.config.eval, 0, &mut |_| {}).unwrap())
            .map(|m| (m.near_misses, m.min_separation_m))
            .fold((0, f64::INFINITY), |a, m| (a.0 + m.0, a.1.min(m.1)))
    };
    let (without, _) = near_misses("0");
    let (with, closest) = near_misses("40");
    assert!(without > 0, "the test must exercise the shield");
    assert!(with < without, "{with} near misses with the shield, {without} without");
    assert!(closest > 0.0);
}

#[test]
fn collision_avoidance_keeps_a_converging_fleet_above_its_floor() {
    // The crowded start with the tangent policy, and with random actions: without avoidance
    // both have near misses, with it none.
    struct Random(u64);
    impl Policy for Random {
        fn act(&mut self, _env: &FireSwarmEnv, actions: &mut [fireswarm_sim::Action]) {
            for a in actions.iter_mut().flatten() {
                self.0 += 1;
                *a = (fireswarm_sim::seeds::splitmix64(self.0) >> 11) as f64 / (1u64 << 52) as f64 - 1.0;
            }
        }
    }
    let run = |horizon_s: &str, policy: &mut dyn Policy| {
        let (s, mut env) = crowded(&format!("env.avoid_horizon_s={horizon_s}"));
        let mut metrics = (0, 0);
        for seed in 0..3 {
            let m = play_episode(&mut env, policy, seed, s.config.eval, 0, &mut |_| {}).unwrap();
            metrics = (metrics.0 + m.near_misses, metrics.1 + m.avoided_steps);
        }
        metrics
    };
    for policy in [&mut Tangent as &mut dyn Policy, &mut Random(7)] {
        let (without, idle) = run("0", policy);
        let (with, avoided) = run("4", policy);
        assert!(without > 0 && idle == 0, "the test must exercise the avoidance: {without} near misses");
        assert!(avoided > 0);
        assert_eq!(with, 0, "{with} near misses with the avoidance ({avoided} agent-steps avoided)");
    }
}

#[test]
fn with_the_tracking_prior_a_policy_that_outputs_nothing_tracks_the_front() {
    let tracking = |prior: &str| {
        let set = [format!("env.track_prior_m={prior}")];
        let s = Scenario::from_toml_with(SMALL, "small", "small", Path::new("."), &set).unwrap();
        let mut env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
        let m = play_episode(&mut env, &mut Tangent, 0, s.config.eval, 0, &mut |_| {}).unwrap();
        m.tracking_error_m
    };
    // The fleet starts 300 m outside the front: flying the tangent alone keeps it off the
    // front, the prior's pull brings it there.
    let (without, with) = (tracking("0"), tracking("50"));
    assert!(with < 5.0 && without > 50.0, "tracking error {with} m with the prior, {without} m without");
}

#[test]
fn with_both_priors_a_policy_that_outputs_nothing_flies_like_the_geometric_controller() {
    let fly = |set: &[&str], policy: &mut dyn Policy| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let s = Scenario::from_toml_with(SMALL, "small", "small", Path::new("."), &set).unwrap();
        let mut env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
        play_episode(&mut env, policy, 0, s.config.eval, 0, &mut |_| {}).unwrap()
    };
    let cfg = GeometricConfig { separation_m: 0.0, ..GeometricConfig::default() };
    let controller = fly(&["env.duration_s=900"], &mut Geometric::new(cfg));
    let priors = ["env.track_prior_m=50", "env.spacing_prior=1", "env.duration_s=900"];
    let residual = fly(&priors, &mut Tangent);
    let tracking_only = fly(&[priors[0], priors[2]], &mut Tangent);
    for (name, a, b) in [
        ("tracking", controller.tracking_error_m, residual.tracking_error_m),
        ("spacing CV", controller.spacing_cv, residual.spacing_cv),
    ] {
        assert!(
            (a - b).abs() <= 1e-6 * a.abs().max(1.0),
            "{name}: controller {a}, nothing on both priors {b}"
        );
    }
    // Without the spacing prior the same policy leaves the spacing to chance (the CV is the
    // episode's mean, the spreading out from the starting line included).
    assert!(
        tracking_only.spacing_cv > 1.1 * residual.spacing_cv,
        "CV {} on the tracking prior alone, {} on both",
        tracking_only.spacing_cv,
        residual.spacing_cv
    );
    // The controller flown on an environment with the priors leaves their share to them.
    let shared = fly(&priors, &mut Geometric::new(cfg));
    assert!(
        (shared.spacing_cv - controller.spacing_cv).abs() <= 1e-6,
        "{} vs {}",
        shared.spacing_cv,
        controller.spacing_cv
    );
}

#[test]
fn the_priors_are_back_on_for_a_learner_flying_after_the_controller() {
    let set: Vec<String> = ["env.track_prior_m=50", "env.spacing_prior=1", "env.duration_s=300"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let s = Scenario::from_toml_with(SMALL, "small", "small", Path::new("."), &set).unwrap();
    let history = Arc::new(s.fire_history(&mut |_| {}));
    // A learner's own loop (the trainer's, Python's): reset, then step, no `set_priors`.
    let rewards = |env: &mut FireSwarmEnv| {
        env.reset(0);
        let actions = vec![[0.0, 0.0, 0.0, 1.0, 1.0]; env.n_agents()];
        (0..50).map(|_| env.step(&actions).unwrap().rewards.iter().sum::<f64>()).collect::<Vec<_>>()
    };
    let fresh = rewards(&mut FireSwarmEnv::new(&s, history.clone()));
    let mut env = FireSwarmEnv::new(&s, history);
    play_episode(&mut env, &mut Geometric::new(GeometricConfig::default()), 0, s.config.eval, 0, &mut |_| {})
        .unwrap();
    assert_eq!(rewards(&mut env), fresh);
}

/// Under `env.neighbours = "angular"` every step's reward charges each UAV its distance to
/// the two UAVs beside it around the fire's centroid, whatever their indices; UAVs flown by
/// random actions cross, so that those are not always the index neighbours.
#[test]
fn the_angular_rule_takes_the_neighbours_beside_each_uav_around_the_fire() {
    use rand::{RngExt, SeedableRng};
    let five = SMALL.replace("n_uavs = 3", "n_uavs = 5");
    let s = Scenario::from_toml(&format!("{five}neighbours = \"angular\"\n"), "five", "five", Path::new("."))
        .unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let centroids = fire.burned_centroids();
    let (cx, cy): (Vec<f64>, Vec<f64>) = centroids.iter().map(|c| c.unwrap()).unzip();
    let mut env = FireSwarmEnv::new(&s, fire.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    env.reset(3);
    let (mut steps, mut differ) = (0, 0);
    while steps < 300 {
        let actions: Vec<[f64; 5]> =
            (0..5).map(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0))).collect();
        let out = env.step(&actions).unwrap();
        let (spacing, done) = (
            out.infos.iter().map(|i| i.spacing_error).collect::<Vec<_>>(),
            out.terminated[0] || out.truncated[0],
        );
        steps += 1;
        // The order of bearing from the centroid, counter-clockwise.
        let t = env.time_s();
        let centre = (fire.interpolate(&cx, t), fire.interpolate(&cy, t));
        let bearing = |i: usize| (env.uavs()[i].y_m - centre.1).atan2(env.uavs()[i].x_m - centre.0);
        let mut order: Vec<usize> = (0..5).collect();
        order.sort_by(|&a, &b| bearing(a).total_cmp(&bearing(b)));
        for (k, &i) in order.iter().enumerate() {
            let beside = [order[(k + 4) % 5], order[(k + 1) % 5]];
            let mut got: Vec<usize> = env.neighbours(i).collect();
            got.sort();
            let mut want = beside.to_vec();
            want.sort();
            assert_eq!(got, want, "step {steps}, UAV {i}");
            let charged: f64 = beside.iter().map(|&j| (env.distance(i, j) - env.d_des_m()).abs()).sum();
            assert!((spacing[i] * env.d_des_m() - charged).abs() < 1e-9, "step {steps}, UAV {i}");
            let mut index = vec![(i + 4) % 5, (i + 1) % 5];
            index.sort();
            differ += usize::from(want != index);
        }
        if done {
            break;
        }
    }
    assert!(steps > 50 && differ > 0, "{steps} steps, {differ} UAV-steps off the index ring");
}

/// Flies random actions from its own seed, whatever the fleet observes.
struct Wander(rand_chacha::ChaCha8Rng);

impl Policy for Wander {
    fn act(&mut self, _env: &FireSwarmEnv, actions: &mut [[f64; 5]]) {
        use rand::RngExt;
        for a in actions {
            *a = std::array::from_fn(|_| self.0.random_range(-1.0..=1.0));
        }
    }
}

/// `spacing_cv_around` measures the pairs beside each other around the fire whatever the
/// rule: the same fleet (random actions do not read the rule) gives the same figure under
/// both rules, it is the angular rule's own `spacing_cv`, and the index ring of a fleet that
/// has passed itself measures something else.
#[test]
fn the_spacing_around_the_fire_is_the_same_under_either_neighbour_rule() {
    use rand::SeedableRng;
    let five = SMALL.replace("n_uavs = 3", "n_uavs = 5");
    let play = |rule: &str| {
        let toml = format!("{five}neighbours = \"{rule}\"\n");
        let s = Scenario::from_toml(&toml, "five", "five", Path::new(".")).unwrap();
        let fire = Arc::new(s.fire_history(&mut |_| {}));
        let mut env = FireSwarmEnv::new(&s, fire);
        let mut policy = Wander(rand_chacha::ChaCha8Rng::seed_from_u64(3));
        play_episode(&mut env, &mut policy, 3, s.config.eval, 0, &mut |_| {}).unwrap()
    };
    let (index, angular) = (play("index"), play("angular"));
    assert_eq!(index.spacing_cv_around, angular.spacing_cv_around);
    assert_eq!(angular.spacing_cv, angular.spacing_cv_around);
    assert!(index.spacing_cv_around > 0.0);
    assert!(
        (index.spacing_cv - index.spacing_cv_around).abs() > 0.01,
        "index {} around {}",
        index.spacing_cv,
        index.spacing_cv_around
    );
}

/// The `along` rule: every step, each UAV's neighbours are the two beside it in the order of
/// its nearest point along the front (recomputed here from the fire's own front), the shares
/// of the front between neighbours go once round it, and `arc_gaps` reads them.
#[test]
fn the_along_rule_takes_the_neighbours_beside_each_uav_along_the_front() {
    use rand::{RngExt, SeedableRng};
    let five = SMALL.replace("n_uavs = 3", "n_uavs = 5");
    let toml = format!("{five}neighbours = \"along\"\nextra_obs = [\"arc_gaps\"]\n");
    let s = Scenario::from_toml(&toml, "five", "five", Path::new(".")).unwrap();
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&s, fire.clone());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    env.reset(3);
    let dim = env.obs_dim();
    let mut steps = 0;
    while steps < 300 {
        let actions: Vec<[f64; 5]> =
            (0..5).map(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0))).collect();
        let out = env.step(&actions).unwrap();
        let done = out.terminated[0] || out.truncated[0];
        steps += 1;
        let t = env.time_s();
        let share = |i: usize| fire.front_share_at(env.uavs()[i].x_m, env.uavs()[i].y_m, t).unwrap();
        let mut order: Vec<usize> = (0..5).collect();
        order.sort_by(|&a, &b| share(a).total_cmp(&share(b)));
        let mut once_round = 0.0;
        for (k, &i) in order.iter().enumerate() {
            let (prev, next) = (order[(k + 4) % 5], order[(k + 1) % 5]);
            assert_eq!((env.ring().prev[i], env.ring().next[i]), (prev, next), "step {steps}, UAV {i}");
            let (behind, ahead) = env.front_gaps(i).unwrap();
            once_round += ahead;
            // The observation's last two values: log2(1 + N share), behind then ahead.
            let o = &env.observations()[i * dim + dim - 2..(i + 1) * dim];
            assert!((o[0] as f64 - (1.0 + 5.0 * behind).log2()).abs() < 1e-5, "step {steps}, UAV {i}");
            assert!((o[1] as f64 - (1.0 + 5.0 * ahead).log2()).abs() < 1e-5, "step {steps}, UAV {i}");
        }
        assert!((once_round - 1.0).abs() < 1e-9, "step {steps}: the shares sum to {once_round}");
        if done {
            break;
        }
    }
    assert!(steps > 50, "{steps} steps");
}

/// Twelve UAVs on a wind-driven fire about four times as long as it is wide: the controller
/// spacing by distance in the plane bunches (a UAV at the head of a bunch sees its neighbour
/// across the fire, near in the plane), and spacing by shares of the front spreads the fleet
/// round it.
#[test]
fn spacing_by_shares_of_the_front_spreads_a_fleet_round_an_elongated_fire() {
    const LONG: &str = r#"
[fire]
nx = 201
ny = 201
cell_m = 20.0
ignition = { x_m = 2000.0, y_m = 2000.0, radius_m = 50.0 }
spread = { model = "elliptical", head_mps = 1.33, midflame_wind_mps = 7.0, wind_deg = 45.0 }
[fleet]
n_uavs = 12
start_x_m = 1400.0
start_y_m = 2000.0
[env]
start_s = 300.0
duration_s = 600.0
d_des = "coverage"
"#;
    let play = |rule: &str| {
        let toml = format!("{LONG}neighbours = \"{rule}\"\n");
        let s = Scenario::from_toml(&toml, "long", "long", Path::new(".")).unwrap();
        let fire = Arc::new(s.fire_history(&mut |_| {}));
        let mut env = FireSwarmEnv::new(&s, fire);
        let mut policy = Geometric::new(s.config.geometric);
        play_episode(&mut env, &mut policy, 1, s.config.eval, 0, &mut |_| {}).unwrap()
    };
    let (angular, along) = (play("angular"), play("along"));
    assert_eq!(along.near_misses, 0);
    assert!(along.tracking_error_m < 15.0, "tracking {} m", along.tracking_error_m);
    assert!(along.spacing_cv_around < 0.2, "along: CV around the fire {}", along.spacing_cv_around);
    assert!(angular.spacing_cv_around > 0.5, "angular: CV around the fire {}", angular.spacing_cv_around);
}
