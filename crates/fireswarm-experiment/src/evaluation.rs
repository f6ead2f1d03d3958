//! Evaluation episodes (no exploration) and their summary, shared by `run` and `eval`.

use fireswarm_sim::{
    fires::stream, metrics::EpisodeMetrics, policy::Policy, rollout::play_episode, rollout::TrajectoryRow,
    seeds, Event, FirePool, FireSwarmEnv, Fires, Scenario,
};
use serde::{Deserialize, Serialize};

use std::sync::Arc;

use fireswarm_fire::FireHistory;

use crate::progress;

/// The scenario's fire history, computed once (with a progress bar) or taken from the
/// [fire cache](crate::fire_cache).
pub fn fire_history(scenario: &Scenario, quiet: bool) -> Arc<FireHistory> {
    let bar = progress::bar(1000, "fire history", quiet);
    let fire = crate::fire_cache::FireCache::global()
        .history_with_progress(scenario, &mut |f| bar.set_position((f * 1000.0) as u64));
    bar.finish_and_clear();
    fire
}

/// A run's fires: one history for every episode, computed once (a scenario without
/// `[draw]`), or a pool per seed stream of drawn fires (training, validation, evaluation).
pub struct RunFires<'a> {
    scenario: &'a Scenario,
    seed: u64,
    one: Option<Arc<FireHistory>>,
    training: std::sync::OnceLock<Fires>,
    validation: std::sync::OnceLock<Fires>,
}

impl<'a> RunFires<'a> {
    /// The fires of run `seed` on `scenario` (its one fire computed now, with a progress bar).
    pub fn new(scenario: &'a Scenario, seed: u64, quiet: bool) -> Self {
        let one = (!scenario.draws_fires()).then(|| fire_history(scenario, quiet));
        Self {
            scenario,
            seed,
            one,
            training: std::sync::OnceLock::new(),
            validation: std::sync::OnceLock::new(),
        }
    }

    /// Fires of seed stream `name` (see [`stream`]): the one fire, or a pool of `size`.
    pub fn stream(&self, name: &str, size: usize) -> Fires {
        match &self.one {
            Some(fire) => Fires::One(fire.clone()),
            None => Fires::Pool(Arc::new(
                FirePool::new(self.scenario, self.seed, name, size).expect("a scenario with [draw]"),
            )),
        }
    }

    /// Training's fires: the pool of `draw.pool` (one pool however often it is asked for,
    /// so that its cost is the run's).
    pub fn training(&self) -> Fires {
        self.training
            .get_or_init(|| {
                self.stream(stream::TRAIN, self.scenario.config.draw.as_ref().map_or(1, |d| d.pool))
            })
            .clone()
    }

    /// Model selection's fires: a pool of `size` (one pool however often it is asked for).
    pub fn validation(&self, size: usize) -> Fires {
        self.validation.get_or_init(|| self.stream(stream::VALIDATE, size)).clone()
    }

    /// What training's fires cost: its pool's and model selection's, the fires computed and
    /// the seconds spent on them (solves and the distances their snapshots filled).
    pub fn training_cost(&self) -> fireswarm_sim::fires::PoolCost {
        let (a, b) = (
            self.training.get().map(Fires::cost).unwrap_or_default(),
            self.validation.get().map(Fires::cost).unwrap_or_default(),
        );
        fireswarm_sim::fires::PoolCost { fires: a.fires + b.fires, seconds: a.seconds + b.seconds }
    }

    /// Evaluation's fires: one per evaluation episode.
    pub fn evaluation(&self) -> Fires {
        self.stream(stream::EVAL, self.scenario.config.eval.episodes)
    }
}

/// The fire `fireswarm fire` shows: the scenario's one, or (with `[draw]`) fire `k` of the
/// training pool of run seed `seed`.
pub fn shown_fire(scenario: &Scenario, seed: u64, k: usize) -> fireswarm_fire::FireModel {
    match FirePool::new(scenario, seed, stream::TRAIN, k + 1) {
        Some(pool) => pool.model(k).clone(),
        None => scenario.fire.clone(),
    }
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
    /// The spacing CV of the pairs beside each other around the fire, averaged per episode
    /// (`EpisodeMetrics::spacing_cv_around`: shows a fleet bunched on part of the front).
    #[serde(default)]
    pub spacing_cv_around: f64,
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
        spacing_cv_around: mean(&|m| m.spacing_cv_around),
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
/// `seed` (and on fire `k` of `env`'s pool, when it draws its fires), calling `on_row` for
/// every agent and step.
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
        if let Fires::Pool(pool) = env.fires() {
            env.select_fire(k % pool.len())?;
        }
        let m = play_episode(env, policy, seeds::derive(seed, &format!("eval/{k}")), eval, k, on_row)?;
        episodes.push(m);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(episodes)
}
