//! One observer for long work: every driver that runs many solves — a plan's MILPs
//! ([`plan_observed`]), a sweep and a front ([`crate::tradeoff`]), a refinement
//! ([`crate::refine`]) and a receding-horizon run ([`crate::receding`]) — reports its
//! iterations to an [`Observer`]: an iteration started, it improved the incumbent, it
//! finished. The command line's progress bars are implementations of it; so can be a log, a
//! notebook's progress or a test that counts.
//!
//! The trait is generic over what a finished iteration carries (`D`), in the manner of
//! argmin's `Observe<I>`: each driver hands over its own record of an iteration (a sweep's
//! [`crate::tradeoff::Point`], a refinement's [`crate::refine::Round`], a receding run's
//! [`crate::receding::Iteration`], a plan's [`Solved`]) without this module knowing the
//! drivers, and an observer that only counts implements it for every `D` at once.
//!
//! Iterations are numbered from 0 in the order the driver defines them (a sweep's weights in
//! the order given), which is not always the order they end in: a sweep and the inner points
//! of a front solve in parallel, so an observer must be [`Sync`] and take `&self`.

use std::cell::Cell;

use crate::model::Milp;
use crate::plan::{PlanOptions, plan_with};
use crate::report::Report;
use crate::scenario::Scenario;
use crate::solver::highs::Highs;
use crate::solver::{InfeasibleSubset, MilpSolver, SolveOptions, SolveResult, SolverError};

/// Receives the iterations of a long run. Every method does nothing unless overridden.
pub trait Observer<D: ?Sized>: Sync {
    /// Iteration `index` begins.
    fn started(&self, index: usize) {
        let _ = index;
    }
    /// Iteration `index` gave the run an incumbent better than every earlier one (the
    /// figures come with [`Observer::finished`]).
    fn improved(&self, index: usize) {
        let _ = index;
    }
    /// Iteration `index` is over and gave `detail`.
    fn finished(&self, index: usize, detail: &D) {
        let _ = (index, detail);
    }
}

/// The observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl<D: ?Sized> Observer<D> for Quiet {}

/// One MILP of a plan, as [`plan_observed`] reports it when its solve ends.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The solver's result (outcome and statistics).
    pub result: SolveResult,
    /// True when the plan keeps this MILP's point as its new incumbent: the search passes its
    /// incumbent's objective as the solver's cutoff and keeps a point only below it.
    pub improved: bool,
}

/// [`crate::plan()`] with every MILP it solves reported to `observer`: one iteration per MILP
/// (one for the canonical and paper formulations, one per arrival step that is not pruned for
/// the decomposed search), `improved` when a MILP gives the plan a better incumbent.
///
/// # Errors
///
/// What [`crate::plan()`] returns.
pub fn plan_observed(
    scenario: &Scenario,
    options: &PlanOptions,
    observer: &dyn Observer<Solved>,
) -> Result<Report, crate::Error> {
    let reporting = Reporting {
        solver: &Highs,
        observer,
        solves: Cell::new(0),
    };
    plan_with(scenario, options, &reporting)
}

/// A solver that reports each solve of the solver it wraps.
struct Reporting<'a> {
    solver: &'a dyn MilpSolver,
    observer: &'a dyn Observer<Solved>,
    /// Solves so far: the next one's index.
    solves: Cell<usize>,
}

impl MilpSolver for Reporting<'_> {
    fn solve(&self, milp: &Milp, options: &SolveOptions) -> Result<SolveResult, SolverError> {
        let index = self.solves.get();
        self.solves.set(index + 1);
        self.observer.started(index);
        let result = self.solver.solve(milp, options)?;
        let kept = result.outcome.incumbent().filter(|point| {
            options
                .objective_cutoff
                .is_none_or(|cutoff| point.objective < cutoff)
        });
        if kept.is_some() {
            self.observer.improved(index);
        }
        let solved = Solved {
            improved: kept.is_some(),
            result,
        };
        self.observer.finished(index, &solved);
        Ok(solved.result)
    }

    fn infeasible_subset(
        &self,
        milp: &Milp,
        options: &SolveOptions,
    ) -> Result<Option<InfeasibleSubset>, SolverError> {
        self.solver.infeasible_subset(milp, options)
    }
}
