//! Where an environment's episodes get their fire: one history shared by every episode (a
//! scenario without `[draw]`), or a pool of drawn fires, each computed the first time it is
//! flown and kept for the run (no episode waits on a fire twice).

use std::{
    sync::{
        atomic::{AtomicU64, AtomicUsize, Ordering},
        Arc, OnceLock,
    },
    time::Instant,
};

use fireswarm_fire::{FireConfig, FireHistory};

use crate::{
    draw::{DrawConfig, DrawnFire},
    seeds, Scenario,
};

/// The seed streams of a run's fires.
pub mod stream {
    /// Training's pool (`draw.pool` fires, flown in turn).
    pub const TRAIN: &str = "train";
    /// Model selection's validation episodes.
    pub const VALIDATE: &str = "validate";
    /// The evaluation episodes.
    pub const EVAL: &str = "eval";
}

/// The fires of one stream of a run (`train`, `validate`, `eval`, ...): fire `k` of stream
/// `s` of run seed `seed` is drawn from the seed stream `fires/s/k`.
#[derive(Debug)]
pub struct FirePool {
    draw: DrawConfig,
    fires: Vec<DrawnFire>,
    times_s: Vec<f64>,
    histories: Vec<OnceLock<Arc<FireHistory>>>,
    computed: AtomicUsize,
    compute_ns: AtomicU64,
}

/// How many fires a pool computed and what they cost.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoolCost {
    /// Fires computed.
    pub fires: usize,
    /// Seconds spent computing them (their solves and their snapshots' distances).
    pub seconds: f64,
}

impl FirePool {
    /// `size` fires of `scenario`'s `[draw]` for stream `stream` of run `seed` (drawn now,
    /// computed when first flown). `None` for a scenario without `[draw]`.
    pub fn new(scenario: &Scenario, seed: u64, stream: &str, size: usize) -> Option<Self> {
        let draw = scenario.config.draw.clone()?;
        let window = scenario.window();
        let fires = (0..size)
            .map(|k| {
                let s = seeds::derive(seed, &format!("fires/{stream}/{k}"));
                draw.fire(&scenario.config.fire, &scenario.fire, window, s)
            })
            .collect();
        Some(Self {
            draw,
            fires,
            times_s: scenario.history_times(),
            histories: (0..size).map(|_| OnceLock::new()).collect(),
            computed: AtomicUsize::new(0),
            compute_ns: AtomicU64::new(0),
        })
    }

    /// Number of fires.
    pub fn len(&self) -> usize {
        self.fires.len()
    }

    /// Whether the pool holds no fire.
    pub fn is_empty(&self) -> bool {
        self.fires.is_empty()
    }

    /// Fire `k`'s `[fire]` section.
    pub fn config(&self, k: usize) -> &FireConfig {
        &self.fires[k].config
    }

    /// Fire `k`, ready to compute.
    pub fn model(&self, k: usize) -> &fireswarm_fire::FireModel {
        &self.fires[k].model
    }

    /// The distribution the fires came from (it also draws each episode's start).
    pub fn draw(&self) -> &DrawConfig {
        &self.draw
    }

    /// Fire `k`'s history, computed on first use.
    pub fn fire(&self, k: usize) -> Arc<FireHistory> {
        self.histories[k]
            .get_or_init(|| {
                let started = Instant::now();
                let history = FireHistory::compute(&self.fires[k].model, &self.times_s, &mut |_| {});
                self.compute_ns.fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
                self.computed.fetch_add(1, Ordering::Relaxed);
                Arc::new(history)
            })
            .clone()
    }

    /// The fires computed so far and their cost: each one's solve and, wherever they were
    /// spent, the distances its snapshots computed on demand since.
    pub fn cost(&self) -> PoolCost {
        let filled: f64 = self.histories.iter().filter_map(|h| h.get()).map(|h| h.fill_seconds()).sum();
        PoolCost {
            fires: self.computed.load(Ordering::Relaxed),
            seconds: self.compute_ns.load(Ordering::Relaxed) as f64 * 1e-9 + filled,
        }
    }
}

/// An environment's fires.
#[derive(Debug, Clone)]
pub enum Fires {
    /// Every episode on the same fire.
    One(Arc<FireHistory>),
    /// Each episode on a fire of the pool (see [`crate::FireSwarmEnv::select_fire`]).
    Pool(Arc<FirePool>),
}

impl Fires {
    /// The fires of stream `stream` of run `seed` for `scenario`: a pool of `size` when it
    /// draws its fires, else `one` (its single history, computed once by the caller).
    pub fn of(
        scenario: &Scenario,
        seed: u64,
        stream: &str,
        size: usize,
        one: impl FnOnce() -> Arc<FireHistory>,
    ) -> Self {
        match FirePool::new(scenario, seed, stream, size) {
            Some(pool) => Fires::Pool(Arc::new(pool)),
            None => Fires::One(one()),
        }
    }

    /// The first fire (the one fire, or the pool's fire 0, computed if it was not yet).
    pub fn first(&self) -> Arc<FireHistory> {
        match self {
            Fires::One(f) => f.clone(),
            Fires::Pool(p) => p.fire(0),
        }
    }

    /// What the pool computed (nothing for one fire).
    pub fn cost(&self) -> PoolCost {
        match self {
            Fires::One(_) => PoolCost::default(),
            Fires::Pool(p) => p.cost(),
        }
    }
}
