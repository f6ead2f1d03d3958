//! Mutation fuzz of ESRI ASCII rasters (issue 9): whatever a header or a value says, reading
//! either succeeds with a raster of the promised size or refuses with a message naming the
//! file — it never panics or allocates beyond what the file could hold.
//!
//! CI replays a fixed number of cases (and any saved in `proptest-regressions/`); a longer
//! local run: `PROPTEST_CASES=200000 cargo test -p fireswarm-fire --test fuzz_asc`.

use std::path::Path;

use fireswarm_fire::asc::parse_asc;
use proptest::{
    prelude::*,
    test_runner::{FileFailurePersistence, RngSeed},
};

const VALID: &str = "ncols 4\nnrows 3\nxllcorner 100\nyllcorner 200\ncellsize 10\nNODATA_value -9999\n\
                     1 2 3 4\n5 -9999 7 8\n9 10 11 12\n";

/// Values a hostile or broken file might hold.
fn weird_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e20".to_string()),
        Just("3000000000".to_string()),
        Just("18446744073709551616".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e-300".to_string()),
        Just("2.5".to_string()),
        Just("".to_string()),
        Just("x".to_string()),
        Just("-9999".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (0u32..100_000).prop_map(|v| v.to_string()),
    ]
}

/// One edit of a raster's text, applied to one whitespace-separated word or one line.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, String),
    DeleteLine(usize),
    DuplicateLine(usize),
    InsertLine(usize, String),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (0usize..40, weird_number()).prop_map(|(i, v)| Edit::Replace(i, v)),
        1 => (0usize..12).prop_map(Edit::DeleteLine),
        1 => (0usize..12).prop_map(Edit::DuplicateLine),
        1 => (0usize..12, prop_oneof![Just("ncols 5".to_string()), Just("xllcenter 0".to_string()),
                                      Just("cellsize".to_string()), Just("1 2".to_string()),
                                      Just("#".to_string())])
            .prop_map(|(i, l)| Edit::InsertLine(i, l)),
        1 => (0usize..200).prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, e: &Edit) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    match e {
        Edit::Replace(i, v) => {
            let words: usize = lines.iter().map(|l| l.split_whitespace().count()).sum();
            let mut k = i % words.max(1);
            for l in &mut lines {
                let mut w: Vec<String> = l.split_whitespace().map(String::from).collect();
                if k < w.len() {
                    w[k] = v.clone();
                    *l = w.join(" ");
                    break;
                }
                k -= w.len();
            }
        }
        Edit::DeleteLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            lines.remove(i);
        }
        Edit::DuplicateLine(i) if !lines.is_empty() => {
            let i = i % lines.len();
            lines.insert(i, lines[i].clone());
        }
        Edit::InsertLine(i, l) => lines.insert(i % (lines.len() + 1), l.clone()),
        Edit::Truncate(n) => {
            let joined = lines.join("\n");
            let cut = (*n).min(joined.len());
            return joined[..cut].to_string();
        }
        _ => {}
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        // Failures are saved beside this file (`*.regressions`) and replayed first; the cases
        // themselves come from a fixed seed, so CI replays the same corpus every time
        // (`FUZZ_SEED=N` draws another).
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        rng_seed: RngSeed::Fixed(std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(9)),
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_mutated_raster_is_read_or_refused_never_a_panic(edits in prop::collection::vec(edit(), 1..4)) {
        let text = edits.iter().fold(VALID.to_string(), |t, e| apply(&t, e));
        match parse_asc(&text, Path::new("fuzz.asc")) {
            Ok(r) => {
                let g = r.grid;
                prop_assert!(g.nx >= 2 && g.ny >= 2);
                prop_assert!(g.nx * g.ny <= text.len(), "{} x {} from {} bytes", g.nx, g.ny, text.len());
            }
            Err(e) => prop_assert!(e.to_string().contains("fuzz.asc"), "{e}"),
        }
    }
}
