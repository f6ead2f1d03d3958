//! The bytes a run writes, pinned: the SHA-256 of `summary.json` (its `format` and
//! `spacing_cv_around` lines left out: the fields added since the hashes were taken, before
//! the configuration and crate refactoring of issue 24), `trajectories.csv` and `metrics.csv` (its `wall_s` column left
//! out) for every method on a small budget. A refactoring that changes no numbers leaves them
//! as they are; a change that means to change a number updates them here and says why in its
//! commit.
//!
//! The learners' matrix products use the `gemm` crate's kernel for this machine's SIMD
//! width; the hashes are those of the x86-64 machines CI runs on.

use fireswarm_experiment::{config::FORMAT, files, Experiment, Method, RunRequest};
use sha2::{Digest, Sha256};

/// `(method, summary.json, trajectories.csv, metrics.csv)`.
const PINNED: [(Method, &str, &str, &str); 6] = [
    (
        Method::Geometric,
        "7e3c0d290bca2c5c79ca0505bca859bcaf81b8b542323351a8cc4bea9ab60df3",
        "a566b6a97a50e770871aa36b165fcdf991b5a64ab4db3bb883840fd6058f4486",
        "",
    ),
    (
        Method::Ddpg,
        "743a79a10f55c5d41f72fb08a1740fe72b5292c7f2c6ad944ac2fc2108fc2f53",
        "0604a47350e234eaa0cd8ec4543a360f6dfe8ce7e17370ed6ed7e11f78aa776d",
        "25097787b280cb60dc7e9e2721858efffc51e9965fef5cd23331f999e3934fca",
    ),
    (
        Method::Fedavg,
        "37cc966c97a6d1d2a007df86a0ed0c850731893d4de657693a6e53b26137432f",
        "e126dfd307353206dea3c23397edce8f4c2b87d9602e3cb01252163fb3df8d4f",
        "4be82816b4a7083b2ca68e56b625796600deb109c50d9490bdcec3fa4ec757bf",
    ),
    (
        Method::Weighted,
        "e71b595a090a301997eee51be4a6d2e679c17201d24c7278d07a135a505eee46",
        "6f4bbf33c92928cde819ad34822dda80deab898ba4eec7adf31657ce93de217e",
        "d72a7e0799da396435233a68e9073b96fb02399273b26f92425048c8d317f54c",
    ),
    (
        Method::Vdn,
        "053839df86ea9c2d9f984607c70bf3eadc3c9c54faabd6ccceabd0a64268aeaa",
        "cb2ea74f28e8581064802905742e7bfaa2252e89f79a9eaa42b75889dbb39011",
        "b46c8bff537973397ff4e6b5d0599ec367416348427138c8f4c658e17189e4dc",
    ),
    (
        Method::Shared,
        "69119b8e2e6b4e797f4e7b94bde804cbb0388ba3e344ae372b5379cc62c9adc4",
        "b4e0614c42af8661cc974bbf39db654d316a8a902ed45d5d5af8a639a193969e",
        "eca7166f86fc353868b0a1ad0c6565fbd9b63ba1607056e9823e9711d4a9867c",
    ),
];

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// `metrics.csv` without its wall-clock column.
fn without_wall_time(csv: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let wall = header.iter().position(|c| *c == "wall_s").expect("metrics.csv has a wall_s column");
    let keep = |line: &str| {
        let cells: Vec<&str> = line.split(',').collect();
        cells.iter().enumerate().filter(|(i, _)| *i != wall).map(|(_, c)| *c).collect::<Vec<_>>().join(",")
    };
    std::iter::once(keep(&header.join(","))).chain(lines.map(keep)).map(|l| l + "\n").collect()
}

#[test]
fn every_method_writes_the_pinned_bytes() {
    let root = tempfile::tempdir().unwrap();
    let mut seen = Vec::new();
    for (method, ..) in PINNED {
        let request = RunRequest {
            set: vec!["env.duration_s=60".into(), "ddpg.warmup_steps=50".into()],
            seed: 7,
            episodes: method.learns().then_some(2),
            eval_episodes: Some(1),
            ..RunRequest::new("paper-3uav", method)
        };
        let out = root.path().join(method.name());
        Experiment::load(&request).unwrap().run(&out, false, true).unwrap();
        let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
        let metrics = if method.learns() {
            sha256(without_wall_time(&read(files::METRICS)).as_bytes())
        } else {
            String::new()
        };
        let summary = read(files::SUMMARY);
        let format = format!("  \"format\": {FORMAT},\n");
        assert!(summary.contains(&format), "summary.json records its format: {summary}");
        let summary: String = summary
            .replacen(&format, "", 1)
            .split_inclusive('\n')
            .filter(|line| !line.contains("\"spacing_cv_around\""))
            .collect();
        seen.push((
            method,
            sha256(summary.as_bytes()),
            sha256(read(files::TRAJECTORIES).as_bytes()),
            metrics,
        ));
    }
    let pinned: Vec<_> =
        PINNED.iter().map(|(m, a, b, c)| (*m, a.to_string(), b.to_string(), c.to_string())).collect();
    assert_eq!(seen, pinned, "what this checkout writes (method, summary, trajectories, metrics): {seen:#?}");
}
