//! `fireswarm eval`: re-evaluate a saved run (its resolved scenario and, for a learner, the
//! learners it kept, or with `--last` its last checkpoint) and write `eval.json` next to its
//! summary.

use crate::cli::EvalArgs;

pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let options = fireswarm_experiment::experiment::EvalOptions {
        seed: args.seed,
        episodes: args.eval_episodes,
        last: args.last,
        set: args.set,
    };
    if let Some(spec) = &args.suite {
        let suite = fireswarm_experiment::suite::Suite::find(spec)?;
        let record =
            fireswarm_experiment::experiment::evaluate_suite(&args.dir, &suite, &options, args.quiet)?;
        let p = &record.pooled;
        for f in &record.fires {
            println!(
                "{:<16} tracking {:>6.1} m (geometric {:>5.1}), cv {:.3} ({:.3}), around the fire {:.3} ({:.3}), burned {:.3} ({:.3}), reward {:.0} ({:.0})",
                f.name,
                f.policy.tracking_error_m,
                f.geometric.tracking_error_m,
                f.policy.spacing_cv,
                f.geometric.spacing_cv,
                f.policy.spacing_cv_around,
                f.geometric.spacing_cv_around,
                f.policy.burned_fraction,
                f.geometric.burned_fraction,
                f.policy.avg_episode_reward,
                f.geometric.avg_episode_reward
            );
        }
        println!(
            "{} v{}, {} fires: tracking {} m (geometric {}), cv {} ({}), around the fire {} ({}), burned {} ({}); reward >= geometric on {} of {}; near misses {}",
            record.suite,
            record.version,
            record.fires.len(),
            p.tracking_error_m[0].show(1),
            p.tracking_error_m[1].show(1),
            p.spacing_cv[0].show(3),
            p.spacing_cv[1].show(3),
            p.spacing_cv_around[0].show(3),
            p.spacing_cv_around[1].show(3),
            p.burned_fraction[0].show(3),
            p.burned_fraction[1].show(3),
            p.reward_at_least_geometric,
            record.fires.len(),
            p.near_misses
        );
        println!("wrote {}", args.dir.join(&record.file).display());
        return Ok(());
    }
    let record = fireswarm_experiment::experiment::reevaluate(&args.dir, &options, args.quiet)?;
    println!("{}", serde_json::to_string_pretty(&serde_json::to_value(&record)?)?);
    Ok(())
}
