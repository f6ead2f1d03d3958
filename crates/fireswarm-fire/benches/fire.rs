//! Fire solver speed: the 400 x 400, 900 s elliptical case of the accuracy tests (issue 2),
//! and the same fire on a 2000 x 2000 grid (20 km at 10 m), on one core and on two
//! (`fire.numerics.threads = 2`: the same fire to the bit).
//! `cargo bench -p fireswarm-fire --bench fire` (peak memory: the `fire_case` example under
//! `/usr/bin/time`, docs/performance.md).
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use fireswarm_fire::{FireConfig, FireHistory};

fn case(n: usize, threads: usize) -> fireswarm_fire::FireModel {
    let half = n as f64 * 5.0;
    let cfg: FireConfig = toml::from_str(&format!(
        r#"
        nx = {n}
        ny = {n}
        cell_m = 10.0
        ignition = {{ x_m = {half}, y_m = {half}, radius_m = 50.0 }}
        spread = {{ model = "elliptical", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = 45.0 }}
        numerics = {{ threads = {threads} }}
        "#
    ))
    .unwrap();
    cfg.validate(std::path::Path::new(".")).unwrap()
}

fn elliptical_900s(c: &mut Criterion) {
    let model = case(400, 1);
    let mut group = c.benchmark_group("fire");
    group.sample_size(10);
    group.bench_function("elliptical_400x400_900s", |b| {
        b.iter(|| FireHistory::compute(&model, &[900.0], &mut |_| {}))
    });
    let two = case(400, 2);
    group.bench_function("elliptical_400x400_900s_2threads", |b| {
        b.iter(|| FireHistory::compute(&two, &[900.0], &mut |_| {}))
    });
    let large = case(2000, 1);
    group.bench_function("elliptical_2000x2000_900s", |b| {
        b.iter(|| FireHistory::compute(&large, &[900.0], &mut |_| {}))
    });
    let large_two = case(2000, 2);
    group.bench_function("elliptical_2000x2000_900s_2threads", |b| {
        b.iter(|| FireHistory::compute(&large_two, &[900.0], &mut |_| {}))
    });
    let history = FireHistory::compute(&model, &[600.0, 900.0], &mut |_| {});
    group.sample_size(100);
    group.bench_function("sample_phi_grad_tangent", |b| {
        let mut k = 0u32;
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = 1000.0 + (k % 2000) as f64;
            history.sample(x, 4000.0 - x, 750.0)
        })
    });
    group.finish();
}

criterion_group!(benches, elliptical_900s);
criterion_main!(benches);
