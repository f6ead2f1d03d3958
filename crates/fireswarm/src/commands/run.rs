//! `fireswarm run`: fly evaluation episodes with a method and write a run folder
//! (`fireswarm_experiment::Experiment`; docs/getting-started.md, "The run folder").

use fireswarm_experiment::{Experiment, RunRequest};

use crate::cli::RunArgs;

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let request = RunRequest {
        set: args.scenario.set.clone(),
        seed: args.seed,
        episodes: args.episodes,
        eval_episodes: args.eval_episodes,
        ..RunRequest::new(args.scenario.scenario.clone(), args.method.0)
    };
    let experiment = Experiment::load(&request)?;
    let out = args.out.clone().unwrap_or_else(|| experiment.default_dir());
    let outcome = experiment.run(&out, args.resume, args.scenario.quiet)?;
    let (s, e) = (&outcome.summary, &outcome.summary.eval);
    println!(
        "{} / {} / seed {}: spacing {:.1} ± {:.1} m (cv {:.3}, around the fire {:.3}, d_des {:.1} m), tracking error {:.1} m, burned {:.3}, avg episode reward {:.1}",
        s.scenario,
        s.method,
        s.seed,
        e.spacing_mean_m,
        e.spacing_std_m,
        e.spacing_cv,
        e.spacing_cv_around,
        s.d_des_m,
        e.tracking_error_m,
        e.burned_fraction,
        e.avg_episode_reward
    );
    println!("wrote {}", outcome.dir.display());
    Ok(())
}
