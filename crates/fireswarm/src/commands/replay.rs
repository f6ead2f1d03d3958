//! `fireswarm replay`: an evaluation episode of a run folder (or of every run of one seed of a
//! comparison folder, side by side) as a self-contained web page and/or a GIF, from the
//! folders' own files. Everything is read and checked before anything is written.

use std::path::PathBuf;

use fireswarm_experiment::{
    evaluation::fire_history,
    files,
    input::bad,
    replay::{write_atomic, Replay, RunEpisode},
    replay_gif::{write_gif, GifOptions},
};

use crate::cli::ReplayArgs;

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    let comparison = args.dir.join(files::COMPARE).is_file();
    let (runs, title, default_out) = if comparison {
        if args.gif.is_some() {
            return Err(bad("--gif: takes a run folder; for a comparison, name one of its runs/ folders"));
        }
        let request: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(args.dir.join(files::COMPARE))?)
                .map_err(|e| bad(format!("{}: {e}", args.dir.join(files::COMPARE).display())))?;
        let seeds: Vec<u64> =
            request["seeds"].as_array().into_iter().flatten().filter_map(|s| s.as_u64()).collect();
        let methods: Vec<String> = request["methods"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|m| m.as_str().map(String::from))
            .collect();
        let seed = args.seed.or(seeds.first().copied()).ok_or_else(|| bad("compare.json lists no seeds"))?;
        if !seeds.contains(&seed) {
            return Err(bad(format!("--seed {seed}: the comparison ran seeds {seeds:?}")));
        }
        let suffix = format!("-seed{seed}");
        let mut names: Vec<String> = std::fs::read_dir(args.dir.join(files::RUNS))
            .map_err(|e| bad(format!("{}: {e}", args.dir.join(files::RUNS).display())))?
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(&suffix) && !n.starts_with('.'))
            .collect();
        // The comparison's method order, variants grouped.
        let rank = |n: &String| {
            let stem = &n[..n.len() - suffix.len()];
            let method = stem.rsplit('-').next().unwrap_or(stem);
            (methods.iter().position(|m| m == method).unwrap_or(usize::MAX), n.clone())
        };
        names.sort_by_key(rank);
        if names.is_empty() {
            return Err(bad(format!(
                "{}: no finished runs of seed {seed}",
                args.dir.join(files::RUNS).display()
            )));
        }
        let runs = names
            .iter()
            .map(|n| RunEpisode::read(&args.dir.join(files::RUNS).join(n), args.episode))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let title =
            format!("{}: every method, seed {seed}, episode {}", runs[0].summary.scenario, args.episode);
        (runs, title, args.dir.join(format!("replay-seed{seed}-episode{}.html", args.episode)))
    } else {
        let run = RunEpisode::read(&args.dir, args.episode)?;
        let s = &run.summary;
        let title =
            format!("{} — {} (seed {}), episode {}", s.scenario, s.method.name(), s.seed, args.episode);
        let out = args.dir.join(format!("replay-episode{}.html", args.episode));
        (vec![run], title, out)
    };
    let opts = GifOptions { fps: args.fps, width: args.width, every: args.every };
    if args.gif.is_some() {
        // Refused now rather than after the fire is computed.
        if !(1..=100).contains(&opts.fps) || !(64..=4096).contains(&opts.width) || opts.every == 0 {
            return Err(bad(format!(
                "--fps must be 1-100, --width 64-4096 and --every >= 1; got {}, {}, {}",
                opts.fps, opts.width, opts.every
            )));
        }
    }
    let html_out: Option<PathBuf> = match (&args.out, &args.gif) {
        (Some(o), _) => Some(o.clone()),
        (None, Some(_)) => None,
        (None, None) => Some(default_out),
    };
    for p in html_out.iter().chain(args.gif.iter()) {
        let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        if !parent.is_dir() {
            return Err(bad(format!("{}: its folder does not exist", p.display())));
        }
    }
    let fire = fire_history(&runs[0].scenario, args.quiet);
    let replay = Replay::new(title, &runs, &fire);
    if let Some(out) = &html_out {
        let html = replay.html()?;
        write_atomic(out, html.as_bytes())?;
        println!("wrote {} ({:.1} MB)", out.display(), html.len() as f64 / 1e6);
    }
    if let Some(gif) = &args.gif {
        let bytes = write_gif(&replay.panels[0], &fire, gif, opts)?;
        println!("wrote {} ({:.1} MB)", gif.display(), bytes as f64 / 1e6);
    }
    Ok(())
}
