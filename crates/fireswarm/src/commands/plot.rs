//! `fireswarm plot`: redraw a run folder's pictures from its files.

use fireswarm_experiment::{files, input::bad, records::Summary};
use fireswarm_viz::plots;

use crate::cli::PlotArgs;

pub fn run(args: PlotArgs) -> anyhow::Result<()> {
    if !args.dir.join(Summary::FILE).exists() {
        return Err(bad(format!("{}: not a run folder (no summary.json)", args.dir.display())));
    }
    let s = Summary::read(&args.dir)?;
    plots::draw_run(
        &args.dir,
        &files::pictures_of(&args.dir),
        &format!("{} — {} (seed {})", s.scenario, s.method, s.seed),
    )?;
    println!("redrew the plots in {}", args.dir.display());
    Ok(())
}
