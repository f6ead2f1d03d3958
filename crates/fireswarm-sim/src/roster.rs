//! UAVs that join and leave mid-episode (`[[roster]]`): a fleet grows as a fire does, and its
//! members land to refuel or fail. Which UAVs fly at a time, and the ring they form: the index
//! order of those in flight, closed, so that a leaving UAV's two neighbours become each
//! other's and a joining one takes its place between them again.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// One UAV's time in the air, seconds after the episode starts: it flies from `join_s`
/// (waiting on its starting-line place until then; default from the start) to `leave_s`
/// (then it is gone, whatever it was doing; default to the end). UAVs that no entry names fly
/// the whole episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RosterEntry {
    /// The UAV, from 0.
    pub agent: usize,
    /// When it takes its place in the fleet, seconds after the episode starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub join_s: Option<f64>,
    /// When it leaves, seconds after the episode starts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leave_s: Option<f64>,
}

/// Checks that `agent`, named at `key` of a per-UAV table (`[[roster]]`, `[[fleet.uav]]`),
/// is a UAV of a fleet of `n` and not among the entries `before` it.
pub(crate) fn check_agent(
    key: String,
    agent: usize,
    mut before: impl Iterator<Item = usize>,
    n: usize,
) -> Result<(), ConfigError> {
    if agent >= n {
        return Err(ConfigError::key(key, format!("UAV {agent} is outside a fleet of {n}")));
    }
    if before.any(|a| a == agent) {
        return Err(ConfigError::key(key, format!("UAV {agent} is listed twice")));
    }
    Ok(())
}

/// Checks `roster` for a fleet of `n`: each UAV named once, inside the fleet, with finite,
/// non-negative times, joining before it leaves.
pub fn validate(roster: &[RosterEntry], n: usize) -> Result<(), ConfigError> {
    for (k, e) in roster.iter().enumerate() {
        let key = |field: &str| format!("roster[{k}].{field}");
        check_agent(key("agent"), e.agent, roster[..k].iter().map(|o| o.agent), n)?;
        for (field, t) in [("join_s", e.join_s), ("leave_s", e.leave_s)] {
            if let Some(t) = t.filter(|t| !(t.is_finite() && *t >= 0.0)) {
                return Err(ConfigError::key(key(field), format!("must be a finite number >= 0, got {t}")));
            }
        }
        if let (Some(j), Some(l)) = (e.join_s, e.leave_s) {
            if l <= j {
                return Err(ConfigError::key(
                    key("leave_s"),
                    format!("must come after join_s = {j}, got {l}"),
                ));
            }
        }
        if e.join_s.is_none() && e.leave_s.is_none() {
            return Err(ConfigError::key(key("agent"), "gives neither join_s nor leave_s"));
        }
    }
    Ok(())
}

/// Whether each of `n` UAVs flies at `t_s` seconds after the episode's start.
pub fn in_flight(roster: &[RosterEntry], n: usize, t_s: f64, out: &mut Vec<bool>) {
    out.clear();
    out.resize(n, true);
    for e in roster {
        out[e.agent] = e.join_s.is_none_or(|j| t_s >= j) && e.leave_s.is_none_or(|l| t_s < l);
    }
}

/// The ring of the UAVs in flight: each one's previous and next in index order, cyclic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ring {
    /// The previous UAV in flight (itself when it flies alone; for one not in flight, itself).
    pub prev: Vec<usize>,
    /// The next UAV in flight, likewise.
    pub next: Vec<usize>,
    /// UAVs in flight.
    pub count: usize,
}

impl Ring {
    /// The ring of the UAVs `active` marks, in index order (the paper's `N_i`).
    pub fn of(active: &[bool]) -> Self {
        let flying: Vec<usize> = (0..active.len()).filter(|&i| active[i]).collect();
        Self::linking(active.len(), &flying)
    }

    /// The ring of the UAVs `active` marks in the order of their bearing from `centre`,
    /// counter-clockwise (the sense of the front's tangent; ties by index): SPEC §4's
    /// `angular` rule, under which a UAV's neighbours are the two beside it around the fire
    /// whatever their indices. `position(i)` is UAV `i`'s `(x, y)`.
    pub fn around(active: &[bool], position: impl Fn(usize) -> (f64, f64), centre: (f64, f64)) -> Self {
        Self::ordered(active, |i| {
            let (x, y) = position(i);
            (y - centre.1).atan2(x - centre.0)
        })
    }

    /// The ring of the UAVs `active` marks in ascending order of `key(i)` (ties by index),
    /// closed: by bearing around the fire ([`Ring::around`]) or by share along the front
    /// (the `along` rule).
    pub fn ordered(active: &[bool], key: impl Fn(usize) -> f64) -> Self {
        let mut flying: Vec<(f64, usize)> =
            (0..active.len()).filter(|&i| active[i]).map(|i| (key(i), i)).collect();
        flying.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let order: Vec<usize> = flying.into_iter().map(|(_, i)| i).collect();
        Self::linking(active.len(), &order)
    }

    /// The ring of `n` UAVs whose `flying` ones, in this order, close a cycle.
    fn linking(n: usize, flying: &[usize]) -> Self {
        let mut ring = Self { prev: (0..n).collect(), next: (0..n).collect(), count: flying.len() };
        for (k, &i) in flying.iter().enumerate() {
            ring.prev[i] = flying[(k + flying.len() - 1) % flying.len()];
            ring.next[i] = flying[(k + 1) % flying.len()];
        }
        ring
    }

    /// The neighbours `N_i` of UAV `i` as a set without `i`: none alone, one of two, two
    /// otherwise (the reward's and the metrics' rule).
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (p, q) = (self.prev[i], self.next[i]);
        [p, q].into_iter().enumerate().filter(move |&(k, j)| j != i && !(k == 1 && j == p)).map(|(_, j)| j)
    }

    /// Whether the pair `(i, next(i))` is one of the ring's: every UAV in flight names one, but
    /// two UAVs make one pair and one UAV none.
    pub fn counts_pair(&self, i: usize) -> bool {
        let j = self.next[i];
        j != i && (self.count > 2 || j > i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leaving_uav_closes_the_ring_behind_it() {
        let roster = [
            RosterEntry { agent: 2, join_s: None, leave_s: Some(300.0) },
            RosterEntry { agent: 4, join_s: Some(100.0), leave_s: None },
        ];
        let mut active = Vec::new();
        in_flight(&roster, 5, 0.0, &mut active);
        assert_eq!(active, [true, true, true, true, false]);
        let ring = Ring::of(&active);
        assert_eq!((ring.prev[0], ring.next[3], ring.count), (3, 0, 4));
        in_flight(&roster, 5, 300.0, &mut active);
        assert_eq!(active, [true, true, false, true, true]);
        let ring = Ring::of(&active);
        assert_eq!(ring.neighbours(1).collect::<Vec<_>>(), [0, 3]);
        assert_eq!(ring.neighbours(3).collect::<Vec<_>>(), [1, 4]);
        assert_eq!((0..5).filter(|&i| active[i] && ring.counts_pair(i)).count(), 4);
        // Two UAVs: one pair, each the other's one neighbour.
        let two = Ring::of(&[true, false, true]);
        assert_eq!(two.neighbours(0).collect::<Vec<_>>(), [2]);
        assert_eq!((two.counts_pair(0), two.counts_pair(2)), (true, false));
        assert_eq!(Ring::of(&[true]).neighbours(0).count(), 0);
    }

    #[test]
    fn the_angular_ring_follows_the_bearing_around_the_centre() {
        // Four UAVs at the compass points, indices out of order; UAV 4 does not fly.
        let at = [(0.0, 10.0), (10.0, 0.0), (0.0, -10.0), (-10.0, 0.0), (5.0, 5.0)];
        let ring = Ring::around(&[true, true, true, true, false], |i| at[i], (0.0, 0.0));
        // Counter-clockwise from west (bearing -π excluded, so south first): 2, 1, 0, 3.
        assert_eq!((ring.next[2], ring.next[1], ring.next[0], ring.next[3]), (1, 0, 3, 2));
        assert_eq!((ring.prev[1], ring.count, ring.next[4]), (2, 4, 4));
        assert_eq!(ring.neighbours(0).collect::<Vec<_>>(), [1, 3]);
        // Seen from a centre east of them all, the order changes (UAVs 1 and 3 tie: by index).
        let ring = Ring::around(&[true; 4], |i| at[i], (20.0, 0.0));
        assert_eq!(ring.next, [1, 3, 0, 2]);
    }

    #[test]
    fn bad_entries_are_refused_naming_the_key() {
        let e = |agent, join_s, leave_s| RosterEntry { agent, join_s, leave_s };
        let key = |r: &[RosterEntry]| validate(r, 3).unwrap_err().key;
        assert_eq!(key(&[e(3, Some(1.0), None)]), "roster[0].agent");
        assert_eq!(key(&[e(0, Some(1.0), None), e(0, None, Some(2.0))]), "roster[1].agent");
        assert_eq!(key(&[e(1, Some(5.0), Some(5.0))]), "roster[0].leave_s");
        assert_eq!(key(&[e(1, Some(f64::NAN), None)]), "roster[0].join_s");
        assert!(validate(&[e(1, Some(5.0), Some(6.0))], 3).is_ok());
    }
}
