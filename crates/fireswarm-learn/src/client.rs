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

use rand::RngExt;

use crate::{
    config::{DdpgConfig, Mixer},
    error::LearnError,
    faults::{Faults, FaultyClient},
    federation::{blend, Scope},
    learner::{find_u64s, Batch, DdpgLearner, Losses, NamedTensor},
    spec::ActionSpec,
    step::Step,
};

/// Agent `agent` of an `n`-agent team.
#[derive(Debug)]
pub struct ClientTrainer<L> {
    /// The agent's learner (one agent).
    pub learner: L,
    agent: usize,
    n: usize,
    act_dim: usize,
    /// The action layout (a federation scope selects its heads).
    spec: ActionSpec,
    /// The team's exploration (its share is this agent's), this agent's replay.
    step: Step,
    team_actions: Vec<f32>,
    batch: Batch,
    deviation_sum: f64,
    deviation_steps: usize,
    /// This client's own faults (`[[federation.faulty]]` entries naming it), none by default.
    faults: Faults,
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
            agent,
            n: n_agents,
            act_dim,
            spec: spec.clone(),
            step: Step::new(cfg, spec, n_agents, 1, obs_dim, noise_seed, replay_seed),
            team_actions: vec![0.0; n_agents * act_dim],
            batch: Batch::default(),
            deviation_sum: 0.0,
            deviation_steps: 0,
            faults: Faults::new(&[], 0),
        })
    }

    /// Makes the client faulty as the entries of `faulty` naming it say, drawing `random`
    /// uploads from `seed` (the in-process trainer's fault seed: the same uploads).
    pub fn with_faults(mut self, faulty: &[FaultyClient], seed: u64) -> Self {
        self.faults = Faults::of_client(faulty, self.agent, seed);
        self
    }

    /// Environment steps taken so far.
    pub fn env_steps(&self) -> usize {
        self.step.env_steps
    }

    /// Everything needed to continue training exactly where it stands (between episodes):
    /// the learner's state, the replay buffer, the noise process, both random generators,
    /// the step count and the deviation since the last round — a node's checkpoint.
    pub fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        let mut out = self.learner.state()?;
        out.extend(self.step.state("client"));
        let counters = [self.agent as u64, self.n as u64, self.step.env_steps as u64];
        out.push(NamedTensor::from_u64s("client.counters", &counters));
        let deviation = [self.deviation_sum.to_bits(), self.deviation_steps as u64];
        out.push(NamedTensor::from_u64s("client.deviation", &deviation));
        out.extend(self.faults.state("client.faults"));
        Ok(out)
    }

    /// Restores [`ClientTrainer::state`] of the same agent of the same team; checks
    /// everything first and changes nothing on refusal.
    pub fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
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
        let mut faults = self.faults.clone();
        faults.load_state(state, "client.faults")?;
        let mut step = self.step.restored(state, "client")?;
        self.learner.load_state(state)?;
        step.env_steps = counters[2] as usize;
        self.step = step;
        self.faults = faults;
        (self.deviation_sum, self.deviation_steps) = (f64::from_bits(deviation[0]), deviation[1] as usize);
        Ok(())
    }

    /// At the start of every episode.
    pub fn begin_episode(&mut self) {
        self.step.begin_episode();
    }

    /// The exploring action for the agent's observation `obs` (uniform during warm-up, then the
    /// actor's with OU noise).
    pub fn act(&mut self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        let own = self.agent * self.act_dim..(self.agent + 1) * self.act_dim;
        let learner = &mut self.learner;
        self.step.explore(&mut self.team_actions, |team| {
            // The other agents' actions do not change the noise drawn for this one's.
            team.fill(0.0);
            learner.act(obs, &mut team[own.clone()])
        })?;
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
        let scaled = [self.step.learned(reward, terminated)];
        self.step.store(obs, action, &scaled, next_obs, terminated, &[]);
        if let Some(d) = deviation {
            self.deviation_sum += d;
            self.deviation_steps += 1;
        }
        let mut losses = Vec::new();
        if self.step.learning() {
            let (batch, s) = (self.step.cfg.batch, &mut self.step);
            for _ in 0..s.cfg.updates_per_step {
                // Each agent's indices in turn from the one stream: the others' are drawn and
                // dropped.
                let len = s.replay.len();
                for _ in 0..self.agent * batch {
                    let _: usize = s.replay_rng.random_range(0..len);
                }
                s.replay.sample(&mut s.replay_rng, batch, false, &mut self.batch);
                for _ in 0..(self.n - 1 - self.agent) * batch {
                    let _: usize = s.replay_rng.random_range(0..len);
                }
                losses.push(self.learner.update(&self.batch)?);
            }
        }
        Ok(losses)
    }

    /// What the agent sends to federation round `round` (from 0): its parameters in `scope`
    /// (without the agent axis), its mean deviation since the last round (`NaN` if none) and
    /// its replay size — as its faults, if any, make them. The deviation count starts again.
    /// `None` for a message that is not a round's (e.g. to learn the shapes): no fault acts.
    pub fn round_message(&mut self, scope: Scope, round: Option<usize>) -> (Vec<NamedTensor>, f64, f64) {
        let mut params = self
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
        let mut dev = dev;
        if let Some(round) = round {
            self.faults.apply_to(self.agent, round, &mut params, &mut dev);
        }
        (params, dev, self.step.replay.len() as f64)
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
