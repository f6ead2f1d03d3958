//! Mutation fuzz of scenarios (issue 9): `--set` overrides with hostile values on every key
//! of a built-in, unknown keys, and cut-off scenario files. Each case either loads — and then
//! a small fire, an environment and a few geometric steps run without a panic — or is refused
//! with a message naming the file and a key.
//!
//! CI replays a fixed number of cases (and any saved in `proptest-regressions/`); a longer
//! local run: `PROPTEST_CASES=20000 cargo test -p fireswarm-sim --test fuzz_scenario`.

use std::{path::Path, sync::Arc};

use fireswarm_sim::{
    policy::{Geometric, Policy},
    FireSwarmEnv, Scenario,
};
use proptest::{
    prelude::*,
    test_runner::{FileFailurePersistence, RngSeed},
};

/// Every dotted key of the resolved built-in `paper-5uav`.
fn keys() -> Vec<String> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                _ => out.push(key),
            }
        }
    }
    let text = Scenario::builtin("paper-5uav").unwrap().to_toml();
    let mut out = Vec::new();
    walk("", &text.parse().unwrap(), &mut out);
    out.push("env.no_such_key".into());
    out.push("fire.spread.model".into());
    out
}

fn weird_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1".to_string()),
        Just("2".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("1e20".to_string()),
        Just("3000000000".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e-300".to_string()),
        Just("true".to_string()),
        Just("\"coverage\"".to_string()),
        Just("\"chord\"".to_string()),
        Just("\"isotropic\"".to_string()),
        Just("[]".to_string()),
        Just("[\"phi\", \"phi\"]".to_string()),
        Just("{ x_m = 1.0 }".to_string()),
        Just("".to_string()),
        any::<i32>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (0u32..5000).prop_map(|v| v.to_string()),
    ]
}

/// A loaded scenario is cheap enough to fly: a few steps of the geometric controller, whose
/// actions must be accepted.
fn fly_a_little(s: &Scenario) -> Result<(), String> {
    let g = s.fire.grid();
    let snapshots = s.history_times().len();
    let solver_steps = match &s.fire {
        fireswarm_fire::FireModel::Simulated { numerics, .. } => {
            (s.config.env.start_s + s.config.env.duration_s) * s.fire.max_rate_mps().unwrap_or(0.0)
                / (numerics.cfl * g.cell_m)
        }
        _ => 0.0,
    };
    if g.nx * g.ny > 60 * 60 || snapshots > 400 || s.config.fleet.n_uavs > 50 || solver_steps > 5000.0 {
        return Ok(());
    }
    let fire = Arc::new(s.fire_history(&mut |_| {}));
    let mut env = FireSwarmEnv::new(s, fire);
    let mut policy = Geometric::new(s.config.geometric);
    let mut actions = vec![[0.0; 5]; env.n_agents()];
    env.reset(3);
    for _ in 0..5 {
        policy.act(&env, &mut actions);
        let out = env.step(&actions).map_err(|e| e.to_string())?;
        if out.terminated[0] || out.truncated[0] {
            break;
        }
    }
    Ok(())
}

/// Small, cheap fire first; the mutations come after it and may undo it.
const SMALL: [&str; 3] = ["fire.nx=40", "fire.ny=40", "fire.cell_m=100"];

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        // Failures are saved beside this file (`*.regressions`) and replayed first; the cases
        // themselves come from a fixed seed, so CI replays the same corpus every time
        // (`FUZZ_SEED=N` draws another).
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        rng_seed: RngSeed::Fixed(std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(9)),
        ..ProptestConfig::default()
    })]

    #[test]
    fn overrides_load_or_are_refused_never_a_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), weird_value()), 1..4),
    ) {
        let keys = keys();
        let mut set: Vec<String> = SMALL.iter().map(|s| s.to_string()).collect();
        set.extend(edits.iter().map(|(i, v)| format!("{}={v}", i.get(&keys))));
        let t0 = std::time::Instant::now();
        match Scenario::load("paper-5uav", &set) {
            Ok(s) => {
                let flown = fly_a_little(&s);
                if t0.elapsed().as_secs_f64() > 0.3 {
                    eprintln!("slow case ({:.1} s): {set:?}", t0.elapsed().as_secs_f64());
                }
                prop_assert!(flown.is_ok(), "{set:?}: {flown:?}");
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert!(e.contains("key `") || e.contains("--set"), "{set:?}: {e}");
            }
        }
    }

    #[test]
    fn a_cut_off_scenario_file_loads_or_is_refused_never_a_panic(cut in 0usize..4000) {
        let text = Scenario::builtin("paper-3uav").unwrap().to_toml();
        let cut = text.char_indices().map(|(i, _)| i).take_while(|&i| i <= cut).last().unwrap_or(0);
        let text = &text[..cut];
        let small = SMALL.map(String::from);
        match Scenario::from_toml_with(text, "cut.toml", "cut", Path::new("."), &small) {
            Ok(s) => {
                let flown = fly_a_little(&s);
                prop_assert!(flown.is_ok(), "cut at {cut}: {flown:?}");
            }
            Err(e) => prop_assert!(e.to_string().contains("cut.toml") || e.to_string().contains("--set"), "{e}"),
        }
    }
}

/// What the fuzz found (issue 9), kept as fixed cases: each hung, overflowed into NaN
/// actions, or allocated without bound before it was refused.
#[test]
fn inputs_the_fuzz_found_are_refused_with_their_key() {
    for (set, key) in [
        ("fire.cell_m=1e300", "fire.cell_m"),
        ("fire.spread.head_mps=89901937", "fire.spread"),
        ("env.substeps=3000000000", "env.substeps"),
        ("env.duration_s=1e300", "env.duration_s"),
        ("fire.numerics.cfl=1e-300", "fire.spread"),
        ("env.d_des=1e-300", "env.d_des"),
        ("fleet.jitter_m=1e20", "fleet.jitter_m"),
    ] {
        let e = Scenario::load("paper-5uav", &[set.to_string()]).unwrap_err().to_string();
        assert!(e.contains(&format!("`{key}`")), "{set}: {e}");
    }
}
