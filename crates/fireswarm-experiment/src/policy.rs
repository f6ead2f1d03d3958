//! The policies a run folder is evaluated with: a trained actor, or the geometric controller.

use fireswarm_learn::DdpgLearner;
use fireswarm_sim::{policy::Policy, Action, FireSwarmEnv, Scenario, ACTION_DIM};

use crate::{backend::Learner, fleet_env::to_env_actions};

/// The policy to evaluate: the trained actor if there is one, else the geometric controller.
pub fn policy<'a>(scenario: &Scenario, learner: Option<&'a Learner>) -> Box<dyn Policy + 'a> {
    match learner {
        Some(l) => Box::new(LearnedPolicy::new(l, scenario.config.fleet.n_uavs)),
        None => Box::new(fireswarm_sim::policy::Geometric::new(scenario.config.geometric)),
    }
}

/// Flies a trained actor: each UAV acts on its own observation only.
pub struct LearnedPolicy<'a, L> {
    learner: &'a L,
    buffer: Vec<f32>,
}

impl<'a, L: DdpgLearner> LearnedPolicy<'a, L> {
    /// The deterministic policy of `learner`.
    pub fn new(learner: &'a L, n_agents: usize) -> Self {
        Self { learner, buffer: vec![0.0; n_agents * ACTION_DIM] }
    }
}

impl<L: DdpgLearner> Policy for LearnedPolicy<'_, L> {
    fn act(&mut self, env: &FireSwarmEnv, actions: &mut [Action]) {
        self.learner
            .act(env.observations(), &mut self.buffer)
            .expect("observation and action sizes match the learner");
        to_env_actions(&self.buffer, actions);
    }
}
