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

impl NamedTensor {
    /// Integers stored exactly as 16-bit pieces in f32 (checkpoints hold only f32 tensors).
    pub fn from_u64s(name: &str, values: &[u64]) -> Self {
        let data: Vec<f32> =
            values.iter().flat_map(|v| (0..4).map(move |k| ((v >> (16 * k)) & 0xffff) as f32)).collect();
        Self { name: name.to_string(), shape: vec![values.len(), 4], data }
    }

    /// The integers of [`NamedTensor::from_u64s`]; `None` if this tensor is not such a list.
    pub fn to_u64s(&self) -> Option<Vec<u64>> {
        if self.shape.len() != 2 || self.shape[1] != 4 || self.data.len() != self.shape[0] * 4 {
            return None;
        }
        self.data
            .chunks(4)
            .map(|c| {
                c.iter().enumerate().try_fold(0u64, |acc, (k, &x)| {
                    ((0.0..=65535.0).contains(&x) && x.fract() == 0.0).then(|| acc | ((x as u64) << (16 * k)))
                })
            })
            .collect()
    }
}

/// Finds tensor `name` in `state`, or says it is missing.
pub fn find<'a>(state: &'a [NamedTensor], name: &str) -> Result<&'a NamedTensor, LearnError> {
    state
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| LearnError::BadTensor { name: name.into(), reason: "missing".into() })
}

/// The integers stored in tensor `name` (see [`NamedTensor::from_u64s`]), `count` of them.
pub fn find_u64s(state: &[NamedTensor], name: &str, count: usize) -> Result<Vec<u64>, LearnError> {
    let t = find(state, name)?;
    match t.to_u64s() {
        Some(v) if v.len() == count => Ok(v),
        _ => Err(LearnError::BadTensor {
            name: name.into(),
            reason: format!("expected {count} stored integers"),
        }),
    }
}

/// DDPG learners for `n_agents` agents updated together.
pub trait DdpgLearner {
    /// Number of agents.
    fn n_agents(&self) -> usize;
    /// Deterministic actions `mu_i(s_i)` for every agent: `obs` is `n_agents * obs_dim`,
    /// `out` gets `n_agents * act_dim`.
    fn act(&self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError>;
    /// The online critics' `Q_i(s_i, a_i)` for one joint step: `obs` is `n_agents * obs_dim`,
    /// `actions` is `n_agents * act_dim`, `out` gets one value per agent (learning units: scaled
    /// rewards). For diagnostics (the Q estimate against the observed return).
    fn q_values(&self, obs: &[f32], actions: &[f32], out: &mut [f32]) -> Result<(), LearnError>;
    /// One critic step, one actor step and the two soft target updates.
    fn update(&mut self, batch: &Batch) -> Result<Losses, LearnError>;
    /// The online parameters (no targets, no optimiser state), agent axis first: what
    /// federation averages.
    fn parameters(&self) -> Vec<NamedTensor>;
    /// Replaces the online parameters named in `params` (any subset of
    /// [`DdpgLearner::parameters`]); refuses an unknown name, a wrong shape or a non-finite
    /// value, naming it and changing nothing. Targets and optimiser moments are left as they are.
    fn set_parameters(&mut self, params: &[NamedTensor]) -> Result<(), LearnError>;
    /// Every tensor of the learner's state (online and target networks, optimiser moments,
    /// step count), for checkpoints and federation.
    fn state(&self) -> Result<Vec<NamedTensor>, LearnError>;
    /// Restores a state written by [`DdpgLearner::state`]; refuses a missing tensor, a wrong
    /// shape or a non-finite value, naming it.
    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError>;
}
