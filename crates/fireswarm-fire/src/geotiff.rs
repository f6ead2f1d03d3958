//! GeoTIFF rasters (`.tif`, `.tiff`), what ELMFIRE, pyretechnics and FlamMap (and GDAL from
//! anything else) write time-of-arrival grids in.
//!
//! One band of any integer or float sample type, uncompressed, deflate or LZW, strips or
//! tiles. The georeferencing is read from `ModelPixelScale` + `ModelTiepoint` or from a
//! `ModelTransformation` without rotation; the raster must be north-up with square cells.
//! `GTRasterTypeGeoKey` says whether a tie point is a cell's corner (`PixelIsArea`, the
//! default) or its centre (`PixelIsPoint`). No-data cells are those equal to the
//! `GDAL_NODATA` tag (`nan` included). The map projection itself is not interpreted: like an
//! `.asc` file's, the coordinates are taken as metres.

use std::{fs::File, io::BufReader, path::Path};

use tiff::{
    decoder::{Decoder, DecodingResult},
    tags::Tag,
};

use crate::{
    asc::Raster,
    error::FireError,
    grid::{Grid, MAX_CELL_M, MAX_COORD_M, MIN_CELL_M},
};

/// `GTRasterTypeGeoKey` in the GeoKey directory, and its `PixelIsPoint` value.
const RASTER_TYPE_KEY: u16 = 1025;
const PIXEL_IS_POINT: u16 = 2;

/// Reads a single-band GeoTIFF, refusing anything malformed, unreferenced or non-finite.
pub fn read_geotiff(path: &Path) -> Result<Raster, FireError> {
    let err = |reason: String| FireError::Raster { path: path.to_path_buf(), line: None, reason };
    let tiff_err = |e: tiff::TiffError| err(format!("not a readable TIFF: {e}"));
    let file = File::open(path).map_err(|source| FireError::Io { path: path.to_path_buf(), source })?;
    let mut dec = Decoder::new(BufReader::new(file)).map_err(tiff_err)?;
    let (w, h) = dec.dimensions().map_err(tiff_err)?;
    let (nx, ny) = (w as usize, h as usize);
    if nx < 2 || ny < 2 {
        return Err(err(format!("the raster must be at least 2 x 2 cells, got {nx} x {ny}")));
    }
    let samples = dec.find_tag_unsigned::<u16>(Tag::SamplesPerPixel).map_err(tiff_err)?.unwrap_or(1);
    if samples != 1 {
        return Err(err(format!("expected one band, found {samples}")));
    }
    let (cell, corner_x, corner_y, is_point) = georeferencing(&mut dec).map_err(err)?;
    if !(MIN_CELL_M..=MAX_CELL_M).contains(&cell) {
        return Err(err(format!(
            "the cell size must be between {MIN_CELL_M} and {MAX_CELL_M} m, got {cell}"
        )));
    }
    // The centre of the south-west cell.
    let shift = if is_point { 0.0 } else { 0.5 };
    let x0 = corner_x + shift * cell;
    let y0 = corner_y - (ny as f64 - 1.0 + shift) * cell;
    if !(x0.abs() <= MAX_COORD_M && y0.abs() <= MAX_COORD_M) {
        return Err(err(format!("the south-west cell ({x0}, {y0}) is beyond ±{MAX_COORD_M:e} m")));
    }
    let nodata = match dec.find_tag(Tag::GdalNodata).map_err(tiff_err)? {
        None => None,
        Some(v) => {
            let text = v.into_string().map_err(|_| err("GDAL_NODATA is not text".into()))?;
            let text = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Some(text.parse::<f64>().map_err(|_| err(format!("GDAL_NODATA `{text}` is not a number")))?)
        }
    };
    let data: Vec<f64> = match dec.read_image().map_err(tiff_err)? {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::F16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
    };
    if data.len() != nx * ny {
        return Err(err(format!("expected {} values ({ny} rows of {nx}), decoded {}", nx * ny, data.len())));
    }
    let mut values = vec![None; nx * ny];
    for (k, &v) in data.iter().enumerate() {
        let (row, col) = (k / nx, k % nx);
        let missing = match nodata {
            Some(nd) if nd.is_nan() => v.is_nan(),
            Some(nd) => v == nd,
            None => false,
        };
        if !missing && !v.is_finite() {
            return Err(err(format!(
                "value {v} at row {row}, column {col} is not finite (and not GDAL_NODATA)"
            )));
        }
        // The first TIFF row is the northernmost.
        values[(ny - 1 - row) * nx + col] = (!missing).then_some(v);
    }
    Ok(Raster { grid: Grid { nx, ny, cell_m: cell, x0_m: x0, y0_m: y0 }, values })
}

/// `(cell size, x and y of pixel (0, 0)'s tie point, whether that point is the cell centre)`.
fn georeferencing<R: std::io::Read + std::io::Seek>(
    dec: &mut Decoder<R>,
) -> Result<(f64, f64, f64, bool), String> {
    let bad = |e: tiff::TiffError| format!("georeferencing: {e}");
    let scale = dec.find_tag(Tag::ModelPixelScaleTag).map_err(bad)?;
    let tie = dec.find_tag(Tag::ModelTiepointTag).map_err(bad)?;
    let transform = dec.find_tag(Tag::ModelTransformationTag).map_err(bad)?;
    let floats = |v: tiff::decoder::ifd::Value, name: &str| {
        v.into_f64_vec().map_err(|_| format!("{name} is not a list of numbers"))
    };
    let (sx, sy, x, y) = match (scale, tie, transform) {
        (Some(scale), Some(tie), _) => {
            let (s, t) = (floats(scale, "ModelPixelScale")?, floats(tie, "ModelTiepoint")?);
            if s.len() < 2 || t.len() < 6 {
                return Err("ModelPixelScale needs 3 numbers and ModelTiepoint 6".into());
            }
            if t.len() > 6 {
                return Err(format!(
                    "{} tie points: only a single one (with ModelPixelScale) is supported",
                    t.len() / 6
                ));
            }
            // Tie point (i, j) at (x, y): pixel (0, 0) sits i cells west and j cells north.
            (s[0], s[1], t[3] - t[0] * s[0], t[4] + t[1] * s[1])
        }
        (_, _, Some(m)) => {
            let m = floats(m, "ModelTransformation")?;
            if m.len() != 16 {
                return Err(format!("ModelTransformation needs 16 numbers, got {}", m.len()));
            }
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err(
                    "the raster is rotated (ModelTransformation has shear terms): not supported".into()
                );
            }
            (m[0], -m[5], m[3], m[7])
        }
        _ => {
            return Err(
                "no georeferencing: needs ModelPixelScale and ModelTiepoint, or ModelTransformation".into()
            )
        }
    };
    if ![sx, sy, x, y].iter().all(|v| v.is_finite()) {
        return Err("georeferencing holds a non-finite number".into());
    }
    if sx <= 0.0 || sy <= 0.0 {
        return Err(format!("only north-up rasters are supported (pixel scale {sx} x {sy})"));
    }
    if (sx - sy).abs() > 1e-9 * sx {
        return Err(format!("cells must be square, got {sx} x {sy}"));
    }
    let keys = dec.find_tag_unsigned_vec::<u16>(Tag::GeoKeyDirectoryTag).map_err(bad)?.unwrap_or_default();
    // Header of four shorts, then (key, location, count, value) per key.
    let is_point = keys
        .get(4..)
        .unwrap_or_default()
        .chunks_exact(4)
        .any(|k| k[0] == RASTER_TYPE_KEY && k[1] == 0 && k[3] == PIXEL_IS_POINT);
    Ok((sx, x, y, is_point))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tiff::encoder::{colortype, TiffEncoder};

    /// A 3 x 2 float raster at (100, 220) top-left corner, 10 m cells, tie point in pixel
    /// `tie`, with the given raster type and nodata text.
    fn write(path: &Path, rows: [[f32; 3]; 2], tie: (f64, f64), point: bool, nodata: Option<&str>) {
        let mut enc = TiffEncoder::new(File::create(path).unwrap()).unwrap();
        let mut image = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
        let e = image.encoder();
        e.write_tag(Tag::ModelPixelScaleTag, &[10.0f64, 10.0, 0.0][..]).unwrap();
        let (i, j) = tie;
        e.write_tag(Tag::ModelTiepointTag, &[i, j, 0.0, 100.0 + i * 10.0, 220.0 - j * 10.0, 0.0][..])
            .unwrap();
        let raster_type = if point { PIXEL_IS_POINT } else { 1 };
        e.write_tag(Tag::GeoKeyDirectoryTag, &[1u16, 1, 0, 1, RASTER_TYPE_KEY, 0, 1, raster_type][..])
            .unwrap();
        if let Some(nd) = nodata {
            e.write_tag(Tag::GdalNodata, nd).unwrap();
        }
        let data: Vec<f32> = rows.iter().flatten().copied().collect();
        image.write_data(&data).unwrap();
    }

    #[test]
    fn reads_georeferencing_rows_and_nodata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("toa.tif");
        write(&path, [[1.0, 2.0, 3.0], [4.0, -9999.0, 6.0]], (0.0, 0.0), false, Some("-9999"));
        let r = read_geotiff(&path).unwrap();
        assert_eq!((r.grid.nx, r.grid.ny, r.grid.cell_m), (3, 2, 10.0));
        // Corner (100, 220), two rows of 10 m: the south-west centre is (105, 205).
        assert_eq!((r.grid.x0_m, r.grid.y0_m), (105.0, 205.0));
        assert_eq!(r.values[r.grid.index(0, 1)], Some(1.0), "the first row is the north one");
        assert_eq!(r.values[r.grid.index(0, 0)], Some(4.0));
        assert_eq!(r.values[r.grid.index(1, 0)], None);

        // The same raster tied at another pixel, and as PixelIsPoint (the tie point is a centre).
        write(&path, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], (2.0, 1.0), false, None);
        let r = read_geotiff(&path).unwrap();
        assert_eq!((r.grid.x0_m, r.grid.y0_m), (105.0, 205.0));
        write(&path, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], (0.0, 0.0), true, Some("nan"));
        let r = read_geotiff(&path).unwrap();
        assert_eq!((r.grid.x0_m, r.grid.y0_m), (100.0, 210.0));
    }

    #[test]
    fn refuses_what_it_cannot_place_or_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.tif");
        write(&path, [[1.0, f32::NAN, 3.0], [4.0, 5.0, 6.0]], (0.0, 0.0), false, Some("-9999"));
        let e = read_geotiff(&path).unwrap_err().to_string();
        assert!(e.contains("bad.tif") && e.contains("row 0, column 1"), "{e}");

        let mut enc = TiffEncoder::new(File::create(&path).unwrap()).unwrap();
        enc.write_image::<colortype::Gray32Float>(2, 2, &[0.0; 4]).unwrap();
        let e = read_geotiff(&path).unwrap_err().to_string();
        assert!(e.contains("no georeferencing"), "{e}");

        std::fs::write(&path, "ncols 2\n").unwrap();
        let e = read_geotiff(&path).unwrap_err().to_string();
        assert!(e.contains("not a readable TIFF"), "{e}");
    }
}
