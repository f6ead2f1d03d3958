//! Episodes on drawn fires (`[draw]`): each episode's fire and start come from the run's
//! seed streams, the same seed gives the same episode, and nothing starts off the grid or
//! inside the fire.

use std::sync::Arc;

use fireswarm_sim::{policy::Geometric, policy::Policy, FirePool, FireSwarmEnv, Fires, Scenario};

fn scenario(extra: &[&str]) -> Scenario {
    let mut set =
        vec!["fire.nx=200", "fire.ny=200", "fire.cell_m=20.0", "env.duration_s=120.0", "draw.pool=3"];
    set.extend_from_slice(extra);
    Scenario::load("wildfires-5uav", &set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

fn episode(env: &mut FireSwarmEnv, seed: u64, fire: Option<usize>) -> Vec<(f64, f64)> {
    if let Some(k) = fire {
        env.select_fire(k).unwrap();
    }
    env.reset(seed);
    let mut policy = Geometric::new(Default::default());
    let mut actions = vec![[0.0; 5]; env.n_agents()];
    let mut path = Vec::new();
    loop {
        policy.act(env, &mut actions);
        let out = env.step(&actions).unwrap();
        let done = out.terminated[0] || out.truncated[0];
        path.extend(env.uavs().iter().map(|u| (u.x_m, u.y_m)));
        if done {
            return path;
        }
    }
}

#[test]
fn the_same_seed_flies_the_same_drawn_episode() {
    let s = scenario(&[]);
    let pool = Arc::new(FirePool::new(&s, 4, "train", 3).unwrap());
    let mut a = FireSwarmEnv::on(&s, Fires::Pool(pool.clone()), s.config.reward);
    let mut b = FireSwarmEnv::on(
        &s,
        Fires::Pool(Arc::new(FirePool::new(&s, 4, "train", 3).unwrap())),
        s.config.reward,
    );
    assert_eq!(episode(&mut a, 11, Some(2)), episode(&mut b, 11, Some(2)));
    assert_eq!(a.fire_index(), Some(2));
    // Another fire, or another start on the same fire, is another episode.
    assert_ne!(episode(&mut a, 11, Some(1)), episode(&mut b, 11, Some(2)));
    assert_ne!(episode(&mut a, 12, Some(2)), episode(&mut b, 11, Some(2)));
    // Without a choice, the seed picks the fire.
    episode(&mut a, 11, None);
    let first = a.fire_index();
    episode(&mut b, 11, None);
    assert_eq!(first, b.fire_index());
    // Each fire was computed once, whichever environment flew it first.
    assert!(pool.cost().fires <= 3);
    // Another run seed draws other fires.
    let other = FirePool::new(&s, 5, "train", 3).unwrap();
    assert_ne!(other.config(0), pool.config(0));
    assert!(a.select_fire(3).is_err());
}

#[test]
fn drawn_starts_lie_outside_the_fire_on_the_grid() {
    let s = scenario(&[]);
    let pool = Arc::new(FirePool::new(&s, 0, "eval", 3).unwrap());
    let mut env = FireSwarmEnv::on(&s, Fires::Pool(pool), s.config.reward);
    let draw = s.config.draw.clone().unwrap();
    for seed in 0..12 {
        env.select_fire(seed as usize % 3).unwrap();
        env.reset(seed);
        let grid = *env.fire().grid();
        for (u, sample) in env.uavs().iter().zip(env.samples()) {
            assert!(grid.contains(u.x_m, u.y_m));
            // The line's centre is start_distance_m out; its ends are within half the line.
            let slack = 2.0 * s.config.fleet.spacing_m + 2.0 * s.config.fleet.jitter_m + grid.cell_m;
            assert!(
                sample.phi_m > draw.start_distance_m[0] - slack
                    && sample.phi_m < draw.start_distance_m[1] + slack,
                "seed {seed}: a UAV starts {} m from the front",
                sample.phi_m
            );
        }
    }
}

#[test]
fn a_scenario_without_draw_refuses_to_pick_a_fire() {
    let s = Scenario::load(
        "paper-3uav",
        &["fire.nx=100".into(), "fire.ny=100".into(), "fire.cell_m=40.0".into()],
    )
    .unwrap();
    assert!(FirePool::new(&s, 0, "train", 3).is_none());
    let mut env = FireSwarmEnv::new(&s, Arc::new(s.fire_history(&mut |_| {})));
    let e = env.select_fire(0).unwrap_err().to_string();
    assert!(e.contains("[draw]"), "{e}");
}

#[test]
fn draw_refuses_the_keys_it_draws_naming_them() {
    let e = Scenario::load("wildfires-5uav", &["fire.spread={model='isotropic', rate_mps=1.0}".into()])
        .unwrap_err();
    assert!(e.to_string().contains("fire.spread"), "{e}");
    let e = Scenario::load("paper-5uav", &["draw.pool=4".into()]).unwrap_err();
    assert!(e.to_string().contains("fire.spread") && e.to_string().contains("[draw]"), "{e}");
}

/// The snapshots' distances, computed on demand per tile, are the whole-grid re-distancing's
/// within 0.1 m wherever UAVs sample them, but where the sweep itself is off: on 5 fires of
/// `wildfires-5uav`'s pool as built in, in an episode of the geometric controller and one of
/// random actions (an untrained learner, which strays far wider than a trained one) on each.
///
/// The sweep carries each node's nearest segment from its neighbours and now and then keeps
/// one that is not the nearest, so its value is the larger there, by a fraction of a cell;
/// on demand every node gets the nearest. Where they differ by more than 0.1 m the on-demand
/// value must be the nearer one, and within a quarter of a cell.
#[test]
fn distances_computed_on_demand_are_the_whole_grid_ones_where_uavs_fly() {
    use fireswarm_fire::{FireHistory, Redistancing};
    let s = Scenario::load("wildfires-5uav", &[]).unwrap();
    let pool = Arc::new(FirePool::new(&s, 100, "train", 5).unwrap());
    let mut env = FireSwarmEnv::on(&s, Fires::Pool(pool.clone()), s.config.reward);
    let (mut worst, mut samples, mut over) = (0.0f64, 0usize, 0usize);
    let quarter = 0.25 * s.config.fire.cell_m.unwrap();
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    for k in 0..5 {
        let whole = FireHistory::compute_with(
            pool.model(k),
            &s.history_times(),
            &mut |_| {},
            Redistancing::WholeGrid,
        );
        for random in [false, true] {
            env.select_fire(k).unwrap();
            env.reset(k as u64);
            let mut policy = Geometric::new(Default::default());
            let mut actions = vec![[0.0; 5]; env.n_agents()];
            loop {
                if random {
                    for a in actions.iter_mut().flatten() {
                        rng ^= rng << 13;
                        rng ^= rng >> 7;
                        rng ^= rng << 17;
                        *a = (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                    }
                } else {
                    policy.act(&env, &mut actions);
                }
                let done = {
                    let out = env.step(&actions).unwrap();
                    out.terminated[0] || out.truncated[0]
                };
                let t = env.time_s();
                for (u, got) in env.uavs().iter().zip(env.samples()) {
                    let want = whole.sample(u.x_m, u.y_m, t).phi_m;
                    let (got, gap) = (got.phi_m, (got.phi_m - want).abs());
                    assert_eq!(got.signum(), want.signum(), "fire {k} at ({}, {}), {t} s", u.x_m, u.y_m);
                    if gap > 0.1 {
                        assert!(
                            got.abs() < want.abs() && gap < quarter,
                            "fire {k} at ({}, {}), {t} s: Phi {got} on demand, {want} swept",
                            u.x_m,
                            u.y_m
                        );
                        over += 1;
                    }
                    worst = worst.max(gap);
                    samples += 1;
                }
                if done {
                    break;
                }
            }
        }
    }
    eprintln!(
        "{samples} samples; largest difference in Phi {worst:.4} m; {over} over 0.1 m, each the nearer"
    );
    assert!(samples > 5 * 2 * 5 * 100, "{samples} samples");
    assert!(over * 1000 < samples, "{over} of {samples} samples differ by more than 0.1 m");
    let (filled, tiles) = pool.fire(0).tiles_filled();
    assert!(filled * 10 < tiles, "the episodes filled {filled} of the first fire's {tiles} tiles");
}
