//! Replays of evaluation episodes from a run folder's own files (`config.toml`,
//! `summary.json`, `trajectories.csv`): one self-contained web page (`fireswarm replay`) or an
//! animated GIF (`--gif`, `fireswarm_viz::gif`). Nothing is flown again: the fire history is
//! recomputed from the resolved scenario (it is deterministic), the UAVs come from the
//! trajectories, and each step's reward is split into the terms of paper eq. 10 from the same
//! rows (their sum is the recorded reward).

use std::path::{Path, PathBuf};

use fireswarm_sim::{
    rollout::TrajectoryRow,
    roster::{in_flight, Ring},
    Scenario,
};

use fireswarm_viz::{
    animation::{self, GifOptions},
    replay::{colour_hex, Panel, Replay},
};

use crate::{
    files,
    input::bad,
    records::{write_atomic, Summary},
};

/// A run folder read for replay: its scenario, summary and one episode's rows.
pub struct RunEpisode {
    /// The folder.
    pub dir: PathBuf,
    /// The resolved scenario of `config.toml`.
    pub scenario: Scenario,
    /// `summary.json`.
    pub summary: Summary,
    /// The episode's rows, step-major, agents in order.
    pub rows: Vec<TrajectoryRow>,
    /// The episode.
    pub episode: usize,
}

impl RunEpisode {
    /// Reads episode `episode` of run folder `dir`; a folder that is not a run, a missing,
    /// malformed or truncated `trajectories.csv` or an episode the run does not have is bad
    /// input naming the file and the reason.
    pub fn read(dir: &Path, episode: usize) -> anyhow::Result<Self> {
        for f in [files::CONFIG, files::SUMMARY] {
            if !dir.join(f).is_file() {
                return Err(bad(format!("{}: not a run folder (no {f})", dir.display())));
            }
        }
        let config = dir.join(files::CONFIG);
        let scenario = crate::config::RunConfig::load(&config.display().to_string(), &[])?.scenario;
        let summary = Summary::read(dir).map_err(|e| bad(format!("{e:#}")))?;
        let Some(expected) = summary.episodes.get(episode) else {
            return Err(bad(format!(
                "--episode {episode}: {} has episodes 0 to {}",
                dir.join(files::SUMMARY).display(),
                summary.episodes.len().saturating_sub(1)
            )));
        };
        let path = dir.join(files::TRAJECTORIES);
        if !path.is_file() {
            return Err(bad(format!("{}: missing", path.display())));
        }
        let mut reader =
            csv::Reader::from_path(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        let n = summary.n_uavs;
        let mut rows = Vec::with_capacity(expected.steps * n);
        for (k, row) in reader.deserialize::<TrajectoryRow>().enumerate() {
            let row = row.map_err(|e| bad(format!("{}: row {}: {e}", path.display(), k + 2)))?;
            if row.episode == episode {
                let at = rows.len();
                if row.agent != at % n || row.step != at / n + 1 {
                    return Err(bad(format!(
                        "{}: row {}: expected step {} of UAV {}, found step {} of UAV {}",
                        path.display(),
                        k + 2,
                        at / n + 1,
                        at % n,
                        row.step,
                        row.agent
                    )));
                }
                rows.push(row);
            }
        }
        if rows.len() != expected.steps * n {
            return Err(bad(format!(
                "{}: episode {episode} has {} rows, but summary.json says {} steps of {n} UAVs \
                 (a truncated file?)",
                path.display(),
                rows.len(),
                expected.steps
            )));
        }
        Ok(Self { dir: dir.to_path_buf(), scenario, summary, rows, episode })
    }

    /// The episode as a panel, its reward split into the terms of eq. 10.
    pub fn panel(&self) -> Panel {
        let c = &self.scenario.config;
        let (n, r, v_max) = (self.summary.n_uavs, c.reward, c.uav.v_max_mps);
        let steps = self.rows.len() / n;
        let round = |v: f64, k: f64| (v * k).round() / k;
        let mut p = Panel {
            label: format!(
                "{}, seed {}, episode {}",
                self.summary.method.name(),
                self.summary.seed,
                self.episode
            ),
            n,
            t: Vec::with_capacity(steps),
            x: Vec::new(),
            y: Vec::new(),
            heading: Vec::new(),
            speed: Vec::new(),
            phi: Vec::new(),
            reward: Vec::new(),
            terms: Default::default(),
            d_des: Vec::with_capacity(steps),
            events: Vec::new(),
            next: Vec::with_capacity(steps * n),
            colours: (0..n).map(colour_hex).collect(),
        };
        let mut close = vec![false; n * n];
        // Who flies after each step (`[[roster]]`), as the environment had it.
        let mut active = Vec::new();
        let mut before = Vec::new();
        in_flight(&c.roster, n, 0.0, &mut before);
        for s in 0..steps {
            in_flight(&c.roster, n, (s + 1) as f64 * c.env.dt_s, &mut active);
            let ring = Ring::of(&active);
            for i in (0..n).filter(|&i| active[i] != before[i]) {
                let what = if active[i] { "joins" } else { "leaves" };
                p.events.push((s, format!("UAV {i} {what} the fleet ({} in flight)", ring.count)));
            }
            before.clone_from(&active);
            let step = &self.rows[s * n..(s + 1) * n];
            p.t.push(round(step[0].t_s, 100.0));
            p.d_des.push(round(step[0].d_des_m, 100.0));
            for (i, u) in step.iter().enumerate() {
                p.next.push(if active[i] { ring.next[i] as i64 } else { -1 });
                let spacing: f64 =
                    ring.neighbours(i).map(|j| (distance(u, &step[j]) - u.d_des_m).abs()).sum();
                let tracking = fireswarm_sim::uav::wrap_angle(u.heading_setpoint_rad - u.heading_rad).abs()
                    / std::f64::consts::PI
                    + (u.speed_setpoint_mps - u.speed_mps).abs() / v_max;
                let terms = if active[i] {
                    [
                        r.g1 * u.phi_m.abs(),
                        r.g2 * tracking,
                        r.g3 * spacing,
                        if u.phi_m < 0.0 { r.c_burned } else { 0.0 },
                    ]
                } else {
                    [0.0; 4]
                };
                for (dst, v) in p.terms.iter_mut().zip(terms) {
                    dst.push(round(v, 100.0));
                }
                p.x.push(round(u.x_m, 10.0));
                p.y.push(round(u.y_m, 10.0));
                p.heading.push(round(u.heading_rad, 1000.0));
                p.speed.push(round(u.speed_mps, 100.0));
                p.phi.push(round(u.phi_m, 100.0));
                p.reward.push(round(u.reward, 100.0));
                for (j, w) in step.iter().enumerate().skip(i + 1) {
                    let d = if active[i] && active[j] { distance(u, w) } else { f64::INFINITY };
                    let now = d < c.env.d_collision_m;
                    if now && !close[i * n + j] {
                        p.events.push((s, format!("near miss: UAVs {i} and {j} at {d:.1} m")));
                    }
                    close[i * n + j] = now;
                }
            }
        }
        if let Some(fireswarm_sim::Event::LeftDomain { agent }) = self.summary.episodes[self.episode].event {
            p.events.push((steps - 1, format!("UAV {agent} left the domain; the episode ends")));
        }
        p
    }
}

fn distance(a: &TrajectoryRow, b: &TrajectoryRow) -> f64 {
    (a.x_m - b.x_m).hypot(a.y_m - b.y_m)
}

/// What `fireswarm replay` (and `fireswarm.replay` in Python) writes.
#[derive(Debug, Clone, Default)]
pub struct ReplayRequest {
    /// A run folder, or a comparison folder (its runs of one seed side by side).
    pub dir: PathBuf,
    /// Evaluation episode.
    pub episode: usize,
    /// A comparison's seed (default its first).
    pub seed: Option<u64>,
    /// The page (default `DIR/replay-episodeK.html`, a comparison's
    /// `DIR/replay-seedS-episodeK.html`; none when only `gif` is given).
    pub out: Option<PathBuf>,
    /// A GIF too (a run folder only).
    pub gif: Option<(PathBuf, GifOptions)>,
}

/// The runs a request shows and the page's title and default path; bad input names the
/// folder, file and reason.
fn runs_of(r: &ReplayRequest) -> anyhow::Result<(Vec<RunEpisode>, String, PathBuf)> {
    let compare = r.dir.join(files::COMPARE);
    if !compare.is_file() {
        let run = RunEpisode::read(&r.dir, r.episode)?;
        let s = &run.summary;
        let title = format!("{} — {} (seed {}), episode {}", s.scenario, s.method.name(), s.seed, r.episode);
        let out = r.dir.join(format!("replay-episode{}.html", r.episode));
        return Ok((vec![run], title, out));
    }
    if r.gif.is_some() {
        return Err(bad("--gif: takes a run folder; for a comparison, name one of its runs/ folders"));
    }
    let text = std::fs::read_to_string(&compare).map_err(|e| bad(format!("{}: {e}", compare.display())))?;
    let request: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("{}: {e}", compare.display())))?;
    let seeds: Vec<u64> =
        request["seeds"].as_array().into_iter().flatten().filter_map(|s| s.as_u64()).collect();
    let methods: Vec<&str> =
        request["methods"].as_array().into_iter().flatten().filter_map(|m| m.as_str()).collect();
    let seed =
        r.seed.or(seeds.first().copied()).ok_or_else(|| bad(format!("{}: no seeds", compare.display())))?;
    if !seeds.contains(&seed) {
        return Err(bad(format!("--seed {seed}: {} ran seeds {seeds:?}", compare.display())));
    }
    let folder = r.dir.join(files::RUNS);
    let suffix = format!("-seed{seed}");
    let mut names: Vec<String> = std::fs::read_dir(&folder)
        .map_err(|e| bad(format!("{}: {e}", folder.display())))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(&suffix) && !n.starts_with('.'))
        .collect();
    // The comparison's method order (variants of a method side by side).
    names.sort_by_key(|n| {
        let stem = &n[..n.len() - suffix.len()];
        let method = stem.rsplit('-').next().unwrap_or(stem);
        (methods.iter().position(|m| *m == method).unwrap_or(usize::MAX), n.clone())
    });
    if names.is_empty() {
        return Err(bad(format!("{}: no finished run of seed {seed}", folder.display())));
    }
    let runs = names
        .iter()
        .map(|n| RunEpisode::read(&folder.join(n), r.episode))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let title = format!("{}: every method, seed {seed}, episode {}", runs[0].summary.scenario, r.episode);
    Ok((runs, title, r.dir.join(format!("replay-seed{seed}-episode{}.html", r.episode))))
}

/// Reads and checks everything, computes the fire once, then writes the page and/or the GIF;
/// returns each file written with its size in bytes.
pub fn write(r: &ReplayRequest, quiet: bool) -> anyhow::Result<Vec<(PathBuf, usize)>> {
    let (runs, title, default_out) = runs_of(r)?;
    if let Some((_, o)) = &r.gif {
        o.check().map_err(bad)?;
    }
    let page = match (&r.out, &r.gif) {
        (Some(o), _) => Some(o.clone()),
        (None, Some(_)) => None,
        (None, None) => Some(default_out),
    };
    for p in page.iter().chain(r.gif.as_ref().map(|g| &g.0)) {
        let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(bad(format!("{}: its folder does not exist", p.display())));
        }
    }
    // The episode's fire: the scenario's one, or that evaluation episode's drawn fire.
    let (first, episode) = (&runs[0], runs[0].episode);
    let fire = match fireswarm_sim::FirePool::new(
        &first.scenario,
        first.summary.seed,
        fireswarm_sim::fires::stream::EVAL,
        episode + 1,
    ) {
        Some(pool) => pool.fire(episode),
        None => crate::evaluation::fire_history(&first.scenario, quiet),
    };
    let panels = runs.iter().map(RunEpisode::panel).collect();
    let replay = Replay::new(title, panels, &fire, runs[0].scenario.config.env.d_collision_m);
    let mut written = Vec::new();
    if let Some(out) = page {
        let html = replay.html()?;
        write_atomic(&out, html.as_bytes())?;
        written.push((out, html.len()));
    }
    if let Some((gif, opts)) = &r.gif {
        let bytes = animation::encode(&replay.panels[0], &fire, *opts)?;
        write_atomic(gif, &bytes)?;
        written.push((gif.clone(), bytes.len()));
    }
    Ok(written)
}
