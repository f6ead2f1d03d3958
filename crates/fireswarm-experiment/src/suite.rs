//! Held-out fire suites (issue 25): named, versioned sets of evaluation fires, each a whole
//! `[fire]` section and the fleet's start, under `scenarios/suites/`. `fireswarm suite` draws
//! one from a scenario's `[draw]` on a seed no run trains on; `fireswarm eval RUN --suite NAME`
//! flies a run's learners and the geometric controller on every fire of it and writes
//! `eval-NAME.json`: per fire and pooled over fires, with 95 % intervals.

use std::path::{Path, PathBuf};

use fireswarm_fire::FireHistory;
use fireswarm_sim::{
    scenario::Source,
    seeds,
    stats::{mean_ci95, MeanCi},
    FireSwarmEnv, Scenario,
};
use serde::{Deserialize, Serialize};

use crate::{
    evaluation::{evaluate, summarise, EvalSummary},
    input::bad,
    method::Method,
    policy,
};

/// Where the suites that ship with fireswarm live, in the source tree.
const BUILT_IN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/suites");

/// The fleet's start on one fire of a suite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteStart {
    /// Centre of the starting line, metres.
    pub x_m: f64,
    /// Centre of the starting line, metres.
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from +x.
    pub heading_deg: f64,
}

/// One fire of a suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFire {
    /// Its name in the results.
    pub name: String,
    /// What it is, in words (how it was made).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub about: String,
    /// A whole `[fire]` section (a drawn fire, or an arrival raster relative to the suite file).
    pub fire: toml::Table,
    /// The fleet's start.
    pub start: SuiteStart,
}

/// A suite file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The suite's name: `eval --suite NAME` writes `eval-NAME.json`.
    pub name: String,
    /// Its version: a suite whose fires change is a new version.
    pub version: u32,
    /// What it holds and how it was made.
    #[serde(default)]
    pub about: String,
    /// The fires.
    pub fires: Vec<SuiteFire>,
}

/// A suite read from its file.
#[derive(Debug, Clone)]
pub struct Suite {
    /// Its contents.
    pub file: SuiteFile,
    /// Where it was read from.
    pub path: PathBuf,
}

impl Suite {
    /// A suite file, or a suite of `scenarios/suites/` by name.
    pub fn find(spec: &str) -> anyhow::Result<Self> {
        let given = Path::new(spec);
        let path = if given.is_file() {
            given.to_path_buf()
        } else {
            let built_in = Path::new(BUILT_IN).join(format!("{spec}.toml"));
            if !built_in.is_file() {
                let names = list_built_in().join(", ");
                return Err(bad(format!("--suite {spec}: no such file or suite (suites: {names})")));
            }
            built_in
        };
        let text = std::fs::read_to_string(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        let file: SuiteFile = toml::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        if file.fires.is_empty() {
            return Err(bad(format!("{}: a suite needs at least one fire", path.display())));
        }
        Ok(Self { file, path })
    }

    /// The scenario of fire `k`: `base` (a run's resolved scenario) with its `[fire]` replaced
    /// by the suite's, its `[draw]` dropped and the fleet started where the suite says.
    pub fn scenario(&self, k: usize, base: &Scenario) -> anyhow::Result<Scenario> {
        let entry = &self.file.fires[k];
        let mut table = toml::Table::try_from(&base.config)?;
        table.remove("draw");
        table.insert("fire".into(), toml::Value::Table(entry.fire.clone()));
        let fleet = table.entry("fleet").or_insert_with(|| toml::Value::Table(Default::default()));
        if let toml::Value::Table(fleet) = fleet {
            fleet.insert("start_x_m".into(), entry.start.x_m.into());
            fleet.insert("start_y_m".into(), entry.start.y_m.into());
            fleet.insert("heading_deg".into(), entry.start.heading_deg.into());
        }
        let source = Source {
            text: String::new(),
            origin: format!("{} (fire {k}, {})", self.path.display(), entry.name),
            default_name: base.name.clone(),
            base_dir: self.path.parent().map(Path::to_path_buf).unwrap_or_else(|| ".".into()),
        };
        Ok(Scenario::from_table(table, &source)?)
    }
}

fn list_built_in() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(BUILT_IN)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.strip_suffix(".toml").map(String::from))
        .collect();
    names.sort();
    names
}

/// `count` fires drawn from `scenario`'s `[draw]` on `seed` (fire `k` from the stream
/// `fires/suite/k`, its start from `start/suite/k`): a suite no run trains on, as long as
/// `seed` is no run's seed.
pub fn draw_suite(scenario: &Scenario, seed: u64, count: usize, name: &str) -> anyhow::Result<SuiteFile> {
    let Some(draw) = &scenario.config.draw else {
        return Err(bad(format!("{}: has no [draw] to draw a suite from", scenario.origin)));
    };
    let window = scenario.window();
    let mut fires = Vec::with_capacity(count);
    for k in 0..count {
        let drawn = draw.fire(
            &scenario.config.fire,
            &scenario.fire,
            window,
            seeds::derive(seed, &format!("fires/suite/{k}")),
        );
        let history = FireHistory::compute(&drawn.model, &[window.0], &mut |_| {});
        let start = draw.start(&history, window.0, seeds::derive(seed, &format!("start/suite/{k}")));
        fires.push(SuiteFire {
            name: format!("drawn-{k}"),
            about: String::new(),
            fire: toml::Table::try_from(&drawn.config)?,
            start: SuiteStart { x_m: start.x_m, y_m: start.y_m, heading_deg: start.heading_rad.to_degrees() },
        });
    }
    Ok(SuiteFile {
        name: name.to_string(),
        version: 1,
        about: format!(
            "{count} fires drawn from {}'s [draw] on seed {seed} (streams fires/suite/k, start/suite/k)",
            scenario.name
        ),
        fires,
    })
}

/// Draws a suite as [`draw_suite`] does from scenario `spec` (a file or a built-in name) and
/// writes it to `out`, whole or not at all, headed by the command that made it.
pub fn write_drawn(spec: &str, seed: u64, count: usize, name: &str, out: &Path) -> anyhow::Result<SuiteFile> {
    if count == 0 {
        return Err(bad("--fires: must be >= 1"));
    }
    let scenario = Scenario::load(spec, &[])?;
    let suite = draw_suite(&scenario, seed, count, name)?;
    let text = format!(
        "# A held-out fire suite, written by `fireswarm suite {spec} --seed {seed} --fires {count} --name {name}`.\n{}",
        toml::to_string_pretty(&suite)?
    );
    crate::records::write_atomic(out, text.as_bytes())?;
    Ok(suite)
}

/// One fire's results: the run's policy and the geometric controller on the same episodes.
#[derive(Debug, Clone, Serialize)]
pub struct FireResult {
    /// The fire's name.
    pub name: String,
    /// The run's policy (its learners, or the geometric controller for a geometric run).
    pub policy: EvalSummary,
    /// The geometric controller.
    pub geometric: EvalSummary,
}

/// Means over the suite's fires of the per-fire means, with 95 % intervals over fires.
#[derive(Debug, Clone, Serialize)]
pub struct Pooled {
    /// Tracking error, metres: the policy's, the geometric controller's.
    pub tracking_error_m: [MeanCi; 2],
    /// Spacing CV.
    pub spacing_cv: [MeanCi; 2],
    /// Spacing CV of the pairs beside each other around the fire.
    pub spacing_cv_around: [MeanCi; 2],
    /// Burned fraction.
    pub burned_fraction: [MeanCi; 2],
    /// Mean episode reward (the paper's, per agent).
    pub avg_episode_reward: [MeanCi; 2],
    /// Fires on which the policy's mean reward is at least the geometric controller's.
    pub reward_at_least_geometric: usize,
    /// Near misses of the policy, summed over every episode.
    pub near_misses: usize,
    /// Episodes of the policy that ended with a UAV off the grid.
    pub left_domain: usize,
}

/// `eval-NAME.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteRecord {
    /// The suite's name and version.
    pub suite: String,
    /// Its version.
    pub version: u32,
    /// The run's method.
    pub method: Method,
    /// The evaluation seed (episode `k` of every fire from the stream `eval/k`).
    pub seed: u64,
    /// The learners flown (none for a geometric run).
    pub learners: Option<String>,
    /// The fleet flown (that of the run, or of `--set fleet.n_uavs`).
    pub n_uavs: usize,
    /// The file it is written to, next to the run's summary.
    pub file: String,
    /// Per fire.
    pub fires: Vec<FireResult>,
    /// Over fires.
    pub pooled: Pooled,
}

/// Flies `learner` (the geometric controller when `None`) and the geometric controller on
/// every fire of `suite`, `eval.episodes` episodes each. With `pictures`, each fire's first
/// episode of `learner` is written there (`FIRE/trajectories.csv`, `FIRE/fronts.geojson`) for
/// the suite's page.
#[allow(clippy::too_many_arguments)]
pub fn fly_suite(
    suite: &Suite,
    base: &Scenario,
    seed: u64,
    method: Method,
    learners: Option<String>,
    learner: Option<&crate::backend::Learner>,
    pictures: Option<&Path>,
    quiet: bool,
) -> anyhow::Result<SuiteRecord> {
    // Every fire's scenario is checked before any is flown.
    let scenarios =
        (0..suite.file.fires.len()).map(|k| suite.scenario(k, base)).collect::<anyhow::Result<Vec<_>>>()?;
    let n = base.config.fleet.n_uavs;
    let mut fires = Vec::with_capacity(scenarios.len());
    for (entry, scenario) in suite.file.fires.iter().zip(&scenarios) {
        // Computed once by whichever run of a comparison flies it first, or read from disk.
        let fire = crate::fire_cache::FireCache::global().history(scenario);
        let mut env = FireSwarmEnv::new(scenario, fire);
        let mut flown = policy::policy(scenario, learner);
        let mut first = Vec::new();
        let episodes = evaluate(&mut env, flown.as_mut(), scenario, seed, quiet, &mut |row| {
            if row.episode == 0 && pictures.is_some() {
                first.push(row);
            }
        })?;
        if let Some(dir) = pictures {
            let folder = dir.join(&entry.name);
            std::fs::create_dir_all(&folder)?;
            let mut writer = csv::Writer::from_path(folder.join(crate::files::TRAJECTORIES))?;
            for row in &first {
                writer.serialize(row)?;
            }
            writer.flush()?;
            std::fs::write(
                folder.join(crate::files::FRONTS),
                serde_json::to_vec(&fireswarm_fire::export::spread_fronts_geojson(env.fire(), 6))?,
            )?;
        }
        let mut geometric = policy::policy(scenario, None);
        let reference = evaluate(&mut env, geometric.as_mut(), scenario, seed, quiet, &mut |_| {})?;
        fires.push(FireResult {
            name: entry.name.clone(),
            policy: summarise(&episodes, n),
            geometric: summarise(&reference, n),
        });
    }
    let pair = |f: &dyn Fn(&EvalSummary) -> f64| {
        [
            mean_ci95(&fires.iter().map(|r| f(&r.policy)).collect::<Vec<_>>()),
            mean_ci95(&fires.iter().map(|r| f(&r.geometric)).collect::<Vec<_>>()),
        ]
    };
    let pooled = Pooled {
        tracking_error_m: pair(&|e| e.tracking_error_m),
        spacing_cv: pair(&|e| e.spacing_cv),
        spacing_cv_around: pair(&|e| e.spacing_cv_around),
        burned_fraction: pair(&|e| e.burned_fraction),
        avg_episode_reward: pair(&|e| e.avg_episode_reward),
        reward_at_least_geometric: fires
            .iter()
            .filter(|r| r.policy.avg_episode_reward >= r.geometric.avg_episode_reward)
            .count(),
        near_misses: fires.iter().map(|r| r.policy.near_misses).sum(),
        left_domain: fires.iter().map(|r| r.policy.left_domain).sum(),
    };
    Ok(SuiteRecord {
        suite: suite.file.name.clone(),
        version: suite.file.version,
        method,
        seed,
        learners,
        n_uavs: n,
        file: format!("eval-{}.json", suite.file.name),
        fires,
        pooled,
    })
}
