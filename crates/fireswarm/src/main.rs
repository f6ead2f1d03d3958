//! `fireswarm`: simulate a wildfire front, fly a UAV fleet along it, and write run folders.
//!
//! The work is done by `fireswarm_experiment`; the commands parse arguments, call it and
//! print. `main` maps errors to exit codes: 2 for bad input (a scenario,
//! flag or folder that is refused before any work), 1 for anything else.

mod cli;
mod commands;

use std::process::ExitCode;

use clap::Parser;

/// mimalloc keeps small freed blocks where glibc's allocator hands them back to the system and
/// faults them in again: that mattered when training allocated a candle tensor per operation
/// (docs/performance.md); `GemmDdpg` keeps its buffers, and the candle reference still allocates.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    // Before any thread exists: tensor work runs on one thread (see fireswarm_learn).
    fireswarm_learn::use_one_thread();
    commands::compare::exit_with_parent_if_asked();
    let args = cli::Cli::parse();
    match commands::run(args) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.downcast_ref::<fireswarm_experiment::InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
