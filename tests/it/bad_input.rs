//! Every validation check, one bad scenario each: the error names the file, the field, the
//! value and what was expected.

use uavmilp::{Scenario, ScenarioError};

const BASE: &str = include_str!("../../scenarios/paper-fig6.toml");

/// Replaces `from` (which must occur) by `to` in the built-in scenario and parses it.
fn parse_with(from: &str, to: &str) -> ScenarioError {
    assert!(
        BASE.contains(from),
        "fixture text {from:?} not in the scenario"
    );
    let text = BASE.replacen(from, to, 1);
    Scenario::from_toml_str(&text, "bad.toml").expect_err("the scenario must be rejected")
}

fn parse_appended(extra: &str) -> ScenarioError {
    let text = format!("{BASE}\n{extra}\n");
    Scenario::from_toml_str(&text, "bad.toml").expect_err("the scenario must be rejected")
}

fn assert_names(err: &ScenarioError, field: &str, value: &str) {
    let msg = err.to_string();
    assert!(msg.starts_with("bad.toml: "), "file not named: {msg}");
    assert_eq!(err.field(), Some(field), "{msg}");
    assert!(msg.contains(value), "value {value:?} not in: {msg}");
    assert!(msg.contains("expected"), "no expectation in: {msg}");
}

#[test]
fn non_finite_numbers() {
    // TOML spells them nan and inf.
    assert_names(
        &parse_with("v_max_kmh = 144.0", "v_max_kmh = nan"),
        "vehicle.v_max_kmh",
        "NaN",
    );
    assert_names(&parse_with("dt_s = 20.0", "dt_s = inf"), "time.dt_s", "inf");
    assert_names(
        &parse_with("start_km = [-4.0, -4.0]", "start_km = [-4.0, nan]"),
        "mission.start_km",
        "NaN",
    );
    assert_names(
        &parse_with("position_km = [0.0, 0.0]", "position_km = [inf, 0.0]"),
        "radars[0].position_km",
        "inf",
    );
}

#[test]
fn non_positive_quantities() {
    assert_names(&parse_with("dt_s = 20.0", "dt_s = 0.0"), "time.dt_s", "0.0");
    assert_names(
        &parse_with("v_max_kmh = 144.0", "v_max_kmh = -144.0"),
        "vehicle.v_max_kmh",
        "-144",
    );
    assert_names(
        &parse_with("u_max_ms2 = 1.0", "u_max_ms2 = 0.0"),
        "vehicle.u_max_ms2",
        "0.0",
    );
    assert_names(
        &parse_with("horizon_steps = 24", "horizon_steps = 0"),
        "time.horizon_steps",
        "0",
    );
    assert_names(
        &parse_with("altitude_km = 10.0", "altitude_km = -1.0"),
        "vehicle.altitude_km",
        "-1",
    );
    assert_names(
        &parse_with("rcs_axis_ratio = 0.5", "rcs_axis_ratio = 0.0"),
        "vehicle.rcs_axis_ratio",
        "0.0",
    );
    assert_names(
        &parse_with("sigma = 1.0", "sigma = -2.0"),
        "radars[0].sigma",
        "-2",
    );
}

#[test]
fn radar_above_the_vehicle() {
    let err = parse_with("sigma = 1.0", "sigma = 1.0\nelevation_km = 10.0");
    assert_names(&err, "radars[0].elevation_km", "10.0");
}

#[test]
fn polygon_with_too_few_sides() {
    assert_names(
        &parse_with("polygon_sides = 16", "polygon_sides = 2"),
        "vehicle.polygon_sides",
        "2",
    );
}

#[test]
fn empty_or_inverted_ranges() {
    assert_names(
        &parse_with("x_km = [-6.0, 6.0]", "x_km = [6.0, -6.0]"),
        "region.x_km",
        "[6.0, -6.0]",
    );
    assert_names(
        &parse_with("y_km = [-6.0, 6.0]", "y_km = [1.0, 1.0]"),
        "region.y_km",
        "[1.0, 1.0]",
    );
    assert_names(
        &parse_with("x_km = [-1.0, 5.0]", "x_km = [5.0, -1.0]"),
        "obstacles[0].x_km",
        "[5.0, -1.0]",
    );
}

#[test]
fn absurd_magnitudes() {
    assert_names(
        &parse_with("target_km = [1.1, 1.1]", "target_km = [1e300, 1.1]"),
        "mission.target_km",
        "1e300",
    );
    assert_names(
        &parse_with("horizon_steps = 24", "horizon_steps = 1000000"),
        "time.horizon_steps",
        "1000000",
    );
}

#[test]
fn breakpoints_must_increase_and_cover_the_region() {
    let e = parse_with(
        "cells = [8, 8]",
        "cells = [8, 8]\nx_breaks_km = [-6.0, 0.0, -1.0, 6.0]",
    );
    assert_names(&e, "risk.x_breaks_km", "[-6.0, 0.0, -1.0, 6.0]");
    let e = parse_with(
        "cells = [8, 8]",
        "cells = [8, 8]\ny_breaks_km = [-5.0, 0.0, 6.0]",
    );
    assert_names(&e, "risk.y_breaks_km", "[-5.0, 0.0, 6.0]");
    assert!(e.to_string().contains("covering the region"));
    let e = parse_with("cells = [8, 8]", "cells = [0, 8]");
    assert_names(&e, "risk.cells", "[0, 8]");
}

#[test]
fn points_outside_the_region_or_inside_an_obstacle() {
    let e = parse_with("target_km = [1.1, 1.1]", "target_km = [7.0, 1.1]");
    assert_names(&e, "mission.target_km", "[7.0, 1.1]");
    // Inside the obstacle x ∈ [−1, 5], y ∈ [−4.5, −2].
    let e = parse_with("start_km = [-4.0, -4.0]", "start_km = [0.0, -3.0]");
    assert_names(&e, "mission.start_km", "[0.0, -3.0]");
    assert!(e.to_string().contains("obstacles[0]"));
    // On its boundary is allowed.
    let ok = BASE.replacen("start_km = [-4.0, -4.0]", "start_km = [-1.0, -3.0]", 1);
    assert!(Scenario::from_toml_str(&ok, "ok.toml").is_ok());
    let e = parse_appended("[[mission.waypoints]]\nposition_km = [2.0, -3.0]\n");
    // The appended table lands after [solver]; TOML puts it in mission all the same.
    assert_names(&e, "mission.waypoints[0].position_km", "[2.0, -3.0]");
}

#[test]
fn start_velocity_outside_the_speed_polygon() {
    let e = parse_with(
        "start_velocity_kmh = [0.0, 0.0]",
        "start_velocity_kmh = [150.0, 0.0]",
    );
    assert_names(&e, "mission.start_velocity_kmh", "[150.0, 0.0]");
}

#[test]
fn negative_weights_and_budget() {
    assert_names(
        &parse_with("mu_time = 1.0", "mu_time = -1.0"),
        "objective.mu_time",
        "-1",
    );
    assert_names(
        &parse_with("mu_risk = 2.7e4", "mu_risk = -5.0"),
        "objective.mu_risk",
        "-5",
    );
    let e = parse_with("# exposure_budget = 0.015", "exposure_budget = -0.1");
    assert_names(&e, "objective.exposure_budget", "-0.1");
    assert_names(
        &parse_with("mip_rel_gap = 1e-6", "mip_rel_gap = 1.5"),
        "solver.mip_rel_gap",
        "1.5",
    );
    assert_names(
        &parse_with("time_limit_s = 120.0", "time_limit_s = 0.0"),
        "solver.time_limit_s",
        "0.0",
    );
}

#[test]
fn unknown_fields_suggest_the_nearest_name() {
    let msg = parse_with("mu_risk = 2.7e4", "mu_rsik = 2.7e4").to_string();
    assert!(
        msg.contains("mu_rsik") && msg.contains("did you mean `mu_risk`"),
        "{msg}"
    );
    let msg = parse_appended("[model]\ninterstep_avoidence = true").to_string();
    assert!(msg.contains("did you mean `interstep_avoidance`"), "{msg}");
}

#[test]
fn syntax_errors_and_wrong_types_give_line_and_column() {
    let msg = parse_with("dt_s = 20.0", "dt_s = = 20.0").to_string();
    assert!(msg.contains("line") && msg.contains("column"), "{msg}");
    let msg = parse_with("horizon_steps = 24", "horizon_steps = \"24\"").to_string();
    assert!(
        msg.contains("horizon_steps") && msg.contains("line"),
        "{msg}"
    );
    let msg = Scenario::from_toml_str("", "empty.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("empty.toml") && msg.contains("missing field"),
        "{msg}"
    );
}

#[test]
fn five_points_must_be_five_independent_triples() {
    let with = |points: &str| {
        parse_with(
            "fit = \"least-squares\"",
            &format!("fit = \"five-point\"\nfive_points = {points}"),
        )
    };
    let e = with(
        "[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.5, 0.5, 0.0]]",
    );
    assert_names(&e, "risk.five_points", "[[0.0, 0.0, 0.0]");
    assert!(e.to_string().contains("affinely independent"), "{e}");
    let e = with(
        "[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 90.0], [0.5, 0.5, 45.0]]",
    );
    assert_names(&e, "risk.five_points", "2.0");
    let msg = with("[[0.0, 0.0, 0.0]]").to_string();
    assert!(
        msg.contains("five [x, y, heading_deg] points") && msg.contains("line"),
        "{msg}"
    );
}
