//! `fireswarm compare`: every method on every seed (and variant), one `fireswarm run`
//! process per job (`fireswarm_experiment::comparison`), then the table over seeds.

use std::process::Command;

use fireswarm_experiment::{
    comparison::{compare, CompareRequest, Job},
    files,
};

use crate::cli::CompareArgs;

pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let request = CompareRequest {
        scenario: args.scenario.scenario,
        set: args.scenario.set,
        methods: args.methods.iter().map(|m| m.0).collect(),
        seeds: args.seeds,
        first_seed: args.first_seed,
        episodes: args.episodes,
        jobs: args.jobs,
        variants: args.variants,
        out: args.out,
        resume: args.resume,
        quiet: args.scenario.quiet,
    };
    let exe = std::env::current_exe()?;
    // Each run in its own process: one core each, and a crash stays in its run.
    let runner = |job: &Job| -> Result<(), String> {
        let mut cmd = Command::new(&exe);
        cmd.arg("run").arg(&job.scenario).args(["--method", job.method.name()]);
        cmd.arg("--seed").arg(job.seed.to_string()).arg("--out").arg(&job.dir).arg("--quiet");
        for s in &job.set {
            cmd.arg("--set").arg(s);
        }
        if job.resume {
            cmd.arg("--resume");
        }
        match cmd.output() {
            Ok(o) if o.status.success() => Ok(()),
            Ok(o) => Err(String::from_utf8_lossy(&o.stderr).trim().to_string()),
            Err(e) => Err(e.to_string()),
        }
    };
    let out = compare(&request, &runner)?;
    print!("{}", std::fs::read_to_string(out.join(files::RESULTS_MD))?);
    println!("wrote {}", out.display());
    Ok(())
}
