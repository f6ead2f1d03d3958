//! Policies: anything that turns the environment's state into one action per agent, and the
//! non-learning geometric controller, the first policy and a lasting baseline.

use crate::{
    env::{spacing_push, tracking_pull, Action, FireSwarmEnv},
    scenario::{ActionFrame, GeometricConfig},
    shield::separation_push,
};

/// A policy for every agent of a [`FireSwarmEnv`]. Learned policies read only
/// `env.observations()`; controllers may read the full state.
pub trait Policy {
    /// Writes one action per agent into `actions`.
    fn act(&mut self, env: &FireSwarmEnv, actions: &mut [Action]);

    /// Whether the environment's priors (`env.track_prior_m`, `env.spacing_prior`) are
    /// added to its actions: yes for learned policies (they learn a residual on them).
    fn takes_priors(&self) -> bool {
        true
    }
}

/// Fly the front's tangent, steer onto the front, and regulate speed to even the spacing.
///
/// - Heading: the correction `(a0, a1) = -clamp(Phi / track_scale_m, -1, 1) n`, with
///   `n = grad Phi / |grad Phi|`, turns the tangent of paper eq. 9 toward the front.
/// - Speed: gradient descent of `J_i = 1/2 sum_{j in N_i} (d_ij / d_des - 1)²` along the
///   UAV's own tangent: `v_d = v_mid - spacing_gain * (v_max - v_min) / 2 *
///   sum_j (d_ij / d_des - 1) ((p_i - p_j) · T_i) / d_ij`, so a UAV too close behind its
///   neighbour slows down and one too far behind speeds up.
/// - Separation: every other UAV `j` closer than `separation_m` adds
///   `(1 - d_ij / separation_m) (p_i - p_j) / d_ij` to the heading correction and the same
///   weight times `(p_i - p_j) · T_i / d_ij` to the speed command, so that UAVs that are not
///   ring neighbours do not collide either.
/// - Gains: `K_phi = K_v = 1`.
///
/// It uses the state (Phi and the neighbours' positions), not the observation: it is a
/// controller, not a learner.
#[derive(Debug, Clone, Copy)]
pub struct Geometric {
    cfg: GeometricConfig,
}

impl Geometric {
    /// A geometric controller with these gains.
    pub fn new(cfg: GeometricConfig) -> Self {
        Self { cfg }
    }
}

impl Policy for Geometric {
    fn act(&mut self, env: &FireSwarmEnv, actions: &mut [Action]) {
        // What the fleet sees: each UAV's own view (the truth where none senses badly).
        let uavs = env.view_uavs();
        for (i, action) in actions.iter_mut().enumerate() {
            let s = env.view_samples()[i];
            let pull = tracking_pull(&s, self.cfg.track_scale_m);
            let (tx, ty) = s.tangent;
            let push = spacing_push(env, i);
            let (rx, ry, speed_up) =
                separation_push(uavs, i, s.tangent, self.cfg.separation_m, |j| env.view_distance(i, j));
            // v_d in action units: 0 is the middle of the speed range, ±1 its ends.
            let v = (-self.cfg.spacing_gain * push + speed_up).clamp(-1.0, 1.0);
            let a0 = (pull.0 + rx).clamp(-1.0, 1.0);
            let a1 = (pull.1 + ry).clamp(-1.0, 1.0);
            *action = match env.action_frame() {
                ActionFrame::World => [a0, a1, v, 1.0, 1.0],
                // The same world correction, along the tangent and the normal (T, n ⊥).
                ActionFrame::Front => [a0 * tx + a1 * ty, a0 * ty - a1 * tx, v, 1.0, 1.0],
            };
        }
    }

    /// The controller is its own tracking and spacing rule: it flies without the priors, so
    /// that it is the same baseline on every environment.
    fn takes_priors(&self) -> bool {
        false
    }
}
