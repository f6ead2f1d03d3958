//! `fireswarm eval`: re-evaluate a saved run (its resolved scenario and, for a learner, its
//! last checkpoint) and write `eval.json` next to its summary.

use anyhow::Context;
use fireswarm_learn::{checkpoint, ActionSpec, CandleDdpg, DdpgLearner};
use fireswarm_sim::FireSwarmEnv;
use serde_json::json;

use crate::{
    cli::{EvalArgs, Method},
    evaluation::{evaluate, fire_history, summarise},
    input::{self, bad},
    learning::{self, LearnConfig},
};

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let (config, summary_path) = (args.dir.join("config.toml"), args.dir.join("summary.json"));
    if !config.is_file() || !summary_path.is_file() {
        return Err(bad(format!(
            "{}: not a run folder (needs config.toml and summary.json)",
            args.dir.display()
        )));
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&summary_path)?)
        .map_err(|e| bad(format!("{}: {e}", summary_path.display())))?;
    let method = summary["method"].as_str().unwrap_or_default().to_string();
    let seed = args.seed.or(summary["seed"].as_u64()).unwrap_or(0);
    let set: Vec<String> = args.episodes.map(|k| format!("eval.episodes={k}")).into_iter().collect();
    let scenario = input::scenario(&config.display().to_string(), &set)?;

    // Everything the policy needs is loaded and checked before the fire is computed.
    let n = scenario.config.fleet.n_uavs;
    let Some(method_kind) = Method::ALL.into_iter().find(|m| m.name() == method) else {
        return Err(bad(format!("{}: unknown method `{method}`", summary_path.display())));
    };
    let learner = match method_kind {
        Method::Geometric => None,
        _ => {
            let cfg = LearnConfig::from_scenario(&scenario, method_kind)?;
            let obs_dim = fireswarm_sim::env::observation_dim(&scenario.config.env, n);
            let mut learner = CandleDdpg::new(n, obs_dim, ActionSpec::fireswarm(), cfg.ddpg, 0)?;
            let path = args.dir.join("checkpoints/latest.safetensors");
            let state = checkpoint::load(&path).map_err(bad)?;
            learner.load_state(&state).map_err(|e| bad(format!("{}: {e}", path.display())))?;
            Some(learner)
        }
    };

    let mut env = FireSwarmEnv::new(&scenario, fire_history(&scenario, args.quiet));
    let mut policy = learning::policy(&scenario, learner.as_ref());
    let episodes = evaluate(&mut env, policy.as_mut(), &scenario, seed, args.quiet, &mut |_| {})?;
    let out =
        json!({ "method": method, "seed": seed, "eval": summarise(&episodes, n), "episodes": episodes });
    let text = serde_json::to_string_pretty(&out)?;
    let path = args.dir.join("eval.json");
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, &text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    println!("{text}");
    Ok(())
}
