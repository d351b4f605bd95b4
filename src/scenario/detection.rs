//! The `[detection]` table: the vehicle's radar signature and one detection model per radar
//! (issue #7). Without it every radar is the paper's ellipsoid D, unchanged.
//!
//! ```toml
//! [detection]
//! rcs_broadside_m2 = 1.0                  # ellipsoid signature: broadside RCS (nose-on: b/a of it)
//! # rcs_table = "tables/rcs-example.csv"  # or a tabulated RCS (azimuth × elevation, vehicle frame)
//!
//! [[detection.radars]]                    # one per [[radars]] entry, in the same order
//! model = "radar-equation"                # "ellipsoid" (D), "radar-equation" or "table"
//! snr_ref_db = 13.0                       # SNR at range_ref_km for an RCS of rcs_ref_m2
//! range_ref_km = 10.0
//! rcs_ref_m2 = 1.0
//! p_fa = 1e-6
//!
//! [[detection.radars]]
//! model = "table"
//! pd_table = "tables/pd-swerling1.csv"    # P_D(RCS, range), relative to the scenario file
//! ```
//!
//! Either every radar has a probability-of-detection model or none has: the ellipsoid's D
//! (an abstract risk density) and per-look probabilities do not add. With P_D models the
//! risk the MILP linearises is g = −ln(1 − p) per step (see [`crate::risk::probability`]).
//!
//! Checks come in two stages like the rest of the scenario: [`validate`] without I/O, then
//! [`load_tables`] reads the CSV files (paths relative to the scenario file) and checks that
//! their axes cover every RCS and slant range the vehicle can meet in the region.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::Scenario;
use super::validate::Issue;
use crate::risk::table::{PdTable, RcsTable, TableError};

/// The vehicle's signature and the radars' detection models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detection {
    /// Broadside RCS of the ellipsoid signature in m²; at aspect β the ellipsoid shows
    /// rcs_broadside_m2 · √(sin²β + (b/a)² cos²β), the factor of D (docs/model.md).
    #[serde(default = "one")]
    pub rcs_broadside_m2: f64,
    /// A tabulated RCS (CSV: rows elevation, columns azimuth, vehicle frame) instead of the
    /// ellipsoid; path relative to the scenario file.
    #[serde(default)]
    pub rcs_table: Option<String>,
    /// One model per `[[radars]]` entry in the same order; empty: all the paper's ellipsoid D.
    #[serde(default)]
    pub radars: Vec<RadarModel>,
    /// The tables, read when the scenario was read ([`Scenario::from_file`]).
    #[serde(skip)]
    pub loaded: Option<Arc<LoadedTables>>,
}

fn one() -> f64 {
    1.0
}

impl Default for Detection {
    fn default() -> Self {
        Detection {
            rcs_broadside_m2: 1.0,
            rcs_table: None,
            radars: Vec::new(),
            loaded: None,
        }
    }
}

/// Which detection model a radar has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RadarModelKind {
    /// The paper's ellipsoid risk D (docs/model.md): no probability.
    #[default]
    Ellipsoid,
    /// SNR from the radar equation, P_D from Swerling I ([`crate::risk::radar_equation`]).
    RadarEquation,
    /// P_D(RCS, range) from a CSV table ([`crate::risk::table::PdTable`]).
    Table,
}

impl RadarModelKind {
    /// True for the models that give a probability of detection.
    pub fn has_probability(self) -> bool {
        self != RadarModelKind::Ellipsoid
    }

    fn word(self) -> &'static str {
        match self {
            RadarModelKind::Ellipsoid => "ellipsoid",
            RadarModelKind::RadarEquation => "radar-equation",
            RadarModelKind::Table => "table",
        }
    }
}

/// One radar's detection model; which fields it takes depends on `model`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadarModel {
    /// The model.
    #[serde(default)]
    pub model: RadarModelKind,
    /// Radar equation: SNR in dB at `range_ref_km` for an RCS of `rcs_ref_m2`.
    #[serde(default)]
    pub snr_ref_db: Option<f64>,
    /// Radar equation: reference slant range, km.
    #[serde(default)]
    pub range_ref_km: Option<f64>,
    /// Radar equation: reference RCS, m² (default 1).
    #[serde(default)]
    pub rcs_ref_m2: Option<f64>,
    /// Radar equation: probability of false alarm per look, in (0, 1).
    #[serde(default)]
    pub p_fa: Option<f64>,
    /// Table: the CSV of P_D(RCS, range), relative to the scenario file.
    #[serde(default)]
    pub pd_table: Option<String>,
}

/// The tables a scenario refers to, read and checked.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadedTables {
    /// The vehicle's RCS table, where `detection.rcs_table` names one.
    pub rcs: Option<RcsTable>,
    /// Per radar, its P_D table where its model is "table".
    pub pd: Vec<Option<PdTable>>,
}

impl Detection {
    /// True when the radars have P_D models (then all have: validation rejects a mix).
    pub fn has_probability(&self) -> bool {
        self.radars.iter().any(|r| r.model.has_probability())
    }
}

fn issue(field: impl Into<String>, value: impl std::fmt::Debug, expected: &str) -> Issue {
    Issue {
        field: field.into(),
        value: format!("{value:?}"),
        expected: expected.to_string(),
    }
}

/// The `[detection]` checks that need no file: shapes, required and forbidden fields,
/// ranges, and the probability budget's requirement of P_D models.
pub(crate) fn validate(s: &Scenario) -> Result<(), Issue> {
    let d = &s.detection;
    let b = d.rcs_broadside_m2;
    if !b.is_finite() || b <= 0.0 || b > 1e9 {
        return Err(issue(
            "detection.rcs_broadside_m2",
            b,
            "a positive RCS in m² up to 1e9",
        ));
    }
    if !d.radars.is_empty() && d.radars.len() != s.radars.len() {
        return Err(issue(
            "detection.radars",
            format!("{} entries", d.radars.len()),
            &format!(
                "one entry per [[radars]] entry, in the same order ({} radar(s)), or none",
                s.radars.len()
            ),
        ));
    }
    let first_probability = d.radars.iter().position(|r| r.model.has_probability());
    for (i, r) in d.radars.iter().enumerate() {
        let f = |name: &str| format!("detection.radars[{i}].{name}");
        if let Some(j) = first_probability
            && !r.model.has_probability()
        {
            return Err(issue(
                f("model"),
                r.model.word(),
                &format!(
                    "a probability model (\"radar-equation\" or \"table\") as detection.radars[{j}] has: \
                     the ellipsoid's D and probabilities of detection do not add, so give every radar a P_D model or none"
                ),
            ));
        }
        let wants = |name: &str| match r.model {
            RadarModelKind::Ellipsoid => false,
            RadarModelKind::RadarEquation => {
                matches!(name, "snr_ref_db" | "range_ref_km" | "rcs_ref_m2" | "p_fa")
            }
            RadarModelKind::Table => name == "pd_table",
        };
        let given = [
            ("snr_ref_db", r.snr_ref_db.map(|v| format!("{v:?}"))),
            ("range_ref_km", r.range_ref_km.map(|v| format!("{v:?}"))),
            ("rcs_ref_m2", r.rcs_ref_m2.map(|v| format!("{v:?}"))),
            ("p_fa", r.p_fa.map(|v| format!("{v:?}"))),
            ("pd_table", r.pd_table.clone()),
        ];
        for (name, value) in &given {
            if let Some(v) = value
                && !wants(name)
            {
                return Err(Issue {
                    field: f(name),
                    value: v.clone(),
                    expected: format!("no {name} with model = \"{}\"", r.model.word()),
                });
            }
        }
        match r.model {
            RadarModelKind::Ellipsoid => {}
            RadarModelKind::RadarEquation => {
                let need = |name: &str, v: Option<f64>| {
                    v.ok_or_else(|| {
                        issue(
                            f(name),
                            "missing",
                            &format!("{name}, required with model = \"radar-equation\""),
                        )
                    })
                };
                let snr = need("snr_ref_db", r.snr_ref_db)?;
                if !snr.is_finite() || snr.abs() > 200.0 {
                    return Err(issue(
                        f("snr_ref_db"),
                        snr,
                        "a finite SNR in dB within ±200",
                    ));
                }
                let range = need("range_ref_km", r.range_ref_km)?;
                if !range.is_finite() || range <= 0.0 || range > super::validate::MAX_COORDINATE_KM
                {
                    return Err(issue(
                        f("range_ref_km"),
                        range,
                        "a positive range in km up to 1e5",
                    ));
                }
                let rcs = r.rcs_ref_m2.unwrap_or(1.0);
                if !rcs.is_finite() || rcs <= 0.0 || rcs > 1e9 {
                    return Err(issue(
                        f("rcs_ref_m2"),
                        rcs,
                        "a positive RCS in m² up to 1e9",
                    ));
                }
                let p_fa = need("p_fa", r.p_fa)?;
                if !(p_fa > 0.0 && p_fa < 1.0) {
                    return Err(issue(
                        f("p_fa"),
                        p_fa,
                        "a probability of false alarm strictly between 0 and 1",
                    ));
                }
            }
            RadarModelKind::Table => match &r.pd_table {
                Some(p) if !p.trim().is_empty() => {}
                other => {
                    return Err(issue(
                        f("pd_table"),
                        other.as_deref().unwrap_or("missing"),
                        "the path of a P_D(RCS, range) CSV file, required with model = \"table\"",
                    ));
                }
            },
        }
    }
    if let Some(path) = &d.rcs_table
        && first_probability.is_none()
    {
        return Err(issue(
            "detection.rcs_table",
            path,
            "an RCS table only together with P_D models in [[detection.radars]] (the ellipsoid's D uses rcs_axis_ratio)",
        ));
    }
    if let Some(k) = s.risk.heading_sectors {
        if !(2..=36).contains(&k) {
            return Err(issue("risk.heading_sectors", k, "an integer from 2 to 36"));
        }
        if !matches!(
            s.risk.fit,
            super::FitKind::LeastSquares | super::FitKind::Optimistic
        ) {
            return Err(issue(
                "risk.heading_sectors",
                k,
                "heading sectors only with risk.fit = \"least-squares\" or \"optimistic\" (their constants are least-squares fits or proven lower bounds per sector)",
            ));
        }
    }
    if let Some(k) = s.risk.radial_wedges {
        if let Some(expected) = crate::risk::radial::unfit_wedge_count(k as usize) {
            return Err(issue("risk.radial_wedges", k, &expected));
        }
        if s.risk.fit != super::FitKind::Optimistic {
            return Err(issue(
                "risk.radial_wedges",
                k,
                "the radial bound only with risk.fit = \"optimistic\" (it is a proven lower bound; \
                 solve --certify --radial-wedges K plans the certificate's lower bounds with it)",
            ));
        }
        if let Some(why) = crate::risk::radial::refusal(s) {
            return Err(issue("risk.radial_wedges", k, &why));
        }
    }
    if s.risk.fit == super::FitKind::Optimistic {
        // The optimistic fit's bound is proven from the closed form (`risk::optimistic`).
        if let Some(path) = &d.rcs_table {
            return Err(issue(
                "risk.fit",
                "optimistic",
                &format!(
                    "a risk function with a proven lower bound, but detection.rcs_table = {path:?} is \
                     interpolated data with no such bound; use the ellipsoid signature \
                     (rcs_broadside_m2 and vehicle.rcs_axis_ratio) or another fit"
                ),
            ));
        }
        if let Some(j) = d
            .radars
            .iter()
            .position(|r| r.model == RadarModelKind::Table)
        {
            return Err(issue(
                "risk.fit",
                "optimistic",
                &format!(
                    "a risk function with a proven lower bound, but detection.radars[{j}] has \
                     model = \"table\" (interpolated P_D with no such bound); use \
                     model = \"radar-equation\" or another fit"
                ),
            ));
        }
    }
    if let Some(p) = s.objective.detection_probability_max {
        if !(p > 0.0 && p < 1.0) {
            return Err(issue(
                "objective.detection_probability_max",
                p,
                "a probability strictly between 0 and 1",
            ));
        }
        if first_probability.is_none() {
            return Err(issue(
                "objective.detection_probability_max",
                p,
                "P_D models for the radars ([[detection.radars]] with model = \"radar-equation\" or \"table\"): \
                 the ellipsoid's D is not a probability",
            ));
        }
    }
    Ok(())
}

fn table_issue(field: String, path: &Path, e: TableError) -> Issue {
    Issue {
        field,
        value: format!("{}: {}", path.display(), e.value),
        expected: e.expected,
    }
}

fn read(field: &str, base_dir: &Path, name: &str) -> Result<(std::path::PathBuf, String), Issue> {
    let path = base_dir.join(name);
    std::fs::read_to_string(&path)
        .map(|text| (path.clone(), text))
        .map_err(|e| Issue {
            field: field.to_string(),
            value: format!("{name:?} ({}: {e})", path.display()),
            expected: "a readable CSV file (paths are relative to the scenario file)".to_string(),
        })
}

/// Slant ranges [min, max] in km from a radar to any point of the region, h km below.
fn slant_ranges(s: &Scenario, radar: usize) -> [f64; 2] {
    let r = &s.radars[radar];
    let h = s.vehicle.altitude_km - r.elevation_km;
    let gap = |p: f64, range: [f64; 2]| (range[0] - p).max(p - range[1]).max(0.0);
    let far = |p: f64, range: [f64; 2]| (p - range[0]).abs().max((p - range[1]).abs());
    let (px, py) = (r.position_km[0], r.position_km[1]);
    let near = gap(px, s.region.x_km).hypot(gap(py, s.region.y_km));
    let farthest = far(px, s.region.x_km).hypot(far(py, s.region.y_km));
    [near.hypot(h), farthest.hypot(h)]
}

/// Reads the CSV tables the scenario names (relative to `base_dir`), checks them and stores
/// them in `detection.loaded`. A P_D table must cover every RCS the vehicle's signature takes
/// and every slant range from its radar to the region.
pub(crate) fn load_tables(s: &mut Scenario, base_dir: &Path) -> Result<(), Issue> {
    let d = &s.detection;
    if !d.has_probability() {
        return Ok(());
    }
    let rcs = match &d.rcs_table {
        Some(name) => {
            let (path, text) = read("detection.rcs_table", base_dir, name)?;
            Some(
                RcsTable::parse(&text)
                    .map_err(|e| table_issue("detection.rcs_table".into(), &path, e))?,
            )
        }
        None => None,
    };
    let k = s.vehicle.rcs_axis_ratio;
    let signature = match &rcs {
        Some(t) => t.grid.value_range(),
        None => {
            let (a, b) = (d.rcs_broadside_m2, d.rcs_broadside_m2 * k);
            [a.min(b), a.max(b)]
        }
    };
    let mut pd = Vec::with_capacity(d.radars.len());
    for (i, r) in d.radars.iter().enumerate() {
        let Some(name) = r
            .pd_table
            .as_ref()
            .filter(|_| r.model == RadarModelKind::Table)
        else {
            pd.push(None);
            continue;
        };
        let field = format!("detection.radars[{i}].pd_table");
        let (path, text) = read(&field, base_dir, name)?;
        let table = PdTable::parse(&text).map_err(|e| table_issue(field.clone(), &path, e))?;
        let [lo, hi] = table.rcs_axis();
        if lo > signature[0] || hi < signature[1] {
            return Err(Issue {
                field,
                value: format!("{}: RCS {lo} to {hi} m²", path.display()),
                expected: format!(
                    "RCS rows covering the vehicle's signature, {} to {} m² ({})",
                    signature[0],
                    signature[1],
                    if rcs.is_some() {
                        "detection.rcs_table"
                    } else {
                        "the ellipsoid: rcs_axis_ratio to 1 times detection.rcs_broadside_m2"
                    }
                ),
            });
        }
        let [near, far] = slant_ranges(s, i);
        let [r0, r1] = table.range_axis();
        if r0 > near || r1 < far {
            return Err(Issue {
                field,
                value: format!("{}: ranges {r0} to {r1} km", path.display()),
                expected: format!(
                    "range columns covering the slant ranges from radars[{i}] to the region, {near:.4} to {far:.4} km"
                ),
            });
        }
        pd.push(Some(table));
    }
    s.detection.loaded = Some(Arc::new(LoadedTables { rcs, pd }));
    Ok(())
}
