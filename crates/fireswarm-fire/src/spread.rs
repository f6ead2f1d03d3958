//! Rate of spread of the front as a function of its outward normal.
//!
//! Two models (SPEC §2):
//! - `isotropic`: the front moves at one rate in every direction (paper eq. 3);
//! - `elliptical`: the wind-driven ellipse of Anderson (1983) as FARSITE uses it
//!   (Finney 1998). The length-to-breadth ratio comes from the mid-flame wind speed `U` (m/s),
//!   `LB = 0.936 e^(0.2566 U) + 0.461 e^(-0.1548 U) - 0.397`, capped at 8; the head-to-back
//!   ratio is `HB = (LB + sqrt(LB² - 1)) / (LB - sqrt(LB² - 1))`, so `back = head / HB` and
//!   `flank = (head + back) / (2 LB)`. The ignition sits at the rear focus of the ellipse, so
//!   the front's normal speed is the ellipse's support function
//!   `S(n) = c p + sqrt(a² p² + b² (1 - p²))`, `a = (head + back) / 2`,
//!   `c = (head - back) / 2`, `b = flank`, `p = n · wind`.
//!
//! A fire grown from a disk of radius `r0` for a time `t` is then exactly the disk enlarged
//! by `t` times the ellipse (a Minkowski sum), which is what the accuracy tests check.

/// Largest length-to-breadth ratio allowed, as in FARSITE.
pub const MAX_LENGTH_TO_BREADTH: f64 = 8.0;

/// Anderson's (1983) length-to-breadth ratio for a mid-flame wind speed in m/s, capped at
/// [`MAX_LENGTH_TO_BREADTH`] and never below 1 (a circle).
pub fn anderson_length_to_breadth(midflame_wind_mps: f64) -> f64 {
    let u = midflame_wind_mps.max(0.0);
    let lb = 0.936 * (0.2566 * u).exp() + 0.461 * (-0.1548 * u).exp() - 0.397;
    lb.clamp(1.0, MAX_LENGTH_TO_BREADTH)
}

/// The spread shape: how fast the front moves along each outward normal direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpreadShape {
    /// Head spread rate (along the wind), m/s.
    pub head_mps: f64,
    /// Back spread rate (against the wind), m/s.
    pub back_mps: f64,
    /// Flank spread rate (the ellipse's semi-minor axis per second), m/s.
    pub flank_mps: f64,
    /// Unit vector the fire is pushed toward.
    pub wind_dir: (f64, f64),
}

impl SpreadShape {
    /// The same rate in every direction; the "wind" axis is +x so that head, back and flank
    /// statistics stay defined.
    pub fn isotropic(rate_mps: f64) -> Self {
        Self { head_mps: rate_mps, back_mps: rate_mps, flank_mps: rate_mps, wind_dir: (1.0, 0.0) }
    }

    /// The wind-driven ellipse of Anderson (1983) with the given head rate, mid-flame wind speed
    /// and direction (`wind_deg` counter-clockwise from +x, the direction the fire is pushed).
    pub fn elliptical(head_mps: f64, midflame_wind_mps: f64, wind_deg: f64) -> Self {
        let lb = anderson_length_to_breadth(midflame_wind_mps);
        let root = (lb * lb - 1.0).max(0.0).sqrt();
        let head_to_back = (lb + root) / (lb - root);
        let back_mps = head_mps / head_to_back;
        let flank_mps = (head_mps + back_mps) / (2.0 * lb);
        let rad = wind_deg.to_radians();
        Self { head_mps, back_mps, flank_mps, wind_dir: (rad.cos(), rad.sin()) }
    }

    /// Semi-axes and centre offset of the ellipse covered in one second: `(a, b, c)`.
    pub(crate) fn axes(&self) -> (f64, f64, f64) {
        (0.5 * (self.head_mps + self.back_mps), self.flank_mps, 0.5 * (self.head_mps - self.back_mps))
    }

    /// Normal speed of the front, m/s, for the outward normal `n` (a unit vector).
    pub fn normal_speed(&self, n: (f64, f64)) -> f64 {
        self.hamiltonian(n.0, n.1)
    }

    /// `H(p, q) = |grad Phi| S(grad Phi / |grad Phi|)`, the Hamiltonian of
    /// `Phi_t + H(grad Phi) = 0`; positively homogeneous of degree one and convex.
    #[inline]
    pub fn hamiltonian(&self, p: f64, q: f64) -> f64 {
        let (a, b, c) = self.axes();
        let (wx, wy) = self.wind_dir;
        let along = p * wx + q * wy;
        let across = -p * wy + q * wx;
        c * along + (a * a * along * along + b * b * across * across).sqrt()
    }

    /// `(dH/dp, dH/dq)`, the characteristic velocity; `None` at a zero gradient, where `H` is
    /// not differentiable.
    #[inline]
    pub fn hamiltonian_gradient(&self, p: f64, q: f64) -> Option<(f64, f64)> {
        let (a, b, c) = self.axes();
        let (wx, wy) = self.wind_dir;
        let along = p * wx + q * wy;
        let across = -p * wy + q * wx;
        let root = (a * a * along * along + b * b * across * across).sqrt();
        if root < 1e-12 {
            return None;
        }
        let (ga, gc) = (a * a * along / root, b * b * across / root);
        Some((c * wx + ga * wx - gc * wy, c * wy + ga * wy + gc * wx))
    }

    /// The signs (−1, 0 or 1) of the two components of [`Self::hamiltonian_gradient`] at
    /// `(p, q)` — all the solver's upwinding asks of them — or `None` where that is `None`.
    /// The sign of `c w + (a² along w_∥ ∓ b² across w_⊥) / root` is that of the same sum
    /// times `root`, which needs no division; where that product is too close to zero to
    /// call (within 1e-10 of its terms) the gradient itself is computed, so every answer is
    /// the sign of what `hamiltonian_gradient` returns, to the bit.
    #[inline]
    pub fn hamiltonian_gradient_signs(&self, p: f64, q: f64) -> Option<(i8, i8)> {
        let (a, b, c) = self.axes();
        let (wx, wy) = self.wind_dir;
        let along = p * wx + q * wy;
        let across = -p * wy + q * wx;
        let (ga, gc) = (a * a * along, b * b * across);
        let root = (ga * along + gc * across).sqrt();
        if root < 2e-12 {
            return self.exact_signs(p, q);
        }
        let sign = |v: f64, terms: f64| -> Option<i8> {
            if v.abs() > 1e-10 * terms {
                Some(if v > 0.0 { 1 } else { -1 })
            } else {
                None
            }
        };
        let vx = c * wx * root + ga * wx - gc * wy;
        let vy = c * wy * root + ga * wy + gc * wx;
        let tx = (c * wx * root).abs() + (ga * wx).abs() + (gc * wy).abs();
        let ty = (c * wy * root).abs() + (ga * wy).abs() + (gc * wx).abs();
        match (sign(vx, tx), sign(vy, ty)) {
            (Some(sx), Some(sy)) => Some((sx, sy)),
            _ => self.exact_signs(p, q),
        }
    }

    fn exact_signs(&self, p: f64, q: f64) -> Option<(i8, i8)> {
        let s = |v: f64| {
            if v > 0.0 {
                1
            } else if v < 0.0 {
                -1
            } else {
                0
            }
        };
        self.hamiltonian_gradient(p, q).map(|(hp, hq)| (s(hp), s(hq)))
    }

    /// Bounds on `|dH/dp|` and `|dH/dq|` over all gradients, used both as the Lax–Friedrichs
    /// dissipation and for the CFL limit. By Cauchy–Schwarz in the ellipse's metric,
    /// `|dH/dp| <= c |w_x| + sqrt(a² w_x² + b² w_y²)`, and likewise for `q`.
    pub fn characteristic_bounds(&self) -> (f64, f64) {
        let (a, b, c) = self.axes();
        let (wx, wy) = self.wind_dir;
        (
            c * wx.abs() + (a * a * wx * wx + b * b * wy * wy).sqrt(),
            c * wy.abs() + (a * a * wy * wy + b * b * wx * wx).sqrt(),
        )
    }

    /// Fastest normal speed, m/s.
    pub fn max_rate_mps(&self) -> f64 {
        self.head_mps.max(self.back_mps).max(self.flank_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anderson_ratio_matches_the_formula_and_caps() {
        // 0.936 e^(0.2566*6) + 0.461 e^(-0.1548*6) - 0.397 = 4.149418 (python3 -c, math.exp).
        assert!((anderson_length_to_breadth(6.0) - 4.149418).abs() < 1e-6);
        assert_eq!(anderson_length_to_breadth(0.0), 1.0);
        assert_eq!(anderson_length_to_breadth(40.0), MAX_LENGTH_TO_BREADTH);
    }

    #[test]
    fn ellipse_speeds_hit_head_back_and_flank() {
        let s = SpreadShape::elliptical(1.33, 6.0, 30.0);
        let (wx, wy) = s.wind_dir;
        assert!((s.normal_speed((wx, wy)) - 1.33).abs() < 1e-12);
        assert!((s.normal_speed((-wx, -wy)) - s.back_mps).abs() < 1e-12);
        assert!((s.normal_speed((-wy, wx)) - s.flank_mps).abs() < 1e-12);
        let lb = anderson_length_to_breadth(6.0);
        assert!(((s.head_mps + s.back_mps) / (2.0 * s.flank_mps) - lb).abs() < 1e-12);
    }

    #[test]
    fn isotropic_speed_is_uniform_and_bounds_are_tight() {
        let s = SpreadShape::isotropic(2.0);
        for k in 0..16 {
            let a = k as f64 * 0.4;
            assert!((s.normal_speed((a.cos(), a.sin())) - 2.0).abs() < 1e-12);
        }
        assert_eq!(s.characteristic_bounds(), (2.0, 2.0));
    }

    #[test]
    fn gradient_signs_are_the_signs_of_the_gradient() {
        let shapes = [
            SpreadShape::isotropic(1.0),
            SpreadShape::elliptical(1.33, 6.0, 0.0),
            SpreadShape::elliptical(1.33, 6.0, 45.0),
            SpreadShape::elliptical(0.7, 3.0, 90.0),
            SpreadShape::elliptical(2.0, 12.0, 217.0),
        ];
        let s = |v: f64| {
            if v > 0.0 {
                1
            } else if v < 0.0 {
                -1
            } else {
                0
            }
        };
        for shape in shapes {
            // A grid of gradients, the zero and the axes among them, and points where one
            // component of dH is zero up to rounding (the close calls).
            let mut points: Vec<(f64, f64)> = Vec::new();
            for i in -20..=20 {
                for j in -20..=20 {
                    points.push((i as f64 * 0.07, j as f64 * 0.05));
                }
            }
            for k in 0..360 {
                let t = (k as f64).to_radians();
                let (p, q) = (t.cos(), t.sin());
                if let Some((hp, _)) = shape.hamiltonian_gradient(p, q) {
                    // Nudge along q until dH/dp changes sign: the close call in between.
                    let mut step = 1e-3;
                    let mut q1 = q;
                    for _ in 0..60 {
                        let next = q1 + step;
                        match shape.hamiltonian_gradient(p, next) {
                            Some((h, _)) if s(h) == s(hp) => q1 = next,
                            _ => step *= 0.5,
                        }
                    }
                    points.push((p, q1));
                    points.push((p, q1 + step));
                }
            }
            for (p, q) in points {
                let want = shape.hamiltonian_gradient(p, q).map(|(hp, hq)| (s(hp), s(hq)));
                assert_eq!(shape.hamiltonian_gradient_signs(p, q), want, "{shape:?} at ({p}, {q})");
            }
        }
    }

    #[test]
    fn characteristic_bounds_hold_for_sampled_gradients() {
        let s = SpreadShape::elliptical(1.33, 7.0, 45.0);
        let (ax, ay) = s.characteristic_bounds();
        let h = 1e-6;
        for k in 0..360 {
            let t = (k as f64).to_radians();
            let (p, q) = (t.cos(), t.sin());
            let dp = (s.hamiltonian(p + h, q) - s.hamiltonian(p - h, q)) / (2.0 * h);
            let dq = (s.hamiltonian(p, q + h) - s.hamiltonian(p, q - h)) / (2.0 * h);
            assert!(dp.abs() <= ax + 1e-6 && dq.abs() <= ay + 1e-6);
            let (gp, gq) = s.hamiltonian_gradient(p, q).unwrap();
            assert!((gp - dp).abs() < 1e-6 && (gq - dq).abs() < 1e-6);
        }
    }
}
