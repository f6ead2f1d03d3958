//! `fireswarm check`: validate a scenario and say what it holds.

use fireswarm_experiment::config::RunConfig;

use crate::cli::CheckArgs;

pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    // The learner sections are checked too, though only learning methods read them, and with
    // `--method` what `run` would refuse for that method.
    let config = RunConfig::load(&args.scenario.scenario, &args.scenario.set)?;
    if let Some(m) = args.method {
        config.learn(m.0)?;
    }
    let s = &config.scenario;
    let c = &s.config;
    let g = s.fire.grid();
    println!(
        "ok: {}: scenario `{}`: {} UAVs, fire grid {} x {} nodes of {} m, episodes {}–{} s of fire time ({} steps)",
        s.origin,
        s.name,
        c.fleet.n_uavs,
        g.nx,
        g.ny,
        g.cell_m,
        c.env.start_s,
        c.env.start_s + c.env.duration_s,
        c.env.max_steps()
    );
    // The per-UAV tables, each entry as the keys it sets (`[[fleet.uav]]` serialises only
    // those; a fault lists all of its own).
    for entry in &c.fleet.uav {
        println!("  fleet.uav: UAV {}: {}", entry.agent, keys_set(serde_json::to_value(entry)?)?);
    }
    for fault in &config.federation.faulty {
        println!("  federation.faulty: client {}: {}", fault.agent, keys_set(serde_json::to_value(fault)?)?);
    }
    Ok(())
}

/// `key = value, ...` for the keys of a per-UAV `table` other than `agent`.
fn keys_set(table: serde_json::Value) -> anyhow::Result<String> {
    let serde_json::Value::Object(map) = table else {
        anyhow::bail!("a per-UAV entry is not a table");
    };
    let keys: Vec<String> =
        map.iter().filter(|(k, _)| *k != "agent").map(|(k, v)| format!("{k} = {v}")).collect();
    Ok(if keys.is_empty() { "nothing changed".into() } else { keys.join(", ") })
}
