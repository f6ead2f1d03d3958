//! Mutation fuzz of GeoTIFF rasters: whatever bytes a file holds, reading it either succeeds
//! with a raster of the size its header promises or refuses with a message naming the file —
//! it never panics. Cases come from a fixed seed (`FUZZ_SEED=N` draws another);
//! a longer local run: `PROPTEST_CASES=20000 cargo test -p fireswarm-fire --test fuzz_geotiff`.

use std::io::Cursor;

use fireswarm_fire::geotiff::read_geotiff;
use proptest::{prelude::*, test_runner::RngSeed};
use tiff::{encoder::colortype::Gray32Float, encoder::TiffEncoder, tags::Tag};

/// A valid 4 x 3 GeoTIFF, as bytes.
fn valid() -> Vec<u8> {
    let mut bytes = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut bytes).unwrap();
    let mut image = enc.new_image::<Gray32Float>(4, 3).unwrap();
    let e = image.encoder();
    e.write_tag(Tag::ModelPixelScaleTag, &[10.0f64, 10.0, 0.0][..]).unwrap();
    e.write_tag(Tag::ModelTiepointTag, &[0.0f64, 0.0, 0.0, 100.0, 230.0, 0.0][..]).unwrap();
    e.write_tag(Tag::GeoKeyDirectoryTag, &[1u16, 1, 0, 1, 1025, 0, 1, 1][..]).unwrap();
    e.write_tag(Tag::GdalNodata, "-9999").unwrap();
    image.write_data(&[1.0, 2.0, 3.0, 4.0, 5.0, -9999.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]).unwrap();
    bytes.into_inner()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 500,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(9)),
        ..ProptestConfig::default()
    })]

    #[test]
    fn a_mutated_geotiff_is_read_or_refused_never_a_panic(
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in prop::option::of(any::<prop::sample::Index>()),
    ) {
        let mut bytes = valid();
        for (at, b) in &flips {
            let i = at.index(bytes.len());
            bytes[i] = *b;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fuzz.tif");
        std::fs::write(&path, &bytes).unwrap();
        match read_geotiff(&path) {
            Ok(r) => prop_assert_eq!(r.values.len(), r.grid.nx * r.grid.ny),
            Err(e) => prop_assert!(e.to_string().contains("fuzz.tif"), "{e}"),
        }
    }
}
