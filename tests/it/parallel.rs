//! Two arrival steps at a time (`PlanOptions::threads` = 2 with the decomposed search): the
//! same optimum as one at a time, every step reported once and in order, and a valid bound
//! when the clock stops it.

use std::path::Path;

use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, plan};

use crate::common::{radar_with_waypoint, scenario, wall};

fn plan_on(s: &Scenario, threads: usize, time_limit_s: f64) -> Report {
    let options = PlanOptions {
        time_limit_s: Some(time_limit_s),
        threads,
        ..PlanOptions::default()
    };
    plan(s, &options).expect("planning runs")
}

fn assert_steps_once_in_order(r: &Report) {
    let steps: Vec<usize> = r
        .subproblems
        .iter()
        .filter_map(|p| p.arrival_step)
        .collect();
    assert!(
        steps.windows(2).all(|w| w[0] < w[1]),
        "each arrival step once, in order: {steps:?}"
    );
}

#[test]
fn two_workers_find_the_optimum_one_finds() {
    for s in [
        Scenario::paper_fig6(),
        scenario(&radar_with_waypoint(30.0, None)),
        scenario(&wall(20, true)),
    ] {
        let one = plan_on(&s, 1, 120.0);
        let two = plan_on(&s, 2, 120.0);
        assert_eq!(one.status, PlanStatus::Optimal, "{:?}", s.name);
        assert_eq!(two.status, PlanStatus::Optimal, "{:?}", s.name);
        let (a, b) = (one.objective.unwrap(), two.objective.unwrap());
        // Both are optimal within the scenario's gap.
        let gap = s.solver.mip_rel_gap.max(1e-9);
        assert!(
            (a - b).abs() <= 2.0 * gap * a.abs().max(1.0),
            "{:?}: {a} with one worker, {b} with two",
            s.name
        );
        assert!(two.has_verified_trajectory(), "{:?}", s.name);
        // Its bound is what the gap proves.
        let bound = two.best_bound.expect("an optimal search has a bound");
        assert!(
            bound <= b && bound >= b - gap * b.abs() - 1e-9,
            "bound {bound}, J {b}"
        );
        assert_steps_once_in_order(&two);
    }
}

#[test]
fn two_workers_started_at_the_optimum_keep_it() {
    let s = Scenario::paper_fig6();
    let cold = plan_on(&s, 1, 120.0);
    let options = PlanOptions {
        time_limit_s: Some(120.0),
        threads: 2,
        start: cold.trajectory.clone(),
        ..PlanOptions::default()
    };
    let warm = plan(&s, &options).expect("planning runs");
    assert_eq!(warm.status, PlanStatus::Optimal);
    let (a, b) = (cold.objective.unwrap(), warm.objective.unwrap());
    assert!((a - b).abs() <= 2e-6 * a.abs(), "{a} against {b}");
    assert_steps_once_in_order(&warm);
}

/// The paper geometry at 1.5 km, μ2 = 100 (the hard case of issue #13): its optimum,
/// 524.789886, was proven by a 150 s sequential run (docs/results.md). Stopped after 4 s,
/// either search must report a bound no higher than that optimum and a trajectory no better.
#[test]
fn a_search_stopped_by_the_clock_keeps_a_valid_bound_with_either_worker_count() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenarios/low-1500m-mu100.toml");
    let s = Scenario::from_file(&path).expect("the bench scenario reads");
    const OPTIMUM: f64 = 524.789886;
    for threads in [1, 2] {
        let r = plan_on(&s, threads, 4.0);
        assert_eq!(r.status, PlanStatus::TimeLimit, "{threads} worker(s)");
        let bound = r.best_bound.expect("a stopped search keeps a bound");
        assert!(
            bound <= OPTIMUM + 1e-6,
            "{threads} worker(s): bound {bound} above the optimum"
        );
        if let Some(j) = r.objective {
            assert!(
                j >= OPTIMUM - 1e-4,
                "{threads} worker(s): J {j} below the optimum"
            );
            assert!(bound <= j);
        }
        assert_steps_once_in_order(&r);
    }
}
