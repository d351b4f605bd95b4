//! The exports (`--export`): every file is parsed back and its values checked against the
//! plan — GeoJSON and `.plan` with serde_json, KML with roxmltree, `.waypoints` split on tabs,
//! CSV by hand — plus the `[geo]` checks and the command line.
//!
//! The fixture is `scenarios/paper-fig6-geo.toml` at μ2 = 0 (about 0.05 s to solve), solved
//! once for the whole file. Tolerances: positions read back within 1 mm (files round
//! latitude and longitude to 1e-9°, 0.1 mm), heights within 1 mm.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::common::{names_in, scratch, uavmilp};
use geographiclib_rs::{Geodesic, InverseGeodesic};
use serde_json::Value;
use uavmilp::geo::LocalFrame;
use uavmilp::output::export::Format;
use uavmilp::output::{csv, geojson, kml, qgc_plan, wpl};
use uavmilp::{PlanOptions, Report, Scenario, plan};

const GEO_SCENARIO: &str = "scenarios/paper-fig6-geo.toml";
/// Read-back tolerance on positions, km (1 mm).
const POSITION_TOL_KM: f64 = 1e-6;
/// Read-back tolerance on heights, m.
const HEIGHT_TOL_M: f64 = 1e-3;

fn scenario() -> Scenario {
    let mut s =
        Scenario::from_file(Path::new(GEO_SCENARIO)).expect("the shipped scenario is valid");
    s.objective.mu_risk = 0.0;
    // XML and JSON special characters in the name, to test the escaping.
    s.name = Some("fig6 <geo> & \"co\"".into());
    s
}

fn solved() -> &'static (Scenario, Report) {
    static SOLVED: OnceLock<(Scenario, Report)> = OnceLock::new();
    SOLVED.get_or_init(|| {
        let s = scenario();
        let report = plan(&s, &PlanOptions::default()).expect("solves");
        assert!(report.has_verified_trajectory(), "{:?}", report.status);
        (s, report)
    })
}

fn frame(s: &Scenario) -> LocalFrame {
    LocalFrame::new(s.geo.as_ref().expect("[geo]"))
}

fn states_km(report: &Report) -> Vec<[f64; 2]> {
    let tr = report.trajectory.as_ref().expect("trajectory");
    tr.states.iter().map(|st| st.position_km).collect()
}

fn close_km(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= POSITION_TOL_KM
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Twice the signed area of a ring of [x, y] (positive: counter-clockwise).
fn signed_area2(ring: &[[f64; 2]]) -> f64 {
    ring.windows(2)
        .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
        .sum()
}

/// A GeoJSON ring as [lon, lat] pairs, checked closed with at least four positions.
fn closed_ring(coords: &Value) -> Vec<[f64; 2]> {
    let ring: Vec<[f64; 2]> = coords
        .as_array()
        .expect("ring array")
        .iter()
        .map(|p| [num(&p[0]), num(&p[1])])
        .collect();
    assert!(ring.len() >= 4, "a linear ring has at least four positions");
    assert_eq!(ring.first(), ring.last(), "ring not closed");
    ring
}

// ---------------------------------------------------------------- geodesy

#[test]
fn local_frame_agrees_with_independent_geodesics() {
    // Distances and azimuths from the origin by Karney's geodesics (geographiclib-rs) against
    // the tangent plane's: the accuracy stated in `uavmilp::geo`.
    let geod = Geodesic::wgs84();
    let s = scenario();
    let f = frame(&s);
    let g = s.geo.unwrap();
    // Plane distance − geodesic distance ≈ d³/(3R²): 8 µm, 1.4 cm, 8.2 m.
    for (d_km, min_shortfall_m, max_shortfall_m) in
        [(1.0, 5e-6, 1.2e-5), (12.0, 0.012, 0.016), (100.0, 8.0, 8.4)]
    {
        for k in 0..12 {
            let th = f64::from(k) * std::f64::consts::PI / 6.0 + 0.1;
            let p = [d_km * th.sin(), d_km * th.cos()]; // azimuth th clockwise from north
            let q = f.to_geodetic(p);
            let (s12, azi1, _azi2, _a12): (f64, f64, f64, f64) =
                geod.inverse(g.origin_lat_deg, g.origin_lon_deg, q.lat_deg, q.lon_deg);
            let shortfall = 1000.0 * d_km - s12;
            assert!(
                (min_shortfall_m..=max_shortfall_m).contains(&shortfall),
                "d = {d_km} km, azimuth {th}: plane − geodesic = {shortfall} m"
            );
            let dazi = (azi1.to_radians() - th + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(
                dazi.abs() < 1e-6,
                "d = {d_km} km: azimuth off by {dazi} rad"
            );
        }
    }
}

#[test]
fn local_frame_round_trips_at_km_and_100_km_scales() {
    let s = scenario();
    let f = frame(&s);
    for d in [0.5, 1.0, 5.0, 12.0, 50.0, 100.0] {
        for k in 0..16 {
            let th = f64::from(k) * std::f64::consts::PI / 8.0;
            let p = [d * th.cos(), d * th.sin()];
            let q = f.to_geodetic(p);
            let back = f.to_local_km(q.lat_deg, q.lon_deg);
            assert!(
                (back[0] - p[0]).hypot(back[1] - p[1]) < 1e-9,
                "{p:?} → {q:?} → {back:?}"
            );
        }
    }
}

// ---------------------------------------------------------------- GeoJSON

fn geojson() -> Value {
    let (s, r) = solved();
    serde_json::from_str(&geojson::to_geojson(s, r).unwrap()).expect("GeoJSON is JSON")
}

fn features<'a>(doc: &'a Value, kind: &str) -> Vec<&'a Value> {
    doc["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["properties"]["kind"] == kind)
        .collect()
}

#[test]
fn geojson_trajectory_round_trips_with_time_and_speed() {
    let (s, r) = solved();
    let doc = geojson();
    assert_eq!(doc["type"], "FeatureCollection");
    let traj = features(&doc, "trajectory");
    assert_eq!(traj.len(), 1);
    let t = traj[0];
    assert_eq!(t["type"], "Feature");
    assert_eq!(t["geometry"]["type"], "LineString");
    let coords = t["geometry"]["coordinates"].as_array().unwrap();
    let states = states_km(r);
    assert_eq!(coords.len(), states.len());
    let f = frame(s);
    let alt = f.altitude_m(s.vehicle.altitude_km);
    assert!((alt - 10_488.0).abs() < 1e-9);
    let tr = r.trajectory.as_ref().unwrap();
    let times = t["properties"]["time_s"].as_array().unwrap();
    let speeds = t["properties"]["speed_kmh"].as_array().unwrap();
    assert_eq!(times.len(), coords.len());
    assert_eq!(speeds.len(), coords.len());
    for (k, c) in coords.iter().enumerate() {
        let c = c.as_array().unwrap();
        assert_eq!(c.len(), 3, "[lon, lat, alt]");
        let (lon, lat, h) = (num(&c[0]), num(&c[1]), num(&c[2]));
        // [lon, lat] order: the region is at 47.4° N, 8.5° E.
        assert!(
            (8.0..9.0).contains(&lon) && (47.0..48.0).contains(&lat),
            "{c:?}"
        );
        let back = f.to_local_km(lat, lon);
        assert!(
            close_km(back, states[k]),
            "step {k}: {back:?} vs {:?}",
            states[k]
        );
        assert!((h - alt).abs() <= HEIGHT_TOL_M);
        assert!((num(&times[k]) - k as f64 * tr.dt_s).abs() < 1e-9);
        let v = tr.states[k].velocity_kms;
        assert!((num(&speeds[k]) - 3600.0 * v[0].hypot(v[1])).abs() < 1e-9);
    }
    assert_eq!(t["properties"]["verified"], true);
    assert_eq!(t["properties"]["status"], "optimal");
    assert_eq!(features(&doc, "step").len(), states.len());
}

#[test]
fn geojson_polygons_are_closed_counter_clockwise_and_in_place() {
    let (s, _) = solved();
    let doc = geojson();
    let f = frame(s);
    let mut polygons = 0;
    for feature in doc["features"].as_array().unwrap() {
        if feature["geometry"]["type"] != "Polygon" {
            continue;
        }
        polygons += 1;
        let rings = feature["geometry"]["coordinates"].as_array().unwrap();
        assert_eq!(rings.len(), 1, "one outer ring, no holes");
        let ring = closed_ring(&rings[0]);
        assert!(
            signed_area2(&ring) > 0.0,
            "outer ring must be counter-clockwise"
        );
        // Every vertex lies on the rectangle's boundary in the local frame.
        let x = &feature["properties"]["x_km"];
        let y = &feature["properties"]["y_km"];
        let (x, y) = ([num(&x[0]), num(&x[1])], [num(&y[0]), num(&y[1])]);
        for p in &ring {
            let q = f.to_local_km(p[1], p[0]);
            let on_x =
                (q[0] - x[0]).abs() < POSITION_TOL_KM || (q[0] - x[1]).abs() < POSITION_TOL_KM;
            let on_y =
                (q[1] - y[0]).abs() < POSITION_TOL_KM || (q[1] - y[1]).abs() < POSITION_TOL_KM;
            assert!(on_x || on_y, "{q:?} off the boundary of {x:?} × {y:?}");
            assert!(q[0] > x[0] - POSITION_TOL_KM && q[0] < x[1] + POSITION_TOL_KM);
            assert!(q[1] > y[0] - POSITION_TOL_KM && q[1] < y[1] + POSITION_TOL_KM);
        }
    }
    assert_eq!(features(&doc, "obstacle").len(), s.obstacles.len());
    assert_eq!(features(&doc, "risk_cell").len(), 64);
    assert_eq!(features(&doc, "region").len(), 1);
    assert_eq!(polygons, 1 + s.obstacles.len() + 64);
}

#[test]
fn geojson_radars_are_points_with_their_parameters() {
    let (s, _) = solved();
    let doc = geojson();
    let radars = features(&doc, "radar");
    assert_eq!(radars.len(), s.radars.len());
    let f = frame(s);
    for (k, radar) in radars.iter().enumerate() {
        assert_eq!(radar["geometry"]["type"], "Point");
        let c = &radar["geometry"]["coordinates"];
        let back = f.to_local_km(num(&c[1]), num(&c[0]));
        assert!(close_km(back, s.radars[k].position_km));
        assert!((num(&c[2]) - 488.0).abs() <= HEIGHT_TOL_M, "ground level");
        assert!((num(&radar["properties"]["sigma"]) - s.radars[k].sigma).abs() < 1e-12);
        assert!(num(&radar["properties"]["elevation_km"]).abs() < 1e-12);
    }
    // The cell of every step is the cell the report names.
    let cells = features(&doc, "risk_cell");
    let (_, r) = solved();
    for (t, cell) in r.cells.iter().enumerate() {
        if let Some(i) = cell {
            let steps = cells[*i]["properties"]["steps"].as_array().unwrap();
            assert!(steps.iter().any(|v| v.as_u64() == Some(t as u64)));
        }
    }
}

// ---------------------------------------------------------------- KML

#[test]
fn kml_parses_with_absolute_altitude_styles_and_placemarks() {
    let (s, r) = solved();
    let text = kml::to_kml(s, r).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "kml");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.opengis.net/kml/2.2")
    );
    let document = root.first_element_child().unwrap();
    assert_eq!(document.tag_name().name(), "Document");
    let name = document
        .children()
        .find(|n| n.has_tag_name("name"))
        .unwrap();
    assert_eq!(
        name.text(),
        Some("fig6 <geo> & \"co\""),
        "escaped and read back"
    );
    let styles: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Style"))
        .filter_map(|n| n.attribute("id"))
        .collect();
    for id in [
        "trajectory",
        "obstacle",
        "radar",
        "region",
        "mission",
        "step",
    ] {
        assert!(styles.contains(&id), "style {id}");
    }
    for url in doc.descendants().filter(|n| n.has_tag_name("styleUrl")) {
        let id = url.text().unwrap().trim_start_matches('#');
        assert!(styles.contains(&id), "styleUrl #{id} has no Style");
    }
    let parse = |text: &str| -> Vec<[f64; 3]> {
        text.split_whitespace()
            .map(|t| {
                let v: Vec<f64> = t.split(',').map(|x| x.parse().unwrap()).collect();
                assert_eq!(v.len(), 3, "lon,lat,alt");
                [v[0], v[1], v[2]]
            })
            .collect()
    };
    let f = frame(s);
    let line = doc
        .descendants()
        .find(|n| n.has_tag_name("LineString"))
        .unwrap();
    let mode = line
        .children()
        .find(|n| n.has_tag_name("altitudeMode"))
        .unwrap();
    assert_eq!(mode.text(), Some("absolute"));
    let coords = parse(
        line.children()
            .find(|n| n.has_tag_name("coordinates"))
            .unwrap()
            .text()
            .unwrap(),
    );
    let states = states_km(r);
    assert_eq!(coords.len(), states.len());
    for (c, st) in coords.iter().zip(&states) {
        assert!(close_km(f.to_local_km(c[1], c[0]), *st));
        assert!((c[2] - 10_488.0).abs() <= HEIGHT_TOL_M);
    }
    let polygons: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Polygon"))
        .collect();
    assert_eq!(
        polygons.len(),
        s.obstacles.len() + 1,
        "obstacles and the region"
    );
    for p in &polygons {
        let mode = p
            .children()
            .find(|n| n.has_tag_name("altitudeMode"))
            .unwrap();
        assert_eq!(mode.text(), Some("absolute"));
        let c = p
            .descendants()
            .find(|n| n.has_tag_name("coordinates"))
            .unwrap();
        let ring: Vec<[f64; 2]> = parse(c.text().unwrap())
            .iter()
            .map(|c| [c[0], c[1]])
            .collect();
        assert_eq!(ring.first(), ring.last(), "closed");
        assert!(signed_area2(&ring) > 0.0, "counter-clockwise");
    }
    let folder = |name: &str| {
        doc.descendants()
            .find(|n| {
                n.has_tag_name("Folder")
                    && n.children()
                        .any(|c| c.has_tag_name("name") && c.text() == Some(name))
            })
            .unwrap_or_else(|| panic!("folder {name}"))
    };
    let radars: Vec<_> = folder("Radars")
        .children()
        .filter(|n| n.has_tag_name("Placemark"))
        .collect();
    assert_eq!(radars.len(), s.radars.len());
    let sigma = radars[0]
        .descendants()
        .find(|n| n.has_tag_name("Data") && n.attribute("name") == Some("sigma"))
        .unwrap();
    assert_eq!(
        sigma
            .descendants()
            .find(|n| n.has_tag_name("value"))
            .unwrap()
            .text(),
        Some("1")
    );
    let steps = folder("Trajectory")
        .children()
        .filter(|n| n.has_tag_name("Placemark"))
        .count();
    assert_eq!(steps, 1 + states.len());
}

// ---------------------------------------------------------------- QGroundControl plan

/// QGroundControl 4.x's loader rules for a plan file (PlanMasterController::loadFromFile and
/// the controllers it calls): required keys, their JSON types, versions, 7 params per item.
fn qgc_loader_accepts(plan: &Value) -> Result<(), String> {
    fn key<'a>(
        obj: &'a Value,
        k: &str,
        what: &str,
        ok: fn(&Value) -> bool,
    ) -> Result<&'a Value, String> {
        let v = obj.get(k).ok_or(format!("missing key {k}"))?;
        if ok(v) {
            Ok(v)
        } else {
            Err(format!("{k}: expected {what}, found {v}"))
        }
    }
    let number = |v: &Value| v.is_number();
    let number_or_null = |v: &Value| v.is_number() || v.is_null();
    let coordinate = |v: &Value, n: usize| -> Result<(), String> {
        let a = v.as_array().ok_or("coordinate not an array")?;
        if a.len() != n || !a.iter().all(Value::is_number) {
            return Err(format!("coordinate {v}: expected {n} numbers"));
        }
        let (lat, lon) = (num(&a[0]), num(&a[1]));
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return Err(format!("coordinate {v} invalid"));
        }
        Ok(())
    };
    key(plan, "groundStation", "a string", Value::is_string)?;
    key(plan, "fileType", "a string", Value::is_string)?;
    if plan["fileType"] != "Plan" {
        return Err("fileType must be Plan".into());
    }
    key(plan, "version", "a number", number)?;
    if plan["version"] != 1 {
        return Err("version must be 1".into());
    }
    let mission = key(plan, "mission", "an object", Value::is_object)?;
    let fence = key(plan, "geoFence", "an object", Value::is_object)?;
    let rally = key(plan, "rallyPoints", "an object", Value::is_object)?;

    coordinate(
        key(mission, "plannedHomePosition", "an array", Value::is_array)?,
        3,
    )?;
    let items = key(mission, "items", "an array", Value::is_array)?;
    key(mission, "firmwareType", "a number", number)?;
    for optional in [
        "vehicleType",
        "cruiseSpeed",
        "hoverSpeed",
        "globalPlanAltitudeMode",
    ] {
        if mission.get(optional).is_some() {
            key(mission, optional, "a number", number)?;
        }
    }
    for item in items.as_array().unwrap() {
        key(item, "type", "a string", Value::is_string)?;
        if item["type"] != "SimpleItem" {
            return Err(format!("unsupported item type {}", item["type"]));
        }
        key(item, "frame", "a number", number)?;
        key(item, "command", "a number", number)?;
        let params = key(item, "params", "an array", Value::is_array)?
            .as_array()
            .unwrap();
        if params.len() != 7 {
            return Err("params key must contain 7 values".into());
        }
        if !params.iter().all(number_or_null) {
            return Err("params must be numbers or null".into());
        }
        key(item, "autoContinue", "a bool", Value::is_boolean)?;
        if item.get("doJumpId").is_some() {
            key(item, "doJumpId", "a number", number)?;
        }
        let alt_keys = ["AltitudeMode", "Altitude", "AMSLAltAboveTerrain"];
        if alt_keys.iter().any(|k| item.get(*k).is_some()) {
            for k in alt_keys {
                key(item, k, "a number or null", number_or_null)?;
            }
        }
    }

    key(fence, "version", "a number", number)?;
    if fence["version"] != 2 {
        return Err("GeoFence supports version 2".into());
    }
    key(fence, "circles", "an array", Value::is_array)?;
    for polygon in key(fence, "polygons", "an array", Value::is_array)?
        .as_array()
        .unwrap()
    {
        key(polygon, "version", "a number", number)?;
        if polygon["version"] != 1 {
            return Err("GeoFence Polygon only supports version 1".into());
        }
        key(polygon, "inclusion", "a bool", Value::is_boolean)?;
        for p in key(polygon, "polygon", "an array", Value::is_array)?
            .as_array()
            .unwrap()
        {
            coordinate(p, 2)?;
        }
    }

    key(rally, "version", "a number", number)?;
    if rally["version"] != 2 {
        return Err("Rally Points supports version 2".into());
    }
    for p in key(rally, "points", "an array", Value::is_array)?
        .as_array()
        .unwrap()
    {
        coordinate(p, 3)?;
    }
    Ok(())
}

fn qgc_plan() -> Value {
    let (s, r) = solved();
    serde_json::from_str(&qgc_plan::to_qgc_plan(s, r).unwrap()).expect("a plan is JSON")
}

#[test]
fn qgc_plan_passes_the_loader_rules() {
    assert_eq!(qgc_loader_accepts(&qgc_plan()), Ok(()));
}

#[test]
fn qgc_loader_rules_catch_broken_plans() {
    type Breaks = fn(&mut Value);
    let broken: [(&str, Breaks); 6] = [
        ("no rally points", |p| {
            p.as_object_mut().unwrap().remove("rallyPoints");
        }),
        ("six params", |p| {
            p["mission"]["items"][0]["params"]
                .as_array_mut()
                .unwrap()
                .pop();
        }),
        ("string frame", |p| {
            p["mission"]["items"][0]["frame"] = "3".into()
        }),
        ("fence version 1", |p| p["geoFence"]["version"] = 1.into()),
        ("home without altitude", |p| {
            p["mission"]["plannedHomePosition"]
                .as_array_mut()
                .unwrap()
                .pop();
        }),
        ("partial altitude keys", |p| {
            p["mission"]["items"][0]
                .as_object_mut()
                .unwrap()
                .remove("AltitudeMode");
            p["mission"]["items"][0]["Altitude"] = "high".into();
        }),
    ];
    for (what, breaks) in broken {
        let mut p = qgc_plan();
        breaks(&mut p);
        assert!(qgc_loader_accepts(&p).is_err(), "{what} should be rejected");
    }
}

#[test]
fn qgc_plan_flies_the_trajectory() {
    let (s, r) = solved();
    let p = qgc_plan();
    let f = frame(s);
    let states = states_km(r);
    let m = &p["mission"];
    assert_eq!(m["version"], 2);
    assert_eq!(m["firmwareType"], 12);
    assert_eq!(m["vehicleType"], 1);
    assert_eq!(m["globalPlanAltitudeMode"], 1);
    let home = &m["plannedHomePosition"];
    assert!(close_km(
        f.to_local_km(num(&home[0]), num(&home[1])),
        states[0]
    ));
    assert!((num(&home[2]) - 488.0).abs() <= HEIGHT_TOL_M);
    let items = m["items"].as_array().unwrap();
    // One waypoint per step after the start (no step of this plan is under 1 m).
    assert_eq!(items.len(), states.len() - 1);
    let mut legs = Vec::new();
    for (k, item) in items.iter().enumerate() {
        assert_eq!(item["command"], 16, "MAV_CMD_NAV_WAYPOINT");
        assert_eq!(item["frame"], 3, "MAV_FRAME_GLOBAL_RELATIVE_ALT");
        assert_eq!(item["autoContinue"], true);
        assert_eq!(item["doJumpId"], k + 1);
        assert_eq!(item["AltitudeMode"], 1);
        assert!(item["AMSLAltAboveTerrain"].is_null());
        let params = item["params"].as_array().unwrap();
        let at = f.to_local_km(num(&params[4]), num(&params[5]));
        assert!(
            close_km(at, states[k + 1]),
            "item {k}: {at:?} vs {:?}",
            states[k + 1]
        );
        assert!(
            (num(&params[6]) - 10_000.0).abs() <= HEIGHT_TOL_M,
            "10 km above home"
        );
        assert!((num(&item["Altitude"]) - 10_000.0).abs() <= HEIGHT_TOL_M);
        let leg = 1000.0 * (states[k + 1][0] - states[k][0]).hypot(states[k + 1][1] - states[k][1]);
        legs.push(leg);
        let _ = params[1].as_f64().expect("acceptance radius");
    }
    // Acceptance radius: half the shorter neighbouring leg, so circles never overlap.
    for (k, item) in items.iter().enumerate() {
        let radius = num(&item["params"][1]);
        let expected = 0.5 * legs[k].min(legs.get(k + 1).copied().unwrap_or(f64::INFINITY));
        assert!(
            (radius - expected).abs() <= 1e-3,
            "item {k}: {radius} vs {expected}"
        );
        if k + 1 < items.len() {
            let next = num(&items[k + 1]["params"][1]);
            assert!(
                radius + next <= legs[k + 1] + 2e-3,
                "circles {k} and {} overlap",
                k + 1
            );
        }
    }
    // Cruise speed: the ground station's time estimate equals the planned arrival.
    let arrival = r.arrival_time_s().unwrap();
    let length: f64 = legs.iter().sum();
    assert!((num(&m["cruiseSpeed"]) * arrival - length).abs() < 1e-3 * arrival);
    // Obstacles are exclusion fences that hold the obstacle's corners.
    let polygons = p["geoFence"]["polygons"].as_array().unwrap();
    assert_eq!(polygons.len(), s.obstacles.len());
    for (poly, o) in polygons.iter().zip(&s.obstacles) {
        assert_eq!(poly["inclusion"], false);
        let pts: Vec<[f64; 2]> = poly["polygon"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| f.to_local_km(num(&q[0]), num(&q[1])))
            .collect();
        for corner in [
            [o.x_km[0], o.y_km[0]],
            [o.x_km[1], o.y_km[0]],
            [o.x_km[1], o.y_km[1]],
            [o.x_km[0], o.y_km[1]],
        ] {
            assert!(
                pts.iter().any(|q| close_km(*q, corner)),
                "corner {corner:?}"
            );
        }
        // [lat, lon] order, counter-clockwise in (lon, lat).
        let lonlat: Vec<[f64; 2]> = poly["polygon"]
            .as_array()
            .unwrap()
            .iter()
            .chain(std::iter::once(&poly["polygon"][0]))
            .map(|q| [num(&q[1]), num(&q[0])])
            .collect();
        assert!(signed_area2(&lonlat) > 0.0);
    }
    assert_eq!(p["rallyPoints"]["points"].as_array().unwrap().len(), 0);
    assert_eq!(p["geoFence"]["circles"].as_array().unwrap().len(), 0);
}

// ---------------------------------------------------------------- QGC WPL 110

#[test]
fn waypoints_file_has_home_line_and_twelve_columns() {
    let (s, r) = solved();
    let text = wpl::to_wpl(s, r).unwrap();
    assert!(text.ends_with('\n'));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("QGC WPL 110"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    let states = states_km(r);
    assert_eq!(
        rows.len(),
        states.len(),
        "home plus one line per step after the start"
    );
    let f = frame(s);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 12, "line {k}: {row:?}");
        let v: Vec<f64> = row
            .iter()
            .map(|x| x.parse().expect("numeric field"))
            .collect();
        assert!((v[0] - k as f64).abs() < 1e-12, "index");
        assert!((v[3] - 16.0).abs() < 1e-12, "MAV_CMD_NAV_WAYPOINT");
        assert!((v[11] - 1.0).abs() < 1e-12, "autocontinue");
        assert!(close_km(f.to_local_km(v[8], v[9]), states[k]), "line {k}");
        if k == 0 {
            assert_eq!(
                (row[1], row[2]),
                ("1", "0"),
                "home: current, MAV_FRAME_GLOBAL"
            );
            assert!((v[10] - 488.0).abs() <= HEIGHT_TOL_M, "home altitude AMSL");
        } else {
            assert_eq!(
                (row[1], row[2]),
                ("0", "3"),
                "MAV_FRAME_GLOBAL_RELATIVE_ALT"
            );
            assert!((v[10] - 10_000.0).abs() <= HEIGHT_TOL_M);
            assert!(v[5] > 0.0, "acceptance radius");
        }
    }
}

// ---------------------------------------------------------------- CSV

#[test]
fn csv_has_lat_lon_columns_with_geo_and_the_plain_columns_without() {
    let (s, r) = solved();
    let text = csv::to_csv_for(s, r);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 13);
    assert_eq!(header[..10].join(","), csv::HEADER);
    assert_eq!(&header[10..], ["lat_deg", "lon_deg", "alt_m"]);
    let f = frame(s);
    let states = states_km(r);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), states.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 13);
        let x: f64 = row[2].parse().unwrap();
        let y: f64 = row[3].parse().unwrap();
        assert!(close_km([x, y], states[k]));
        let lat: f64 = row[10].parse().unwrap();
        let lon: f64 = row[11].parse().unwrap();
        assert!(close_km(f.to_local_km(lat, lon), states[k]));
        assert!((row[12].parse::<f64>().unwrap() - 10_488.0).abs() <= HEIGHT_TOL_M);
    }
    let mut plain = s.clone();
    plain.geo = None;
    assert_eq!(csv::to_csv_for(&plain, r), csv::to_csv(r));
}

// ---------------------------------------------------------------- refusals

#[test]
fn exports_without_geo_name_the_missing_table() {
    let (s, r) = solved();
    let mut plain = s.clone();
    plain.geo = None;
    for format in Format::ALL {
        let result = format.render(&plain, r);
        if format.needs_geo() {
            let msg = result.unwrap_err().to_string();
            assert!(msg.contains(format.name()), "{msg}");
            assert!(msg.contains("no [geo] table"), "{msg}");
            assert!(msg.contains("origin_lat_deg"), "{msg}");
        } else {
            assert!(result.is_ok());
        }
    }
}

#[test]
fn autopilot_formats_refuse_a_plan_without_a_verified_trajectory() {
    let (s, r) = solved();
    let mut rejected = r.clone();
    rejected.verification.as_mut().unwrap().passed = false;
    let mut infeasible_scenario = s.clone();
    infeasible_scenario.time.horizon_steps = 3;
    let infeasible = plan(&infeasible_scenario, &PlanOptions::default()).unwrap();
    assert!(infeasible.trajectory.is_none());
    let autopilot: Vec<Format> = Format::ALL
        .into_iter()
        .filter(|f| f.needs_verified_trajectory())
        .collect();
    assert_eq!(autopilot, [Format::QgcPlan, Format::Waypoints]);
    for format in autopilot {
        let msg = format.render(s, &rejected).unwrap_err().to_string();
        assert!(msg.contains("did not pass the verifier"), "{msg}");
        let msg = format
            .render(&infeasible_scenario, &infeasible)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("no trajectory to fly (status: infeasible)"),
            "{msg}"
        );
    }
    // The map formats still show the scenario, without a trajectory.
    let doc: Value =
        serde_json::from_str(&geojson::to_geojson(&infeasible_scenario, &infeasible).unwrap())
            .unwrap();
    assert!(features(&doc, "trajectory").is_empty());
    assert_eq!(features(&doc, "obstacle").len(), 1);
    let kml_text = kml::to_kml(&infeasible_scenario, &infeasible).unwrap();
    roxmltree::Document::parse(&kml_text).unwrap();
    assert!(kml_text.contains("no trajectory"));
}

// ---------------------------------------------------------------- [geo] validation

fn geo_error(replace: &str, with: &str) -> (String, String) {
    let text = std::fs::read_to_string(GEO_SCENARIO).unwrap();
    assert!(text.contains(replace), "{replace}");
    let err = Scenario::from_toml_str(&text.replacen(replace, with, 1), "g.toml").unwrap_err();
    (err.field().unwrap_or("").to_string(), err.to_string())
}

#[test]
fn bad_geo_values_are_rejected_with_field_value_and_expectation() {
    let cases = [
        (
            "origin_lat_deg = 47.397742",
            "origin_lat_deg = 90.5",
            "geo.origin_lat_deg",
            "g.toml: geo.origin_lat_deg = 90.5: expected a latitude in [-90, 90] degrees north",
        ),
        (
            "origin_lat_deg = 47.397742",
            "origin_lat_deg = nan",
            "geo.origin_lat_deg",
            "g.toml: geo.origin_lat_deg = NaN: expected a finite latitude in degrees",
        ),
        (
            "origin_lon_deg = 8.545594",
            "origin_lon_deg = -180.5",
            "geo.origin_lon_deg",
            "g.toml: geo.origin_lon_deg = -180.5: expected a longitude in [-180, 180] degrees east",
        ),
        (
            "origin_lon_deg = 8.545594",
            "origin_lon_deg = inf",
            "geo.origin_lon_deg",
            "g.toml: geo.origin_lon_deg = inf: expected a finite longitude in degrees",
        ),
        (
            "origin_alt_m = 488.0",
            "origin_alt_m = -inf",
            "geo.origin_alt_m",
            "g.toml: geo.origin_alt_m = -inf: expected a finite altitude in m above mean sea level",
        ),
        (
            "origin_alt_m = 488.0",
            "origin_alt_m = 2e5",
            "geo.origin_alt_m",
            "g.toml: geo.origin_alt_m = 200000.0: expected an altitude within ±1e5 m",
        ),
    ];
    for (replace, with, field, message) in cases {
        let (f, msg) = geo_error(replace, with);
        assert_eq!(f, field, "{with}");
        assert_eq!(msg, message);
    }
}

#[test]
fn geo_needs_every_field_and_no_other() {
    let (_, msg) = geo_error("origin_alt_m = 488.0", "");
    assert!(msg.contains("missing field `origin_alt_m`"), "{msg}");
    let (_, msg) = geo_error(
        "origin_alt_m = 488.0",
        "origin_alt_m = 488.0\norigin_alt_ft = 1601.0",
    );
    assert!(msg.contains("unknown field `origin_alt_ft`"), "{msg}");
    assert!(msg.contains("did you mean `origin_alt_m`"), "{msg}");
}

#[test]
fn geo_regions_far_from_the_origin_across_a_pole_or_the_antimeridian_are_rejected() {
    let (field, msg) = geo_error("x_km = [-6.0, 6.0]", "x_km = [-6.0, 250.0]");
    assert_eq!(field, "region");
    assert!(msg.contains("within 100 km of the [geo] origin"), "{msg}");
    assert!(msg.contains("250.1 km away"), "{msg}");

    let (field, msg) = geo_error("position_km = [0.0, 0.0]", "position_km = [0.0, 300.0]");
    assert_eq!(field, "radars[0].position_km");
    assert!(msg.contains("300.0 km away"), "{msg}");

    // 5 km from the North Pole: the pole lies inside the 12 km square.
    let (field, msg) = geo_error("origin_lat_deg = 47.397742", "origin_lat_deg = 89.955");
    assert_eq!(field, "geo.origin_lat_deg");
    assert!(msg.contains("does not contain a pole"), "{msg}");

    // 3 km west of the antimeridian: the east side crosses it.
    let (field, msg) = geo_error("origin_lon_deg = 8.545594", "origin_lon_deg = 179.96");
    assert_eq!(field, "geo.origin_lon_deg");
    assert!(msg.contains("does not cross the antimeridian"), "{msg}");

    // Close to either but clear of it: accepted.
    let text = std::fs::read_to_string(GEO_SCENARIO).unwrap();
    for (replace, with) in [
        ("origin_lat_deg = 47.397742", "origin_lat_deg = 89.8"),
        ("origin_lon_deg = 8.545594", "origin_lon_deg = 179.9"),
        ("origin_lon_deg = 8.545594", "origin_lon_deg = -179.9"),
    ] {
        Scenario::from_toml_str(&text.replacen(replace, with, 1), "ok.toml").unwrap();
    }
}

// ---------------------------------------------------------------- command line

#[test]
fn cli_writes_every_export_of_a_verified_plan() {
    let dir = scratch("export-all");
    let paths: Vec<PathBuf> = [
        "m.plan",
        "m.geojson",
        "m.kml",
        "m.waypoints",
        "m.csv",
        "r.json",
    ]
    .iter()
    .map(|n| dir.join(n))
    .collect();
    let p = |i: usize| paths[i].to_str().unwrap();
    let out = uavmilp(&[
        "solve",
        GEO_SCENARIO,
        "--mu-risk",
        "0",
        "--quiet",
        "--export",
        p(0),
        "--export",
        p(1),
        "--export",
        p(2),
        "--export",
        p(3),
        "--export",
        p(4),
        "--json",
        p(5),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        names_in(&dir),
        [
            "m.csv",
            "m.geojson",
            "m.kml",
            "m.plan",
            "m.waypoints",
            "r.json"
        ]
    );
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(&paths[0]).unwrap()).unwrap();
    assert_eq!(qgc_loader_accepts(&plan), Ok(()));
    let geo: Value = serde_json::from_str(&std::fs::read_to_string(&paths[1]).unwrap()).unwrap();
    assert_eq!(features(&geo, "trajectory").len(), 1);
    roxmltree::Document::parse(&std::fs::read_to_string(&paths[2]).unwrap()).unwrap();
    assert!(
        std::fs::read_to_string(&paths[3])
            .unwrap()
            .starts_with("QGC WPL 110\n")
    );
    assert!(
        std::fs::read_to_string(&paths[4])
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .ends_with(",lat_deg,lon_deg,alt_m")
    );
}

#[test]
fn cli_rejects_an_unknown_extension_or_missing_geo_before_solving() {
    let dir = scratch("export-bad");
    let good = dir.join("ok.geojson");
    let bad = dir.join("route.gpx");
    let out = uavmilp(&[
        "solve",
        GEO_SCENARIO,
        "--export",
        good.to_str().unwrap(),
        "--export",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("route.gpx"), "{err}");
    assert!(err.contains("unknown extension `.gpx`"), "{err}");
    assert!(
        err.contains(".geojson, .kml, .plan, .waypoints, .csv"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "nothing solved");

    // The built-in scenario has no [geo]: a .plan cannot be placed.
    let plan = dir.join("m.plan");
    let out = uavmilp(&["solve", "--export", plan.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("m.plan") && err.contains("no [geo] table"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "nothing solved");
    assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));

    // The same file twice in one run.
    let csv = dir.join("t.csv");
    let csv = csv.to_str().unwrap();
    for args in [
        vec!["solve", GEO_SCENARIO, "--export", csv, "--export", csv],
        vec!["solve", GEO_SCENARIO, "--csv", csv, "--export", csv],
    ] {
        let out = uavmilp(&args);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("already an output of this run"), "{err}");
        assert!(out.stdout.is_empty(), "nothing solved");
    }
    assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));
}

#[test]
fn cli_without_a_verified_trajectory_writes_nothing() {
    let dir = scratch("export-none");
    let scenario = dir.join("short.toml");
    let text = std::fs::read_to_string(GEO_SCENARIO).unwrap().replacen(
        "horizon_steps = 24",
        "horizon_steps = 3",
        1,
    );
    std::fs::write(&scenario, text).unwrap();
    let plan = dir.join("m.plan");
    let map = dir.join("m.geojson");
    let json = dir.join("r.json");
    let out = uavmilp(&[
        "solve",
        scenario.to_str().unwrap(),
        "--export",
        plan.to_str().unwrap(),
        "--export",
        map.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no trajectory to fly"), "{err}");
    assert!(err.contains("nothing written"), "{err}");
    assert_eq!(names_in(&dir), ["short.toml"], "all outputs or none");
}

// ---------------------------------------------------------------- points in degrees

fn latlon_of(s: &Scenario, p: [f64; 2]) -> String {
    let q = frame(s).to_geodetic(p);
    format!("[{:?}, {:?}]", q.lat_deg, q.lon_deg)
}

#[test]
fn points_in_latitude_and_longitude_are_read_as_km() {
    let text = std::fs::read_to_string(GEO_SCENARIO).unwrap();
    let km = Scenario::from_toml_str(&text, "km.toml").unwrap();
    let deg = text
        .replacen(
            "start_km = [-4.0, -4.0]",
            &format!("start_latlon_deg = {}", latlon_of(&km, [-4.0, -4.0])),
            1,
        )
        .replacen(
            "target_km = [1.1, 1.1]",
            &format!("target_latlon_deg = {}", latlon_of(&km, [1.1, 1.1])),
            1,
        )
        .replacen(
            "position_km = [0.0, 0.0]",
            &format!("position_latlon_deg = {}", latlon_of(&km, [0.5, -0.25])),
            1,
        )
        .replacen(
            "# [[mission.waypoints]]      # ordered, optional",
            &format!(
                "[[mission.waypoints]]\nposition_latlon_deg = {}\ntolerance_km = 0.1",
                latlon_of(&km, [0.0, 3.0])
            ),
            1,
        );
    assert!(!deg.contains("start_km") && !deg.contains("target_km"));
    let s = Scenario::from_toml_str(&deg, "deg.toml").unwrap();
    let near = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9;
    assert!(
        near(s.mission.start_km, [-4.0, -4.0]),
        "{:?}",
        s.mission.start_km
    );
    assert!(
        near(s.mission.target_km, [1.1, 1.1]),
        "{:?}",
        s.mission.target_km
    );
    assert!(
        near(s.radars[0].position_km, [0.5, -0.25]),
        "{:?}",
        s.radars[0].position_km
    );
    assert_eq!(s.mission.waypoints.len(), 1);
    assert!(near(s.mission.waypoints[0].position_km, [0.0, 3.0]));
    // Everything else is as in km.
    assert_eq!(s.obstacles, km.obstacles);
    assert_eq!(s.region, km.region);
    assert_eq!(s.geo, km.geo);
}

#[test]
fn points_in_degrees_need_geo_one_form_and_valid_values() {
    let geo_text = std::fs::read_to_string(GEO_SCENARIO).unwrap();
    let plain_text = std::fs::read_to_string("scenarios/paper-fig6.toml").unwrap();
    let err = |text: &str, replace: &str, with: &str| {
        assert!(text.contains(replace), "{replace}");
        let e = Scenario::from_toml_str(&text.replacen(replace, with, 1), "d.toml").unwrap_err();
        (e.field().unwrap_or("").to_string(), e.to_string())
    };
    let start = "start_km = [-4.0, -4.0]";
    let cases = [
        (
            &plain_text,
            start,
            "start_latlon_deg = [47.36, 8.49]",
            "mission.start_latlon_deg",
            "d.toml: mission.start_latlon_deg = [47.36, 8.49]: expected a [geo] table (origin_lat_deg, origin_lon_deg, origin_alt_m) to place latitude and longitude in the local frame",
        ),
        (
            &geo_text,
            start,
            "start_km = [-4.0, -4.0]\nstart_latlon_deg = [47.36, 8.49]",
            "mission.start_latlon_deg",
            "d.toml: mission.start_latlon_deg = [47.36, 8.49]: expected either mission.start_km or mission.start_latlon_deg, not both",
        ),
        (
            &geo_text,
            start,
            "start_latlon_deg = [95.0, 8.49]",
            "mission.start_latlon_deg",
            "d.toml: mission.start_latlon_deg = [95.0, 8.49]: expected [lat, lon] with the latitude in [-90, 90] and the longitude in [-180, 180] degrees",
        ),
        (
            &geo_text,
            start,
            "start_latlon_deg = [47.36, 8.49, 500.0]",
            "mission.start_latlon_deg",
            "d.toml: mission.start_latlon_deg = [47.36, 8.49, 500.0]: expected [lat, lon]: two numbers, WGS-84 degrees",
        ),
        (
            &geo_text,
            start,
            "start_latlon_deg = [nan, 8.49]",
            "mission.start_latlon_deg",
            "d.toml: mission.start_latlon_deg = [NaN, 8.49]: expected finite [lat, lon] in degrees",
        ),
        (
            &geo_text,
            "position_km = [0.0, 0.0]",
            "position_latlon_deg = \"47.4 N\"",
            "radars[0].position_latlon_deg",
            "d.toml: radars[0].position_latlon_deg = \"47.4 N\": expected [lat, lon]: two numbers, WGS-84 degrees",
        ),
    ];
    for (text, replace, with, field, message) in cases {
        let (f, msg) = err(text, replace, with);
        assert_eq!(f, field, "{with}");
        assert_eq!(msg, message);
    }
    // A point in degrees far from the origin fails the ordinary checks, in km.
    let (f, msg) = err(&geo_text, start, "start_latlon_deg = [47.5, 8.55]");
    assert_eq!(f, "mission.start_km", "{msg}");
    assert!(msg.contains("a point inside the region"), "{msg}");
}

/// The wall of [`crate::common::wall`] without inter-step avoidance, placed on the Earth.
fn wall_on_earth(interstep: bool) -> String {
    format!(
        "{}\n[geo]\norigin_lat_deg = 47.397742\norigin_lon_deg = 8.545594\norigin_alt_m = 488.0\n",
        crate::common::wall(20, interstep)
    )
}

#[test]
fn autopilot_exports_of_legs_through_an_obstacle_are_refused_unless_allowed() {
    // Precondition: the fastest plan round the wall cuts its corner between two samples.
    let s = crate::common::scenario(&wall_on_earth(false));
    let report = crate::common::solve(&s);
    let v = report.verification.as_ref().expect("verified");
    assert!(v.passed, "{v:?}");
    let steps: Vec<usize> = v.segment_crossings.iter().filter_map(|c| c.step).collect();
    assert!(!steps.is_empty(), "the fixture must cut a corner");
    let leg = format!("{} → {}", steps[0] - 1, steps[0]);
    for format in [Format::QgcPlan, Format::Waypoints] {
        let msg = format.render(&s, &report).unwrap_err().to_string();
        assert!(
            msg.contains(&leg) && msg.contains("model.interstep_avoidance = true"),
            "{msg}"
        );
    }
    // Maps stay allowed: they show the legs, they are not flown.
    for format in [Format::GeoJson, Format::Kml, Format::Csv] {
        format.render(&s, &report).expect("a map of the plan");
    }

    let dir = scratch("cut-corners");
    let file = dir.join("wall.toml");
    std::fs::write(&file, wall_on_earth(false)).unwrap();
    let base = |extra: &[&str]| {
        let mut args = vec!["solve", file.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(extra);
        uavmilp(&args)
    };
    let outputs = ["m.plan", "m.waypoints", "m.geojson", "r.json"].map(|n| dir.join(n));
    let p = |i: usize| outputs[i].to_str().unwrap();
    let args = [
        "--export",
        p(0),
        "--export",
        p(1),
        "--export",
        p(2),
        "--json",
        p(3),
    ];
    let out = base(&args);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("m.plan")
            && err.contains("m.waypoints")
            && err.contains(&leg)
            && err.contains("model.interstep_avoidance = true")
            && err.contains("--allow-cut-corners")
            && err.contains("nothing written"),
        "{err}"
    );
    assert_eq!(names_in(&dir), vec!["wall.toml"], "all or nothing");

    let mut allowed = args.to_vec();
    allowed.push("--allow-cut-corners");
    let out = base(&allowed);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert_eq!(
        names_in(&dir),
        vec!["m.geojson", "m.plan", "m.waypoints", "r.json", "wall.toml"]
    );

    // With inter-step avoidance the plan goes round the corner and exports without the flag.
    std::fs::write(&file, wall_on_earth(true)).unwrap();
    let out = base(&["--export", p(0)]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
}
