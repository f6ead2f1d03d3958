//! Trains the fireswarm DDPG code on Pendulum-v1 (re-implemented in Rust) and prints, per seed,
//! the mean return of the last 10 episodes. DDPG usually reaches about -150 to -200 within
//! 20 000 steps.
//!
//! `cargo run --release -p fireswarm-learn --example pendulum -- [SEEDS] [STEPS]`
//! (defaults: 5 seeds, 20 000 steps).

use fireswarm_learn::{pendulum::Pendulum, CandleDdpg, DdpgConfig, NoiseConfig, Trainer};

/// The hyper-parameters used here: the paper's DDPG settings, with noise decaying over this
/// run's length.
fn config(steps: usize) -> DdpgConfig {
    DdpgConfig {
        warmup_steps: 1000,
        noise: NoiseConfig { decay_steps: steps, ..NoiseConfig::default() },
        ..DdpgConfig::default()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    fireswarm_learn::use_one_thread();
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(5);
    let steps: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(20_000);
    let cfg = config(steps);
    let spec = Pendulum::action_spec();
    let mut passed = 0;
    for seed in 0..seeds {
        let started = std::time::Instant::now();
        let learner = CandleDdpg::new(1, 3, spec.clone(), cfg, 1000 + seed)?;
        let mut trainer = Trainer::new(learner, 3, &spec, cfg, 2000 + seed, 3000 + seed);
        let mut env = Pendulum::default();
        let mut returns = Vec::new();
        let mut episode = 0u64;
        while trainer.env_steps() < steps {
            let log = trainer.train_episode(&mut env, seed * 1_000_000 + episode)?;
            returns.push(log.returns[0]);
            episode += 1;
        }
        let last: Vec<f64> = returns.iter().rev().take(10).copied().collect();
        let mean = last.iter().sum::<f64>() / last.len() as f64;
        passed += usize::from(mean > -250.0);
        println!(
            "seed {seed}: mean return of the last 10 episodes {mean:.1} ({} episodes, {:.1} s)",
            returns.len(),
            started.elapsed().as_secs_f64()
        );
    }
    println!("{passed} of {seeds} seeds better than -250");
    Ok(())
}
