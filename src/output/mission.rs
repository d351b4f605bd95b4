//! The mission the autopilot formats fly ([`super::qgc_plan`], [`super::wpl`]): the planned
//! trajectory as MAV_CMD_NAV_WAYPOINT items.
//!
//! ## The rule
//!
//! - Only a trajectory the independent verifier passed is exported; anything else is an
//!   error ("do not fly this trajectory" is never written into an autopilot file).
//! - Home is the start point on the ground (0 km elevation, `origin_alt_m` above mean sea
//!   level). No take-off or landing items: the mission begins where the plan does, in the
//!   air at the start, so add a take-off in the ground station when launching from home.
//! - One waypoint per time step, t = 1 … arrival, at the step's sampled position; a sample
//!   closer than [`MIN_SPACING_M`] to the previous waypoint (or to the start) is dropped.
//! - Altitude: `1000 · vehicle.altitude_km` m relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT).
//! - Acceptance radius (param 2) of a waypoint: half the shorter of its two legs (the last
//!   one: half its incoming leg). Consecutive acceptance circles never overlap, so the
//!   vehicle must reach every waypoint in order, and the radius grows with the step length
//!   (speed × Δt): 400 m for the paper's 800 m steps.
//! - Cruise speed: the length of the waypoint polyline over the planned arrival time, so the
//!   ground station's time estimate equals the plan's arrival time. The per-step speeds of
//!   the plan are not sent (no MAV_CMD_DO_CHANGE_SPEED): the GeoJSON and CSV carry them.
//! - Between samples the vehicle flies straight legs; with the default
//!   `model.interstep_avoidance = false` a leg may cut an obstacle's corner (the verifier
//!   reports it): set it to true for plans meant to be flown.

use crate::geo::{LatLon, LocalFrame};
use crate::report::Report;
use crate::scenario::Scenario;

/// Samples closer than this to the previous waypoint are dropped, m.
pub const MIN_SPACING_M: f64 = 1.0;

/// One waypoint of the mission.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionWaypoint {
    /// The plan's time step of this waypoint.
    pub step: usize,
    /// Planned time of passage, s after the start.
    pub time_s: f64,
    /// Position in the scenario's frame, km.
    pub position_km: [f64; 2],
    /// Position on the Earth.
    pub at: LatLon,
    /// Altitude above home, m.
    pub relative_alt_m: f64,
    /// Acceptance radius, m.
    pub acceptance_radius_m: f64,
}

/// The whole mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// Home: the start point on the ground.
    pub home: LatLon,
    /// Home's altitude above mean sea level, m.
    pub home_alt_m: f64,
    /// The waypoints in order.
    pub waypoints: Vec<MissionWaypoint>,
    /// Polyline length over arrival time, m/s.
    pub cruise_speed_ms: f64,
    /// Planned arrival time, s.
    pub arrival_time_s: f64,
}

/// The mission of a report, or why there is none (`format` names the file format in errors).
pub fn mission(
    scenario: &Scenario,
    report: &Report,
    format: &str,
) -> Result<Mission, crate::Error> {
    let fail = |message: String| crate::Error::Export {
        format: format.to_string(),
        message,
    };
    let frame = LocalFrame::of(scenario.geo.as_ref(), format)?;
    let trajectory = match (&report.trajectory, &report.verification) {
        (Some(tr), Some(v)) if v.passed => tr,
        (Some(_), _) => {
            return Err(fail(format!(
                "the trajectory ({} status) did not pass the verifier: nothing is written for an autopilot",
                report.status.word()
            )));
        }
        (None, _) => {
            return Err(fail(format!(
                "no trajectory to fly (status: {})",
                report.status.word()
            )));
        }
    };
    let start = trajectory.states[0].position_km;
    let mut kept: Vec<(usize, [f64; 2])> = Vec::new();
    let mut last = start;
    for (t, state) in trajectory.states.iter().enumerate().skip(1) {
        let p = state.position_km;
        if 1000.0 * (p[0] - last[0]).hypot(p[1] - last[1]) >= MIN_SPACING_M {
            kept.push((t, p));
            last = p;
        }
    }
    if kept.is_empty() {
        return Err(fail(format!(
            "the trajectory never moves {MIN_SPACING_M} m from the start: nothing to fly"
        )));
    }
    let leg_m = |a: [f64; 2], b: [f64; 2]| 1000.0 * (b[0] - a[0]).hypot(b[1] - a[1]);
    let mut legs = Vec::with_capacity(kept.len());
    let mut previous = start;
    for &(_, p) in &kept {
        legs.push(leg_m(previous, p));
        previous = p;
    }
    let relative_alt_m = 1000.0 * scenario.vehicle.altitude_km;
    // With [terrain] the altitude follows the position (terrain following with "agl"), or
    // is the trajectory's own (altitude layers).
    let terrain = scenario.terrain.as_ref().and_then(|t| t.loaded.clone());
    let home_alt_m = frame.altitude_m(0.0);
    let waypoints = kept
        .iter()
        .enumerate()
        .map(|(k, &(t, p))| {
            let outgoing = legs.get(k + 1).copied().unwrap_or(f64::INFINITY);
            MissionWaypoint {
                step: t,
                time_s: t as f64 * trajectory.dt_s,
                position_km: p,
                at: frame.to_geodetic(p),
                relative_alt_m: match (&terrain, trajectory.alt_m.as_ref()) {
                    // With altitude layers, the step's own layer.
                    (Some(_), Some(alt)) => alt[t] - home_alt_m,
                    (Some(tr), None) => tr.vehicle_msl_m(p[0], p[1]) - home_alt_m,
                    (None, _) => relative_alt_m,
                },
                acceptance_radius_m: 0.5 * legs[k].min(outgoing),
            }
        })
        .collect();
    let arrival_time_s = trajectory.arrival_time_s();
    Ok(Mission {
        home: frame.to_geodetic(start),
        home_alt_m,
        waypoints,
        cruise_speed_ms: legs.iter().sum::<f64>() / arrival_time_s,
        arrival_time_s,
    })
}

/// The altitude above mean sea level of a mission point (start, waypoint, target), m: without
/// `[terrain]` the flight level `flight_alt_m`; with it, the trajectory's own altitude at
/// `step` where the report has one (the start at step 0, the target at the arrival step), and
/// otherwise the altitude the terrain's rule gives at the point (terrain following: the
/// clearance over the ground within reach; layers: the lowest layer; fixed: the level).
pub(crate) fn point_alt_m(
    scenario: &Scenario,
    rows: &[crate::output::json::TrajectoryRow],
    p_km: [f64; 2],
    step: Option<usize>,
    flight_alt_m: f64,
) -> f64 {
    let Some(terrain) = scenario.terrain.as_ref().and_then(|t| t.loaded.as_ref()) else {
        return flight_alt_m;
    };
    step.and_then(|t| rows.get(t))
        .and_then(|row| row.alt_m)
        .unwrap_or_else(|| terrain.vehicle_msl_m(p_km[0], p_km[1]))
}
