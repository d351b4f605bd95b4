//! Tabulated functions of two variables, read from CSV and interpolated bilinearly.
//!
//! Two tables use this (issue #7, the paper's conclusion):
//!
//! - [`RcsTable`]: the vehicle's radar cross-section T_RCS(θ, φ) in m² over the azimuth θ and
//!   the elevation φ of the line of sight *in the vehicle's frame* (see
//!   [`crate::risk::probability`] for the angles). Rows are elevations in degrees, strictly
//!   increasing and covering [−90, 0] (the radars are below the vehicle); columns are azimuths
//!   in degrees, strictly increasing within [0, 360). The azimuth is periodic: between the last
//!   column and 360° + the first one the table interpolates across the wrap.
//! - [`PdTable`]: a radar's probability of detection P_D(RCS, R) per look, rows RCS in m²
//!   (strictly increasing, ≥ 0), columns slant range R in km (strictly increasing, > 0), every
//!   value in [0, 1]. Outside its axes the table is clamped to its edge; scenario loading
//!   checks that the axes cover every RCS the vehicle shows and every slant range it can have
//!   in the region, so clamping never happens on a planned trajectory.
//!
//! # File format
//!
//! Plain CSV, comma-separated. Lines starting with `#` and blank lines are skipped. The first
//! remaining line is the header: a label (any text, e.g. `elevation_deg\azimuth_deg`), then
//! the column axis values. Every further line is a row: its axis value, then one value per
//! column.
//!
//! ```text
//! # RCS in m2; rows: elevation (deg), columns: azimuth (deg), 0 = nose, 90 = left
//! elevation_deg\azimuth_deg,0,90,180,270
//! -90,1.0,1.0,1.0,1.0
//! 0,0.1,1.0,0.3,1.0
//! ```
//!
//! # Interpolation
//!
//! Bilinear on the cell [r_i, r_{i+1}] × [c_j, c_{j+1}] that holds the point:
//! f = (1−s)(1−u)·f_ij + s(1−u)·f_{i+1,j} + (1−s)u·f_{i,j+1} + s·u·f_{i+1,j+1} with
//! s = (r − r_i)/(r_{i+1} − r_i), u = (c − c_j)/(c_{j+1} − c_j). It reproduces the table at its
//! nodes and is continuous; between nodes it stays within the four corner values.

/// Why a table could not be read: the offending place and value, and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableError {
    /// Where and what, e.g. `line 4, column 3: "abc"`.
    pub value: String,
    /// What would have been accepted.
    pub expected: String,
}

fn err(value: impl Into<String>, expected: impl Into<String>) -> TableError {
    TableError {
        value: value.into(),
        expected: expected.into(),
    }
}

/// A grid of values over two strictly increasing axes, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Row axis values.
    pub rows: Vec<f64>,
    /// Column axis values.
    pub cols: Vec<f64>,
    /// The value at row i, column j is `values[i * cols.len() + j]`.
    pub values: Vec<f64>,
    /// Period of the column axis (360 for azimuths), or `None`.
    pub col_period: Option<f64>,
}

/// What the axes and the values of one kind of table must satisfy.
struct Spec {
    row_name: &'static str,
    col_name: &'static str,
    value_name: &'static str,
    value_ok: fn(f64) -> bool,
    value_expected: &'static str,
}

/// Parses the CSV text of a grid; axes are checked for being finite and strictly increasing,
/// values with the spec's predicate. Line and column numbers are 1-based, as an editor shows.
fn parse(text: &str, spec: &Spec) -> Result<Grid, TableError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim().trim_start_matches('\u{feff}')))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or_else(|| {
        err(
            "no header line",
            format!(
                "a header line `label,{},...` with the {} axis",
                spec.col_name, spec.col_name
            ),
        )
    })?;
    let number = |line: usize, col: usize, cell: &str| -> Result<f64, TableError> {
        cell.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                err(
                    format!("line {line}, column {col}: {:?}", cell.trim()),
                    "a finite number",
                )
            })
    };
    let cols = header
        .split(',')
        .enumerate()
        .skip(1)
        .map(|(c, cell)| number(header_line, c + 1, cell))
        .collect::<Result<Vec<f64>, _>>()?;
    if cols.len() < 2 {
        return Err(err(
            format!(
                "line {header_line}: {} {} value(s)",
                cols.len(),
                spec.col_name
            ),
            format!(
                "a header with a label and at least two {} values",
                spec.col_name
            ),
        ));
    }
    increasing(&cols, spec.col_name, &format!("line {header_line}"))?;
    let mut rows = Vec::new();
    let mut values = Vec::new();
    for (line, text) in lines {
        let cells: Vec<&str> = text.split(',').collect();
        if cells.len() != cols.len() + 1 {
            return Err(err(
                format!("line {line}: {} field(s)", cells.len()),
                format!(
                    "{} fields: the {} then one {} per {} in the header",
                    cols.len() + 1,
                    spec.row_name,
                    spec.value_name,
                    spec.col_name
                ),
            ));
        }
        rows.push(number(line, 1, cells[0])?);
        for (c, cell) in cells.iter().enumerate().skip(1) {
            let v = number(line, c + 1, cell)?;
            if !(spec.value_ok)(v) {
                return Err(err(
                    format!("line {line}, column {}: {v}", c + 1),
                    spec.value_expected,
                ));
            }
            values.push(v);
        }
    }
    if rows.len() < 2 {
        return Err(err(
            format!("{} data row(s)", rows.len()),
            format!("at least two rows, one per {} value", spec.row_name),
        ));
    }
    increasing(&rows, spec.row_name, "the first column")?;
    Ok(Grid {
        rows,
        cols,
        values,
        col_period: None,
    })
}

fn increasing(axis: &[f64], name: &str, place: &str) -> Result<(), TableError> {
    if let Some(w) = axis.windows(2).find(|w| w[0] >= w[1]) {
        return Err(err(
            format!("{place}: {name} {} then {}", w[0], w[1]),
            format!("strictly increasing {name} values"),
        ));
    }
    Ok(())
}

/// Index i of the interval \[axis\[i\], axis\[i+1\]\] that holds v and the fraction within it,
/// clamped to the ends.
fn locate(axis: &[f64], v: f64) -> (usize, f64) {
    let n = axis.len();
    if v <= axis[0] {
        return (0, 0.0);
    }
    if v >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    let i = axis.partition_point(|&a| a <= v) - 1;
    (i, (v - axis[i]) / (axis[i + 1] - axis[i]))
}

impl Grid {
    fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.cols.len() + j]
    }

    /// The bilinear interpolation at (row value r, column value c); clamped outside the
    /// axes, periodic in the columns when the grid has a period.
    pub fn interpolate(&self, r: f64, c: f64) -> f64 {
        let (i, s) = locate(&self.rows, r);
        let blend = |j0: usize, j1: usize, u: f64| {
            let lo = self.at(i, j0) * (1.0 - u) + self.at(i, j1) * u;
            let hi = self.at(i + 1, j0) * (1.0 - u) + self.at(i + 1, j1) * u;
            lo * (1.0 - s) + hi * s
        };
        match self.col_period {
            Some(period) => {
                let (first, n) = (self.cols[0], self.cols.len());
                let c = first + (c - first).rem_euclid(period);
                if c >= self.cols[n - 1] {
                    // Across the wrap: from the last column to the first one, one period on.
                    let span = first + period - self.cols[n - 1];
                    blend(n - 1, 0, (c - self.cols[n - 1]) / span)
                } else {
                    let (j, u) = locate(&self.cols, c);
                    blend(j, j + 1, u)
                }
            }
            None => {
                let (j, u) = locate(&self.cols, c);
                blend(j, j + 1, u)
            }
        }
    }

    /// The smallest and largest value in the grid (bilinear interpolation stays within them).
    pub fn value_range(&self) -> [f64; 2] {
        self.values
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &v| {
                [lo.min(v), hi.max(v)]
            })
    }
}

/// The vehicle's tabulated radar cross-section over (elevation, azimuth) in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RcsTable {
    /// Rows: elevation in degrees; columns: azimuth in degrees (periodic); values: m².
    pub grid: Grid,
}

impl RcsTable {
    /// Parses and checks an RCS table (see the module docs for the format).
    pub fn parse(text: &str) -> Result<RcsTable, TableError> {
        let mut grid = parse(
            text,
            &Spec {
                row_name: "elevation_deg",
                col_name: "azimuth_deg",
                value_name: "RCS in m²",
                value_ok: |v| v >= 0.0,
                value_expected: "an RCS in m² ≥ 0",
            },
        )?;
        let (az, el) = (&grid.cols, &grid.rows);
        if az[0] < 0.0 || az[az.len() - 1] >= 360.0 {
            return Err(err(
                format!("azimuths {} to {} deg", az[0], az[az.len() - 1]),
                "azimuths within [0, 360) degrees (the table is periodic in azimuth)",
            ));
        }
        if el[0] > -90.0 || el[el.len() - 1] < 0.0 || el[0] < -90.0 || el[el.len() - 1] > 90.0 {
            return Err(err(
                format!("elevations {} to {} deg", el[0], el[el.len() - 1]),
                "elevations from −90 (straight below) to at least 0 degrees, within [−90, 90]: the radars are below the vehicle",
            ));
        }
        grid.col_period = Some(360.0);
        Ok(RcsTable { grid })
    }

    /// RCS in m² at an azimuth and an elevation in degrees.
    pub fn rcs_m2(&self, azimuth_deg: f64, elevation_deg: f64) -> f64 {
        self.grid.interpolate(elevation_deg, azimuth_deg)
    }
}

/// A radar's tabulated probability of detection per look over (RCS, slant range).
#[derive(Debug, Clone, PartialEq)]
pub struct PdTable {
    /// Rows: RCS in m²; columns: slant range in km; values: P_D.
    pub grid: Grid,
}

impl PdTable {
    /// Parses and checks a P_D table (see the module docs for the format).
    pub fn parse(text: &str) -> Result<PdTable, TableError> {
        let grid = parse(
            text,
            &Spec {
                row_name: "rcs_m2",
                col_name: "range_km",
                value_name: "probability",
                value_ok: |v| (0.0..=1.0).contains(&v),
                value_expected: "a probability in [0, 1]",
            },
        )?;
        if grid.rows[0] < 0.0 {
            return Err(err(
                format!("first RCS {} m²", grid.rows[0]),
                "RCS values ≥ 0 m²",
            ));
        }
        if grid.cols[0] <= 0.0 {
            return Err(err(
                format!("first range {} km", grid.cols[0]),
                "ranges > 0 km",
            ));
        }
        Ok(PdTable { grid })
    }

    /// P_D at an RCS in m² and a slant range in km.
    pub fn pd(&self, rcs_m2: f64, range_km: f64) -> f64 {
        self.grid.interpolate(rcs_m2, range_km)
    }

    /// [first, last] RCS of the table, m².
    pub fn rcs_axis(&self) -> [f64; 2] {
        [self.grid.rows[0], self.grid.rows[self.grid.rows.len() - 1]]
    }

    /// [first, last] slant range of the table, km.
    pub fn range_axis(&self) -> [f64; 2] {
        [self.grid.cols[0], self.grid.cols[self.grid.cols.len() - 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RCS: &str = "# a comment\n\
        elevation_deg\\azimuth_deg,0,90,180,270\n\
        -90,2,2,2,2\n\
        0,0.1,1.0,0.3,1.0\n";

    #[test]
    fn bilinear_matches_hand_values() {
        let t = RcsTable::parse(RCS).unwrap();
        // Nodes.
        assert!((t.rcs_m2(0.0, 0.0) - 0.1).abs() < 1e-15);
        assert!((t.rcs_m2(180.0, 0.0) - 0.3).abs() < 1e-15);
        assert!((t.rcs_m2(90.0, -90.0) - 2.0).abs() < 1e-15);
        // Halfway in azimuth at 0°: (0.1 + 1.0)/2.
        assert!((t.rcs_m2(45.0, 0.0) - 0.55).abs() < 1e-15);
        // Halfway in both at (45°, −45°): the mean of 0.1, 1.0, 2, 2 = 1.275.
        assert!((t.rcs_m2(45.0, -45.0) - 1.275).abs() < 1e-15);
        // A quarter in azimuth (22.5°) and a third down (−30°):
        // top row 0.1 + 0.25·0.9 = 0.325, bottom 2; 0.325·(2/3) + 2·(1/3) = 0.88333…
        assert!((t.rcs_m2(22.5, -30.0) - (0.325 * 2.0 / 3.0 + 2.0 / 3.0)).abs() < 1e-15);
    }

    #[test]
    fn azimuth_is_periodic_across_the_wrap() {
        let t = RcsTable::parse(RCS).unwrap();
        // Between 270° (1.0) and 360° = 0° (0.1): at 315°, 0.55.
        assert!((t.rcs_m2(315.0, 0.0) - 0.55).abs() < 1e-15);
        assert!((t.rcs_m2(-45.0, 0.0) - 0.55).abs() < 1e-15);
        assert!((t.rcs_m2(405.0, 0.0) - 0.55).abs() < 1e-15);
        assert!((t.rcs_m2(359.999_999, 0.0) - 0.1).abs() < 1e-7);
    }

    #[test]
    fn pd_table_interpolates_and_clamps() {
        let t = PdTable::parse("rcs_m2\\range_km,1,3\n0,0.5,0.1\n2,1.0,0.3\n").unwrap();
        assert!((t.pd(1.0, 2.0) - (0.75 + 0.2) / 2.0).abs() < 1e-15);
        assert!(
            (t.pd(5.0, 0.5) - 1.0).abs() < 1e-15,
            "clamped at the corner"
        );
        let ([r0, r1], [d0, d1]) = (t.rcs_axis(), t.range_axis());
        assert!(r0.abs() < 1e-15 && (r1 - 2.0).abs() < 1e-15);
        assert!((d0 - 1.0).abs() < 1e-15 && (d1 - 3.0).abs() < 1e-15);
    }

    fn rcs_err(text: &str) -> TableError {
        RcsTable::parse(text).unwrap_err()
    }

    #[test]
    fn bad_tables_name_line_column_and_expectation() {
        let e = rcs_err("el\\az,0,90\n-90,1,x\n0,1,1\n");
        assert_eq!(e.value, "line 2, column 3: \"x\"");
        assert_eq!(e.expected, "a finite number");
        let e = rcs_err("el\\az,0,90\n-90,1\n0,1,1\n");
        assert_eq!(e.value, "line 2: 2 field(s)");
        assert!(e.expected.starts_with("3 fields"), "{}", e.expected);
        let e = rcs_err("el\\az,0,90,90\n-90,1,1,1\n0,1,1,1\n");
        assert!(e.value.contains("azimuth_deg 90 then 90"), "{}", e.value);
        assert!(e.expected.contains("strictly increasing"), "{}", e.expected);
        let e = rcs_err("el\\az,0,90\n0,1,1\n-90,1,1\n");
        assert!(e.value.contains("elevation_deg 0 then -90"), "{}", e.value);
        let e = rcs_err("el\\az,0,90\n-90,1,-1\n0,1,1\n");
        assert_eq!(e.value, "line 2, column 3: -1");
        let e = rcs_err("el\\az,0,360\n-90,1,1\n0,1,1\n");
        assert!(e.expected.contains("[0, 360)"), "{}", e.expected);
        let e = rcs_err("el\\az,0,90\n-60,1,1\n0,1,1\n");
        assert!(e.expected.contains("−90"), "{}", e.expected);
        let e = rcs_err("# only a comment\n");
        assert_eq!(e.value, "no header line");
        let e = PdTable::parse("r\\R,1,2\n0,0.5,1.5\n1,0.5,0.5\n").unwrap_err();
        assert_eq!(e.value, "line 2, column 3: 1.5");
        assert_eq!(e.expected, "a probability in [0, 1]");
        let e = PdTable::parse("r\\R,0,2\n0,0.5,0.5\n1,0.5,0.5\n").unwrap_err();
        assert!(e.expected.contains("> 0 km"), "{}", e.expected);
    }
}
