//! The learner backend, chosen here and nowhere else: the training loop, the policies and
//! `fireswarm eval` hold a [`Learner`] and use it through the `DdpgLearner` trait.

use fireswarm_learn::{ActionSpec, DdpgConfig, GemmDdpg};
use fireswarm_sim::ACTION_HEADS;

/// The DDPG implementation every run trains: host buffers and direct gemm calls, equal to the
/// bit to the candle reference backend (`fireswarm_learn::CandleDdpg`) and faster (docs/performance.md).
pub type Learner = GemmDdpg;

/// Fresh learners for `n_agents` UAVs observing `obs_dim` numbers each, networks initialised
/// from `seed`.
pub fn new_learner(n_agents: usize, obs_dim: usize, ddpg: DdpgConfig, seed: u64) -> anyhow::Result<Learner> {
    Ok(GemmDdpg::new(n_agents, obs_dim, action_spec(), ddpg, seed)?)
}

/// The environment's action layout (`fireswarm_sim::ACTION_HEADS`) as the learners' heads,
/// with the heads the paper federates marked.
pub fn action_spec() -> ActionSpec {
    let ranges: Vec<(&str, usize, f64, f64)> =
        ACTION_HEADS.iter().map(|h| (h.name, h.components.len(), h.low, h.high)).collect();
    let federated: Vec<&str> = ACTION_HEADS.iter().filter(|h| h.federated).map(|h| h.name).collect();
    ActionSpec::from_ranges(&ranges)
        .and_then(|s| s.federating(&federated))
        .expect("the environment's heads are [-1, 1] or [0, 1]")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learners_heads_are_the_environments() {
        let spec = action_spec();
        assert_eq!(spec.dim(), fireswarm_sim::ACTION_DIM);
        let names: Vec<&str> = spec.heads.iter().map(|h| h.name.as_str()).collect();
        assert_eq!(names, ["heading", "v_d", "k_phi", "k_v"]);
        assert_eq!(spec.bounds()[3], (0.0, 1.0));
        let federated: Vec<&str> =
            spec.heads.iter().filter(|h| h.federated).map(|h| h.name.as_str()).collect();
        assert_eq!(federated, ["v_d", "k_v"], "the paper's velocity-related heads (SPEC §6)");
    }
}
