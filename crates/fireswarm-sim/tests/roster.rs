//! UAVs that leave and join mid-episode (`[[roster]]`): the ring re-links, `d_des` follows the
//! fleet's size, the metrics count only the UAVs in flight, and the geometric controller
//! spreads the remaining fleet out again: an instant's chords on an elongated front vary by
//! tens of per cent as the UAVs go round it, so the spacing is judged as the episode metrics
//! judge it, each pair's distance averaged over a window of 60 s (SPEC §4) first.
//! `-- --nocapture` prints the recovery.

use std::sync::Arc;

use fireswarm_sim::{
    metrics::mean_std,
    policy::{Geometric, Policy},
    FireSwarmEnv, Scenario,
};

/// The ring-pair distances of the UAVs in flight, in the order of the pair's first UAV.
fn pairs(env: &FireSwarmEnv) -> Vec<f64> {
    let ring = env.ring();
    (0..env.n_agents())
        .filter(|&i| env.in_flight()[i] && ring.counts_pair(i))
        .map(|i| env.distance(i, ring.next[i]))
        .collect()
}

/// Steps of the window the episode metrics average over (paper-5uav: 10 % of 600 s).
const WINDOW: usize = 60;

/// The spacing CV of the episode metrics over a window of steps (each pair's distance averaged
/// over it first), and the mean spacing over `d_des`.
fn windowed(steps: &[Vec<f64>], d_des: f64) -> (f64, f64) {
    let k = steps[0].len();
    let mean: Vec<f64> =
        (0..k).map(|p| steps.iter().map(|s| s[p]).sum::<f64>() / steps.len() as f64).collect();
    let (m, std) = mean_std(&mean);
    (std / m, m / d_des)
}

#[test]
fn a_fleet_that_loses_a_uav_mid_episode_closes_the_gap_within_two_minutes() {
    closes_the_gap_after_a_departure("index");
}

/// The same under the angular neighbour rule: the ring of the four is re-linked by bearing.
#[test]
fn a_fleet_with_angular_neighbours_closes_the_gap_within_two_minutes() {
    closes_the_gap_after_a_departure("angular");
}

/// The same under the `along` rule: the four re-linked along the front and spaced by their
/// shares of it.
#[test]
fn a_fleet_spaced_along_the_front_closes_the_gap_within_two_minutes() {
    closes_the_gap_after_a_departure("along");
}

fn closes_the_gap_after_a_departure(rule: &str) {
    let leave_s = 300.0;
    let set = [format!("roster=[{{agent = 2, leave_s = {leave_s}}}]"), format!("env.neighbours=\"{rule}\"")];
    let scenario = Scenario::load("paper-5uav", &set).unwrap();
    let fire = Arc::new(scenario.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&scenario, fire);
    let mut policy = Geometric::new(scenario.config.geometric);
    let mut actions = vec![[0.0; 5]; 5];
    env.reset(0);
    let (mut worst_cv, mut ratio, mut near_misses, mut d_des_before) = (0.0f64, (f64::MAX, 0.0f64), 0, 0.0);
    let (mut history, mut d_des): (Vec<Vec<f64>>, Vec<f64>) = (Vec::new(), Vec::new());
    loop {
        policy.act(&env, &mut actions);
        let out = env.step(&actions).unwrap();
        near_misses += out.new_near_misses;
        let done = out.truncated[0] || out.terminated[0];
        assert!(out.event.is_none(), "{:?}", out.event);
        let t = env.step_index() as f64 * scenario.config.env.dt_s;
        if t < leave_s {
            assert_eq!(env.ring().count, 5);
            d_des_before = env.d_des_m();
        } else {
            // The ring closes over the gap: 2 is nobody's neighbour (and by index, 1 and 3 are
            // each other's).
            assert_eq!(env.ring().count, 4);
            assert!((0..5).all(|i| env.neighbours(i).all(|j| j != 2)));
            if rule == "index" {
                assert_eq!((env.ring().next[1], env.ring().prev[3]), (3, 1));
            }
            assert_eq!(env.output().rewards[2], 0.0, "a UAV not in flight earns nothing");
            if t == leave_s {
                // d_des follows the fleet's size: the chord of four, not five (coverage).
                let ratio = env.d_des_m() / d_des_before;
                let want = (std::f64::consts::PI / 4.0).sin() / (std::f64::consts::PI / 5.0).sin();
                assert!((ratio - want).abs() < 0.02, "d_des ratio {ratio:.3}, want {want:.3}");
            }
            history.push(pairs(&env));
            d_des.push(env.d_des_m());
            if t >= leave_s + 120.0 {
                let window_d_des = d_des[d_des.len() - WINDOW..].iter().sum::<f64>() / WINDOW as f64;
                let (cv, r) = windowed(&history[history.len() - WINDOW..], window_d_des);
                if (t as usize) % 20 == 0 {
                    println!("window to {t:3.0} s: spacing CV {cv:.3}, mean spacing / d_des {r:.3}");
                }
                worst_cv = worst_cv.max(cv);
                ratio = (ratio.0.min(r), ratio.1.max(r));
            }
        }
        if done {
            break;
        }
    }
    println!(
        "{rule} rule, after UAV 2 left at {leave_s} s: from 120 s on, worst spacing CV {worst_cv:.3}, mean spacing / d_des {:.3}-{:.3}; near misses {near_misses}",
        ratio.0, ratio.1
    );
    assert!(worst_cv <= 0.15, "CV {worst_cv:.3}");
    // Around the new d_des: the chords of an elongated front are shorter than the coverage
    // rule's circle's (the spacing / d_des of every table), but not by more than a fifth.
    assert!(ratio.0 >= 0.8 && ratio.1 <= 1.05, "mean spacing / d_des {ratio:?}");
    assert_eq!(near_misses, 0);
}

#[test]
fn a_uav_that_joins_waits_on_its_place_and_then_flies_in_the_ring() {
    let set = ["roster=[{agent = 0, join_s = 60.0}]".to_string()];
    let scenario = Scenario::load("paper-3uav", &set).unwrap();
    let fire = Arc::new(scenario.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&scenario, fire);
    let mut policy = Geometric::new(scenario.config.geometric);
    let mut actions = vec![[0.0; 5]; 3];
    env.reset(4);
    let start = env.uavs()[0];
    assert_eq!(env.ring().count, 2);
    assert!(env.observations()[..env.obs_dim()].iter().all(|&v| v == 0.0), "nothing to see before it flies");
    for _ in 0..59 {
        policy.act(&env, &mut actions);
        env.step(&actions).unwrap();
    }
    assert_eq!(env.uavs()[0], start, "it waits on its starting-line place");
    assert!(env.distance(0, 1).is_infinite(), "and is nobody's neighbour");
    policy.act(&env, &mut actions);
    env.step(&actions).unwrap();
    assert_eq!((env.ring().count, env.ring().next[2]), (3, 0));
    policy.act(&env, &mut actions);
    env.step(&actions).unwrap();
    assert_ne!(env.uavs()[0], start, "then it flies");
}

#[test]
fn a_roster_naming_a_uav_outside_the_fleet_is_refused() {
    let set = ["roster=[{agent = 5, leave_s = 10.0}]".to_string()];
    let e = Scenario::load("paper-3uav", &set).unwrap_err().to_string();
    assert!(e.contains("roster[0].agent") && e.contains("outside a fleet of 3"), "{e}");
}

#[test]
fn fly_first_flies_a_smaller_fleet_of_the_same_environment_and_then_the_whole_one() {
    let scenario = Scenario::load("paper-5uav", &[]).unwrap();
    let fire = Arc::new(scenario.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(&scenario, fire.clone());
    let mut policy = Geometric::new(scenario.config.geometric);
    let mut actions = vec![[0.0; 5]; 5];
    env.reset(1);
    let d_des_5 = env.d_des_m();
    env.fly_first(Some(3)).unwrap();
    env.reset(1);
    assert_eq!(env.in_flight(), [true, true, true, false, false]);
    assert_eq!((env.ring().count, env.ring().next[2], env.ring().prev[0]), (3, 0, 2));
    let want = (std::f64::consts::PI / 3.0).sin() / (std::f64::consts::PI / 5.0).sin();
    assert!((env.d_des_m() / d_des_5 - want).abs() < 1e-9, "coverage d_des of three");
    // The three fly a starting line of three, centred where the fleet's is.
    let mut three = env.uavs()[..3].to_vec();
    let small = Scenario::load("paper-5uav", &["fleet.n_uavs=3".to_string()]).unwrap();
    let mut alone = FireSwarmEnv::new(&small, fire);
    alone.reset(1);
    for (a, b) in three.iter().zip(alone.uavs()) {
        assert!((a.x_m - b.x_m).abs() < 1e-9 && (a.y_m - b.y_m).abs() < 1e-9, "{a:?} {b:?}");
    }
    let parked = env.uavs()[3];
    for _ in 0..30 {
        policy.act(&env, &mut actions);
        let out = env.step(&actions).unwrap();
        assert_eq!((out.rewards[3], out.rewards[4]), (0.0, 0.0), "UAVs out of flight earn nothing");
    }
    assert_eq!(env.uavs()[3], parked, "and do not move");
    three.copy_from_slice(&env.uavs()[..3]);
    assert!(three.iter().zip(alone.uavs()).all(|(a, b)| a != b), "the three fly");
    // Back to the whole fleet at the next reset.
    env.fly_first(None).unwrap();
    env.reset(1);
    assert_eq!((env.ring().count, env.d_des_m()), (5, d_des_5));
    assert!(env.in_flight().iter().all(|&a| a));
    for m in [0, 6] {
        let e = env.fly_first(Some(m)).unwrap_err().to_string();
        assert!(e.contains(&format!("cannot fly {m} of the fleet's 5")), "{e}");
    }
    let with_roster =
        Scenario::load("paper-5uav", &["roster=[{agent = 0, join_s = 6.0}]".to_string()]).unwrap();
    let mut env = FireSwarmEnv::new(&with_roster, Arc::new(with_roster.fire_history(&mut |_| {})));
    assert!(env.fly_first(Some(3)).unwrap_err().to_string().contains("roster"));
}
