//! Receding-horizon planning (issue #6): the stitched trajectory passes the verifier, the
//! planner reaches the target, its cost is close to the full optimum with the cost-to-go and
//! stalls without it, bad settings exit 2. (That free-end plans end at rest is a unit test in
//! src/receding.rs: it builds one free-end model, which is internal.)

use crate::common::uavmilp;
use uavmilp::observe::Quiet;
use uavmilp::receding::{self, IterationKind, RecedingOptions, RecedingStatus};
use uavmilp::verify::{self, ViolationKind};
use uavmilp::{PlanOptions, PlanStatus, Scenario, SubproblemStatus, plan};

fn richards_how() -> Scenario {
    Scenario::from_file(std::path::Path::new(
        "benches/scenarios/richards-how-3.toml",
    ))
    .unwrap()
}

fn options(h: usize, e: usize, cost_to_go: bool) -> RecedingOptions {
    RecedingOptions {
        horizon_steps: h,
        execute_steps: e,
        cost_to_go,
    }
}

/// Largest ratio of the receding-horizon cost to the full optimum accepted on the
/// Richards & How mission (measured: 1.000 at H:E = 8:2, 10:3 and 12:4).
const RICHARDS_HOW_FACTOR: f64 = 1.05;

#[test]
fn with_cost_to_go_the_stitched_mission_arrives_near_the_optimum_and_passes_the_verifier() {
    let s = richards_how();
    let full = plan(&s, &PlanOptions::default()).unwrap();
    assert_eq!(full.status, PlanStatus::Optimal);
    let optimum = full.objective.unwrap();
    let run =
        receding::plan_receding(&s, &options(8, 2, true), &PlanOptions::default(), &Quiet).unwrap();
    assert_eq!(run.status, RecedingStatus::Arrived, "{:?}", run.message);
    let tr = run.report.trajectory.as_ref().unwrap();
    // The verifier, run again here on the stitched trajectory against the original scenario.
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    assert!(v.segment_crossings.is_empty());
    assert!(run.report.has_verified_trajectory());
    let cost = run.report.objective.unwrap();
    assert!(
        cost <= RICHARDS_HOW_FACTOR * optimum + 1e-9 && cost >= optimum - 1e-6,
        "receding {cost} vs optimum {optimum}"
    );
    // More than one plan, the last one the exact final leg; the steps add up.
    assert!(run.iterations.len() > 2);
    assert_eq!(run.iterations.last().unwrap().kind, IterationKind::FinalLeg);
    let flown: usize = run.iterations.iter().map(|i| i.steps_flown).sum();
    assert_eq!(flown, tr.arrival_step());
    for it in &run.iterations[..run.iterations.len() - 1] {
        assert_eq!(it.kind, IterationKind::FreeEnd);
        assert_eq!(it.steps_flown, 2);
        assert_eq!(it.status, SubproblemStatus::Optimal);
    }
}

#[test]
fn without_cost_to_go_the_same_mission_stalls_behind_an_obstacle() {
    let s = richards_how();
    let run = receding::plan_receding(&s, &options(8, 2, false), &PlanOptions::default(), &Quiet)
        .unwrap();
    assert_eq!(run.status, RecedingStatus::StepLimit);
    assert!(!run.report.has_verified_trajectory());
    // Every executed step still obeys the scenario: only the arrival is missing.
    let v = run.report.verification.as_ref().unwrap();
    assert!(
        v.violations
            .iter()
            .all(|x| x.kind == ViolationKind::Arrival),
        "{:?}",
        v.violations
    );
}

#[test]
fn bad_receding_settings_are_exit_2_with_what_was_expected() {
    for bad in ["8", "2:8", "0:0", "x:y", "8:0"] {
        let out = uavmilp(&[
            "solve",
            "benches/scenarios/richards-how-3.toml",
            "--receding",
            bad,
        ]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("--receding {bad}: expected H:E")),
            "{bad}: {err}"
        );
    }
    let out = uavmilp(&[
        "solve",
        "benches/scenarios/richards-how-3.toml",
        "--no-cost-to-go",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--no-cost-to-go: only with"));
    let text = std::fs::read_to_string("benches/scenarios/richards-how-3.toml").unwrap();
    let err = Scenario::from_toml_str(
        &format!("{text}\n[receding]\nhorizon_steps = 8\nexecute_steps = 9\n"),
        "bad.toml",
    )
    .unwrap_err();
    assert_eq!(err.field(), Some("receding.execute_steps"));
    assert!(
        err.to_string()
            .contains("expected an integer from 1 to receding.horizon_steps = 8")
    );
    // A mission budget cannot be split over the plans: refused, naming the field.
    let mut budgeted = richards_how();
    budgeted.objective.exposure_budget = Some(1.0);
    let err = receding::plan_receding(
        &budgeted,
        &options(8, 2, true),
        &PlanOptions::default(),
        &Quiet,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("objective.exposure_budget"), "{err}");
}

#[test]
fn the_json_report_has_per_iteration_solve_times_and_gaps() {
    let dir = std::env::temp_dir().join(format!("uavmilp-receding-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("r.json");
    let out = uavmilp(&[
        "solve",
        "benches/scenarios/richards-how-3.toml",
        "--receding",
        "8:2",
        "--json",
        path.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(json["verification"]["passed"], true);
    let r = &json["receding"];
    assert_eq!(r["horizon_steps"], 8);
    assert_eq!(r["execute_steps"], 2);
    assert_eq!(r["status"], "arrived");
    let its = r["iterations"].as_array().unwrap();
    assert!(its.len() > 2);
    let mut times_s: Vec<f64> = its
        .iter()
        .map(|it| {
            assert!(it.get("mip_gap").is_some());
            it["solve_time_s"].as_f64().unwrap()
        })
        .collect();
    // Every re-plan ran the solver, and the summary figures are those of the iterations.
    assert!(
        times_s.iter().all(|t| t.is_finite() && *t > 0.0),
        "{times_s:?}"
    );
    let total_s: f64 = times_s.iter().sum();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let reported_total_s = json["solve_time_s"].as_f64().unwrap();
    assert!(
        close(reported_total_s, total_s),
        "{reported_total_s} vs {total_s}"
    );
    times_s.sort_by(f64::total_cmp);
    let n = times_s.len();
    let median_s = if n % 2 == 1 {
        times_s[n / 2]
    } else {
        0.5 * (times_s[n / 2 - 1] + times_s[n / 2])
    };
    let (median, max) = (
        r["solve_time_median_s"].as_f64(),
        r["solve_time_max_s"].as_f64(),
    );
    assert!(
        close(median.unwrap(), median_s),
        "median {median:?} vs {median_s}"
    );
    assert!(
        close(max.unwrap(), times_s[n - 1]),
        "max {max:?} vs {}",
        times_s[n - 1]
    );
    // The ordinary report has no receding section.
    let out = uavmilp(&[
        "solve",
        "benches/scenarios/richards-how-3.toml",
        "--json",
        path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(json.get("receding").is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The paper's scenario at μ2 = 2.7e4: within 5 % of the full optimum (measured: 2.75 % at
/// 6:2). About 8 s in release.
#[test]
#[ignore]
fn paper_fig6_receding_cost_is_within_five_percent_of_the_full_optimum() {
    let s = Scenario::paper_fig6();
    let optimum = plan(&s, &PlanOptions::default())
        .unwrap()
        .objective
        .unwrap();
    let run =
        receding::plan_receding(&s, &options(6, 2, true), &PlanOptions::default(), &Quiet).unwrap();
    assert!(run.report.has_verified_trajectory());
    let cost = run.report.objective.unwrap();
    assert!(cost <= 1.05 * optimum, "{cost} vs {optimum}");
}

/// The long missions arrive, pass the verifier, and every re-plan's solve takes less than
/// the step length. About 15 s each in release.
#[test]
#[ignore]
fn long_missions_arrive_and_replan_faster_than_real_time() {
    for file in [
        "scenarios/long-corridor.toml",
        "scenarios/long-diagonal.toml",
    ] {
        let s = Scenario::from_file(std::path::Path::new(file)).unwrap();
        let opts = RecedingOptions::from(s.receding.unwrap());
        let run = receding::plan_receding(&s, &opts, &PlanOptions::default(), &Quiet).unwrap();
        assert_eq!(run.status, RecedingStatus::Arrived, "{file}");
        assert!(run.report.has_verified_trajectory(), "{file}");
        let (_, max) = run.solve_time_median_max_s();
        assert!(max < s.time.dt_s, "{file}: {max} s");
    }
}

/// Issue #20.4: a run that stops short of the target reports no arrival anywhere: not in
/// the library report, not in the summary, not in the JSON, not in the plot's title.
#[test]
fn a_receding_run_that_did_not_arrive_reports_no_arrival() {
    let s = richards_how();
    let run = receding::plan_receding(&s, &options(8, 2, false), &PlanOptions::default(), &Quiet)
        .unwrap();
    assert_eq!(run.status, RecedingStatus::StepLimit);
    assert!(run.report.trajectory.is_some());
    assert!(!run.report.arrived());
    assert_eq!(run.report.arrival_step(), None);
    assert_eq!(run.report.arrival_time_s(), None);

    let dir = crate::common::scratch("receding-no-arrival");
    let (json, svg) = (dir.join("r.json"), dir.join("r.svg"));
    let out = uavmilp(&[
        "solve".as_ref(),
        "benches/scenarios/richards-how-3.toml".as_ref(),
        "--receding".as_ref(),
        "8:2".as_ref(),
        "--no-cost-to-go".as_ref(),
        "--json".as_ref(),
        json.as_os_str(),
        "--plot".as_ref(),
        svg.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("did not arrive"), "{stdout}");
    let arrival: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("arrival"))
        .collect();
    assert_eq!(arrival.len(), 1, "{stdout}");
    assert!(arrival[0].contains("did not arrive"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["arrival_step"].is_null(), "{}", v["arrival_step"]);
    assert!(v["arrival_time_s"].is_null(), "{}", v["arrival_time_s"]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("did not arrive"), "the plot's title says so");
    assert!(!text.contains("arrival "), "no arrival time in the plot");
}

fn receding_polygons() -> Scenario {
    Scenario::from_file(std::path::Path::new(
        "benches/scenarios/receding-polygons.toml",
    ))
    .unwrap()
}

/// Receding horizon through an L-shaped (non-convex) zone whose pocket the direct route
/// runs into and a square rotated by 30°, with a 50 m margin and inter-step avoidance: it
/// arrives, the verifier passes (every sample and every leg), every sample and leg keeps the
/// margin by the zones' exact distance, the chosen exit points are zone corners, and the
/// result is no better than the whole-horizon optimum of the same mission (measured: equal,
/// 135 s). Without the cost-to-go the same run stalls in the L's pocket.
#[test]
fn receding_through_polygon_zones_with_a_margin_arrives_and_is_no_better_than_the_optimum() {
    let s = receding_polygons();
    assert_eq!(s.polygons.len(), 2);
    assert!(!s.polygons[0].is_convex());
    let mut whole = s.clone();
    whole.receding = None;
    let full = plan(&whole, &PlanOptions::default()).unwrap();
    assert_eq!(full.status, PlanStatus::Optimal, "{:?}", full.message);
    assert!(full.has_verified_trajectory());
    let optimum = full.objective.unwrap();
    let run =
        receding::plan_receding(&s, &options(8, 2, true), &PlanOptions::default(), &Quiet).unwrap();
    assert_eq!(run.status, RecedingStatus::Arrived, "{:?}", run.message);
    let tr = run.report.trajectory.as_ref().unwrap();
    let v = verify::verify(&s, tr);
    assert!(v.passed, "{:?}", v.violations);
    assert!(v.segment_crossings.is_empty(), "{:?}", v.segment_crossings);
    for w in tr.states.windows(2) {
        let (a, b) = (w[0].position_km, w[1].position_km);
        for z in &s.polygons {
            assert!(
                -z.depth_km(b) >= 0.05 - 1e-6,
                "{b:?} within the margin of {z:?}"
            );
            assert!(z.clearance_km(a, b) >= 0.05 - 1e-6, "leg {a:?} → {b:?}");
        }
    }
    let cost = run.report.objective.unwrap();
    assert!(
        cost >= optimum - 1e-6,
        "receding {cost} below the optimum {optimum}"
    );
    assert!(
        cost <= 1.1 * optimum,
        "receding {cost} vs optimum {optimum}"
    );
    // The first free-end plans steered by exit points at the zones' corners (pushed out);
    // every exit point chosen is one or the target.
    let target = s.mission.target_km;
    let exits: Vec<[f64; 2]> = run
        .iterations
        .iter()
        .filter(|i| i.kind == IterationKind::FreeEnd)
        .filter_map(|i| i.exit_point_km)
        .filter(|p| (p[0] - target[0]).hypot(p[1] - target[1]) > 1e-12)
        .collect();
    assert!(!exits.is_empty());
    for p in &exits {
        let near_corner = s.polygons.iter().any(|z| {
            z.ring()
                .iter()
                .any(|c| (c[0] - p[0]).hypot(c[1] - p[1]) < 0.5)
        });
        assert!(near_corner, "exit point {p:?} is not at a zone corner");
        assert!(s.polygons.iter().all(|z| -z.depth_km(*p) > 0.05));
    }
    let stalled =
        receding::plan_receding(&s, &options(8, 2, false), &PlanOptions::default(), &Quiet)
            .unwrap();
    assert_eq!(stalled.status, RecedingStatus::StepLimit);
}
