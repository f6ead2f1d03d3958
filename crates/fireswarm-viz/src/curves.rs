//! Training curves from `metrics.csv`: one run's diagnostics (`learning.png`) and, over seeds,
//! mean curves with 95 % bands per method (`compare` folders).

use std::{collections::BTreeMap, path::Path};

use anyhow::{anyhow, Context};
use fireswarm_sim::stats::mean_ci95;
use plotters::{coord::Shift, prelude::*};

use crate::style::{colour, draw_lines, plot_err, png_and_svg, register_fonts, Line};

/// The columns of a `metrics.csv`, by name; cells that are not numbers (`NaN`, empty) are NaN.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    names: Vec<String>,
    values: BTreeMap<String, Vec<f64>>,
    /// Names asked for that the file does not have (the pictures name the columns the
    /// experiment crate defines; [`Columns::missing`] lets a test hold them together).
    missing: std::cell::RefCell<std::collections::BTreeSet<String>>,
}

impl Columns {
    /// Reads `path`.
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let mut reader =
            csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
        let names: Vec<String> = reader.headers()?.iter().map(String::from).collect();
        if !names.iter().any(|n| n == "episode") {
            return Err(anyhow!("{}: no `episode` column", path.display()));
        }
        let mut values: BTreeMap<String, Vec<f64>> = names.iter().map(|n| (n.clone(), Vec::new())).collect();
        for record in reader.records() {
            let record = record.with_context(|| format!("reading {}", path.display()))?;
            for (name, cell) in names.iter().zip(record.iter()) {
                values.get_mut(name).expect("a header").push(cell.parse().unwrap_or(f64::NAN));
            }
        }
        Ok(Self { names, values, missing: Default::default() })
    }

    /// A column, empty if there is none.
    pub fn get(&self, name: &str) -> &[f64] {
        match self.values.get(name) {
            Some(v) => v.as_slice(),
            None => {
                self.missing.borrow_mut().insert(name.to_string());
                &[]
            }
        }
    }

    /// Every column asked for so far that the file lacks.
    pub fn missing(&self) -> Vec<String> {
        self.missing.borrow().iter().cloned().collect()
    }

    /// `(episode, value)` points of a column, non-finite values left out.
    fn points(&self, name: &str) -> Vec<(f64, f64)> {
        self.get("episode")
            .iter()
            .zip(self.get(name))
            .filter(|(_, y)| y.is_finite())
            .map(|(&x, &y)| (x, y))
            .collect()
    }

    fn line(&self, name: &str, label: &str, c: RGBColor) -> Line {
        (label.to_string(), c, self.points(name))
    }

    /// The per-UAV return columns, in order.
    fn uav_returns(&self) -> Vec<&str> {
        self.names.iter().filter(|n| n.starts_with("return_uav")).map(String::as_str).collect()
    }
}

const RED: RGBColor = RGBColor(220, 20, 20);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREY: RGBColor = RGBColor(127, 127, 127);

/// One run's training at a glance (issue 8): returns, tracking, spacing, the critic's Q
/// against the observed return, the action heads (mean of each gain, set-point and correction),
/// and near misses and departures, against the training episode.
pub fn draw_learning<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    m: &Columns,
    title: &str,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(&format!("{title}: training"), ("sans-serif", 24)).map_err(plot_err)?;
    let areas = root.split_evenly((2, 4));
    let mut returns: Vec<Line> = m
        .uav_returns()
        .iter()
        .enumerate()
        .map(|(a, name)| m.line(name, &format!("UAV {a}"), colour(a)))
        .collect();
    if let (Some(team), n) = (Some(m.get("team_return")).filter(|t| !t.is_empty()), returns.len()) {
        let pts = m.get("episode").iter().zip(team).map(|(&x, &y)| (x, y / n.max(1) as f64)).collect();
        returns.push(("mean over UAVs".into(), RED, pts));
    }
    // Legend corners: lower right for returns (they rise), upper right for the rest.
    let (ll, ur) = (true, false);
    let panels: Vec<(&str, &str, Vec<Line>, bool)> = vec![
        ("episode return", "return", returns, ll),
        (
            "tracking error (last 10 %)",
            "mean |Φ| (m)",
            vec![m.line("tracking_error_m", "tracking", BLUE)],
            ur,
        ),
        (
            "spacing (last 10 %)",
            "metres",
            vec![
                m.line("spacing_mean_m", "mean d_ij", BLUE),
                m.line("spacing_std_m", "std d_ij", ORANGE),
                m.line("d_des_m", "d_des", GREY),
            ],
            ur,
        ),
        ("spacing CV", "std / mean", vec![m.line("spacing_cv", "spacing CV", BLUE)], ur),
        (
            "critic: Q against the observed return",
            "learning units",
            vec![
                m.line("q_mean", "mean Q(s, a)", BLUE),
                m.line("observed_return", "observed discounted return", RED),
            ],
            ll,
        ),
        (
            "gains as flown (mean ± std)",
            "1/s",
            vec![
                m.line("k_phi_mean", "K_φ", BLUE),
                m.line("k_v_mean", "K_v", ORANGE),
                m.line("k_phi_std", "std K_φ", GREY),
                m.line("k_v_std", "std K_v", GREEN),
            ],
            ur,
        ),
        (
            "speed set-point and heading correction",
            "m/s | unitless",
            vec![
                m.line("v_d_mps_mean", "v_d mean (m/s)", BLUE),
                m.line("v_d_mps_std", "v_d std (m/s)", ORANGE),
                m.line("a0_mean", "a0 mean", GREEN),
                m.line("a1_mean", "a1 mean", GREY),
            ],
            ur,
        ),
        (
            "safety",
            "per episode",
            vec![
                m.line("near_misses", "near misses", RED),
                m.line("left_domain", "left the domain", BLUE),
                m.line("steps", "steps / 100", GREY),
            ]
            .into_iter()
            .map(|(l, c, p)| {
                if l.starts_with("steps") {
                    (l, c, p.into_iter().map(|(x, y)| (x, y / 100.0)).collect())
                } else {
                    (l, c, p)
                }
            })
            .collect(),
            ur,
        ),
    ];
    for (area, (caption, y, lines, lower)) in areas.iter().zip(panels) {
        let at = if lower { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight };
        draw_lines(area, caption, ("training episode", y), &lines, at)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Mean over runs and its 95 % interval at every episode that all runs reached.
fn band(runs: &[&Columns], name: &str) -> Vec<(f64, f64, f64)> {
    let len = runs.iter().map(|r| r.get(name).len()).min().unwrap_or(0);
    (0..len)
        .map(|k| {
            let v: Vec<f64> = runs.iter().map(|r| r.get(name)[k]).filter(|v| v.is_finite()).collect();
            let ci = mean_ci95(&v);
            (k as f64, ci.mean, if ci.half_width.is_finite() { ci.half_width } else { 0.0 })
        })
        .filter(|(_, m, _)| m.is_finite())
        .collect()
}

/// A centred moving average over `w` episodes (the ends use what there is).
fn smooth(points: &[(f64, f64, f64)], w: usize) -> Vec<(f64, f64, f64)> {
    let h = w / 2;
    (0..points.len())
        .map(|k| {
            let s = &points[k.saturating_sub(h)..(k + h + 1).min(points.len())];
            let n = s.len() as f64;
            (points[k].0, s.iter().map(|p| p.1).sum::<f64>() / n, s.iter().map(|p| p.2).sum::<f64>() / n)
        })
        .collect()
}

/// One run's training diagnostics ([`draw_learning`]) as `DIR/learning.{png,svg}`.
pub fn write_learning(dir: &Path, m: &Columns, title: &str) -> anyhow::Result<()> {
    register_fonts();
    png_and_svg!(dir, "learning", (2000, 820), draw_learning(m, title));
    Ok(())
}

/// Curves over seeds, one colour per label (a method, or a variant and method): mean and 95 %
/// band of tracking error, spacing CV, mean return per UAV and near misses against the training
/// episode, smoothed over 10 episodes. Writes `DIR/learning_bands.{png,svg}`.
pub fn draw_bands(dir: &Path, groups: &[(String, Vec<Columns>)], title: &str) -> anyhow::Result<()> {
    if groups.iter().all(|(_, runs)| runs.is_empty()) {
        return Ok(());
    }
    register_fonts();
    png_and_svg!(dir, "learning_bands", (1600, 900), draw_band_panels(groups, title));
    Ok(())
}

fn draw_band_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    groups: &[(String, Vec<Columns>)],
    title: &str,
) -> anyhow::Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(plot_err)?;
    let metrics = [
        ("tracking_error_m", "tracking error (m)"),
        ("spacing_cv", "spacing CV"),
        ("return_mean", "return per UAV"),
        ("near_misses", "near misses per episode"),
    ];
    for (area, (name, caption)) in root.split_evenly((2, 2)).iter().zip(metrics) {
        let mut series = Vec::new();
        for (k, (label, runs)) in groups.iter().enumerate() {
            let refs: Vec<&Columns> = runs.iter().collect();
            let pts = if name == "return_mean" {
                // Team return over the number of UAVs, per run.
                let per_run: Vec<Columns> = refs.iter().map(|r| with_return_mean(r)).collect();
                band(&per_run.iter().collect::<Vec<_>>(), name)
            } else {
                band(&refs, name)
            };
            series.push((label.clone(), colour(k + 1), smooth(&pts, 10)));
        }
        let all: Vec<(f64, f64)> =
            series.iter().flat_map(|s| s.2.iter().flat_map(|&(x, m, h)| [(x, m - h), (x, m + h)])).collect();
        let (x0, x1, y0, y1) = all.iter().fold((f64::MAX, f64::MIN, f64::MAX, f64::MIN), |a, p| {
            (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1))
        });
        if all.is_empty() {
            continue;
        }
        // A flat series (no near miss in any episode) gets an axis the labels can tell apart.
        let pad = if y1 - y0 > 1e-9 { 0.05 * (y1 - y0) } else { 0.5 * y0.abs().max(1.0) };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), (y0 - pad)..(y1 + pad))
            .map_err(plot_err)?;
        chart.configure_mesh().x_desc("training episode").draw().map_err(plot_err)?;
        for (label, c, pts) in &series {
            let upper = pts.iter().map(|&(x, m, h)| (x, m + h));
            let lower: Vec<(f64, f64)> = pts.iter().rev().map(|&(x, m, h)| (x, m - h)).collect();
            let poly: Vec<(f64, f64)> = upper.chain(lower).collect();
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled()))).map_err(plot_err)?;
            let style = c.stroke_width(2);
            chart
                .draw_series(LineSeries::new(pts.iter().map(|&(x, m, _)| (x, m)), style))
                .map_err(plot_err)?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// `columns` with a `return_mean` column: the team return over the number of UAVs.
fn with_return_mean(columns: &Columns) -> Columns {
    let n = columns.uav_returns().len().max(1) as f64;
    let mut c = columns.clone();
    let mean = c.get("team_return").iter().map(|t| t / n).collect();
    c.values.insert("return_mean".into(), mean);
    c.names.push("return_mean".into());
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_average_runs_episode_by_episode() {
        let run = |v: &[f64]| {
            let mut c = Columns::default();
            c.values.insert("x".into(), v.to_vec());
            c
        };
        let (a, b) = (run(&[1.0, 2.0, 3.0]), run(&[3.0, 4.0]));
        let band = band(&[&a, &b], "x");
        assert_eq!(band.len(), 2, "only the episodes every run reached");
        assert_eq!((band[0].1, band[1].1), (2.0, 3.0));
        assert!(band[0].2 > 0.0);
        let s = smooth(&[(0.0, 0.0, 0.0), (1.0, 3.0, 0.0), (2.0, 6.0, 0.0)], 3);
        assert_eq!(s.iter().map(|p| p.1).collect::<Vec<_>>(), vec![1.5, 3.0, 4.5]);
    }
}
