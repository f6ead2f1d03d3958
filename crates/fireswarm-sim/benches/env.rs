//! Environment speed: agent-steps per second for the 5-UAV built-in scenario on its
//! precomputed fire, one core, constant actions (the policy's cost is not counted).
//! `cargo bench -p fireswarm-sim --bench env`
#![allow(missing_docs)]

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fireswarm_sim::{FireSwarmEnv, Scenario};

fn env_step(c: &mut Criterion) {
    for name in ["paper-3uav", "paper-5uav"] {
        let scenario = Scenario::builtin(name).unwrap();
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
