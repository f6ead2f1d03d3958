//! Last-resort collision avoidance (`env.avoid_horizon_s`): before a step, every UAV's
//! commands are flown forward on copies of the fleet for a few seconds; a pair predicted to
//! come closer than a floor gets, of a small set of evasive commands for both, the one that
//! keeps the floor with the least change to what was asked. Unlike the shield's push, which
//! predicts straight flight at present velocities, this flies the commands themselves, so a UAV
//! turning into another is seen; it changes nothing while no pair is predicted to close in.
//! Not in the paper.

use crate::uav::{wrap_angle, Command, UavConfig, UavState};

/// Heading offsets from the present heading of the evasive candidates, radians.
const TURNS: [f64; 5] = [
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_4,
    std::f64::consts::FRAC_PI_2,
];

/// Reusable buffers, so that a step allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Avoidance {
    /// Predicted positions, `uav * steps + k` after sub-step `k + 1`.
    paths: Vec<(f64, f64)>,
    /// Candidate commands and their paths for the pair being resolved.
    cands: [Vec<Command>; 2],
    cand_paths: [Vec<(f64, f64)>; 2],
    resolved: Vec<bool>,
    /// Per pair `a * n + b`: close enough now to come under the floor within the horizon
    /// whatever the commands.
    reachable: Vec<bool>,
    /// Per UAV: in a reachable pair (its path is flown).
    involved: Vec<bool>,
}

/// The prediction: `steps` sub-steps of `h_s` seconds each, and the floor, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Horizon {
    /// Sub-steps flown ahead.
    pub steps: usize,
    /// Length of one sub-step, seconds (the environment's integration step).
    pub h_s: f64,
    /// Predicted separations below this are avoided, metres.
    pub floor_m: f64,
}

impl Avoidance {
    /// Replaces the commands of UAVs predicted to come closer than `horizon.floor_m` and sets
    /// `changed[i]` for each UAV whose command was replaced. Pairs are taken worst first; each
    /// candidate pair of commands is checked against the predicted path of every other UAV
    /// close enough to matter, so a resolution does not fly into a third UAV. `limits` holds
    /// each UAV's own (a mixed fleet's airframes differ).
    pub fn apply(
        &mut self,
        uavs: &[UavState],
        commands: &mut [Command],
        limits: &[UavConfig],
        horizon: Horizon,
        changed: &mut [bool],
    ) {
        let (n, k) = (uavs.len(), horizon.steps);
        changed.iter_mut().for_each(|c| *c = false);
        if n < 2 || k == 0 {
            return;
        }
        // No UAV is faster than its v_max: farther apart than both flights over the horizon
        // plus the floor, no commands bring a pair under the floor. Most pairs of a fleet in
        // formation are, and cost nothing more.
        let reach = |a: usize, b: usize| {
            (limits[a].v_max_mps + limits[b].v_max_mps) * k as f64 * horizon.h_s + horizon.floor_m
        };
        self.reachable.clear();
        self.reachable.resize(n * n, false);
        self.involved.clear();
        self.involved.resize(n, false);
        for a in 0..n {
            for b in a + 1..n {
                let (p, q) = (&uavs[a], &uavs[b]);
                if within(p.x_m - q.x_m, p.y_m - q.y_m, reach(a, b)) {
                    self.reachable[a * n + b] = true;
                    self.involved[a] = true;
                    self.involved[b] = true;
                }
            }
        }
        if !self.involved.iter().any(|&i| i) {
            return;
        }
        self.paths.resize(n * k, (0.0, 0.0));
        for i in (0..n).filter(|&i| self.involved[i]) {
            fly(uavs[i], &commands[i], &limits[i], horizon.h_s, &mut self.paths[i * k..(i + 1) * k]);
        }
        self.resolved.clear();
        self.resolved.resize(n * n, false);
        // Each pass resolves the worst pair not yet taken: at most one pass per pair.
        for _ in 0..n * (n - 1) / 2 {
            let Some((a, b)) = self.worst_pair(n, k, horizon.floor_m) else { break };
            self.resolved[a * n + b] = true;
            let asked = (commands[a], commands[b]);
            self.resolve(a, b, uavs, commands, limits, horizon);
            changed[a] |= commands[a] != asked.0;
            changed[b] |= commands[b] != asked.1;
        }
    }

    /// The unresolved pair with the smallest predicted separation under the floor.
    fn worst_pair(&self, n: usize, k: usize, floor_m: f64) -> Option<(usize, usize)> {
        let mut worst = None;
        let mut closest = floor_m;
        for a in 0..n {
            for b in a + 1..n {
                if self.resolved[a * n + b] || !self.reachable[a * n + b] {
                    continue;
                }
                let d = min_distance_below(
                    &self.paths[a * k..(a + 1) * k],
                    &self.paths[b * k..(b + 1) * k],
                    floor_m,
                );
                if d < closest {
                    closest = d;
                    worst = Some((a, b));
                }
            }
        }
        worst
    }

    /// Chooses new commands for `a` and `b` from their candidates: of the pairs of candidates
    /// that keep the floor to each other and to every other UAV, the one nearest the asked
    /// commands; if none does, the one with the largest predicted separation.
    fn resolve(
        &mut self,
        a: usize,
        b: usize,
        uavs: &[UavState],
        commands: &mut [Command],
        limits: &[UavConfig],
        horizon: Horizon,
    ) {
        let (n, k) = (uavs.len(), horizon.steps);
        for (side, &i) in [a, b].iter().enumerate() {
            candidates(&uavs[i], &commands[i], &limits[i], &mut self.cands[side]);
            let m = self.cands[side].len();
            self.cand_paths[side].resize(m * k, (0.0, 0.0));
            for (c, cmd) in self.cands[side].iter().enumerate() {
                fly(uavs[i], cmd, &limits[i], horizon.h_s, &mut self.cand_paths[side][c * k..(c + 1) * k]);
            }
        }
        // Each candidate's clearance from the UAVs other than the pair that it can reach.
        let me = [a, b];
        let reachable = |i: usize, j: usize| self.reachable[i.min(j) * n + i.max(j)];
        let clearance = |side: usize, c: usize, paths: &[(f64, f64)], cand_paths: &[Vec<(f64, f64)>; 2]| {
            let p = &cand_paths[side][c * k..(c + 1) * k];
            (0..n)
                .filter(|&j| j != a && j != b && reachable(me[side], j))
                .map(|j| min_distance(p, &paths[j * k..(j + 1) * k]))
                .fold(f64::INFINITY, f64::min)
        };
        let clear: [Vec<f64>; 2] = [0, 1].map(|side| {
            (0..self.cands[side].len()).map(|c| clearance(side, c, &self.paths, &self.cand_paths)).collect()
        });
        let span = |i: usize| (limits[i].v_max_mps - limits[i].v_min_mps).max(1e-9);
        let change = |i: usize, asked: &Command, c: &Command| {
            wrap_angle(c.heading_rad - asked.heading_rad).abs() / std::f64::consts::PI
                + (c.speed_mps - asked.speed_mps).abs() / span(i)
        };
        // (keeps the floor, -change, separation), compared lexicographically.
        let mut best: Option<(bool, f64, f64, usize, usize)> = None;
        for (ca, cmd_a) in self.cands[0].iter().enumerate() {
            let pa = &self.cand_paths[0][ca * k..(ca + 1) * k];
            for (cb, cmd_b) in self.cands[1].iter().enumerate() {
                let pb = &self.cand_paths[1][cb * k..(cb + 1) * k];
                let sep = min_distance(pa, pb).min(clear[0][ca]).min(clear[1][cb]);
                let keeps = sep >= horizon.floor_m;
                let cost = change(a, &commands[a], cmd_a) + change(b, &commands[b], cmd_b);
                let better = match best {
                    None => true,
                    Some((bk, bc, bs, _, _)) => match (keeps, bk) {
                        (true, false) => true,
                        (false, true) => false,
                        (true, true) => cost < bc,
                        (false, false) => sep > bs,
                    },
                };
                if better {
                    best = Some((keeps, cost, sep, ca, cb));
                }
            }
        }
        let (_, _, _, ca, cb) = best.expect("the asked commands are always candidates");
        commands[a] = self.cands[0][ca];
        commands[b] = self.cands[1][cb];
        let (pa, pb) = (&self.cand_paths[0][ca * k..(ca + 1) * k], &self.cand_paths[1][cb * k..(cb + 1) * k]);
        self.paths[a * k..(a + 1) * k].copy_from_slice(pa);
        self.paths[b * k..(b + 1) * k].copy_from_slice(pb);
    }
}

/// The asked command first, then hard turns and straight flight at the slowest and fastest
/// speeds, with both gains at their maximum.
fn candidates(uav: &UavState, asked: &Command, limits: &UavConfig, out: &mut Vec<Command>) {
    out.clear();
    out.push(*asked);
    for turn in TURNS {
        for speed_mps in [limits.v_min_mps, limits.v_max_mps] {
            out.push(Command { heading_rad: uav.heading_rad + turn, speed_mps, k_phi: 1.0, k_v: 1.0 });
        }
    }
}

/// Flies a copy of `uav` under `cmd`, writing its position after every sub-step.
fn fly(mut uav: UavState, cmd: &Command, limits: &UavConfig, h_s: f64, out: &mut [(f64, f64)]) {
    let mut sc = uav.heading_rad.sin_cos();
    for p in out {
        sc = uav.advance_from(cmd, limits, h_s, sc);
        *p = (uav.x_m, uav.y_m);
    }
}

/// `hypot(dx, dy) < r`, decided on the squares where they are clearly apart (no `hypot`).
#[inline]
fn within(dx: f64, dy: f64, r: f64) -> bool {
    let (d2, r2) = (dx * dx + dy * dy, r * r);
    if d2 < r2 * (1.0 - 1e-9) {
        true
    } else if d2 > r2 * (1.0 + 1e-9) {
        false
    } else {
        dx.hypot(dy) < r
    }
}

/// [`min_distance`] where it is below `limit` (the same value, to the bit); otherwise some
/// value not below `limit`. Points clearly farther than `limit` skip the `hypot`.
fn min_distance_below(a: &[(f64, f64)], b: &[(f64, f64)], limit: f64) -> f64 {
    let cut = limit * limit * (1.0 + 1e-9);
    a.iter()
        .zip(b)
        .filter_map(|(p, q)| {
            let (dx, dy) = (p.0 - q.0, p.1 - q.1);
            (dx * dx + dy * dy <= cut).then(|| dx.hypot(dy))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The smallest distance between two paths at the same sub-steps.
fn min_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p.0 - q.0).hypot(p.1 - q.1)).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fly_at(x_m: f64, y_m: f64, heading_rad: f64) -> UavState {
        UavState { x_m, y_m, heading_rad, speed_mps: 18.0 }
    }

    fn straight(u: &UavState) -> Command {
        Command { heading_rad: u.heading_rad, speed_mps: u.speed_mps, k_phi: 1.0, k_v: 1.0 }
    }

    const HORIZON: Horizon = Horizon { steps: 8, h_s: 0.5, floor_m: 15.0 };

    /// The closest approach of the fleet flown for `steps` environment steps of two
    /// sub-steps, the avoidance applied before each (`on`) or not.
    fn closest(mut uavs: Vec<UavState>, on: bool, steps: usize) -> (f64, usize) {
        let limits = UavConfig::default();
        let mut avoid = Avoidance::default();
        let mut changed = vec![false; uavs.len()];
        let (mut closest, mut interventions) = (f64::INFINITY, 0);
        for _ in 0..steps {
            let mut cmds: Vec<Command> = uavs.iter().map(straight).collect();
            if on {
                avoid.apply(&uavs, &mut cmds, &vec![limits; uavs.len()], HORIZON, &mut changed);
                interventions += changed.iter().filter(|c| **c).count();
            }
            for _ in 0..2 {
                for (u, c) in uavs.iter_mut().zip(&cmds) {
                    u.advance(c, &limits, 0.5);
                }
                closest = closest.min((uavs[0].x_m - uavs[1].x_m).hypot(uavs[0].y_m - uavs[1].y_m));
            }
        }
        (closest, interventions)
    }

    #[test]
    fn a_head_on_pair_keeps_the_floor_and_far_pairs_are_left_alone() {
        // 180 m apart, head-on at 36 m/s closing: without avoidance they meet after 5 s.
        let pair = vec![fly_at(0.0, 0.0, 0.0), fly_at(180.0, 0.0, std::f64::consts::PI)];
        assert!(closest(pair.clone(), false, 10).0 < 1.0);
        let (d, changed) = closest(pair, true, 10);
        assert!(d >= 12.0 && changed > 0, "closest {d} m after {changed} interventions");
        // Parallel, 100 m apart: nothing is changed.
        let apart = vec![fly_at(0.0, 0.0, 0.0), fly_at(0.0, 100.0, 0.0)];
        assert_eq!(closest(apart, true, 10).1, 0);
    }

    #[test]
    fn a_uav_turning_into_another_is_seen_before_it_is_close() {
        // UAV 1, 30 m to the left, is commanded to turn hard toward UAV 0's path: straight-line
        // prediction at present velocities sees parallel flight; the commands' flight does not.
        let limits = UavConfig::default();
        let uavs = [fly_at(0.0, 0.0, 0.0), fly_at(0.0, 30.0, 0.0)];
        let mut cmds = [straight(&uavs[0]), Command { heading_rad: -1.5, ..straight(&uavs[1]) }];
        let mut paths = [[(0.0, 0.0); 8]; 2];
        for i in 0..2 {
            fly(uavs[i], &cmds[i], &limits, 0.5, &mut paths[i]);
        }
        let unavoided = min_distance(&paths[0], &paths[1]);
        assert!(unavoided < HORIZON.floor_m, "{unavoided}");
        let mut changed = [false; 2];
        Avoidance::default().apply(&uavs, &mut cmds, &[limits; 2], HORIZON, &mut changed);
        assert!(changed.iter().any(|c| *c));
        // Flown with the new commands, the pair keeps the floor over the horizon.
        for i in 0..2 {
            fly(uavs[i], &cmds[i], &limits, 0.5, &mut paths[i]);
        }
        assert!(min_distance(&paths[0], &paths[1]) >= HORIZON.floor_m);
    }

    #[test]
    fn within_decides_as_hypot_does() {
        for (dx, dy, r) in [(3.0, 4.0, 5.0), (3.0, 4.0, 5.000_000_1), (300.0, 400.0, 499.0), (1e-3, 0.0, 1.0)]
        {
            assert_eq!(within(dx, dy, r), f64::hypot(dx, dy) < r, "{dx} {dy} {r}");
        }
        let a = [(0.0, 0.0), (10.0, 0.0), (20.0, 0.0)];
        let b = [(0.0, 30.0), (13.0, 4.0), (20.0, 15.0)];
        assert_eq!(min_distance_below(&a, &b, 15.0), min_distance(&a, &b));
        assert_eq!(min_distance_below(&a, &b, 15.000_000_001), 5.0);
        assert!(min_distance_below(&a, &b, 4.0) >= 4.0);
    }
}
