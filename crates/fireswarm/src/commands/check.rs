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
    Ok(())
}
