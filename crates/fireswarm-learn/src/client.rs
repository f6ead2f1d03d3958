//! One agent of a team's DDPG trained on its own, as a federated client on its own node would
//! be (issue 11): it sees only its own observations, actions and rewards, yet learns to the
//! bit what [`Trainer`](crate::Trainer) learns for that agent in process. That holds because
//! the in-process trainer's randomness is per team, not per agent, and is replayed here whole:
//! every agent's exploration draws come from one stream (agent-major), every agent's
//! minibatch indices from another (one batch of indices per agent in turn), and one stacked
//! update equals separate agents' updates exactly. The client draws what the whole team draws
//! and keeps its own share.
//!
//! Independent learners only (`ddpg.mixer = "none"`): a VDN critic needs every agent's Q.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    config::{DdpgConfig, Mixer, OnTerminal},
    error::LearnError,
    federation::{blend, Scope},
    learner::{find_u64s, Batch, DdpgLearner, Losses, NamedTensor},
    noise::OuNoise,
    replay::Replay,
    spec::ActionSpec,
    trainer::{rng_from_words, rng_words},
};

/// Agent `agent` of an `n`-agent team.
#[derive(Debug)]
pub struct ClientTrainer<L> {
    /// The agent's learner (one agent).
    pub learner: L,
    cfg: DdpgConfig,
    agent: usize,
    n: usize,
    act_dim: usize,
    bounds: Vec<(f32, f32)>,
    /// The action layout (a federation scope selects its heads).
    spec: ActionSpec,
    replay: Replay,
    noise: OuNoise,
    explore_rng: ChaCha8Rng,
    replay_rng: ChaCha8Rng,
    team_actions: Vec<f32>,
    env_steps: usize,
    batch: Batch,
    deviation_sum: f64,
    deviation_steps: usize,
}

impl<L: DdpgLearner> ClientTrainer<L> {
    /// `learner` holds one agent, with agent `agent`'s initial parameters of the team's
    /// learner; `noise_seed` and `replay_seed` are the team trainer's.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        learner: L,
        agent: usize,
        n_agents: usize,
        obs_dim: usize,
        spec: &ActionSpec,
        cfg: DdpgConfig,
        noise_seed: u64,
        replay_seed: u64,
    ) -> Result<Self, LearnError> {
        if learner.n_agents() != 1 || agent >= n_agents {
            return Err(LearnError::Config {
                key: "client".into(),
                reason: format!("agent {agent} of {n_agents} needs a one-agent learner"),
            });
        }
        if cfg.mixer != Mixer::None {
            return Err(LearnError::Config {
                key: "ddpg.mixer".into(),
                reason: "a client trains alone: only independent learners (`none`)".into(),
            });
        }
        let act_dim = spec.dim();
        Ok(Self {
            learner,
            cfg,
            agent,
            n: n_agents,
            act_dim,
            bounds: spec.bounds(),
            spec: spec.clone(),
            replay: Replay::new(cfg.buffer, 1, obs_dim, act_dim),
            noise: OuNoise::new(n_agents * act_dim, cfg.noise.theta),
            explore_rng: ChaCha8Rng::seed_from_u64(noise_seed),
            replay_rng: ChaCha8Rng::seed_from_u64(replay_seed),
            team_actions: vec![0.0; n_agents * act_dim],
            env_steps: 0,
            batch: Batch::default(),
            deviation_sum: 0.0,
            deviation_steps: 0,
        })
    }

    /// Environment steps taken so far.
    pub fn env_steps(&self) -> usize {
        self.env_steps
    }

    /// Everything needed to continue training exactly where it stands (between episodes):
    /// the learner's state, the replay buffer, the noise process, both random generators,
    /// the step count and the deviation since the last round — a node's checkpoint.
    pub fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        let mut out = self.learner.state()?;
        out.extend(self.replay.state());
        let noise: Vec<u64> = self.noise.values().iter().map(|v| v.to_bits()).collect();
        out.push(NamedTensor::from_u64s("client.noise", &noise));
        out.push(NamedTensor::from_u64s("client.explore_rng", &rng_words(&self.explore_rng)));
        out.push(NamedTensor::from_u64s("client.replay_rng", &rng_words(&self.replay_rng)));
        let counters = [self.agent as u64, self.n as u64, self.env_steps as u64];
        out.push(NamedTensor::from_u64s("client.counters", &counters));
        let deviation = [self.deviation_sum.to_bits(), self.deviation_steps as u64];
        out.push(NamedTensor::from_u64s("client.deviation", &deviation));
        Ok(out)
    }

    /// Restores [`ClientTrainer::state`] of the same agent of the same team; checks
    /// everything first and changes nothing on refusal.
    pub fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        let noise = find_u64s(state, "client.noise", self.noise.values().len())?;
        let explore = rng_from_words(&find_u64s(state, "client.explore_rng", 7)?);
        let replay_rng = rng_from_words(&find_u64s(state, "client.replay_rng", 7)?);
        let counters = find_u64s(state, "client.counters", 3)?;
        if (counters[0], counters[1]) != (self.agent as u64, self.n as u64) {
            return Err(LearnError::BadTensor {
                name: "client.counters".into(),
                reason: format!(
                    "the state of agent {} of {}, this is agent {} of {}",
                    counters[0], counters[1], self.agent, self.n
                ),
            });
        }
        let deviation = find_u64s(state, "client.deviation", 2)?;
        let mut replay = self.replay.clone();
        replay.load_state(state)?;
        self.learner.load_state(state)?;
        self.replay = replay;
        self.noise.set_values(&noise.iter().map(|&b| f64::from_bits(b)).collect::<Vec<_>>());
        (self.explore_rng, self.replay_rng) = (explore, replay_rng);
        self.env_steps = counters[2] as usize;
        (self.deviation_sum, self.deviation_steps) = (f64::from_bits(deviation[0]), deviation[1] as usize);
        Ok(())
    }

    /// At the start of every episode.
    pub fn begin_episode(&mut self) {
        self.noise.reset();
    }

    /// The exploring action for the agent's observation `obs` (uniform during warm-up, then the
    /// actor's with OU noise).
    pub fn act(&mut self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        let a = self.act_dim;
        let own = self.agent * a..(self.agent + 1) * a;
        if self.env_steps < self.cfg.warmup_steps {
            for (k, v) in self.team_actions.iter_mut().enumerate() {
                let (lo, hi) = self.bounds[k % a];
                *v = self.explore_rng.random_range(lo..=hi);
            }
        } else {
            let sigma = self.cfg.noise.sigma_at(self.env_steps);
            // The other agents' actions do not change the noise drawn for this one's.
            self.team_actions.fill(0.0);
            self.learner.act(obs, &mut self.team_actions[own.clone()])?;
            self.noise.perturb(&mut self.explore_rng, sigma, &mut self.team_actions, &self.bounds);
        }
        out.copy_from_slice(&self.team_actions[own]);
        Ok(())
    }

    /// Stores the step the agent took (`reward` unscaled, as the environment reports it),
    /// counts its formation deviation and learns; returns the losses of any updates.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f64,
        next_obs: &[f32],
        terminated: bool,
        deviation: Option<f64>,
    ) -> Result<Vec<Losses>, LearnError> {
        let learned = match (terminated, self.cfg.on_terminal) {
            (false, _) => reward,
            (true, OnTerminal::Absorb) => reward / (1.0 - self.cfg.gamma) + self.cfg.terminal_reward,
            (true, _) => reward + self.cfg.terminal_reward,
        };
        let scaled = [(learned * self.cfg.reward_scale) as f32];
        let cut = terminated && self.cfg.on_terminal != OnTerminal::Bootstrap;
        self.replay.push(obs, action, &scaled, next_obs, cut);
        self.env_steps += 1;
        if let Some(d) = deviation {
            self.deviation_sum += d;
            self.deviation_steps += 1;
        }
        let mut losses = Vec::new();
        if self.env_steps >= self.cfg.warmup_steps && self.replay.len() >= self.cfg.batch {
            for _ in 0..self.cfg.updates_per_step {
                // Each agent's indices in turn from the one stream: the others' are drawn and
                // dropped.
                let len = self.replay.len();
                for _ in 0..self.agent * self.cfg.batch {
                    let _: usize = self.replay_rng.random_range(0..len);
                }
                self.replay.sample(&mut self.replay_rng, self.cfg.batch, false, &mut self.batch);
                for _ in 0..(self.n - 1 - self.agent) * self.cfg.batch {
                    let _: usize = self.replay_rng.random_range(0..len);
                }
                losses.push(self.learner.update(&self.batch)?);
            }
        }
        Ok(losses)
    }

    /// What the agent sends to a federation round: its parameters in `scope` (without the
    /// agent axis) and its input — its mean deviation since the last round (`NaN` if none)
    /// for `weighted`, its replay size for `fedavg`. The deviation count starts again.
    pub fn round_message(&mut self, scope: Scope) -> (Vec<NamedTensor>, f64, f64) {
        let params = self
            .learner
            .parameters()
            .into_iter()
            .filter(|t| scope.includes(&self.spec, &t.name))
            .map(|t| NamedTensor { name: t.name, shape: t.shape[1..].to_vec(), data: t.data })
            .collect();
        let dev = if self.deviation_steps == 0 {
            f64::NAN
        } else {
            self.deviation_sum / self.deviation_steps as f64
        };
        self.deviation_sum = 0.0;
        self.deviation_steps = 0;
        (params, dev, self.replay.len() as f64)
    }

    /// Moves the agent's parameters named in `global` (shapes without the agent axis) by
    /// `tau_g` toward it, as an included client of a round does.
    pub fn apply_global(&mut self, global: &[NamedTensor], tau_g: f64) -> Result<(), LearnError> {
        let mut own: Vec<NamedTensor> = self
            .learner
            .parameters()
            .into_iter()
            .filter(|t| global.iter().any(|g| g.name == t.name))
            .collect();
        for t in &mut own {
            let g = global.iter().find(|g| g.name == t.name).expect("filtered above");
            if g.data.len() != t.data.len() {
                return Err(LearnError::BadTensor {
                    name: g.name.clone(),
                    reason: format!("{} values, the agent has {}", g.data.len(), t.data.len()),
                });
            }
            blend(&mut t.data, &g.data, tau_g);
        }
        self.learner.set_parameters(&own)
    }
}
