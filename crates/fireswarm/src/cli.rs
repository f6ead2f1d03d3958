//! Command-line arguments.

use std::path::PathBuf;

use clap::{builder::PossibleValue, Args, Parser, Subcommand, ValueEnum};
use fireswarm_experiment::Method;

/// Multi-UAV wildfire-front tracking (FL-DDPG system; see README.md and docs/).
#[derive(Debug, Parser)]
#[command(name = "fireswarm", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Fly evaluation episodes with a method and write a run folder.
    Run(RunArgs),
    /// Simulate the fire alone and print its statistics.
    Fire(FireArgs),
    /// Validate a scenario file (every command does this first).
    Check(CheckArgs),
    /// Print (or write) the reference of every scenario key: type, unit, default, range,
    /// meaning, generated from the config types.
    Keys(KeysArgs),
    /// Redraw the plots of a run folder from its files.
    Plot(PlotArgs),
    /// Re-evaluate a saved run (its scenario and the learners it evaluated); writes DIR/eval.json.
    Eval(EvalArgs),
    /// Animate an evaluation episode of a run (or of every method of a comparison, side by
    /// side) from its files: a self-contained web page, or a GIF.
    Replay(ReplayArgs),
    /// Run every method on every seed (one run per core) and tabulate them over seeds.
    Compare(CompareArgs),
    /// Draw a held-out fire suite from a scenario's `[draw]` and write it as a suite file.
    Suite(SuiteArgs),
}

/// Options shared by commands that read a scenario.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// A scenario file (TOML) or a built-in name: paper-3uav, paper-3uav-100m, paper-5uav,
    /// scale-10uav, scale-20uav, wildfires-5uav, wildfires-10uav.
    #[arg(default_value = "paper-5uav")]
    pub scenario: String,
    /// Override a scenario key, e.g. `--set fleet.n_uavs=4` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A method on the command line: [`fireswarm_experiment::Method`] with its names and
/// descriptions as possible values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodArg(pub Method);

impl std::fmt::Display for MethodArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl ValueEnum for MethodArg {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::LazyLock<Vec<MethodArg>> =
            std::sync::LazyLock::new(|| Method::ALL.map(MethodArg).to_vec());
        &ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()).help(self.0.about()))
    }
}

/// `fireswarm run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario and overrides.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Control method.
    #[arg(long, value_enum, default_value = "geometric")]
    pub method: MethodArg,
    /// Run seed: every random stream of the run derives from it.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training episodes of a learning method (overrides `train.episodes`).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Evaluation episodes (overrides `eval.episodes`).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Continue a killed training run of the same folder from its last checkpoint (the
    /// configuration must be the same).
    #[arg(long)]
    pub resume: bool,
    /// Run folder. Default: `runs/<scenario>-<method>-seed<seed>`. An existing run folder is
    /// replaced; any other existing, non-empty folder is refused.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `fireswarm compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario and overrides (passed to every run).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Methods, comma-separated (default: every method but the robust rules `median`,
    /// `trimmed_mean` and `krum`).
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = Method::COMPARED.map(MethodArg))]
    pub methods: Vec<MethodArg>,
    /// Number of seeds per method.
    #[arg(long, default_value_t = 5)]
    pub seeds: usize,
    /// First seed; seeds are consecutive from it.
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Training episodes of every learning method (overrides `train.episodes`).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Runs at a time. Default: one per core.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// A config variant, `NAME:KEY=VALUE;KEY=VALUE...` (repeatable): every method and seed runs
    /// once per variant, with the variant's overrides after `--set`, and the table has a row per
    /// variant and method. A sweep: e.g. `--variant g95:ddpg.gamma=0.95 --variant
    /// g99:ddpg.gamma=0.99`. `NAME:` alone is the scenario as it is.
    #[arg(long = "variant", value_name = "NAME:KEY=VALUE;...")]
    pub variants: Vec<String>,
    /// Output folder (results.json, results.md, plots, runs/). Default: `runs/compare-<scenario>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue a killed comparison of the same folder (same scenario, overrides, methods and
    /// seeds): finished runs are kept, unfinished ones resume from their last checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Also fly every run on this fire suite (a file, or a name under scenarios/suites/),
    /// beside the geometric controller; tabulated in OUT/suite-NAME.md.
    #[arg(long)]
    pub suite: Option<String>,
}

/// `fireswarm fire`.
#[derive(Debug, Args)]
pub struct FireArgs {
    /// Scenario and overrides (only its `[fire]` section is used).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Times to report, seconds since ignition, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "300,600,900")]
    pub times: Vec<f64>,
    /// Print JSON (one array of objects) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the fronts (GeoJSON), their statistics (JSON) and a picture (PNG, SVG) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// For a scenario with `[draw]`: show fire K of the training pool (of `--seed`).
    #[arg(long, default_value_t = 0)]
    pub drawn: usize,
    /// For a scenario with `[draw]`: the run seed whose training pool the fire is of.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// `fireswarm check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scenario and overrides.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Also refuse what `run --method METHOD` would (a `ddpg.mixer` or `federation.rule`
    /// that conflicts with the method).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
}

/// `fireswarm eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A run folder written by `fireswarm run`.
    pub dir: PathBuf,
    /// Evaluation seed. Default: the run's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Evaluation episodes (over the run's `eval.episodes`; named as `run`'s flag for the
    /// same key).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Fly the learners as training left them (checkpoints/latest.safetensors) instead of
    /// those the run kept (`train.select`).
    #[arg(long)]
    pub last: bool,
    /// Fly another fire, start or fleet: `KEY=VALUE` of `fire.*`, `draw.*`, `fleet.*`
    /// (`n_uavs` where the learners observe their ring neighbours only), `env.start_s`,
    /// `env.duration_s`, `eval.*` (repeatable; other keys are refused, naming why).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Fly the learners and the geometric controller on every fire of this suite (a file, or
    /// a name under scenarios/suites/) instead; writes DIR/eval-NAME.json.
    #[arg(long)]
    pub suite: Option<String>,
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `fireswarm suite`.
#[derive(Debug, Args)]
pub struct SuiteArgs {
    /// A scenario with `[draw]` (a file or a built-in name).
    pub scenario: String,
    /// The seed the fires are drawn on: one no run trains or tunes on.
    #[arg(long)]
    pub seed: u64,
    /// How many fires.
    #[arg(long, default_value_t = 20)]
    pub fires: usize,
    /// The suite's name (`eval --suite NAME` writes eval-NAME.json).
    #[arg(long)]
    pub name: String,
    /// The suite file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// `fireswarm replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A run folder (`fireswarm run`) or a comparison folder (`fireswarm compare`).
    pub dir: PathBuf,
    /// Evaluation episode.
    #[arg(long, default_value_t = 0)]
    pub episode: usize,
    /// For a comparison folder: the seed whose runs to show. Default: its first seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The web page to write. Default: DIR/replay-episodeK.html (a comparison's:
    /// DIR/replay-seedS-episodeK.html); not written when only --gif is given.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also (or, without --out, only) write an animated GIF here (a run folder only).
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// GIF frames per second.
    #[arg(long, default_value_t = 10)]
    pub fps: u32,
    /// GIF width, pixels (the height keeps the domain's aspect).
    #[arg(long, default_value_t = 480)]
    pub width: usize,
    /// Environment steps per GIF frame.
    #[arg(long, default_value_t = 3)]
    pub every: usize,
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `fireswarm keys`.
#[derive(Debug, Args)]
pub struct KeysArgs {
    /// Write the page here (through a temporary file and a rename) instead of printing it.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `fireswarm plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A run folder written by `fireswarm run`.
    pub dir: PathBuf,
}
