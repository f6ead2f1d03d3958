//! The solver with a rate that varies in time and space (SPEC §10, `R(x, t, n)`), against
//! exact fronts where they exist:
//!
//! - a wind shift: a convex spread shape `E1` for `t1` seconds, then `E2`, from a disk `D`.
//!   By the Hopf–Lax formula the burned set is the Minkowski sum `D ⊕ t1 E1 ⊕ (t − t1) E2`;
//!   its support function is the sum of the parts', and a shape's support function is its
//!   Hamiltonian, so the exact signed distance of a point `x` to the burned set is
//!   `max_n [(x − c)·n − r0 − t1 H1(n) − (t − t1) H2(n)]` over unit normals `n`;
//! - a straight front crossing a step in the rate multiplier: its position is piecewise
//!   linear in time, with the slope changing where it meets the step;
//! - a patchy (smooth random) multiplier field, where no exact front is known: the burned area
//!   converges as the cell is halved.

use std::{f64::consts::PI, sync::Arc};

use fireswarm_fire::{
    contour::{negative_area, polylines},
    history::initial_phi,
    Grid, Ignition, LevelSet, NumericsConfig, SpreadShape,
};

fn grid(n: usize, cell_m: f64) -> Grid {
    Grid { nx: n, ny: n, cell_m, x0_m: 0.0, y0_m: 0.0 }
}

/// The exact signed distance to `disk(c, r0) ⊕ Σ t_k E_k` at `x`.
fn minkowski_distance(c: (f64, f64), r0: f64, parts: &[(f64, SpreadShape)], x: (f64, f64)) -> f64 {
    (0..1440)
        .map(|k| {
            let a = k as f64 * 2.0 * PI / 1440.0;
            let n = (a.cos(), a.sin());
            let support: f64 = r0 + parts.iter().map(|(t, e)| t * e.hamiltonian(n.0, n.1)).sum::<f64>();
            (x.0 - c.0) * n.0 + (x.1 - c.1) * n.1 - support
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The largest |exact signed distance| over the computed front's vertices.
fn worst_front_error(g: &Grid, phi: &[f64], exact: impl Fn((f64, f64)) -> f64) -> f64 {
    let lines = polylines(g, phi);
    assert!(!lines.is_empty(), "no front");
    lines.iter().flatten().map(|&p| exact(p).abs()).fold(0.0, f64::max)
}

#[test]
fn a_wind_shift_grows_the_minkowski_sum_of_both_shapes() {
    let (n, cell) = (241, 10.0);
    let g = grid(n, cell);
    let c = (1200.0, 1200.0);
    let r0 = 60.0;
    let phi0 = initial_phi(&g, &[Ignition { x_m: c.0, y_m: c.1, radius_m: r0 }]);
    let e1 = SpreadShape::elliptical(1.0, 6.0, 0.0);
    let e2 = SpreadShape::elliptical(1.0, 6.0, 120.0);
    let (t1, t) = (300.0, 700.0);
    let mut ls = LevelSet::new(g, e1, NumericsConfig::default(), phi0.clone()).with_shifts(vec![(t1, e2)]);
    ls.advance_to(t);
    let exact = |x| minkowski_distance(c, r0, &[(t1, e1), (t - t1, e2)], x);
    let err = worst_front_error(&g, ls.phi(), exact);
    assert!(err < 0.6 * cell, "front {err:.2} m off the Hopf–Lax set");
    // The same front without the shift misses it by far: the test can tell them apart.
    let mut steady = LevelSet::new(g, e1, NumericsConfig::default(), phi0);
    steady.advance_to(t);
    let off = worst_front_error(&g, steady.phi(), exact);
    assert!(off > 100.0, "without the shift only {off:.1} m off");
    eprintln!("wind shift: front within {err:.2} m of the Hopf–Lax set ({off:.0} m without the shift)");
}

#[test]
fn a_straight_front_crossing_a_rate_step_moves_piecewise_linearly() {
    let (n, cell) = (201, 5.0);
    let g = grid(n, cell);
    let (x0, step_x, rate, m2) = (100.0, 400.0, 1.0, 0.4);
    // A plane front at x = x0, burned to its left, spreading to +x.
    let phi0: Vec<f64> = (0..g.len()).map(|k| g.node_xy(k % n, k / n).0 - x0).collect();
    let field: Arc<[f64]> =
        (0..g.len()).map(|k| if g.node_xy(k % n, k / n).0 < step_x { 1.0 } else { m2 }).collect();
    let mut ls = LevelSet::new(g, SpreadShape::isotropic(rate), NumericsConfig::default(), phi0)
        .with_rate_field(field);
    let arrives = (step_x - x0) / rate;
    let exact = |t: f64| if t <= arrives { x0 + rate * t } else { step_x + m2 * rate * (t - arrives) };
    let mut front = Vec::new();
    for t in [100.0, 200.0, 400.0, 500.0, 600.0] {
        ls.advance_to(t);
        // The front along the middle row: where Phi changes sign.
        let j = n / 2;
        let row = &ls.phi()[j * n..(j + 1) * n];
        let i = (0..n - 1).find(|&i| row[i] < 0.0 && row[i + 1] >= 0.0).expect("a crossing");
        let x = g.node_xy(i, j).0 + cell * row[i] / (row[i] - row[i + 1]);
        // The step lies between two nodes' rates: its place is known to within a cell.
        assert!((x - exact(t)).abs() < cell, "t = {t}: front at {x:.2} m, exact {:.2} m", exact(t));
        front.push((t, x));
    }
    eprintln!("rate step: front {front:.2?}");
    // On either side of the step the front moves at its own rate: piecewise linear.
    let slope = |a: usize, b: usize| (front[b].1 - front[a].1) / (front[b].0 - front[a].0);
    assert!((slope(0, 1) - rate).abs() < 0.01 * rate, "before the step {:.4} m/s", slope(0, 1));
    assert!((slope(2, 3) - m2 * rate).abs() < 0.01 * m2 * rate, "after it {:.4} m/s", slope(2, 3));
    assert!((slope(3, 4) - m2 * rate).abs() < 0.01 * m2 * rate, "after it {:.4} m/s", slope(3, 4));
}

/// A smooth random multiplier in [0.3, 1.7]: a few Gaussian bumps, fixed by their centres.
fn patchy(g: &Grid) -> Arc<[f64]> {
    let bumps = [(600.0, 900.0, 0.7), (1100.0, 700.0, -0.6), (900.0, 1300.0, 0.5), (1400.0, 1200.0, -0.5)];
    (0..g.len())
        .map(|k| {
            let (x, y) = g.node_xy(k % g.nx, k / g.nx);
            let v: f64 = bumps
                .iter()
                .map(|&(bx, by, amp)| {
                    amp * (-((x - bx).powi(2) + (y - by).powi(2)) / (2.0 * 250.0f64.powi(2))).exp()
                })
                .sum();
            (1.0 + v).clamp(0.3, 1.7)
        })
        .collect()
}

fn patchy_area(cell: f64) -> f64 {
    let n = (2000.0 / cell) as usize + 1;
    let g = grid(n, cell);
    let phi0 = initial_phi(&g, &[Ignition { x_m: 1000.0, y_m: 1000.0, radius_m: 80.0 }]);
    let mut ls = LevelSet::new(g, SpreadShape::elliptical(1.0, 5.0, 30.0), NumericsConfig::default(), phi0)
        .with_rate_field(patchy(&g));
    ls.advance_to(400.0);
    negative_area(&g, ls.phi())
}

#[test]
fn a_patchy_field_converges_as_the_cell_is_halved() {
    let (a20, a10, a5) = (patchy_area(20.0), patchy_area(10.0), patchy_area(5.0));
    let (d1, d2) = ((a20 - a10).abs(), (a10 - a5).abs());
    assert!(d2 < 0.6 * d1, "area 20 m {a20:.0}, 10 m {a10:.0}, 5 m {a5:.0}: differences {d1:.0}, {d2:.0}");
    eprintln!("patchy field: burned area {a20:.0} / {a10:.0} / {a5:.0} m² at 20 / 10 / 5 m");
    assert!(d2 / a5 < 0.005, "the 10 m fire within 0.5 % of the 5 m one: {d2:.0} of {a5:.0} m²");
}

#[test]
fn a_unit_field_and_no_shift_change_nothing() {
    let g = grid(101, 10.0);
    let phi0 = initial_phi(&g, &[Ignition { x_m: 500.0, y_m: 500.0, radius_m: 50.0 }]);
    let shape = SpreadShape::elliptical(1.2, 5.0, 45.0);
    let mut plain = LevelSet::new(g, shape, NumericsConfig::default(), phi0.clone());
    let ones: Arc<[f64]> = vec![1.0; g.len()].into();
    let mut unit = LevelSet::new(g, shape, NumericsConfig::default(), phi0).with_rate_field(ones);
    plain.advance_to(200.0);
    unit.advance_to(200.0);
    assert_eq!(plain.phi(), unit.phi(), "a multiplier of 1 is the same fire to the bit");
}
