//! `fireswarm keys`: the scenario key reference, generated from the config types.

use fireswarm_experiment::keys;

use crate::cli::KeysArgs;

pub fn run(args: KeysArgs) -> anyhow::Result<()> {
    match args.out {
        Some(path) => keys::write_reference(&path),
        None => {
            print!("{}", keys::reference_markdown()?);
            Ok(())
        }
    }
}
