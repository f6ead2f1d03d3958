//! `fireswarm compare`: every method on every seed (and variant), one `fireswarm run`
//! process per job (`fireswarm_experiment::comparison`), then the table over seeds.

use std::process::Command;

use fireswarm_experiment::{
    comparison::{compare, CompareRequest, Job},
    files,
};

use crate::cli::CompareArgs;

/// Set by `compare` on the runs it starts, to its own pid. A signal that ends a comparison (a
/// scheduler's SIGTERM at its time limit, `kill PID`) reaches the comparison alone; its runs
/// would go on unattended, holding the cores. With this set, a run stops once its parent has
/// gone, and `compare --resume` continues it from its last checkpoint.
const EXIT_WITH_PARENT: &str = "FIRESWARM_EXIT_WITH_PARENT";

/// In a run started by `compare`: a thread that ends the process once the comparison has gone
/// (the run is then a child of another process). Call before the work starts.
pub fn exit_with_parent_if_asked() {
    // The comparison's pid comes with the variable: one that died before this process got
    // here has already handed it to another parent.
    #[cfg(unix)]
    if let Some(parent) = std::env::var(EXIT_WITH_PARENT).ok().and_then(|p| p.parse::<u32>().ok()) {
        std::thread::spawn(move || loop {
            if std::os::unix::process::parent_id() != parent {
                // Its stderr was a pipe to the comparison: the message may have nowhere to go
                // (`eprintln!` would panic on the closed pipe), and the exit must not wait on it.
                let message = "error: the comparison that started this run has ended; stopping \
                               (`compare --resume` continues it)\n";
                let _ = std::io::Write::write_all(&mut std::io::stderr(), message.as_bytes());
                std::process::exit(1);
            }
            std::thread::sleep(std::time::Duration::from_millis(200));
        });
    }
}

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
        suite: args.suite,
    };
    let exe = std::env::current_exe()?;
    // Each run in its own process: one core each, and a crash stays in its run.
    let runner = |job: &Job| -> Result<(), String> {
        let (run, mut cmd) = (&job.run, Command::new(&exe));
        cmd.arg("run").arg(&run.scenario).args(["--method", run.method.name()]);
        cmd.arg("--seed").arg(run.seed.to_string()).arg("--out").arg(&job.dir).arg("--quiet");
        for s in &run.set {
            cmd.arg("--set").arg(s);
        }
        if let Some(k) = run.episodes {
            cmd.arg("--episodes").arg(k.to_string());
        }
        if let Some(k) = run.eval_episodes {
            cmd.arg("--eval-episodes").arg(k.to_string());
        }
        if job.resume {
            cmd.arg("--resume");
        }
        cmd.env(EXIT_WITH_PARENT, std::process::id().to_string());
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
