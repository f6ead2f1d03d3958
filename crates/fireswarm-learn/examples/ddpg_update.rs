//! DDPG updates for profilers (callgrind counts their instructions; docs/performance.md):
//! `cargo build --release -p fireswarm-learn --example ddpg_update &&
//! valgrind --tool=callgrind target/release/examples/ddpg_update gemm 5 110`
//! runs 110 updates of 5 stacked agents on the `gemm` (or `candle`) backend at the bench's
//! sizes (obs 5 + N - 1, batch 64, hidden 64). Instructions per update: the difference between
//! two counts (e.g. 110 and 10 updates) over the difference in updates, which takes out the
//! start-up.

use fireswarm_learn::{ActionSpec, Batch, CandleDdpg, DdpgConfig, DdpgLearner, GemmDdpg};

#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    fireswarm_learn::use_one_thread();
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: ddpg_update candle|gemm AGENTS UPDATES";
    let (backend, n, updates) = match args.as_slice() {
        [_, b, n, u] => (b.as_str(), n.parse().expect(usage), u.parse().expect(usage)),
        _ => panic!("{usage}"),
    };
    let cfg = DdpgConfig::default();
    let obs = 5 + n - 1;
    let mut learner: Box<dyn DdpgLearner> = match backend {
        "candle" => Box::new(CandleDdpg::new(n, obs, ActionSpec::example(), cfg, 1).unwrap()),
        "gemm" => Box::new(GemmDdpg::new(n, obs, ActionSpec::example(), cfg, 1).unwrap()),
        _ => panic!("{usage}"),
    };
    let v = |len: usize, k: f32| (0..len).map(|i| ((i as f32) * k).sin()).collect::<Vec<f32>>();
    let b = cfg.batch;
    let batch = Batch {
        size: b,
        obs: v(n * b * obs, 0.37),
        actions: v(n * b * 5, 0.11).iter().map(|x| x.abs()).collect(),
        rewards: v(n * b, 0.7),
        next_obs: v(n * b * obs, 0.41),
        not_done: vec![1.0; n * b],
    };
    let mut critic = 0.0;
    for _ in 0..updates {
        critic += learner.update(&batch).unwrap().critic[0];
    }
    println!("{backend}, {n} agents, {updates} updates: critic loss sum {critic}");
}
