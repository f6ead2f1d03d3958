//! Keeping UAVs apart. [`separation_push`]: every other UAV closer than a radius pushes a UAV's
//! heading correction away from it and its speed set-point along the front away from it; the
//! geometric controller uses it to keep non-neighbours apart. [`shield_push`]: the safety
//! shield the environment can add to any policy's actions (`env.shield_m`, off by default: it is
//! not in the paper), which also opens a lateral gap when one UAV overtakes another on the
//! front.

use crate::{scenario::ShieldRule, uav::UavState};

/// The push on UAV `i` from every UAV within `radius_m`: `(da0, da1, dv)` in action units,
/// each other UAV `j` at distance `d` adding `w (p_i - p_j) / d` to the heading correction and
/// `w (p_i - p_j) · T / d` to `v_d`, with `w = 1 - d / radius_m` and `T` the front tangent at
/// `i`. `distance(j)` is the distance from `i` to `j`, metres.
pub fn separation_push(
    uavs: &[UavState],
    i: usize,
    tangent: (f64, f64),
    radius_m: f64,
    distance: impl Fn(usize) -> f64,
) -> (f64, f64, f64) {
    let (mut dx, mut dy, mut dv) = (0.0, 0.0, 0.0);
    if radius_m <= 0.0 {
        return (dx, dy, dv);
    }
    for (j, other) in uavs.iter().enumerate() {
        let d = distance(j);
        if j == i || d >= radius_m {
            continue;
        }
        let d = d.max(1e-6);
        let (ux, uy) = ((uavs[i].x_m - other.x_m) / d, (uavs[i].y_m - other.y_m) / d);
        let w = 1.0 - d / radius_m;
        dx += w * ux;
        dy += w * uy;
        dv += w * (ux * tangent.0 + uy * tangent.1);
    }
    (dx, dy, dv)
}

/// The shield's push on one UAV, in world axes and action units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShieldPush {
    /// Added to the heading correction, world x and y.
    pub da: (f64, f64),
    /// Added to the speed set-point's action.
    pub dv: f64,
    /// Another UAV is inside the radius and the rule is [`ShieldRule::Firm`]: fly with both
    /// gains at their maximum.
    pub max_gains: bool,
}

/// How far ahead the firm shield looks for the closest approach of two UAVs, seconds: about
/// the time a UAV needs to shed 8 m/s of closing speed at `a_max` = 2 m/s².
pub const LOOKAHEAD_S: f64 = 4.0;

/// The shield's push on UAV `i`. Each other UAV `j` within `radius_m`, with `w = 2 (1 - d /
/// radius_m)`, adds `w along` to `v_d` (`along = (p_i - p_j) · T / d`: the one behind slows,
/// the one ahead speeds up) and `w side n` to the heading correction, `n` the outward normal:
/// `side` is the sign of the lateral offset `(p_i - p_j) · n`, or, for UAVs nearly in line on
/// the front (lateral offset under a fifth of the distance), `+1` for the one behind (it passes
/// outside, over unburned ground) and 0 for the one ahead. Up to twice the separation push, so
/// that it outweighs a policy's own set-points when two UAVs are close.
///
/// `Firm` acts on the pair's closest approach within [`LOOKAHEAD_S`] at their present
/// velocities instead of on where they are (`d` and the offset are the predicted ones: two
/// UAVs closing fast are pushed apart before they are near), with `w = min(2, 4 (1 - d /
/// radius_m))`, sends two UAVs nearly in line that fly toward each other each to its own right,
/// and flies both gains at their maximum while any push acts.
pub fn shield_push(
    uavs: &[UavState],
    i: usize,
    tangent: (f64, f64),
    radius_m: f64,
    rule: ShieldRule,
    distance: impl Fn(usize) -> f64,
) -> ShieldPush {
    let velocities: Vec<(f64, f64)> = uavs.iter().map(velocity).collect();
    shield_push_with(uavs, &velocities, i, tangent, radius_m, rule, distance)
}

/// A UAV's velocity, m/s.
#[inline]
pub fn velocity(u: &UavState) -> (f64, f64) {
    let (s, c) = u.heading_rad.sin_cos();
    (u.speed_mps * c, u.speed_mps * s)
}

/// [`shield_push`] with every UAV's [`velocity`] given (the environment computes them once
/// per step, not once per pair).
pub fn shield_push_with(
    uavs: &[UavState],
    velocities: &[(f64, f64)],
    i: usize,
    tangent: (f64, f64),
    radius_m: f64,
    rule: ShieldRule,
    distance: impl Fn(usize) -> f64,
) -> ShieldPush {
    let mut push = ShieldPush::default();
    if radius_m <= 0.0 {
        return push;
    }
    let n = (tangent.1, -tangent.0);
    let vi = velocities[i];
    for (j, other) in uavs.iter().enumerate() {
        if j == i {
            continue;
        }
        let (mut ox, mut oy) = (uavs[i].x_m - other.x_m, uavs[i].y_m - other.y_m);
        let mut d = distance(j);
        let vj = if rule == ShieldRule::Firm { velocities[j] } else { (0.0, 0.0) };
        if rule == ShieldRule::Firm {
            let (rx, ry) = (vi.0 - vj.0, vi.1 - vj.1);
            let rr = rx * rx + ry * ry;
            // Farther apart than the radius plus the relative flight over the lookahead: the
            // closest approach cannot come inside it (the 1 µm covers rounding).
            if d > radius_m + rr.sqrt() * LOOKAHEAD_S + 1e-6 {
                continue;
            }
            let tau = if rr > 1e-12 { (-(ox * rx + oy * ry) / rr).clamp(0.0, LOOKAHEAD_S) } else { 0.0 };
            let (px, py) = (ox + rx * tau, oy + ry * tau);
            d = px.hypot(py);
            // A predicted hit head-on gives no direction: keep the present offset's.
            if d > 1e-3 {
                (ox, oy) = (px, py);
            }
        }
        if d >= radius_m {
            continue;
        }
        let len = ox.hypot(oy).max(1e-6);
        let (ux, uy) = (ox / len, oy / len);
        let d = d.max(1e-6);
        let along = ux * tangent.0 + uy * tangent.1;
        let lateral = ux * n.0 + uy * n.1;
        let head_on = rule == ShieldRule::Firm && vi.0 * vj.0 + vi.1 * vj.1 < 0.0;
        let side = if lateral.abs() > 0.2 {
            lateral.signum()
        } else if head_on {
            // Nearly in line and flying toward each other: each turns to its own right, so
            // the two go to opposite sides.
            // Right of the velocity (vx, vy) is (vy, -vx).
            (vi.1 * n.0 - vi.0 * n.1).signum()
        } else if along < 0.0 {
            1.0
        } else {
            0.0
        };
        let w = match rule {
            ShieldRule::Push => 2.0 * (1.0 - d / radius_m),
            ShieldRule::Firm => (4.0 * (1.0 - d / radius_m)).min(2.0),
        };
        push.da.0 += w * side * n.0;
        push.da.1 += w * side * n.1;
        push.dv += w * along;
        push.max_gains |= rule == ShieldRule::Firm;
    }
    push
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_close_uav_pushes_away_in_proportion_to_its_closeness() {
        let at = |x_m, y_m| UavState { x_m, y_m, heading_rad: 0.0, speed_mps: 15.0 };
        let uavs = [at(0.0, 0.0), at(10.0, 0.0), at(0.0, 100.0)];
        let dist = |j: usize| (uavs[j].x_m).hypot(uavs[j].y_m);
        // UAV 1 is 10 m ahead along the tangent (+x): w = 1 - 10/40, pushed back (-x) and
        // slowed; UAV 2 is beyond the radius.
        let (dx, dy, dv) = separation_push(&uavs, 0, (1.0, 0.0), 40.0, dist);
        assert!((dx + 0.75).abs() < 1e-12 && dy.abs() < 1e-12 && (dv + 0.75).abs() < 1e-12);
        assert_eq!(separation_push(&uavs, 0, (1.0, 0.0), 0.0, dist), (0.0, 0.0, 0.0));
    }

    #[test]
    fn the_shield_sends_an_overtaking_uav_outside_and_slows_it() {
        let at = |x_m, y_m| UavState { x_m, y_m, heading_rad: 0.0, speed_mps: 15.0 };
        // Tangent +x, so the outward normal is -y. UAV 0 is 10 m behind UAV 1, in line.
        let uavs = [at(0.0, 0.0), at(10.0, 0.0)];
        let dist = |i: usize| move |j: usize| (uavs[i].x_m - uavs[j].x_m).hypot(uavs[i].y_m - uavs[j].y_m);
        let p = shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Push, dist(0));
        assert!(p.da.0.abs() < 1e-12 && (p.da.1 + 1.5).abs() < 1e-12 && (p.dv + 1.5).abs() < 1e-12);
        assert!(!p.max_gains);
        let p = shield_push(&uavs, 1, (1.0, 0.0), 40.0, ShieldRule::Push, dist(1));
        assert!(
            p.da.0.abs() < 1e-12 && p.da.1.abs() < 1e-12 && (p.dv - 1.5).abs() < 1e-12,
            "the leader only speeds up"
        );
    }

    #[test]
    fn the_firm_shield_pushes_fully_inside_half_its_radius_and_takes_the_gains() {
        let at = |x_m, y_m| UavState { x_m, y_m, heading_rad: 0.0, speed_mps: 15.0 };
        let dist = |uavs: [UavState; 2]| move |j: usize| (uavs[0].x_m - uavs[j].x_m).abs();
        // 10 m behind in line: inside half of 40 m, full push.
        let uavs = [at(0.0, 0.0), at(10.0, 0.0)];
        let p = shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist(uavs));
        assert!((p.da.1 + 2.0).abs() < 1e-12 && (p.dv + 2.0).abs() < 1e-12 && p.max_gains);
        // 30 m behind: w = 4 (1 - 30/40) = 1.
        let uavs = [at(0.0, 0.0), at(30.0, 0.0)];
        let p = shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist(uavs));
        assert!((p.dv + 1.0).abs() < 1e-12 && p.max_gains);
        // Outside the radius nothing, gains kept.
        let uavs = [at(0.0, 0.0), at(50.0, 0.0)];
        let p = shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist(uavs));
        assert_eq!(p, ShieldPush::default());
    }

    #[test]
    fn the_firm_shield_acts_on_the_closest_approach_ahead() {
        let fly = |x_m, y_m, heading_rad, speed_mps| UavState { x_m, y_m, heading_rad, speed_mps };
        // 100 m apart, 10 m to the side, closing head-on at 30 m/s: in 10/3 s they pass 10 m
        // apart. Far outside the 40 m radius now, so the plain push does nothing.
        let uavs = [fly(0.0, 0.0, 0.0, 15.0), fly(100.0, 10.0, std::f64::consts::PI, 15.0)];
        let dist = |j: usize| (uavs[0].x_m - uavs[j].x_m).hypot(uavs[0].y_m - uavs[j].y_m);
        assert_eq!(shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Push, dist), ShieldPush::default());
        let p = shield_push(&uavs, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist);
        // Predicted offset (0, -10): full push away from the other's side (-y is outward).
        assert!(
            p.max_gains && (p.da.1 + 2.0).abs() < 1e-9 && p.da.0.abs() < 1e-9 && p.dv.abs() < 1e-9,
            "{p:?}"
        );
        // Flying apart: the closest approach is now, 100 m: nothing.
        let apart = [fly(0.0, 0.0, std::f64::consts::PI, 15.0), fly(100.0, 10.0, 0.0, 15.0)];
        let dist = |j: usize| (apart[0].x_m - apart[j].x_m).hypot(apart[0].y_m - apart[j].y_m);
        assert_eq!(shield_push(&apart, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist), ShieldPush::default());
        // Exactly head-on along the tangent: each turns to its own right, to opposite sides.
        let head_on = [fly(0.0, 0.0, 0.0, 15.0), fly(60.0, 0.0, std::f64::consts::PI, 15.0)];
        let dist = |i: usize| {
            move |j: usize| (head_on[i].x_m - head_on[j].x_m).hypot(head_on[i].y_m - head_on[j].y_m)
        };
        let (a, b) = (
            shield_push(&head_on, 0, (1.0, 0.0), 40.0, ShieldRule::Firm, dist(0)),
            shield_push(&head_on, 1, (1.0, 0.0), 40.0, ShieldRule::Firm, dist(1)),
        );
        // UAV 0 flies +x: its right is -y; UAV 1 flies -x: its right is +y.
        assert!(a.da.1 < -1.0 && b.da.1 > 1.0, "{a:?} {b:?}");
    }
}
