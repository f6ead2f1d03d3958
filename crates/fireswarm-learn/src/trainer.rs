//! The DDPG training loop (Lillicrap et al. 2016; SPEC §5), for any [`MultiAgentEnv`] and any
//! [`DdpgLearner`]: act with exploration noise (uniformly random during warm-up), store the
//! transition, and update every agent from its own minibatch.
//!
//! The bootstrap is cut on termination (a crash, leaving the domain) and kept on truncation
//! (a time limit), as it must be.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::{
    config::DdpgConfig,
    env::{MultiAgentEnv, Transition},
    error::LearnError,
    learner::{Batch, DdpgLearner},
    noise::OuNoise,
    replay::Replay,
    spec::ActionSpec,
};

/// What one training episode did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeLog {
    /// Episode number, from 0.
    pub episode: usize,
    /// Steps in this episode.
    pub steps: usize,
    /// Return of each agent (unscaled rewards).
    pub returns: Vec<f64>,
    /// Mean critic loss over this episode's updates and agents (NaN before learning starts).
    pub critic_loss: f64,
    /// Mean actor loss, likewise.
    pub actor_loss: f64,
    /// Noise scale at the end of the episode.
    pub sigma: f64,
    /// Environment steps so far, all episodes.
    pub env_steps: usize,
    /// Whether it ended in a terminal state.
    pub terminated: bool,
}

/// DDPG for a team of agents.
#[derive(Debug)]
pub struct Trainer<L> {
    /// The learners.
    pub learner: L,
    cfg: DdpgConfig,
    n: usize,
    obs_dim: usize,
    bounds: Vec<(f32, f32)>,
    replay: Replay,
    noise: OuNoise,
    explore_rng: ChaCha8Rng,
    replay_rng: ChaCha8Rng,
    env_steps: usize,
    episodes: usize,
    batch: Batch,
}

impl<L: DdpgLearner> Trainer<L> {
    /// A trainer for `learner`, whose agents observe `obs_dim` values and act with `spec`;
    /// `noise_seed` and `replay_seed` drive exploration and minibatch sampling.
    pub fn new(
        learner: L,
        obs_dim: usize,
        spec: &ActionSpec,
        cfg: DdpgConfig,
        noise_seed: u64,
        replay_seed: u64,
    ) -> Self {
        let n = learner.n_agents();
        let act_dim = spec.dim();
        Self {
            learner,
            cfg,
            n,
            obs_dim,
            bounds: spec.bounds(),
            replay: Replay::new(cfg.buffer, n, obs_dim, act_dim),
            noise: OuNoise::new(n * act_dim, cfg.noise.theta),
            explore_rng: ChaCha8Rng::seed_from_u64(noise_seed),
            replay_rng: ChaCha8Rng::seed_from_u64(replay_seed),
            env_steps: 0,
            episodes: 0,
            batch: Batch::default(),
        }
    }

    /// Environment steps taken so far.
    pub fn env_steps(&self) -> usize {
        self.env_steps
    }

    /// Plays and learns from one episode started with `reset_seed`.
    pub fn train_episode(
        &mut self,
        env: &mut impl MultiAgentEnv,
        reset_seed: u64,
    ) -> Result<EpisodeLog, LearnError> {
        let act_dim = self.bounds.len();
        let mut obs = Vec::with_capacity(self.n * self.obs_dim);
        env.reset(reset_seed, &mut obs);
        self.noise.reset();
        let mut actions = vec![0.0f32; self.n * act_dim];
        let mut scaled = vec![0.0f32; self.n];
        let mut out = Transition::default();
        let mut returns = vec![0.0; self.n];
        let (mut critic_sum, mut actor_sum, mut updates) = (0.0f64, 0.0f64, 0usize);
        let mut steps = 0;
        loop {
            let sigma = self.cfg.noise.sigma_at(self.env_steps);
            if self.env_steps < self.cfg.warmup_steps {
                for (k, a) in actions.iter_mut().enumerate() {
                    let (lo, hi) = self.bounds[k % act_dim];
                    *a = self.explore_rng.random_range(lo..=hi);
                }
            } else {
                self.learner.act(&obs, &mut actions)?;
                self.noise.perturb(&mut self.explore_rng, sigma, &mut actions, &self.bounds);
            }
            env.step(&actions, &mut out).map_err(LearnError::Env)?;
            let terminal = if out.terminated { self.cfg.terminal_reward } else { 0.0 };
            for (i, r) in out.rewards.iter().enumerate() {
                returns[i] += r;
                scaled[i] = ((r + terminal) * self.cfg.reward_scale) as f32;
            }
            self.replay.push(&obs, &actions, &scaled, &out.next_obs, out.terminated);
            std::mem::swap(&mut obs, &mut out.next_obs);
            self.env_steps += 1;
            steps += 1;

            if self.env_steps >= self.cfg.warmup_steps && self.replay.len() >= self.cfg.batch {
                for _ in 0..self.cfg.updates_per_step {
                    self.replay.sample(&mut self.replay_rng, self.cfg.batch, &mut self.batch);
                    let losses = self.learner.update(&self.batch)?;
                    critic_sum += losses.critic.iter().map(|&v| v as f64).sum::<f64>() / self.n as f64;
                    actor_sum += losses.actor.iter().map(|&v| v as f64).sum::<f64>() / self.n as f64;
                    updates += 1;
                }
            }
            if out.terminated || out.truncated {
                let log = EpisodeLog {
                    episode: self.episodes,
                    steps,
                    returns,
                    critic_loss: if updates > 0 { critic_sum / updates as f64 } else { f64::NAN },
                    actor_loss: if updates > 0 { actor_sum / updates as f64 } else { f64::NAN },
                    sigma,
                    env_steps: self.env_steps,
                    terminated: out.terminated,
                };
                self.episodes += 1;
                return Ok(log);
            }
        }
    }
}
