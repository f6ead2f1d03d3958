//! Playing whole episodes with a policy, recording metrics and (optionally) trajectories.

use serde::Serialize;

use crate::{
    env::{Action, FireSwarmEnv},
    error::SimError,
    metrics::{EpisodeMetrics, EpisodeRecorder},
    policy::Policy,
    scenario::EvalConfig,
};

/// One row of a trajectory: one agent at one step (after the step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct TrajectoryRow {
    /// Episode number in the run.
    pub episode: usize,
    /// Step number, from 1.
    pub step: usize,
    /// Fire time, seconds since ignition.
    pub t_s: f64,
    /// Agent index.
    pub agent: usize,
    /// Position x, metres.
    pub x_m: f64,
    /// Position y, metres.
    pub y_m: f64,
    /// Heading, radians.
    pub heading_rad: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Desired heading of the step, radians.
    pub heading_setpoint_rad: f64,
    /// Desired speed of the step, m/s.
    pub speed_setpoint_mps: f64,
    /// `Phi` at the UAV, metres.
    pub phi_m: f64,
    /// Reward of the step.
    pub reward: f64,
    /// Desired spacing, metres.
    pub d_des_m: f64,
}

/// Plays one episode from `reset(seed)`; calls `on_row` for every agent at every step.
pub fn play_episode(
    env: &mut FireSwarmEnv,
    policy: &mut dyn Policy,
    seed: u64,
    eval: EvalConfig,
    episode: usize,
    on_row: &mut dyn FnMut(TrajectoryRow),
) -> Result<EpisodeMetrics, SimError> {
    env.reset(seed);
    env.set_priors(policy.takes_priors());
    let mut recorder = EpisodeRecorder::new(env, eval);
    let mut actions: Vec<Action> = vec![[0.0; 5]; env.n_agents()];
    loop {
        policy.act(env, &mut actions);
        env.step(&actions)?;
        let out = env.output();
        let done = out.terminated[0] || out.truncated[0];
        let (rewards, infos) = (out.rewards, out.infos);
        recorder.record(env, &out);
        for (agent, u) in env.uavs().iter().enumerate() {
            on_row(TrajectoryRow {
                episode,
                step: env.step_index(),
                t_s: env.time_s(),
                agent,
                x_m: u.x_m,
                y_m: u.y_m,
                heading_rad: u.heading_rad,
                speed_mps: u.speed_mps,
                heading_setpoint_rad: infos[agent].heading_setpoint_rad,
                speed_setpoint_mps: infos[agent].speed_setpoint_mps,
                phi_m: infos[agent].phi_m,
                reward: rewards[agent],
                d_des_m: env.d_des_m(),
            });
        }
        if done {
            return Ok(recorder.finish(env));
        }
    }
}
