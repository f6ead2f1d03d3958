//! Front contours as GeoJSON (RFC 7946 structure, coordinates in the grid's metres).
//!
//! Written with `serde_json` directly: the format here is three nested objects, and a
//! GeoJSON crate would add geometry types we do not otherwise need.

use serde_json::{json, Value};

use crate::history::FireHistory;

/// A `FeatureCollection` with one `MultiLineString` feature per snapshot `k` in `which`,
/// each with its statistics as properties.
pub fn fronts_geojson(history: &FireHistory, which: &[usize]) -> Value {
    let features: Vec<Value> = which
        .iter()
        .map(|&k| {
            let stats = history.stats(k);
            let lines: Vec<Vec<[f64; 2]>> = history
                .front(k)
                .into_iter()
                .map(|l| l.into_iter().map(|(x, y)| [round_mm(x), round_mm(y)]).collect())
                .collect();
            json!({
                "type": "Feature",
                "properties": stats,
                "geometry": { "type": "MultiLineString", "coordinates": lines },
            })
        })
        .collect();
    json!({ "type": "FeatureCollection", "features": features })
}

/// [`fronts_geojson`] of `count` snapshots spread evenly from the first to the last (fewer
/// where the history holds fewer): the fronts a run's pictures draw.
pub fn spread_fronts_geojson(history: &FireHistory, count: usize) -> Value {
    let last = history.times_s().len().saturating_sub(1);
    let steps = count.saturating_sub(1).max(1);
    let mut which: Vec<usize> = (0..count).map(|i| i * last / steps).collect();
    which.dedup();
    fronts_geojson(history, &which)
}

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
