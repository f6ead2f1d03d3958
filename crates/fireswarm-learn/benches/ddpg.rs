//! DDPG speed on one core: one full update (critic step, actor step, two soft updates) for 1,
//! 3 and 5 stacked agents and the batch-1 actor forward pass, on the backend runs train
//! (`GemmDdpg`) and on the candle reference (`candle_*`), with the paper's sizes (hidden 64,
//! batch 64) and fireswarm's observation (5 + N - 1) and action (5).
//! `cargo bench -p fireswarm-learn --bench ddpg`; agent-updates/s = N / time per update.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fireswarm_learn::{ActionSpec, Batch, CandleDdpg, DdpgConfig, DdpgLearner, GemmDdpg};

/// The allocator the `fireswarm` binary uses (see its `main.rs`); `--features system-alloc`
/// measures with the system's instead.
#[cfg(not(feature = "system-alloc"))]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn batch(n: usize, b: usize, obs: usize) -> Batch {
    let v = |len: usize, k: f32| (0..len).map(|i| ((i as f32) * k).sin()).collect::<Vec<f32>>();
    Batch {
        size: b,
        obs: v(n * b * obs, 0.37),
        actions: v(n * b * 5, 0.11).iter().map(|x| x.abs()).collect(),
        rewards: v(n * b, 0.7),
        next_obs: v(n * b * obs, 0.41),
        not_done: vec![1.0; n * b],
    }
}

fn ddpg(c: &mut Criterion) {
    fireswarm_learn::use_one_thread();
    let cfg = DdpgConfig::default();
    let mut group = c.benchmark_group("ddpg");
    for n in [1usize, 3, 5] {
        let obs = 5 + n - 1;
        let b = batch(n, cfg.batch, obs);
        let o: Vec<f32> = (0..n * obs).map(|i| (i as f32 * 0.3).cos()).collect();
        let mut out = vec![0.0; n * 5];
        group.throughput(Throughput::Elements(n as u64));
        // The backend every run trains, then the candle reference it equals to the bit.
        let mut learner = GemmDdpg::new(n, obs, ActionSpec::example(), cfg, 1).unwrap();
        group
            .bench_function(format!("update_{n}_agents"), |bench| bench.iter(|| learner.update(&b).unwrap()));
        group.bench_function(format!("act_batch1_{n}_agents"), |bench| {
            bench.iter(|| learner.act(&o, &mut out).unwrap())
        });
        let mut learner = CandleDdpg::new(n, obs, ActionSpec::example(), cfg, 1).unwrap();
        group.bench_function(format!("candle_update_{n}_agents"), |bench| {
            bench.iter(|| learner.update(&b).unwrap())
        });
        group.bench_function(format!("candle_act_batch1_{n}_agents"), |bench| {
            bench.iter(|| learner.act(&o, &mut out).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, ddpg);
criterion_main!(benches);
