//! The whole job for one scenario: fit the risk, build the model, look for obvious causes of
//! infeasibility, solve, read the trajectory back, compute its figures and verify it.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use crate::model::{self, diagnose};
use crate::risk::{DetectionModel, RiskTable};
use crate::scenario::Scenario;
use crate::solution::{self, ExposureFigures, ModelSize};
use crate::solver::{MilpSolver, Outcome, SolveOptions, highs::Highs};
use crate::trajectory::Trajectory;
use crate::verify::{self, Verification};

/// Options of one planning run; `None` takes the scenario's `[solver]` value.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Wall-clock limit of the solve in seconds.
    pub time_limit_s: Option<f64>,
    /// Relative MIP gap.
    pub mip_rel_gap: Option<f64>,
    /// Solver threads (0 or 1: one thread, the deterministic default).
    pub threads: usize,
    /// Print the solver's log on stderr.
    pub log: bool,
    /// Set to true from elsewhere (Ctrl-C) to stop the solve and keep its incumbent.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// How a planning run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Proven optimal within the gap.
    Optimal,
    /// Stopped at the time limit (with or without a trajectory).
    TimeLimit,
    /// Stopped by an interrupt (with or without a trajectory).
    Interrupted,
    /// No trajectory satisfies the scenario.
    Infeasible,
    /// The solver reported an unbounded objective.
    Unbounded,
    /// The solver failed.
    Error,
}

/// Everything a planning run found.
#[derive(Debug, Clone)]
pub struct Report {
    /// The scenario's name.
    pub scenario_name: String,
    /// How it ended.
    pub status: PlanStatus,
    /// Why, in words, where the status needs it (infeasibility causes, solver failures).
    pub message: Option<String>,
    /// Objective J of the trajectory, where there is one.
    pub objective: Option<f64>,
    /// Best proven lower bound on J.
    pub best_bound: Option<f64>,
    /// Relative MIP gap.
    pub mip_gap: Option<f64>,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Time to fit the risk and build the model, seconds.
    pub build_time_s: f64,
    /// Time in the solver, seconds.
    pub solve_time_s: f64,
    /// Size of the model.
    pub model: ModelSize,
    /// Largest relative error of the fitted planes over the whole grid (dense sample at v_max).
    pub fit_max_rel_error: f64,
    /// The trajectory, where the solver found one.
    pub trajectory: Option<Trajectory>,
    /// The cell chosen at each step.
    pub cells: Vec<Option<usize>>,
    /// Exposure figures of the trajectory.
    pub exposure: Option<ExposureFigures>,
    /// The independent verifier's verdict on the trajectory.
    pub verification: Option<Verification>,
}

impl Report {
    /// Arrival step, where there is a trajectory.
    pub fn arrival_step(&self) -> Option<usize> {
        self.trajectory.as_ref().map(Trajectory::arrival_step)
    }

    /// Arrival time in seconds, where there is a trajectory.
    pub fn arrival_time_s(&self) -> Option<f64> {
        self.trajectory.as_ref().map(Trajectory::arrival_time_s)
    }

    /// True when there is a trajectory and the verifier passed it.
    pub fn has_verified_trajectory(&self) -> bool {
        self.verification.as_ref().is_some_and(|v| v.passed)
    }
}

/// Plans a validated scenario with the default solver.
pub fn plan(scenario: &Scenario, options: &PlanOptions) -> Result<Report, crate::Error> {
    plan_with(scenario, options, &Highs)
}

/// Plans a validated scenario with a given solver.
pub fn plan_with(
    scenario: &Scenario,
    options: &PlanOptions,
    solver: &dyn MilpSolver,
) -> Result<Report, crate::Error> {
    let build_start = Instant::now();
    let detection = DetectionModel::from_scenario(scenario);
    let table = RiskTable::from_scenario(scenario, &detection);
    let fit_error = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    let built = model::build(scenario, &table);
    let build_time_s = build_start.elapsed().as_secs_f64();
    let size = ModelSize::of(&built);
    let mut report = Report {
        scenario_name: scenario.display_name().to_string(),
        status: PlanStatus::Error,
        message: None,
        objective: None,
        best_bound: None,
        mip_gap: None,
        nodes: 0,
        build_time_s,
        solve_time_s: 0.0,
        model: size,
        fit_max_rel_error: fit_error.max_rel_error,
        trajectory: None,
        cells: Vec::new(),
        exposure: None,
        verification: None,
    };
    if let Some(cause) = diagnose::obvious_infeasibility(scenario, &table) {
        report.status = PlanStatus::Infeasible;
        report.message = Some(cause);
        return Ok(report);
    }
    let solve_options = SolveOptions {
        time_limit_s: options.time_limit_s.unwrap_or(scenario.solver.time_limit_s),
        mip_rel_gap: options.mip_rel_gap.unwrap_or(scenario.solver.mip_rel_gap),
        threads: options.threads.max(1),
        log: options.log,
        initial_solution: None,
        interrupt: options.interrupt.clone(),
        random_seed: 0,
    };
    let result = solver.solve(&built.milp, &solve_options)?;
    report.solve_time_s = result.stats.time_s;
    report.nodes = result.stats.nodes;
    report.best_bound = result.stats.best_bound;
    report.mip_gap = result.stats.mip_gap;
    report.status = match &result.outcome {
        Outcome::Optimal(_) => PlanStatus::Optimal,
        Outcome::TimeLimit(_) => PlanStatus::TimeLimit,
        Outcome::Interrupted(_) => PlanStatus::Interrupted,
        Outcome::Infeasible => PlanStatus::Infeasible,
        Outcome::Unbounded => PlanStatus::Unbounded,
        Outcome::Failed(why) => {
            report.message = Some(why.clone());
            PlanStatus::Error
        }
    };
    if report.status == PlanStatus::Infeasible {
        report.message = Some(diagnose::after_infeasible_solve(scenario, &table));
    }
    if let Some(incumbent) = result.outcome.incumbent() {
        let extracted = solution::extract(&built.layout, &incumbent.values, scenario.time.dt_s);
        report.objective = Some(incumbent.objective);
        report.exposure = Some(solution::exposure_figures(
            &extracted.trajectory,
            &extracted.cells,
            &table,
            &detection,
        ));
        report.verification = Some(verify::verify(scenario, &extracted.trajectory));
        report.trajectory = Some(extracted.trajectory);
        report.cells = extracted.cells;
    }
    Ok(report)
}
