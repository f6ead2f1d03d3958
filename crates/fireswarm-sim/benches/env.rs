//! Environment speed: agent-steps per second for the built-in scenarios on their precomputed
//! fire, one core, constant actions (the policy's cost is not counted); paper-5uav also
//! without its collision avoidance and without any of the learning recipe's opt-ins, to show
//! what each costs; scale-20uav under each neighbour rule.
//! `cargo bench -p fireswarm-sim --bench env`
#![allow(missing_docs)]

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fireswarm_sim::{scenario::NeighbourRule, FireSwarmEnv, Scenario};

fn env_step(c: &mut Criterion) {
    // The built-ins as they are; paper-5uav without its collision avoidance; and with none of
    // the learning recipe's opt-ins (the paper's environment: no shield, no avoidance, no extra
    // observations, world-frame corrections); scale-20uav under each neighbour rule (the
    // `along` rule finds every UAV's place on the front each step).
    for (name, variant) in [
        ("paper-3uav", ""),
        ("paper-5uav", ""),
        ("paper-5uav", "_no_avoidance"),
        ("paper-5uav", "_paper_env"),
        ("scale-20uav", ""),
        ("scale-20uav", "_angular"),
        ("scale-20uav", "_along"),
    ] {
        let mut scenario = Scenario::builtin(name).unwrap();
        let env = &mut scenario.config.env;
        match variant {
            "_no_avoidance" => env.avoid_horizon_s = 0.0,
            "_paper_env" => {
                env.avoid_horizon_s = 0.0;
                env.shield_m = 0.0;
                env.extra_obs.clear();
                env.action_frame = fireswarm_sim::scenario::ActionFrame::World;
            }
            "_angular" => env.neighbours = NeighbourRule::Angular,
            "_along" => env.neighbours = NeighbourRule::Along,
            _ => {}
        }
        let name = format!("{name}{variant}");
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
