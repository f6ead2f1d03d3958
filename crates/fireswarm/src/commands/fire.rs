//! `fireswarm fire`: simulate (or import) the fire alone and report its front over time.

use fireswarm_fire::{export::fronts_geojson, FireHistory};

use fireswarm_experiment::{config::RunConfig, files, input, progress, rundir::Staging};
use fireswarm_viz::plots;

use crate::cli::FireArgs;

pub fn run(args: FireArgs) -> anyhow::Result<()> {
    let s = RunConfig::load(&args.scenario.scenario, &args.scenario.set)?.scenario;
    if !s.draws_fires() && (args.drawn != 0 || args.seed != 0) {
        return Err(input::bad(format!("--drawn, --seed: {} draws no fires (it has no [draw])", s.name)));
    }
    if args.drawn >= s.config.draw.as_ref().map_or(1, |d| d.pool) {
        return Err(input::bad(format!(
            "--drawn {}: the training pool holds fires 0 to {}",
            args.drawn,
            s.config.draw.as_ref().map_or(0, |d| d.pool - 1)
        )));
    }
    let model = fireswarm_experiment::evaluation::shown_fire(&s, args.seed, args.drawn);
    let mut times = args.times.clone();
    if times.is_empty() {
        return Err(input::bad("--times: give at least one time"));
    }
    if let Some(t) = times.iter().find(|t| !t.is_finite() || **t < 0.0) {
        return Err(input::bad(format!("--times: {t} is not a finite time >= 0 s")));
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    let staging = args.out.as_deref().map(|d| Staging::begin(d, "fire")).transpose()?;

    let bar = progress::bar(1000, "fire", args.scenario.quiet);
    let history = FireHistory::compute(&model, &times, &mut |f| bar.set_position((f * 1000.0) as u64));
    bar.finish_and_clear();
    let stats: Vec<_> = (0..times.len()).map(|k| history.stats(k)).collect();

    if args.json {
        println!("{}", serde_json::to_string_pretty(&stats)?);
    } else {
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
        println!(
            "{:>8} {:>14} {:>12} {:>9} {:>9} {:>9}",
            "t_s", "burned_m2", "perimeter_m", "head_m", "back_m", "flank_m"
        );
        for st in &stats {
            println!(
                "{:>8.0} {:>14.0} {:>12.1} {:>9} {:>9} {:>9}",
                st.t_s,
                st.burned_area_m2,
                st.perimeter_m,
                opt(st.head_m),
                opt(st.back_m),
                opt(st.flank_m)
            );
        }
    }

    if let Some(staging) = staging {
        let dir = staging.path();
        let which: Vec<usize> = (0..times.len()).collect();
        std::fs::write(dir.join(files::FRONTS), serde_json::to_vec(&fronts_geojson(&history, &which))?)?;
        std::fs::write(dir.join(files::FIRE_STATS), serde_json::to_vec_pretty(&stats)?)?;
        let fronts = which.iter().map(|&k| (times[k], history.front(k))).collect();
        plots::draw_fronts(dir, &fronts, &format!("{}: fire fronts", s.name))?;
        let out = staging.commit()?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
