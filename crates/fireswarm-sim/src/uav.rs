//! Fixed-wing UAVs as saturated unicycles (paper eq. 1) with the proportional low-level
//! controller of paper eq. 6 (SPEC §3).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Limits and planner constants shared by every UAV of a fleet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct UavConfig {
    /// Slowest airspeed, m/s (> 0: a fixed wing stalls). Default 12.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_min_mps: f64,
    /// Fastest airspeed, m/s. Default 25.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_max_mps: f64,
    /// Largest |acceleration|, m/s². Default 2.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub a_max_mps2: f64,
    /// Largest |turn rate|, rad/s. Default 0.5 (a 36 m turn radius at 18 m/s).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub omega_max_radps: f64,
    /// `U` of paper eq. 9, `phi_d = atan2(U T_y + a1, U T_x + a0)`: the weight of the front
    /// tangent against the heading corrections in [-1, 1]. The paper uses the spread rate of
    /// its Table 1. Default 1.33.
    #[schemars(range(min = 0))]
    pub tangent_weight: f64,
    /// Smallest controller gain, 1/s: the action's `K_phi` and `K_v` in [0, 1] are mapped
    /// onto `[gain_min, 1]` (SPEC §4 allows a documented lower bound). A gain of 0 leaves a UAV
    /// unable to turn or change speed; learned `K_phi` collapsing toward 0 was seen before
    /// collisions (issue 8). Default 0.2: a 90° heading error still turns at 0.31 rad/s.
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 1))]
    pub gain_min: f64,
}

impl Default for UavConfig {
    fn default() -> Self {
        Self {
            v_min_mps: 12.0,
            v_max_mps: 25.0,
            a_max_mps2: 2.0,
            omega_max_radps: 0.5,
            tangent_weight: 1.33,
            gain_min: 0.2,
        }
    }
}

impl UavConfig {
    /// The gain an action component in [0, 1] asks for (clamped), on `[gain_min, 1]`.
    #[inline]
    pub fn gain(&self, action: f64) -> f64 {
        self.gain_min + (1.0 - self.gain_min) * action.clamp(0.0, 1.0)
    }
}

/// State of one UAV (paper eq. 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UavState {
    /// Position x, metres.
    pub x_m: f64,
    /// Position y, metres.
    pub y_m: f64,
    /// Heading, radians counter-clockwise from +x, in (-π, π].
    pub heading_rad: f64,
    /// Airspeed, m/s.
    pub speed_mps: f64,
}

/// Set-points and gains the low-level controller tracks during one environment step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Desired heading, radians.
    pub heading_rad: f64,
    /// Desired speed, m/s.
    pub speed_mps: f64,
    /// Heading gain `K_phi`, 1/s.
    pub k_phi: f64,
    /// Speed gain `K_v`, 1/s.
    pub k_v: f64,
}

/// Wraps an angle into (-π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

impl UavState {
    /// Advances by `dt_s` under `cmd`: the controller `omega = K_phi wrap(phi_d - phi)`,
    /// `a = K_v (v_d - v)`, both saturated, held constant over the step; the speed is clamped
    /// to `[v_min, v_max]`, and the position follows the exact arc of constant turn rate at the
    /// step's mean speed, so straight flight and constant turns are integrated exactly.
    #[inline]
    pub fn advance(&mut self, cmd: &Command, limits: &UavConfig, dt_s: f64) {
        self.advance_from(cmd, limits, dt_s, self.heading_rad.sin_cos());
    }

    /// [`UavState::advance`] with `(sin, cos)` of the present heading given; returns those of
    /// the new heading, so that sub-steps in a row compute one `sin_cos` each instead of two
    /// (the same values, to the bit: an unwrapped heading is the angle the arc ended at).
    #[inline]
    pub fn advance_from(
        &mut self,
        cmd: &Command,
        limits: &UavConfig,
        dt_s: f64,
        sc: (f64, f64),
    ) -> (f64, f64) {
        let omega = (cmd.k_phi * wrap_angle(cmd.heading_rad - self.heading_rad))
            .clamp(-limits.omega_max_radps, limits.omega_max_radps);
        let accel = (cmd.k_v * (cmd.speed_mps - self.speed_mps)).clamp(-limits.a_max_mps2, limits.a_max_mps2);
        let v_new = (self.speed_mps + accel * dt_s).clamp(limits.v_min_mps, limits.v_max_mps);
        let v_mean = 0.5 * (self.speed_mps + v_new);
        let turn = omega * dt_s;
        let (s0, c0) = sc;
        let end = self.heading_rad + turn;
        // `(angle, its sin_cos)` already computed: reused below only for the very same angle.
        let held = if turn.abs() > 1e-9 {
            let (s1, c1) = end.sin_cos();
            self.x_m += v_mean / omega * (s1 - s0);
            self.y_m += v_mean / omega * (c0 - c1);
            (end, (s1, c1))
        } else {
            self.x_m += v_mean * dt_s * c0;
            self.y_m += v_mean * dt_s * s0;
            (self.heading_rad, (s0, c0))
        };
        let heading = wrap_angle(end);
        let next = if heading.to_bits() == held.0.to_bits() { held.1 } else { heading.sin_cos() };
        self.heading_rad = heading;
        self.speed_mps = v_new;
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: UavConfig = UavConfig {
        v_min_mps: 10.0,
        v_max_mps: 30.0,
        a_max_mps2: 2.0,
        omega_max_radps: 0.3,
        tangent_weight: 1.33,
        gain_min: 0.2,
    };

    fn state(heading: f64, speed: f64) -> UavState {
        UavState { x_m: 0.0, y_m: 0.0, heading_rad: heading, speed_mps: speed }
    }

    #[test]
    fn straight_flight_covers_speed_times_time() {
        let mut s = state(0.5, 20.0);
        let cmd = Command { heading_rad: 0.5, speed_mps: 20.0, k_phi: 1.0, k_v: 1.0 };
        for _ in 0..100 {
            s.advance(&cmd, &LIMITS, 0.1);
        }
        assert!((s.x_m - 200.0 * 0.5f64.cos()).abs() < 1e-9);
        assert!((s.y_m - 200.0 * 0.5f64.sin()).abs() < 1e-9);
    }

    #[test]
    fn saturated_turn_is_a_circle_of_radius_v_over_omega() {
        // A set-point behind the UAV saturates the turn rate at 0.3 rad/s: radius 20/0.3 m.
        let mut s = state(0.0, 20.0);
        let r = 20.0 / 0.3;
        for _ in 0..50 {
            let cmd = Command { heading_rad: s.heading_rad + 3.0, speed_mps: 20.0, k_phi: 1.0, k_v: 1.0 };
            s.advance(&cmd, &LIMITS, 0.1);
            // The centre of the circle is at (0, r).
            assert!((s.x_m.hypot(s.y_m - r) - r).abs() < 1e-9);
        }
        assert!((s.heading_rad - 1.5).abs() < 1e-9);
    }

    #[test]
    fn acceleration_and_speed_saturate() {
        let mut s = state(0.0, 20.0);
        let cmd = Command { heading_rad: 0.0, speed_mps: 100.0, k_phi: 1.0, k_v: 1.0 };
        s.advance(&cmd, &LIMITS, 1.0);
        assert!((s.speed_mps - 22.0).abs() < 1e-12, "limited by a_max");
        assert!((s.x_m - 21.0).abs() < 1e-12, "mean speed over the step");
        for _ in 0..20 {
            s.advance(&cmd, &LIMITS, 1.0);
        }
        assert_eq!(s.speed_mps, 30.0);
        let slow = Command { speed_mps: 0.0, ..cmd };
        for _ in 0..20 {
            s.advance(&slow, &LIMITS, 1.0);
        }
        assert_eq!(s.speed_mps, 10.0, "a fixed wing never goes below v_min");
    }

    #[test]
    fn proportional_heading_control_below_saturation() {
        // K_phi = 0.2, error 0.5 rad: omega = 0.1 rad/s < 0.3, so after 1 s the heading is 0.1.
        let mut s = state(0.0, 20.0);
        s.advance(&Command { heading_rad: 0.5, speed_mps: 20.0, k_phi: 0.2, k_v: 0.0 }, &LIMITS, 1.0);
        assert!((s.heading_rad - 0.1).abs() < 1e-12);
        assert!((wrap_angle(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
        assert!((wrap_angle(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn gains_map_onto_gain_min_to_one() {
        assert_eq!(LIMITS.gain(0.0), 0.2);
        assert_eq!(LIMITS.gain(-3.0), 0.2);
        assert_eq!(LIMITS.gain(1.0), 1.0);
        assert!((LIMITS.gain(0.5) - 0.6).abs() < 1e-12);
    }

    /// Sub-steps chained through `advance_from` land on exactly the states that `advance`
    /// gives, across the ±π wrap and through straight flight.
    #[test]
    fn chained_sub_steps_match_single_ones_to_the_bit() {
        use std::f64::consts::PI;
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = |lo: f64, hi: f64| {
            rng = crate::seeds::splitmix64(rng);
            lo + (hi - lo) * (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let start = UavState { x_m: 0.0, y_m: 0.0, heading_rad: uniform(-PI, PI), speed_mps: 20.0 };
            let (mut a, mut b) = (start, start);
            let mut sc = b.heading_rad.sin_cos();
            for step in 0..40 {
                let heading_rad = if step % 7 == 0 { b.heading_rad } else { uniform(-PI - 0.1, PI + 0.1) };
                let cmd = Command { heading_rad, speed_mps: uniform(10.0, 30.0), k_phi: 1.0, k_v: 1.0 };
                a.advance(&cmd, &LIMITS, 0.5);
                sc = b.advance_from(&cmd, &LIMITS, 0.5, sc);
                assert_eq!(a, b);
                assert_eq!(sc, b.heading_rad.sin_cos());
            }
        }
    }
}
