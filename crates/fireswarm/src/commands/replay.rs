//! `fireswarm replay`: an evaluation episode of a run folder (or of every run of one seed of a
//! comparison folder, side by side) as a self-contained web page and/or a GIF, from the
//! folders' own files (`fireswarm_experiment::replay`).

use fireswarm_experiment::replay::{write, ReplayRequest};
use fireswarm_viz::animation::GifOptions;

use crate::cli::ReplayArgs;

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    let opts = GifOptions { fps: args.fps, width: args.width, every: args.every };
    let request = ReplayRequest {
        dir: args.dir,
        episode: args.episode,
        seed: args.seed,
        out: args.out,
        gif: args.gif.map(|g| (g, opts)),
    };
    for (path, bytes) in write(&request, args.quiet)? {
        println!("wrote {} ({:.2} MB)", path.display(), bytes as f64 / 1e6);
    }
    Ok(())
}
