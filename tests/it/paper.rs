//! The built-in paper scenario (Figure 6) and the exactness of the formulations: every
//! encoding must reach the same optimal objective.

use crate::common::{radar_with_waypoint, scenario, wall};
use uavmilp::scenario::Formulation;
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, plan};

fn solve_with(s: &Scenario, formulation: Formulation) -> Report {
    solve_with_splits(s, formulation, true)
}

/// With `cell_splits`, the decomposed search's models get split binaries on the cell choice
/// (the default).
fn solve_with_splits(s: &Scenario, formulation: Formulation, cell_splits: bool) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(300.0),
        formulation: Some(formulation),
        without_cell_splits: !cell_splits,
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}

fn paper(mu_risk: f64) -> Report {
    let mut s = Scenario::paper_fig6();
    s.objective.mu_risk = mu_risk;
    solve_with(&s, Formulation::Decomposed)
}

#[test]
fn paper_scenario_is_optimal_and_verified_and_risk_never_speeds_it_up() {
    let fast = paper(0.0);
    let careful = paper(2.7e4);
    for r in [&fast, &careful] {
        assert_eq!(r.status, PlanStatus::Optimal);
        assert!(r.has_verified_trajectory(), "{:?}", r.verification);
        // The gap it was solved to (the scenario's 1e-6), up to round-off.
        assert!(r.mip_gap.unwrap() <= 1e-6 * (1.0 + 1e-6), "{:?}", r.mip_gap);
    }
    assert!(fast.arrival_step() <= careful.arrival_step());
    // Straight flight from (−4, −4) to (1.1, 1.1) at 40 m/s after 40 s of 1 m/s²: 200 m,
    // 600 m, then 800 m per 20 s step — 7.2 km after 10 steps, short of the 7.21 km needed.
    assert_eq!(fast.arrival_step(), Some(11));
    assert!((fast.objective.unwrap() - 220.0).abs() < 1e-6);
    let (ef, ec) = (fast.exposure.unwrap(), careful.exposure.unwrap());
    assert!(ec.exposure_linear <= ef.exposure_linear + 1e-12);
    let j = careful.objective.unwrap();
    let expected = careful.arrival_time_s().unwrap() + 2.7e4 * ec.exposure_linear;
    assert!(
        (j - expected).abs() < 1e-6 * j,
        "J = {j}, μ1·t + μ2·E = {expected}"
    );
}

/// The reported J is its trajectory's value on the fitted planes, μ1·t + μ2·E_L (the solver's
/// objective can drift from it where the model is badly scaled: docs/results.md, "the exposure
/// unit").
fn assert_objective_is_its_trajectorys(s: &Scenario, r: &Report, what: &str) {
    let j = r.objective.unwrap();
    let e = r
        .exposure
        .as_ref()
        .expect("a verified plan")
        .exposure_linear;
    let value = s.objective.mu_time * r.arrival_time_s().unwrap() + s.objective.mu_risk * e;
    assert!(
        (j - value).abs() <= 1e-6 * j.abs().max(1.0),
        "{} {what}: J {j}, its trajectory's {value}",
        s.display_name()
    );
}

/// Canonical (one MILP, docs/model.md literally), paper (Eqn 11's McCormick encoding) and
/// decomposed (per arrival step, pruned) reach the same optimum, each the value of its own
/// trajectory.
fn assert_same_optimum(s: &Scenario) {
    let canonical = solve_with(s, Formulation::Canonical);
    if canonical.status == PlanStatus::Optimal {
        assert_objective_is_its_trajectorys(s, &canonical, "canonical");
    }
    for (other, splits) in [
        (Formulation::Paper, false),
        (Formulation::Decomposed, true),
        (Formulation::Decomposed, false),
    ] {
        let r = solve_with_splits(s, other, splits);
        let other = format!("{other:?}{}", if splits { "" } else { " without splits" });
        assert_eq!(canonical.status, r.status, "{} {other}", s.display_name());
        if canonical.status == PlanStatus::Optimal {
            let (a, b) = (canonical.objective.unwrap(), r.objective.unwrap());
            assert!(
                (a - b).abs() <= 1e-6 * a.abs().max(1.0),
                "{}: canonical {a}, {other} {b}",
                s.display_name()
            );
            assert!(canonical.has_verified_trajectory() && r.has_verified_trajectory());
            assert_objective_is_its_trajectorys(s, &r, &other);
        }
    }
}

#[test]
fn formulations_agree_on_obstacles_waypoints_budgets_and_radars() {
    assert_same_optimum(&scenario(&wall(20, false)));
    assert_same_optimum(&scenario(&wall(20, true)));
    assert_same_optimum(&scenario(&wall(13, false)));
    assert_same_optimum(&scenario(&radar_with_waypoint(0.0, None)));
    assert_same_optimum(&scenario(&radar_with_waypoint(10.0, None)));
    let mut two_radars = scenario(&radar_with_waypoint(10.0, None));
    two_radars.radars.push(uavmilp::scenario::Radar {
        position_km: [2.0, 1.0],
        sigma: 0.5,
        elevation_km: 0.2,
        mast_m: None,
    });
    two_radars.name = Some("two-radars".into());
    assert_same_optimum(&two_radars);
}

#[test]
fn formulations_agree_on_the_paper_scenario_without_risk() {
    let mut s = Scenario::paper_fig6();
    s.objective.mu_risk = 0.0;
    assert_same_optimum(&s);
}

#[test]
#[ignore = "the canonical single MILP takes minutes at μ2 > 0 (cargo test --release -- --ignored)"]
fn formulations_agree_on_the_paper_scenario_with_risk() {
    for mu in [2.7e4, 2.8e4] {
        let mut s = Scenario::paper_fig6();
        s.objective.mu_risk = mu;
        assert_same_optimum(&s);
    }
}
