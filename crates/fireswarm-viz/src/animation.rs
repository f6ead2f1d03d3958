//! A replay as an animated GIF (`fireswarm replay RUN --gif FILE`): each frame is
//! [`crate::frame::draw_frame`]'s picture of the fire and the UAVs, with each UAV's trail and
//! the neighbour links coloured by spacing error, as in the web page. One palette for the
//! whole file (the pictures use a fixed handful of colours), LZW by the `gif` crate.
//!
//! MP4 is not offered: no maintained pure-Rust H.264 encoder is among the kept crates, and
//! calling out to `ffmpeg` would make the output depend on what a machine has installed.

use std::{borrow::Cow, collections::HashMap};

use anyhow::Context;
use fireswarm_fire::FireHistory;
use fireswarm_sim::uav::UavState;

use crate::{frame::draw_frame, replay::Panel, style::colour};

/// GIF settings (`--fps`, `--width`, `--every`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GifOptions {
    /// Frames per second of playback. Default 10.
    pub fps: u32,
    /// Pixels across. Default 480.
    pub width: usize,
    /// Environment steps per frame. Default 3.
    pub every: usize,
}

impl GifOptions {
    /// Refuses values out of range, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=100).contains(&self.fps) {
            return Err(format!("--fps: must be between 1 and 100, got {}", self.fps));
        }
        if !(64..=4096).contains(&self.width) {
            return Err(format!("--width: must be between 64 and 4096, got {}", self.width));
        }
        if self.every == 0 {
            return Err("--every: must be >= 1".into());
        }
        Ok(())
    }
}

impl Default for GifOptions {
    fn default() -> Self {
        Self { fps: 10, width: 480, every: 3 }
    }
}

const TRAIL: usize = 30;
const LINK_GOOD: [u8; 3] = [40, 170, 40];
const LINK_FAIR: [u8; 3] = [230, 170, 0];
const LINK_BAD: [u8; 3] = [220, 30, 30];

/// `panel` over `fire` as the bytes of a GIF file.
pub fn encode(panel: &Panel, fire: &FireHistory, opts: GifOptions) -> anyhow::Result<Vec<u8>> {
    anyhow::ensure!(opts.fps >= 1 && opts.fps <= 100, "--fps: must be between 1 and 100, got {}", opts.fps);
    anyhow::ensure!(
        (64..=4096).contains(&opts.width),
        "--width: must be between 64 and 4096, got {}",
        opts.width
    );
    anyhow::ensure!(opts.every >= 1, "--every: must be >= 1");
    let g = *fire.grid();
    let n = panel.n;
    let steps = panel.t.len();
    let mut palette: HashMap<[u8; 3], u8> = HashMap::new();
    let mut frames: Vec<(usize, usize, Vec<u8>)> = Vec::new();
    let mut indexed = Vec::new();
    for s in (0..steps)
        .step_by(opts.every)
        .chain(std::iter::once(steps - 1))
        .collect::<std::collections::BTreeSet<_>>()
    {
        let uav = |i: usize, q: usize| UavState {
            x_m: panel.x[q * n + i],
            y_m: panel.y[q * n + i],
            heading_rad: panel.heading[q * n + i],
            speed_mps: panel.speed[q * n + i],
        };
        let uavs: Vec<UavState> = (0..n).map(|i| uav(i, s)).collect();
        // A panel without a ring (made by hand) flies every UAV.
        let flying = |i: usize, q: usize| panel.next.get(q * n + i).is_none_or(|&j| j >= 0);
        let shown: Vec<bool> = (0..n).map(|i| flying(i, s)).collect();
        let mut f = draw_frame(fire, panel.t[s], &uavs, &shown, opts.width);
        let m_per_px = g.width_m() / f.width as f64;
        let to_px = |x: f64, y: f64| ((x - g.x0_m) / m_per_px, f.height as f64 - (y - g.y0_m) / m_per_px);
        let (w, h) = (f.width, f.height);
        let put = |rgb: &mut Vec<u8>, (px, py): (f64, f64), c: [u8; 3]| {
            if px >= 0.0 && py >= 0.0 && (px as usize) < w && (py as usize) < h {
                rgb[((py as usize) * w + px as usize) * 3..][..3].copy_from_slice(&c);
            }
        };
        // Links to the next UAV in the ring of those in flight (one for two), dashed, by
        // |d - d_des| / d_des: under 0.1, under 0.3, above.
        let next = |i: usize| match panel.next.get(s * n + i) {
            Some(&j) => usize::try_from(j).ok(),
            None => Some((i + 1) % n),
        };
        let linked = |i: usize| next(i).filter(|&j| j != i && !(next(j) == Some(i) && j < i));
        for (i, j) in (0..n).filter_map(|i| linked(i).map(|j| (i, j))) {
            let (a, b) = (uav(i, s), uav(j, s));
            let e = ((a.x_m - b.x_m).hypot(a.y_m - b.y_m) - panel.d_des[s]).abs() / panel.d_des[s];
            let c = if e < 0.1 {
                LINK_GOOD
            } else if e < 0.3 {
                LINK_FAIR
            } else {
                LINK_BAD
            };
            let (p, q) = (to_px(a.x_m, a.y_m), to_px(b.x_m, b.y_m));
            let len = (q.0 - p.0).hypot(q.1 - p.1).ceil() as usize;
            for k in (0..len).filter(|k| k % 8 < 5) {
                let u = k as f64 / len.max(1) as f64;
                put(&mut f.rgb, (p.0 + u * (q.0 - p.0), p.1 + u * (q.1 - p.1)), c);
            }
        }
        // Trails: the last TRAIL positions, in the UAV's colour.
        for i in (0..n).filter(|&i| flying(i, s)) {
            let c = colour(i);
            for q in (s.saturating_sub(TRAIL)..s).filter(|&q| flying(i, q)) {
                let (a, b) = (uav(i, q), uav(i, q + 1));
                let (p0, p1) = (to_px(a.x_m, a.y_m), to_px(b.x_m, b.y_m));
                let len = (p1.0 - p0.0).hypot(p1.1 - p0.1).ceil().max(1.0) as usize;
                for k in 0..=len {
                    let u = k as f64 / len as f64;
                    put(&mut f.rgb, (p0.0 + u * (p1.0 - p0.0), p0.1 + u * (p1.1 - p0.1)), [c.0, c.1, c.2]);
                }
            }
        }
        indexed.clear();
        for px in f.rgb.chunks_exact(3) {
            let key = [px[0], px[1], px[2]];
            let next = palette.len();
            let k = *palette.entry(key).or_insert_with(|| next.min(255) as u8);
            indexed.push(k);
        }
        anyhow::ensure!(palette.len() <= 256, "more than 256 colours in a frame");
        frames.push((w, h, indexed.clone()));
    }
    let mut colours = vec![0u8; palette.len() * 3];
    for (c, &k) in &palette {
        colours[k as usize * 3..][..3].copy_from_slice(c);
    }
    let (w, h) = (frames[0].0, frames[0].1);
    let mut bytes = Vec::new();
    {
        let mut enc =
            gif::Encoder::new(&mut bytes, w as u16, h as u16, &colours).context("encoding the GIF")?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        let delay = (100 / opts.fps).max(1) as u16;
        for (fw, fh, buffer) in &frames {
            let frame = gif::Frame {
                width: *fw as u16,
                height: *fh as u16,
                delay,
                buffer: Cow::Borrowed(buffer),
                ..gif::Frame::default()
            };
            enc.write_frame(&frame)?;
        }
    }
    Ok(bytes)
}
