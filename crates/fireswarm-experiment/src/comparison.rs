//! A comparison: every method on every seed (and every config variant: a sweep), several runs
//! at a time through a caller's runner (`fireswarm compare` starts one `fireswarm run`
//! process per job), then the paper's table over seeds (SPEC §8): `results.json`,
//! `results.md` and pictures side by side, all in one folder written atomically. A killed
//! comparison keeps its finished runs and continues with `resume`.

use std::{
    path::{Path, PathBuf},
    sync::{Arc, Mutex},
};

use serde::Serialize;
use serde_json::Value;

use fireswarm_sim::stats::{mean_ci95, MeanCi};

mod suite_page;

use suite_page::suite_file;

use crate::{
    config::RunConfig,
    experiment::{evaluate_suite, EvalOptions},
    files,
    input::bad,
    progress,
    records::{round_bytes, Summary, Timing},
    rundir::Staging,
    suite::Suite,
    Method, RunRequest,
};

/// What a comparison is asked to be: what `fireswarm compare` takes from its flags.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareRequest {
    /// A scenario file, or a built-in name.
    pub scenario: String,
    /// `key=value` overrides for every run.
    pub set: Vec<String>,
    /// Methods, in table order.
    pub methods: Vec<Method>,
    /// Seeds per method.
    pub seeds: usize,
    /// The first seed; seeds are consecutive from it.
    pub first_seed: u64,
    /// Training episodes of every learning method, over `train.episodes`.
    pub episodes: Option<usize>,
    /// Runs at a time (default: one per core).
    pub jobs: Option<usize>,
    /// Config variants, `NAME:KEY=VALUE;KEY=VALUE...`.
    pub variants: Vec<String>,
    /// Output folder (default `runs/compare-SCENARIO`).
    pub out: Option<PathBuf>,
    /// Continue a killed comparison of the same folder.
    pub resume: bool,
    /// No progress bars.
    pub quiet: bool,
    /// A fire suite (a file or a name under scenarios/suites/) every run is also flown on,
    /// beside the geometric controller, tabulated in `suite-NAME.md` and `results.json`.
    pub suite: Option<String>,
}

/// One run of a comparison, for the runner.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The run: the scenario, its overrides (the comparison's, then the variant's), the
    /// method, the seed and the training episodes.
    pub run: RunRequest,
    /// The run folder to write.
    pub dir: PathBuf,
    /// Continue an interrupted run of that folder.
    pub resume: bool,
}

/// Runs one job to its folder, or says why it failed. Called from several threads at once.
pub type Runner<'a> = dyn Fn(&Job) -> Result<(), String> + Sync + 'a;

/// One run's figures.
#[derive(Debug, Clone, Serialize)]
struct SeedRow {
    variant: String,
    method: &'static str,
    seed: u64,
    spacing_cv: f64,
    /// The spacing CV of the pairs beside each other around the fire.
    spacing_cv_around: f64,
    spacing_mean_over_d_des: f64,
    spacing_mean_m: f64,
    d_des_m: f64,
    tracking_error_m: f64,
    burned_fraction: f64,
    avg_episode_reward: f64,
    /// Near misses over the evaluation episodes.
    near_misses: f64,
    /// Evaluation episodes in which a UAV left the domain.
    left_domain: f64,
    /// Smallest separation of two UAVs in any evaluation episode, metres.
    min_separation_m: f64,
    /// Training CPU seconds per environment step (`null` for the geometric controller).
    cpu_s_per_env_step: Option<f64>,
    /// Mean parameter bytes exchanged per federation round (0 without federation).
    bytes_per_round: f64,
    training_wall_s: f64,
}

/// Figures over seeds for one method.
#[derive(Debug, Clone, Serialize)]
struct MethodResult {
    variant: String,
    method: &'static str,
    seeds: usize,
    spacing_cv: MeanCi,
    spacing_cv_around: MeanCi,
    spacing_mean_over_d_des: MeanCi,
    tracking_error_m: MeanCi,
    burned_fraction: MeanCi,
    avg_episode_reward: MeanCi,
    /// Seeds with a near miss or a UAV leaving the domain in any evaluation episode.
    unsafe_seeds: usize,
    min_separation_m: f64,
    cpu_s_per_env_step: Option<MeanCi>,
    bytes_per_round: MeanCi,
}

/// A named set of overrides.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct Variant {
    name: String,
    set: Vec<String>,
}

/// Copies the folder `from` (files and folders, recursively) to `to`.
fn copy_dir(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target)?;
        }
    }
    Ok(())
}

/// `NAME:KEY=VALUE;KEY=VALUE...`; the name becomes part of folder names.
fn parse_variant(text: &str) -> anyhow::Result<Variant> {
    let (name, sets) = text
        .split_once(':')
        .ok_or_else(|| bad(format!("--variant `{text}`: expected NAME:KEY=VALUE;KEY=VALUE...")))?;
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(bad(format!("--variant `{text}`: the name must be letters, digits, `-` or `_`")));
    }
    let set = sets.split(';').map(str::trim).filter(|s| !s.is_empty()).map(String::from).collect();
    Ok(Variant { name: name.to_string(), set })
}

/// Runs the comparison and returns its folder. Everything is validated before any run starts.
pub fn compare(args: &CompareRequest, runner: &Runner) -> anyhow::Result<PathBuf> {
    let methods = args.methods.clone();
    let set = args.set.clone();
    // Everything is validated before any run starts.
    let config = RunConfig::load(&args.scenario, &set)?;
    let scenario = &config.scenario;
    if args.episodes == Some(0) {
        return Err(bad("--episodes: must be >= 1"));
    }
    if methods.is_empty() || args.seeds == 0 {
        return Err(bad("--methods and --seeds: need at least one method and one seed"));
    }
    let named = !args.variants.is_empty();
    let variants: Vec<Variant> = if named {
        args.variants.iter().map(|v| parse_variant(v)).collect::<anyhow::Result<_>>()?
    } else {
        vec![Variant { name: String::new(), set: Vec::new() }]
    };
    for (k, v) in variants.iter().enumerate() {
        if variants[..k].iter().any(|w| w.name == v.name) {
            return Err(bad(format!("--variant: the name `{}` is given twice", v.name)));
        }
        let all: Vec<String> = set.iter().chain(&v.set).cloned().collect();
        let config = RunConfig::load(&args.scenario, &all)?;
        for &m in &methods {
            config.learn(m)?;
        }
    }
    let suite = match &args.suite {
        Some(spec) => {
            let suite = Suite::find(spec)?;
            // Every fire must fly with the comparison's fleet before any run starts.
            for k in 0..suite.file.fires.len() {
                suite.scenario(k, scenario)?;
            }
            Some(suite)
        }
        None => None,
    };
    let out =
        args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(format!("compare-{}", scenario.name)));
    let seeds: Vec<u64> = (args.first_seed..args.first_seed + args.seeds as u64).collect();
    // What the runs depend on; a resumed comparison must ask for the same.
    let request = serde_json::to_string_pretty(&serde_json::json!({
        "scenario": config.resolved(),
        "set": set,
        "episodes": args.episodes,
        "methods": methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "seeds": seeds,
        "variants": if named { serde_json::to_value(&variants)? } else { Value::Null },
    }))?;
    let (mut staging, mut resumed) = Staging::begin_or_resume(&out, "compare", args.resume)?;
    // From here on the finished runs are worth keeping, whatever fails.
    staging.keep_on_failure();
    let dir = staging.path().to_path_buf();
    let finished_same =
        || std::fs::read_to_string(out.join(files::COMPARE)).ok().as_deref() == Some(request.as_str());
    if args.resume && !resumed && finished_same() {
        // A finished comparison of the same request: its runs are copied over and kept, and
        // only the tables and pictures are made again (the folder stays as it was until then).
        copy_dir(&out.join(files::RUNS), &dir.join(files::RUNS))?;
        std::fs::write(dir.join(files::COMPARE), &request)?;
        resumed = true;
    }
    if resumed {
        if std::fs::read_to_string(dir.join(files::COMPARE)).ok().as_deref() != Some(request.as_str()) {
            return Err(bad(format!(
                "--resume: {} was started with another scenario, overrides, methods or seeds (see its compare.json)",
                out.display()
            )));
        }
    } else {
        if args.resume {
            eprintln!("--resume: no interrupted comparison of {} found; starting afresh", out.display());
        }
        std::fs::write(dir.join(files::COMPARE), &request)?;
    }
    std::fs::create_dir_all(dir.join(files::RUNS))?;

    let mut jobs: Vec<(&Variant, Method, u64)> = Vec::new();
    for v in &variants {
        for &m in &methods {
            jobs.extend(seeds.iter().map(|&s| (v, m, s)));
        }
    }
    let workers = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bar = progress::bar(jobs.len() as u64, "runs", args.quiet);
    let queue = Arc::new(Mutex::new(jobs.clone().into_iter()));
    let failures = Arc::new(Mutex::new(Vec::new()));
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            let (queue, failures, bar) = (queue.clone(), failures.clone(), bar.clone());
            let (dir, set, suite) = (&dir, &set, &suite);
            scope.spawn(move || loop {
                let Some((variant, method, seed)) = queue.lock().expect("queue").next() else { break };
                let run_dir = dir.join(files::RUNS).join(run_name(variant, method, seed));
                let label = format!("{}{} seed {seed}", prefix(variant), method.name());
                // The suite's flights of a finished run (once: a resumed comparison keeps them).
                let fly_suite = |run_dir: &Path| -> Result<(), String> {
                    let Some(suite) = suite else { return Ok(()) };
                    if run_dir.join(suite_file(suite)).is_file() {
                        return Ok(());
                    }
                    evaluate_suite(run_dir, suite, &EvalOptions::default(), true)
                        .map(|_| ())
                        .map_err(|e| format!("{e:#}"))
                };
                if run_dir.join(files::SUMMARY).is_file() {
                    // Finished before an interruption (run folders appear whole).
                    if let Err(e) = fly_suite(&run_dir) {
                        failures.lock().expect("failures").push(format!("{label}: {e}"));
                    }
                    bar.inc(1);
                    continue;
                }
                let run = RunRequest {
                    set: set.iter().chain(&variant.set).cloned().collect(),
                    seed,
                    episodes: args.episodes,
                    ..RunRequest::new(&args.scenario, method)
                };
                let job = Job { run, dir: run_dir, resume: resumed };
                if let Err(e) = runner(&job).and_then(|()| fly_suite(&job.dir)) {
                    failures.lock().expect("failures").push(format!("{label}: {e}"));
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let failures = failures.lock().expect("failures");
    if !failures.is_empty() {
        anyhow::bail!("{} of {} runs failed:\n{}", failures.len(), jobs.len(), failures.join("\n"));
    }

    let rows: Vec<SeedRow> = jobs
        .iter()
        .map(|&(v, m, s)| read_row(&dir.join(files::RUNS).join(run_name(v, m, s)), &v.name, m, s))
        .collect::<Result<_, _>>()?;
    let results: Vec<MethodResult> =
        variants.iter().flat_map(|v| methods.iter().map(|&m| over_seeds(&v.name, m, &rows))).collect();
    let on_suite = match &suite {
        Some(suite) => {
            let flown: Vec<_> = jobs
                .iter()
                .map(|&(v, m, s)| (v.name.clone(), m, s, dir.join(files::RUNS).join(run_name(v, m, s))))
                .collect();
            let names: Vec<String> = variants.iter().map(|v| v.name.clone()).collect();
            Some(suite_page::write(&dir, &scenario.name, suite, &flown, &names, &methods, &seeds)?)
        }
        None => None,
    };
    let json = serde_json::json!({
        "scenario": scenario.name,
        "seeds": seeds,
        "confidence": "95 % Student-t interval of the mean over seeds",
        "methods": results,
        "runs": rows,
        "suite": on_suite,
    });
    std::fs::write(dir.join(files::RESULTS_JSON), serde_json::to_vec_pretty(&json)?)?;
    std::fs::write(
        dir.join(files::RESULTS_MD),
        markdown(&scenario.name, scenario.config.fleet.n_uavs, &results, &seeds),
    )?;
    #[cfg(feature = "pictures")]
    draw(&dir, &scenario.name, &variants, &methods, &seeds, &results)?;
    staging.commit()
}

/// The comparison's pictures: the first seed's runs side by side, the spacing CV as bars,
/// the training curves as bands over seeds.
#[cfg(feature = "pictures")]
fn draw(
    dir: &Path,
    name: &str,
    variants: &[Variant],
    methods: &[Method],
    seeds: &[u64],
    results: &[MethodResult],
) -> anyhow::Result<()> {
    use fireswarm_viz::{
        curves::{draw_bands, Columns},
        plots::{self, RunFiles},
    };
    let panels: Vec<(String, RunFiles)> = variants
        .iter()
        .flat_map(|v| methods.iter().map(move |&m| (v, m)))
        .map(|(v, m)| {
            let run = dir.join(files::RUNS).join(run_name(v, m, seeds[0]));
            (format!("{}{}", prefix(v), m.name()), files::pictures_of(&run))
        })
        .collect();
    plots::draw_comparison(dir, &panels, &format!("{}, seed {}", name, seeds[0]))?;
    let bars: Vec<(String, MeanCi)> =
        results.iter().map(|r| (label(&r.variant, r.method), r.spacing_cv)).collect();
    plots::draw_bars(
        dir,
        "spacing_cv",
        &format!("{}: spacing CV over {} seeds (95 % CI)", name, seeds.len()),
        "spacing CV",
        &bars,
    )?;
    // Training curves over seeds, for the learning methods.
    let mut groups = Vec::new();
    for v in variants {
        for &m in methods.iter().filter(|m| m.learns()) {
            let runs = seeds
                .iter()
                .map(|&s| Columns::read(&dir.join(files::RUNS).join(run_name(v, m, s)).join(files::METRICS)))
                .collect::<anyhow::Result<Vec<_>>>()?;
            groups.push((label(&v.name, m.name()), runs));
        }
    }
    draw_bands(
        dir,
        &groups,
        &format!(
            "{}: training over {} seeds (mean and 95 % CI, 10-episode moving average)",
            name,
            seeds.len()
        ),
    )?;
    Ok(())
}

/// `VARIANT/` before a method's name, or nothing without variants.
fn prefix(v: &Variant) -> String {
    if v.name.is_empty() {
        String::new()
    } else {
        format!("{}/", v.name)
    }
}

fn label(variant: &str, method: &str) -> String {
    if variant.is_empty() {
        method.to_string()
    } else {
        format!("{variant}/{method}")
    }
}

fn run_name(variant: &Variant, method: Method, seed: u64) -> String {
    run_folder_name(&variant.name, method, seed)
}

/// The folder of the run of `method` on `seed` (of variant `variant`, empty for none) in a
/// comparison's `runs/`: `weighted-seed3`, `lowlr-weighted-seed3`.
pub fn run_folder_name(variant: &str, method: Method, seed: u64) -> String {
    if variant.is_empty() {
        format!("{}-seed{seed}", method.name())
    } else {
        format!("{variant}-{}-seed{seed}", method.name())
    }
}

fn read_row(dir: &Path, variant: &str, method: Method, seed: u64) -> anyhow::Result<SeedRow> {
    let summary = Summary::read(dir)?;
    let timing = Timing::read(dir)?;
    let e = &summary.eval;
    let bytes = round_bytes(dir)?;
    let steps = timing.training_env_steps;
    Ok(SeedRow {
        variant: variant.to_string(),
        method: method.name(),
        seed,
        spacing_cv: e.spacing_cv,
        spacing_cv_around: e.spacing_cv_around,
        spacing_mean_over_d_des: e.spacing_mean_m / summary.d_des_m,
        spacing_mean_m: e.spacing_mean_m,
        d_des_m: summary.d_des_m,
        tracking_error_m: e.tracking_error_m,
        burned_fraction: e.burned_fraction,
        avg_episode_reward: e.avg_episode_reward,
        near_misses: e.near_misses as f64,
        left_domain: e.left_domain as f64,
        min_separation_m: e.min_separation_m,
        cpu_s_per_env_step: (steps > 0).then(|| timing.training_cpu_s / steps as f64),
        bytes_per_round: if bytes.is_empty() { 0.0 } else { bytes.iter().sum::<f64>() / bytes.len() as f64 },
        training_wall_s: timing.training_s,
    })
}

fn over_seeds(variant: &str, method: Method, rows: &[SeedRow]) -> MethodResult {
    let mine: Vec<&SeedRow> =
        rows.iter().filter(|r| r.method == method.name() && r.variant == variant).collect();
    let stat = |f: &dyn Fn(&SeedRow) -> f64| mean_ci95(&mine.iter().map(|r| f(r)).collect::<Vec<_>>());
    let cpu: Vec<f64> = mine.iter().filter_map(|r| r.cpu_s_per_env_step).collect();
    MethodResult {
        variant: variant.to_string(),
        method: method.name(),
        seeds: mine.len(),
        spacing_cv: stat(&|r| r.spacing_cv),
        spacing_cv_around: stat(&|r| r.spacing_cv_around),
        spacing_mean_over_d_des: stat(&|r| r.spacing_mean_over_d_des),
        tracking_error_m: stat(&|r| r.tracking_error_m),
        burned_fraction: stat(&|r| r.burned_fraction),
        avg_episode_reward: stat(&|r| r.avg_episode_reward),
        unsafe_seeds: mine.iter().filter(|r| r.near_misses > 0.0 || r.left_domain > 0.0).count(),
        min_separation_m: mine.iter().map(|r| r.min_separation_m).fold(f64::INFINITY, f64::min),
        cpu_s_per_env_step: (!cpu.is_empty()).then(|| mean_ci95(&cpu)),
        bytes_per_round: stat(&|r| r.bytes_per_round),
    }
}

/// The paper's single-run figures (SPEC §8) for a fleet of `n`, per method.
fn paper_figures(n: usize, method: &str) -> &'static str {
    match (n, method) {
        (3, "ddpg") => "spacing 75.9 / 111.0 / 96.6 m (std ≈ 14), reward −355.45",
        (3, "weighted") => "spacing 90.7 / 96.6 / 94.6 m (std ≈ 2.5), reward −122.21",
        (5, "ddpg") => "reward −871.89",
        (5, "fedavg") => "reward −520.33",
        (5, "weighted") => "spacing 212 / 220 / 237 / 202 / 221 m (d_des 243.4), reward −380.00",
        (5, "vdn") => "spacing 190 / 260 / 173.1 / 236 / 232 m, reward −571.89, 10 % CPU",
        _ => "—",
    }
}

fn markdown(scenario: &str, n: usize, results: &[MethodResult], seeds: &[u64]) -> String {
    let mut s = format!(
        "# {scenario}: methods over {} seeds ({}–{})\n\nMean ± half-width of the 95 % confidence interval over seeds \
         (Student t). The paper's figures are single runs, with a reward scale that cannot be recovered (SPEC §8): \
         compare orderings and scale-free figures.\n\n",
        seeds.len(),
        seeds[0],
        seeds[seeds.len() - 1]
    );
    s.push_str("| method | spacing CV | spacing CV around the fire | spacing / d_des | tracking error (m) | burned fraction | avg episode reward | seeds with a near miss or departure | smallest separation (m) | training CPU µs / env step | bytes / round | paper (single run) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        let cpu = r
            .cpu_s_per_env_step
            .map_or("—".to_string(), |c| format!("{:.0} ± {:.0}", c.mean * 1e6, c.half_width * 1e6));
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} / {} | {:.1} | {} | {:.0} | {} |\n",
            label(&r.variant, r.method),
            r.spacing_cv.show(3),
            r.spacing_cv_around.show(3),
            r.spacing_mean_over_d_des.show(2),
            r.tracking_error_m.show(1),
            r.burned_fraction.show(3),
            r.avg_episode_reward.show(0),
            r.unsafe_seeds,
            r.seeds,
            r.min_separation_m,
            cpu,
            r.bytes_per_round.mean,
            paper_figures(n, r.method),
        ));
    }
    s
}
