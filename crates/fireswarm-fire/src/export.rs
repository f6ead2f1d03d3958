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

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}
