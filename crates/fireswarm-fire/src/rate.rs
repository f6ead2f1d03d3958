//! The spatial operator of the level-set solver, `-H(grad Phi)` at every band node: WENO5
//! one-sided derivatives and the Roe scheme with Lax–Friedrichs entropy fix (see
//! [`crate::levelset`] for the numerics and their sources).
//!
//! It is most of a fire's time, so the band is evaluated several nodes at a time in the
//! widest SIMD registers the CPU has (`pulp` picks them at run time: eight `f64` lanes with
//! AVX-512, four with AVX2, one on a CPU with neither). Every lane does the scalar code's operations in the scalar
//! code's order — no fused multiply-add, no reciprocal in place of a division — so the result
//! is the scalar one to the bit (tests below compare them on random fields and close calls).
//! The WENO formula is written once, generic over [`Lanes`], for both. Where the upwind
//! direction is a close call at a node (a sign within rounding of zero), that node is redone
//! by the scalar path, which asks [`SpreadShape::hamiltonian_gradient_signs`].

use std::ops::{Add, Div, Mul, Neg, Sub};

use pulp::{Arch, Simd, WithSimd};

use crate::{grid::Grid, spread::SpreadShape};

/// The widest SIMD register this module handles, in `f64` lanes (AVX-512).
const MAX_LANES: usize = 8;

/// Numbers the WENO formula runs on: `f64`, or a register of them.
trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// `value` in every lane (a register built with `self`'s instruction set).
    fn splat(self, value: f64) -> Self;
    fn max(self, other: Self) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(self, value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
}

/// A SIMD register of `f64` with the instruction set that made it.
#[derive(Clone, Copy)]
struct Reg<S: Simd>(S, S::f64s);

macro_rules! reg_binop {
    ($trait:ident, $method:ident, $simd:ident) => {
        impl<S: Simd> $trait for Reg<S> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Reg(self.0, self.0.$simd(self.1, other.1))
            }
        }
    };
}
reg_binop!(Add, add, add_f64s);
reg_binop!(Sub, sub, sub_f64s);
reg_binop!(Mul, mul, mul_f64s);
reg_binop!(Div, div, div_f64s);

impl<S: Simd> Neg for Reg<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // Flipping the sign bit is what scalar negation does, NaN and zeros included.
        Reg(self.0, self.0.xor_f64s(self.1, self.0.splat_f64s(-0.0)))
    }
}

impl<S: Simd> Lanes for Reg<S> {
    #[inline(always)]
    fn splat(self, value: f64) -> Self {
        Reg(self.0, self.0.splat_f64s(value))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // The arguments are squares (never NaN, never -0), where every max agrees.
        Reg(self.0, self.0.max_f64s(self.1, other.1))
    }
}

impl<S: Simd> Reg<S> {
    #[inline(always)]
    fn sqrt(self) -> Self {
        Reg(self.0, self.0.sqrt_f64s(self.1))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Reg(self.0, self.0.abs_f64s(self.1))
    }
    #[inline(always)]
    fn gt(self, other: Self) -> S::m64s {
        self.0.greater_than_f64s(self.1, other.1)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> S::m64s {
        self.0.less_than_f64s(self.1, other.1)
    }
    #[inline(always)]
    fn select(self, mask: S::m64s, if_true: Self, if_false: Self) -> Self {
        Reg(self.0, self.0.select_f64s(mask, if_true.1, if_false.1))
    }
}

/// WENO5 approximation of a one-sided derivative from five consecutive differences
/// (divided by the cell size), ordered away from the upwind side. The nonlinear weights
/// `w_k ∝ d_k / (S_k + eps)²` are formed over a common denominator, so one division is enough.
#[inline(always)]
fn weno5<T: Lanes>(v1: T, v2: T, v3: T, v4: T, v5: T) -> T {
    let k = |value: f64| v1.splat(value);
    let sq = |x: T| x * x;
    // Products with the coefficients rather than nine divisions by 3 and 6 (a division's
    // throughput is many times a product's): the 400 x 400 bench case 0.235 -> 0.195 s.
    let p1 = k(1.0 / 3.0) * v1 - k(7.0 / 6.0) * v2 + k(11.0 / 6.0) * v3;
    let p2 = k(5.0 / 6.0) * v3 - k(1.0 / 6.0) * v2 + k(1.0 / 3.0) * v4;
    let p3 = k(1.0 / 3.0) * v3 + k(5.0 / 6.0) * v4 - k(1.0 / 6.0) * v5;
    let s1 = k(13.0 / 12.0) * sq(v1 - k(2.0) * v2 + v3) + k(0.25) * sq(v1 - k(4.0) * v2 + k(3.0) * v3);
    let s2 = k(13.0 / 12.0) * sq(v2 - k(2.0) * v3 + v4) + k(0.25) * sq(v2 - v4);
    let s3 = k(13.0 / 12.0) * sq(v3 - k(2.0) * v4 + v5) + k(0.25) * sq(k(3.0) * v3 - k(4.0) * v4 + v5);
    let max_sq = sq(v1).max(sq(v2)).max(sq(v3)).max(sq(v4)).max(sq(v5));
    // Osher & Fedkiw's eps, with a floor that keeps the products below clear of underflow.
    let eps = k(1e-6) * max_sq + k(1e-20);
    let (q1, q2, q3) = (sq(s1 + eps), sq(s2 + eps), sq(s3 + eps));
    let a1 = k(0.1) * q2 * q3;
    let a2 = k(0.6) * q1 * q3;
    let a3 = k(0.3) * q1 * q2;
    (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
}

/// Backward and forward WENO5 derivatives from the seven values `f[-3..=3]` around a node.
#[inline(always)]
fn weno_pair<T: Lanes>(f: [T; 7], inv_h: T) -> (T, T) {
    let d: [T; 6] = std::array::from_fn(|k| (f[k + 1] - f[k]) * inv_h);
    // d[k] is the difference between f[k-3+1] and f[k-3]; d[2] is backward, d[3] forward.
    let minus = weno5(d[0], d[1], d[2], d[3], d[4]);
    let plus = weno5(d[5], d[4], d[3], d[2], d[1]);
    (minus, plus)
}

/// The seven values along x and along y around node `k`; near the domain edge, constant
/// extrapolation (zero normal derivative).
#[inline(always)]
fn stencils(grid: &Grid, phi: &[f64], k: usize) -> ([f64; 7], [f64; 7]) {
    let (nx, ny) = (grid.nx, grid.ny);
    let (i, j) = (k % nx, k / nx);
    if i >= 3 && i + 3 < nx && j >= 3 && j + 3 < ny {
        (std::array::from_fn(|m| phi[k + m - 3]), std::array::from_fn(|m| phi[k + (m * nx) - 3 * nx]))
    } else {
        let clamp = |a: isize, n: usize| a.clamp(0, n as isize - 1) as usize;
        (
            std::array::from_fn(|m| phi[j * nx + clamp(i as isize + m as isize - 3, nx)]),
            std::array::from_fn(|m| phi[clamp(j as isize + m as isize - 3, ny) * nx + i]),
        )
    }
}

/// `-H(grad Phi)` at node `k`, one node at a time: the reference the SIMD path equals.
#[inline(always)]
fn node_rate(grid: &Grid, shape: &SpreadShape, bounds: (f64, f64), phi: &[f64], k: usize) -> f64 {
    let inv_h = 1.0 / grid.cell_m;
    let (fx, fy) = stencils(grid, phi, k);
    let (pm, pp) = weno_pair(fx, inv_h);
    let (qm, qp) = weno_pair(fy, inv_h);
    -roe_fix(shape, bounds, pm, pp, qm, qp)
}

/// The Roe-fix numerical Hamiltonian from backward/forward derivatives `(pm, pp)` along x and
/// `(qm, qp)` along y.
#[inline(always)]
fn roe_fix(shape: &SpreadShape, (ax, ay): (f64, f64), pm: f64, pp: f64, qm: f64, qp: f64) -> f64 {
    // Along each axis: does dH/dp keep one sign (strictly) at all four corners?
    let (mut x_pos, mut x_neg, mut y_pos, mut y_neg) = (true, true, true, true);
    for (p, q) in [(pm, qm), (pm, qp), (pp, qm), (pp, qp)] {
        match shape.hamiltonian_gradient_signs(p, q) {
            Some((sx, sy)) => {
                x_pos &= sx > 0;
                x_neg &= sx < 0;
                y_pos &= sy > 0;
                y_neg &= sy < 0;
            }
            None => (x_pos, x_neg, y_pos, y_neg) = (false, false, false, false),
        }
    }
    let (p, dissipation_x) = if x_pos {
        (pm, 0.0)
    } else if x_neg {
        (pp, 0.0)
    } else {
        (0.5 * (pm + pp), 0.5 * ax * (pp - pm))
    };
    let (q, dissipation_y) = if y_pos {
        (qm, 0.0)
    } else if y_neg {
        (qp, 0.0)
    } else {
        (0.5 * (qm + qp), 0.5 * ay * (qp - qm))
    };
    shape.hamiltonian(p, q) - dissipation_x - dissipation_y
}

/// `-H(grad Phi)` at every band node: `out[i]` for node `band[i]`. Every node's rate depends
/// on `phi` alone, so the band may be cut into pieces evaluated apart (on several threads)
/// with the same result to the bit.
pub(crate) fn rate_of_change(grid: &Grid, shape: &SpreadShape, band: &[u32], phi: &[f64], out: &mut [f64]) {
    assert_eq!(band.len(), out.len(), "one rate per band node");
    Arch::new().dispatch(BandRate { grid, shape, band, phi, out });
}

/// [`rate_of_change`] for the one node-at-a-time path only (what the tests compare against).
#[cfg(test)]
fn rate_of_change_scalar(grid: &Grid, shape: &SpreadShape, band: &[u32], phi: &[f64], out: &mut [f64]) {
    let bounds = shape.characteristic_bounds();
    for (o, &k) in out.iter_mut().zip(band) {
        *o = node_rate(grid, shape, bounds, phi, k as usize);
    }
}

struct BandRate<'a> {
    grid: &'a Grid,
    shape: &'a SpreadShape,
    band: &'a [u32],
    phi: &'a [f64],
    out: &'a mut [f64],
}

impl WithSimd for BandRate<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self { grid, shape, band, phi, out } = self;
        let bounds = shape.characteristic_bounds();
        let lanes = S::F64_LANES;
        if lanes == 1 || lanes > MAX_LANES {
            for (o, &k) in out.iter_mut().zip(band) {
                *o = node_rate(grid, shape, bounds, phi, k as usize);
            }
            return;
        }
        let chunks = band.chunks_exact(lanes);
        let rest = chunks.remainder();
        let (out_chunks, out_rest) = out.split_at_mut(band.len() - rest.len());
        let load = |values: &[f64]| Reg(simd, S::as_simd_f64s(&values[..lanes]).0[0]);
        let (nx, ny) = (grid.nx, grid.ny);
        for (chunk, out) in chunks.zip(out_chunks.chunks_exact_mut(lanes)) {
            let k0 = chunk[0] as usize;
            let (i0, j0) = (k0 % nx, k0 / nx);
            // The band lists nodes in index order, so most registers hold a run of
            // neighbours along a row; away from the edges their stencils are then seven
            // contiguous loads along x and seven along y, with no gathering.
            let row_run = chunk.iter().enumerate().all(|(m, &k)| k as usize == k0 + m)
                && i0 >= 3
                && i0 + lanes + 2 < nx
                && j0 >= 3
                && j0 + 3 < ny;
            let (fx, fy): ([Reg<S>; 7], [Reg<S>; 7]) = if row_run {
                (
                    std::array::from_fn(|m| load(&phi[k0 + m - 3..])),
                    std::array::from_fn(|m| load(&phi[k0 + m * nx - 3 * nx..])),
                )
            } else {
                let mut fx = [[0.0; MAX_LANES]; 7];
                let mut fy = [[0.0; MAX_LANES]; 7];
                for (lane, &k) in chunk.iter().enumerate() {
                    let (x, y) = stencils(grid, phi, k as usize);
                    for m in 0..7 {
                        fx[m][lane] = x[m];
                        fy[m][lane] = y[m];
                    }
                }
                (std::array::from_fn(|m| load(&fx[m])), std::array::from_fn(|m| load(&fy[m])))
            };
            let mut rate = [0.0; MAX_LANES];
            let mut close_call = [0.0; MAX_LANES];
            lanes_rate(simd, grid, shape, bounds, fx, fy, &mut rate, &mut close_call);
            for (lane, &k) in chunk.iter().enumerate() {
                out[lane] = if close_call[lane] != 0.0 {
                    node_rate(grid, shape, bounds, phi, k as usize)
                } else {
                    rate[lane]
                };
            }
        }
        for (o, &k) in out_rest.iter_mut().zip(rest) {
            *o = node_rate(grid, shape, bounds, phi, k as usize);
        }
    }
}

/// The Roe-fix rate for one register's worth of nodes from their stencils. Lanes where a
/// sign is a close call get 1 in `close_call` (their `rate` is then meaningless).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lanes_rate<S: Simd>(
    simd: S,
    grid: &Grid,
    shape: &SpreadShape,
    (ax, ay): (f64, f64),
    fx: [Reg<S>; 7],
    fy: [Reg<S>; 7],
    rate: &mut [f64; MAX_LANES],
    close_call: &mut [f64; MAX_LANES],
) {
    let lanes = S::F64_LANES;
    let k = |value: f64| Reg(simd, simd.splat_f64s(value));
    let inv_h = k(1.0 / grid.cell_m);
    let (pm, pp) = weno_pair(fx, inv_h);
    let (qm, qp) = weno_pair(fy, inv_h);

    // SpreadShape::hamiltonian_gradient_signs at the four corners, with the same operations.
    let (a, b, c) = shape.axes();
    let (aa, bb) = (k(a * a), k(b * b));
    let (wx, wy) = (k(shape.wind_dir.0), k(shape.wind_dir.1));
    let (cwx, cwy) = (k(c * shape.wind_dir.0), k(c * shape.wind_dir.1));
    let no_lane = k(1.0).lt(k(0.0));
    let every_lane = simd.not_m64s(no_lane);
    let mut unsure = no_lane;
    let (mut x_pos, mut x_neg, mut y_pos, mut y_neg) = (every_lane, every_lane, every_lane, every_lane);
    for (p, q) in [(pm, qm), (pm, qp), (pp, qm), (pp, qp)] {
        let along = p * wx + q * wy;
        let across = -p * wy + q * wx;
        let (ga, gc) = (aa * along, bb * across);
        let root = (ga * along + gc * across).sqrt();
        let vx = cwx * root + ga * wx - gc * wy;
        let vy = cwy * root + ga * wy + gc * wx;
        let tx = (cwx * root).abs() + (ga * wx).abs() + (gc * wy).abs();
        let ty = (cwy * root).abs() + (ga * wy).abs() + (gc * wx).abs();
        let sure = simd.and_m64s(
            simd.and_m64s(vx.abs().gt(k(1e-10) * tx), vy.abs().gt(k(1e-10) * ty)),
            simd.not_m64s(root.lt(k(2e-12))),
        );
        unsure = simd.or_m64s(unsure, simd.not_m64s(sure));
        x_pos = simd.and_m64s(x_pos, vx.gt(k(0.0)));
        x_neg = simd.and_m64s(x_neg, vx.lt(k(0.0)));
        y_pos = simd.and_m64s(y_pos, vy.gt(k(0.0)));
        y_neg = simd.and_m64s(y_neg, vy.lt(k(0.0)));
    }
    let zero = k(0.0);
    let x_upwind = simd.or_m64s(x_pos, x_neg);
    let y_upwind = simd.or_m64s(y_pos, y_neg);
    let p = zero.select(x_pos, pm, zero.select(x_neg, pp, k(0.5) * (pm + pp)));
    let q = zero.select(y_pos, qm, zero.select(y_neg, qp, k(0.5) * (qm + qp)));
    let dissipation_x = zero.select(x_upwind, zero, k(0.5 * ax) * (pp - pm));
    let dissipation_y = zero.select(y_upwind, zero, k(0.5 * ay) * (qp - qm));
    // SpreadShape::hamiltonian(p, q), with the same operations.
    let along = p * wx + q * wy;
    let across = -p * wy + q * wx;
    let hamiltonian = k(c) * along + (aa * along * along + bb * across * across).sqrt();
    let result = -(hamiltonian - dissipation_x - dissipation_y);
    S::as_mut_simd_f64s(&mut rate[..lanes]).0[0] = result.1;
    let flags = zero.select(unsure, k(1.0), zero);
    S::as_mut_simd_f64s(&mut close_call[..lanes]).0[0] = flags.1;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weno_is_finite_on_flat_data() {
        assert_eq!(weno_pair([2.0; 7], 1.0), (0.0, 0.0));
    }

    #[test]
    fn weno_is_exact_on_quadratics() {
        // f(x) = x², h = 1, at x = 0: both one-sided derivatives are exactly 0 for a parabola
        // sampled symmetrically; for f = x² + 3x they are 3.
        let f: [f64; 7] = std::array::from_fn(|m| {
            let x = m as f64 - 3.0;
            x * x + 3.0 * x
        });
        let (m, p) = weno_pair(f, 1.0);
        assert!((m - 3.0).abs() < 1e-9 && (p - 3.0).abs() < 1e-9, "{m} {p}");
    }

    /// A small deterministic generator, so the test needs no RNG crate.
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn assert_same_bits(grid: &Grid, shape: &SpreadShape, phi: &[f64]) {
        // Every node, so the edges (clamped stencils) and a remainder after the last register
        // are covered too; in index order (the solver's: registers of row neighbours, loaded
        // whole), shuffled (gathered node by node; the rates follow the band's order), and
        // nearly in order.
        let ordered: Vec<u32> = (0..grid.len() as u32).collect();
        let mut shuffled = ordered.clone();
        let mut state = 11;
        for i in (1..shuffled.len()).rev() {
            shuffled.swap(i, (uniform(&mut state) * (i + 1) as f64) as usize);
        }
        // In order but for two inner neighbours swapped in every group of four: a register's
        // first and last node then look like a run, and its stencils must still be gathered.
        let mut swapped = ordered.clone();
        for i in (1..swapped.len() - 1).step_by(4) {
            swapped.swap(i, i + 1);
        }
        for band in [&ordered, &shuffled, &swapped] {
            assert_same_bits_over(grid, shape, phi, band);
        }
    }

    fn assert_same_bits_over(grid: &Grid, shape: &SpreadShape, phi: &[f64], band: &[u32]) {
        let (mut fast, mut reference) = (vec![0.0; grid.len()], vec![0.0; grid.len()]);
        rate_of_change(grid, shape, band, phi, &mut fast);
        rate_of_change_scalar(grid, shape, band, phi, &mut reference);
        for (i, &k) in band.iter().enumerate() {
            assert_eq!(
                fast[i].to_bits(),
                reference[i].to_bits(),
                "node {k}: {} vs {}",
                fast[i],
                reference[i]
            );
        }
    }

    #[test]
    fn the_simd_band_equals_the_scalar_band_to_the_bit() {
        let grid = Grid { nx: 37, ny: 29, cell_m: 10.0, x0_m: 0.0, y0_m: 0.0 };
        let shapes = [
            SpreadShape::isotropic(0.8),
            SpreadShape::elliptical(1.33, 6.0, 45.0),
            SpreadShape::elliptical(1.33, 6.0, 0.0),
            SpreadShape::elliptical(2.0, 12.0, 217.0),
        ];
        let mut state = 7;
        for shape in &shapes {
            // A cone (a distance function with a kink), a plane along an axis (flat
            // differences: the close calls and zero gradients), and noise.
            let cone: Vec<f64> = (0..grid.len())
                .map(|k| {
                    let (x, y) = grid.node_xy(k % grid.nx, k / grid.nx);
                    (x - 171.0).hypot(y - 133.0) - 60.0
                })
                .collect();
            let plane: Vec<f64> = (0..grid.len()).map(|k| (k % grid.nx) as f64 * 10.0 - 150.0).collect();
            let noise: Vec<f64> = (0..grid.len()).map(|_| uniform(&mut state) * 200.0 - 100.0).collect();
            let flat = vec![5.0; grid.len()];
            for phi in [&cone, &plane, &noise, &flat] {
                assert_same_bits(&grid, shape, phi);
            }
        }
    }
}
