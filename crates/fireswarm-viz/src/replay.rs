//! The replay page: one or more evaluation episodes over their fire as one self-contained web
//! page, the data inline as JSON, the code in `replay.html`. The experiment crate reads the
//! episodes from a run folder into [`Panel`]s; [`crate::animation`] draws the same panel as a GIF.

use fireswarm_fire::FireHistory;
use serde::Serialize;

use crate::style::colour;

/// The page's code and layout; the data goes where `/*REPLAY_DATA*/` stands.
const TEMPLATE: &str = include_str!("replay.html");

/// One run's episode, ready to draw: per step and UAV, flat arrays of `steps * n` values
/// (step-major), rounded for size.
#[derive(Debug, Clone, Serialize)]
pub struct Panel {
    /// e.g. `weighted, seed 0, episode 0`.
    pub label: String,
    /// Fleet size.
    pub n: usize,
    /// Fire time of each step, seconds.
    pub t: Vec<f64>,
    /// Positions, metres.
    pub x: Vec<f64>,
    /// See `x`.
    pub y: Vec<f64>,
    /// Heading, radians.
    pub heading: Vec<f64>,
    /// Speed, m/s.
    pub speed: Vec<f64>,
    /// `Phi` at the UAV, metres.
    pub phi: Vec<f64>,
    /// The step's reward (paper eq. 10).
    pub reward: Vec<f64>,
    /// Its terms, each as subtracted: `g1 |Phi|`, `g2 e_i`, `g3 sum |d_ij - d_des|`, burned.
    pub terms: [Vec<f64>; 4],
    /// Desired spacing of each step, metres.
    pub d_des: Vec<f64>,
    /// Events, as `(step index, text)`: near misses as they begin, leaving the domain, UAVs
    /// joining and leaving the fleet.
    pub events: Vec<(usize, String)>,
    /// Per step and UAV (step-major, like `x`): the next UAV in the ring of those in flight,
    /// or -1 for one not in flight (not drawn).
    pub next: Vec<i64>,
    /// The UAVs' colours, CSS hex, as in the static plots.
    pub colours: Vec<String>,
}

/// Fronts at the snapshot times the episodes span: `(t_s, polylines as flat x, y lists)`.
#[derive(Debug, Clone, Serialize)]
pub struct Fronts {
    /// Snapshot times, seconds.
    pub t: Vec<f64>,
    /// Per snapshot, its polylines, each `[x0, y0, x1, y1, ...]`.
    pub lines: Vec<Vec<Vec<f64>>>,
}

/// A replay: one or more panels flown over the same fire.
#[derive(Debug, Clone, Serialize)]
pub struct Replay {
    /// Page title.
    pub title: String,
    /// `[x0, y0, x1, y1]` of the fire grid's node span, metres.
    pub domain: [f64; 4],
    /// Near-miss distance, metres.
    pub d_collision_m: f64,
    /// Panels, side by side.
    pub panels: Vec<Panel>,
    /// The fronts.
    pub fronts: Fronts,
}

/// UAV `i`'s colour as CSS hex, as in the static plots.
pub fn colour_hex(i: usize) -> String {
    let c = colour(i);
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// The fronts of `fire` at its snapshots from one before `t0` to one after `t1`.
pub fn fronts(fire: &FireHistory, t0: f64, t1: f64) -> Fronts {
    let times = fire.times_s();
    let first = times.iter().rposition(|&t| t <= t0).unwrap_or(0);
    let last = times.iter().position(|&t| t >= t1).unwrap_or(times.len() - 1);
    let mut out = Fronts { t: Vec::new(), lines: Vec::new() };
    for (k, &t) in times.iter().enumerate().take(last + 1).skip(first) {
        out.t.push(t);
        out.lines.push(
            fire.front(k)
                .into_iter()
                .map(|l| {
                    l.into_iter()
                        .flat_map(|(x, y)| [(x * 10.0).round() / 10.0, (y * 10.0).round() / 10.0])
                        .collect()
                })
                .collect(),
        );
    }
    out
}

impl Replay {
    /// The replay of `panels` (one or several episodes over the same fire); `d_collision_m` is
    /// the near-miss distance the page marks.
    pub fn new(title: String, panels: Vec<Panel>, fire: &FireHistory, d_collision_m: f64) -> Self {
        let t0 = panels.iter().filter_map(|p| p.t.first()).copied().fold(f64::INFINITY, f64::min);
        let t1 = panels.iter().filter_map(|p| p.t.last()).copied().fold(f64::NEG_INFINITY, f64::max);
        let g = fire.grid();
        Self {
            title,
            // The node span: a UAV beyond it has left the domain.
            domain: [g.x0_m, g.y0_m, g.x0_m + g.width_m(), g.y0_m + g.height_m()],
            d_collision_m,
            panels,
            fronts: fronts(fire, t0, t1),
        }
    }

    /// The self-contained page: the template with the data inline.
    pub fn html(&self) -> anyhow::Result<String> {
        // `</` cannot end the script early once escaped.
        let data = serde_json::to_string(self)?.replace("</", "<\\/");
        Ok(TEMPLATE.replacen("/*REPLAY_DATA*/", &data, 1))
    }
}
