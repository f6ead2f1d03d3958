//! Gymnasium's Pendulum-v1, re-implemented: the standard sanity check that the DDPG code
//! learns (SPEC §9). Dynamics, reward, limits and the 200-step limit follow Gymnasium's
//! `PendulumEnv` (g = 10, m = l = 1, dt = 0.05, max speed 8, max torque 2).

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    env::{MultiAgentEnv, Transition},
    spec::{ActionSpec, Head, Squash},
};

/// One pendulum, seen as a team of one agent.
#[derive(Debug, Clone, Default)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: usize,
}

const G: f64 = 10.0;
const DT: f64 = 0.05;
const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
/// Gymnasium's `TimeLimit` for Pendulum-v1.
pub const MAX_STEPS: usize = 200;

impl Pendulum {
    /// The action: one torque in [-2, 2] N·m.
    pub fn action_spec() -> ActionSpec {
        ActionSpec {
            heads: vec![Head {
                name: "torque".into(),
                size: 1,
                squash: Squash::Tanh,
                scale: MAX_TORQUE as f32,
                federated: false,
            }],
        }
    }

    fn observe(&self, obs: &mut Vec<f32>) {
        obs.clear();
        obs.extend([self.theta.cos() as f32, self.theta.sin() as f32, self.theta_dot as f32]);
    }
}

fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl MultiAgentEnv for Pendulum {
    fn n_agents(&self) -> usize {
        1
    }

    fn obs_dim(&self) -> usize {
        3
    }

    fn reset(&mut self, seed: u64, obs: &mut Vec<f32>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.theta = rng.random_range(-PI..=PI);
        self.theta_dot = rng.random_range(-1.0..=1.0);
        self.steps = 0;
        self.observe(obs);
    }

    fn step(&mut self, actions: &[f32], out: &mut Transition) -> Result<(), String> {
        let u = actions[0] as f64;
        if !u.is_finite() {
            return Err(format!("torque is not finite: {u}"));
        }
        let u = u.clamp(-MAX_TORQUE, MAX_TORQUE);
        let cost = angle_normalize(self.theta).powi(2) + 0.1 * self.theta_dot.powi(2) + 0.001 * u * u;
        self.theta_dot =
            (self.theta_dot + (3.0 * G / 2.0 * self.theta.sin() + 3.0 * u) * DT).clamp(-MAX_SPEED, MAX_SPEED);
        self.theta += self.theta_dot * DT;
        self.steps += 1;
        self.observe(&mut out.next_obs);
        out.rewards.clear();
        out.rewards.push(-cost);
        out.terminated = false;
        out.truncated = self.steps >= MAX_STEPS;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_still_costs_pi_squared_and_upright_costs_nothing() {
        let mut p = Pendulum { theta: PI, theta_dot: 0.0, steps: 0 };
        let mut out = Transition::default();
        p.step(&[0.0], &mut out).unwrap();
        assert!((out.rewards[0] + PI * PI).abs() < 1e-9);
        let mut p = Pendulum::default();
        p.step(&[0.0], &mut out).unwrap();
        assert_eq!(out.rewards[0], 0.0);
        assert_eq!((p.theta, p.theta_dot), (0.0, 0.0), "upright and still is an equilibrium");
    }

    #[test]
    fn episodes_are_truncated_at_200_steps() {
        let mut p = Pendulum::default();
        let mut obs = Vec::new();
        p.reset(3, &mut obs);
        let mut out = Transition::default();
        for k in 1..=MAX_STEPS {
            p.step(&[1.0], &mut out).unwrap();
            assert_eq!(out.truncated, k == MAX_STEPS);
            assert!(!out.terminated);
        }
    }
}
