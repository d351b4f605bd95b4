//! What a planning run found: how it ended ([`PlanStatus`]), the MILPs solved on the way
//! ([`Subproblem`]) and the [`Report`] that every output reads.
//!
//! Every status is an enum whose JSON name (serde `rename_all = "snake_case"`) and `Display`
//! are the same word, written once in [`snake_case_words!`] and tested to agree.

/// `ALL`, `as_str` and `Display` for a fieldless enum serialised with
/// `rename_all = "snake_case"`: each variant's word is written here once, and the unit tests
/// check it against serde's.
macro_rules! snake_case_words {
    ($ty:ident { $($variant:ident => $word:literal),+ $(,)? }) => {
        impl $ty {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The variant's word, as in JSON.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($ty::$variant => $word),+
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}
pub(crate) use snake_case_words;

use serde::Serialize;

use crate::scenario::{Formulation, Scenario};
use crate::solution::{ExposureFigures, ModelSize};
use crate::solver::Outcome;
use crate::trajectory::Trajectory;
use crate::verify::{Verification, ViolationKind};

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

snake_case_words!(PlanStatus {
    Optimal => "optimal",
    TimeLimit => "time_limit",
    Interrupted => "interrupted",
    Infeasible => "infeasible",
    Unbounded => "unbounded",
    Error => "error",
    Receding => "receding",
});

impl PlanStatus {
    /// The status in a phrase for tables and legends ("time limit", "solver error", …).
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
    /// Why, in words, where the status needs it (infeasibility causes, solver failures, a J
    /// that is not its trajectory's value on the fitted planes).
    pub message: Option<String>,
    /// Objective J of the trajectory, where there is one.
    pub objective: Option<f64>,
    /// Best proven lower bound on J.
    pub best_bound: Option<f64>,
    /// Relative MIP gap.
    pub mip_gap: Option<f64>,
    /// The relative gap the solves were run to: the options', or the smaller one a
    /// [`bound_target`](crate::PlanOptions::bound_target) takes the final J's bound to; an
    /// optimal objective J has J·(1 − gap) as a proven bound. `None` before a search.
    pub solved_to_gap: Option<f64>,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Time to fit the risk and build the model(s), seconds.
    pub build_time_s: f64,
    /// Time in the solver, seconds (wall-clock: where two arrival steps were solved at once,
    /// the time the search's solves took from the first to the last, not their sum).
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
    /// The fitted risk table the plan used (shared, not copied), for drivers that look at the
    /// same cells again (the certificate's and the refinement's next grid); `None` where no
    /// table was fitted.
    pub table: Option<std::sync::Arc<crate::risk::RiskTable>>,
}

impl Report {
    /// The cell of step t, at `position_km`: the one the MILP chose, else the one of `table`
    /// holding the position (a trajectory no MILP chose cells for).
    pub fn cell_at_step(
        &self,
        table: &crate::risk::RiskTable,
        t: usize,
        position_km: [f64; 2],
    ) -> Option<usize> {
        self.cells
            .get(t)
            .copied()
            .flatten()
            .or_else(|| table.cell_at(position_km[0], position_km[1]))
    }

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
            solved_to_gap: None,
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
            table: None,
        }
    }

    /// True when there is a trajectory and it ends at the target: the verifier (where it ran)
    /// found no arrival violation. A receding-horizon run that used up its step limit, or
    /// whose last re-plan stopped short, did not arrive.
    pub fn arrived(&self) -> bool {
        self.trajectory.is_some()
            && self.verification.as_ref().is_none_or(|v| {
                !v.violations
                    .iter()
                    .any(|x| x.kind == ViolationKind::Arrival)
            })
    }

    /// Arrival step, where the trajectory arrived (`None` without one or short of the target).
    pub fn arrival_step(&self) -> Option<usize> {
        self.trajectory
            .as_ref()
            .filter(|_| self.arrived())
            .map(Trajectory::arrival_step)
    }

    /// Arrival time in seconds, where the trajectory arrived.
    pub fn arrival_time_s(&self) -> Option<f64> {
        self.trajectory
            .as_ref()
            .filter(|_| self.arrived())
            .map(Trajectory::arrival_time_s)
    }

    /// True when there is a trajectory and the verifier passed it.
    pub fn has_verified_trajectory(&self) -> bool {
        self.verification.as_ref().is_some_and(|v| v.passed)
    }
}

/// How one MILP of a search ended, or that the bounds spared it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SubproblemStatus {
    /// Solved to optimality within the gap.
    Optimal,
    /// Proven infeasible (or cut off by the incumbent).
    Infeasible,
    /// Not solved: the bounds alone showed it cannot beat the incumbent or has no point.
    Pruned,
    /// Stopped at the time limit.
    TimeLimit,
    /// Stopped by an interrupt.
    Interrupted,
    /// Unbounded objective.
    Unbounded,
    /// The solver failed.
    Error,
}

snake_case_words!(SubproblemStatus {
    Optimal => "optimal",
    Infeasible => "infeasible",
    Pruned => "pruned",
    TimeLimit => "time_limit",
    Interrupted => "interrupted",
    Unbounded => "unbounded",
    Error => "error",
});

impl From<&Outcome> for SubproblemStatus {
    fn from(outcome: &Outcome) -> SubproblemStatus {
        match outcome {
            Outcome::Optimal(_) => SubproblemStatus::Optimal,
            Outcome::TimeLimit(_) => SubproblemStatus::TimeLimit,
            Outcome::Interrupted(_) => SubproblemStatus::Interrupted,
            Outcome::Infeasible => SubproblemStatus::Infeasible,
            Outcome::Unbounded => SubproblemStatus::Unbounded,
            Outcome::Failed(_) => SubproblemStatus::Error,
        }
    }
}

/// One MILP solved on the way (one per arrival step tried by the decomposition).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Subproblem {
    /// The fixed arrival step (`None` for the single canonical MILP).
    pub arrival_step: Option<usize>,
    /// How it ended.
    pub status: SubproblemStatus,
    /// Model size.
    pub model: ModelSize,
    /// Solver time in seconds.
    pub solve_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// The solver's bound on J at the end of the root node (after its cuts), where it gave
    /// one: how much the formulation left for the tree to close.
    pub root_bound: Option<f64>,
}

impl Subproblem {
    /// An arrival step settled without a solve (its bounds, or a build that proved it empty).
    pub(crate) fn pruned(arrival_step: usize) -> Subproblem {
        Subproblem {
            arrival_step: Some(arrival_step),
            status: SubproblemStatus::Pruned,
            model: ModelSize::default(),
            solve_time_s: 0.0,
            nodes: 0,
            root_bound: None,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Every variant's `Display` is its JSON name.
    pub(crate) fn words_agree_with_serde<T: Serialize + std::fmt::Display>(all: &[T]) {
        assert!(!all.is_empty());
        for v in all {
            let json = serde_json::to_string(v).expect("serialises");
            assert_eq!(json, format!("\"{v}\""));
        }
    }

    #[test]
    fn status_words_are_the_json_names() {
        words_agree_with_serde(PlanStatus::ALL);
        words_agree_with_serde(SubproblemStatus::ALL);
        assert_eq!(PlanStatus::ALL.len(), 7);
        assert_eq!(SubproblemStatus::ALL.len(), 7);
        assert_eq!(PlanStatus::TimeLimit.to_string(), "time_limit");
        assert_eq!(SubproblemStatus::Pruned.to_string(), "pruned");
    }
}
