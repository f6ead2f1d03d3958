//! Mixed fleets (`[[fleet.uav]]`, issue 27): a UAV whose airframe differs from `[uav]`, which
//! senses the fire and its own position badly, or whose actuator fails mid-flight.
//!
//! A listed UAV's *own view* — the position it believes it is at, the `Phi`, gradient and
//! tangent it reads there, and the fleet's positions as each UAV reports its own — feeds its
//! observation, eq. 9's tangent, the `front` action frame, the shield, the avoidance and the
//! geometric controller (the systems on board). The reward and every metric use the true
//! state. UAVs that no entry names fly `[uav]` and sense perfectly.

use fireswarm_fire::FireSample;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{error::ConfigError, seeds, uav::UavConfig};

/// Most metres of position or `Phi` error (larger would be no sensor at all).
pub const MAX_SENSING_M: f64 = 1.0e4;

/// One UAV that differs from `[uav]`: the keys it changes, its sensing error and its
/// actuator fault. Every key but `agent` is optional.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UavEntry {
    /// The UAV, from 0.
    pub agent: usize,
    /// Its slowest airspeed, m/s (default `uav.v_min_mps`). The action's speed set-point
    /// `v_d` in [-1, 1] maps onto this UAV's own range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_min_mps: Option<f64>,
    /// Its fastest airspeed, m/s (default `uav.v_max_mps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_max_mps: Option<f64>,
    /// Its largest |acceleration|, m/s² (default `uav.a_max_mps2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub a_max_mps2: Option<f64>,
    /// Its largest |turn rate|, rad/s (default `uav.omega_max_radps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub omega_max_radps: Option<f64>,
    /// Error of its `Phi` reading, metres (positive: it believes itself farther outside the
    /// front). Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = -MAX_SENSING_M, max = MAX_SENSING_M), extend("default" = 0.0))]
    pub phi_bias_m: f64,
    /// Standard deviation of the Gaussian noise on its `Phi` reading, drawn every step,
    /// metres. Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = 0, max = MAX_SENSING_M), extend("default" = 0.0))]
    pub phi_noise_m: f64,
    /// Size of its position fix's constant error, metres, in a direction drawn per episode
    /// (a drifting GPS). Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = 0, max = MAX_SENSING_M), extend("default" = 0.0))]
    pub position_bias_m: f64,
    /// Standard deviation of the Gaussian noise on each coordinate of its position fix, drawn
    /// every step, metres. Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = 0, max = MAX_SENSING_M), extend("default" = 0.0))]
    pub position_noise_m: f64,
    /// Error of the front's direction it reads (gradient and tangent turned by it), degrees
    /// counter-clockwise. Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = -180, max = 180), extend("default" = 0.0))]
    pub direction_bias_deg: f64,
    /// Standard deviation of the Gaussian noise on that direction, drawn every step, degrees.
    /// Default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schemars(range(min = 0, max = 180), extend("default" = 0.0))]
    pub direction_noise_deg: f64,
    /// `[low, high]`, seconds after the episode starts: its actuator fails at a time drawn
    /// uniformly in it, per episode. Default: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_at_s: Option<[f64; 2]>,
    /// Its turn-rate limit after the fault, as a fraction of its own. Default 0.5.
    #[serde(default = "half", skip_serializing_if = "is_half")]
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "default" = 0.5))]
    pub fault_omega_factor: f64,
    /// Its acceleration limit after the fault, as a fraction of its own. Default 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "default" = 1.0))]
    pub fault_a_factor: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn half() -> f64 {
    0.5
}
fn is_half(v: &f64) -> bool {
    *v == 0.5
}
fn one() -> f64 {
    1.0
}
fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl UavEntry {
    /// `base` with this entry's changes.
    pub fn limits(&self, base: &UavConfig) -> UavConfig {
        UavConfig {
            v_min_mps: self.v_min_mps.unwrap_or(base.v_min_mps),
            v_max_mps: self.v_max_mps.unwrap_or(base.v_max_mps),
            a_max_mps2: self.a_max_mps2.unwrap_or(base.a_max_mps2),
            omega_max_radps: self.omega_max_radps.unwrap_or(base.omega_max_radps),
            ..*base
        }
    }

    /// Whether it senses anything wrong.
    pub fn senses_badly(&self) -> bool {
        [
            self.phi_bias_m,
            self.phi_noise_m,
            self.position_bias_m,
            self.position_noise_m,
            self.direction_bias_deg,
            self.direction_noise_deg,
        ]
        .iter()
        .any(|&v| v != 0.0)
    }
}

/// Each of `n` UAVs' limits: `base`, with its entry's changes.
pub fn limits(base: &UavConfig, entries: &[UavEntry], n: usize) -> Vec<UavConfig> {
    (0..n).map(|i| entries.iter().find(|e| e.agent == i).map_or(*base, |e| e.limits(base))).collect()
}

/// Checks `entries` for a fleet of `n` flying `base`: each UAV named once and inside the fleet,
/// limits positive with `v_max > v_min`, errors finite (noise and the bias's size ≥ 0, at
/// most [`MAX_SENSING_M`]; direction errors within ±180°), the fault window ordered.
pub fn validate(entries: &[UavEntry], base: &UavConfig, n: usize) -> Result<(), ConfigError> {
    for (k, e) in entries.iter().enumerate() {
        let key = |field: &str| format!("fleet.uav[{k}].{field}");
        crate::roster::check_agent(key("agent"), e.agent, entries[..k].iter().map(|o| o.agent), n)?;
        let u = e.limits(base);
        for (field, v) in [
            ("v_min_mps", u.v_min_mps),
            ("v_max_mps", u.v_max_mps),
            ("a_max_mps2", u.a_max_mps2),
            ("omega_max_radps", u.omega_max_radps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::key(key(field), format!("must be a finite number > 0, got {v}")));
            }
        }
        if u.v_max_mps <= u.v_min_mps {
            return Err(ConfigError::key(
                key("v_max_mps"),
                format!(
                    "must exceed its v_min_mps = {} (uav.v_min_mps unless the entry sets it)",
                    u.v_min_mps
                ),
            ));
        }
        for (field, v, signed) in [
            ("phi_bias_m", e.phi_bias_m, true),
            ("phi_noise_m", e.phi_noise_m, false),
            ("position_bias_m", e.position_bias_m, false),
            ("position_noise_m", e.position_noise_m, false),
        ] {
            let low = if signed { -MAX_SENSING_M } else { 0.0 };
            if !(v.is_finite() && (low..=MAX_SENSING_M).contains(&v)) {
                return Err(ConfigError::key(
                    key(field),
                    format!("must be in [{low}, {MAX_SENSING_M:e}] m, got {v}"),
                ));
            }
        }
        for (field, v, low) in [
            ("direction_bias_deg", e.direction_bias_deg, -180.0),
            ("direction_noise_deg", e.direction_noise_deg, 0.0),
        ] {
            if !(v.is_finite() && (low..=180.0).contains(&v)) {
                return Err(ConfigError::key(
                    key(field),
                    format!("must be in [{low}, 180] degrees, got {v}"),
                ));
            }
        }
        if let Some([low, high]) = e.fault_at_s {
            if !(low.is_finite() && high.is_finite() && 0.0 <= low && low <= high) {
                return Err(ConfigError::key(
                    key("fault_at_s"),
                    format!("must be [low, high] seconds with 0 <= low <= high, got [{low}, {high}]"),
                ));
            }
        }
        for (field, v) in [("fault_omega_factor", e.fault_omega_factor), ("fault_a_factor", e.fault_a_factor)]
        {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(ConfigError::key(key(field), format!("must be in (0, 1], got {v}")));
            }
        }
    }
    Ok(())
}

/// A fleet's sensing errors and actuator faults over one episode: what each reset draws (the
/// bias's direction, the fault's time) and the noise each step draws, from the episode seed's
/// streams `fleet/sensing` and `fleet/faults`.
#[derive(Debug, Clone)]
pub struct Senses {
    /// Per UAV: its entry, if any.
    entries: Vec<Option<UavEntry>>,
    /// Whether any UAV senses badly (else the own views are the truth, and none is kept).
    any: bool,
    /// Per UAV: its position fix's constant error this episode, metres.
    bias_m: Vec<(f64, f64)>,
    /// Per UAV: when its actuator fails this episode, seconds (infinite: never).
    fault_s: Vec<f64>,
    noise: ChaCha8Rng,
}

impl Senses {
    /// The errors and faults of `entries` in a fleet of `n`.
    pub fn new(entries: &[UavEntry], n: usize) -> Self {
        let per_uav: Vec<Option<UavEntry>> =
            (0..n).map(|i| entries.iter().find(|e| e.agent == i).copied()).collect();
        Self {
            any: per_uav.iter().flatten().any(UavEntry::senses_badly),
            entries: per_uav,
            bias_m: vec![(0.0, 0.0); n],
            fault_s: vec![f64::INFINITY; n],
            noise: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Whether any UAV's own view differs from the truth.
    pub fn any(&self) -> bool {
        self.any
    }

    /// Draws this episode's bias directions and fault times.
    pub fn reset(&mut self, seed: u64) {
        let mut faults = ChaCha8Rng::seed_from_u64(seeds::derive(seed, "fleet/faults"));
        let mut sensing = ChaCha8Rng::seed_from_u64(seeds::derive(seed, "fleet/sensing"));
        for (i, e) in self.entries.iter().enumerate() {
            let Some(e) = e else { continue };
            self.fault_s[i] = match e.fault_at_s {
                Some([low, high]) if high > low => faults.random_range(low..=high),
                Some([low, _]) => low,
                None => f64::INFINITY,
            };
            let angle = sensing.random_range(0.0..std::f64::consts::TAU);
            self.bias_m[i] = (e.position_bias_m * angle.cos(), e.position_bias_m * angle.sin());
        }
        self.noise = sensing;
    }

    /// When UAV `i`'s actuator fails this episode, seconds after the start (`None`: never).
    pub fn fault_time_s(&self, i: usize) -> Option<f64> {
        self.fault_s.get(i).copied().filter(|t| t.is_finite())
    }

    /// UAV `i`'s limits at `t_s`: `own`, cut by its fault once it has happened.
    pub fn limits_at(&self, i: usize, own: &UavConfig, t_s: f64) -> UavConfig {
        match &self.entries[i] {
            Some(e) if t_s >= self.fault_s[i] => UavConfig {
                omega_max_radps: own.omega_max_radps * e.fault_omega_factor,
                a_max_mps2: own.a_max_mps2 * e.fault_a_factor,
                ..*own
            },
            _ => *own,
        }
    }

    /// Where UAV `i`, truly at `(x, y)`, believes it is this step (draws its noise).
    pub fn position(&mut self, i: usize, x_m: f64, y_m: f64) -> (f64, f64) {
        let Some(e) = &self.entries[i] else { return (x_m, y_m) };
        let (bx, by) = self.bias_m[i];
        let (zx, zy) = if e.position_noise_m > 0.0 {
            let zx: f64 = StandardNormal.sample(&mut self.noise);
            let zy: f64 = StandardNormal.sample(&mut self.noise);
            (zx * e.position_noise_m, zy * e.position_noise_m)
        } else {
            (0.0, 0.0)
        };
        (x_m + bx + zx, y_m + by + zy)
    }

    /// What UAV `i` reads of `s`, the fire at where it believes it is (draws its noise).
    pub fn reading(&mut self, i: usize, s: FireSample) -> FireSample {
        let Some(e) = &self.entries[i] else { return s };
        let mut noise = |sd: f64| {
            if sd > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.noise);
                sd * z
            } else {
                0.0
            }
        };
        let phi_m = s.phi_m + e.phi_bias_m + noise(e.phi_noise_m);
        let turn = (e.direction_bias_deg + noise(e.direction_noise_deg)).to_radians();
        let (sin, cos) = turn.sin_cos();
        let rotate = |(x, y): (f64, f64)| (x * cos - y * sin, x * sin + y * cos);
        FireSample { phi_m, grad: rotate(s.grad), tangent: rotate(s.tangent) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(agent: usize) -> UavEntry {
        toml::from_str(&format!("agent = {agent}")).unwrap()
    }

    #[test]
    fn an_entry_changes_only_the_keys_it_gives() {
        let base = UavConfig::default();
        let e = UavEntry { v_max_mps: Some(30.0), omega_max_radps: Some(0.25), ..entry(1) };
        let all = limits(&base, &[e], 3);
        assert_eq!((all[0], all[2]), (base, base));
        assert_eq!(all[1], UavConfig { v_max_mps: 30.0, omega_max_radps: 0.25, ..base });
        assert!(!e.senses_badly() && (e.fault_omega_factor, e.fault_a_factor) == (0.5, 1.0));
    }

    #[test]
    fn bad_entries_are_refused_by_key() {
        let base = UavConfig::default();
        let refused = |e: UavEntry, n: usize| validate(&[e], &base, n).unwrap_err().to_string();
        assert!(refused(entry(3), 3).contains("fleet.uav[0].agent"));
        let err = validate(&[entry(1), entry(1)], &base, 3).unwrap_err().to_string();
        assert!(err.contains("fleet.uav[1].agent") && err.contains("twice"), "{err}");
        assert!(refused(UavEntry { v_max_mps: Some(10.0), ..entry(0) }, 3).contains("v_max_mps"));
        assert!(refused(UavEntry { phi_noise_m: -1.0, ..entry(0) }, 3).contains("phi_noise_m"));
        assert!(
            refused(UavEntry { direction_bias_deg: f64::NAN, ..entry(0) }, 3).contains("direction_bias_deg")
        );
        assert!(refused(UavEntry { fault_at_s: Some([5.0, 1.0]), ..entry(0) }, 3).contains("fault_at_s"));
        assert!(refused(UavEntry { fault_omega_factor: 0.0, ..entry(0) }, 3).contains("fault_omega_factor"));
        assert!(validate(&[UavEntry { phi_bias_m: -20.0, ..entry(2) }], &base, 3).is_ok());
    }

    #[test]
    fn a_fault_cuts_the_turn_rate_from_its_drawn_time_on() {
        let own = UavConfig::default();
        let e = UavEntry { fault_at_s: Some([100.0, 200.0]), ..entry(0) };
        let mut senses = Senses::new(&[e], 2);
        senses.reset(7);
        let t = senses.fault_time_s(0).unwrap();
        assert!((100.0..=200.0).contains(&t) && senses.fault_time_s(1).is_none());
        assert_eq!(senses.limits_at(0, &own, t - 1e-9), own);
        assert_eq!(senses.limits_at(0, &own, t), UavConfig { omega_max_radps: 0.25, ..own });
        assert_eq!(senses.limits_at(1, &own, 1e9), own);
        // The same seed draws the same time; another seed, another.
        let mut again = Senses::new(&[e], 2);
        again.reset(7);
        assert_eq!(again.fault_time_s(0), Some(t));
        again.reset(8);
        assert_ne!(again.fault_time_s(0), Some(t));
    }

    #[test]
    fn biases_shift_the_reading_exactly_and_noise_has_its_spread() {
        let s = FireSample { phi_m: 10.0, grad: (1.0, 0.0), tangent: (0.0, 1.0) };
        let biased = UavEntry { phi_bias_m: 5.0, direction_bias_deg: 90.0, position_bias_m: 3.0, ..entry(0) };
        let noisy = UavEntry { phi_noise_m: 2.0, position_noise_m: 4.0, ..entry(1) };
        let mut senses = Senses::new(&[biased, noisy], 3);
        assert!(senses.any());
        senses.reset(1);
        let r = senses.reading(0, s);
        assert!((r.phi_m - 15.0).abs() < 1e-12);
        assert!(r.grad.0.abs() < 1e-12 && (r.grad.1 - 1.0).abs() < 1e-12, "{r:?}");
        assert!((r.tangent.0 + 1.0).abs() < 1e-12 && r.tangent.1.abs() < 1e-12, "{r:?}");
        let (x, y) = senses.position(0, 100.0, 200.0);
        assert!(((x - 100.0).hypot(y - 200.0) - 3.0).abs() < 1e-9);
        assert_eq!(senses.position(2, 100.0, 200.0), (100.0, 200.0), "an unlisted UAV senses the truth");
        assert_eq!(senses.reading(2, s), s);
        let draws = 20_000;
        let (mut phi2, mut x2) = (0.0, 0.0);
        for _ in 0..draws {
            phi2 += (senses.reading(1, s).phi_m - 10.0).powi(2);
            x2 += (senses.position(1, 0.0, 0.0).0).powi(2);
        }
        let (phi_sd, x_sd) = ((phi2 / draws as f64).sqrt(), (x2 / draws as f64).sqrt());
        assert!((phi_sd - 2.0).abs() < 0.05 && (x_sd - 4.0).abs() < 0.1, "{phi_sd} {x_sd}");
        assert!(!Senses::new(&[UavEntry { v_max_mps: Some(30.0), ..entry(0) }], 2).any());
    }
}
