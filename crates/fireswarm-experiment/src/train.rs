//! The training loop: episodes of a `Trainer` on the environment, writing `metrics.csv`, the
//! TensorBoard event file, `federation.jsonl` and checkpoints into a run folder.

use std::{io::Write, path::Path, time::Instant};

use anyhow::Context;
use fireswarm_learn::{
    candle_ddpg::agent_slice, checkpoint, faults::Deviation, ClientTrainer, DdpgLearner, EpisodeLog,
    NamedTensor, Trainer,
};
use fireswarm_sim::{seeds, FireSwarmEnv, Fires, Scenario};

use crate::{
    backend::{self, Learner},
    config::{LearnConfig, Select},
    evaluation::RunFires,
    files,
    fleet_env::FleetEnv,
    selection::Selection,
    tensorboard::EventWriter,
    training_log::{columns, row, NOT_SCALARS},
};

/// The lines of `federation.jsonl` for rounds held by environment step `env_steps` (those a
/// checkpoint taken then already includes).
fn rounds_before(jsonl: &str, env_steps: usize) -> String {
    let mut kept = String::new();
    for line in jsonl.lines() {
        let step = serde_json::from_str::<serde_json::Value>(line).ok().and_then(|v| v["env_step"].as_u64());
        if step.is_some_and(|s| s as usize <= env_steps) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    kept
}

/// The seed streams of a run's learners: network initialisation, exploration, minibatches,
/// and the faulty clients' `random` uploads.
const INIT: &str = "init";
const NOISE: &str = "noise";
const REPLAY: &str = "replay";
const FAULTS: &str = "federation/faults";

/// Refuses `train.select = "validation"` for learners trained apart (one per process, e.g.
/// on Flower): they meet only at the end, so no validation flies them as a team. Refuses
/// verified deviations there too: their server has only what the clients report.
pub fn check_apart(cfg: &LearnConfig) -> anyhow::Result<()> {
    if cfg.train.select == Select::Validation {
        return Err(crate::input::bad(
            "train.select = \"validation\": learners trained apart meet only at the end, so no \
             validation can fly them as a team during training; set train.select = \"last\"",
        ));
    }
    if cfg.federation.as_ref().is_some_and(|f| f.deviation == Deviation::Verified) {
        return Err(crate::input::bad(
            "federation.deviation = \"verified\": a server of learners trained apart has only \
             what each client reports (the world's record does not reach it); set \"reported\"",
        ));
    }
    Ok(())
}

/// UAV `agent`'s learner of the team that [`train`] trains for `seed`, on its own (a
/// federated client in its own process): the team's initial parameters for that UAV and the
/// team's seed streams, so that it learns what the UAV learns in [`train`].
pub fn uav_trainer(
    n: usize,
    obs_dim: usize,
    cfg: &LearnConfig,
    seed: u64,
    agent: usize,
) -> anyhow::Result<ClientTrainer<Learner>> {
    check_apart(cfg)?;
    let team = backend::new_learner(n, obs_dim, cfg.ddpg, seeds::derive(seed, INIT))?;
    let mut one = backend::new_learner(1, obs_dim, cfg.ddpg, 0)?;
    one.load_state(&agent_slice(&team.state()?, agent))?;
    let (spec, noise, replay) =
        (backend::action_spec(), seeds::derive(seed, NOISE), seeds::derive(seed, REPLAY));
    let faulty = cfg.federation.as_ref().map(|f| f.faulty.as_slice()).unwrap_or(&[]);
    Ok(ClientTrainer::new(one, agent, n, obs_dim, &spec, cfg.ddpg, noise, replay)?
        .with_faults(faulty, seeds::derive(seed, FAULTS)))
}

/// Trains the agents of `cfg` (independent, federated or VDN) for `cfg.train.episodes`
/// episodes on `[reward]` times `train.reward_factors`, writing `metrics.csv` (one row per
/// episode), the same scalars as a TensorBoard event file, `federation.jsonl` (one line per
/// round) where rounds are held, and `checkpoints/latest.safetensors` into `dir` (with
/// `train.select = "validation"` also `validation.csv` and `checkpoints/selected.safetensors`);
/// returns the learners to evaluate (the last or the selected ones) and the number of
/// environment steps trained. Training episode `e` flies fire `e mod pool` of the run's
/// training fires when the scenario draws its fires (`[draw]`), validation its own stream's;
/// with `train.fleet_sizes` it flies the fleet size drawn for it (validation the whole fleet).
pub fn train(
    scenario: &Scenario,
    fires: &RunFires,
    cfg: &LearnConfig,
    seed: u64,
    dir: &Path,
    resume: Option<Vec<NamedTensor>>,
    on_episode: &mut dyn FnMut(&EpisodeLog),
) -> anyhow::Result<(Learner, usize)> {
    let reward = cfg.train.reward(scenario.config.reward);
    let env = FireSwarmEnv::on(scenario, fires.training(), reward);
    let n = env.n_agents();
    let obs_dim = env.obs_dim();
    let spec = backend::action_spec();
    let learner = backend::new_learner(n, obs_dim, cfg.ddpg, seeds::derive(seed, INIT))?;
    let mut trainer = Trainer::new(
        learner,
        obs_dim,
        &spec,
        cfg.ddpg,
        seeds::derive(seed, NOISE),
        seeds::derive(seed, REPLAY),
    );
    if let Some(fed) = cfg.federation.clone() {
        trainer = trainer.with_federation(fed)?.with_fault_seed(seeds::derive(seed, FAULTS));
    }
    let mut fleet = FleetEnv::new(env, scenario.config.eval);
    std::fs::create_dir_all(dir.join(files::CHECKPOINT).parent().expect("a folder"))?;
    let uav = *fleet.env.uav_config();
    let header = columns(n);
    // On resume: the rows up to the checkpoint stay, later ones (from the killed attempt) go.
    let mut kept = header.join(",") + "\n";
    let mut kept_rounds = String::new();
    let mut events = match &resume {
        Some(state) => {
            trainer.load_state(state)?;
            let old = std::fs::read_to_string(dir.join(files::METRICS)).unwrap_or_default();
            for line in old.lines().skip(1).take(trainer.episodes()) {
                kept.push_str(line);
                kept.push('\n');
            }
            let old = std::fs::read_to_string(dir.join(files::FEDERATION)).unwrap_or_default();
            kept_rounds = rounds_before(&old, trainer.env_steps());
            EventWriter::create_next(dir)?
        }
        None => EventWriter::create(dir)?,
    };
    let mut selection = match cfg.train.select {
        Select::Last => None,
        Select::Validation => Some(Selection::new(
            scenario,
            FireSwarmEnv::on(scenario, fires.validation(cfg.train.validate_episodes), scenario.config.reward),
            &cfg.train,
            seed,
            dir,
            resume.as_deref().map(|s| (s, trainer.episodes())),
        )?),
    };
    let mut metrics = std::fs::File::create(dir.join(files::METRICS)).context("creating metrics.csv")?;
    metrics.write_all(kept.as_bytes())?;
    let mut rounds = match cfg.federation {
        Some(_) => {
            let mut f =
                std::fs::File::create(dir.join(files::FEDERATION)).context("creating federation.jsonl")?;
            f.write_all(kept_rounds.as_bytes())?;
            Some(f)
        }
        None => None,
    };
    let started = Instant::now();
    for episode in trainer.episodes()..cfg.train.episodes {
        if let Fires::Pool(pool) = fleet.env.fires() {
            fleet.env.select_fire(episode % pool.len())?;
        }
        if let Some([low, high]) = cfg.train.fleet_sizes {
            let draw = seeds::derive(seed, &format!("train/fleet_size/{episode}"));
            fleet.env.fly_first(Some(low + (draw % (high - low + 1) as u64) as usize))?;
        }
        let log = trainer.train_episode(&mut fleet, seeds::derive(seed, &format!("train/{episode}")))?;
        let m = fleet.last.take().context("the episode ended without metrics")?;
        let values = row(&log, &m, &uav, started.elapsed().as_secs_f64());
        let cells: Vec<String> = values.iter().map(|(_, v)| format!("{v}")).collect();
        writeln!(metrics, "{}", cells.join(","))?;
        if let Some(f) = rounds.as_mut() {
            for r in &log.rounds {
                writeln!(f, "{}", serde_json::to_string(r)?)?;
            }
        }
        let tags: Vec<(String, f64)> = values
            .iter()
            .filter(|(name, _)| !NOT_SCALARS.contains(&name.as_str()))
            .map(|(name, v)| (format!("train/{name}"), *v))
            .collect();
        let scalars: Vec<(&str, f64)> = tags.iter().map(|(t, v)| (t.as_str(), *v)).collect();
        events.scalars(episode as i64, &scalars)?;
        on_episode(&log);
        if let Some(sel) = selection.as_mut().filter(|s| s.due(episode + 1)) {
            let scalars = sel.validate(episode + 1, &trainer.learner, dir)?;
            events.scalars(episode as i64, &scalars)?;
        }
        if (episode + 1) % cfg.train.checkpoint_every == 0 || episode + 1 == cfg.train.episodes {
            // metrics.csv first: a kill between the two leaves rows the resume drops, never a
            // checkpoint ahead of its rows.
            metrics.flush()?;
            events.flush()?;
            if let Some(f) = rounds.as_mut() {
                f.flush()?;
            }
            let mut state = trainer.state()?;
            state.extend(selection.as_ref().map(Selection::checkpoint_tensors).unwrap_or_default());
            checkpoint::save(&dir.join(files::CHECKPOINT), &state)?;
        }
    }
    metrics.flush()?;
    events.flush()?;
    let env_steps = trainer.env_steps();
    let mut learner = trainer.learner;
    if let Some((state, _)) = selection.and_then(Selection::into_best) {
        checkpoint::save(&dir.join(files::SELECTED), &state)?;
        learner.load_state(&state)?;
    }
    Ok((learner, env_steps))
}
