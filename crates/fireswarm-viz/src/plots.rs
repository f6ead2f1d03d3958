//! Pictures of a run, drawn from the files in its folder (never from live state), as PNG
//! and SVG: trajectories over fire contours, speed and heading profiles (paper Fig. 8–9),
//! and normalised cumulative rewards (paper Fig. 4/6).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use fireswarm_sim::rollout::TrajectoryRow;
use fireswarm_sim::stats::MeanCi;
use plotters::{coord::Shift, prelude::*};

use crate::{
    curves::{write_learning, Columns},
    style::{axes, colour, draw_lines, extent, legend, plot_err, png_and_svg, register_fonts},
};

/// Fire fronts at some times: `(t_s, polylines)`.
pub type Fronts = Vec<(f64, Vec<Vec<(f64, f64)>>)>;

/// Reads fronts from a GeoJSON file written by `fireswarm_fire::export::fronts_geojson`.
pub fn read_fronts(path: &Path) -> anyhow::Result<Fronts> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let features = v["features"].as_array().ok_or_else(|| anyhow!("{}: no features", path.display()))?;
    let mut out = Vec::new();
    for f in features {
        let t = f["properties"]["t_s"].as_f64().unwrap_or(0.0);
        let mut lines = Vec::new();
        for line in f["geometry"]["coordinates"].as_array().into_iter().flatten() {
            let pts = line
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?)))
                .collect::<Vec<_>>();
            lines.push(pts);
        }
        out.push((t, lines));
    }
    Ok(out)
}

/// Reads `trajectories.csv`.
pub fn read_trajectories(path: &Path) -> anyhow::Result<Vec<TrajectoryRow>> {
    let mut reader = csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    reader
        .deserialize()
        .collect::<Result<Vec<TrajectoryRow>, _>>()
        .with_context(|| format!("parsing {}", path.display()))
}

/// The files of a run that its pictures are drawn from (the experiment crate names them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFiles {
    /// The fronts, GeoJSON (`fireswarm_fire::export::fronts_geojson`).
    pub fronts: PathBuf,
    /// The evaluation's trajectories (`fireswarm_sim::rollout::TrajectoryRow` rows).
    pub trajectories: PathBuf,
    /// The training log, one row per episode, if the run trained.
    pub metrics: Option<PathBuf>,
}

/// Draws every picture of a run from its files into `dir`.
pub fn draw_run(dir: &Path, run: &RunFiles, title: &str) -> anyhow::Result<()> {
    register_fonts();
    let fronts = read_fronts(&run.fronts)?;
    let rows = read_trajectories(&run.trajectories)?;
    let first: Vec<TrajectoryRow> = rows.into_iter().filter(|r| r.episode == 0).collect();
    let n = first.iter().map(|r| r.agent + 1).max().unwrap_or(0);
    png_and_svg!(dir, "trajectories", (900, 900), draw_map(&fronts, &first, n, title));
    png_and_svg!(dir, "profiles", (1000, 700), draw_profiles(&first, n, title));
    png_and_svg!(dir, "reward", (1000, 500), draw_rewards(&first, n, title));
    if let Some(metrics) = run.metrics.as_deref().filter(|m| m.exists()) {
        write_learning(dir, &Columns::read(metrics)?, title)?;
    }
    Ok(())
}

/// Draws fronts alone (for `fireswarm fire --out`).
pub fn draw_fronts(dir: &Path, fronts: &Fronts, title: &str) -> anyhow::Result<()> {
    register_fonts();
    png_and_svg!(dir, "fronts", (900, 900), draw_map(fronts, &[], 0, title));
    Ok(())
}

/// One panel per run, side by side: trajectories over the fronts
/// (`compare_trajectories`) and normalised cumulative rewards (`compare_rewards`), each from the
/// run's first evaluation episode.
pub fn draw_comparison(dir: &Path, panels: &[(String, RunFiles)], title: &str) -> anyhow::Result<()> {
    register_fonts();
    let mut runs = Vec::with_capacity(panels.len());
    for (label, run) in panels {
        let fronts = read_fronts(&run.fronts)?;
        let rows: Vec<TrajectoryRow> =
            read_trajectories(&run.trajectories)?.into_iter().filter(|r| r.episode == 0).collect();
        let n = rows.iter().map(|r| r.agent + 1).max().unwrap_or(0);
        runs.push((format!("{label} ({title})"), fronts, rows, n));
    }
    let cols = runs.len().clamp(1, 3);
    let rows = runs.len().div_ceil(cols).max(1);
    let (w, h) = (600 * cols as u32, rows as u32);
    png_and_svg!(dir, "compare_trajectories", (w, 620 * h), draw_panels(&runs, (rows, cols), true));
    png_and_svg!(dir, "compare_rewards", (w, 420 * h), draw_panels(&runs, (rows, cols), false));
    Ok(())
}

type Panel = (String, Fronts, Vec<TrajectoryRow>, usize);

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    runs: &[Panel],
    grid: (usize, usize),
    maps: bool,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let areas = root.split_evenly(grid);
    for ((title, fronts, rows, n), area) in runs.iter().zip(areas) {
        if maps {
            draw_map(area, fronts, rows, *n, title)?;
        } else {
            draw_rewards(area, rows, *n, title)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// A bar per label with its 95 % interval as an error bar (`<stem>.png`, `.svg`).
pub fn draw_bars(
    dir: &Path,
    stem: &str,
    title: &str,
    y_desc: &str,
    bars: &[(String, MeanCi)],
) -> anyhow::Result<()> {
    register_fonts();
    png_and_svg!(dir, stem, (180 * bars.len().max(3) as u32, 500), draw_bar_chart(title, y_desc, bars));
    Ok(())
}

fn draw_bar_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    y_desc: &str,
    bars: &[(String, MeanCi)],
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let top =
        bars.iter().map(|(_, m)| finite(m.mean) + finite(m.half_width)).fold(0.0, f64::max).max(1e-9) * 1.15;
    let labels: Vec<String> = bars.iter().map(|(l, _)| l.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5f64..bars.len() as f64 - 0.5, 0.0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_labels(bars.len())
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .draw()
        .map_err(plot_err)?;
    for (i, (_, m)) in bars.iter().enumerate() {
        let x = i as f64;
        let c = colour(i);
        chart
            .draw_series([Rectangle::new([(x - 0.3, 0.0), (x + 0.3, finite(m.mean))], c.mix(0.7).filled())])
            .map_err(plot_err)?;
        if m.half_width.is_finite() {
            let (lo, hi) = ((m.mean - m.half_width).max(0.0), m.mean + m.half_width);
            let whisker = BLACK.stroke_width(2);
            chart
                .draw_series([
                    PathElement::new(vec![(x, lo), (x, hi)], whisker),
                    PathElement::new(vec![(x - 0.1, lo), (x + 0.1, lo)], whisker),
                    PathElement::new(vec![(x - 0.1, hi), (x + 0.1, hi)], whisker),
                ])
                .map_err(plot_err)?;
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Square bounds around every point, with a margin.
fn bounds(fronts: &Fronts, rows: &[TrajectoryRow]) -> (f64, f64, f64, f64) {
    let pts = fronts
        .iter()
        .flat_map(|(_, ls)| ls.iter().flatten().copied())
        .chain(rows.iter().map(|r| (r.x_m, r.y_m)));
    let Some((x0, x1, y0, y1)) = extent(pts) else {
        return (0.0, 1.0, 0.0, 1.0);
    };
    let half = 0.5 * (x1 - x0).max(y1 - y0).max(1.0) * 1.08;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (cx - half, cx + half, cy - half, cy + half)
}

fn draw_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fronts: &Fronts,
    rows: &[TrajectoryRow],
    n: usize,
    title: &str,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (x0, x1, y0, y1) = bounds(fronts, rows);
    let mut chart = axes(&root, title, 22, (x0, x1, y0, y1), "x (m)", "y (m)")?;
    let k = fronts.len().max(1) as f64;
    for (m, (t, lines)) in fronts.iter().enumerate() {
        // Older fronts lighter, the latest dark red.
        // From orange (oldest) to dark red (latest).
        let s = if k > 1.0 { m as f64 / (k - 1.0) } else { 1.0 };
        let c = RGBColor((250.0 - 110.0 * s) as u8, (170.0 * (1.0 - s)) as u8, 0).stroke_width(2);
        for (l, line) in lines.iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(line.iter().copied(), c)).map_err(plot_err)?;
            if l == 0 {
                s.label(format!("front t = {t:.0} s"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            }
        }
    }
    for agent in 0..n {
        let c = colour(agent).stroke_width(2);
        let path: Vec<(f64, f64)> =
            rows.iter().filter(|r| r.agent == agent).map(|r| (r.x_m, r.y_m)).collect();
        chart
            .draw_series(LineSeries::new(path.iter().copied(), c))
            .map_err(plot_err)?
            .label(format!("UAV {agent}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
        if let Some(&end) = path.last() {
            chart.draw_series([Circle::new(end, 5, colour(agent).filled())]).map_err(plot_err)?;
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Per-agent series of `value` against fire time.
fn series(rows: &[TrajectoryRow], agent: usize, value: impl Fn(&TrajectoryRow) -> f64) -> Vec<(f64, f64)> {
    rows.iter().filter(|r| r.agent == agent).map(|r| (r.t_s, value(r))).collect()
}

fn draw_profiles<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[TrajectoryRow],
    n: usize,
    title: &str,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
    let panels = root.split_evenly((2, 1));
    let speed: Vec<_> =
        (0..n).map(|a| (format!("UAV {a}"), colour(a), series(rows, a, |r| r.speed_mps))).collect();
    draw_lines(
        &panels[0],
        "speed",
        ("fire time (s)", "speed (m/s)"),
        &speed,
        SeriesLabelPosition::UpperRight,
    )?;
    let heading: Vec<_> = (0..n)
        .map(|a| {
            // Unwrapped, so that circling the fire reads as a steady climb, not a saw-tooth.
            let mut pts = series(rows, a, |r| r.heading_rad);
            for k in 1..pts.len() {
                let d = fireswarm_sim::uav::wrap_angle(pts[k].1 - pts[k - 1].1);
                pts[k].1 = pts[k - 1].1 + d;
            }
            (format!("UAV {a}"), colour(a), pts)
        })
        .collect();
    let axes_desc = ("fire time (s)", "heading (rad, unwrapped)");
    draw_lines(&panels[1], "heading", axes_desc, &heading, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Normalised cumulative reward: each step's reward is min–max normalised over the episode
/// (all agents together, so agents stay comparable), cumulated, and divided by the number
/// of steps; a curve rises from 0 toward at most 1, faster when the rewards are better. The
/// team curve does the same with the mean reward over agents.
pub fn normalised_cumulative(rows: &[TrajectoryRow], n: usize) -> Vec<Vec<(f64, f64)>> {
    let (lo, hi) = rows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| (lo.min(r.reward), hi.max(r.reward)));
    let span = (hi - lo).max(1e-12);
    let mut per_agent: Vec<Vec<(f64, f64)>> = (0..n).map(|a| series(rows, a, |r| r.reward)).collect();
    let steps = per_agent.first().map_or(0, |s| s.len());
    let mut team: Vec<(f64, f64)> = (0..steps)
        .map(|k| (per_agent[0][k].0, per_agent.iter().map(|s| s[k].1).sum::<f64>() / n as f64))
        .collect();
    for s in per_agent.iter_mut().chain(std::iter::once(&mut team)) {
        let mut acc = 0.0;
        for p in s.iter_mut() {
            acc += (p.1 - lo) / span;
            p.1 = acc / steps.max(1) as f64;
        }
    }
    per_agent.push(team);
    per_agent
}

fn draw_rewards<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rows: &[TrajectoryRow],
    n: usize,
    title: &str,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let curves = normalised_cumulative(rows, n);
    let lines: Vec<_> = curves
        .into_iter()
        .enumerate()
        .map(|(a, pts)| {
            if a == n {
                ("team".to_string(), RGBColor(220, 20, 20), pts)
            } else {
                (format!("UAV {a}"), colour(a), pts)
            }
        })
        .collect();
    let caption = format!("{title}: normalised cumulative reward");
    let axes_desc = ("fire time (s)", "normalised cumulative reward");
    draw_lines(&root, &caption, axes_desc, &lines, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(agent: usize, step: usize, reward: f64) -> TrajectoryRow {
        TrajectoryRow {
            episode: 0,
            step,
            t_s: step as f64,
            agent,
            x_m: 0.0,
            y_m: 0.0,
            heading_rad: 0.0,
            speed_mps: 0.0,
            heading_setpoint_rad: 0.0,
            speed_setpoint_mps: 0.0,
            phi_m: 0.0,
            reward,
            d_des_m: 1.0,
        }
    }

    #[test]
    fn normalised_cumulative_reward_ends_at_the_mean_normalised_reward() {
        // Agent 0 always gets the best reward, agent 1 the worst: they end at 1 and 0.
        let rows = vec![row(0, 1, -1.0), row(1, 1, -3.0), row(0, 2, -1.0), row(1, 2, -3.0)];
        let c = normalised_cumulative(&rows, 2);
        assert_eq!(c.len(), 3);
        assert_eq!(c[0].last().unwrap().1, 1.0);
        assert_eq!(c[1].last().unwrap().1, 0.0);
        assert_eq!(c[2].last().unwrap().1, 0.5);
        assert_eq!(c[0][0].1, 0.5);
    }
}
