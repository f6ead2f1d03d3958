//! A FARSITE-style arrival-time raster becomes a fire history; fronts export as GeoJSON.

use std::{f64::consts::PI, io::Write};

use fireswarm_fire::{
    export::{fronts_geojson, spread_fronts_geojson},
    FireConfig, FireHistory,
};

/// An `.asc` raster of a circular fire spreading at 1 m/s from (x0, y0) with r0 = 50 m, in
/// minutes, georeferenced at (500000, 4000000), cells of 10 m, with NODATA far out.
fn write_raster(dir: &std::path::Path) -> (f64, f64) {
    let (n, cell, xll, yll) = (201usize, 10.0, 500_000.0, 4_000_000.0);
    let (cx, cy) = (xll + 1000.0, yll + 1000.0);
    let mut f = std::fs::File::create(dir.join("toa.asc")).unwrap();
    writeln!(
        f,
        "ncols {n}\nnrows {n}\nxllcorner {xll}\nyllcorner {yll}\ncellsize {cell}\nNODATA_value -9999"
    )
    .unwrap();
    for row in 0..n {
        let y = yll + (n - 1 - row) as f64 * cell + 0.5 * cell;
        let line: Vec<String> = (0..n)
            .map(|col| {
                let x = xll + col as f64 * cell + 0.5 * cell;
                let r = (x - cx).hypot(y - cy);
                if r > 900.0 {
                    "-9999".to_string()
                } else {
                    format!("{:.4}", (r - 50.0).max(0.0) / 60.0)
                }
            })
            .collect();
        writeln!(f, "{}", line.join(" ")).unwrap();
    }
    (cx, cy)
}

#[test]
fn arrival_raster_gives_fronts_at_the_arrival_times_in_raster_coordinates() {
    let tmp = tempfile::tempdir().unwrap();
    let (cx, cy) = write_raster(tmp.path());
    let cfg: FireConfig = toml::from_str("arrival = \"toa.asc\"\narrival_unit = \"min\"").unwrap();
    let model = cfg.validate(tmp.path()).unwrap();
    let history = FireHistory::compute(&model, &[300.0, 600.0], &mut |_| {});
    // At 600 s the front is the circle of radius 650 m around (cx, cy).
    for k in 0..16 {
        let a = k as f64 * PI / 8.0;
        let s = history.sample(cx + 650.0 * a.cos(), cy + 650.0 * a.sin(), 600.0);
        assert!(s.phi_m.abs() < 2.0, "phi {} at angle {a}", s.phi_m);
        let inside = history.sample(cx + 300.0 * a.cos(), cy + 300.0 * a.sin(), 600.0);
        assert!((inside.phi_m + 350.0).abs() < 2.0, "a signed distance inside: {}", inside.phi_m);
    }
    let st = history.stats(1);
    assert!((st.burned_area_m2 / (PI * 650.0 * 650.0) - 1.0).abs() < 0.005);
    assert!(st.head_m.is_none(), "an imported fire has no ignition to measure from");

    let geo = fronts_geojson(&history, &[0, 1]);
    let features = geo["features"].as_array().unwrap();
    assert_eq!(features.len(), 2);
    assert_eq!(features[1]["properties"]["t_s"], 600.0);
    let ring = &features[1]["geometry"]["coordinates"][0];
    let p = &ring[0];
    let r = (p[0].as_f64().unwrap() - cx).hypot(p[1].as_f64().unwrap() - cy);
    assert!((r - 650.0).abs() < 1.0, "GeoJSON in the raster's coordinates: r = {r}");

    // Six fronts spread over two snapshots are the two, each once.
    let times = |g: &serde_json::Value| -> Vec<f64> {
        g["features"].as_array().unwrap().iter().map(|f| f["properties"]["t_s"].as_f64().unwrap()).collect()
    };
    assert_eq!(times(&spread_fronts_geojson(&history, 6)), [300.0, 600.0]);
    let many =
        FireHistory::compute(&model, &(0..11).map(|k| 60.0 * k as f64).collect::<Vec<_>>(), &mut |_| {});
    assert_eq!(times(&spread_fronts_geojson(&many, 6)), [0.0, 120.0, 240.0, 360.0, 480.0, 600.0]);
}

#[test]
fn a_bad_raster_is_refused_with_its_path() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("bad.asc"),
        "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 -4\n",
    )
    .unwrap();
    let cfg: FireConfig = toml::from_str("arrival = \"bad.asc\"").unwrap();
    let e = cfg.validate(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("bad.asc") && e.contains("negative arrival time"), "{e}");
}

/// The raster of [`write_raster`] as a deflate-compressed GeoTIFF (`float32`, tie point at
/// the north-west corner, `GDAL_NODATA` -9999): what GDAL writes for the same grid.
fn write_geotiff(dir: &std::path::Path) {
    use tiff::{encoder::colortype::Gray32Float, encoder::Compression, encoder::TiffEncoder, tags::Tag};
    let text = std::fs::read_to_string(dir.join("toa.asc")).unwrap();
    let values: Vec<f32> =
        text.lines().skip(6).flat_map(|l| l.split_whitespace().map(|w| w.parse().unwrap())).collect();
    let (n, cell, xll, yll) = (201u32, 10.0, 500_000.0, 4_000_000.0);
    let file = std::fs::File::create(dir.join("toa.tif")).unwrap();
    let mut enc = TiffEncoder::new(file).unwrap().with_compression(Compression::Deflate(Default::default()));
    let mut image = enc.new_image::<Gray32Float>(n, n).unwrap();
    let e = image.encoder();
    e.write_tag(Tag::ModelPixelScaleTag, &[cell, cell, 0.0][..]).unwrap();
    e.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, xll, yll + n as f64 * cell, 0.0][..]).unwrap();
    e.write_tag(Tag::GdalNodata, "-9999").unwrap();
    image.write_data(&values).unwrap();
}

#[test]
fn a_geotiff_raster_gives_the_same_fire_as_the_same_ascii_grid() {
    let tmp = tempfile::tempdir().unwrap();
    let (cx, cy) = write_raster(tmp.path());
    write_geotiff(tmp.path());
    let history = |file: &str| {
        let cfg: FireConfig = toml::from_str(&format!("arrival = \"{file}\"")).unwrap();
        FireHistory::compute(&cfg.validate(tmp.path()).unwrap(), &[300.0, 600.0], &mut |_| {})
    };
    let (asc, tif) = (history("toa.asc"), history("toa.tif"));
    assert_eq!(asc.grid(), tif.grid(), "the same georeferencing");
    for k in 0..32 {
        let a = k as f64 * PI / 16.0;
        for r in [200.0, 650.0, 800.0] {
            let (x, y) = (cx + r * a.cos(), cy + r * a.sin());
            let (p, q) = (asc.sample(x, y, 600.0).phi_m, tif.sample(x, y, 600.0).phi_m);
            // The ASCII values have four decimals of a minute, the GeoTIFF's are f32.
            assert!((p - q).abs() < 0.05, "phi {p} vs {q} at r {r}, angle {a}");
        }
    }
}
