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
    let (bx, _) = PolygonZone::new(beyond.clone()).bounding_box();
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
        let (bx, by) = PolygonZone::new(across).bounding_box();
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
    let z = PolygonZone::new(vec![
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]);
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
    let diamond = PolygonZone::new(vec![[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]);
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

// ---- Zones with holes, zone files, margins, a polygon region (issue #14, second part) ----

/// The wall's outline, x ∈ [1.5, 2.5], y ∈ [−2, 2], hollowed out to walls 0.1 km thick.
const HOLLOW_WALL: &str = "[[obstacles]]\npolygon_km = [[1.5, -2.0], [2.5, -2.0], [2.5, 2.0], [1.5, 2.0]]\nholes_km = [[[1.6, -1.9], [1.6, 1.9], [2.4, 1.9], [2.4, -1.9]]]\n";

/// Without inter-step avoidance the samples (0.4 km apart at full speed) may hop over the
/// 0.1 km walls into the hole and out again: the optimum beats the filled wall's, and some
/// sample lies in the hole (the flyable part). With inter-step avoidance no leg may cross a
/// wall and the hole cannot be entered from outside: the feasible set, and so the optimum,
/// is the filled wall's exactly, and every sample and leg stays out of the ring.
#[test]
fn a_hole_is_flown_through_where_it_pays_and_the_ring_is_avoided() {
    let filled = optimum(&scenario(&wall(20, false)));
    let s = wall_with(20, false, HOLLOW_WALL);
    assert_eq!(s.polygons[0].holes_km.len(), 1);
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    let holed = r.objective.expect("an optimum");
    assert!(holed < filled - 1e-3, "{holed} vs {filled}");
    let tr = r.trajectory.expect("a trajectory");
    let in_hole = |p: [f64; 2]| p[0] > 1.6 && p[0] < 2.4 && p[1].abs() < 1.9;
    assert!(
        tr.states.iter().any(|st| in_hole(st.position_km)),
        "some sample in the hole"
    );
    assert_clear(&s, false);

    let s = wall_with(20, true, HOLLOW_WALL);
    let filled = optimum(&scenario(&wall(20, true)));
    let holed = optimum(&s);
    assert!(
        (holed - filled).abs() <= 1e-6 * filled,
        "{holed} vs {filled}"
    );
    assert_clear(&s, true);
}

#[test]
fn the_convex_pieces_of_a_zone_with_holes_tile_it_and_leave_the_holes() {
    let z = PolygonZone {
        polygon_km: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.0, 4.5], [0.0, 3.0]],
        holes_km: vec![
            vec![[1.0, 1.0], [1.8, 1.0], [1.4, 2.0]],
            vec![[2.5, 1.0], [3.5, 1.0], [3.5, 2.5], [2.5, 2.5]],
        ],
        name: None,
    };
    z.check().expect("a valid zone");
    let pieces = z.convex_pieces();
    assert!(pieces.len() >= 3, "{}", pieces.len());
    for piece in &pieces {
        let n = piece.vertices.len();
        for i in 0..n {
            let (a, b, c) = (
                piece.vertices[i],
                piece.vertices[(i + 1) % n],
                piece.vertices[(i + 2) % n],
            );
            let turn = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            assert!(turn > 0.0, "piece {:?} is convex", piece.vertices);
        }
    }
    // On a fine grid: a point 1 cm or more inside the zone is in some piece; a point 1 cm or
    // more outside it (in a hole or beyond the outer ring) is in none.
    for i in 0..=90 {
        for j in 0..=100 {
            let p = [-0.25 + i as f64 * 0.05, -0.25 + j as f64 * 0.05];
            let depth = z.depth_km(p);
            let covered = pieces.iter().any(|q| q.contains_strictly(p, 0.0));
            if depth > 0.01 {
                assert!(covered, "{p:?} inside the zone is in a piece");
            } else if depth < -0.01 {
                assert!(!covered, "{p:?} outside the zone is in no piece");
            }
        }
    }
    // The point in the middle of the square hole is outside, 0.5 km from its edges.
    assert!((z.depth_km([3.0, 1.75]) + 0.5).abs() < 1e-12);
}

/// A diamond |x − 1| + |y| < r: its edges moved out by m give the diamond of r + m·√2
/// (the per-edge shift; the true Minkowski sum would round the corners). So the margin
/// gives exactly the optimum of that larger diamond, and of the rectangle grown by hand.
#[test]
fn an_obstacle_margin_grows_every_obstacle_as_stated() {
    let base = straight_line(2.0, 34);
    let diamond = |r: f64| {
        format!(
            "[[obstacles]]\npolygon_km = [[{}, 0.0], [1.0, {r}], [{}, 0.0], [1.0, {}]]\n",
            1.0 - r,
            1.0 + r,
            -r
        )
    };
    let with = |zones: &str, margin_m: f64, interstep: bool| {
        scenario(&format!(
            "{}\n{zones}",
            base.replace(
                "[risk]",
                &format!(
                    "[model]\ninterstep_avoidance = {interstep}\nobstacle_margin_m = {margin_m}\n[risk]"
                )
            )
        ))
    };
    for interstep in [false, true] {
        let grown = with(&diamond(0.3), 100.0, interstep);
        let by_hand = with(&diamond(0.3 + 0.1 * 2f64.sqrt()), 0.0, interstep);
        let (a, b) = (optimum(&grown), optimum(&by_hand));
        assert!(
            (a - b).abs() <= 1e-6 * a,
            "interstep {interstep}: {a} vs {b}"
        );
        let plain = optimum(&with(&diamond(0.3), 0.0, interstep));
        assert!(a > plain + 1e-3, "the margin costs time: {a} vs {plain}");
        // Every sample (and with inter-step avoidance every leg) keeps 100 m from the zone.
        let r = solve(&grown);
        let tr = r.trajectory.expect("a trajectory");
        let zone = &grown.polygons[0];
        for st in &tr.states[1..] {
            assert!(-zone.depth_km(st.position_km) >= 0.1 - 1e-6);
        }
        if interstep {
            for w in tr.states.windows(2) {
                assert!(zone.clearance_km(w[0].position_km, w[1].position_km) >= 0.1 - 1e-6);
            }
        }
        let rect = "[[obstacles]]\nx_km = [0.8, 1.2]\ny_km = [-0.3, 0.5]\n";
        let grown = with(rect, 250.0, interstep);
        let x = grown.avoided_obstacles()[0].x_km;
        assert!(
            (x[0] - 0.55).abs() < 1e-12 && (x[1] - 1.45).abs() < 1e-12,
            "{x:?}"
        );
        let by_hand = with(
            "[[obstacles]]\nx_km = [0.55, 1.45]\ny_km = [-0.55, 0.75]\n",
            0.0,
            interstep,
        );
        let (a, b) = (optimum(&grown), optimum(&by_hand));
        assert!(
            (a - b).abs() <= 1e-6 * a,
            "interstep {interstep}: {a} vs {b}"
        );
    }
    // The verifier measures the true distance: a sample 50 m from the diamond fails a
    // 100 m margin, the same sample passes without one.
    let grown = with(&diamond(0.3), 100.0, false);
    let mut tr = solve(&grown).trajectory.expect("a trajectory");
    assert!(verify(&grown, &tr).passed);
    tr.states[3].position_km = [1.0, 0.35];
    let v = verify(&grown, &tr);
    assert!(
        v.violations
            .iter()
            .any(|v| v.kind == ViolationKind::Obstacle
                && v.message.contains("obstacle_margin_m")
                && v.message.contains("polygons[0]")),
        "{v:?}"
    );
    let plain = with(&diamond(0.3), 0.0, false);
    assert!(
        !verify(&plain, &tr)
            .violations
            .iter()
            .any(|v| v.kind == ViolationKind::Obstacle)
    );
    let bad = Scenario::from_toml_str(
        &base.replace("[risk]", "[model]\nobstacle_margin_m = -5.0\n[risk]"),
        "m.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(bad.contains("model.obstacle_margin_m = -5"), "{bad}");
    // A target within the margin of a zone is refused before any model is built.
    let near = Scenario::from_toml_str(
        &format!(
            "{}\n{}",
            base.replace("[risk]", "[model]\nobstacle_margin_m = 200.0\n[risk]"),
            "[[obstacles]]\npolygon_km = [[2.1, -0.5], [2.6, -0.5], [2.6, 0.5], [2.1, 0.5]]\n"
        ),
        "m.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        near.contains("mission.target_km") && near.contains("grown by model.obstacle_margin_m"),
        "{near}"
    );
}

/// The wall scenario's box region with its top cut by a sloped side from (−0.5, 1) to
/// (4.5, 3): above the wall's top end (x = 1.5, y = 2) the side is at y = 1.8, so the route
/// round the top is closed and the plan goes round the bottom, whose route (a mirror image
/// of the top one) the cut leaves: the same optimum as the box region.
#[test]
fn a_polygon_region_keeps_every_sample_inside() {
    const SLOPED: &str =
        "[region]\npolygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0], [-0.5, 1.0]]\n";
    const BOX: &str = "[region]\nx_km = [-0.5, 4.5]\ny_km = [-3.0, 3.0]\n";
    for interstep in [false, true] {
        let text = wall(20, interstep);
        assert!(text.contains(BOX));
        let boxed = optimum(&scenario(&text));
        let s = scenario(&text.replace(BOX, SLOPED));
        assert_eq!(s.region.x_km, [-0.5, 4.5]);
        assert_eq!(s.region.y_km, [-3.0, 3.0]);
        let r = solve(&s);
        let sloped = r.objective.expect("an optimum");
        assert!(
            (sloped - boxed).abs() <= 1e-6 * boxed,
            "{sloped} vs {boxed}"
        );
        let tr = r.trajectory.expect("a trajectory");
        for st in &tr.states {
            let [x, y] = st.position_km;
            assert!(y <= 1.0 + 0.4 * (x + 0.5) + 1e-6, "{x}, {y} inside");
        }
        assert!(
            tr.states.iter().any(|st| st.position_km[1] < -2.0),
            "round the bottom"
        );
        assert!(verify(&s, &tr).passed);
        // A sample in the bounding box but above the sloped side is a region violation.
        let mut bad = tr.clone();
        bad.states[2].position_km = [0.0, 2.0];
        let v = verify(&s, &bad);
        assert!(
            v.violations
                .iter()
                .any(|v| v.kind == ViolationKind::Region && v.message.contains("region polygon")),
            "{v:?}"
        );
        // Read back through a table: the same scenario.
        let back = Scenario::from_toml_table_in(s.to_toml_table(), "t", std::path::Path::new(""))
            .expect("round trip");
        assert_eq!(back, s);
    }
    let text = wall(20, false);
    // A non-convex region is read (see the U-shaped region below); a crossed one is not.
    let concave = Scenario::from_toml_str(
        &text.replace(
            BOX,
            "[region]\npolygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0], [2.0, 2.5], [-0.5, 3.0]]\n",
        ),
        "r.toml",
    )
    .expect("a non-convex region");
    assert!(!concave.region.polygon_is_convex());
    let crossed = Scenario::from_toml_str(
        &text.replace(
            BOX,
            "[region]\npolygon_km = [[-0.5, -3.0], [4.5, 3.0], [4.5, -3.0], [-0.5, 3.0]]\n",
        ),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        crossed.contains("region.polygon_km") && crossed.contains("simple polygon"),
        "{crossed}"
    );
    let both = Scenario::from_toml_str(
        &text.replace(
            BOX,
            &format!("{BOX}polygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0]]\n"),
        ),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(both.contains("region.x_km"), "{both}");
    let outside = Scenario::from_toml_str(
        &text.replace(
            BOX,
            "[region]\npolygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0], [1.0, 3.0]]\n",
        ),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        outside.contains("mission.start_km") && outside.contains("region polygon"),
        "{outside}"
    );
}

const GEO: &str = "[geo]\norigin_lat_deg = 47.0\norigin_lon_deg = 8.0\norigin_alt_m = 0.0\n";

/// A GeoJSON FeatureCollection: a named Polygon, a MultiPolygon of two (the second with a
/// hole), and a Point (skipped). Positions [lon, lat] (the third, an altitude, ignored).
const ZONES_GEOJSON: &str = r#"{
  "type": "FeatureCollection",
  "features": [
    {"type": "Feature", "properties": {"name": "north"},
     "geometry": {"type": "Polygon", "coordinates": [
       [[8.010, 47.010], [8.020, 47.010, 500.0], [8.015, 47.015], [8.010, 47.010]]]}},
    {"type": "Feature", "properties": {},
     "geometry": {"type": "MultiPolygon", "coordinates": [
       [[[8.005, 46.990], [8.010, 46.990], [8.010, 46.995], [8.005, 46.990]]],
       [[[8.020, 46.980], [8.030, 46.980], [8.030, 46.990], [8.020, 46.990], [8.020, 46.980]],
        [[8.022, 46.982], [8.022, 46.988], [8.028, 46.988], [8.028, 46.982], [8.022, 46.982]]]]}},
    {"type": "Feature", "properties": {"name": "mast"},
     "geometry": {"type": "Point", "coordinates": [8.0, 47.0]}}
  ]
}"#;

/// The same zones as KML placemarks (a MultiGeometry for the two, a hole as
/// innerBoundaryIs).
const ZONES_KML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2"><Document>
  <Placemark><name>north</name><Polygon><outerBoundaryIs><LinearRing><coordinates>
    8.010,47.010 8.020,47.010,500 8.015,47.015 8.010,47.010
  </coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>
  <Placemark><MultiGeometry>
    <Polygon><outerBoundaryIs><LinearRing><coordinates>8.005,46.990 8.010,46.990 8.010,46.995 8.005,46.990</coordinates></LinearRing></outerBoundaryIs></Polygon>
    <Polygon><outerBoundaryIs><LinearRing><coordinates>8.020,46.980 8.030,46.980 8.030,46.990 8.020,46.990 8.020,46.980</coordinates></LinearRing></outerBoundaryIs>
      <innerBoundaryIs><LinearRing><coordinates>8.022,46.982 8.022,46.988 8.028,46.988 8.028,46.982 8.022,46.982</coordinates></LinearRing></innerBoundaryIs></Polygon>
  </MultiGeometry></Placemark>
  <Placemark><name>mast</name><Point><coordinates>8.0,47.0</coordinates></Point></Placemark>
</Document></kml>"#;

/// `straight_line` in a region wide enough for the zones, with `[geo]` and the entry.
fn with_zone_file(
    dir: &std::path::Path,
    name: &str,
    text: &str,
    entry: &str,
) -> Result<Scenario, String> {
    std::fs::write(dir.join(name), text).unwrap();
    let base = straight_line(2.0, 34).replace(
        "x_km = [-1.0, 3.0]\ny_km = [-2.0, 2.0]",
        "x_km = [-1.0, 3.0]\ny_km = [-3.0, 3.0]",
    );
    let scenario_text = format!("{base}\n{GEO}\n[[obstacles]]\n{entry}\n");
    let path = dir.join("s.toml");
    std::fs::write(&path, scenario_text).unwrap();
    Scenario::from_file(&path).map_err(|e| e.to_string())
}

#[test]
fn geojson_and_kml_zone_files_give_the_zones_written_in_latitude_and_longitude() {
    let dir = crate::common::scratch("zone-files");
    let s = with_zone_file(
        &dir,
        "zones.geojson",
        ZONES_GEOJSON,
        "geojson = \"zones.geojson\"",
    )
    .expect("the GeoJSON file reads");
    assert_eq!(
        s.polygons.len(),
        3,
        "two polygons and a MultiPolygon of two; the point skipped"
    );
    assert_eq!(s.polygons[0].name.as_deref(), Some("north"));
    assert_eq!(s.polygons[1].name, None);
    assert_eq!(s.polygons[2].holes_km.len(), 1);
    assert!(s.polygons[..2].iter().all(|z| z.holes_km.is_empty()));
    // The same rings given as polygon_latlon_deg ([lat, lon]) in the scenario.
    let by_hand = scenario(&format!(
        "{}\n{GEO}\n[[obstacles]]\nname = \"north\"\npolygon_latlon_deg = [[47.010, 8.010], [47.010, 8.020], [47.015, 8.015], [47.010, 8.010]]\n\
         [[obstacles]]\npolygon_latlon_deg = [[46.990, 8.005], [46.990, 8.010], [46.995, 8.010], [46.990, 8.005]]\n\
         [[obstacles]]\npolygon_latlon_deg = [[46.980, 8.020], [46.980, 8.030], [46.990, 8.030], [46.990, 8.020], [46.980, 8.020]]\n\
         holes_latlon_deg = [[[46.982, 8.022], [46.988, 8.022], [46.988, 8.028], [46.982, 8.028], [46.982, 8.022]]]\n",
        straight_line(2.0, 34).replace("y_km = [-2.0, 2.0]", "y_km = [-3.0, 3.0]")
    ));
    assert_eq!(s.polygons, by_hand.polygons);
    let kml = with_zone_file(&dir, "zones.kml", ZONES_KML, "kml = \"zones.kml\"")
        .expect("the KML file reads");
    assert_eq!(kml.polygons, s.polygons);
    // A solve avoids them and the verifier agrees; back through a table, the same zones.
    assert!(solve(&s).has_verified_trajectory());
    let back = Scenario::from_toml_table_in(s.to_toml_table(), "t", &dir).unwrap();
    assert_eq!(back, s);
}

#[test]
fn bad_zone_files_are_refused_with_the_file_the_feature_and_the_place() {
    let dir = crate::common::scratch("bad-zone-files");
    let err = |name: &str, text: &str, entry: &str| {
        with_zone_file(&dir, name, text, entry).expect_err("refused")
    };
    let geojson = "geojson = \"z.geojson\"";
    let e = err(
        "z.geojson",
        "{\n  \"type\": \"FeatureCollection\",\n  \"features\": [,]\n}",
        geojson,
    );
    assert!(
        e.contains("obstacles[0].geojson")
            && e.contains("not JSON at line 3, column 16 (expected value)"),
        "{e}"
    );
    let e = err(
        "z.geojson",
        "{\"type\": \"Circle\", \"radius\": 3}",
        geojson,
    );
    assert!(e.contains("a GeoJSON object"), "{e}");
    let e = err(
        "z.geojson",
        r#"{"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [8, 47]}}"#,
        geojson,
    );
    assert!(e.contains("at least one Polygon"), "{e}");
    let bow_tie = r#"{"type": "FeatureCollection", "features": [
      {"type": "Feature", "properties": {"name": "fine"}, "geometry": {"type": "Polygon", "coordinates": [[[8.010, 47.010], [8.020, 47.010], [8.015, 47.015], [8.010, 47.010]]]}},
      {"type": "Feature", "properties": {"name": "CTR"}, "geometry": {"type": "Polygon", "coordinates": [[[8.01, 46.99], [8.02, 46.995], [8.02, 46.99], [8.01, 46.995], [8.01, 46.99]]]}}]}"#;
    let e = err("z.geojson", bow_tie, geojson);
    assert!(
        e.contains("obstacles[0].geojson")
            && e.contains("features[1] (name \"CTR\")")
            && e.contains("simple polygon"),
        "{e}"
    );
    let e = err("z.geojson", ZONES_GEOJSON, "geojson = \"missing.geojson\"");
    assert!(
        e.contains("missing.geojson") && e.contains("readable"),
        "{e}"
    );
    let far = ZONES_GEOJSON.replace("47.010], [8.020", "97.010], [8.020");
    let e = err("z.geojson", &far, geojson);
    assert!(
        e.contains("features[0] (name \"north\")") && e.contains("latitude"),
        "{e}"
    );
    let e = err("z.kml", "<kml><Document><Placemark>", "kml = \"z.kml\"");
    assert!(
        e.contains("obstacles[0].kml") && e.contains("not XML at line 1"),
        "{e}"
    );
    let e = err(
        "z.kml",
        "<kml><Placemark><name>x</name><Polygon><outerBoundaryIs><LinearRing><coordinates>8.0;47.0</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></kml>",
        "kml = \"z.kml\"",
    );
    assert!(
        e.contains("placemark \"x\"") && e.contains("lon,lat"),
        "{e}"
    );
    // Without [geo] there is no frame to place the file's zones in.
    std::fs::write(dir.join("z.geojson"), ZONES_GEOJSON).unwrap();
    let e = Scenario::from_toml_str_in(
        &format!("{}\n[[obstacles]]\n{geojson}\n", straight_line(2.0, 34)),
        "s.toml",
        &dir,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("obstacles[0].geojson") && e.contains("[geo]"),
        "{e}"
    );
}

/// The three encodings agree on a scenario with every polygon feature at once: a zone with
/// a hole, a non-convex zone, a margin, a region polygon and inter-step avoidance.
#[test]
fn canonical_and_paper_agree_with_decomposed_on_polygons() {
    use uavmilp::scenario::Formulation;
    use uavmilp::{PlanOptions, plan};
    let text = wall(16, true)
        .replace(WALL_RECT, "[[obstacles]]\npolygon_km = [[1.5, -2.0], [2.5, -2.0], [2.5, 1.0], [2.0, 1.0], [2.0, -1.5], [1.5, -1.5]]\n[[obstacles]]\npolygon_km = [[0.5, 1.0], [1.5, 1.0], [1.5, 2.0], [0.5, 2.0]]\nholes_km = [[[0.8, 1.3], [1.2, 1.3], [1.2, 1.7], [0.8, 1.7]]]\n")
        .replace(
            "[region]\nx_km = [-0.5, 4.5]\ny_km = [-3.0, 3.0]\n",
            "[region]\npolygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0], [-0.5, 2.5]]\n",
        )
        .replace("interstep_avoidance = true", "interstep_avoidance = true\nobstacle_margin_m = 30.0");
    let s = scenario(&text);
    let mut objectives = Vec::new();
    for formulation in [
        Formulation::Decomposed,
        Formulation::Canonical,
        Formulation::Paper,
    ] {
        let r = plan(
            &s,
            &PlanOptions {
                time_limit_s: Some(120.0),
                formulation: Some(formulation),
                ..PlanOptions::default()
            },
        )
        .expect("planning runs");
        assert_eq!(
            r.status,
            PlanStatus::Optimal,
            "{formulation:?}: {:?}",
            r.message
        );
        assert!(r.has_verified_trajectory(), "{formulation:?}");
        objectives.push(r.objective.expect("an optimum"));
    }
    for o in &objectives[1..] {
        assert!(
            (o - objectives[0]).abs() <= 1e-6 * objectives[0].abs().max(1.0),
            "{objectives:?}"
        );
    }
}

/// The shipped airspace example: its GeoJSON file's five polygons (the point skipped), the
/// hole, the names, a verified plan, and the exports: GeoJSON rings with the hole, a KML
/// inner boundary, QGroundControl exclusion fences (the holed zone by its convex pieces)
/// and the region polygon as the inclusion fence.
#[test]
fn the_airspace_example_reads_its_geojson_file_and_exports_the_zones() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/airspace-geojson.toml");
    let s = Scenario::from_file(&path).expect("the example reads");
    assert_eq!((s.obstacles.len(), s.polygons.len()), (0, 5));
    let names: Vec<Option<&str>> = s.polygons.iter().map(|z| z.name.as_deref()).collect();
    assert_eq!(names[0], Some("Approach sector (L-shaped)"));
    assert_eq!(names[3], names[4], "a MultiPolygon's parts share its name");
    let holed: Vec<usize> = (0..5)
        .filter(|&k| !s.polygons[k].holes_km.is_empty())
        .collect();
    assert_eq!(holed, vec![1]);
    assert!(s.region.polygon_km.is_some());
    assert!((s.model.obstacle_margin_m - 50.0).abs() < 1e-12);
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    assert!(r.has_verified_trajectory(), "{:?}", r.verification);
    let tr = r.trajectory.as_ref().expect("a trajectory");
    for w in tr.states.windows(2) {
        for z in &s.polygons {
            assert!(z.clearance_km(w[0].position_km, w[1].position_km) >= 0.05 - 1e-6);
        }
    }
    let geojson: serde_json::Value =
        serde_json::from_str(&uavmilp::output::geojson::to_geojson(&s, &r).unwrap()).unwrap();
    let zone = geojson["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["polygon_index"] == 1)
        .expect("zone 1");
    assert_eq!(zone["geometry"]["coordinates"].as_array().unwrap().len(), 2);
    let kml = uavmilp::output::kml::to_kml(&s, &r).unwrap();
    assert_eq!(kml.matches("<innerBoundaryIs>").count(), 1);
    let plan: serde_json::Value =
        serde_json::from_str(&uavmilp::output::qgc_plan::to_qgc_plan(&s, &r).unwrap()).unwrap();
    let fences = plan["geoFence"]["polygons"].as_array().unwrap();
    let pieces = s.polygons[1].convex_pieces().len();
    assert_eq!(fences.len(), 4 + pieces + 1);
    let inclusions = fences.iter().filter(|f| f["inclusion"] == true).count();
    assert_eq!(inclusions, 1, "the region polygon");
}

fn region_u() -> Scenario {
    Scenario::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenarios/region-u.toml"),
    )
    .expect("the U-shaped region scenario reads")
}

/// True when p lies in the closed region polygon (1 mm slack), by the ring's own signed
/// distance rather than the model's pieces.
fn in_region(s: &Scenario, p: [f64; 2]) -> bool {
    let ring = s.region.polygon_ring().expect("a region polygon");
    PolygonZone::new(ring).depth_km(p) >= -1e-6
}

/// A U-shaped (non-convex) region whose notch the straight line from the start to the
/// target crosses: the plan stays in the region at every sample and, with inter-step
/// avoidance, along every leg (densely sampled); the verifier rejects a sample injected in
/// the notch and a leg across the notch's bottom corners; the outputs draw the U.
#[test]
fn a_u_shaped_region_keeps_the_plan_inside_and_the_verifier_rejects_the_notch() {
    let s = region_u();
    assert!(!s.region.polygon_is_convex());
    let (a, b) = (s.mission.start_km, s.mission.target_km);
    assert!(
        (0..=100).any(|i| {
            let f = f64::from(i) / 100.0;
            !in_region(&s, [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])])
        }),
        "the straight line leaves the region"
    );
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Optimal, "{:?}", r.message);
    assert!(r.has_verified_trajectory(), "{:?}", r.verification);
    let tr = r.trajectory.clone().expect("a trajectory");
    for w in tr.states.windows(2) {
        let (p, q) = (w[0].position_km, w[1].position_km);
        for i in 0..=1000 {
            let f = f64::from(i) / 1000.0;
            let x = [p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])];
            assert!(
                in_region(&s, x),
                "leg {p:?} → {q:?} leaves the region at {x:?}"
            );
        }
    }
    // Round the notch's bottom (y = 1.5): some sample below it.
    assert!(tr.states.iter().any(|st| st.position_km[1] < 1.5));
    assert!(verify(&s, &tr).segment_crossings.is_empty());
    // A sample in the notch: a region violation.
    let mut bad = tr.clone();
    bad.states[5].position_km = [3.0, 3.0];
    let v = verify(&s, &bad);
    assert!(
        v.violations.iter().any(|v| v.kind == ViolationKind::Region
            && v.step == Some(5)
            && v.message.contains("outside the region polygon")),
        "{:?}",
        v.violations
    );
    // A leg across the notch between two samples inside: a violation with inter-step
    // avoidance, a listed crossing without.
    let mut cut = tr.clone();
    cut.states[5].position_km = [2.4, 1.6];
    cut.states[6].position_km = [3.6, 1.6];
    for interstep in [true, false] {
        let mut t = s.clone();
        t.model.interstep_avoidance = interstep;
        let v = verify(&t, &cut);
        let leaves = |x: &uavmilp::verify::Violation| {
            x.kind == ViolationKind::Region
                && x.step == Some(6)
                && x.message.contains("leaves the region polygon")
        };
        assert!(v.segment_crossings.iter().any(leaves), "{v:?}");
        assert_eq!(v.violations.iter().any(leaves), interstep, "{v:?}");
    }
    let geojson: serde_json::Value = serde_json::from_str(
        &uavmilp::output::geojson::to_geojson(&with_geo(&s), &r).expect("GeoJSON"),
    )
    .expect("JSON");
    let region = geojson["features"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["properties"]["kind"] == "region")
        .expect("a region feature");
    assert_eq!(region["geometry"]["type"], "Polygon");
    let plan: serde_json::Value = serde_json::from_str(
        &uavmilp::output::qgc_plan::to_qgc_plan(&with_geo(&s), &r).expect("a .plan"),
    )
    .expect("JSON");
    let fences = plan["geoFence"]["polygons"].as_array().unwrap();
    let inclusion: Vec<&serde_json::Value> =
        fences.iter().filter(|f| f["inclusion"] == true).collect();
    assert_eq!(inclusion.len(), 1);
    // The U's eight corners are among the fence's vertices (its sides cut into pieces).
    let frame = uavmilp::geo::LocalFrame::new(&with_geo(&s).geo.expect("geo"));
    let fence: Vec<[f64; 2]> = inclusion[0]["polygon"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| frame.to_local_km(v[0].as_f64().unwrap(), v[1].as_f64().unwrap()))
        .collect();
    for c in s.region.polygon_ring().unwrap() {
        assert!(
            fence
                .iter()
                .any(|f| (f[0] - c[0]).abs() < 5e-5 && (f[1] - c[1]).abs() < 5e-5),
            "corner {c:?} in the fence"
        );
    }
}

fn with_geo(s: &Scenario) -> Scenario {
    let text = format!(
        "{}\n{GEO}",
        std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("benches/scenarios/region-u.toml"),
        )
        .unwrap()
    );
    let t = scenario(&text);
    assert_eq!(t.region, s.region);
    t
}

/// Receding horizon with a margin and with a region polygon (convex and not): every run
/// arrives and passes the verifier (the missions through polygon zones are in
/// tests/it/receding.rs).
#[test]
fn receding_horizon_plans_with_a_margin_and_a_region_polygon() {
    use uavmilp::receding::{RecedingOptions, RecedingStatus, plan_receding};
    let options = RecedingOptions {
        horizon_steps: 6,
        execute_steps: 2,
        cost_to_go: true,
    };
    let run = |s: &Scenario| {
        let r = plan_receding(
            s,
            &options,
            &uavmilp::PlanOptions::default(),
            &uavmilp::observe::Quiet,
        )
        .expect("planned");
        assert_eq!(r.status, RecedingStatus::Arrived, "{:?}", r.message);
        assert!(
            r.report.has_verified_trajectory(),
            "{:?}",
            r.report.verification
        );
        r
    };
    let margin = scenario(&wall(20, true).replace(
        "interstep_avoidance = true",
        "interstep_avoidance = true\nobstacle_margin_m = 100.0",
    ));
    let tr = run(&margin).report.trajectory.expect("a trajectory");
    let zone = margin.obstacles[0].as_zone();
    for w in tr.states.windows(2) {
        assert!(zone.clearance_km(w[0].position_km, w[1].position_km) >= 0.1 - 1e-6);
    }
    run(&scenario(&wall(20, true).replace(
        "[region]\nx_km = [-0.5, 4.5]\ny_km = [-3.0, 3.0]\n",
        "[region]\npolygon_km = [[-0.5, -3.0], [4.5, -3.0], [4.5, 3.0], [-0.5, 1.0]]\n",
    )));
    let u = region_u();
    let tr = run(&u).report.trajectory.expect("a trajectory");
    for w in tr.states.windows(2) {
        let (p, q) = (w[0].position_km, w[1].position_km);
        for i in 0..=200 {
            let f = f64::from(i) / 200.0;
            assert!(in_region(
                &u,
                [p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])]
            ));
        }
    }
}
