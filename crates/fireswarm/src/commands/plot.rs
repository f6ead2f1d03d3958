//! `fireswarm plot`: redraw a run folder's pictures from its files.

use anyhow::Context;

use crate::{cli::PlotArgs, input::bad, plots};

pub fn run(args: PlotArgs) -> anyhow::Result<()> {
    let summary = args.dir.join("summary.json");
    if !summary.exists() {
        return Err(bad(format!("{}: not a run folder (no summary.json)", args.dir.display())));
    }
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&summary).with_context(|| format!("reading {}", summary.display()))?,
    )
    .with_context(|| format!("parsing {}", summary.display()))?;
    let title = format!(
        "{} — {} (seed {})",
        v["scenario"].as_str().unwrap_or("?"),
        v["method"].as_str().unwrap_or("?"),
        v["seed"].as_u64().unwrap_or(0)
    );
    plots::draw_run(&args.dir, &title)?;
    println!("redrew the plots in {}", args.dir.display());
    Ok(())
}
