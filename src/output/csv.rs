//! The trajectory as CSV (RFC 4180): a header with the unit in every column name, one row
//! per step, empty fields where a value does not exist (the control at arrival, the cell at
//! t = 0).

use crate::output::json::trajectory_rows;
use crate::plan::Report;

/// The CSV header.
pub const HEADER: &str = "t,time_s,x_km,y_km,vx_kmh,vy_kmh,speed_kmh,ux_ms2,uy_ms2,cell";

/// The trajectory of a report as CSV text (only the header without a trajectory).
pub fn to_csv(report: &Report) -> String {
    let mut out = String::from(HEADER);
    out.push('\n');
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in trajectory_rows(report) {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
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
    }
    out
}
