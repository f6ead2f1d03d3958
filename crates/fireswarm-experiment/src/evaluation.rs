//! Evaluation episodes (no exploration) and their summary, shared by `run` and `eval`.

use fireswarm_sim::{
    metrics::EpisodeMetrics, policy::Policy, rollout::play_episode, rollout::TrajectoryRow, seeds, Event,
    FireSwarmEnv, Scenario,
};
use serde::{Deserialize, Serialize};

use std::sync::Arc;

use fireswarm_fire::FireHistory;

use crate::progress;

/// The scenario's fire history, computed once, with a progress bar.
pub fn fire_history(scenario: &Scenario, quiet: bool) -> Arc<FireHistory> {
    let bar = progress::bar(1000, "fire history", quiet);
    let fire = scenario.fire_history(&mut |f| bar.set_position((f * 1000.0) as u64));
    bar.finish_and_clear();
    Arc::new(fire)
}

/// Means over evaluation episodes (SPEC §4 metrics; see docs/environment.md, "Metrics").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    /// Mean neighbour spacing, metres.
    pub spacing_mean_m: f64,
    /// Standard deviation of the neighbour spacings, metres.
    pub spacing_std_m: f64,
    /// `spacing_std_m / spacing_mean_m`, averaged per episode.
    pub spacing_cv: f64,
    /// Mean `|Phi|` at the UAVs, metres.
    pub tracking_error_m: f64,
    /// Fraction of agent-steps over burned ground.
    pub burned_fraction: f64,
    /// Fraction of the front within reach of a UAV at the end.
    pub coverage: f64,
    /// Mean over episodes and agents of the per-agent episode return.
    pub avg_episode_reward: f64,
    /// Mean over episodes of the team return (sum over agents).
    pub avg_team_return: f64,
    /// Near misses (pairs closer than `env.d_collision_m`), summed over episodes.
    pub near_misses: usize,
    /// The smallest separation of two UAVs in any episode, metres (`null` for one UAV).
    #[serde(deserialize_with = "fireswarm_sim::metrics::null_as_infinity")]
    pub min_separation_m: f64,
    /// Agent-steps whose commands the collision avoidance replaced, summed over episodes.
    #[serde(default)]
    pub avoided_steps: usize,
    /// Episodes that ended because a UAV left the domain.
    pub left_domain: usize,
    /// Episodes averaged.
    pub episodes: usize,
}

/// Means over `episodes` of `n` agents.
pub fn summarise(episodes: &[EpisodeMetrics], n: usize) -> EvalSummary {
    let mean =
        |f: &dyn Fn(&EpisodeMetrics) -> f64| episodes.iter().map(f).sum::<f64>() / episodes.len() as f64;
    EvalSummary {
        spacing_mean_m: mean(&|m| m.spacing_mean_m),
        spacing_std_m: mean(&|m| m.spacing_std_m),
        spacing_cv: mean(&|m| m.spacing_cv),
        tracking_error_m: mean(&|m| m.tracking_error_m),
        burned_fraction: mean(&|m| m.burned_fraction),
        coverage: mean(&|m| m.coverage),
        avg_episode_reward: mean(&|m| m.team_return / n as f64),
        avg_team_return: mean(&|m| m.team_return),
        near_misses: episodes.iter().map(|m| m.near_misses).sum(),
        min_separation_m: episodes.iter().map(|m| m.min_separation_m).fold(f64::INFINITY, f64::min),
        avoided_steps: episodes.iter().map(|m| m.avoided_steps).sum(),
        left_domain: episodes.iter().filter(|m| matches!(m.event, Some(Event::LeftDomain { .. }))).count(),
        episodes: episodes.len(),
    }
}

/// Plays `eval.episodes` episodes with `policy`, episode `k` from the seed stream `eval/k` of
/// `seed`, calling `on_row` for every agent and step.
pub fn evaluate(
    env: &mut FireSwarmEnv,
    policy: &mut dyn Policy,
    scenario: &Scenario,
    seed: u64,
    quiet: bool,
    on_row: &mut dyn FnMut(TrajectoryRow),
) -> anyhow::Result<Vec<EpisodeMetrics>> {
    let eval = scenario.config.eval;
    let bar = progress::bar(eval.episodes as u64, "evaluating", quiet);
    let mut episodes = Vec::with_capacity(eval.episodes);
    for k in 0..eval.episodes {
        let m = play_episode(env, policy, seeds::derive(seed, &format!("eval/{k}")), eval, k, on_row)?;
        episodes.push(m);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(episodes)
}
