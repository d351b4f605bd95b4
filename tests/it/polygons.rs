//! Polygon no-fly zones (issue #14): the file format and its errors, the model's avoidance
//! against the rectangle form and a hand-checked rotated rectangle, non-convex zones avoided
//! at every sample and along every leg, and the verifier catching a violation in a concavity.

use crate::common::{scenario, solve, straight_line, wall};
use uavmilp::scenario::PolygonZone;
use uavmilp::verify::{ViolationKind, verify};
use uavmilp::{PlanStatus, Scenario};

const WALL_RECT: &str = "[[obstacles]]\nx_km = [1.5, 2.5]\ny_km = [-2.0, 2.0]\n";

/// `wall()` with its rectangle replaced by the given `[[obstacles]]` text.
fn wall_with(horizon: u32, interstep: bool, zones: &str) -> Scenario {
    let text = wall(horizon, interstep).replace(WALL_RECT, zones);
    assert!(
        text.contains(zones),
        "the wall scenario's rectangle was replaced"
    );
    scenario(&text)
}

fn optimum(s: &Scenario) -> f64 {
    let r = solve(s);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    assert!(r.has_verified_trajectory(), "{:?}", r.verification);
    r.objective.expect("an optimum")
}

/// Every sample at most 1 mm inside any zone, and (densely sampled) every leg too.
fn assert_clear(s: &Scenario, legs: bool) {
    let r = solve(s);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    let tr = r.trajectory.expect("a trajectory");
    for (t, st) in tr.states.iter().enumerate() {
        for z in &s.polygons {
            assert!(z.depth_km(st.position_km) <= 1e-6, "step {t} inside {z:?}");
        }
    }
    if legs {
        for w in tr.states.windows(2) {
            let (a, b) = (w[0].position_km, w[1].position_km);
            for i in 0..=1000 {
                let f = i as f64 / 1000.0;
                let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                for z in &s.polygons {
                    assert!(
                        z.depth_km(p) <= 1e-6,
                        "leg {a:?} → {b:?} enters {z:?} at {p:?}"
                    );
                }
            }
        }
    }
    assert!(verify(s, &tr).passed);
}

#[test]
fn a_rectangle_as_a_polygon_has_the_rectangles_optimum() {
    for interstep in [false, true] {
        let rect = scenario(&wall(20, interstep));
        // Clockwise, with a closing repeat: orientation and closure do not matter.
        let poly = wall_with(
            20,
            interstep,
            "[[obstacles]]\npolygon_km = [[1.5, -2.0], [1.5, 2.0], [2.5, 2.0], [2.5, -2.0], [1.5, -2.0]]\n",
        );
        assert_eq!(poly.polygons.len(), 1);
        assert!(poly.obstacles.is_empty());
        let (a, b) = (optimum(&rect), optimum(&poly));
        assert!(
            (a - b).abs() <= 1e-6 * a.abs().max(1.0),
            "interstep {interstep}: {a} vs {b}"
        );
    }
}

/// A rectangle 2·hu × 2·hv km rotated by 30° about its centre c. Its corners are
/// c + a·hu·(cos 30°, sin 30°) + b·hv·(−sin 30°, cos 30°), a, b = ±1; for (hu, hv) =
/// (0.4, 0.1) it spans x ∈ [c_x − 0.2, c_x + 0.2] km on the line y = c_y (the long edges
/// cross it 0.1/sin 30° = 0.2 km from c).
fn rotated(c: [f64; 2], hu: f64, hv: f64) -> Vec<[f64; 2]> {
    let (c30, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let corner = |a: f64, b: f64| {
        [
            c[0] + a * hu * c30 - b * hv * s30,
            c[1] + a * hu * s30 + b * hv * c30,
        ]
    };
    vec![
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    ]
}

fn with_zone(base: &str, ring: &[[f64; 2]]) -> Scenario {
    let list: Vec<String> = ring
        .iter()
        .map(|p| format!("[{}, {}]", p[0], p[1]))
        .collect();
    scenario(&format!(
        "{base}\n[[obstacles]]\npolygon_km = [{}]\n",
        list.join(", ")
    ))
}

/// Straight line (0, 0) → (2, 0). Hand check: centred at (2.25, 0) the rotated rectangle
/// meets the route's line only at x ≥ 2.05 km, beyond the target, though its bounding box
/// reaches back to x = 1.854 km: the optimum is the obstacle-free one. A larger one
/// (0.6, 0.4) centred at (1, 0) cuts the route for x ∈ [0.2, 1.8] km: the trajectory goes round it (every sample and,
/// with inter-step avoidance, every leg clear), no faster than free flight and no slower
/// than around the (larger) bounding box.
#[test]
fn a_rectangle_rotated_by_30_degrees_is_avoided_exactly() {
    let base = straight_line(2.0, 34);
    let free = optimum(&scenario(&base));
    let beyond = rotated([2.25, 0.0], 0.4, 0.1);
    let (bx, _) = PolygonZone {
        polygon_km: beyond.clone(),
    }
    .bounding_box();
    assert!((bx[0] - (2.25 - 0.4 * 30f64.to_radians().cos() - 0.05)).abs() < 1e-12);
    assert!(bx[0] < 2.0);
    for interstep in [false, true] {
        let base = base.replace(
            "[risk]",
            &format!("[model]\ninterstep_avoidance = {interstep}\n[risk]"),
        );
        let s = with_zone(&base, &beyond);
        assert!(
            (optimum(&s) - free).abs() <= 1e-6 * free,
            "interstep {interstep}"
        );
        let across = rotated([1.0, 0.0], 0.6, 0.4);
        let s = with_zone(&base, &across);
        let detour = optimum(&s);
        assert!(detour >= free - 1e-6 * free, "{detour} vs {free}");
        assert_clear(&s, interstep);
        let (bx, by) = PolygonZone { polygon_km: across }.bounding_box();
        let boxed = scenario(&format!(
            "{base}\n[[obstacles]]\nx_km = [{}, {}]\ny_km = [{}, {}]\n",
            bx[0], bx[1], by[0], by[1]
        ));
        assert!(optimum(&boxed) >= detour - 1e-6 * detour);
    }
}

/// A U open towards the start, its bottom across the straight route: the trajectory must go
/// round an arm, not into the cup.
const U_ZONE: &str = "[[obstacles]]\npolygon_km = [[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0], [1.0, 0.6], [2.4, 0.6], [2.4, -0.6], [1.0, -0.6]]\n";

/// An L: a foot across the route and a leg up.
const L_ZONE: &str = "[[obstacles]]\npolygon_km = [[1.5, -2.0], [2.5, -2.0], [2.5, 1.0], [2.0, 1.0], [2.0, -1.5], [1.5, -1.5]]\n";

#[test]
fn non_convex_zones_are_avoided_at_every_sample_and_along_every_leg() {
    for zone in [U_ZONE, L_ZONE] {
        assert_clear(&wall_with(20, false, zone), false);
        assert_clear(&wall_with(20, true, zone), true);
    }
}

#[test]
fn the_verifier_rejects_a_point_and_a_leg_inside_a_concavity_arm() {
    let s = wall_with(20, false, U_ZONE);
    let r = solve(&s);
    let mut tr = r.trajectory.expect("a trajectory");
    assert!(verify(&s, &tr).passed);
    // Inside the cup (the hull, not the zone): no obstacle violation.
    let t = 2;
    tr.states[t].position_km = [2.0, 0.0];
    let v = verify(&s, &tr);
    assert!(
        !v.violations
            .iter()
            .any(|v| v.kind == ViolationKind::Obstacle),
        "{v:?}"
    );
    // Inside the upper arm, 1 cm from its inner edge: rejected.
    tr.states[t].position_km = [2.0, 0.61];
    let v = verify(&s, &tr);
    assert!(
        v.violations
            .iter()
            .any(|v| v.kind == ViolationKind::Obstacle && v.message.contains("polygons[0]")),
        "{v:?}"
    );
    // A leg from the cup straight out through the bottom of the U: a crossing.
    tr.states[t].position_km = [2.0, 0.0];
    tr.states[t + 1].position_km = [2.8, 0.0];
    let v = verify(&s, &tr);
    assert!(
        v.segment_crossings
            .iter()
            .any(|c| c.step == Some(t + 1) && c.message.contains("polygons[0]")),
        "{:?}",
        v.segment_crossings
    );
}

#[test]
fn a_diagonal_between_pieces_is_inside_the_zone() {
    // The L's pieces meet along a diagonal; a leg along it must still be a crossing.
    let z = PolygonZone {
        polygon_km: vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ],
    };
    let pieces = z.convex_pieces();
    assert!(pieces.len() >= 2);
    for piece in &pieces {
        for (e, h) in piece.edges.iter().enumerate().filter(|(_, h)| h.diagonal) {
            let (a, b) = (
                piece.vertices[e],
                piece.vertices[(e + 1) % piece.vertices.len()],
            );
            assert!(
                z.segment_inside(a, b, 1e-6).is_some(),
                "diagonal {a:?} → {b:?} ({h:?})"
            );
        }
    }
    // A rotated square is one piece with four edges.
    let diamond = PolygonZone {
        polygon_km: vec![[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]],
    };
    assert_eq!(diamond.convex_pieces().len(), 1);
    assert_eq!(diamond.convex_pieces()[0].edges.len(), 4);
}

fn error_of(zones: &str) -> String {
    let text = wall(14, false).replace(WALL_RECT, zones);
    Scenario::from_toml_str(&text, "test")
        .expect_err("invalid")
        .to_string()
}

#[test]
fn bad_polygons_are_refused_with_the_field_named() {
    let bow_tie = error_of(
        "[[obstacles]]\npolygon_km = [[1.5, -1.0], [2.5, 1.0], [2.5, -1.0], [1.5, 1.0]]\n",
    );
    assert!(
        bow_tie.contains("obstacles[0].polygon_km") && bow_tie.contains("simple polygon"),
        "{bow_tie}"
    );
    let two = error_of("[[obstacles]]\npolygon_km = [[1.5, -1.0], [2.5, 1.0], [1.5, -1.0]]\n");
    assert!(
        two.contains("obstacles[0].polygon_km") && two.contains("3 distinct"),
        "{two}"
    );
    let flat = error_of("[[obstacles]]\npolygon_km = [[1.5, 0.0], [2.0, 0.0], [2.5, 0.0]]\n");
    assert!(flat.contains("obstacles[0].polygon_km"), "{flat}");
    let tiny = error_of("[[obstacles]]\npolygon_km = [[1.5, 0.0], [1.5001, 0.0], [1.5, 0.0001]]\n");
    assert!(tiny.contains("area"), "{tiny}");
    let start = error_of(
        "[[obstacles]]\nx_km = [3.0, 3.5]\ny_km = [1.0, 2.0]\n[[obstacles]]\npolygon_km = [[-0.2, -0.2], [0.2, -0.2], [0.0, 0.3]]\n",
    );
    assert!(
        start.contains("mission.start_km") && start.contains("polygons[0]"),
        "{start}"
    );
    let latlon =
        error_of("[[obstacles]]\npolygon_latlon_deg = [[0.0, 0.0], [0.0, 0.01], [0.01, 0.0]]\n");
    assert!(
        latlon.contains("obstacles[0].polygon_latlon_deg") && latlon.contains("[geo]"),
        "{latlon}"
    );
    let mixed = error_of(
        "[[obstacles]]\nx_km = [1.0, 2.0]\npolygon_km = [[1.5, 0.0], [2.0, 0.0], [2.5, 1.0]]\n",
    );
    assert!(mixed.contains("obstacles[0].x_km"), "{mixed}");
}

#[test]
fn polygons_in_latitude_and_longitude_and_back_through_a_table() {
    let text = format!(
        "{}\n[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 7.0\norigin_alt_m = 0.0\n[[obstacles]]\npolygon_latlon_deg = [[45.005, 7.01], [45.015, 7.01], [45.01, 7.02]]\n",
        straight_line(2.0, 34)
    );
    let s = scenario(&text);
    assert_eq!(s.polygons.len(), 1);
    let p = s.polygons[0].polygon_km[0];
    assert!(
        (p[0] - 0.788).abs() < 0.01 && (p[1] - 0.556).abs() < 0.01,
        "{p:?}"
    );
    let back =
        Scenario::from_toml_table_in(s.to_toml_table(), "table", std::path::Path::new("")).unwrap();
    assert_eq!(back, s);
}

#[test]
fn the_example_zones_reach_the_map_exports() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/polygon-zones.toml");
    let s = Scenario::from_file(&path).expect("the example reads");
    assert_eq!((s.obstacles.len(), s.polygons.len()), (0, 3));
    assert_eq!(
        s.polygons[0].convex_pieces().len(),
        2,
        "the L is two convex pieces"
    );
    let r = solve(&s);
    assert!(r.has_verified_trajectory());
    let geojson: serde_json::Value =
        serde_json::from_str(&uavmilp::output::geojson::to_geojson(&s, &r).unwrap()).unwrap();
    let zones = geojson["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["properties"]["polygon_index"].is_u64())
        .count();
    assert_eq!(zones, 3);
    let plan: serde_json::Value =
        serde_json::from_str(&uavmilp::output::qgc_plan::to_qgc_plan(&s, &r).unwrap()).unwrap();
    assert_eq!(plan["geoFence"]["polygons"].as_array().unwrap().len(), 3);
    let kml = uavmilp::output::kml::to_kml(&s, &r).unwrap();
    assert_eq!(kml.matches("polygon zone ").count(), 3);
}
