//! Accuracy of the level-set solver against exact fronts (SPEC §9, issue 2).
//!
//! A fire grown from a disk of radius r0 for t seconds is the disk enlarged by t times the
//! spread shape (a Minkowski sum): its head, back and flank distances are r0 + t * rate, and
//! its area is pi r0² + 2 r0 t P + t² A for an ellipse of perimeter P and area A per second².

use std::f64::consts::PI;

use fireswarm_fire::{FireConfig, FireHistory, FireStats, SpreadShape};

const T_END: f64 = 900.0;
const R0: f64 = 50.0;

fn run(cfg_toml: &str) -> FireStats {
    history(cfg_toml, &[T_END]).stats(0)
}

fn history(cfg_toml: &str, times_s: &[f64]) -> FireHistory {
    let cfg: FireConfig = toml::from_str(cfg_toml).unwrap();
    let model = cfg.validate(std::path::Path::new(".")).unwrap();
    FireHistory::compute(&model, times_s, &mut |_| {})
}

fn grid_toml(n: usize, cell: f64) -> String {
    let c = (n - 1) as f64 * cell / 2.0;
    format!("nx = {n}\nny = {n}\ncell_m = {cell}\nignition = {{ x_m = {c}, y_m = {c}, radius_m = {R0} }}\n")
}

/// The 400 × 400, 10 m grid's elliptical fire toward `wind_deg`.
fn elliptical_toml(wind_deg: f64) -> String {
    format!(
        "{}spread = {{ model = \"elliptical\", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = {wind_deg} }}",
        grid_toml(400, 10.0)
    )
}

fn elliptical(n: usize, cell: f64, wind_deg: f64) -> FireStats {
    run(&format!(
        "{}spread = {{ model = \"elliptical\", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = {wind_deg} }}",
        grid_toml(n, cell)
    ))
}

/// Area of (disk r0) ⊕ t·(ellipse with semi-axes a, b): Steiner's formula for convex sets.
fn minkowski_area(shape: &SpreadShape, t: f64) -> f64 {
    let a = 0.5 * (shape.head_mps + shape.back_mps) * t;
    let b = shape.flank_mps * t;
    // Ramanujan's second approximation of the ellipse perimeter (relative error ~1e-10 here).
    let h = ((a - b) / (a + b)).powi(2);
    let perimeter = PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
    PI * R0 * R0 + R0 * perimeter + PI * a * b
}

#[test]
fn circle_grows_at_the_spread_rate() {
    let s = run(&format!("{}spread = {{ model = \"isotropic\", rate_mps = 1.33 }}", grid_toml(400, 10.0)));
    let r = R0 + 1.33 * T_END;
    for (name, d) in [("head", s.head_m), ("back", s.back_m), ("flank", s.flank_m)] {
        let d = d.unwrap();
        assert!((d - r).abs() < 3.0, "{name} radius {d} vs {r}");
    }
    let area = PI * r * r;
    assert!((s.burned_area_m2 / area - 1.0).abs() < 0.005, "area {} vs {area}", s.burned_area_m2);
}

#[test]
fn ellipse_matches_head_back_flank_and_area() {
    let s = elliptical(400, 10.0, 45.0);
    let shape = SpreadShape::elliptical(1.33, 6.0, 45.0);
    let expect = [
        ("head", s.head_m, R0 + shape.head_mps * T_END),
        ("back", s.back_m, R0 + shape.back_mps * T_END),
        ("flank", s.flank_m, R0 + shape.flank_mps * T_END),
    ];
    for (name, got, want) in expect {
        let got = got.unwrap();
        assert!((got - want).abs() < 3.0, "{name}: {got} m vs exact {want} m");
    }
    let area = minkowski_area(&shape, T_END);
    assert!((s.burned_area_m2 / area - 1.0).abs() < 0.005, "area {} vs {area}", s.burned_area_m2);
}

#[test]
fn head_distance_does_not_depend_on_grid_alignment() {
    let along = elliptical(400, 10.0, 0.0).head_m.unwrap();
    let diagonal = elliptical(400, 10.0, 45.0).head_m.unwrap();
    assert!((along / diagonal - 1.0).abs() < 0.01, "0°: {along} m, 45°: {diagonal} m");
}

#[test]
fn two_ignitions_merge_into_the_union_of_their_fronts() {
    // Two isotropic fires 1200 m apart, each reaching 1247 m: the front is the union of two
    // disks, whose area is 2 pi r² minus the lens where they overlap.
    let cfg = "nx = 400\nny = 400\ncell_m = 10.0\n\
        ignition = [{ x_m = 1400.0, y_m = 2000.0, radius_m = 50.0 }, { x_m = 2600.0, y_m = 2000.0, radius_m = 50.0 }]\n\
        spread = { model = \"isotropic\", rate_mps = 1.33 }";
    let s = run(cfg);
    let r = R0 + 1.33 * T_END;
    let d: f64 = 1200.0;
    let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
    let area = 2.0 * PI * r * r - lens;
    assert!((s.burned_area_m2 / area - 1.0).abs() < 0.005, "area {} vs {area}", s.burned_area_m2);
}

#[test]
fn errors_shrink_when_the_cell_is_halved() {
    let shape = SpreadShape::elliptical(1.33, 6.0, 45.0);
    let exact = minkowski_area(&shape, T_END);
    let head = R0 + shape.head_mps * T_END;
    let coarse = elliptical(200, 20.0, 45.0);
    let fine = elliptical(400, 10.0, 45.0);
    let area_err = |s: &FireStats| (s.burned_area_m2 - exact).abs();
    let head_err = |s: &FireStats| (s.head_m.unwrap() - head).abs();
    assert!(area_err(&fine) < area_err(&coarse), "area: {} -> {}", area_err(&coarse), area_err(&fine));
    assert!(head_err(&fine) < head_err(&coarse), "head: {} -> {}", head_err(&coarse), head_err(&fine));
}

#[test]
fn phi_stays_a_distance_near_the_front_and_samples_are_finite_everywhere() {
    let cfg: FireConfig = toml::from_str(&format!(
        "{}spread = {{ model = \"elliptical\", head_mps = 1.33, midflame_wind_mps = 6.0, wind_deg = 45.0 }}",
        grid_toml(400, 10.0)
    ))
    .unwrap();
    let model = cfg.validate(std::path::Path::new(".")).unwrap();
    let history = FireHistory::compute(&model, &[450.0, 900.0], &mut |_| {});
    let grid = *history.grid();
    let phi = history.snapshot(1);
    // Outside the fire and on the front itself the exact solution is a distance function;
    // inside, just behind the sharp head, it is not (characteristics from the flanks meet
    // there), so the check is on the nodes from one cell inside to two cells outside.
    let mut worst: f64 = 0.0;
    for j in 1..grid.ny - 1 {
        for i in 1..grid.nx - 1 {
            let k = grid.index(i, j);
            if phi[k] < -grid.cell_m || phi[k] > 2.0 * grid.cell_m {
                continue;
            }
            let gx = (phi[k + 1] - phi[k - 1]) / (2.0 * grid.cell_m);
            let gy = (phi[k + grid.nx] - phi[k - grid.nx]) / (2.0 * grid.cell_m);
            worst = worst.max((gx.hypot(gy) - 1.0).abs());
        }
    }
    assert!(worst < 0.05, "| |grad Phi| - 1 | reaches {worst} near the front");
    // Sampling anywhere, at any time (before, between and after snapshots), is finite; the
    // tangent is unit or zero.
    for a in 0..40 {
        for b in 0..40 {
            let (x, y) = (-50.0 + a as f64 * 105.0, -50.0 + b as f64 * 105.0);
            for t in [0.0, 600.0, 2000.0] {
                let s = history.sample(x, y, t);
                assert!(s.phi_m.is_finite() && s.grad.0.is_finite() && s.grad.1.is_finite());
                let n = s.tangent.0.hypot(s.tangent.1);
                assert!(n == 0.0 || (n - 1.0).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn phi_is_a_signed_distance_inside_the_burned_area_too() {
    // A circle of radius r0 + U t: Phi at a point d metres from the centre is d - r, on both
    // sides of the front. (The solver's own values inside plateau near -r0; the stored
    // snapshots are re-distanced.)
    let cfg: FireConfig = toml::from_str(&format!(
        "{}spread = {{ model = \"isotropic\", rate_mps = 1.0 }}",
        grid_toml(201, 10.0)
    ))
    .unwrap();
    let model = cfg.validate(std::path::Path::new(".")).unwrap();
    let t = 300.0;
    let history = FireHistory::compute(&model, &[t], &mut |_| {});
    let (c, r) = (1000.0, R0 + t);
    for d in [0.0, 60.0, 200.0, 330.0, 500.0] {
        let phi = history.sample(c + d, c, t).phi_m;
        assert!((phi - (d - r)).abs() < 3.0, "Phi {phi} at {d} m from the centre, want {}", d - r);
    }
}

/// The burned area of a disk grown by an ellipse is centred where the ellipse is: the
/// ignition moved downwind by `t (head - back) / 2` (the `angular` neighbour rule's centre).
#[test]
fn the_burned_centroid_moves_downwind_by_half_the_head_back_difference() {
    let history = history(&elliptical_toml(30.0), &[0.0, 600.0]);
    let shape = SpreadShape::elliptical(1.33, 6.0, 30.0);
    let c = 399.0 * 10.0 / 2.0;
    let shift = 0.5 * (shape.head_mps - shape.back_mps) * 600.0;
    let expect = [(c, c), (c + shift * shape.wind_dir.0, c + shift * shape.wind_dir.1)];
    for (got, want) in history.burned_centroids().into_iter().zip(expect) {
        let (x, y) = got.unwrap();
        assert!((x - want.0).hypot(y - want.1) < 5.0, "centroid ({x}, {y}) vs {want:?}");
    }
}

/// The front of a disk grown by an ellipse is symmetric through its centre: two points
/// opposite each other through it, at the head and the back or on either flank, are half the
/// front apart along it (the `along` neighbour rule's measure), however near in the plane.
#[test]
fn points_opposite_through_the_centre_are_half_the_front_apart_along_it() {
    let history = history(&elliptical_toml(30.0), &[600.0]);
    let shape = SpreadShape::elliptical(1.33, 6.0, 30.0);
    let c = 399.0 * 10.0 / 2.0;
    let shift = 0.5 * (shape.head_mps - shape.back_mps) * 600.0;
    let centre = (c + shift * shape.wind_dir.0, c + shift * shape.wind_dir.1);
    let (along, across) = (shape.wind_dir, (-shape.wind_dir.1, shape.wind_dir.0));
    for (axis, reach_m) in [(along, 1500.0), (across, 600.0)] {
        let at = |sign: f64| {
            let (x, y) = (centre.0 + sign * reach_m * axis.0, centre.1 + sign * reach_m * axis.1);
            history.front_share_at(x, y, 600.0).unwrap()
        };
        let share = fireswarm_fire::front_loop::share_between(at(1.0), at(-1.0));
        assert!((share - 0.5).abs() < 0.01, "axis {axis:?}: {share}");
    }
}
