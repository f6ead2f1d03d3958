//! The fire benchmark's case once, for profilers (callgrind counts its instructions):
//! `cargo build --release -p fireswarm-fire --example fire_case`, then
//! `valgrind --tool=callgrind target/release/examples/fire_case [NX] [NUMERICS] [SECONDS]`.
//! NX (default 400) sets the grid's side; the domain is 10 m cells, the fire the elliptical
//! one of the accuracy tests, grown for SECONDS (default 900).
#![allow(missing_docs)]

use fireswarm_fire::{FireConfig, FireHistory};

fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().expect("NX: a number")).unwrap_or(400);
    // Optional numerics to compare, as TOML: e.g. `fire_case 400 'cfl = 0.9, band_cells = 10'`.
    let numerics = std::env::args().nth(2).map(|t| format!("numerics = {{ {t} }}")).unwrap_or_default();
    let seconds: f64 =
        std::env::args().nth(3).map(|a| a.parse().expect("SECONDS: a number")).unwrap_or(900.0);
    let half = n as f64 * 5.0;
    let cfg: FireConfig = toml::from_str(&format!(
        r#"
        nx = {n}
        ny = {n}
        cell_m = 10.0
        ignition = {{ x_m = {half}, y_m = {half}, radius_m = 50.0 }}
        spread = {{ model = "elliptical", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = 45.0 }}
        {numerics}
        "#
    ))
    .expect("the case parses");
    let model = cfg.validate(std::path::Path::new(".")).expect("the case is valid");
    let started = std::time::Instant::now();
    let history = FireHistory::compute(&model, &[seconds], &mut |_| {});
    let secs = started.elapsed().as_secs_f64();
    let s = history.stats(history.times_s().len() - 1);
    // A hash of the stored history (burned bits, the solver's values near the front, the
    // front's segments: everything a snapshot's every value is computed from), without
    // filling the grid's distances, which no reader asks for: a change that should leave the
    // solution as it is must leave this as it is.
    let hash = history
        .to_bytes()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3));
    println!(
        "{n}x{n}, {seconds} s: {secs:.3} s; head {:.2} m, burned {:.0} m², snapshot hash {hash:016x}",
        s.head_m.unwrap_or(f64::NAN),
        s.burned_area_m2
    );
}
