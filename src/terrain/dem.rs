//! Digital elevation models on a WGS-84 longitude/latitude grid: ESRI ASCII grids (`.asc`)
//! and GeoTIFF (`.tif`, read with the pure-Rust `tiff` crate), heights in metres above mean
//! sea level, bilinear between nodes.
//!
//! Both formats describe a grid of `ncols × nrows` values, row 0 the northernmost. The ESRI
//! ASCII header gives the lower-left corner of the lower-left *cell* (`xllcorner`,
//! `yllcorner`) or its centre (`xllcenter`, `yllcenter`); the values are taken at the cell
//! centres, so node (col, row) lies at longitude `xll + (col + ½)·cellsize` (corner form).
//! A GeoTIFF gives `ModelPixelScale` (Δlon, Δlat) and `ModelTiepoint` (a raster point and its
//! longitude/latitude); with `GTRasterTypeGeoKey` = PixelIsArea (the default) the tie point is
//! the corner of a pixel and the value sits at the pixel's centre, with PixelIsPoint at the
//! tie point itself. Only geographic WGS-84 grids are read (`GeographicTypeGeoKey` = 4326, or
//! a user-defined geographic system on the WGS-84 datum 6326); anything else is refused.

use std::path::Path;

/// Why a DEM could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {field} = {value}: expected {expected}")]
pub struct DemError {
    /// The file as given.
    pub file: String,
    /// The header field, tag or place, e.g. `line 3 (cellsize)`.
    pub field: String,
    /// The offending value.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

/// A DEM: `nx × ny` nodes, node (i, j) at longitude `lon0 + i·dlon`, latitude `lat0 + j·dlat`
/// (j = 0 the southernmost row), heights in metres, `None` where the file has NODATA.
#[derive(Debug, Clone, PartialEq)]
pub struct Dem {
    /// Longitude of the westernmost column of nodes, degrees.
    pub lon0_deg: f64,
    /// Latitude of the southernmost row of nodes, degrees.
    pub lat0_deg: f64,
    /// Node spacing in longitude, degrees (> 0).
    pub dlon_deg: f64,
    /// Node spacing in latitude, degrees (> 0).
    pub dlat_deg: f64,
    /// Columns (west to east).
    pub nx: usize,
    /// Rows (south to north).
    pub ny: usize,
    /// Heights, index i + nx·j; `None` for NODATA.
    pub heights_m: Vec<Option<f64>>,
}

/// Where a bilinear height could not be taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Missing {
    /// The point lies outside the grid of nodes.
    Outside,
    /// A node the interpolation needs is NODATA; its longitude and latitude.
    NoData {
        /// Longitude of the NODATA node, degrees.
        lon_deg: f64,
        /// Latitude of the NODATA node, degrees.
        lat_deg: f64,
    },
}

impl Dem {
    /// Reads a `.asc` or `.tif`/`.tiff` file, by extension.
    pub fn read(path: &Path) -> Result<Dem, DemError> {
        let file = path.display().to_string();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("asc") => {
                let text = std::fs::read_to_string(path).map_err(|e| DemError {
                    file: file.clone(),
                    field: "file".into(),
                    value: file.clone(),
                    expected: format!("a readable ESRI ASCII grid ({e})"),
                })?;
                Dem::parse_asc(&text, &file)
            }
            Some("tif" | "tiff") => {
                let f = std::fs::File::open(path).map_err(|e| DemError {
                    file: file.clone(),
                    field: "file".into(),
                    value: file.clone(),
                    expected: format!("a readable GeoTIFF ({e})"),
                })?;
                Dem::read_geotiff(std::io::BufReader::new(f), &file)
            }
            _ => Err(DemError {
                file: file.clone(),
                field: "extension".into(),
                value: ext.unwrap_or_default(),
                expected: "a DEM file named .asc (ESRI ASCII grid) or .tif (GeoTIFF)".into(),
            }),
        }
    }

    /// Parses an ESRI ASCII grid; `file` names it in errors.
    pub fn parse_asc(text: &str, file: &str) -> Result<Dem, DemError> {
        let err = |field: String, value: &str, expected: &str| DemError {
            file: file.to_string(),
            field,
            value: value.to_string(),
            expected: expected.to_string(),
        };
        let mut lines = text.lines().enumerate().peekable();
        let mut header: Vec<(String, f64, usize)> = Vec::new();
        // Header lines are "key value"; the first line whose first word is a number starts
        // the data.
        while let Some(&(n, line)) = lines.peek() {
            let mut words = line.split_whitespace();
            let Some(key) = words.next() else {
                lines.next();
                continue;
            };
            if key.parse::<f64>().is_ok() {
                break;
            }
            let key_lc = key.to_ascii_lowercase();
            let known = [
                "ncols",
                "nrows",
                "xllcorner",
                "yllcorner",
                "xllcenter",
                "yllcenter",
                "cellsize",
                "nodata_value",
            ];
            if !known.contains(&key_lc.as_str()) {
                return Err(err(
                    format!("line {} (header)", n + 1),
                    key,
                    "one of ncols, nrows, xllcorner/xllcenter, yllcorner/yllcenter, cellsize, NODATA_value",
                ));
            }
            let raw = words.next().unwrap_or("");
            let value: f64 = raw
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    err(
                        format!("line {} ({key})", n + 1),
                        raw,
                        "a finite number after the keyword",
                    )
                })?;
            if words.next().is_some() {
                return Err(err(
                    format!("line {} ({key})", n + 1),
                    line.trim(),
                    "one keyword and one number",
                ));
            }
            header.push((key_lc, value, n + 1));
            lines.next();
        }
        let get = |k: &str| {
            header
                .iter()
                .find(|(key, _, _)| key == k)
                .map(|h| (h.1, h.2))
        };
        let need = |k: &str| {
            get(k).ok_or_else(|| {
                err(
                    format!("header {k}"),
                    "missing",
                    "the ESRI ASCII header keyword",
                )
            })
        };
        let count = |k: &str| -> Result<usize, DemError> {
            let (v, line) = need(k)?;
            if v < 2.0 || v.fract() != 0.0 || v > 100_000.0 {
                return Err(err(
                    format!("line {line} ({k})"),
                    &v.to_string(),
                    "a whole number from 2 to 100000",
                ));
            }
            Ok(v as usize)
        };
        let nx = count("ncols")?;
        let ny = count("nrows")?;
        let (cell, cell_line) = need("cellsize")?;
        if cell <= 0.0 || cell > 1.0 {
            return Err(err(
                format!("line {cell_line} (cellsize)"),
                &cell.to_string(),
                "a node spacing in degrees of longitude/latitude, > 0 and ≤ 1 (WGS-84 geographic grids only)",
            ));
        }
        let corner = |c: &str, m: &str| -> Result<(f64, usize), DemError> {
            match (get(c), get(m)) {
                (Some((v, l)), None) => Ok((v + cell / 2.0, l)),
                (None, Some((v, l))) => Ok((v, l)),
                _ => Err(err(
                    format!("header {c}"),
                    "missing or given twice",
                    &format!("exactly one of {c} and {m}"),
                )),
            }
        };
        let (lon0, lon_line) = corner("xllcorner", "xllcenter")?;
        let (lat0, lat_line) = corner("yllcorner", "yllcenter")?;
        let lon1 = lon0 + cell * (nx - 1) as f64;
        let lat1 = lat0 + cell * (ny - 1) as f64;
        if !(-180.0..=180.0).contains(&lon0) || !(-180.0..=180.0).contains(&lon1) {
            return Err(err(
                format!("line {lon_line} (xllcorner)"),
                &lon0.to_string(),
                "longitudes in degrees within [−180, 180] (WGS-84 geographic grids only; a projected grid in metres is not read)",
            ));
        }
        if !(-90.0..=90.0).contains(&lat0) || !(-90.0..=90.0).contains(&lat1) {
            return Err(err(
                format!("line {lat_line} (yllcorner)"),
                &lat0.to_string(),
                "latitudes in degrees within [−90, 90] (WGS-84 geographic grids only; a projected grid in metres is not read)",
            ));
        }
        let nodata = get("nodata_value").map(|h| h.0);
        let mut values: Vec<Option<f64>> = Vec::with_capacity(nx * ny);
        let mut rows_seen = 0;
        for (n, line) in lines {
            let words: Vec<&str> = line.split_whitespace().collect();
            if words.is_empty() {
                continue;
            }
            if words.len() != nx {
                return Err(err(
                    format!("line {}", n + 1),
                    &format!("{} values", words.len()),
                    &format!("ncols = {nx} values on each row"),
                ));
            }
            if rows_seen == ny {
                return Err(err(
                    format!("line {}", n + 1),
                    "an extra row",
                    &format!("nrows = {ny} rows"),
                ));
            }
            for w in words {
                let v: f64 = w
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        err(format!("line {}", n + 1), w, "a finite height in metres")
                    })?;
                values.push(if nodata.is_some_and(|nd| same_value(v, nd)) {
                    None
                } else {
                    Some(v)
                });
            }
            rows_seen += 1;
        }
        if rows_seen != ny {
            return Err(err(
                "rows".into(),
                &rows_seen.to_string(),
                &format!("nrows = {ny} rows of data"),
            ));
        }
        Ok(Dem::from_rows_north_first(
            lon0, lat0, cell, cell, nx, ny, values,
        ))
    }

    /// Reads a GeoTIFF from any seekable reader; `file` names it in errors.
    pub fn read_geotiff<R: std::io::Read + std::io::Seek>(
        reader: R,
        file: &str,
    ) -> Result<Dem, DemError> {
        use tiff::decoder::{Decoder, DecodingResult};
        use tiff::tags::Tag;
        let err = |field: &str, value: String, expected: &str| DemError {
            file: file.to_string(),
            field: field.to_string(),
            value,
            expected: expected.to_string(),
        };
        let tiff_err = |e: tiff::TiffError| err("file", e.to_string(), "a readable TIFF");
        let mut d = Decoder::new(reader).map_err(tiff_err)?;
        let (w, h) = d.dimensions().map_err(tiff_err)?;
        let (nx, ny) = (w as usize, h as usize);
        if nx < 2 || ny < 2 {
            return Err(err(
                "dimensions",
                format!("{nx} × {ny}"),
                "at least 2 × 2 pixels",
            ));
        }
        let missing = |tag: &'static str| {
            move |_| {
                err(
                    tag,
                    "missing".into(),
                    "a GeoTIFF tag (ModelPixelScale, ModelTiepoint and GeoKeyDirectory are needed; \
                     ModelTransformation is not read)",
                )
            }
        };
        let scale = d
            .get_tag_f64_vec(Tag::ModelPixelScaleTag)
            .map_err(missing("ModelPixelScale"))?;
        let tie = d
            .get_tag_f64_vec(Tag::ModelTiepointTag)
            .map_err(missing("ModelTiepoint"))?;
        let keys = d
            .get_tag_u16_vec(Tag::GeoKeyDirectoryTag)
            .map_err(missing("GeoKeyDirectory"))?;
        if scale.len() < 2 || !(scale[0] > 0.0 && scale[1] > 0.0) {
            return Err(err(
                "ModelPixelScale",
                format!("{scale:?}"),
                "[Δlon, Δlat, Δz] with Δlon, Δlat > 0 (a north-up grid)",
            ));
        }
        if tie.len() < 6 {
            return Err(err(
                "ModelTiepoint",
                format!("{tie:?}"),
                "[i, j, k, lon, lat, z] (at least one tie point)",
            ));
        }
        let geo = GeoKeys::parse(&keys)
            .map_err(|(field, value, expected)| err(field, value, &expected))?;
        let (dlon, dlat) = (scale[0], scale[1]);
        // Centre of pixel (0, 0) (the north-west corner pixel), from the tie point.
        let shift = if geo.pixel_is_point { 0.0 } else { 0.5 };
        let lon_w = tie[3] + (shift - tie[0]) * dlon;
        let lat_n = tie[4] - (shift - tie[1]) * dlat;
        let lat_s = lat_n - dlat * (ny - 1) as f64;
        let lon_e = lon_w + dlon * (nx - 1) as f64;
        if !(-180.0..=180.0).contains(&lon_w) || !(-180.0..=180.0).contains(&lon_e) {
            return Err(err(
                "ModelTiepoint",
                format!("longitudes {lon_w} to {lon_e}"),
                "longitudes in degrees within [−180, 180]",
            ));
        }
        if !(-90.0..=90.0).contains(&lat_s) || !(-90.0..=90.0).contains(&lat_n) {
            return Err(err(
                "ModelTiepoint",
                format!("latitudes {lat_s} to {lat_n}"),
                "latitudes in degrees within [−90, 90]",
            ));
        }
        let nodata: Option<f64> = match d.get_tag_ascii_string(Tag::GdalNodata) {
            Ok(s) => {
                let t = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
                Some(t.parse().map_err(|_| {
                    err("GDAL_NODATA", t.to_string(), "a number (the NODATA value)")
                })?)
            }
            Err(_) => None,
        };
        let data = d.read_image().map_err(tiff_err)?;
        let raw: Vec<f64> = match data {
            DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
            DecodingResult::F64(v) => v,
            _ => {
                return Err(err(
                    "SampleFormat",
                    "another sample type".into(),
                    "one band of 8/16/32-bit integers or 32/64-bit floats",
                ));
            }
        };
        if raw.len() != nx * ny {
            return Err(err(
                "SamplesPerPixel",
                format!("{} samples for {nx} × {ny} pixels", raw.len()),
                "one band (one height per pixel)",
            ));
        }
        let values = raw
            .into_iter()
            .map(|v| {
                let is_nodata = !v.is_finite()
                    || nodata.is_some_and(|nd| (v - nd).abs() <= 1e-6 * nd.abs().max(1.0));
                (!is_nodata).then_some(v)
            })
            .collect();
        Ok(Dem::from_rows_north_first(
            lon_w, lat_s, dlon, dlat, nx, ny, values,
        ))
    }

    fn from_rows_north_first(
        lon0: f64,
        lat0: f64,
        dlon: f64,
        dlat: f64,
        nx: usize,
        ny: usize,
        rows: Vec<Option<f64>>,
    ) -> Dem {
        let mut heights_m = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            let row = ny - 1 - j;
            heights_m.extend_from_slice(&rows[row * nx..(row + 1) * nx]);
        }
        Dem {
            lon0_deg: lon0,
            lat0_deg: lat0,
            dlon_deg: dlon,
            dlat_deg: dlat,
            nx,
            ny,
            heights_m,
        }
    }

    /// [west, east] longitudes and [south, north] latitudes of the nodes, degrees.
    pub fn extent_deg(&self) -> ([f64; 2], [f64; 2]) {
        (
            [
                self.lon0_deg,
                self.lon0_deg + self.dlon_deg * (self.nx - 1) as f64,
            ],
            [
                self.lat0_deg,
                self.lat0_deg + self.dlat_deg * (self.ny - 1) as f64,
            ],
        )
    }

    /// The height at node (i, j), `None` for NODATA.
    pub fn node(&self, i: usize, j: usize) -> Option<f64> {
        self.heights_m[i + self.nx * j]
    }

    /// The bilinear height in metres at a longitude and latitude.
    pub fn height_m(&self, lon_deg: f64, lat_deg: f64) -> Result<f64, Missing> {
        let fx = (lon_deg - self.lon0_deg) / self.dlon_deg;
        let fy = (lat_deg - self.lat0_deg) / self.dlat_deg;
        let tol = 1e-9;
        if !(fx >= -tol
            && fy >= -tol
            && fx <= (self.nx - 1) as f64 + tol
            && fy <= (self.ny - 1) as f64 + tol)
        {
            return Err(Missing::Outside);
        }
        let i = (fx.floor().max(0.0) as usize).min(self.nx - 2);
        let j = (fy.floor().max(0.0) as usize).min(self.ny - 2);
        let (tx, ty) = (
            (fx - i as f64).clamp(0.0, 1.0),
            (fy - j as f64).clamp(0.0, 1.0),
        );
        let mut acc = 0.0;
        for (di, dj, w) in [
            (0, 0, (1.0 - tx) * (1.0 - ty)),
            (1, 0, tx * (1.0 - ty)),
            (0, 1, (1.0 - tx) * ty),
            (1, 1, tx * ty),
        ] {
            match self.node(i + di, j + dj) {
                Some(z) => acc += w * z,
                None => {
                    return Err(Missing::NoData {
                        lon_deg: self.lon0_deg + self.dlon_deg * (i + di) as f64,
                        lat_deg: self.lat0_deg + self.dlat_deg * (j + dj) as f64,
                    });
                }
            }
        }
        Ok(acc)
    }
}

/// True when two numbers read from text are the same (NODATA markers are written alike).
fn same_value(a: f64, b: f64) -> bool {
    (a - b).abs() <= f64::EPSILON * b.abs().max(1.0)
}

/// The GeoKeys this reader needs.
struct GeoKeys {
    pixel_is_point: bool,
}

impl GeoKeys {
    /// Reads the GeoKeyDirectory: [version, revision, minor, count, then count × (key,
    /// location, count, value)]; only keys stored inline (location 0) are read.
    fn parse(keys: &[u16]) -> Result<GeoKeys, (&'static str, String, String)> {
        if keys.len() < 4 || keys.len() < 4 + 4 * keys[3] as usize {
            return Err((
                "GeoKeyDirectory",
                format!("{} shorts", keys.len()),
                "a header of 4 shorts and 4 shorts per key".into(),
            ));
        }
        let mut model = None;
        let mut geographic = None;
        let mut datum = None;
        let mut pixel_is_point = false;
        for k in keys[4..4 + 4 * keys[3] as usize].chunks(4) {
            let inline = (k[1] == 0).then_some(k[3]);
            match (k[0], inline) {
                (1024, v) => model = v,                     // GTModelTypeGeoKey
                (1025, v) => pixel_is_point = v == Some(2), // GTRasterTypeGeoKey
                (2048, v) => geographic = v,                // GeographicTypeGeoKey
                (2050, v) => datum = v,                     // GeogGeodeticDatumGeoKey
                (3072, Some(code)) => {
                    return Err((
                        "ProjectedCSTypeGeoKey",
                        format!("EPSG:{code}"),
                        "a geographic WGS-84 grid (EPSG:4326) in degrees; reproject the DEM first \
                         (e.g. gdalwarp -t_srs EPSG:4326)"
                            .into(),
                    ));
                }
                _ => {}
            }
        }
        if model != Some(2) {
            return Err((
                "GTModelTypeGeoKey",
                model.map_or("missing".into(), |m| m.to_string()),
                "2 (geographic latitude/longitude); projected grids are not read: reproject to EPSG:4326".into(),
            ));
        }
        let wgs84 = geographic == Some(4326)
            || (geographic == Some(32767) && datum == Some(6326))
            || (geographic.is_none() && datum == Some(6326));
        if !wgs84 {
            return Err((
                "GeographicTypeGeoKey",
                geographic.map_or("missing".into(), |g| format!("EPSG:{g}")),
                "EPSG:4326 (WGS-84), or a user-defined system on datum 6326 (WGS-84)".into(),
            ));
        }
        Ok(GeoKeys { pixel_is_point })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "ncols 3\nnrows 2\nxllcorner -84.5\nyllcorner 36.0\ncellsize 0.5\nNODATA_value -9999\n\
                         1 2 3\n4 5 -9999\n";

    #[test]
    fn asc_rows_run_north_to_south_and_nodes_sit_at_cell_centres() {
        let d = Dem::parse_asc(SMALL, "small.asc").unwrap();
        assert_eq!((d.nx, d.ny), (3, 2));
        assert!((d.lon0_deg - -84.25).abs() < 1e-12 && (d.lat0_deg - 36.25).abs() < 1e-12);
        // The last text row is the southern one.
        assert_eq!(d.node(0, 0), Some(4.0));
        assert_eq!(d.node(2, 0), None);
        assert_eq!(d.node(2, 1), Some(3.0));
        let mid = d.height_m(-84.0, 36.75).unwrap(); // halfway between (0,·) and (1,·), north row
        assert!((mid - 1.5).abs() < 1e-12);
        let centre = d.height_m(-84.0, 36.5).unwrap();
        assert!((centre - (1.0 + 2.0 + 4.0 + 5.0) / 4.0).abs() < 1e-12);
        assert_eq!(
            d.height_m(-83.5, 36.3),
            Err(Missing::NoData {
                lon_deg: -83.25,
                lat_deg: 36.25
            })
        );
        assert_eq!(d.height_m(-85.0, 36.3), Err(Missing::Outside));
    }

    #[test]
    fn asc_errors_name_the_line_the_field_and_what_was_expected() {
        let e = Dem::parse_asc(&SMALL.replace("cellsize 0.5", "cellsize x"), "a.asc").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.asc: line 5 (cellsize) = x: expected a finite number after the keyword"
        );
        let e = Dem::parse_asc(&SMALL.replace("cellsize 0.5", "cellsize 30"), "a.asc").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("a.asc: line 5 (cellsize) = 30: expected a node spacing in degrees"),
            "{e}"
        );
        let e = Dem::parse_asc(&SMALL.replace("4 5 -9999", "4 5"), "a.asc").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.asc: line 8 = 2 values: expected ncols = 3 values on each row"
        );
        let e = Dem::parse_asc(
            &SMALL.replace("xllcorner -84.5", "xllcorner 500000"),
            "a.asc",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("line 3 (xllcorner) = 500000.25"),
            "{e}"
        );
        let e = Dem::parse_asc(&SMALL.replace("ncols", "columns"), "a.asc").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("a.asc: line 1 (header) = columns: expected one of ncols"),
            "{e}"
        );
        let e = Dem::parse_asc(&SMALL.replace("4 5 -9999\n", ""), "a.asc").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.asc: rows = 1: expected nrows = 2 rows of data"
        );
    }

    fn write_tiff(keys: &[u16], values: &[f32], nodata: Option<&str>) -> Vec<u8> {
        use tiff::encoder::{TiffEncoder, colortype};
        use tiff::tags::Tag;
        let mut buf = std::io::Cursor::new(Vec::new());
        {
            let mut enc = TiffEncoder::new(&mut buf).unwrap();
            let mut img = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
            let e = img.encoder();
            e.write_tag(Tag::ModelPixelScaleTag, &[0.5f64, 0.5, 0.0][..])
                .unwrap();
            e.write_tag(
                Tag::ModelTiepointTag,
                &[0.0f64, 0.0, 0.0, -84.5, 37.0, 0.0][..],
            )
            .unwrap();
            e.write_tag(Tag::GeoKeyDirectoryTag, keys).unwrap();
            if let Some(nd) = nodata {
                e.write_tag(Tag::GdalNodata, nd).unwrap();
            }
            img.write_data(values).unwrap();
        }
        buf.into_inner()
    }

    const WGS84_KEYS: [u16; 16] = [1, 1, 0, 3, 1024, 0, 1, 2, 1025, 0, 1, 1, 2048, 0, 1, 4326];

    #[test]
    fn geotiff_parses_back_to_the_same_grid_as_the_asc() {
        let bytes = write_tiff(
            &WGS84_KEYS,
            &[1.0, 2.0, 3.0, 4.0, 5.0, -9999.0],
            Some("-9999"),
        );
        let t = Dem::read_geotiff(std::io::Cursor::new(bytes), "t.tif").unwrap();
        let a = Dem::parse_asc(SMALL, "small.asc").unwrap();
        assert_eq!(t, a);
    }

    #[test]
    fn geotiff_refuses_projected_and_other_datums() {
        let mut projected = WGS84_KEYS.to_vec();
        projected[7] = 1; // GTModelType projected
        projected[3] = 4;
        projected.extend([3072, 0, 1, 32616]);
        let e = Dem::read_geotiff(
            std::io::Cursor::new(write_tiff(&projected, &[0.0; 6], None)),
            "p.tif",
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with(
                "p.tif: ProjectedCSTypeGeoKey = EPSG:32616: expected a geographic WGS-84 grid"
            ),
            "{e}"
        );
        let mut nad27 = WGS84_KEYS.to_vec();
        nad27[15] = 4267;
        let e = Dem::read_geotiff(
            std::io::Cursor::new(write_tiff(&nad27, &[0.0; 6], None)),
            "n.tif",
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("n.tif: GeographicTypeGeoKey = EPSG:4267: expected EPSG:4326"),
            "{e}"
        );
    }
}
