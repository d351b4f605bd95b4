//! Small scenarios for the end-to-end tests, written out in full so that each case can be
//! solved by hand.

#![allow(dead_code)]

use uavmilp::{PlanOptions, Report, Scenario, plan};

/// A scenario with no obstacle and no radar: start (0, 0) at rest, target (`target_x`, 0),
/// v_max = 72 km/h (20 m/s), u_max = 2 m/s², Δt = 5 s, N = 8, region x ∈ [−1, 3], y ∈ [−2, 2].
pub fn straight_line(target_x_km: f64, horizon: u32) -> String {
    format!(
        r#"
name = "straight-line"
[vehicle]
v_max_kmh = 72.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 5.0
horizon_steps = {horizon}
[mission]
start_km = [0.0, 0.0]
target_km = [{target_x_km}, 0.0]
[region]
x_km = [-1.0, 3.0]
y_km = [-2.0, 2.0]
[risk]
cells = [1, 1]
"#
    )
}

/// Start (0, 0), target (4, 0), a wall x ∈ [1.5, 2.5], y ∈ [−2, 2] in between, region
/// y ∈ [−3, 3]: the route must go round an end of the wall.
pub fn wall(horizon: u32, interstep: bool) -> String {
    format!(
        r#"
name = "wall"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = {horizon}
[mission]
start_km = [0.0, 0.0]
target_km = [4.0, 0.0]
[region]
x_km = [-0.5, 4.5]
y_km = [-3.0, 3.0]
[[obstacles]]
x_km = [1.5, 2.5]
y_km = [-2.0, 2.0]
[risk]
cells = [1, 1]
[model]
interstep_avoidance = {interstep}
"#
    )
}

/// One radar at (1, 0) under a 1 km flight, a small grid of cells, a waypoint.
pub fn radar_with_waypoint(mu_risk: f64, budget: Option<f64>) -> String {
    let budget = budget.map_or(String::new(), |b| format!("exposure_budget = {b:e}"));
    format!(
        r#"
name = "radar-waypoint"
[vehicle]
v_max_kmh = 144.0
u_max_ms2 = 2.0
polygon_sides = 8
altitude_km = 1.0
rcs_axis_ratio = 0.5
[time]
dt_s = 10.0
horizon_steps = 12
[mission]
start_km = [0.0, 0.0]
target_km = [2.0, 0.0]
[[mission.waypoints]]
position_km = [1.0, 1.0]
tolerance_km = 0.05
[region]
x_km = [-0.5, 2.5]
y_km = [-1.5, 1.5]
[[radars]]
position_km = [1.0, -0.5]
[risk]
cells = [3, 3]
[objective]
mu_time = 1.0
mu_risk = {mu_risk}
{budget}
"#
    )
}

/// Parses a scenario that must be valid.
pub fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "test").expect("test scenario is valid")
}

/// Plans with one thread and a generous limit.
pub fn solve(s: &Scenario) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(120.0),
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}
