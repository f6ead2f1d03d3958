//! A comparison's page on a held-out fire suite (`compare --suite NAME`): every run's
//! `eval-NAME.json` read back, pooled over fires per run, then over seeds per method, and per
//! fire over seeds; `suite-NAME.md` and the `suite` object of `results.json`.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

use fireswarm_sim::stats::{mean_ci95, MeanCi};

use super::label;
use crate::{input::bad, suite::Suite, Method};

/// `eval-NAME.json`, the file a run's flights on `suite` are written to.
pub(super) fn suite_file(suite: &Suite) -> String {
    format!("eval-{}.json", suite.file.name)
}

/// One fire of one run: the run's learners and the geometric controller on the same episodes.
#[derive(Debug, Clone, Copy)]
struct FireRow {
    tracking_error_m: f64,
    spacing_cv: f64,
    burned_fraction: f64,
    reward_at_least_geometric: bool,
    geometric_tracking_error_m: f64,
    geometric_spacing_cv: f64,
    geometric_burned_fraction: f64,
}

/// One run's means over a suite's fires, and the geometric controller's on the same episodes.
#[derive(Debug, Clone, Serialize)]
struct SuiteRow {
    variant: String,
    method: &'static str,
    seed: u64,
    tracking_error_m: f64,
    worst_tracking_error_m: f64,
    spacing_cv: f64,
    burned_fraction: f64,
    avg_episode_reward: f64,
    /// Fraction of the fires on which the run's reward is at least the geometric controller's.
    reward_at_least_geometric: f64,
    near_misses: f64,
    left_domain: f64,
    geometric_tracking_error_m: f64,
    geometric_spacing_cv: f64,
    geometric_burned_fraction: f64,
    geometric_avg_episode_reward: f64,
    /// Per fire, in the suite's order (in the run's `eval-NAME.json`; not repeated here).
    #[serde(skip)]
    fires: Vec<FireRow>,
}

fn read_suite_row(path: &Path, variant: &str, method: Method, seed: u64) -> anyhow::Result<SuiteRow> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let fires = v["fires"]
        .as_array()
        .filter(|f| !f.is_empty())
        .ok_or_else(|| bad(format!("{}: no fires", path.display())))?;
    let get = |f: &Value, who: &str, key: &str| f[who][key].as_f64().unwrap_or(f64::NAN);
    let per_fire: Vec<FireRow> = fires
        .iter()
        .map(|f| FireRow {
            tracking_error_m: get(f, "policy", "tracking_error_m"),
            spacing_cv: get(f, "policy", "spacing_cv"),
            burned_fraction: get(f, "policy", "burned_fraction"),
            reward_at_least_geometric: get(f, "policy", "avg_episode_reward")
                >= get(f, "geometric", "avg_episode_reward"),
            geometric_tracking_error_m: get(f, "geometric", "tracking_error_m"),
            geometric_spacing_cv: get(f, "geometric", "spacing_cv"),
            geometric_burned_fraction: get(f, "geometric", "burned_fraction"),
        })
        .collect();
    let mean =
        |who: &str, key: &str| fires.iter().map(|f| get(f, who, key)).sum::<f64>() / fires.len() as f64;
    let wins = per_fire.iter().filter(|f| f.reward_at_least_geometric).count();
    Ok(SuiteRow {
        variant: variant.to_string(),
        method: method.name(),
        seed,
        tracking_error_m: mean("policy", "tracking_error_m"),
        worst_tracking_error_m: per_fire.iter().map(|f| f.tracking_error_m).fold(f64::MIN, f64::max),
        spacing_cv: mean("policy", "spacing_cv"),
        burned_fraction: mean("policy", "burned_fraction"),
        avg_episode_reward: mean("policy", "avg_episode_reward"),
        reward_at_least_geometric: wins as f64 / fires.len() as f64,
        near_misses: fires.iter().map(|f| get(f, "policy", "near_misses")).sum(),
        left_domain: fires.iter().map(|f| get(f, "policy", "left_domain")).sum(),
        geometric_tracking_error_m: mean("geometric", "tracking_error_m"),
        geometric_spacing_cv: mean("geometric", "spacing_cv"),
        geometric_burned_fraction: mean("geometric", "burned_fraction"),
        geometric_avg_episode_reward: mean("geometric", "avg_episode_reward"),
        fires: per_fire,
    })
}

/// A method's suite figures over seeds.
#[derive(Debug, Clone, Serialize)]
struct SuiteResult {
    variant: String,
    method: &'static str,
    seeds: usize,
    tracking_error_m: MeanCi,
    worst_tracking_error_m: f64,
    spacing_cv: MeanCi,
    burned_fraction: MeanCi,
    avg_episode_reward: MeanCi,
    reward_at_least_geometric: MeanCi,
    /// Seeds with a near miss or a departure on any fire.
    unsafe_seeds: usize,
    geometric_tracking_error_m: MeanCi,
    geometric_spacing_cv: MeanCi,
    geometric_burned_fraction: MeanCi,
    geometric_avg_episode_reward: MeanCi,
}

fn suite_over_seeds(variant: &str, method: Method, rows: &[SuiteRow]) -> SuiteResult {
    let mine: Vec<&SuiteRow> =
        rows.iter().filter(|r| r.method == method.name() && r.variant == variant).collect();
    let stat = |f: &dyn Fn(&SuiteRow) -> f64| mean_ci95(&mine.iter().map(|r| f(r)).collect::<Vec<_>>());
    SuiteResult {
        variant: variant.to_string(),
        method: method.name(),
        seeds: mine.len(),
        tracking_error_m: stat(&|r| r.tracking_error_m),
        worst_tracking_error_m: mine.iter().map(|r| r.worst_tracking_error_m).fold(f64::MIN, f64::max),
        spacing_cv: stat(&|r| r.spacing_cv),
        burned_fraction: stat(&|r| r.burned_fraction),
        avg_episode_reward: stat(&|r| r.avg_episode_reward),
        reward_at_least_geometric: stat(&|r| r.reward_at_least_geometric),
        unsafe_seeds: mine.iter().filter(|r| r.near_misses > 0.0 || r.left_domain > 0.0).count(),
        geometric_tracking_error_m: stat(&|r| r.geometric_tracking_error_m),
        geometric_spacing_cv: stat(&|r| r.geometric_spacing_cv),
        geometric_burned_fraction: stat(&|r| r.geometric_burned_fraction),
        geometric_avg_episode_reward: stat(&|r| r.geometric_avg_episode_reward),
    }
}

/// Reads every run's flights on `suite`, writes `suite-NAME.md` into `dir` and returns the
/// `suite` object of `results.json`. `runs` holds (variant, method, seed, run folder).
pub(super) fn write(
    dir: &Path,
    scenario: &str,
    suite: &Suite,
    runs: &[(String, Method, u64, PathBuf)],
    variants: &[String],
    methods: &[Method],
    seeds: &[u64],
) -> anyhow::Result<Value> {
    let per_run: Vec<SuiteRow> = runs
        .iter()
        .map(|(v, m, s, run)| read_suite_row(&run.join(suite_file(suite)), v, *m, *s))
        .collect::<Result<_, _>>()?;
    if let Some(r) = per_run.iter().find(|r| r.fires.len() != suite.file.fires.len()) {
        anyhow::bail!(
            "{} seed {}: {} fires flown where the suite {} has {}",
            r.method,
            r.seed,
            r.fires.len(),
            suite.file.name,
            suite.file.fires.len()
        );
    }
    let table: Vec<SuiteResult> =
        variants.iter().flat_map(|v| methods.iter().map(|&m| suite_over_seeds(v, m, &per_run))).collect();
    let mut page = suite_markdown(scenario, suite, &table, seeds);
    page.push_str(&per_fire_markdown(suite, &per_run, variants, methods));
    std::fs::write(dir.join(format!("suite-{}.md", suite.file.name)), page)?;
    Ok(serde_json::json!({
        "suite": suite.file.name,
        "version": suite.file.version,
        "fires": suite.file.fires.len(),
        "methods": table,
        "runs": per_run,
    }))
}

fn suite_markdown(scenario: &str, suite: &Suite, results: &[SuiteResult], seeds: &[u64]) -> String {
    let mut s = format!(
        "# {scenario} on the suite {} v{} ({} fires): methods over {} seeds ({}–{})\n\n\
         Each run's learners flown on every fire of the suite; per run the mean over fires, then the \
         mean ± half-width of the 95 % interval over seeds. The geometric controller flew the same \
         episodes beside every run; \"reward ≥ geometric\" is the fraction of fires on which the run's \
         mean paper reward is at least its.\n\n",
        suite.file.name,
        suite.file.version,
        suite.file.fires.len(),
        seeds.len(),
        seeds[0],
        seeds[seeds.len() - 1]
    );
    s.push_str("| method | tracking error (m) | worst fire's (m) | spacing CV | burned fraction | avg episode reward | reward ≥ geometric | seeds with a near miss or departure | geometric: tracking, CV, burned, reward |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        s.push_str(&format!(
            "| {} | {} | {:.1} | {} | {} | {} | {} | {} / {} | {}, {}, {}, {} |\n",
            label(&r.variant, r.method),
            r.tracking_error_m.show(1),
            r.worst_tracking_error_m,
            r.spacing_cv.show(3),
            r.burned_fraction.show(3),
            r.avg_episode_reward.show(0),
            r.reward_at_least_geometric.show(2),
            r.unsafe_seeds,
            r.seeds,
            r.geometric_tracking_error_m.show(1),
            r.geometric_spacing_cv.show(3),
            r.geometric_burned_fraction.show(3),
            r.geometric_avg_episode_reward.show(0),
        ));
    }
    s
}

/// Per fire, every method's mean over seeds beside the geometric controller's: one table per
/// figure, and the seeds on which each method's reward was at least the geometric one's.
fn per_fire_markdown(suite: &Suite, runs: &[SuiteRow], variants: &[String], methods: &[Method]) -> String {
    let columns: Vec<(String, Vec<&SuiteRow>)> = variants
        .iter()
        .flat_map(|v| {
            methods.iter().map(move |m| {
                let mine = runs.iter().filter(|r| r.variant == *v && r.method == m.name()).collect();
                (label(v, m.name()), mine)
            })
        })
        .collect();
    let header = |last: &str| {
        let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
        let mut h = format!("| fire | {} |", names.join(" | "));
        if !last.is_empty() {
            h.push_str(&format!(" {last} |"));
        }
        let n = columns.len() + 1 + usize::from(!last.is_empty());
        format!("{h}\n|{}\n", "---|".repeat(n))
    };
    let mean = |rows: &[&SuiteRow], k: usize, f: &dyn Fn(&FireRow) -> f64| {
        rows.iter().map(|r| f(&r.fires[k])).sum::<f64>() / rows.len().max(1) as f64
    };
    let mut s = String::from(
        "\n## Per fire\n\nEach cell is the mean over seeds of the runs' means over their episodes on that fire; \
         \"geometric beside\" is the geometric controller flown beside every run (the same episodes in \
         each; for a comparison's own geometric runs the two columns agree).\n",
    );
    // (title, digits, the run's figure, the geometric controller's)
    type Of = fn(&FireRow) -> f64;
    let figures: [(&str, usize, Of, Of); 3] = [
        ("Tracking error (m)", 1, |f| f.tracking_error_m, |f| f.geometric_tracking_error_m),
        ("Spacing CV", 3, |f| f.spacing_cv, |f| f.geometric_spacing_cv),
        ("Burned fraction", 3, |f| f.burned_fraction, |f| f.geometric_burned_fraction),
    ];
    for (title, digits, mine, geometric) in figures {
        s.push_str(&format!("\n### {title}\n\n{}", header("geometric beside")));
        for (k, fire) in suite.file.fires.iter().enumerate() {
            let cells: Vec<String> =
                columns.iter().map(|(_, rows)| format!("{:.*}", digits, mean(rows, k, &mine))).collect();
            let all: Vec<&SuiteRow> = runs.iter().collect();
            s.push_str(&format!(
                "| {} | {} | {:.*} |\n",
                fire.name,
                cells.join(" | "),
                digits,
                mean(&all, k, &geometric)
            ));
        }
    }
    s.push_str(&format!(
        "\n### Seeds with a paper reward at least the geometric controller's\n\n{}",
        header("")
    ));
    for (k, fire) in suite.file.fires.iter().enumerate() {
        let cells: Vec<String> = columns
            .iter()
            .map(|(_, rows)| {
                format!(
                    "{} / {}",
                    rows.iter().filter(|r| r.fires[k].reward_at_least_geometric).count(),
                    rows.len()
                )
            })
            .collect();
        s.push_str(&format!("| {} | {} |\n", fire.name, cells.join(" | ")));
    }
    s
}
