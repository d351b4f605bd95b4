//! `--export PATH`: the file formats other tools read, chosen by the file's extension.
//! Every writer is a pure function from the scenario and the report to the file's text; the
//! caller writes them (all of one run together, [`super::write_all_atomic`]).

use std::path::Path;

use crate::output::{csv, geojson, kml, qgc_plan, wpl};
use crate::report::Report;
use crate::scenario::Scenario;

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// GeoJSON, RFC 7946 (`.geojson`).
    GeoJson,
    /// KML 2.2 (`.kml`).
    Kml,
    /// QGroundControl plan (`.plan`).
    QgcPlan,
    /// MAVLink `QGC WPL 110` text (`.waypoints`).
    Waypoints,
    /// The trajectory as CSV (`.csv`), with latitude and longitude when `[geo]` is given.
    Csv,
}

impl Format {
    /// Every format, in the order of [`Format::EXTENSIONS`].
    pub const ALL: [Format; 5] = [
        Format::GeoJson,
        Format::Kml,
        Format::QgcPlan,
        Format::Waypoints,
        Format::Csv,
    ];

    /// The extensions, as the user writes them.
    pub const EXTENSIONS: [&'static str; 5] = [".geojson", ".kml", ".plan", ".waypoints", ".csv"];

    /// The format of a path by its extension (case-insensitive); `None` for any other.
    pub fn of_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Format::ALL
            .into_iter()
            .find(|f| f.extension().trim_start_matches('.') == ext)
    }

    /// The extension with its dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::GeoJson => ".geojson",
            Format::Kml => ".kml",
            Format::QgcPlan => ".plan",
            Format::Waypoints => ".waypoints",
            Format::Csv => ".csv",
        }
    }

    /// The name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::GeoJson => geojson::FORMAT,
            Format::Kml => kml::FORMAT,
            Format::QgcPlan => qgc_plan::FORMAT,
            Format::Waypoints => wpl::FORMAT,
            Format::Csv => "CSV (.csv)",
        }
    }

    /// True when the format places the plan on the Earth and so needs `[geo]`.
    pub fn needs_geo(self) -> bool {
        !matches!(self, Format::Csv)
    }

    /// True for the formats an autopilot flies: they need a verified trajectory.
    pub fn needs_verified_trajectory(self) -> bool {
        matches!(self, Format::QgcPlan | Format::Waypoints)
    }

    /// The file's text, with the default [`ExportOptions`] (autopilot missions whose legs
    /// cut an obstacle are refused).
    pub fn render(self, scenario: &Scenario, report: &Report) -> Result<String, crate::Error> {
        self.render_with(scenario, report, &ExportOptions::default())
    }

    /// The file's text. An autopilot format ([`Format::needs_verified_trajectory`]) is
    /// refused when a straight leg between two samples crosses an obstacle (the verifier's
    /// `segment_crossings`, possible with `model.interstep_avoidance = false`): the vehicle
    /// flies those legs. Maps (GeoJSON, KML, CSV) show the legs as they are and stay allowed.
    pub fn render_with(
        self,
        scenario: &Scenario,
        report: &Report,
        options: &ExportOptions,
    ) -> Result<String, crate::Error> {
        if self.needs_verified_trajectory() && !options.allow_cut_corners {
            refuse_cut_corners(self, report)?;
        }
        match self {
            Format::GeoJson => geojson::to_geojson(scenario, report),
            Format::Kml => kml::to_kml(scenario, report),
            Format::QgcPlan => qgc_plan::to_qgc_plan(scenario, report),
            Format::Waypoints => wpl::to_wpl(scenario, report),
            Format::Csv => Ok(csv::to_csv_for(scenario, report)),
        }
    }
}

/// Choices of an export.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExportOptions {
    /// Write autopilot missions even when a leg between samples cuts an obstacle.
    pub allow_cut_corners: bool,
}

/// An error naming the legs that cut an obstacle, if any.
fn refuse_cut_corners(format: Format, report: &Report) -> Result<(), crate::Error> {
    let Some(v) = &report.verification else {
        return Ok(());
    };
    if v.segment_crossings.is_empty() {
        return Ok(());
    }
    let legs: Vec<String> = v
        .segment_crossings
        .iter()
        .map(|c| match c.step {
            Some(t) => format!("{} → {}", t.saturating_sub(1), t),
            None => c.message.clone(),
        })
        .collect();
    Err(crate::Error::Export {
        format: format.name().to_string(),
        message: format!(
            "the straight leg(s) between steps {} cut an obstacle (or leave the region), and a \
             vehicle flying this mission would go through it: plan with \
             model.interstep_avoidance = true, or pass --allow-cut-corners to write it anyway",
            legs.join(", ")
        ),
    })
}
