//! GeoJSON (RFC 7946) for GIS tools: one FeatureCollection with the scenario and the plan,
//! one feature per line.
//!
//! - Positions are [longitude, latitude] or [longitude, latitude, height], WGS-84 degrees
//!   rounded to 1e-9° (0.1 mm), heights in m above mean sea level rounded to 1 mm (see
//!   [`crate::geo`] for the height datum).
//! - Polygons (the region, every obstacle and every risk cell) have one closed,
//!   counter-clockwise outer ring, their sides cut into pieces of at most 0.5 km
//!   ([`crate::geo::LocalFrame::ring`]).
//! - Every feature has a `kind` property: `region`, `obstacle`, `risk_cell`, `radar`,
//!   `start`, `target`, `waypoint`, `trajectory` and `step`.
//! - The trajectory is a LineString at flight altitude, with per-point arrays `time_s`,
//!   `speed_kmh`, `heading_deg` (clockwise from north) and `cell` parallel to its
//!   coordinates, plus the run's status, verdict and figures. Each sample is also a `step`
//!   Point with the same values (GIS tools label and style points, not array elements).
//! - Risk cells carry the fitted plane D_L = a·x + b·y + c·vx + d·vy + e (x, y in km, vx, vy
//!   in km/s), the exact D at the cell centre at its worst heading, and the steps spent in
//!   the cell; radars carry σ, the elevation and their ground height.
//!
//! The scenario's features are written even without a trajectory (status `infeasible` and
//! the like), so a map still shows what was asked.

use serde_json::{Value, json};

use crate::geo::{LatLon, LocalFrame};
use crate::output::json::trajectory_rows;
use crate::output::qgc_plan::{deg, metres};
use crate::report::Report;
use crate::risk::{DetectionModel, RiskTable};
use crate::scenario::Scenario;

/// The format's name in messages.
pub const FORMAT: &str = "GeoJSON (.geojson)";

fn position(p: LatLon) -> Value {
    json!([deg(p.lon_deg), deg(p.lat_deg)])
}

fn position_3d(p: LatLon, alt_m: f64) -> Value {
    json!([deg(p.lon_deg), deg(p.lat_deg), metres(alt_m)])
}

fn feature(geometry: Value, properties: Value) -> Value {
    json!({"type": "Feature", "geometry": geometry, "properties": properties})
}

fn polygon(frame: &LocalFrame, x_km: [f64; 2], y_km: [f64; 2]) -> Value {
    let ring: Vec<Value> = frame.ring(x_km, y_km).into_iter().map(position).collect();
    json!({"type": "Polygon", "coordinates": [ring]})
}

fn point(frame: &LocalFrame, p_km: [f64; 2], alt_m: f64) -> Value {
    json!({"type": "Point", "coordinates": position_3d(frame.to_geodetic(p_km), alt_m)})
}

/// Heading clockwise from north, degrees in [0, 360), of a velocity (east, north).
fn heading_deg(vx: f64, vy: f64) -> f64 {
    vx.atan2(vy).to_degrees().rem_euclid(360.0)
}

/// The GeoJSON text of a scenario and its report (error: no `[geo]`).
pub fn to_geojson(scenario: &Scenario, report: &Report) -> Result<String, crate::Error> {
    let frame = LocalFrame::of(scenario.geo.as_ref(), FORMAT)?;
    let flight_alt_m = frame.altitude_m(scenario.vehicle.altitude_km);
    let mut features = Vec::new();

    let r = &scenario.region;
    let region_geometry = match r.polygon_ring() {
        Some(ring) => {
            let ring: Vec<Value> = frame
                .polygon_ring_with(&ring, crate::geo::RING_SEGMENT_KM)
                .into_iter()
                .map(position)
                .collect();
            json!({"type": "Polygon", "coordinates": [ring]})
        }
        None => polygon(&frame, r.x_km, r.y_km),
    };
    features.push(feature(
        region_geometry,
        json!({"kind": "region", "name": scenario.display_name(), "x_km": r.x_km, "y_km": r.y_km}),
    ));
    for (k, o) in scenario.obstacles.iter().enumerate() {
        features.push(feature(
            polygon(&frame, o.x_km, o.y_km),
            json!({"kind": "obstacle", "index": k, "x_km": o.x_km, "y_km": o.y_km}),
        ));
    }

    for (k, z) in scenario.polygons.iter().enumerate() {
        // RFC 7946 §3.1.6: the outer ring counter-clockwise, holes clockwise.
        let rings: Vec<Vec<Value>> = std::iter::once(z.ring())
            .chain(z.holes())
            .map(|r| {
                frame
                    .polygon_ring_with(&r, crate::geo::RING_SEGMENT_KM)
                    .into_iter()
                    .map(position)
                    .collect()
            })
            .collect();
        let mut properties =
            json!({"kind": "obstacle", "polygon_index": k, "polygon_km": z.polygon_km});
        if !z.holes_km.is_empty() {
            properties["holes_km"] = json!(z.holes_km);
        }
        if let Some(name) = &z.name {
            properties["name"] = json!(name);
        }
        features.push(feature(
            json!({"type": "Polygon", "coordinates": rings}),
            properties,
        ));
    }

    let rows = trajectory_rows(report);
    let detection = DetectionModel::from_scenario(scenario);
    let table = RiskTable::from_scenario(scenario, &detection);
    let nx = table.nx();
    for (i, cell) in table.cells.iter().enumerate() {
        let centre = [
            0.5 * (cell.x_km[0] + cell.x_km[1]),
            0.5 * (cell.y_km[0] + cell.y_km[1]),
        ];
        let steps: Vec<usize> = rows
            .iter()
            .filter(|row| row.cell == Some(i))
            .map(|row| row.t)
            .collect();
        let p = &cell.plane;
        features.push(feature(
            polygon(&frame, cell.x_km, cell.y_km),
            json!({
                "kind": "risk_cell",
                "index": i,
                "ix": i % nx,
                "iy": i / nx,
                "x_km": cell.x_km,
                "y_km": cell.y_km,
                "plane": {"a_per_km": p.a, "b_per_km": p.b, "c_per_kms": p.c, "d_per_kms": p.d, "e": p.e},
                "d_exact_centre_worst_heading": detection.worst_heading(centre[0], centre[1]),
                "steps": steps,
            }),
        ));
    }

    let terrain = scenario.terrain.as_ref().and_then(|t| t.loaded.clone());
    for (k, radar) in scenario.radars.iter().enumerate() {
        // With [terrain] the radar stands on the DEM.
        let ground_alt_m = terrain
            .as_ref()
            .map_or(frame.altitude_m(radar.elevation_km), |t| {
                t.antennas[k].ground_m
            });
        features.push(feature(
            point(&frame, radar.position_km, ground_alt_m),
            json!({
                "kind": "radar",
                "index": k,
                "position_km": radar.position_km,
                "sigma": radar.sigma,
                "elevation_km": radar.elevation_km,
                "ground_alt_m": metres(ground_alt_m),
                "height_below_vehicle_km": scenario.vehicle.altitude_km - radar.elevation_km,
            }),
        ));
    }

    let m = &scenario.mission;
    let at = |p: [f64; 2], step: Option<usize>| {
        super::mission::point_alt_m(scenario, &rows, p, step, flight_alt_m)
    };
    features.push(feature(
        point(&frame, m.start_km, at(m.start_km, Some(0))),
        json!({"kind": "start", "position_km": m.start_km, "velocity_kmh": m.start_velocity_kmh}),
    ));
    for (k, w) in m.waypoints.iter().enumerate() {
        features.push(feature(
            point(&frame, w.position_km, at(w.position_km, None)),
            json!({"kind": "waypoint", "order": k, "position_km": w.position_km, "tolerance_km": w.tolerance_km}),
        ));
    }
    features.push(feature(
        point(&frame, m.target_km, at(m.target_km, report.arrival_step())),
        json!({"kind": "target", "position_km": m.target_km, "tolerance_km": m.target_tolerance_km}),
    ));

    let one_level = scenario
        .terrain
        .as_ref()
        .and_then(|t| t.loaded.as_ref())
        .is_none_or(|t| matches!(t.flight, crate::terrain::Flight::Fixed { .. }));
    if !rows.is_empty() {
        let coordinates: Vec<Value> = rows
            .iter()
            .map(|row| {
                let alt = row.alt_m.unwrap_or(flight_alt_m);
                position_3d(frame.to_geodetic([row.x_km, row.y_km]), alt)
            })
            .collect();
        let speed: Vec<f64> = rows
            .iter()
            .map(|row| row.vx_kmh.hypot(row.vy_kmh))
            .collect();
        let heading: Vec<f64> = rows
            .iter()
            .map(|row| heading_deg(row.vx_kmh, row.vy_kmh))
            .collect();
        let exposure = report.exposure.as_ref();
        features.push(feature(
            json!({"type": "LineString", "coordinates": coordinates}),
            json!({
                "kind": "trajectory",
                "scenario": scenario.display_name(),
                "status": report.status,
                "verified": report.has_verified_trajectory(),
                "arrival_step": report.arrival_step(),
                "arrival_time_s": report.arrival_time_s(),
                "objective": report.objective,
                "exposure_linear": exposure.map(|e| e.exposure_linear),
                "exposure_true": exposure.map(|e| e.exposure_true),
                // One flight level only where there is one (no terrain, or a fixed level).
                "altitude_m": one_level.then(|| metres(flight_alt_m)),
                "t": rows.iter().map(|row| row.t).collect::<Vec<_>>(),
                "time_s": rows.iter().map(|row| row.time_s).collect::<Vec<_>>(),
                "speed_kmh": speed,
                "heading_deg": heading,
                "cell": rows.iter().map(|row| row.cell).collect::<Vec<_>>(),
            }),
        ));
        for (k, row) in rows.iter().enumerate() {
            features.push(feature(
                json!({"type": "Point", "coordinates": coordinates[k]}),
                json!({
                    "kind": "step",
                    "t": row.t,
                    "time_s": row.time_s,
                    "x_km": row.x_km,
                    "y_km": row.y_km,
                    "speed_kmh": speed[k],
                    "heading_deg": heading[k],
                    "cell": row.cell,
                }),
            ));
        }
    }

    // One feature per line: compact, yet readable and diffable.
    let lines: Vec<String> = features
        .iter()
        .map(|f| serde_json::to_string(f).expect("GeoJSON serialises"))
        .collect();
    Ok(format!(
        "{{\"type\": \"FeatureCollection\", \"features\": [\n{}\n]}}\n",
        lines.join(",\n")
    ))
}
