//! The learner backend, chosen here and nowhere else: the training loop, the policies and
//! `fireswarm eval` hold a [`Learner`] and use it through the `DdpgLearner` trait.

use fireswarm_learn::{ActionSpec, CandleDdpg, DdpgConfig};

/// The DDPG implementation every run trains (candle, on the CPU).
pub type Learner = CandleDdpg;

/// Fresh learners for `n_agents` UAVs observing `obs_dim` numbers each, networks initialised
/// from `seed`.
pub fn new_learner(n_agents: usize, obs_dim: usize, ddpg: DdpgConfig, seed: u64) -> anyhow::Result<Learner> {
    Ok(CandleDdpg::new(n_agents, obs_dim, action_spec(), ddpg, seed)?)
}

/// The action layout the learners are built for (bounds and head names).
pub fn action_spec() -> ActionSpec {
    ActionSpec::fireswarm()
}
