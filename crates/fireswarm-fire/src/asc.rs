//! ESRI ASCII grids (`.asc`), the format FARSITE and FlamMap write arrival times in.
//!
//! Header keys (case-insensitive): `ncols`, `nrows`, `xllcorner` or `xllcenter`,
//! `yllcorner` or `yllcenter`, `cellsize`, and optionally `NODATA_value`; then `nrows` rows of
//! `ncols` values, the first row being the northernmost. Values are cell-centred.

use std::path::Path;

use crate::{error::FireError, grid::Grid};

/// A raster read from an `.asc` or GeoTIFF file: node values on `grid` (row by row from the south),
/// with NODATA cells as `None`.
#[derive(Debug, Clone)]
pub struct Raster {
    /// Cell centres as grid nodes, in the raster's own coordinates.
    pub grid: Grid,
    /// One value per node, south row first.
    pub values: Vec<Option<f64>>,
}

/// Reads an ESRI ASCII grid, refusing anything malformed or non-finite.
pub fn read_asc(path: &Path) -> Result<Raster, FireError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| FireError::Io { path: path.to_path_buf(), source })?;
    parse_asc(&text, path)
}

/// Parses the text of an ESRI ASCII grid; `path` only names it in errors.
pub fn parse_asc(text: &str, path: &Path) -> Result<Raster, FireError> {
    let err =
        |line: Option<usize>, reason: String| FireError::Raster { path: path.to_path_buf(), line, reason };
    let mut header = std::collections::HashMap::new();
    let mut lines = text.lines().enumerate().peekable();
    while let Some(&(n, line)) = lines.peek() {
        let mut parts = line.split_whitespace();
        let Some(key) = parts.next() else {
            lines.next();
            continue;
        };
        if !key.starts_with(|c: char| c.is_ascii_alphabetic()) {
            break;
        }
        let value = parts.next().ok_or_else(|| err(Some(n + 1), format!("header `{key}` has no value")))?;
        let value: f64 = value
            .parse()
            .map_err(|_| err(Some(n + 1), format!("header `{key}`: `{value}` is not a number")))?;
        if !value.is_finite() {
            return Err(err(Some(n + 1), format!("header `{key}` is not finite")));
        }
        header.insert(key.to_ascii_lowercase(), (value, n + 1));
        lines.next();
    }
    let get = |k: &str| header.get(k).map(|v| v.0);
    let need = |k: &str| get(k).ok_or_else(|| err(None, format!("header `{k}` is missing")));
    let (ncols, nrows, cell) = (need("ncols")?, need("nrows")?, need("cellsize")?);
    if ncols < 2.0 || nrows < 2.0 || ncols.fract() != 0.0 || nrows.fract() != 0.0 {
        return Err(err(None, format!("ncols and nrows must be integers >= 2, got {ncols} x {nrows}")));
    }
    // Every value takes at least two bytes (a digit and a separator), so a header that
    // promises more values than the file could hold is refused before anything is allocated.
    let room = (text.len() / 2 + 1) as f64;
    if ncols * nrows > room {
        return Err(err(
            None,
            format!("ncols x nrows = {ncols} x {nrows} values cannot fit in a file of {} bytes", text.len()),
        ));
    }
    use crate::grid::{MAX_CELL_M, MAX_COORD_M, MIN_CELL_M};
    if !(MIN_CELL_M..=MAX_CELL_M).contains(&cell) {
        return Err(err(None, format!("cellsize must be between {MIN_CELL_M} and {MAX_CELL_M}, got {cell}")));
    }
    let centre = |corner: &str, center: &str| match (get(corner), get(center)) {
        (Some(c), None) => Ok(c + 0.5 * cell),
        (None, Some(c)) => Ok(c),
        _ => Err(err(None, format!("exactly one of `{corner}` and `{center}` is needed"))),
    };
    let (x0, y0) = (centre("xllcorner", "xllcenter")?, centre("yllcorner", "yllcenter")?);
    if x0.abs() > MAX_COORD_M || y0.abs() > MAX_COORD_M {
        return Err(err(None, format!("the lower-left corner ({x0}, {y0}) is beyond ±{MAX_COORD_M:e} m")));
    }
    let nodata = get("nodata_value");
    let (nx, ny) = (ncols as usize, nrows as usize);
    let grid = Grid { nx, ny, cell_m: cell, x0_m: x0, y0_m: y0 };
    let mut values = vec![None; nx * ny];
    let mut count = 0usize;
    for (n, line) in lines {
        for word in line.split_whitespace() {
            let v: f64 = word.parse().map_err(|_| err(Some(n + 1), format!("`{word}` is not a number")))?;
            if count >= nx * ny {
                return Err(err(Some(n + 1), format!("more than {nrows} x {ncols} values")));
            }
            let (row, col) = (count / nx, count % nx);
            let cell_value = if nodata == Some(v) {
                None
            } else if !v.is_finite() {
                return Err(err(Some(n + 1), format!("value `{word}` is not finite")));
            } else {
                Some(v)
            };
            values[(ny - 1 - row) * nx + col] = cell_value;
            count += 1;
        }
    }
    if count != nx * ny {
        return Err(err(
            None,
            format!("expected {} values ({nrows} rows of {ncols}), found {count}", nx * ny),
        ));
    }
    Ok(Raster { grid, values })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str =
        "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 10\nNODATA_value -9999\n1 2 3\n4 -9999 6\n";

    #[test]
    fn reads_georeferencing_rows_and_nodata() {
        let r = parse_asc(SMALL, Path::new("t.asc")).unwrap();
        assert_eq!((r.grid.nx, r.grid.ny), (3, 2));
        assert_eq!((r.grid.x0_m, r.grid.y0_m, r.grid.cell_m), (105.0, 205.0, 10.0));
        // The first text row is the north one, so it is grid row 1.
        assert_eq!(r.values[r.grid.index(0, 1)], Some(1.0));
        assert_eq!(r.values[r.grid.index(0, 0)], Some(4.0));
        assert_eq!(r.values[r.grid.index(1, 0)], None);
    }

    #[test]
    fn refuses_short_rasters_and_bad_numbers_with_the_line() {
        let short = SMALL.replace("4 -9999 6\n", "4\n");
        let e = parse_asc(&short, Path::new("t.asc")).unwrap_err().to_string();
        assert!(e.contains("expected 6 values"), "{e}");
        let bad = SMALL.replace("4 -9999 6", "4 x 6");
        let e = parse_asc(&bad, Path::new("t.asc")).unwrap_err().to_string();
        assert!(e.contains("line 8") && e.contains("`x`"), "{e}");
        let e = parse_asc(&SMALL.replace("cellsize 10", "cellsize -1"), Path::new("t.asc"));
        assert!(e.unwrap_err().to_string().contains("cellsize"));
    }

    /// Headers from a mutation fuzz of `fireswarm fire` (issue 9): `1e20` once panicked and
    /// `3000000000` allocated until the process was killed.
    #[test]
    fn refuses_headers_larger_than_the_file_before_allocating() {
        for (cols, rows) in [("1e20", "2"), ("3000000000", "2"), ("3", "1e300"), ("100000", "100000")] {
            let text = SMALL
                .replace("ncols 3", &format!("ncols {cols}"))
                .replace("nrows 2", &format!("nrows {rows}"));
            let e = parse_asc(&text, Path::new("t.asc")).unwrap_err().to_string();
            assert!(e.contains("cannot fit") && e.contains("t.asc"), "{cols} x {rows}: {e}");
        }
    }
}
