//! One module per command; each validates all of its input before any work.

mod check;
pub mod compare;
mod eval;
mod fire;
mod keys;
mod plot;
mod replay;
mod run;
mod suite;

use std::process::ExitCode;

use crate::cli::{Cli, Command};

/// Runs the command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Fire(a) => fire::run(a),
        Command::Check(a) => check::run(a),
        Command::Keys(a) => keys::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Suite(a) => suite::run(a),
    }?;
    Ok(ExitCode::SUCCESS)
}
