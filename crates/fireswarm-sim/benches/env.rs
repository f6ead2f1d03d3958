//! Environment speed: agent-steps per second for the built-in scenarios on their precomputed
//! fire, one core, constant actions (the policy's cost is not counted); paper-5uav also with
//! its collision avoidance off, to show what the avoidance costs.
//! `cargo bench -p fireswarm-sim --bench env`
#![allow(missing_docs)]

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fireswarm_sim::{FireSwarmEnv, Scenario};

fn env_step(c: &mut Criterion) {
    for (name, avoidance) in [("paper-3uav", true), ("paper-5uav", true), ("paper-5uav", false)] {
        let mut scenario = Scenario::builtin(name).unwrap();
        if !avoidance {
            scenario.config.env.avoid_horizon_s = 0.0;
        }
        let name = if avoidance { name.to_string() } else { format!("{name}_no_avoidance") };
        let fire = Arc::new(scenario.fire_history(&mut |_| {}));
        let mut env = FireSwarmEnv::new(&scenario, fire);
        let n = env.n_agents();
        // Fly the tangent at mid speed with full gains: the fleet circles the fire.
        let actions = vec![[0.0, 0.0, 0.0, 1.0, 1.0]; n];
        let mut group = c.benchmark_group("env");
        group.throughput(Throughput::Elements(n as u64));
        let mut seed = 0;
        env.reset(seed);
        group.bench_function(format!("step_{name}"), |b| {
            b.iter(|| {
                let out = env.step(&actions).unwrap();
                if out.terminated[0] || out.truncated[0] {
                    seed += 1;
                    env.reset(seed);
                }
            })
        });
        group.finish();
    }
}

criterion_group!(benches, env_step);
criterion_main!(benches);
