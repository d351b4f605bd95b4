//! The solver interface: one trait, [`MilpSolver`], and its outcome as data.
//!
//! The model knows nothing of the solver; a backend takes a [`Milp`] and returns a
//! [`SolveResult`] whose [`Outcome`] keeps optimal, time-limited with and without an
//! incumbent, interrupted, infeasible and unbounded apart. The one backend is HiGHS
//! ([`highs::Highs`]).

pub mod highs;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::model::Milp;

/// How to solve.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Wall-clock limit in seconds, enforced by the backend's own limit and by a guard of
    /// ours that interrupts it (HiGHS does not always stop on time by itself).
    pub time_limit_s: f64,
    /// Relative gap at which the incumbent counts as optimal.
    pub mip_rel_gap: f64,
    /// Solver threads. HiGHS fixes its thread pool at the first solve of a process.
    pub threads: usize,
    /// Print the solver's log on stderr.
    pub log: bool,
    /// A feasible point to start from (one value per column), if any.
    pub initial_solution: Option<Vec<f64>>,
    /// Set to true from elsewhere (e.g. Ctrl-C) to stop the solve and keep its incumbent.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// The solver's random seed; fixed so that a run can be repeated.
    pub random_seed: i32,
    /// Only points with an objective below this are of interest (a known incumbent's value);
    /// the solve reports infeasible when none exists.
    pub objective_cutoff: Option<f64>,
    /// A cutoff that can fall while the solve runs: the best objective of the solves running
    /// beside it (the decomposed search's arrival steps solved two at a time). The solve
    /// stops and reports infeasible (nothing better) as soon as its bound shows it cannot
    /// beat that value, and stops at once (interrupted) when the search halts.
    pub shared_cutoff: Option<SharedCutoff>,
}

/// The best objective of a group of solves, shared between threads: each solve compares its
/// own bound with it as it runs ([`SolveOptions::shared_cutoff`]). Objectives are in the
/// group's terms (a model's objective plus its `offset`, e.g. the constant time term of a
/// fixed arrival step), so that models with different offsets share one value.
#[derive(Debug, Clone)]
pub struct SharedCutoff {
    /// f64 bits of the best objective offered so far (+∞ before any).
    best: Arc<AtomicU64>,
    /// Set when the group's search stops (a limit, an error elsewhere): every solve ends.
    halt: Arc<AtomicBool>,
    /// The solve's model objective plus this is its objective in the group's terms.
    pub offset: f64,
    /// A bound within this relative gap of the best counts as reaching it.
    pub rel_gap: f64,
    /// The level (group terms) the caller needs the bound to reach, if any: a best lying
    /// above it by less than the gap asks for the proof to reach it ([`settling_level`]).
    pub target: Option<f64>,
}

/// The gap that takes a bound to `target` from a best objective `best`: their relative
/// distance, where it is below `gap` (the gap gives up more) and at least a tenth of it (a
/// much tighter proof would rarely pay for its time); `None` otherwise.
pub fn tightened_gap(target: Option<f64>, best: Option<f64>, gap: f64) -> Option<f64> {
    let (target, best) = (target?, best?);
    let needed = (best - target) / best.abs().max(1e-12);
    (needed < gap && needed >= gap / 10.0).then_some(needed)
}

/// The level a bound must reach to settle a solve whose best objective is `best`: within
/// `gap` of it, or `target` where [`tightened_gap`] tightens the gap to it. As the best falls
/// the level never rises, so a bound that settled a solve at an earlier best still settles
/// it at the final one.
pub fn settling_level(best: f64, gap: f64, target: Option<f64>) -> f64 {
    best - settling_gap(best, gap, target) * best.abs()
}

/// The relative gap of [`settling_level`] below `best`: `gap`, or the one [`tightened_gap`]
/// takes to the target.
pub fn settling_gap(best: f64, gap: f64, target: Option<f64>) -> f64 {
    tightened_gap(target, Some(best), gap).unwrap_or(gap)
}

impl SharedCutoff {
    /// A group with nothing offered yet, whose solves settle within `rel_gap` of the best,
    /// or at `target` where that lies a little closer ([`settling_level`]).
    pub fn new(rel_gap: f64, target: Option<f64>) -> SharedCutoff {
        SharedCutoff {
            best: Arc::new(AtomicU64::new(f64::INFINITY.to_bits())),
            halt: Arc::new(AtomicBool::new(false)),
            offset: 0.0,
            rel_gap,
            target,
        }
    }

    /// The same group, for a model whose objective plus `offset` is the group's.
    pub fn for_model(&self, offset: f64) -> SharedCutoff {
        SharedCutoff {
            offset,
            ..self.clone()
        }
    }

    /// Lowers the best to `objective` (group terms) if it is lower.
    pub fn offer(&self, objective: f64) {
        let _ = self
            .best
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |bits| {
                (objective < f64::from_bits(bits)).then_some(objective.to_bits())
            });
    }

    /// The best objective offered so far (group terms; +∞ before any).
    pub fn best(&self) -> f64 {
        f64::from_bits(self.best.load(Ordering::Relaxed))
    }

    /// Whether a model bound (model terms) settles the solve: it reaches the settling level
    /// of the best of the group's and the solve's own incumbent (`own`, model terms; +∞, as
    /// HiGHS reports it, before the solve has one).
    pub fn is_reached_by(&self, model_bound: f64, own: f64) -> bool {
        // `min` passes over an infinite or NaN own incumbent (none found yet).
        let best = self.best().min(own + self.offset);
        best.is_finite()
            && model_bound + self.offset >= settling_level(best, self.rel_gap, self.target)
    }

    /// The gap HiGHS must be run to under this cutoff: the least [`settling_level`] may ask
    /// (a tenth of the gap) when there is a target, so that the level, not HiGHS's own gap
    /// rule, settles the solve; the gap itself otherwise.
    pub fn solver_gap(&self) -> f64 {
        if self.target.is_some() {
            self.rel_gap / 10.0
        } else {
            self.rel_gap
        }
    }

    /// Ends every solve of the group.
    pub fn halt(&self) {
        self.halt.store(true, Ordering::Relaxed);
    }

    /// Whether the group's search has stopped.
    pub fn halted(&self) -> bool {
        self.halt.load(Ordering::Relaxed)
    }
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            time_limit_s: 120.0,
            mip_rel_gap: 1e-6,
            threads: 1,
            log: false,
            initial_solution: None,
            interrupt: None,
            random_seed: 0,
            objective_cutoff: None,
            shared_cutoff: None,
        }
    }
}

/// A feasible point and its objective.
#[derive(Debug, Clone, PartialEq)]
pub struct Incumbent {
    /// One value per column.
    pub values: Vec<f64>,
    /// Objective value.
    pub objective: f64,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Proven optimal within the gap.
    Optimal(Incumbent),
    /// Stopped at the time limit, with the best point found if any.
    TimeLimit(Option<Incumbent>),
    /// Stopped by an interrupt, with the best point found if any.
    Interrupted(Option<Incumbent>),
    /// No feasible point exists.
    Infeasible,
    /// The objective is unbounded (or the solver could not tell it from infeasible).
    Unbounded,
    /// Anything else the solver reported.
    Failed(String),
}

impl Outcome {
    /// The point found, whatever the status.
    pub fn incumbent(&self) -> Option<&Incumbent> {
        match self {
            Outcome::Optimal(i) => Some(i),
            Outcome::TimeLimit(i) | Outcome::Interrupted(i) => i.as_ref(),
            _ => None,
        }
    }
}

/// Figures of one solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolveStats {
    /// Wall-clock time of the solve in seconds.
    pub time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Best proven lower bound on the objective.
    pub best_bound: Option<f64>,
    /// Relative gap between the incumbent and the bound.
    pub mip_gap: Option<f64>,
    /// Rows of the model after the solver's presolve, where the backend reports it. HiGHS
    /// does not keep the MIP presolve's model after a run (`Highs_getPresolvedNumRow` gives 0
    /// then), so its [`MilpSolver::solve`] leaves this `None` and
    /// [`highs::Highs::solve_with_presolve_figures`] presolves once more after the run to fill it.
    pub presolved_rows: Option<usize>,
    /// Columns of the model after the solver's presolve, where the backend reports it (as
    /// [`presolved_rows`](SolveStats::presolved_rows)).
    pub presolved_columns: Option<usize>,
    /// The bound at the end of the root node (after the solver's cuts), where the backend
    /// reports it: with [`best_bound`](SolveStats::best_bound) and the optimum it says how
    /// much of a solve's work was the formulation's gap and how much the tree's.
    pub root_bound: Option<f64>,
}

/// Outcome and figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveResult {
    /// How it ended.
    pub outcome: Outcome,
    /// Its figures.
    pub stats: SolveStats,
}

/// Why a solver could not even start.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// The backend rejected the model or an option.
    #[error("the solver rejected the model: {0}")]
    Rejected(String),
}

/// An irreducible infeasible subset: rows and column bounds that together admit no point,
/// while dropping any one of them would (indices into the model's rows and columns).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct InfeasibleSubset {
    /// The rows in the subset.
    pub rows: Vec<usize>,
    /// The columns whose bounds are in the subset.
    pub columns: Vec<usize>,
}

/// A MILP backend.
pub trait MilpSolver {
    /// Solves a minimisation MILP.
    fn solve(&self, milp: &Milp, options: &SolveOptions) -> Result<SolveResult, SolverError>;

    /// Another instance of this backend for solves on another thread at the same time as
    /// this one's (the decomposed search's arrival steps two at a time), where the backend
    /// allows that; `None` (the default): one solve at a time.
    fn fork(&self) -> Option<Box<dyn MilpSolver + Send>> {
        None
    }

    /// An irreducible infeasible subset of the model's LP relaxation (integrality dropped),
    /// where the backend can find one within `options.time_limit_s`. `None` when the backend
    /// has no such facility, when the relaxation is feasible (the conflict then lies in the
    /// integer choices: which side of an obstacle, which cell), or when it ran out of time.
    fn infeasible_subset(
        &self,
        _milp: &Milp,
        _options: &SolveOptions,
    ) -> Result<Option<InfeasibleSubset>, SolverError> {
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::{SharedCutoff, settling_level, tightened_gap};

    #[test]
    fn a_shared_cutoff_keeps_the_least_offer_and_reads_bounds_in_the_groups_terms() {
        let group = SharedCutoff::new(0.01, None);
        assert!(group.best().is_infinite());
        assert!(
            !group.is_reached_by(1e300, f64::INFINITY),
            "nothing offered and no own incumbent (HiGHS reports +inf): nothing is cut off"
        );
        group.offer(100.0);
        group.offer(120.0);
        assert_eq!(group.best().to_bits(), 100.0f64.to_bits());
        let model = group.for_model(40.0);
        // 59 + 40 = 99 is within 1 % of 100; 58 + 40 = 98 is not.
        assert!(model.is_reached_by(59.0, f64::INFINITY));
        assert!(!model.is_reached_by(58.0, f64::INFINITY));
        // The solve's own incumbent, 55 + 40 = 95 < 100, settles it at 94.05 in group terms.
        assert!(model.is_reached_by(54.1, 55.0));
        assert!(!model.is_reached_by(54.0, 55.0));
        assert!(!model.halted());
        group.halt();
        assert!(model.halted(), "a halt reaches every model of the group");
    }

    #[test]
    fn a_target_within_the_gap_is_the_level_and_the_level_never_rises_as_the_best_falls() {
        let gap = 0.01;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // 995 lies 0.5 % below 1000, within [0.1 %, 1 %): the level is the target.
        assert!(close(settling_level(1000.0, gap, Some(995.0)), 995.0));
        // The gap already reaches 985; 999.5 is closer than a tenth of the gap; no target.
        for target in [Some(985.0), Some(999.5), None] {
            assert!(
                close(settling_level(1000.0, gap, target), 990.0),
                "{target:?}"
            );
        }
        let mut last = f64::INFINITY;
        for k in 0..=2000 {
            let best = 1100.0 - 0.1 * f64::from(k);
            let level = settling_level(best, gap, Some(995.0));
            assert!(level <= last + 1e-9, "best {best}: {level} above {last}");
            assert!(level <= best, "best {best}: level {level} above it");
            last = level;
        }
        let group = SharedCutoff::new(gap, Some(995.0));
        group.offer(1000.0);
        assert!(group.is_reached_by(995.0, f64::INFINITY));
        assert!(!group.is_reached_by(994.0, f64::INFINITY));
        assert!(close(group.solver_gap(), 1e-3));
    }

    #[test]
    fn the_gap_tightens_only_between_a_tenth_and_the_whole() {
        let gap = 2e-3;
        // 1000 against 999: 0.1 %, within (0.02 %, 0.2 %).
        let g = tightened_gap(Some(999.0), Some(1000.0), gap).unwrap();
        assert!((g - 1e-3).abs() < 1e-12, "{g}");
        // The gap already reaches a target 1 % below the start, a far tighter proof (0.01 %)
        // is not tried, a start below the target cannot reach it, and nothing to aim at.
        assert_eq!(tightened_gap(Some(990.0), Some(1000.0), gap), None);
        assert_eq!(tightened_gap(Some(999.9), Some(1000.0), gap), None);
        assert_eq!(tightened_gap(Some(1001.0), Some(1000.0), gap), None);
        assert_eq!(tightened_gap(None, Some(1000.0), gap), None);
        assert_eq!(tightened_gap(Some(999.0), None, gap), None);
    }
}
