//! Per-episode metrics (SPEC §4): spacing over the end of the episode, tracking error,
//! time over burned ground, front coverage and returns.

use serde::{Deserialize, Deserializer, Serialize};

use crate::{
    env::{FireSwarmEnv, StepOutput},
    roster::Ring,
    scenario::{EvalConfig, NeighbourRule},
};

/// Metrics of one evaluation episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Steps played.
    pub steps: usize,
    /// Return of each agent (sum of its rewards).
    pub returns: Vec<f64>,
    /// Sum of the agents' returns.
    pub team_return: f64,
    /// Distance of each neighbour pair `(i, i+1 mod N)` averaged over the window, metres
    /// (one pair for two UAVs, none for one). With a `[[roster]]`, the pairs `(i, next)` of
    /// the ring of the UAVs in flight, each averaged over the window's steps it was one, in
    /// the order of `i`.
    pub pair_distances_m: Vec<f64>,
    /// Mean of `pair_distances_m`, metres.
    pub spacing_mean_m: f64,
    /// Population standard deviation of `pair_distances_m`, metres.
    pub spacing_std_m: f64,
    /// `spacing_std_m / spacing_mean_m`.
    pub spacing_cv: f64,
    /// The same coefficient of variation for the pairs beside each other around the fire
    /// (in the order of bearing from the burned area's centroid, every step), whatever the
    /// neighbour rule: a fleet bunched on one part of the front shows its gap here even
    /// where an index ring that folds across the fleet pairs UAVs evenly far apart (and
    /// `spacing_cv` is low). `spacing_cv` itself under `env.neighbours = "angular"`.
    #[serde(default)]
    pub spacing_cv_around: f64,
    /// Desired spacing averaged over the window, metres.
    pub d_des_m: f64,
    /// Mean `|Phi|` at the UAVs over the window, metres.
    pub tracking_error_m: f64,
    /// Fraction of agent-steps over burned ground, whole episode.
    pub burned_fraction: f64,
    /// Fraction of the front's length within `coverage_radius_m` of a UAV at the end.
    pub coverage: f64,
    /// Times two UAVs came closer than `d_collision_m` (SPEC §4), whole episode.
    pub near_misses: usize,
    /// The smallest distance between two UAVs at any step, metres (infinite for one UAV,
    /// written as `null` in JSON).
    #[serde(deserialize_with = "null_as_infinity")]
    pub min_separation_m: f64,
    /// Agent-steps whose commands the collision avoidance replaced (`env.avoid_horizon_s`),
    /// whole episode.
    #[serde(default)]
    pub avoided_steps: usize,
    /// What ended the episode early, if anything.
    pub event: Option<crate::env::Event>,
}

/// Reads a distance that JSON writes as `null` when it is infinite (no other UAV).
pub fn null_as_infinity<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// Accumulates an episode's metrics step by step.
#[derive(Debug, Clone)]
pub struct EpisodeRecorder {
    cfg: EvalConfig,
    window_start: usize,
    returns: Vec<f64>,
    /// Per UAV `i`: the summed distance to its next in the ring, and the window steps summed.
    pair_sum: Vec<f64>,
    pair_steps: Vec<usize>,
    /// The same for the next UAV around the fire (`spacing_cv_around`).
    around_sum: Vec<f64>,
    around_steps: Vec<usize>,
    /// Agent-steps in flight, whole episode.
    flying_steps: usize,
    d_des_sum: f64,
    phi_abs_sum: f64,
    window_steps: usize,
    burned_steps: usize,
    steps: usize,
    near_misses: usize,
    min_separation_m: f64,
    avoided_steps: usize,
    event: Option<crate::env::Event>,
}

impl EpisodeRecorder {
    /// A recorder for an episode of `env` (call right after `reset`).
    pub fn new(env: &FireSwarmEnv, cfg: EvalConfig) -> Self {
        let max = env.max_steps();
        let window = ((max as f64 * cfg.window_fraction).ceil() as usize).clamp(1, max);
        let n = env.n_agents();
        Self {
            cfg,
            window_start: max - window,
            returns: vec![0.0; n],
            pair_sum: vec![0.0; n],
            pair_steps: vec![0; n],
            around_sum: vec![0.0; n],
            around_steps: vec![0; n],
            flying_steps: 0,
            d_des_sum: 0.0,
            phi_abs_sum: 0.0,
            window_steps: 0,
            burned_steps: 0,
            steps: 0,
            near_misses: 0,
            min_separation_m: f64::INFINITY,
            avoided_steps: 0,
            event: None,
        }
    }

    /// Records the step that `env` just took.
    pub fn record(&mut self, env: &FireSwarmEnv, out: &StepOutput<'_>) {
        let (active, ring) = (env.in_flight(), env.ring());
        self.steps += 1;
        self.flying_steps += ring.count;
        for (r, x) in self.returns.iter_mut().zip(out.rewards) {
            *r += x;
        }
        self.burned_steps += out.infos.iter().filter(|i| i.in_burned).count();
        self.near_misses += out.new_near_misses;
        self.avoided_steps += out.infos.iter().filter(|i| i.avoided).count();
        self.min_separation_m = self.min_separation_m.min(out.min_separation_m);
        self.event = self.event.or(out.event);
        // An episode cut short still reports its last steps: the window is the final
        // `window` steps that were actually played when it ends early.
        let in_window = self.steps > self.window_start || out.event.is_some();
        if in_window {
            self.window_steps += 1;
            for i in (0..active.len()).filter(|&i| active[i] && ring.counts_pair(i)) {
                self.pair_sum[i] += env.distance(i, ring.next[i]);
                self.pair_steps[i] += 1;
            }
            // The angular rule's own ring is the one around the fire.
            let built;
            let around = if env.neighbour_rule() == NeighbourRule::Angular {
                ring
            } else {
                let uavs = env.uavs();
                built = Ring::around(
                    active,
                    |i| (uavs[i].x_m, uavs[i].y_m),
                    env.fire().centroid_at(env.time_s()),
                );
                &built
            };
            for i in (0..active.len()).filter(|&i| active[i] && around.counts_pair(i)) {
                self.around_sum[i] += env.distance(i, around.next[i]);
                self.around_steps[i] += 1;
            }
            self.d_des_sum += env.d_des_m();
            let phi: f64 =
                out.infos.iter().zip(active).filter(|(_, a)| **a).map(|(i, _)| i.phi_m.abs()).sum();
            self.phi_abs_sum += phi / ring.count.max(1) as f64;
        }
    }

    /// The metrics, with coverage measured on the front at the env's current time.
    pub fn finish(self, env: &FireSwarmEnv) -> EpisodeMetrics {
        let w = self.window_steps.max(1) as f64;
        let pair_distances_m = mean_distances(&self.pair_sum, &self.pair_steps);
        let (mean, std) = mean_std(&pair_distances_m);
        let around = mean_distances(&self.around_sum, &self.around_steps);
        let (around_mean, around_std) = mean_std(&around);
        EpisodeMetrics {
            steps: self.steps,
            team_return: self.returns.iter().sum(),
            returns: self.returns,
            spacing_cv: if mean > 0.0 { std / mean } else { 0.0 },
            spacing_cv_around: if around_mean > 0.0 { around_std / around_mean } else { 0.0 },
            spacing_mean_m: mean,
            spacing_std_m: std,
            pair_distances_m,
            d_des_m: self.d_des_sum / w,
            tracking_error_m: self.phi_abs_sum / w,
            burned_fraction: self.burned_steps as f64 / self.flying_steps.max(1) as f64,
            coverage: coverage(env, self.cfg.coverage_radius_m),
            near_misses: self.near_misses,
            min_separation_m: self.min_separation_m,
            avoided_steps: self.avoided_steps,
            event: self.event,
        }
    }
}

/// Each pair's summed distance over the steps it was summed, for the pairs summed at all.
fn mean_distances(sums: &[f64], steps: &[usize]) -> Vec<f64> {
    sums.iter().zip(steps).filter(|(_, k)| **k > 0).map(|(s, k)| s / *k as f64).collect()
}

/// Mean and population standard deviation (0, 0 for an empty slice).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
    (mean, var.sqrt())
}

/// Fraction of the front's length (the snapshot nearest the env's time) whose segment
/// midpoints lie within `radius_m` of a UAV.
fn coverage(env: &FireSwarmEnv, radius_m: f64) -> f64 {
    let fire = env.fire();
    let t = env.time_s();
    let k = fire
        .times_s()
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
        .map(|(k, _)| k)
        .unwrap_or(0);
    let (mut total, mut covered) = (0.0, 0.0);
    for line in fire.front(k) {
        for w in line.windows(2) {
            let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            let mid = (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 + w[1].1));
            total += len;
            let near = |(u, a): (&crate::uav::UavState, &bool)| {
                *a && (u.x_m - mid.0).hypot(u.y_m - mid.1) <= radius_m
            };
            if env.uavs().iter().zip(env.in_flight()).any(near) {
                covered += len;
            }
        }
    }
    if total > 0.0 {
        covered / total
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_of_known_values() {
        let (m, s) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!((m, s), (5.0, 2.0));
    }
}
