//! The front as one closed loop measured by arc length: where along it a point lies, as a
//! share of its length. On an elongated fire two UAVs on opposite flanks are close in the
//! plane and far apart along the front; the share of the front between them is what an even
//! spacing around the fire is even in.

/// A closed polyline oriented counter-clockwise (the sense of the front's tangent), with the
/// arc length at each vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontLoop {
    points: Vec<(f64, f64)>,
    /// `arc[k]`: the length from the first point to point `k`; `arc[m]` closes the loop.
    arc: Vec<f64>,
}

impl FrontLoop {
    /// The loop through `line` (closed: the last point is joined to the first), turned
    /// counter-clockwise if it runs clockwise. `None` for fewer than three points or no length.
    pub fn new(line: &[(f64, f64)]) -> Option<Self> {
        let mut points = line.to_vec();
        // A closed polyline from the contour may repeat its first point at the end.
        if points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        let m = points.len();
        if m < 3 {
            return None;
        }
        let twice_area: f64 = (0..m)
            .map(|k| {
                let (p, q) = (points[k], points[(k + 1) % m]);
                p.0 * q.1 - q.0 * p.1
            })
            .sum();
        if twice_area < 0.0 {
            points.reverse();
        }
        let mut arc = Vec::with_capacity(m + 1);
        arc.push(0.0);
        for k in 0..m {
            let (p, q) = (points[k], points[(k + 1) % m]);
            arc.push(arc[k] + (q.0 - p.0).hypot(q.1 - p.1));
        }
        (arc[m] > 0.0 && arc[m].is_finite()).then_some(Self { points, arc })
    }

    /// The loop's length, metres.
    pub fn length_m(&self) -> f64 {
        self.arc[self.points.len()]
    }

    /// Where along the loop the point nearest `(x, y)` lies, as a share of its length from the
    /// first point, counter-clockwise, in `[0, 1)`.
    pub fn fraction_at(&self, x: f64, y: f64) -> f64 {
        let m = self.points.len();
        let (mut best, mut at) = (f64::INFINITY, 0.0);
        for k in 0..m {
            let (p, q) = (self.points[k], self.points[(k + 1) % m]);
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let len2 = dx * dx + dy * dy;
            let w = if len2 > 0.0 { (((x - p.0) * dx + (y - p.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let (cx, cy) = (p.0 + w * dx, p.1 + w * dy);
            let d2 = (x - cx).powi(2) + (y - cy).powi(2);
            if d2 < best {
                best = d2;
                at = self.arc[k] + w * (self.arc[k + 1] - self.arc[k]);
            }
        }
        (at / self.length_m()).rem_euclid(1.0)
    }
}

/// The share of a loop from `from` to `to`, counter-clockwise, in `[0, 1)`: the gap ahead of a
/// UAV at `from` to one at `to`.
pub fn share_between(from: f64, to: f64) -> f64 {
    (to - from).rem_euclid(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(r: f64, n: usize, clockwise: bool) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64 * if clockwise { -1.0 } else { 1.0 };
                (r * a.cos(), r * a.sin())
            })
            .collect()
    }

    #[test]
    fn a_point_off_a_circle_lies_at_its_bearing_share_either_way_round() {
        for clockwise in [false, true] {
            let front = FrontLoop::new(&circle(100.0, 360, clockwise)).unwrap();
            assert!((front.length_m() - std::f64::consts::TAU * 100.0).abs() < 0.1);
            // Quarter turns counter-clockwise from +x, outside the circle and inside it.
            let origin = front.fraction_at(150.0, 0.0);
            let (u, v) = (front.fraction_at(0.0, 130.0), front.fraction_at(-80.0, 0.0));
            assert!((share_between(origin, u) - 0.25).abs() < 1e-3, "{u}");
            assert!((share_between(origin, v) - 0.5).abs() < 1e-3, "{v}");
            assert!((share_between(u, v) - 0.25).abs() < 1e-3);
            assert!((share_between(v, u) - 0.75).abs() < 1e-3);
        }
    }

    #[test]
    fn on_a_thin_ellipse_the_flanks_are_near_in_the_plane_and_far_along_the_front() {
        // Semi-axes 600 m and 100 m: two points across the middle are 200 m apart, and half
        // the front apart along it.
        let ellipse: Vec<(f64, f64)> = (0..2000)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 2000.0;
                (600.0 * a.cos(), 100.0 * a.sin())
            })
            .collect();
        let front = FrontLoop::new(&ellipse).unwrap();
        let share = share_between(front.fraction_at(0.0, 100.0), front.fraction_at(0.0, -100.0));
        assert!((share - 0.5).abs() < 1e-3, "{share}");
    }

    #[test]
    fn too_few_points_make_no_loop() {
        assert!(FrontLoop::new(&[(0.0, 0.0), (1.0, 0.0)]).is_none());
        assert!(FrontLoop::new(&[(1.0, 1.0); 4]).is_none());
    }
}
