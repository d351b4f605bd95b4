//! QGroundControl plan files (`.plan`, JSON), as QGroundControl 4.x writes and loads them
//! (the Plan file format of the QGC developer guide; the loader rules of
//! `PlanMasterController::loadFromFile`, `MissionController::_loadJsonMissionFileV2`,
//! `MissionItem::load`, `SimpleMissionItem::load`, `GeoFenceController::load`,
//! `QGCFencePolygon::loadFromJson` and `RallyPointController::load`):
//!
//! - top level: `fileType` "Plan", `version` 1, `groundStation` "uavmilp" (the loader asks
//!   for a string: the program that wrote the file), and the objects
//!   `mission`, `geoFence` and `rallyPoints` (all three required by the loader);
//! - `mission`: `version` 2, `firmwareType` 12 (MAV_AUTOPILOT_PX4), `vehicleType` 1
//!   (MAV_TYPE_FIXED_WING: the paper's vehicle flies at up to 144 km/h), `cruiseSpeed` and
//!   `hoverSpeed` (m/s; see [`super::mission`]), `globalPlanAltitudeMode` 1 (relative),
//!   `plannedHomePosition` [lat, lon, alt AMSL] and `items`;
//! - each item: `type` "SimpleItem", `command` 16 (MAV_CMD_NAV_WAYPOINT), `frame` 3
//!   (MAV_FRAME_GLOBAL_RELATIVE_ALT), `params` (7: hold 0 s, acceptance radius m, pass-through
//!   0, yaw `null` = unchanged, latitude, longitude, altitude above home), `autoContinue`
//!   true, `doJumpId` (1, 2, …), and `AltitudeMode` 1, `Altitude`, `AMSLAltAboveTerrain`
//!   `null` (the loader wants all three or none);
//! - `geoFence`: `version` 2, `circles` [], and one exclusion polygon per obstacle
//!   (`inclusion` false, `version` 1, `polygon` [[lat, lon], …], counter-clockwise, not
//!   closed: QGC closes fences itself). Polygons are the obstacle rectangles with their sides
//!   cut into pieces of at most [`FENCE_PIECE_KM`], few vertices for the autopilot's fence
//!   memory, and a piece bows by at most L²·tan|φ|/8R from the plane's straight side: 8 cm at
//!   45°, 14 cm at 60° ([`crate::geo::LocalFrame::ring_with`]);
//! - `rallyPoints`: `version` 2, `points` [].
//!
//! Coordinates are rounded to 1e-9° (0.1 mm) and heights to 1 mm.

use serde_json::{Value, json};

use crate::geo::LocalFrame;
use crate::output::mission::mission;
use crate::report::Report;
use crate::scenario::Scenario;

/// The format's name in messages.
pub const FORMAT: &str = "QGroundControl plan (.plan)";
/// Longest piece of an obstacle's side in the fence polygons, km.
pub const FENCE_PIECE_KM: f64 = 2.0;
/// MAV_CMD_NAV_WAYPOINT.
pub const MAV_CMD_NAV_WAYPOINT: u32 = 16;
/// MAV_FRAME_GLOBAL_RELATIVE_ALT.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u32 = 3;
/// MAV_AUTOPILOT_PX4.
pub const MAV_AUTOPILOT_PX4: u32 = 12;
/// MAV_TYPE_FIXED_WING.
pub const MAV_TYPE_FIXED_WING: u32 = 1;
/// QGroundControl's AltitudeModeRelative.
pub const ALTITUDE_MODE_RELATIVE: u32 = 1;

/// Degrees rounded to 1e-9.
pub(crate) fn deg(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// Metres rounded to 1 mm.
pub(crate) fn metres(v: f64) -> f64 {
    (v * 1e3).round() / 1e3
}

/// A geofence polygon of the ring (km), sides cut into pieces of at most
/// [`FENCE_PIECE_KM`].
fn fence(frame: &LocalFrame, ring_km: &[[f64; 2]], inclusion: bool) -> Value {
    let mut ring = frame.polygon_ring_with(ring_km, FENCE_PIECE_KM);
    ring.pop();
    let points: Vec<Value> = ring
        .iter()
        .map(|p| json!([deg(p.lat_deg), deg(p.lon_deg)]))
        .collect();
    json!({"inclusion": inclusion, "polygon": points, "version": 1})
}

/// The plan file of a verified trajectory (errors: no `[geo]`, no verified trajectory).
pub fn to_qgc_plan(scenario: &Scenario, report: &Report) -> Result<String, crate::Error> {
    let m = mission(scenario, report, FORMAT)?;
    let frame = LocalFrame::of(scenario.geo.as_ref(), FORMAT)?;
    let items: Vec<Value> = m
        .waypoints
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let alt = metres(w.relative_alt_m);
            json!({
                "AMSLAltAboveTerrain": null,
                "Altitude": alt,
                "AltitudeMode": ALTITUDE_MODE_RELATIVE,
                "autoContinue": true,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": k + 1,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, metres(w.acceptance_radius_m), 0, null, deg(w.at.lat_deg), deg(w.at.lon_deg), alt],
                "type": "SimpleItem",
            })
        })
        .collect();
    let polygons: Vec<Value> = scenario
        .obstacles
        .iter()
        .map(|o| {
            let mut ring = frame.ring_with(o.x_km, o.y_km, FENCE_PIECE_KM);
            ring.pop();
            let points: Vec<Value> = ring
                .iter()
                .map(|p| json!([deg(p.lat_deg), deg(p.lon_deg)]))
                .collect();
            json!({"inclusion": false, "polygon": points, "version": 1})
        })
        .chain(scenario.polygons.iter().flat_map(|z| {
            // A fence polygon has no holes: a zone with holes is fenced by its convex
            // pieces, whose union is the zone without them.
            let rings: Vec<Vec<[f64; 2]>> = if z.holes_km.is_empty() {
                vec![z.ring()]
            } else {
                z.convex_pieces().into_iter().map(|p| p.vertices).collect()
            };
            rings
                .into_iter()
                .map(|r| fence(&frame, &r, false))
                .collect::<Vec<_>>()
        }))
        // A region polygon is an inclusion fence.
        .chain(
            scenario
                .region
                .polygon_ring()
                .map(|r| fence(&frame, &r, true)),
        )
        .collect();
    let speed = metres(m.cruise_speed_ms);
    let plan = json!({
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": polygons, "version": 2},
        "groundStation": "uavmilp",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": speed,
            "items": items,
            "plannedHomePosition": [deg(m.home.lat_deg), deg(m.home.lon_deg), metres(m.home_alt_m)],
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    });
    let mut text = serde_json::to_string_pretty(&plan).expect("plans serialise");
    text.push('\n');
    Ok(text)
}
