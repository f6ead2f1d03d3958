//! Model selection during training (`train.select = "validation"`): the learners are flown
//! noise-free on validation episodes of their own seed stream (`validate/k`, never the
//! evaluation's `eval/k`) and on the scenario's `[reward]`, and the best of them are kept —
//! what SB3's evaluation callback does, without touching the evaluation episodes.
//!
//! Seed-to-seed spread of the last learners is what the learners' issue measured; a learner
//! that was better a few episodes earlier is thrown away by `select = "last"`.

use std::path::Path;

use anyhow::Context;
use fireswarm_learn::{DdpgLearner, NamedTensor};
use fireswarm_sim::{rollout::play_episode, seeds, Event, FireSwarmEnv, Fires, Scenario};

use crate::{backend::Learner, config::TrainConfig, files, policy::LearnedPolicy};

/// Prefix of the kept learners' tensors inside the trainer's checkpoint (so that a resumed run
/// selects among the same candidates as an uninterrupted one).
const PREFIX: &str = "selection.best.";
/// `[episodes done, clean]` of the kept learners, and their score's bits.
const META: &str = "selection.meta";

/// The validation columns of `validation.csv`.
const HEADER: &str = "episodes_done,team_return,tracking_error_m,spacing_cv,near_misses,left_domain,best";

/// The kept learners: the rank is `(clean, mean team return)`.
struct Best {
    episodes_done: usize,
    clean: bool,
    score: f64,
    state: Vec<NamedTensor>,
}

/// Validations of one training run.
pub struct Selection {
    env: FireSwarmEnv,
    scenario_eval: fireswarm_sim::scenario::EvalConfig,
    seed: u64,
    every: usize,
    episodes: usize,
    first: usize,
    n: usize,
    best: Option<Best>,
    rows: String,
}

impl Selection {
    /// Validations for `cfg` on the scenario's own reward (`env`), or `None` for
    /// `select = "last"`. `resumed` is the trainer's checkpoint on a resume: the kept learners
    /// come back from it and `validation.csv` keeps its rows up to it.
    pub fn new(
        scenario: &Scenario,
        env: FireSwarmEnv,
        cfg: &TrainConfig,
        seed: u64,
        dir: &Path,
        resumed: Option<(&[NamedTensor], usize)>,
    ) -> anyhow::Result<Self> {
        let first = ((cfg.validate_from * cfg.episodes as f64).ceil() as usize).max(1);
        let mut eval = scenario.config.eval;
        eval.episodes = cfg.validate_episodes;
        let mut selection = Self {
            n: env.n_agents(),
            env,
            scenario_eval: eval,
            seed,
            every: cfg.validate_every,
            episodes: cfg.episodes,
            first,
            best: None,
            rows: format!("{HEADER}\n"),
        };
        if let Some((state, done)) = resumed {
            selection.best = Self::best_from(state)?;
            let old = std::fs::read_to_string(dir.join(files::VALIDATION)).unwrap_or_default();
            for line in old.lines().skip(1) {
                let at: Option<usize> = line.split(',').next().and_then(|c| c.parse().ok());
                if at.is_some_and(|a| a <= done) {
                    selection.rows.push_str(line);
                    selection.rows.push('\n');
                }
            }
        }
        Ok(selection)
    }

    /// Whether the learners are validated after `episodes_done` training episodes: every
    /// `validate_every` from `validate_from` of the budget on, and always after the last.
    pub fn due(&self, episodes_done: usize) -> bool {
        episodes_done == self.episodes || (episodes_done >= self.first && episodes_done % self.every == 0)
    }

    /// Flies the validation episodes with `learner`, keeps it if it ranks first so far, and
    /// rewrites `validation.csv` whole; returns the validation's means as TensorBoard scalars.
    pub fn validate(
        &mut self,
        episodes_done: usize,
        learner: &Learner,
        dir: &Path,
    ) -> anyhow::Result<Vec<(&'static str, f64)>> {
        let mut policy = LearnedPolicy::new(learner, self.n);
        let mut metrics = Vec::with_capacity(self.scenario_eval.episodes);
        for k in 0..self.scenario_eval.episodes {
            let seed = seeds::derive(self.seed, &format!("validate/{k}"));
            if let Fires::Pool(pool) = self.env.fires() {
                self.env.select_fire(k % pool.len())?;
            }
            metrics.push(play_episode(&mut self.env, &mut policy, seed, self.scenario_eval, k, &mut |_| {})?);
        }
        let count = metrics.len() as f64;
        let mean = |f: &dyn Fn(&fireswarm_sim::metrics::EpisodeMetrics) -> f64| {
            metrics.iter().map(f).sum::<f64>() / count
        };
        let team_return = mean(&|m| m.team_return);
        let near_misses: usize = metrics.iter().map(|m| m.near_misses).sum();
        let left = metrics.iter().filter(|m| matches!(m.event, Some(Event::LeftDomain { .. }))).count();
        let clean = near_misses == 0 && left == 0;
        let better = match &self.best {
            None => true,
            Some(b) => (clean, team_return) > (b.clean, b.score),
        };
        if better {
            self.best = Some(Best { episodes_done, clean, score: team_return, state: learner.state()? });
        }
        let (tracking, cv) = (mean(&|m| m.tracking_error_m), mean(&|m| m.spacing_cv));
        self.rows.push_str(&format!(
            "{episodes_done},{team_return},{tracking},{cv},{near_misses},{left},{}\n",
            u8::from(better)
        ));
        crate::records::write_atomic(&dir.join(files::VALIDATION), self.rows.as_bytes())?;
        Ok(vec![
            ("validate/team_return", team_return),
            ("validate/tracking_error_m", tracking),
            ("validate/spacing_cv", cv),
            ("validate/near_misses", near_misses as f64),
        ])
    }

    /// The kept learners' tensors to add to the trainer's checkpoint.
    pub fn checkpoint_tensors(&self) -> Vec<NamedTensor> {
        let Some(b) = &self.best else { return Vec::new() };
        let mut out: Vec<NamedTensor> = b
            .state
            .iter()
            .map(|t| NamedTensor { name: format!("{PREFIX}{}", t.name), ..t.clone() })
            .collect();
        out.push(NamedTensor::from_u64s(
            META,
            &[b.episodes_done as u64, u64::from(b.clean), b.score.to_bits()],
        ));
        out
    }

    /// The kept learners of a checkpoint written with [`Selection::checkpoint_tensors`].
    fn best_from(state: &[NamedTensor]) -> anyhow::Result<Option<Best>> {
        let Some(meta) = state.iter().find(|t| t.name == META) else { return Ok(None) };
        let words =
            meta.to_u64s().filter(|w| w.len() == 3).context("checkpoint: `selection.meta` is malformed")?;
        let tensors = state
            .iter()
            .filter_map(|t| {
                t.name.strip_prefix(PREFIX).map(|name| NamedTensor { name: name.to_string(), ..t.clone() })
            })
            .collect();
        Ok(Some(Best {
            episodes_done: words[0] as usize,
            clean: words[1] == 1,
            score: f64::from_bits(words[2]),
            state: tensors,
        }))
    }

    /// The kept learners' state and the episodes they had trained, if any validation ran.
    pub fn into_best(self) -> Option<(Vec<NamedTensor>, usize)> {
        self.best.map(|b| (b.state, b.episodes_done))
    }
}
