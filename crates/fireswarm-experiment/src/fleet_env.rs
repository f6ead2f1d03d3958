//! `FireSwarmEnv` as the learners' `MultiAgentEnv`.

use fireswarm_learn::{MultiAgentEnv, Transition};
use fireswarm_sim::{
    metrics::EpisodeMetrics, scenario::EvalConfig, Action, EpisodeRecorder, FireSwarmEnv, ACTION_DIM,
};

/// Learner actions (flat `f32`, `ACTION_DIM` per agent) as environment actions.
pub(crate) fn to_env_actions(src: &[f32], dst: &mut [Action]) {
    for (a, chunk) in dst.iter_mut().zip(src.chunks(ACTION_DIM)) {
        for (x, &v) in a.iter_mut().zip(chunk) {
            *x = v as f64;
        }
    }
}

/// `FireSwarmEnv` as a learner's environment, recording each episode's metrics as it goes.
pub struct FleetEnv {
    /// The environment.
    pub env: FireSwarmEnv,
    eval: EvalConfig,
    actions: Vec<Action>,
    recorder: Option<EpisodeRecorder>,
    /// Metrics of the last finished episode.
    pub last: Option<EpisodeMetrics>,
}

impl FleetEnv {
    /// Wraps `env`.
    pub fn new(env: FireSwarmEnv, eval: EvalConfig) -> Self {
        let n = env.n_agents();
        Self { env, eval, actions: vec![[0.0; ACTION_DIM]; n], recorder: None, last: None }
    }
}

impl MultiAgentEnv for FleetEnv {
    fn n_agents(&self) -> usize {
        self.env.n_agents()
    }

    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    fn reset(&mut self, seed: u64, obs: &mut Vec<f32>) {
        obs.clear();
        obs.extend_from_slice(self.env.reset(seed));
        self.recorder = Some(EpisodeRecorder::new(&self.env, self.eval));
    }

    fn step(&mut self, actions: &[f32], out: &mut Transition) -> Result<(), String> {
        to_env_actions(actions, &mut self.actions);
        self.env.step(&self.actions).map_err(|e| e.to_string())?;
        let o = self.env.output();
        out.next_obs.clear();
        out.next_obs.extend_from_slice(o.observations);
        out.rewards.clear();
        out.rewards.extend_from_slice(o.rewards);
        out.terminated = o.terminated[0];
        out.truncated = o.truncated[0];
        out.deviations.clear();
        out.deviations.extend(o.infos.iter().map(|i| i.spacing_error));
        out.reported.clear();
        if self.env.senses_badly() {
            out.reported.extend(o.infos.iter().map(|i| i.seen_spacing_error));
        }
        out.live.clear();
        if self.env.in_flight().contains(&false) {
            out.live.extend_from_slice(self.env.in_flight());
        }
        if let Some(r) = self.recorder.as_mut() {
            r.record(&self.env, &o);
        }
        if out.terminated || out.truncated {
            self.last = self.recorder.take().map(|r| r.finish(&self.env));
        }
        Ok(())
    }
}
