//! The columns of `metrics.csv`, one row per training episode, defined once: [`row`] names
//! every value it gives, the CSV header and the TensorBoard tags (`train/NAME`) are those
//! names, and the plots read the columns by them.

use fireswarm_learn::EpisodeLog;
use fireswarm_sim::{metrics::EpisodeMetrics, uav::UavConfig, Event, ACTION_DIM};

/// Names of the action components in `metrics.csv`, with their physical units: the heading
/// corrections `a0`, `a1` (unitless), the speed set-point in m/s and the gains in 1/s as the
/// controller applies them (SPEC §4, `uav.gain_min`).
const ACTION_COLUMNS: [&str; ACTION_DIM] = ["a0", "a1", "v_d_mps", "k_phi", "k_v"];

/// Columns that are counters or clocks, not learning scalars: left out of TensorBoard.
pub const NOT_SCALARS: [&str; 3] = ["episode", "env_steps", "wall_s"];

/// One episode's row: `(column, value)` in file order. The per-UAV returns make the columns
/// depend on the fleet size; everything else is fixed.
pub fn row(log: &EpisodeLog, m: &EpisodeMetrics, uav: &UavConfig, wall_s: f64) -> Vec<(String, f64)> {
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    let mut r: Vec<(String, f64)> = Vec::new();
    let mut put = |name: &str, v: f64| r.push((name.to_string(), v));
    put("episode", log.episode as f64);
    put("steps", log.steps as f64);
    put("env_steps", log.env_steps as f64);
    for (i, &ret) in log.returns.iter().enumerate() {
        put(&format!("return_uav{}", i + 1), ret);
    }
    put("team_return", m.team_return);
    put("spacing_mean_m", m.spacing_mean_m);
    put("spacing_std_m", m.spacing_std_m);
    put("spacing_cv", m.spacing_cv);
    put("d_des_m", m.d_des_m);
    put("tracking_error_m", m.tracking_error_m);
    put("burned_fraction", m.burned_fraction);
    put("near_misses", m.near_misses as f64);
    put("min_separation_m", m.min_separation_m);
    put("avoided_steps", m.avoided_steps as f64);
    put("left_domain", flag(matches!(m.event, Some(Event::LeftDomain { .. }))));
    put("terminated", flag(log.terminated));
    put("critic_loss", log.critic_loss);
    put("actor_loss", log.actor_loss);
    put("q_mean", log.q_mean);
    put("observed_return", log.observed_return);
    put("noise_sigma", log.sigma);
    // Learner units to physical ones: both maps are affine, so the spread scales by the slope.
    let speed = 0.5 * (uav.v_max_mps - uav.v_min_mps);
    let gain = 1.0 - uav.gain_min;
    let maps =
        [(1.0, 0.0), (1.0, 0.0), (speed, uav.v_min_mps + speed), (gain, uav.gain_min), (gain, uav.gain_min)];
    for (k, (slope, offset)) in maps.into_iter().enumerate() {
        let head = ACTION_COLUMNS[k];
        put(&format!("{head}_mean"), offset + slope * log.action_mean.get(k).copied().unwrap_or(f64::NAN));
        put(&format!("{head}_std"), slope * log.action_std.get(k).copied().unwrap_or(f64::NAN));
    }
    put("wall_s", (wall_s * 1000.0).round() / 1000.0);
    r
}

/// The columns of `metrics.csv` for `n` UAVs: the names of [`row`].
pub fn columns(n: usize) -> Vec<String> {
    let log = EpisodeLog {
        episode: 0,
        steps: 0,
        returns: vec![0.0; n],
        critic_loss: 0.0,
        actor_loss: 0.0,
        sigma: 0.0,
        env_steps: 0,
        terminated: false,
        rounds: Vec::new(),
        action_mean: Vec::new(),
        action_std: Vec::new(),
        q_mean: 0.0,
        observed_return: 0.0,
    };
    let m = EpisodeMetrics {
        steps: 0,
        returns: vec![0.0; n],
        team_return: 0.0,
        pair_distances_m: Vec::new(),
        spacing_mean_m: 0.0,
        spacing_std_m: 0.0,
        spacing_cv: 0.0,
        spacing_cv_around: 0.0,
        d_des_m: 0.0,
        tracking_error_m: 0.0,
        burned_fraction: 0.0,
        coverage: 0.0,
        near_misses: 0,
        min_separation_m: 0.0,
        avoided_steps: 0,
        event: None,
    };
    row(&log, &m, &UavConfig::default(), 0.0).into_iter().map(|(name, _)| name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_fixed_but_for_one_return_per_uav() {
        let c = columns(3);
        assert_eq!(&c[..6], ["episode", "steps", "env_steps", "return_uav1", "return_uav2", "return_uav3"]);
        assert_eq!(c.len(), columns(1).len() + 2);
        assert_eq!(c.last().map(String::as_str), Some("wall_s"));
        assert!(c.contains(&"k_v_std".to_string()) && c.contains(&"min_separation_m".to_string()));
    }

    /// The pictures read `metrics.csv` by column name: every name they ask for is one this
    /// module defines, so renaming a column here cannot leave a panel silently empty.
    #[cfg(feature = "pictures")]
    #[test]
    fn the_training_pictures_read_only_columns_defined_here() {
        use fireswarm_viz::curves::{draw_bands, write_learning, Columns};
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(crate::files::METRICS);
        let header = columns(3);
        let rows: Vec<String> =
            (0..3).map(|k| header.iter().map(|_| format!("{k}.5")).collect::<Vec<_>>().join(",")).collect();
        std::fs::write(&path, format!("{}\n{}\n", header.join(","), rows.join("\n"))).unwrap();
        let table = Columns::read(&path).unwrap();
        write_learning(dir.path(), &table, "t").unwrap();
        let groups = [("m".to_string(), vec![table.clone(), table.clone()])];
        draw_bands(dir.path(), &groups, "t").unwrap();
        assert_eq!(table.missing(), Vec::<String>::new(), "the learning picture");
        assert_eq!(groups[0].1[0].missing(), Vec::<String>::new(), "the bands over seeds");
        assert!(table.get("no_such_column").is_empty());
        assert_eq!(table.missing(), ["no_such_column"], "a name the file lacks is caught");
        assert!(dir.path().join("learning.svg").is_file() && dir.path().join("learning_bands.svg").is_file());
    }
}
