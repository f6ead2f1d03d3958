//! What a run's fire pool costs: computes the first K fires of a scenario's training pool
//! (`[draw]`) one after another on one thread and prints each one's time and shape.
//!
//! `cargo run --release -p fireswarm-sim --example fire_pool -- [SCENARIO] [K] [SEED]`
//! (defaults: wildfires-5uav, 10, 0).

use std::time::Instant;

use fireswarm_sim::{fires::stream, FirePool, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("wildfires-5uav", String::as_str);
    let k: usize = args.get(2).map_or(10, |s| s.parse().expect("K: a number"));
    let seed: u64 = args.get(3).map_or(0, |s| s.parse().expect("SEED: a number"));
    let scenario = Scenario::load(name, &[]).expect("a scenario with [draw]");
    let pool = FirePool::new(&scenario, seed, stream::TRAIN, k).expect("a scenario with [draw]");
    let all = Instant::now();
    for i in 0..k {
        let started = Instant::now();
        let fire = pool.fire(i);
        let last = fire.times_s().len() - 1;
        let stats = fire.stats(last);
        let c = pool.config(i);
        println!(
            "fire {i}: {:.3} s, perimeter {:.0} m at {:.0} s, {} shifts, fuel {}",
            started.elapsed().as_secs_f64(),
            stats.perimeter_m,
            stats.t_s,
            c.wind_shifts.len(),
            if c.fuel.is_some() { "patches" } else { "uniform" }
        );
    }
    println!("{k} fires: {:.2} s", all.elapsed().as_secs_f64());
}
