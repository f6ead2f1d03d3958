//! `fireswarm suite`: draw a held-out fire suite from a scenario's `[draw]` on a seed no run
//! trains on, and write it as a suite file (a whole `[fire]` section and the fleet's start per
//! fire), whole or not at all.

use crate::cli::SuiteArgs;

pub fn run(args: SuiteArgs) -> anyhow::Result<()> {
    let suite = fireswarm_experiment::suite::write_drawn(
        &args.scenario,
        args.seed,
        args.fires,
        &args.name,
        &args.out,
    )?;
    println!("wrote {} ({} fires)", args.out.display(), suite.fires.len());
    Ok(())
}
