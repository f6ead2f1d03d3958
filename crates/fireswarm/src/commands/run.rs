//! `fireswarm run`: fly evaluation episodes with a method and write a run folder:
//! `config.toml` (resolved, written first), `summary.json`, `trajectories.csv`,
//! `fronts.geojson`, `timing.json` and the plots.

use std::{path::PathBuf, time::Instant};

use fireswarm_fire::export::fronts_geojson;
use fireswarm_sim::FireSwarmEnv;
use serde_json::json;

use crate::{
    cli::RunArgs,
    evaluation::{evaluate, fire_history, summarise},
    input,
    learning::{self, LearnConfig},
    plots, progress,
    rundir::Staging,
};

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut set = args.scenario.set.clone();
    if let Some(k) = args.episodes {
        set.push(format!("train.episodes={k}"));
    }
    if let Some(k) = args.eval_episodes {
        set.push(format!("eval.episodes={k}"));
    }
    let mut scenario = input::scenario(&args.scenario.scenario, &set)?;
    let method = args.method;
    // Every section is checked whatever the method (so `check` and `run` refuse the same
    // keys); a geometric run's config.toml then holds no learner sections.
    let learn = if method.learns() {
        Some(LearnConfig::from_scenario(&scenario, method)?)
    } else {
        LearnConfig::read(&scenario)?;
        None
    };
    match &learn {
        Some(l) => l.resolve_into(&mut scenario)?,
        None => {
            scenario.config.ddpg = None;
            scenario.config.train = None;
            scenario.config.federation = None;
        }
    }
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(format!("{}-{}-seed{}", scenario.name, method.name(), args.seed))
    });
    let (mut staging, resumed) = Staging::begin_or_resume(&out, "run", args.resume && learn.is_some())?;
    if learn.is_some() && resumed {
        // Whatever goes wrong from here, the interrupted run's checkpoints stay.
        staging.keep_on_failure();
    }
    let dir = staging.path().to_path_buf();
    let resolved = scenario.to_toml();
    let mut resume_from = None;
    // A run killed before its config.toml was in place left nothing to continue.
    let resumed = resumed && dir.join("config.toml").is_file();
    if resumed {
        if std::fs::read_to_string(dir.join("config.toml")).ok().as_deref() != Some(resolved.as_str()) {
            return Err(input::bad(format!(
                "--resume: {} was started with a different configuration (see its config.toml)",
                dir.display()
            )));
        }
        let ckpt = dir.join("checkpoints/latest.safetensors");
        if ckpt.is_file() {
            resume_from = Some(fireswarm_learn::checkpoint::load(&ckpt)?);
        }
    } else {
        if args.resume && learn.is_some() {
            eprintln!("--resume: no interrupted run of {} found; starting afresh", out.display());
        }
        // Written whole or not at all (a run killed here must not leave half a config).
        let tmp = dir.join("config.toml.tmp");
        std::fs::write(&tmp, &resolved)?;
        std::fs::rename(&tmp, dir.join("config.toml"))?;
    }
    if learn.is_some() {
        staging.keep_on_failure();
    }

    let quiet = args.scenario.quiet;
    let started = Instant::now();
    let fire = fire_history(&scenario, quiet);
    let fire_s = started.elapsed().as_secs_f64();

    let n = scenario.config.fleet.n_uavs;
    let train_started = Instant::now();
    let train_cpu = cpu_time::ProcessTime::now();
    let mut train_env_steps = 0;
    let learner = match &learn {
        Some(cfg) => {
            let bar = progress::bar(cfg.train.episodes as u64, "training", quiet);
            // The learners' reward: `[reward]` times `train.reward_factors`.
            let mut train_scenario = scenario.clone();
            train_scenario.config.reward = cfg.train.reward_factors.over(scenario.config.reward);
            let env = FireSwarmEnv::new(&train_scenario, fire.clone());
            let (learner, steps) =
                learning::train(&scenario, env, cfg, args.seed, &dir, resume_from, &mut |log| {
                    bar.set_message(format!("return {:.0}", log.returns.iter().sum::<f64>() / n as f64));
                    bar.set_position(log.episode as u64 + 1);
                })?;
            bar.finish_and_clear();
            train_env_steps = steps;
            Some(learner)
        }
        _ => None,
    };
    let train_s = train_started.elapsed().as_secs_f64();
    let train_cpu_s = train_cpu.elapsed().as_secs_f64();
    let mut env = FireSwarmEnv::new(&scenario, fire.clone());
    let mut policy = learning::policy(&scenario, learner.as_ref());
    let mut writer = csv::Writer::from_path(dir.join("trajectories.csv"))?;
    let mut csv_error = None;
    let eval_started = Instant::now();
    let episodes = evaluate(&mut env, policy.as_mut(), &scenario, args.seed, quiet, &mut |row| {
        if let Err(e) = writer.serialize(row) {
            csv_error.get_or_insert(e);
        }
    })?;
    if let Some(e) = csv_error {
        return Err(e.into());
    }
    writer.flush()?;
    let eval_s = eval_started.elapsed().as_secs_f64();

    // Fronts at six times across the episode, for the pictures.
    let times = fire.times_s();
    let which: Vec<usize> = (0..6)
        .map(|i| i * (times.len() - 1) / 5)
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    std::fs::write(dir.join("fronts.geojson"), serde_json::to_vec(&fronts_geojson(&fire, &which))?)?;

    let summary = json!({
        "scenario": scenario.name,
        "method": method.name(),
        "seed": args.seed,
        "n_uavs": n,
        "d_des_m": episodes.iter().map(|m| m.d_des_m).sum::<f64>() / episodes.len() as f64,
        "departures_from_paper": departures(&scenario, learn.as_ref()),
        "eval": summarise(&episodes, n),
        "episodes": episodes,
    });
    std::fs::write(dir.join("summary.json"), serde_json::to_vec_pretty(&summary)?)?;
    let agent_steps: usize = episodes.iter().map(|m| m.steps * n).sum();
    std::fs::write(
        dir.join("timing.json"),
        serde_json::to_vec_pretty(&json!({
            "fire_history_s": fire_s,
            "training_s": train_s,
            // CPU time of this process's training (of this attempt only, after a resume).
            "training_cpu_s": train_cpu_s,
            "training_env_steps": train_env_steps,
            "evaluation_s": eval_s,
            "agent_steps": agent_steps,
            "agent_steps_per_s": agent_steps as f64 / eval_s.max(1e-9),
        }))?,
    )?;
    plots::draw_run(&dir, &format!("{} — {} (seed {})", scenario.name, method.name(), args.seed))?;
    let out = staging.commit()?;

    let e = summarise(&episodes, n);
    println!(
        "{} / {} / seed {}: spacing {:.1} ± {:.1} m (cv {:.3}, d_des {:.1} m), tracking error {:.1} m, burned {:.3}, avg episode reward {:.1}",
        scenario.name,
        method.name(),
        args.seed,
        e.spacing_mean_m,
        e.spacing_std_m,
        e.spacing_cv,
        summary["d_des_m"].as_f64().unwrap_or(0.0),
        e.tracking_error_m,
        e.burned_fraction,
        e.avg_episode_reward
    );
    println!("wrote {}", out.display());
    Ok(())
}

/// What this run does that the paper (SPEC §3–5) does not, in words, for `summary.json`:
/// opt-in observations, the shield, the gains' lower bound, a collision rule that ends
/// episodes, and the learning-only settings.
fn departures(scenario: &fireswarm_sim::Scenario, learn: Option<&LearnConfig>) -> Vec<String> {
    use fireswarm_learn::{DdpgConfig, OnTerminal};
    let c = &scenario.config;
    let mut out = Vec::new();
    if !c.env.extra_obs.is_empty() {
        // As the scenario file spells them.
        let names: Vec<String> = c
            .env
            .extra_obs
            .iter()
            .map(|f| {
                serde_json::to_value(f).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
            })
            .collect();
        out.push(format!("extra observations: {}", names.join(", ")));
    }
    if c.env.shield_m > 0.0 {
        let firm = if c.env.shield_rule == fireswarm_sim::scenario::ShieldRule::Firm {
            " (firm: full inside half of it, gains at their maximum)"
        } else {
            ""
        };
        out.push(format!(
            "safety shield: separation push within {} m added to every action{firm}",
            c.env.shield_m
        ));
    }
    if c.uav.gain_min > 0.0 {
        out.push(format!("gains K_phi, K_v on [{}, 1] 1/s instead of [0, 1]", c.uav.gain_min));
    }
    if c.env.on_collision == fireswarm_sim::scenario::CollisionRule::Terminate {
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
        for (k, v) in l.train.reward_factors.set() {
            out.push(format!("trained on {v} x reward.{k} (evaluated on the scenario's [reward])"));
        }
        if d.preact_l2 > 0.0 {
            out.push(format!("actor loss adds {} x the squared pre-squash head outputs", d.preact_l2));
        }
        if d.reward_scale != 1.0 {
            out.push(format!("rewards scaled by {} for learning (reported unscaled)", d.reward_scale));
        }
    }
    out
}
