//! MIP starts from a previous trajectory (`PlanOptions::start`): the start's arrival step is
//! solved first with a feasible point handed to the solver, the optimum does not move, and a
//! start that is no point of the model is dropped.

use std::cell::RefCell;

use uavmilp::model::Milp;
use uavmilp::solver::highs::Highs;
use uavmilp::solver::{MilpSolver, SolveOptions, SolveResult, SolverError};
use uavmilp::{PlanOptions, PlanStatus, Report, Scenario, Trajectory, plan_with};

use crate::common::{radar_with_waypoint, scenario};

/// HiGHS, checking every MIP start it is handed: within every bound and row (to the
/// solver's tolerance), and counting them.
struct StartChecker {
    starts: RefCell<Vec<f64>>,
}

impl MilpSolver for StartChecker {
    fn solve(&self, milp: &Milp, options: &SolveOptions) -> Result<SolveResult, SolverError> {
        if let Some(start) = &options.initial_solution {
            assert_eq!(start.len(), milp.columns.len(), "one value per column");
            for (c, v) in milp.columns.iter().zip(start) {
                assert!(
                    *v >= c.lower - 1e-6 && *v <= c.upper + 1e-6,
                    "{} = {v} outside [{}, {}]",
                    c.name,
                    c.lower,
                    c.upper
                );
                if c.integer {
                    assert!(
                        (v - v.round()).abs() < 1e-6,
                        "{} = {v} not integral",
                        c.name
                    );
                }
            }
            let violated = milp.violated_rows(start, 1e-6);
            assert!(
                violated.is_empty(),
                "the start breaks {} row(s), first {}",
                violated.len(),
                milp.rows[violated[0].0].name
            );
            self.starts.borrow_mut().push(milp.objective(start));
        }
        Highs.solve(milp, options)
    }
}

fn plan_from(s: &Scenario, start: Option<&Trajectory>) -> (Report, Vec<f64>) {
    let checker = StartChecker {
        starts: RefCell::new(Vec::new()),
    };
    let options = PlanOptions {
        time_limit_s: Some(120.0),
        start: start.cloned(),
        ..PlanOptions::default()
    };
    let report = plan_with(s, &options, &checker).expect("planning runs");
    (report, checker.starts.into_inner())
}

fn assert_same_optimum(a: &Report, b: &Report) {
    assert_eq!(a.status, PlanStatus::Optimal);
    assert_eq!(b.status, PlanStatus::Optimal);
    let (ja, jb) = (a.objective.unwrap(), b.objective.unwrap());
    assert!(
        (ja - jb).abs() <= 2e-6 * ja.abs().max(1.0),
        "optimum moved: {ja} against {jb}"
    );
    assert!(b.has_verified_trajectory());
}

#[test]
fn a_plan_started_at_its_own_optimum_solves_that_step_first_and_keeps_the_optimum() {
    let s = Scenario::paper_fig6();
    let (cold, none) = plan_from(&s, None);
    assert!(none.is_empty(), "no start without one");
    let tr = cold.trajectory.clone().expect("a trajectory");
    let (warm, starts) = plan_from(&s, Some(&tr));
    assert_same_optimum(&cold, &warm);
    assert_eq!(
        starts.len(),
        1,
        "one start, for the start's own arrival step"
    );
    assert_eq!(
        warm.subproblems[0].arrival_step,
        Some(tr.arrival_step()),
        "the start's arrival step goes first"
    );
    // The start is the trajectory itself (states held to 1 mm): its J (the fixed-arrival
    // model's objective plus μ1·t*·Δt) is the optimum.
    let time_term = s.objective.mu_time * s.time.dt_s * tr.arrival_step() as f64;
    let j_start = starts[0] + time_term;
    let j = warm.objective.unwrap();
    assert!(
        (j_start - j).abs() <= 1e-4 * j.abs(),
        "the start's J {j_start} is not the optimum {j}"
    );
}

#[test]
fn a_start_from_another_weight_leaves_this_weights_optimum() {
    let s0 = scenario(&radar_with_waypoint(0.0, None));
    let (r0, _) = plan_from(&s0, None);
    let tr = r0.trajectory.expect("a trajectory at μ2 = 0");
    let s = scenario(&radar_with_waypoint(30.0, None));
    let (cold, _) = plan_from(&s, None);
    let (warm, starts) = plan_from(&s, Some(&tr));
    assert_same_optimum(&cold, &warm);
    assert_eq!(starts.len(), 1);
    // The μ2 = 0 start is a worse point at μ2 = 30: the search must still reach this optimum.
    assert!(warm.objective.unwrap() <= cold.objective.unwrap() + 1e-6);
}

#[test]
fn a_start_that_breaks_this_plans_cap_is_dropped() {
    // μ2 = 0 flies straight past the radar; a tight budget forbids that route.
    let s0 = scenario(&radar_with_waypoint(0.0, None));
    let (r0, _) = plan_from(&s0, None);
    let tr = r0.trajectory.expect("a trajectory at μ2 = 0");
    let e0 = r0.exposure.expect("exposure figures").exposure_linear;
    let mut capped = scenario(&radar_with_waypoint(0.0, Some(0.5 * e0)));
    capped.objective.cap_on = uavmilp::scenario::CapOn::Fit;
    let (cold, _) = plan_from(&capped, None);
    let (warm, starts) = plan_from(&capped, Some(&tr));
    assert!(
        starts.is_empty(),
        "a start over the cap is no point of the model"
    );
    assert_eq!(cold.status, warm.status);
    if cold.status == PlanStatus::Optimal {
        assert_same_optimum(&cold, &warm);
    }
}
