//! The trajectory as CSV (RFC 4180): a header with the unit in every column name, one row
//! per step, empty fields where a value does not exist (the control at arrival, the cell at
//! t = 0). With a `[geo]` table ([`to_csv_for`]) three columns follow the ten of [`HEADER`]:
//! WGS-84 latitude and longitude (degrees, 9 decimals) and the height above mean sea level
//! (m), so that readers of the plain file read this one unchanged.

use crate::geo::LocalFrame;
use crate::output::json::trajectory_rows;
use crate::report::Report;
use crate::scenario::Scenario;

/// The CSV header.
pub const HEADER: &str = "t,time_s,x_km,y_km,vx_kmh,vy_kmh,speed_kmh,ux_ms2,uy_ms2,cell";

/// The columns appended when the scenario has a `[geo]` table.
pub const GEO_COLUMNS: &str = "lat_deg,lon_deg,alt_m";

/// The trajectory of a report as CSV text (only the header without a trajectory).
pub fn to_csv(report: &Report) -> String {
    render(report, None)
}

/// The trajectory as CSV, with [`GEO_COLUMNS`] when the scenario has a `[geo]` table.
pub fn to_csv_for(scenario: &Scenario, report: &Report) -> String {
    let geo = scenario
        .geo
        .as_ref()
        .map(|g| (LocalFrame::new(g), scenario.vehicle.altitude_km));
    render(report, geo.as_ref())
}

fn render(report: &Report, geo: Option<&(LocalFrame, f64)>) -> String {
    let mut out = String::from(HEADER);
    if geo.is_some() {
        out.push(',');
        out.push_str(GEO_COLUMNS);
    }
    out.push('\n');
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in trajectory_rows(report) {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}",
            r.t,
            r.time_s,
            r.x_km,
            r.y_km,
            r.vx_kmh,
            r.vy_kmh,
            r.vx_kmh.hypot(r.vy_kmh),
            opt(r.ux_ms2),
            opt(r.uy_ms2),
            r.cell.map_or(String::new(), |c| c.to_string())
        ));
        if let Some((frame, altitude_km)) = geo {
            let p = frame.to_geodetic([r.x_km, r.y_km]);
            out.push_str(&format!(
                ",{:.9},{:.9},{:.3}",
                p.lat_deg,
                p.lon_deg,
                // With [terrain] the verifier's per-step altitude (terrain following, layers).
                r.alt_m.unwrap_or_else(|| frame.altitude_m(*altitude_km))
            ));
        }
        out.push('\n');
    }
    out
}
