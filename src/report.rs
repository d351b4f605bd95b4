//! What a planning run found: how it ended ([`PlanStatus`]), the MILPs solved on the way
//! ([`Subproblem`]) and the [`Report`] that every output reads.

use serde::Serialize;

use crate::scenario::{Formulation, Scenario};
use crate::solution::{ExposureFigures, ModelSize};
use crate::trajectory::Trajectory;
use crate::verify::Verification;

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
    /// Receding-horizon planning (`crate::receding`): the trajectory is stitched from several
    /// plans, each solved on its own; the whole is not proven optimal. Whether it arrived is
    /// the verifier's verdict.
    Receding,
}

impl PlanStatus {
    /// The status in words for tables and legends ("time limit", "solver error", …).
    pub fn word(self) -> &'static str {
        match self {
            PlanStatus::Optimal => "optimal",
            PlanStatus::TimeLimit => "time limit",
            PlanStatus::Interrupted => "interrupted",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::Unbounded => "unbounded",
            PlanStatus::Error => "solver error",
            PlanStatus::Receding => "receding horizon",
        }
    }
}

/// Everything a planning run found.
#[derive(Debug, Clone)]
pub struct Report {
    /// The scenario's name.
    pub scenario_name: String,
    /// The encoding used.
    pub formulation: Formulation,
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
    /// Time to fit the risk and build the model(s), seconds.
    pub build_time_s: f64,
    /// Time in the solver, seconds.
    pub solve_time_s: f64,
    /// Size of the model that gave the trajectory (or of the last one solved).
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
    /// The MILPs solved on the way.
    pub subproblems: Vec<Subproblem>,
    /// After an infeasible solve: the row names of the solver's irreducible infeasible
    /// subset of the canonical model's LP relaxation, where it found one.
    pub conflict_rows: Vec<String>,
}

impl Report {
    /// A report with nothing found yet (status infeasible until a search says otherwise).
    pub(crate) fn unsolved(scenario: &Scenario, formulation: Formulation) -> Report {
        Report {
            scenario_name: scenario.display_name().to_string(),
            formulation,
            status: PlanStatus::Infeasible,
            message: None,
            objective: None,
            best_bound: None,
            mip_gap: None,
            nodes: 0,
            build_time_s: 0.0,
            solve_time_s: 0.0,
            model: ModelSize::default(),
            fit_max_rel_error: 0.0,
            trajectory: None,
            cells: Vec::new(),
            exposure: None,
            verification: None,
            subproblems: Vec::new(),
            conflict_rows: Vec::new(),
        }
    }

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

/// One MILP solved on the way (one per arrival step tried by the decomposition).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Subproblem {
    /// The fixed arrival step (`None` for the single canonical MILP).
    pub arrival_step: Option<usize>,
    /// "optimal", "infeasible" (or cut off by the incumbent), "pruned" (bounds alone),
    /// "time_limit", "interrupted", "unbounded" or "error".
    pub status: String,
    /// Model size.
    pub model: ModelSize,
    /// Solver time in seconds.
    pub solve_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: u64,
}
