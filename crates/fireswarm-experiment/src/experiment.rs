//! One run, from its request to its folder: the scenario with its overrides, the method's
//! learner sections checked and resolved, training, evaluation, and every file of the run
//! folder written atomically (docs/getting-started.md, "The run folder"). `fireswarm run` is a thin front end.

use std::{
    path::{Path, PathBuf},
    time::Instant,
};

use fireswarm_fire::export::spread_fronts_geojson;
use fireswarm_learn::{
    checkpoint, faults::Deviation, DdpgConfig, DdpgLearner, NamedTensor, OnTerminal, Sharing,
};
use fireswarm_sim::{
    fires::PoolCost,
    scenario::{CollisionRule, DesiredSpacing, NeighbourObs, NeighbourRule, ShieldRule, Source, SpacingRule},
    FireSwarmEnv, Scenario,
};

use crate::{
    assign,
    backend::{self, Learner},
    config::{LearnConfig, RunConfig},
    evaluation::{evaluate, summarise, RunFires},
    files,
    input::bad,
    policy, progress,
    records::{write_atomic, EvalRecord, Summary, Timing},
    rundir::Staging,
    suite::{Suite, SuiteRecord},
    train, Method,
};

/// What a run is asked to be: what `fireswarm run` takes from its flags.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    /// A scenario file, or a built-in name.
    pub scenario: String,
    /// `key=value` overrides, applied in order (the same as `--set`).
    pub set: Vec<String>,
    /// How the fleet is flown.
    pub method: Method,
    /// The seed every random stream derives from.
    pub seed: u64,
    /// Training episodes, over `train.episodes`.
    pub episodes: Option<usize>,
    /// Evaluation episodes, over `eval.episodes`.
    pub eval_episodes: Option<usize>,
    /// Learners trained apart (one UAV per process or node): `train.select` defaults to
    /// `last` ([`RunConfig::trained_apart`]).
    pub apart: bool,
}

impl RunRequest {
    /// `method` on `scenario` with seed 0 and nothing overridden.
    pub fn new(scenario: impl Into<String>, method: Method) -> Self {
        Self {
            scenario: scenario.into(),
            set: Vec::new(),
            method,
            seed: 0,
            episodes: None,
            eval_episodes: None,
            apart: false,
        }
    }
}

/// A run checked and resolved, ready to fly: nothing is computed or written yet.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The scenario as `config.toml` will hold it: the method's learner sections with every
    /// default written in (none for the geometric controller).
    pub scenario: Scenario,
    /// How the fleet is flown.
    pub method: Method,
    /// The run's seed.
    pub seed: u64,
    /// The learner settings (`None` for the geometric controller).
    pub learn: Option<LearnConfig>,
    /// What the scenario sets that this method has no use for (`federation.faulty` without a
    /// server), named in `summary.json`'s departures so that a comparison's table says so.
    pub unused: Vec<String>,
}

/// What [`Experiment::run`] leaves: the folder and its summary.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The run folder.
    pub dir: PathBuf,
    /// Its `summary.json`.
    pub summary: Summary,
}

impl Experiment {
    /// Loads and checks everything a run needs (bad input names the file or flag, the key
    /// and the reason). Every learner section is checked whatever the method, so that
    /// `fireswarm check` and `fireswarm run` refuse the same files.
    pub fn load(request: &RunRequest) -> anyhow::Result<Self> {
        let mut config = RunConfig::load(&request.scenario, &request.set)?;
        // The flags set typed fields, checked as the flags they are.
        if let Some(k) = request.eval_episodes {
            if k == 0 {
                return Err(bad("--eval-episodes: must be >= 1"));
            }
            config.scenario.config.eval.episodes = k;
        }
        if let Some(k) = request.episodes {
            if k == 0 {
                return Err(bad("--episodes: must be >= 1"));
            }
            config.train.episodes = k;
        }
        if request.apart {
            config.trained_apart()?;
        }
        let learn = config.learn(request.method)?;
        if learn.is_some() && !config.scenario.config.roster.is_empty() {
            return Err(crate::input::invalid(fireswarm_sim::ConfigError::new(
                &config.scenario.origin,
                "roster",
                "UAVs that join or leave while learners train would fill the replay with the \
                 steps of UAVs not in flight: train on the whole fleet, then fly the roster with \
                 `fireswarm eval RUN --set 'roster=[...]'`",
            )));
        }
        let n = config.scenario.config.fleet.n_uavs;
        if let Some([_, high]) = learn.as_ref().and_then(|l| l.train.fleet_sizes).filter(|s| s[1] > n) {
            return Err(crate::input::invalid(fireswarm_sim::ConfigError::new(
                &config.scenario.origin,
                "train.fleet_sizes",
                format!("its high end {high} is more than the fleet flies (fleet.n_uavs = {n}), the most a training episode can fly"),
            )));
        }
        let mut unused = Vec::new();
        if !config.federation.faulty.is_empty() && learn.as_ref().is_none_or(|l| l.federation.is_none()) {
            unused.push(format!(
                "federation.faulty ignored: {} has no federation server to upload to",
                request.method.name()
            ));
        }
        Ok(Self { scenario: config.scenario, method: request.method, seed: request.seed, learn, unused })
    }

    /// `config.toml` of this run: the format, the scenario and the method's learner sections.
    pub fn config_toml(&self) -> String {
        RunConfig::to_toml(&self.scenario, self.learn.as_ref())
    }

    /// `runs/SCENARIO-METHOD-seedS`.
    pub fn default_dir(&self) -> PathBuf {
        PathBuf::from("runs").join(format!("{}-{}-seed{}", self.scenario.name, self.method.name(), self.seed))
    }

    /// Trains (for a learning method), evaluates and writes the run folder `out`, replacing
    /// a folder fireswarm wrote there before. With `resume`, an interrupted run of the same
    /// configuration continues from its last checkpoint.
    pub fn run(&self, out: &Path, resume: bool, quiet: bool) -> anyhow::Result<RunOutcome> {
        let scenario = &self.scenario;
        let learns = self.learn.is_some();
        let (mut staging, resumed) = Staging::begin_or_resume(out, "run", resume && learns)?;
        if learns && resumed {
            // Whatever goes wrong from here, the interrupted run's checkpoints stay.
            staging.keep_on_failure();
        }
        let dir = staging.path().to_path_buf();
        let resolved = self.config_toml();
        let mut resume_from = None;
        // A run killed before its config.toml was in place left nothing to continue.
        let resumed = resumed && dir.join(files::CONFIG).is_file();
        if resumed {
            self.check_same_run(&dir)?;
            // The folder's config.toml in this build's format (it may be older; it means the same).
            write_atomic(&dir.join(files::CONFIG), resolved.as_bytes())?;
            let ckpt = dir.join(files::CHECKPOINT);
            if ckpt.is_file() {
                resume_from = Some(checkpoint::load(&ckpt)?);
            }
        } else {
            if resume && learns {
                eprintln!("--resume: no interrupted run of {} found; starting afresh", out.display());
            }
            // Written whole or not at all (a run killed here must not leave half a config).
            write_atomic(&dir.join(files::CONFIG), resolved.as_bytes())?;
        }
        if learns {
            staging.keep_on_failure();
        }

        let started = Instant::now();
        let fires = RunFires::new(scenario, self.seed, quiet);
        let fire_s = started.elapsed().as_secs_f64();

        let train_started = Instant::now();
        let train_cpu = cpu_time::ProcessTime::now();
        let mut training_env_steps = 0;
        let mut pool = PoolCost::default();
        let learner = match &self.learn {
            Some(cfg) => {
                let (learner, steps) = self.train(cfg, &fires, &dir, resume_from, quiet)?;
                training_env_steps = steps;
                pool = fires.training_cost();
                Some(learner)
            }
            None => None,
        };
        let training = Timing {
            fire_history_s: fire_s,
            training_s: train_started.elapsed().as_secs_f64(),
            training_cpu_s: train_cpu.elapsed().as_secs_f64(),
            training_env_steps,
            training_fires: pool.fires,
            training_fires_s: pool.seconds,
            ..Timing::default()
        };
        self.evaluate_into(staging, &fires, learner.as_ref(), training, quiet)
    }

    /// Evaluates `learner` — trained elsewhere, e.g. one UAV per process and assembled here —
    /// and writes the run folder `out` as [`Experiment::run`] does after training: the same
    /// `summary.json` for the same learners. Its checkpoint holds the learners' state alone.
    pub fn run_trained(&self, learner: &Learner, out: &Path, quiet: bool) -> anyhow::Result<RunOutcome> {
        let Some(cfg) = &self.learn else {
            return Err(bad(format!("run_trained: `{}` has no learners", self.method.name())));
        };
        crate::train::check_apart(cfg)?;
        let staging = Staging::begin(out, "run")?;
        let dir = staging.path().to_path_buf();
        write_atomic(&dir.join(files::CONFIG), self.config_toml().as_bytes())?;
        std::fs::create_dir_all(dir.join(files::CHECKPOINT).parent().expect("a folder"))?;
        checkpoint::save(&dir.join(files::CHECKPOINT), &learner.state()?)?;
        let started = Instant::now();
        let fires = RunFires::new(&self.scenario, self.seed, quiet);
        let training = Timing { fire_history_s: started.elapsed().as_secs_f64(), ..Timing::default() };
        self.evaluate_into(staging, &fires, Some(learner), training, quiet)
    }

    /// Refuses to resume the interrupted run in `dir` unless it was started with this
    /// configuration (read back through its own `config.toml`, whatever format wrote it).
    fn check_same_run(&self, dir: &Path) -> anyhow::Result<()> {
        let path = dir.join(files::CONFIG);
        let differs = || {
            bad(format!(
                "--resume: {} was started with a different configuration (see its config.toml)",
                dir.display()
            ))
        };
        let Ok(then) = RunConfig::load(&path.display().to_string(), &[]) else { return Err(differs()) };
        let same = then.scenario.config == self.scenario.config
            && then.learn(self.method).ok().flatten() == self.learn;
        if same {
            Ok(())
        } else {
            Err(differs())
        }
    }

    /// The evaluation episodes, trajectories, fronts, summary, timing and pictures of a run
    /// whose training (if any) is done; then the folder is put in place.
    fn evaluate_into(
        &self,
        staging: Staging,
        fires: &RunFires,
        learner: Option<&Learner>,
        training: Timing,
        quiet: bool,
    ) -> anyhow::Result<RunOutcome> {
        let (scenario, method, seed) = (&self.scenario, self.method, self.seed);
        let dir = staging.path().to_path_buf();
        let n = scenario.config.fleet.n_uavs;
        let evaluation = fires.evaluation();
        let mut env = FireSwarmEnv::on(scenario, evaluation.clone(), scenario.config.reward);
        let assigned = match (learner, &self.learn) {
            (Some(l), Some(cfg)) => {
                assign::for_fleet(l, n, scenario.config.eval.assign, env.obs_dim(), cfg.ddpg)?
            }
            _ => None,
        };
        let mut policy = policy::policy(scenario, assigned.as_ref().or(learner));
        let mut writer = csv::Writer::from_path(dir.join(files::TRAJECTORIES))?;
        let mut csv_error = None;
        let eval_started = Instant::now();
        let episodes = evaluate(&mut env, policy.as_mut(), scenario, seed, quiet, &mut |row| {
            if let Err(e) = writer.serialize(row) {
                csv_error.get_or_insert(e);
            }
        })?;
        if let Some(e) = csv_error {
            return Err(e.into());
        }
        writer.flush()?;
        let evaluation_s = eval_started.elapsed().as_secs_f64();

        // Fronts at six times across the episode, for the pictures: of the first evaluation
        // episode's fire (the one the pictures' trajectories fly).
        let fire = evaluation.first();
        std::fs::write(dir.join(files::FRONTS), serde_json::to_vec(&spread_fronts_geojson(&fire, 6))?)?;

        let summary = Summary {
            format: crate::config::FORMAT,
            scenario: scenario.name.clone(),
            method,
            seed,
            n_uavs: n,
            d_des_m: episodes.iter().map(|m| m.d_des_m).sum::<f64>() / episodes.len() as f64,
            departures_from_paper: [departures(scenario, self.learn.as_ref()), self.unused.clone()].concat(),
            eval: summarise(&episodes, n),
            episodes,
        };
        summary.write(&dir)?;
        let agent_steps: usize = summary.episodes.iter().map(|m| m.steps * n).sum();
        Timing {
            evaluation_s,
            agent_steps,
            agent_steps_per_s: agent_steps as f64 / evaluation_s.max(1e-9),
            ..training
        }
        .write(&dir)?;
        #[cfg(feature = "pictures")]
        fireswarm_viz::plots::draw_run(
            &dir,
            &files::pictures_of(&dir),
            &format!("{} — {} (seed {seed})", scenario.name, method.name()),
        )?;
        let dir = staging.commit()?;
        Ok(RunOutcome { dir, summary })
    }

    /// Trains (on `[reward]` times `train.reward_factors`; evaluation uses `[reward]`).
    fn train(
        &self,
        cfg: &LearnConfig,
        fires: &RunFires,
        dir: &Path,
        resume_from: Option<Vec<NamedTensor>>,
        quiet: bool,
    ) -> anyhow::Result<(Learner, usize)> {
        let n = self.scenario.config.fleet.n_uavs;
        let bar = progress::bar(cfg.train.episodes as u64, "training", quiet);
        let trained = train::train(&self.scenario, fires, cfg, self.seed, dir, resume_from, &mut |log| {
            bar.set_message(format!("return {:.0}", log.returns.iter().sum::<f64>() / n as f64));
            bar.set_position(log.episode as u64 + 1);
        })?;
        bar.finish_and_clear();
        Ok(trained)
    }
}

/// What `fireswarm eval` changes of a run's evaluation (all optional).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EvalOptions {
    /// The evaluation seed (default the run's).
    pub seed: Option<u64>,
    /// Evaluation episodes (default the run's `eval.episodes`).
    pub episodes: Option<usize>,
    /// Fly the learners as training left them, not those `train.select` kept.
    pub last: bool,
    /// `KEY=VALUE` overrides of the run's configuration: the fire, the fleet's start and the
    /// evaluation only (see [`check_eval_override`]).
    pub set: Vec<String>,
}

/// Refuses an `eval --set` key that would change the learners or the world they were trained
/// for, naming why; the fire (`fire.*`, `draw.*`), the fleet (`fleet.*`: its size too, where
/// the observation does not depend on it, checked when the learners are read), the
/// episode's window (`env.start_s`, `env.duration_s`), `eval.*` and `geometric.*` may change.
pub fn check_eval_override(assignment: &str) -> Result<(), String> {
    let key = assignment.split_once('=').map_or(assignment, |(k, _)| k).trim();
    let section = key.split('.').next().unwrap_or(key);
    let why = match (section, key) {
        (_, "env.extra_obs" | "env.neighbour_obs") => {
            "changes the learners' shapes: the length of the observation they read"
        }
        ("ddpg" | "train" | "federation", _) => {
            "is a learner setting: eval flies the learners the run trained, as they are"
        }
        (_, "env.start_s" | "env.duration_s")
        | ("fire" | "draw" | "fleet" | "roster" | "eval" | "geometric" | "name", _) => return Ok(()),
        _ => {
            "changes the world the learners were trained for (their UAVs, actions, observations \
             or reward); eval takes the fire, the fleet's start and the evaluation (fire.*, \
             draw.*, fleet.*, env.start_s, env.duration_s, eval.*); to fly them elsewhere anyway, \
             copy the run folder and edit its config.toml"
        }
    };
    Err(format!("--set {key}: {why}"))
}

/// A run folder read back for evaluation: its scenario (with `--set` and the episode count
/// applied), method, evaluation seed and learners.
struct SavedRun {
    scenario: Scenario,
    method: Method,
    seed: u64,
    learner: Option<Learner>,
    learners: Option<String>,
    /// The fleet size the run's learners were trained with (its own for the geometric
    /// controller and a shared learner).
    trained_uavs: usize,
}

impl SavedRun {
    /// Reads `dir` as `opts` says; everything is checked before any fire is computed. For a
    /// suite (`on_suite`), whose fires and starts replace the run's, its `[draw]` is left out:
    /// its ranges' checks against the fleet would otherwise refuse a fleet that no drawn fire
    /// will carry.
    fn read(dir: &Path, opts: &EvalOptions, on_suite: bool) -> anyhow::Result<Self> {
        let config = dir.join(files::CONFIG);
        if !config.is_file() || !dir.join(files::SUMMARY).is_file() {
            return Err(bad(format!(
                "{}: not a run folder (needs config.toml and summary.json)",
                dir.display()
            )));
        }
        let summary = Summary::read(dir)?;
        summary.check_format(dir)?;
        for o in &opts.set {
            check_eval_override(o).map_err(bad)?;
        }
        let mut source = Source::find(&config.display().to_string()).map_err(bad)?;
        if on_suite {
            let mut table: toml::Table = source.text.parse().map_err(bad)?;
            table.remove("draw");
            source.text = toml::to_string(&table)?;
        }
        let run = RunConfig::from_source(&source, &opts.set)?;
        let mut scenario = run.scenario.clone();
        if let Some(k) = opts.episodes {
            if k == 0 {
                return Err(bad("--eval-episodes: must be >= 1"));
            }
            scenario.config.eval.episodes = k;
        }
        let n = scenario.config.fleet.n_uavs;
        if opts.last && !summary.method.learns() {
            return Err(bad(format!(
                "{}: --last: a {} run has no learners",
                dir.display(),
                summary.method.name()
            )));
        }
        let mut trained_uavs = summary.n_uavs;
        let (learner, learners) = if let Some(cfg) = run.learn(summary.method)? {
            let env = &scenario.config.env;
            let obs_dim = fireswarm_sim::env::observation_dim(env, n);
            // The learners the run evaluated: those `train.select` kept, else the last.
            let file = if !opts.last && dir.join(files::SELECTED).is_file() {
                files::SELECTED
            } else {
                files::CHECKPOINT
            };
            let path = dir.join(file);
            let state = checkpoint::load(&path).map_err(bad)?;
            let at = |e: &dyn std::fmt::Display| bad(format!("{}: {e}", path.display()));
            let trained = match cfg.ddpg.sharing {
                Sharing::All => n,
                Sharing::None => assign::trained_agents(&state).map_err(|e| at(&e))?,
            };
            if trained != n && fireswarm_sim::env::observation_depends_on_n(env) {
                return Err(bad(format!(
                    "{}: fleet.n_uavs = {n}: the learners were trained with {trained} UAVs: each \
                     observation holds the distance to every other UAV (env.neighbour_obs = \"all\"), \
                     so they fly the fleet size they were trained with; train with \
                     env.neighbour_obs = \"ring\" to fly other sizes",
                    dir.display()
                )));
            }
            if cfg.ddpg.sharing == Sharing::None {
                trained_uavs = trained;
            }
            let mut learner = backend::new_learner(trained, obs_dim, cfg.ddpg, 0)?;
            learner.load_state(&state).map_err(|e| at(&e))?;
            let learner = assign::for_fleet(&learner, n, scenario.config.eval.assign, obs_dim, cfg.ddpg)?
                .unwrap_or(learner);
            (Some(learner), Some(file.to_string()))
        } else {
            (None, None)
        };
        Ok(Self {
            scenario,
            method: summary.method,
            seed: opts.seed.unwrap_or(summary.seed),
            learner,
            learners,
            trained_uavs,
        })
    }
}

/// Re-evaluates run folder `dir` (its resolved scenario and, for a learner, the checkpoint
/// its run evaluated, or with `last` the learners as training left them) as `opts` says
/// (seed, episodes, the fire and fleet start of `--set`), and writes `eval.json` next to its
/// summary. Everything is checked before the fire is computed.
pub fn reevaluate(dir: &Path, opts: &EvalOptions, quiet: bool) -> anyhow::Result<EvalRecord> {
    let run = SavedRun::read(dir, opts, false)?;
    let (scenario, seed) = (&run.scenario, run.seed);
    let fires = RunFires::new(scenario, seed, quiet);
    let mut env = FireSwarmEnv::on(scenario, fires.evaluation(), scenario.config.reward);
    let mut policy = policy::policy(scenario, run.learner.as_ref());
    let episodes = evaluate(&mut env, policy.as_mut(), scenario, seed, quiet, &mut |_| {})?;
    let record = EvalRecord {
        method: run.method,
        seed,
        eval: summarise(&episodes, scenario.config.fleet.n_uavs),
        episodes,
        learners: run.learners,
        set: opts.set.clone(),
    };
    record.write(dir)?;
    Ok(record)
}

/// Flies run folder `dir`'s learners (as [`reevaluate`] reads them) and the geometric
/// controller on every fire of `suite`, and writes `eval-NAME.json` next to its summary and
/// the page of every fire's first episode, `eval-NAME/compare_trajectories.png` (each fire's
/// files in `eval-NAME/FIRE/`); on a fleet of another size M than the run's, the name is
/// `NAME-Muav` (so that the sizes' results stand side by side).
pub fn evaluate_suite(
    dir: &Path,
    suite: &Suite,
    opts: &EvalOptions,
    quiet: bool,
) -> anyhow::Result<SuiteRecord> {
    let run = SavedRun::read(dir, opts, true)?;
    let m = run.scenario.config.fleet.n_uavs;
    let name =
        &if m == run.trained_uavs { suite.file.name.clone() } else { format!("{}-{m}uav", suite.file.name) };
    // The page's files are made in a staging folder and put in place whole.
    let staging = dir.join(format!(".eval-{name}.partial"));
    let _ = std::fs::remove_dir_all(&staging);
    std::fs::create_dir_all(&staging)?;
    let mut record = crate::suite::fly_suite(
        suite,
        &run.scenario,
        run.seed,
        run.method,
        run.learners.clone(),
        run.learner.as_ref(),
        Some(&staging),
        quiet,
    )?;
    #[cfg(feature = "pictures")]
    {
        let panels: Vec<(String, fireswarm_viz::plots::RunFiles)> = suite
            .file
            .fires
            .iter()
            .map(|f| (f.name.clone(), crate::files::pictures_of(&staging.join(&f.name))))
            .collect();
        let title = format!("{} v{}, {} seed {}", name, suite.file.version, run.method.name(), run.seed);
        fireswarm_viz::plots::draw_comparison(&staging, &panels, &title)?;
    }
    let pictures = dir.join(format!("eval-{name}"));
    let _ = std::fs::remove_dir_all(&pictures);
    std::fs::rename(&staging, &pictures)?;
    record.file = format!("eval-{name}.json");
    write_atomic(&dir.join(&record.file), serde_json::to_string_pretty(&record)?.as_bytes())?;
    Ok(record)
}

/// What a run does that the paper (SPEC §3–5) does not, in words, for `summary.json`:
/// opt-in observations, the shield, the gains' lower bound, a collision rule that ends
/// episodes, and the learning-only settings.
pub fn departures(scenario: &Scenario, learn: Option<&LearnConfig>) -> Vec<String> {
    let c = &scenario.config;
    let mut out = Vec::new();
    if !c.env.extra_obs.is_empty() {
        // As the scenario file spells them.
        let names: Vec<String> = c.env.extra_obs.iter().map(crate::config::toml_name).collect();
        out.push(format!("extra observations: {}", names.join(", ")));
    }
    if c.env.neighbour_obs == NeighbourObs::Ring {
        out.push("observations of the two ring neighbours only (i-1, i+1), not of every other UAV".into());
    }
    if c.env.neighbours == NeighbourRule::Angular {
        out.push("neighbours by bearing around the fire's centroid (angular), not by index".into());
    }
    if c.env.neighbours == NeighbourRule::Along {
        out.push(
            "neighbours beside each other along the front (along), not by index; the controller's speed \
             rule and the spacing prior even their shares of the front"
                .into(),
        );
    }
    if c.env.shield_m > 0.0 {
        let firm = if c.env.shield_rule == ShieldRule::Firm {
            " (firm: on the closest approach 4 s ahead, full inside half of it, gains at their maximum)"
        } else {
            ""
        };
        out.push(format!(
            "safety shield: separation push within {} m added to every action{firm}",
            c.env.shield_m
        ));
    }
    if c.env.track_prior_m > 0.0 {
        out.push(format!(
            "tracking prior: the geometric controller's pull onto the front (scale {} m) added to every heading correction",
            c.env.track_prior_m
        ));
    }
    if c.env.spacing_prior > 0.0 {
        out.push(format!(
            "spacing prior: the geometric controller's speed rule (gain {}) added to every speed set-point",
            c.env.spacing_prior
        ));
    }
    if c.env.d_des == DesiredSpacing::Rule(SpacingRule::Chord) {
        out.push("d_des = chord: the spacing of N points spread evenly by arc length on the front".into());
    }
    if c.env.avoid_horizon_s > 0.0 {
        out.push(format!(
            "collision avoidance: commands flown {} s ahead, evasive ones below {} m predicted separation",
            c.env.avoid_horizon_s, c.env.avoid_floor_m
        ));
    }
    if c.uav.gain_min > 0.0 {
        out.push(format!("gains K_phi, K_v on [{}, 1] 1/s instead of [0, 1]", c.uav.gain_min));
    }
    if c.env.on_collision == CollisionRule::Terminate {
        out.push("a near miss ends the episode".into());
    }
    if let Some(l) = learn {
        let d = &l.ddpg;
        let paper = DdpgConfig::default();
        // The paper's hyper-parameters (§4); it is silent on the rest.
        for (key, ours, theirs) in [
            ("gamma", d.gamma, paper.gamma),
            ("tau", d.tau, paper.tau),
            ("actor_lr", d.actor_lr, paper.actor_lr),
            ("critic_lr", d.critic_lr, paper.critic_lr),
            ("buffer", d.buffer as f64, paper.buffer as f64),
            ("batch", d.batch as f64, paper.batch as f64),
        ] {
            if ours != theirs {
                out.push(format!("ddpg.{key} = {ours} (paper {theirs})"));
            }
        }
        if d.on_terminal != OnTerminal::Zero {
            out.push(format!("terminal states learned as `{:?}`", d.on_terminal).to_lowercase());
        }
        if d.terminal_reward != 0.0 {
            out.push(format!("learning-only terminal reward {}", d.terminal_reward));
        }
        if l.train.select == crate::config::Select::Validation {
            out.push(format!(
                "learners selected on {} noise-free validation episodes every {} training episodes (validation.csv)",
                l.train.validate_episodes, l.train.validate_every
            ));
        }
        for (k, v) in l.train.reward_factors.set() {
            out.push(format!("trained on {v} x reward.{k} (evaluated on the scenario's [reward])"));
        }
        if l.train.evenness > 0.0 {
            out.push(format!(
                "trained with an evenness term {} x |d_(i,i-1) - d_(i,i+1)| per UAV (evaluated on the scenario's [reward])",
                l.train.evenness
            ));
        }
        if d.preact_l2 > 0.0 {
            out.push(format!("actor loss adds {} x the squared pre-squash head outputs", d.preact_l2));
        }
        if d.reward_scale != 1.0 {
            out.push(format!("rewards scaled by {} for learning (reported unscaled)", d.reward_scale));
        }
        if let Some(f) = &l.federation {
            for fault in &f.faulty {
                out.push(format!(
                    "faulty client: UAV {} uploads `{}` from round {}",
                    fault.agent,
                    crate::config::toml_name(&fault.kind),
                    fault.from_round
                ));
            }
            if f.deviation == Deviation::Verified {
                out.push(
                    "performance weights from the world's record of each deviation, not the clients' reports"
                        .into(),
                );
            }
        }
    }
    out
}
