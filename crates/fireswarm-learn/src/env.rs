//! What a learner needs of an environment: a fixed team of agents stepping together.

/// The result of one step, for every agent (agent-major flat arrays).
#[derive(Debug, Clone, Default)]
pub struct Transition {
    /// Next observations, `n_agents * obs_dim`.
    pub next_obs: Vec<f32>,
    /// Rewards as reported (unscaled).
    pub rewards: Vec<f64>,
    /// The episode ended in a terminal state (no bootstrap).
    pub terminated: bool,
    /// The episode was cut by a time limit (bootstrap).
    pub truncated: bool,
    /// Each agent's deviation from the team's goal after this step (lower is better), which
    /// performance-weighted federation weighs clients by; empty where the environment has
    /// none (a `weighted` round then has no valid client and changes nothing).
    pub deviations: Vec<f64>,
    /// Each agent's deviation as it measures it itself (its sensors may be off): what an
    /// honest client reports, where `deviations` is the world's record. Empty where the two
    /// are the same.
    pub reported: Vec<f64>,
    /// Which agents were in flight for this step; empty where all of them were. The rows of
    /// the others are no transitions: only a shared network may train beside them (it
    /// samples the live rows alone).
    pub live: Vec<bool>,
}

/// A multi-agent environment in which all agents act at every step.
pub trait MultiAgentEnv {
    /// Number of agents.
    fn n_agents(&self) -> usize;
    /// Observation length per agent.
    fn obs_dim(&self) -> usize;
    /// Starts an episode; writes the observations (`n_agents * obs_dim`).
    fn reset(&mut self, seed: u64, obs: &mut Vec<f32>);
    /// Steps with `actions` (`n_agents * act_dim`) and fills `out`.
    fn step(&mut self, actions: &[f32], out: &mut Transition) -> Result<(), String>;
}
