//! One picture of the world at one time, as RGB pixels: the burned area, the front and the
//! UAVs (with a heading tick) in their plot colours. The Python environment's
//! `render_mode="rgb_array"` draws with it; it needs no font or file.

use fireswarm_fire::FireHistory;
use fireswarm_sim::uav::UavState;

use crate::style::colour;

const UNBURNED: [u8; 3] = [236, 240, 226];
const BURNED: [u8; 3] = [120, 62, 50];
const FRONT: [u8; 3] = [250, 120, 0];

/// An RGB image, rows from the top, 3 bytes a pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// `height * width * 3` bytes.
    pub rgb: Vec<u8>,
}

/// `(width, height)` in pixels of a frame of `grid` asked `width` pixels across: at least 8
/// each way, the height keeping the domain's aspect.
pub fn frame_size(grid: &fireswarm_fire::Grid, width: usize) -> (usize, usize) {
    let width = width.max(8);
    let m_per_px = grid.width_m() / width as f64;
    (width, ((grid.height_m() / m_per_px).round() as usize).max(8))
}

/// The domain of `fire` at time `t_s`, `width` pixels across (the height keeps the
/// domain's aspect), with the `uavs` that `in_flight` marks drawn as discs (each in its own
/// index's colour).
pub fn draw_frame(
    fire: &FireHistory,
    t_s: f64,
    uavs: &[UavState],
    in_flight: &[bool],
    width: usize,
) -> Frame {
    let g = *fire.grid();
    let (width, height) = frame_size(&g, width);
    let m_per_px = g.width_m() / width as f64;
    let mut rgb = vec![0u8; width * height * 3];
    for row in 0..height {
        // Row 0 is the top (largest y).
        let y = g.y0_m + (height - row) as f64 * m_per_px - 0.5 * m_per_px;
        for col in 0..width {
            let x = g.x0_m + (col as f64 + 0.5) * m_per_px;
            let phi = fire.sample(x, y, t_s).phi_m;
            let c = if phi.abs() < 0.75 * m_per_px {
                FRONT
            } else if phi < 0.0 {
                BURNED
            } else {
                UNBURNED
            };
            rgb[(row * width + col) * 3..][..3].copy_from_slice(&c);
        }
    }
    let radius_px = (width as f64 / 120.0).max(2.0);
    for (i, u) in uavs.iter().enumerate().filter(|&(i, _)| in_flight.get(i).copied().unwrap_or(true)) {
        let c = colour(i);
        let (cx, cy) = ((u.x_m - g.x0_m) / m_per_px, height as f64 - (u.y_m - g.y0_m) / m_per_px);
        let mut put = |px: f64, py: f64| {
            if px >= 0.0 && py >= 0.0 && (px as usize) < width && (py as usize) < height {
                rgb[((py as usize) * width + px as usize) * 3..][..3].copy_from_slice(&[c.0, c.1, c.2]);
            }
        };
        let r = radius_px.ceil() as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                if ((dx * dx + dy * dy) as f64) <= radius_px * radius_px {
                    put(cx + dx as f64, cy + dy as f64);
                }
            }
        }
        // Heading tick, three radii long.
        let (s, co) = u.heading_rad.sin_cos();
        for k in 0..(3.0 * radius_px) as usize {
            put(cx + co * k as f64, cy - s * k as f64);
        }
    }
    Frame { width, height, rgb }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fireswarm_sim::Scenario;

    #[test]
    fn a_frame_shows_the_burned_area_the_front_and_each_uav() {
        let set =
            ["fire.nx=100", "fire.ny=100", "fire.cell_m=40.0", "env.duration_s=600.0"].map(String::from);
        let scenario = Scenario::load("paper-3uav", &set).unwrap();
        let fire = scenario.fire_history(&mut |_| {});
        let uav = UavState { x_m: 3000.0, y_m: 1000.0, heading_rad: 0.0, speed_mps: 18.0 };
        let f = draw_frame(&fire, 900.0, &[uav], &[true], 200);
        assert_eq!((f.width, f.height, f.rgb.len()), (200, 200, 200 * 200 * 3));
        let px = |x_m: f64, y_m: f64| {
            let (col, row) = ((x_m / 20.0) as usize, 200 - 1 - (y_m / 20.0) as usize);
            [f.rgb[(row * 200 + col) * 3], f.rgb[(row * 200 + col) * 3 + 1], f.rgb[(row * 200 + col) * 3 + 2]]
        };
        // The deepest burned point along the wind axis (45°) is drawn as burned.
        let (depth, xy) = (0..80)
            .map(|k| 2000.0 + 20.0 * k as f64)
            .map(|xy| (fire.sample(xy, xy, 900.0).phi_m, xy))
            .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
        assert!(depth < -20.0, "the fire has burned inside, phi = {depth}");
        assert_eq!(px(xy, xy), BURNED, "inside the front burns");
        assert_eq!(px(200.0, 200.0), UNBURNED, "a far corner does not");
        assert!(f.rgb.chunks(3).any(|c| c == FRONT), "the front is drawn");
        let c = colour(0);
        assert_eq!(px(3000.0, 1000.0), [c.0, c.1, c.2], "UAV 0 at its position");
    }
}
