//! MAVLink plain-text missions, `QGC WPL 110` (`.waypoints`): the format QGroundControl,
//! Mission Planner and MAVProxy read (mavlink.io "File Formats"; QGC's
//! `MissionItem::load(QTextStream&)` takes a line only when it has exactly 12 tab-separated
//! fields).
//!
//! ```text
//! QGC WPL 110
//! <index> <current> <frame> <command> <p1> <p2> <p3> <p4> <lat> <lon> <alt> <autocontinue>
//! ```
//!
//! Line 0 is home, ArduPilot's convention: current 1, frame 0 (MAV_FRAME_GLOBAL, altitude
//! above mean sea level), command 16. Lines 1… are the waypoints of [`super::mission`]:
//! current 0, frame 3 (MAV_FRAME_GLOBAL_RELATIVE_ALT), command 16, p1 hold 0 s, p2 acceptance
//! radius (m), p3 pass-through 0, p4 yaw 0 (ignored by fixed-wing navigation; the text format
//! has no portable NaN), autocontinue 1. Fields are tab-separated and lines end in `\n`.
//! Latitude and longitude have 9 decimals (0.1 mm), altitudes and radii 3 (1 mm).

use crate::output::mission::mission;
use crate::report::Report;
use crate::scenario::Scenario;

/// The format's name in messages.
pub const FORMAT: &str = "MAVLink waypoints (.waypoints, QGC WPL 110)";
/// The first line.
pub const HEADER: &str = "QGC WPL 110";

/// The waypoint file of a verified trajectory (errors: no `[geo]`, no verified trajectory).
pub fn to_wpl(scenario: &Scenario, report: &Report) -> Result<String, crate::Error> {
    let m = mission(scenario, report, FORMAT)?;
    let mut out = String::from(HEADER);
    out.push('\n');
    let mut line = |index: usize, current: u8, frame: u8, p2: f64, lat: f64, lon: f64, alt: f64| {
        let fields = [
            index.to_string(),
            current.to_string(),
            frame.to_string(),
            "16".to_string(),
            "0".to_string(),
            format!("{p2:.3}"),
            "0".to_string(),
            "0".to_string(),
            format!("{lat:.9}"),
            format!("{lon:.9}"),
            format!("{alt:.3}"),
            "1".to_string(),
        ];
        out.push_str(&fields.join("\t"));
        out.push('\n');
    };
    line(0, 1, 0, 0.0, m.home.lat_deg, m.home.lon_deg, m.home_alt_m);
    for (k, w) in m.waypoints.iter().enumerate() {
        line(
            k + 1,
            0,
            3,
            w.acceptance_radius_m,
            w.at.lat_deg,
            w.at.lon_deg,
            w.relative_alt_m,
        );
    }
    Ok(out)
}
