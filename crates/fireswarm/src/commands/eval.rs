//! `fireswarm eval`: re-evaluate a saved run (its resolved scenario and, for a learner, the
//! learners it kept, or with `--last` its last checkpoint) and write `eval.json` next to its
//! summary.

use crate::cli::EvalArgs;

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let record = fireswarm_experiment::experiment::reevaluate(
        &args.dir,
        args.seed,
        args.eval_episodes,
        args.last,
        args.quiet,
    )?;
    println!("{}", serde_json::to_string_pretty(&serde_json::to_value(&record)?)?);
    Ok(())
}
