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
        "c2b840fcf5fc23b82e2073c666a4a7d5be5e525f73b69144b470ebd681811d20",
        "bd6af3e07e58c3716ff24bbfe33233dda5024ae75df0b08fc8fe85e683884e7e",
        "",
    ),
    (
        Method::Ddpg,
        "4dc99ada2df0ca0b295c9f0cf0a27a19007885e65f0452533a25c85f3bd08587",
        "07de51dd8e98a0293bddaa5302c92a3f8f1c3c1096164d7a8914e849862c8938",
        "25097787b280cb60dc7e9e2721858efffc51e9965fef5cd23331f999e3934fca",
    ),
    (
        Method::Fedavg,
        "653f8ec99102b8bc619923b6a0c5fff921e2b7051e1a063934e1a43607c6034d",
        "f2e4e2cf0676ca5671c199f14362a0d38f3b41ac9d56aee695e0a9253e479319",
        "4be82816b4a7083b2ca68e56b625796600deb109c50d9490bdcec3fa4ec757bf",
    ),
    (
        Method::Weighted,
        "844f1a60f2de475396604b0eeabc511fc5b71028e238e72d07a65afe524add0e",
        "8b0319ffc7c5005ab7f0b2ad98f7b577dd1679f8249a2065cc80f3f24ec88b60",
        "d72a7e0799da396435233a68e9073b96fb02399273b26f92425048c8d317f54c",
    ),
    (
        Method::Vdn,
        "ae075d1d47a699d0dddc7ba46e35900de3ea3d6189816e7dbab7b2c05ce2489b",
        "9ef8d2eb8103b8d15178d90ff47a77cc13088e5cf3217afabea71e051f243f0e",
        "15e687d8994135c38c9092cb7efdc3158880d87d197c2885ed063a05dbeb04b4",
    ),
    (
        Method::Shared,
        "a0a274281fa4bf8d0305bc5250f25af4cad721a6f7f67356e94abdfa11ab95e2",
        "d57fc92011d01f0c6a660aa74ce81f39e0b81c66e35f160a80dfb378cb511d59",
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
