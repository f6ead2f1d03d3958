//! The learner interface the training loop uses; the neural-network backend lives behind it.

use crate::error::LearnError;

/// A minibatch for every agent at once, agent-major: `[n_agents, batch, dim]` flattened.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Minibatch size per agent.
    pub size: usize,
    /// Observations.
    pub obs: Vec<f32>,
    /// Actions taken.
    pub actions: Vec<f32>,
    /// Rewards (already scaled for learning).
    pub rewards: Vec<f32>,
    /// Next observations.
    pub next_obs: Vec<f32>,
    /// 0 where the transition ended in a terminal state, else 1.
    pub not_done: Vec<f32>,
}

/// Per-agent losses of one update.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Losses {
    /// Mean squared TD error per agent.
    pub critic: Vec<f32>,
    /// `-mean Q(s, mu(s))` per agent.
    pub actor: Vec<f32>,
}

/// A named tensor with its shape; the leading axis is the agent.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTensor {
    /// Dotted name, e.g. `actor.head.v_d.weight`.
    pub name: String,
    /// Shape, agent axis first.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: Vec<f32>,
}

/// DDPG learners for `n_agents` agents updated together.
pub trait DdpgLearner {
    /// Number of agents.
    fn n_agents(&self) -> usize;
    /// Deterministic actions `mu_i(s_i)` for every agent: `obs` is `n_agents * obs_dim`,
    /// `out` gets `n_agents * act_dim`.
    fn act(&self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError>;
    /// One critic step, one actor step and the two soft target updates.
    fn update(&mut self, batch: &Batch) -> Result<Losses, LearnError>;
    /// Every tensor of the learner's state (online and target networks, optimiser moments,
    /// step count), for checkpoints and federation.
    fn state(&self) -> Result<Vec<NamedTensor>, LearnError>;
    /// Restores a state written by [`DdpgLearner::state`]; refuses a missing tensor, a wrong
    /// shape or a non-finite value, naming it.
    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError>;
}
