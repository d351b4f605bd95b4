//! Infeasible cases: reported as such, with the cause where the tool can tell, and exit 1.

use crate::common::{radar_with_waypoint, scenario, solve, straight_line, uavmilp, wall};
use uavmilp::PlanStatus;

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("uavmilp-infeasible-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_horizon_too_short_is_explained_before_solving() {
    // 1.05 km needs 12 steps (see feasible.rs); 11 are not enough.
    let r = solve(&scenario(&straight_line(1.05, 11)));
    assert_eq!(r.status, PlanStatus::Infeasible);
    let msg = r.message.unwrap();
    assert!(
        msg.contains("target out of reach") && msg.contains("at least 12"),
        "{msg}"
    );
    assert!(r.trajectory.is_none());
}

#[test]
fn a_detour_longer_than_the_horizon_is_proven_by_the_solver() {
    // A straight flight fits in 11 steps of 10 s; going round the wall needs 16.
    let r = solve(&scenario(&wall(13, false)));
    assert_eq!(r.status, PlanStatus::Infeasible, "{:?}", r.message);
    assert!(
        r.message
            .unwrap()
            .contains("no trajectory meets every constraint")
    );
}

#[test]
fn a_budget_too_tight_is_infeasible_and_exits_1() {
    let text = radar_with_waypoint(0.0, Some(1e-9));
    let r = solve(&scenario(&text));
    assert_eq!(r.status, PlanStatus::Infeasible);
    assert!(
        r.message.as_ref().unwrap().contains("budget too tight"),
        "{:?}",
        r.message
    );

    let path = temp_file("tight.toml", &text);
    let json = path.with_extension("json");
    let out = uavmilp(&[
        "solve",
        path.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("infeasible") && stdout.contains("budget too tight"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["status"], "infeasible");
    assert!(report["trajectory"].as_array().unwrap().is_empty());
    assert!(report["objective"].is_null());
}

#[test]
fn bad_input_exits_2_with_one_message_and_writes_nothing() {
    let path = temp_file("bad.toml", &straight_line(1.0, 0));
    let json = path.with_extension("json");
    let out = uavmilp(&[
        "solve",
        path.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("time.horizon_steps") && stderr.contains("bad.toml"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!json.exists());
    let out = uavmilp(&["solve", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = uavmilp(&["solve", "--bogus-flag"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_start_walled_in_by_obstacles_is_named_before_solving() {
    // Four bars three steps thick around the start (one step is 0.816 km here): no chain of
    // samples can cross them, whatever the horizon.
    let mut s = uavmilp::Scenario::paper_fig6();
    s.time.horizon_steps = 60;
    let [x, y] = s.mission.start_km;
    let (a, b) = (0.4, 2.9);
    let bar = |x_km: [f64; 2], y_km: [f64; 2]| uavmilp::scenario::Obstacle { x_km, y_km };
    s.obstacles = vec![
        bar([x - b, x + b], [y + a, y + b]),
        bar([x - b, x + b], [y - b, y - a]),
        bar([x - b, x - a], [y - b, y + b]),
        bar([x + a, x + b], [y - b, y + b]),
    ];
    let r = solve(&s);
    assert_eq!(r.status, PlanStatus::Infeasible);
    let msg = r.message.unwrap();
    assert!(
        msg.starts_with("mission.start_km is walled in by obstacles[0], obstacles[1], obstacles[2], obstacles[3]"),
        "{msg}"
    );
    assert!(r.subproblems.is_empty(), "no solver run was needed");
}
