//! The columns of `metrics.csv` (one row per training episode; the same scalars, as
//! `train/NAME`, in the TensorBoard event file).

use fireswarm_learn::EpisodeLog;
use fireswarm_sim::{metrics::EpisodeMetrics, uav::UavConfig, Event};

/// The columns of `metrics.csv` for `n` UAVs (also the TensorBoard tags, as `train/NAME`);
/// [`episode_values`] gives a row.
pub fn columns(n: usize) -> Vec<String> {
    let mut c: Vec<String> = ["episode", "steps", "env_steps"].map(String::from).to_vec();
    c.extend((1..=n).map(|i| format!("return_uav{i}")));
    c.extend(
        [
            "team_return",
            "spacing_mean_m",
            "spacing_std_m",
            "spacing_cv",
            "d_des_m",
            "tracking_error_m",
            "burned_fraction",
            "near_misses",
            "min_separation_m",
            "left_domain",
            "terminated",
            "critic_loss",
            "actor_loss",
            "q_mean",
            "observed_return",
            "noise_sigma",
        ]
        .map(String::from),
    );
    for head in ACTION_COLUMNS {
        c.push(format!("{head}_mean"));
        c.push(format!("{head}_std"));
    }
    c.push("wall_s".into());
    c
}

/// Names of the action components in `metrics.csv`, with their physical units: the heading
/// corrections `a0`, `a1` (unitless), the speed set-point in m/s and the gains in 1/s as the
/// controller applies them (SPEC §4, `uav.gain_min`).
const ACTION_COLUMNS: [&str; fireswarm_sim::ACTION_DIM] = ["a0", "a1", "v_d_mps", "k_phi", "k_v"];

/// One `metrics.csv` row, in the order of [`columns`].
pub fn episode_values(log: &EpisodeLog, m: &EpisodeMetrics, uav: &UavConfig, wall_s: f64) -> Vec<f64> {
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    let mut v = vec![log.episode as f64, log.steps as f64, log.env_steps as f64];
    v.extend(&log.returns);
    v.extend([
        m.team_return,
        m.spacing_mean_m,
        m.spacing_std_m,
        m.spacing_cv,
        m.d_des_m,
        m.tracking_error_m,
        m.burned_fraction,
        m.near_misses as f64,
        m.min_separation_m,
        flag(matches!(m.event, Some(Event::LeftDomain { .. }))),
        flag(log.terminated),
        log.critic_loss,
        log.actor_loss,
        log.q_mean,
        log.observed_return,
        log.sigma,
    ]);
    // Learner units to physical ones: both maps are affine, so the spread scales by the slope.
    let speed = 0.5 * (uav.v_max_mps - uav.v_min_mps);
    let gain = 1.0 - uav.gain_min;
    let maps =
        [(1.0, 0.0), (1.0, 0.0), (speed, uav.v_min_mps + speed), (gain, uav.gain_min), (gain, uav.gain_min)];
    for (k, (slope, offset)) in maps.into_iter().enumerate() {
        v.push(offset + slope * log.action_mean.get(k).copied().unwrap_or(f64::NAN));
        v.push(slope * log.action_std.get(k).copied().unwrap_or(f64::NAN));
    }
    v.push((wall_s * 1000.0).round() / 1000.0);
    v
}
