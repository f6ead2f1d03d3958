//! Ornstein–Uhlenbeck exploration noise (Uhlenbeck & Ornstein 1930; Lillicrap et al. 2016),
//! one process per agent and action component, scaled by each component's half-range.

use rand_distr::{Distribution, StandardNormal};

/// OU processes for `len` action components.
#[derive(Debug, Clone)]
pub struct OuNoise {
    theta: f64,
    state: Vec<f64>,
}

impl OuNoise {
    /// `len` processes at rest.
    pub fn new(len: usize, theta: f64) -> Self {
        Self { theta, state: vec![0.0; len] }
    }

    /// Back to rest (at the start of an episode).
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// The processes' current values.
    pub fn values(&self) -> &[f64] {
        &self.state
    }

    /// Sets the processes' values (same length).
    pub fn set_values(&mut self, values: &[f64]) {
        self.state.copy_from_slice(values);
    }

    /// Advances every process with scale `sigma` and adds it to `actions`, scaled by the
    /// half-range of each component and clamped into `bounds` (per component, repeated per
    /// agent).
    pub fn perturb(
        &mut self,
        rng: &mut impl rand::Rng,
        sigma: f64,
        actions: &mut [f32],
        bounds: &[(f32, f32)],
    ) {
        for (k, (a, x)) in actions.iter_mut().zip(self.state.iter_mut()).enumerate() {
            let z: f64 = StandardNormal.sample(rng);
            *x += -self.theta * *x + sigma * z;
            let (lo, hi) = bounds[k % bounds.len()];
            *a = (*a + (*x as f32) * 0.5 * (hi - lo)).clamp(lo, hi);
        }
    }
}
