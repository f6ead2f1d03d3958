//! The world over gRPC on loopback: UAVs that each answer on their own fly what one
//! environment stepped in one process flies, and a UAV that stops answering is flown on its
//! last set-points without holding up the others.

use std::{
    sync::{Arc, Barrier},
    thread,
    time::Duration,
};

use fireswarm_experiment::{config::RunConfig, Method};
use fireswarm_sim::{seeds, Action, FireSwarmEnv, ACTION_DIM};
use fireswarm_world::{Lockstep, WorldConfig, WorldLink, WorldServer};

const SCENARIO: &str = r#"
name = "world-test"
[fire]
nx = 81
ny = 81
cell_m = 20.0
ignition = { x_m = 800.0, y_m = 800.0, radius_m = 100.0 }
spread = { model = "elliptical", head_mps = 1.0, midflame_wind_mps = 5.0, wind_deg = 30.0 }
[fleet]
n_uavs = 3
start_x_m = 400.0
start_y_m = 800.0
[env]
start_s = 100.0
duration_s = 60.0
"#;

const SEED: u64 = 11;
const EPISODES: usize = 2;
const LINK: Duration = Duration::from_secs(20);

fn scenario_file(dir: &tempfile::TempDir) -> String {
    let path = dir.path().join("world-test.toml");
    std::fs::write(&path, SCENARIO).unwrap();
    path.to_string_lossy().into_owned()
}

/// A UAV's deterministic, observation-dependent action (within every range).
fn policy(agent: usize, step: usize, obs: &[f32]) -> [f32; ACTION_DIM] {
    let x = obs[0] + 0.1 * agent as f32 + 0.01 * step as f32;
    [x.sin(), x.cos(), (0.7 * x).sin(), 0.5 + 0.4 * x.sin(), 0.5 + 0.4 * x.cos()]
}

/// Every UAV's observations and rewards when one process steps the environment with `policy`;
/// UAV `silent` (if any) sends nothing from step `from` of episode 0 on and flies its last
/// action until episode 1.
fn in_process(path: &str, silent: Option<(usize, usize)>) -> Vec<Vec<(Vec<f32>, f64)>> {
    let config = RunConfig::load(path, &[]).unwrap();
    let learn = config.learn(Method::Ddpg).unwrap().unwrap();
    let scenario = config.scenario;
    let reward = learn.train.reward_factors.over(scenario.config.reward);
    let mut env = FireSwarmEnv::with_reward(&scenario, Arc::new(scenario.fire_history(&mut |_| {})), reward);
    let (n, d) = (env.n_agents(), env.obs_dim());
    let mut seen = vec![Vec::new(); n];
    let mut actions: Vec<Action> = vec![[0.0; ACTION_DIM]; n];
    for episode in 0..EPISODES {
        let mut obs = env.reset(seeds::derive(SEED, &format!("train/{episode}"))).to_vec();
        for step in 0.. {
            for (i, a) in actions.iter_mut().enumerate() {
                let quiet = silent.is_some_and(|(s, from)| s == i && episode == 0 && step >= from);
                if !quiet {
                    let p = policy(i, step, &obs[i * d..(i + 1) * d]);
                    *a = p.map(f64::from);
                }
            }
            let out = env.step(&actions).unwrap();
            for (i, s) in seen.iter_mut().enumerate() {
                s.push((out.observations[i * d..(i + 1) * d].to_vec(), out.rewards[i]));
            }
            obs = out.observations.to_vec();
            if out.terminated[0] || out.truncated[0] {
                break;
            }
        }
    }
    seen
}

fn world(path: &str, step_timeout: Duration) -> WorldServer {
    let mut cfg = WorldConfig::new(path, Method::Ddpg, SEED);
    cfg.episodes = Some(EPISODES);
    cfg.step_timeout = step_timeout;
    WorldServer::start(Lockstep::new(&cfg, None).unwrap(), "127.0.0.1:0").unwrap()
}

/// Flies `episodes` of UAV `agent` through `link`; what it saw.
fn fly(link: &mut WorldLink, agent: usize, episodes: std::ops::Range<usize>) -> Vec<(Vec<f32>, f64)> {
    let mut seen = Vec::new();
    for episode in episodes {
        let mut obs = link.reset(episode).unwrap();
        for step in 0.. {
            let r = link.step(episode, step, &policy(agent, step, &obs)).unwrap();
            seen.push((r.next_obs.clone(), r.reward));
            obs = r.next_obs;
            if r.terminated || r.truncated {
                break;
            }
        }
    }
    seen
}

#[test]
fn uavs_on_their_own_links_fly_what_one_process_flies_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario_file(&dir);
    let server = world(&path, Duration::from_secs(30));
    let address = server.address.to_string();
    let flown: Vec<_> = (0..3)
        .map(|agent| {
            let address = address.clone();
            thread::spawn(move || {
                let mut link = WorldLink::connect(&address, agent, LINK).unwrap();
                fly(&mut link, agent, 0..EPISODES)
            })
        })
        .collect::<Vec<_>>()
        .into_iter()
        .map(|t| t.join().unwrap())
        .collect();
    assert_eq!(flown, in_process(&path, None));
    assert!(server.wait_finished(Some(Duration::from_secs(5))));
    let records = server.world.records();
    assert_eq!(records.len(), EPISODES);
    assert!(records.iter().all(|r| r.events.is_empty()), "{records:?}");
}

#[test]
fn a_uav_that_stops_answering_flies_its_last_set_points_and_joins_the_next_episode() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario_file(&dir);
    let server = world(&path, Duration::from_millis(300));
    let address = server.address.to_string();
    let (silent, from) = (2, 10);
    let barrier = Arc::new(Barrier::new(3));
    let mut threads = Vec::new();
    for agent in 0..2 {
        let (address, barrier) = (address.clone(), barrier.clone());
        threads.push(thread::spawn(move || {
            let mut link = WorldLink::connect(&address, agent, LINK).unwrap();
            let mut seen = fly(&mut link, agent, 0..1);
            // Episode 1 waits until the silent UAV has asked for it.
            barrier.wait();
            seen.extend(fly(&mut link, agent, 1..2));
            seen
        }));
    }
    let world = server.world.clone();
    let mut link = WorldLink::connect(&address, silent, LINK).unwrap();
    let mut obs = link.reset(0).unwrap();
    let mut seen = Vec::new();
    for step in 0..from {
        let r = link.step(0, step, &policy(silent, step, &obs)).unwrap();
        seen.push((r.next_obs.clone(), r.reward));
        obs = r.next_obs;
    }
    // Silent until the world has left it out...
    while world.position().present[silent] {
        thread::sleep(Duration::from_millis(10));
    }
    let late = link.step(0, from, &policy(silent, from, &obs)).unwrap_err().to_string();
    assert!(late.contains("left out") || late.contains("the world is at step"), "{late}");
    // ...then it asks for episode 1 and is in it from its start.
    let rejoin = thread::spawn(move || fly(&mut link, silent, 1..2));
    let asked =
        |p: fireswarm_world::Position| p.wants[silent] == Some(1) || (p.episode == 1 && p.ready[silent]);
    while !asked(world.position()) {
        thread::sleep(Duration::from_millis(10));
    }
    barrier.wait();
    let mut flown: Vec<_> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    let own_later = rejoin.join().unwrap();
    let expect = in_process(&path, Some((silent, from)));
    // The silent UAV saw its first steps, then what the others flew with its set-points.
    seen.extend(own_later);
    flown.push(seen);
    let steps0 = expect[0].len() - flown[silent].len() + from;
    let mut want_silent = expect[silent][..from].to_vec();
    want_silent.extend_from_slice(&expect[silent][steps0..]);
    assert_eq!(flown[0], expect[0]);
    assert_eq!(flown[1], expect[1]);
    assert_eq!(flown[silent], want_silent);
    let records = server.world.records();
    let left_out = &records[0].events;
    assert_eq!(left_out.len(), 1, "{left_out:?}");
    assert_eq!((left_out[0].uav, left_out[0].step), (silent, from));
    assert!(left_out[0].event.contains("last set-points"), "{left_out:?}");
    assert!(records[1].events.iter().any(|e| e.uav == silent && e.event == "joined again"), "{records:?}");
}

#[test]
fn bad_requests_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario_file(&dir);
    let server = world(&path, Duration::from_secs(5));
    let address = server.address.to_string();
    let err = WorldLink::connect(&address, 3, LINK).err().unwrap().to_string();
    assert!(err.contains("agent 3") && err.contains("3 UAVs"), "{err}");
    let mut link = WorldLink::connect(&address, 0, LINK).unwrap();
    assert!(link.reset(EPISODES).unwrap_err().to_string().contains("episodes 0..2"));
    let err = link.step(0, 0, &[0.0; 3]).unwrap_err().to_string();
    assert!(err.contains("5 values"), "{err}");
    let err = link.step(0, 0, &[0.0, f32::NAN, 0.0, 0.0, 0.0]).unwrap_err().to_string();
    assert!(err.contains("a1 is NaN"), "{err}");
    let err = link.step(0, 0, &[0.0; 5]).unwrap_err().to_string();
    assert!(err.contains("not started"), "{err}");
    let mut cfg = WorldConfig::new(path.as_str(), Method::Vdn, 0);
    cfg.episodes = Some(1);
    assert!(Lockstep::new(&cfg, None).err().unwrap().to_string().contains("on their own"));
}

#[test]
fn a_uav_left_out_is_given_the_step_timeout_to_join_a_later_episode() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario_file(&dir);
    let mut cfg = WorldConfig::new(path.as_str(), Method::Ddpg, SEED);
    cfg.episodes = Some(EPISODES);
    cfg.step_timeout = Duration::from_millis(800);
    cfg.join_timeout = Duration::from_millis(300);
    let server = WorldServer::start(Lockstep::new(&cfg, None).unwrap(), "127.0.0.1:0").unwrap();
    let address = server.address.to_string();
    let threads: Vec<_> = (0..2)
        .map(|agent| {
            let address = address.clone();
            thread::spawn(move || {
                let mut link = WorldLink::connect(&address, agent, LINK).unwrap();
                fly(&mut link, agent, 0..EPISODES).len()
            })
        })
        .collect();
    // UAV 2 misses episode 0 altogether and comes to episode 1 after the others.
    let world = server.world.clone();
    while !(world.position().episode == 1 && world.position().ready[..2] == [true, true]) {
        thread::sleep(Duration::from_millis(5));
    }
    let mut link = WorldLink::connect(&address, 2, LINK).unwrap();
    let late = fly(&mut link, 2, 1..2).len();
    let steps: Vec<usize> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    let records = server.world.records();
    assert_eq!(steps[0], records[0].steps + records[1].steps);
    assert_eq!(late, records[1].steps);
    assert!(
        records[0].events.iter().any(|e| e.uav == 2 && e.event.starts_with("did not join")),
        "{records:?}"
    );
    assert!(records[1].events.iter().any(|e| e.uav == 2 && e.event == "joined again"), "{records:?}");
}
