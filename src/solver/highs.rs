//! HiGHS through the `highs` crate, with the C API (`highs-sys`) for what the crate does not
//! wrap: row and column names, the interrupt callback and solver info values.
//!
//! Known pitfalls handled here: HiGHS's own `time_limit` is not always honoured inside long
//! node LPs, so a callback checks the wall clock (and the interrupt flag) and sets
//! `user_interrupt`, which keeps the incumbent; the model status is read through the C API
//! because the crate's enum panics on statuses it does not know; `try_solve` is used, never
//! the panicking calls.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use highs::{ColProblem, Model, Sense};
use highs_sys as ffi;

use super::{
    Incumbent, InfeasibleSubset, MilpSolver, Outcome, SolveOptions, SolveResult, SolveStats,
    SolverError,
};
use crate::model::Milp;

/// The values of HiGHS's `kHighsCallback*` constants (highs_c_api.h, HiGHS 1.16).
const CALLBACK_LOGGING: c_int = 0;
const CALLBACK_SIMPLEX_INTERRUPT: c_int = 1;
const CALLBACK_IPM_INTERRUPT: c_int = 2;
const CALLBACK_MIP_INTERRUPT: c_int = 6;

/// `kHighsIisStrategyFromLpRowPriority` (highs_c_api.h): an IIS from the LP by the
/// elasticity filter, reduced to an irreducible one, preferring to keep rows over bounds.
const IIS_STRATEGY_FROM_LP_ROW_PRIORITY: i32 = 6;

/// `kHighsIisStatusInConflict`: the row or column is in the irreducible subset.
const IIS_STATUS_IN_CONFLICT: ffi::HighsInt = 1;

/// How long past the time limit the guard waits for HiGHS to stop by itself, seconds.
const GUARD_MARGIN_S: f64 = 0.05;

/// The HiGHS backend.
#[derive(Debug, Clone, Copy, Default)]
pub struct Highs;

/// What the callback needs: the clock, the limit and the outside interrupt.
struct Guard {
    start: Instant,
    limit_s: f64,
    interrupt: Option<Arc<AtomicBool>>,
    log: bool,
    stopped_for_time: AtomicBool,
    stopped_for_interrupt: AtomicBool,
    /// The bound another solve's incumbent sets, and the group's halt ([`super::SharedCutoff`]).
    shared_cutoff: Option<super::SharedCutoff>,
    /// The MIP's bound reached the shared cutoff: nothing better than it exists here.
    stopped_for_cutoff: AtomicBool,
    /// The MIP's dual bound while no node had been searched (f64 bits; NaN until seen): at
    /// the last such callback, the root's bound after HiGHS's cuts.
    root_bound_bits: AtomicU64,
}

unsafe extern "C" fn on_callback(
    kind: c_int,
    message: *const c_char,
    out: *const ffi::HighsCallbackDataOut,
    data_in: *mut ffi::HighsCallbackDataIn,
    user: *mut c_void,
) {
    // SAFETY: `user` is the `Guard` passed to Highs_setCallback, alive for the whole run.
    let guard = unsafe { &*(user as *const Guard) };
    if kind == CALLBACK_LOGGING {
        if guard.log && !message.is_null() {
            // SAFETY: HiGHS passes a NUL-terminated log line.
            let text = unsafe { CStr::from_ptr(message) }.to_string_lossy();
            eprint!("{text}");
        }
        return;
    }
    let mut cut_off = false;
    if kind == CALLBACK_MIP_INTERRUPT && !out.is_null() {
        // SAFETY: HiGHS fills the output struct before a MIP interrupt callback.
        let (nodes, bound, own) = unsafe {
            (
                (*out).mip_node_count,
                (*out).mip_dual_bound,
                (*out).mip_primal_bound,
            )
        };
        if nodes == 0 && bound.is_finite() {
            guard
                .root_bound_bits
                .store(bound.to_bits(), Ordering::Relaxed);
        }
        cut_off = bound.is_finite()
            && guard
                .shared_cutoff
                .as_ref()
                .is_some_and(|c| c.is_reached_by(bound, own));
    }
    if data_in.is_null() {
        return;
    }
    if cut_off {
        guard.stopped_for_cutoff.store(true, Ordering::Relaxed);
        // SAFETY: HiGHS hands a valid, writable input struct to interrupt callbacks.
        unsafe { (*data_in).user_interrupt = 1 };
        return;
    }
    let interrupted = guard
        .interrupt
        .as_ref()
        .is_some_and(|f| f.load(Ordering::Relaxed))
        || guard.shared_cutoff.as_ref().is_some_and(|c| c.halted());
    let late = guard.start.elapsed().as_secs_f64() > guard.limit_s + GUARD_MARGIN_S;
    if interrupted {
        guard.stopped_for_interrupt.store(true, Ordering::Relaxed);
    } else if late {
        guard.stopped_for_time.store(true, Ordering::Relaxed);
    }
    if interrupted || late {
        // SAFETY: HiGHS hands a valid, writable input struct to interrupt callbacks.
        unsafe { (*data_in).user_interrupt = 1 };
    }
}

thread_local! {
    /// The `threads` option this OS thread's HiGHS scheduler was started with, once a solve
    /// has started it.
    static SCHEDULER_THREADS: std::cell::Cell<Option<i32>> = const { std::cell::Cell::new(None) };
}

/// HiGHS keeps one task scheduler per OS thread, sized by the `threads` option of the
/// thread's first run, and refuses a run asking for another size ("the scheduler has already
/// been initialized", a bare `run: Error` to the caller) until it is reset. A process may ask
/// for both (the decomposed search's solves take one thread each with `--threads 2`; the
/// benchmark's canonical runs then take two): reset the scheduler when the size changes.
/// Only this thread's scheduler is touched, and no run is in progress on this thread here.
fn use_scheduler_of(threads: i32) {
    SCHEDULER_THREADS.with(|size| {
        if size.get().is_some_and(|n| n != threads) {
            // SAFETY: called on the scheduler's own thread, between runs (see above).
            unsafe { ffi::Highs_resetThreadScheduler(1) };
        }
        size.set(Some(threads));
    });
}

fn check(status: ffi::HighsInt, what: &str) -> Result<(), SolverError> {
    if status == ffi::STATUS_ERROR {
        Err(SolverError::Rejected(format!("{what} failed")))
    } else {
        Ok(())
    }
}

fn set_option<V: highs::HighsOptionValue>(
    model: &mut Model,
    name: &str,
    value: V,
) -> Result<(), SolverError> {
    model
        .try_set_option(name, value)
        .map_err(|_| SolverError::Rejected(format!("option {name}")))
}

fn double_info(ptr: *const c_void, name: &CStr) -> Option<f64> {
    let mut value = 0.0;
    // SAFETY: `ptr` is a live Highs instance and `name` a NUL-terminated info key.
    let status = unsafe { ffi::Highs_getDoubleInfoValue(ptr, name.as_ptr(), &mut value) };
    (status == ffi::STATUS_OK && value.is_finite() && value.abs() < 1e30).then_some(value)
}

fn int_info(ptr: *const c_void, name: &CStr) -> Option<ffi::HighsInt> {
    let mut value: ffi::HighsInt = 0;
    // SAFETY: as above.
    let status = unsafe { ffi::Highs_getIntInfoValue(ptr, name.as_ptr(), &mut value) };
    (status == ffi::STATUS_OK).then_some(value)
}

fn int64_info(ptr: *const c_void, name: &CStr) -> Option<i64> {
    let mut value: i64 = 0;
    // SAFETY: as above.
    let status = unsafe { ffi::Highs_getInt64InfoValue(ptr, name.as_ptr(), &mut value) };
    (status == ffi::STATUS_OK).then_some(value)
}

/// A C string from one of our names (which never hold NUL).
fn c_name(name: &str) -> CString {
    CString::new(name.replace('\0', "?")).expect("NUL bytes were replaced")
}

impl Highs {
    /// Loads a MILP into a HiGHS instance with names and options, ready to run.
    fn load(milp: &Milp, options: &SolveOptions) -> Result<Model, SolverError> {
        let mut problem = ColProblem::default();
        let rows: Vec<highs::Row> = milp
            .rows
            .iter()
            .map(|r| problem.add_row(r.lower..=r.upper))
            .collect();
        let mut per_column: Vec<Vec<(highs::Row, f64)>> = vec![Vec::new(); milp.columns.len()];
        for (i, r) in milp.rows.iter().enumerate() {
            for (v, c) in &r.terms {
                per_column[v.0].push((rows[i], *c));
            }
        }
        for (c, factors) in milp.columns.iter().zip(per_column) {
            problem.add_column_with_integrality(c.cost, c.lower..=c.upper, factors, c.integer);
        }
        let mut model = problem
            .try_optimise(Sense::Minimise)
            .map_err(|s| SolverError::Rejected(format!("{s:?}")))?;
        let ptr = model.as_mut_ptr();
        for (i, r) in milp.rows.iter().enumerate() {
            // SAFETY: live instance, row index in range, NUL-terminated name.
            check(
                unsafe {
                    ffi::Highs_passRowName(ptr, i as ffi::HighsInt, c_name(&r.name).as_ptr())
                },
                "passRowName",
            )?;
        }
        for (i, c) in milp.columns.iter().enumerate() {
            // SAFETY: as above, for columns.
            check(
                unsafe {
                    ffi::Highs_passColName(ptr, i as ffi::HighsInt, c_name(&c.name).as_ptr())
                },
                "passColName",
            )?;
        }
        set_option(&mut model, "time_limit", options.time_limit_s)?;
        set_option(&mut model, "mip_rel_gap", options.mip_rel_gap)?;
        let threads = options.threads.max(1) as i32;
        use_scheduler_of(threads);
        set_option(&mut model, "threads", threads)?;
        set_option(&mut model, "random_seed", options.random_seed)?;
        // Rows are scaled to O(1) (see model::formulation); 1e-7 on them is 0.1 mm and a
        // relative 1e-7 on the limits, ten times inside the verifier's tolerances.
        set_option(&mut model, "mip_feasibility_tolerance", 1e-7)?;
        // RINS and RENS sub-MIPs took half the time of the fixed-arrival models and found
        // nothing the tree search did not (paper scenario at μ2 = 2.7e4: 2.3 of 3.9 s in
        // 39 sub-MIPs); without them it solved 2-4× faster on the benchmark's
        // scenarios (benches/README.md). The optimum is the same either way.
        set_option(&mut model, "mip_heuristic_run_rins", false)?;
        set_option(&mut model, "mip_heuristic_run_rens", false)?;
        set_option(&mut model, "output_flag", options.log)?;
        set_option(&mut model, "log_to_console", false)?;
        if let Some(cutoff) = options.objective_cutoff {
            // HiGHS takes it as the MIP's initial upper limit.
            set_option(&mut model, "objective_bound", cutoff)?;
        }
        if let Some(start) = &options.initial_solution {
            model
                .try_set_solution(Some(start), None, None, None)
                .map_err(|s| SolverError::Rejected(format!("initial solution: {s:?}")))?;
        }
        Ok(model)
    }
}

/// The model's size after HiGHS's MIP presolve, by running the presolve once more on a
/// solved instance (the run itself does not keep its presolved model: after a MIP run
/// `Highs_getPresolvedNumRow` and `Highs_getPresolvedNumCol` return 0). Callbacks are stopped
/// and the time limit lifted first so that neither cuts the presolve short. `None` when the
/// presolve fails or proves the model infeasible (HiGHS then keeps no presolved model).
/// The figures are those of the first presolve; the MIP solver may restart and presolve
/// further during the run.
fn presolve_again(ptr: *mut c_void) -> Option<(usize, usize)> {
    // SAFETY: live instance; the callback kinds are valid; the option name is NUL-terminated.
    unsafe {
        for kind in [
            CALLBACK_LOGGING,
            CALLBACK_SIMPLEX_INTERRUPT,
            CALLBACK_IPM_INTERRUPT,
            CALLBACK_MIP_INTERRUPT,
        ] {
            ffi::Highs_stopCallback(ptr, kind);
        }
        if ffi::Highs_setDoubleOptionValue(ptr, c"time_limit".as_ptr(), f64::INFINITY)
            == ffi::STATUS_ERROR
        {
            return None;
        }
        if ffi::Highs_presolve(ptr) != ffi::STATUS_OK {
            return None;
        }
        let rows = ffi::Highs_getPresolvedNumRow(ptr).max(0) as usize;
        let columns = ffi::Highs_getPresolvedNumCol(ptr).max(0) as usize;
        let status = ffi::Highs_getModelStatus(ptr);
        let proven_infeasible = status == ffi::MODEL_STATUS_INFEASIBLE
            || status == ffi::MODEL_STATUS_UNBOUNDED_OR_INFEASIBLE;
        // An empty presolved model is genuine only when presolve solved the model outright.
        (!(proven_infeasible && rows == 0 && columns == 0)).then_some((rows, columns))
    }
}

impl Highs {
    /// As [`MilpSolver::solve`], and then presolves the model once more to fill
    /// [`SolveStats::presolved_rows`] and [`SolveStats::presolved_columns`]. The extra presolve
    /// runs after the clock has stopped: it is not in [`SolveStats::time_s`], but it does take
    /// wall-clock time (typically a few per cent of the solve).
    pub fn solve_with_presolve_figures(
        &self,
        milp: &Milp,
        options: &SolveOptions,
    ) -> Result<SolveResult, SolverError> {
        self.run(milp, options, true)
    }

    /// The size of `milp` after HiGHS's MIP presolve under `options`, without solving it:
    /// the same figures as [`Highs::solve_with_presolve_figures`], for a model solved
    /// elsewhere (so that the presolve's time falls outside that solve and its time limit).
    pub fn presolved_size(
        &self,
        milp: &Milp,
        options: &SolveOptions,
    ) -> Result<Option<(usize, usize)>, SolverError> {
        let mut model = Highs::load(milp, options)?;
        Ok(presolve_again(model.as_mut_ptr()))
    }

    fn run(
        &self,
        milp: &Milp,
        options: &SolveOptions,
        presolve_figures: bool,
    ) -> Result<SolveResult, SolverError> {
        let start = Instant::now();
        let mut model = Highs::load(milp, options)?;
        let guard = Box::new(Guard {
            start,
            limit_s: options.time_limit_s,
            interrupt: options.interrupt.clone(),
            log: options.log,
            stopped_for_time: AtomicBool::new(false),
            stopped_for_interrupt: AtomicBool::new(false),
            shared_cutoff: options.shared_cutoff.clone(),
            stopped_for_cutoff: AtomicBool::new(false),
            root_bound_bits: AtomicU64::new(f64::NAN.to_bits()),
        });
        let ptr = model.as_mut_ptr();
        let guard_ptr = &*guard as *const Guard as *mut c_void;
        // SAFETY: the guard outlives the run (it is dropped at the end of this function).
        unsafe {
            check(
                ffi::Highs_setCallback(ptr, Some(on_callback), guard_ptr),
                "setCallback",
            )?;
            for kind in [
                CALLBACK_LOGGING,
                CALLBACK_SIMPLEX_INTERRUPT,
                CALLBACK_IPM_INTERRUPT,
                CALLBACK_MIP_INTERRUPT,
            ] {
                check(ffi::Highs_startCallback(ptr, kind), "startCallback")?;
            }
        }
        let mut solved = model
            .try_solve()
            .map_err(|s| SolverError::Rejected(format!("run: {s:?}")))?;
        let time_s = start.elapsed().as_secs_f64();
        let ptr = solved.as_mut_ptr();
        // SAFETY: live instance.
        let status = unsafe { ffi::Highs_getModelStatus(ptr) };
        let feasible =
            int_info(ptr, c"primal_solution_status") == Some(ffi::SOLUTION_STATUS_FEASIBLE);
        let incumbent = feasible.then(|| Incumbent {
            values: solved.get_solution().columns().to_vec(),
            // SAFETY: live instance.
            objective: unsafe { ffi::Highs_getObjectiveValue(ptr) },
        });
        let mut stats = SolveStats {
            time_s,
            nodes: int64_info(ptr, c"mip_node_count").unwrap_or(0).max(0) as u64,
            best_bound: double_info(ptr, c"mip_dual_bound"),
            mip_gap: if feasible {
                double_info(ptr, c"mip_gap")
            } else {
                None
            },
            presolved_rows: None,
            presolved_columns: None,
            root_bound: Some(f64::from_bits(
                guard.root_bound_bits.load(Ordering::Relaxed),
            ))
            .filter(|b| b.is_finite()),
        };
        let outcome = match status {
            ffi::MODEL_STATUS_OPTIMAL => match incumbent {
                Some(i) => Outcome::Optimal(i),
                None => Outcome::Failed("optimal status without a solution".into()),
            },
            ffi::MODEL_STATUS_INFEASIBLE => Outcome::Infeasible,
            ffi::MODEL_STATUS_UNBOUNDED | ffi::MODEL_STATUS_UNBOUNDED_OR_INFEASIBLE => {
                Outcome::Unbounded
            }
            ffi::MODEL_STATUS_REACHED_TIME_LIMIT => Outcome::TimeLimit(incumbent),
            ffi::MODEL_STATUS_REACHED_INTERRUPT | ffi::MODEL_STATUS_HIGHS_INTERRUPT => {
                if guard.stopped_for_cutoff.load(Ordering::Relaxed) {
                    // Settled at the level of its own incumbent where that is the best: the
                    // incumbent is the answer, as at HiGHS's own gap. Else, as with a static
                    // cutoff: no point better than the group's best.
                    let group_best = options.shared_cutoff.as_ref().map(|c| (c.best(), c.offset));
                    match (incumbent, group_best) {
                        (Some(i), Some((best, offset))) if i.objective + offset < best => {
                            Outcome::Optimal(i)
                        }
                        _ => Outcome::Infeasible,
                    }
                } else if guard.stopped_for_interrupt.load(Ordering::Relaxed) {
                    Outcome::Interrupted(incumbent)
                } else {
                    Outcome::TimeLimit(incumbent)
                }
            }
            other => Outcome::Failed(format!("HiGHS model status {other}")),
        };
        if presolve_figures && let Some((rows, columns)) = presolve_again(ptr) {
            stats.presolved_rows = Some(rows);
            stats.presolved_columns = Some(columns);
        }
        drop(solved);
        drop(guard);
        Ok(SolveResult { outcome, stats })
    }
}

impl MilpSolver for Highs {
    fn solve(&self, milp: &Milp, options: &SolveOptions) -> Result<SolveResult, SolverError> {
        self.run(milp, options, false)
    }

    /// HiGHS instances are independent: two solve at once on two threads (each with its own
    /// `threads` option; the arrival-step search gives each one thread).
    fn fork(&self) -> Option<Box<dyn MilpSolver + Send>> {
        Some(Box::new(Highs))
    }

    /// HiGHS's `Highs_getIis` on the LP relaxation: the model is loaded with every column
    /// continuous, so that HiGHS solves an LP (not the MIP) and, if that LP is infeasible,
    /// runs its elasticity filter and deletion pass. Only rows and columns whose IIS status
    /// is "in conflict" are returned: a subset HiGHS could not make irreducible (its time ran
    /// out) is reported as none rather than passed off as one.
    fn infeasible_subset(
        &self,
        milp: &Milp,
        options: &SolveOptions,
    ) -> Result<Option<InfeasibleSubset>, SolverError> {
        let mut relaxed = milp.clone();
        for c in &mut relaxed.columns {
            c.integer = false;
        }
        let quiet = SolveOptions {
            initial_solution: None,
            objective_cutoff: None,
            ..options.clone()
        };
        let mut model = Highs::load(&relaxed, &quiet)?;
        set_option(
            &mut model,
            "iis_strategy",
            IIS_STRATEGY_FROM_LP_ROW_PRIORITY,
        )?;
        set_option(&mut model, "iis_time_limit", options.time_limit_s)?;
        let (num_col, num_row) = (milp.columns.len(), milp.rows.len());
        let mut iis_num_col: ffi::HighsInt = 0;
        let mut iis_num_row: ffi::HighsInt = 0;
        let mut col_index = vec![0 as ffi::HighsInt; num_col.max(1)];
        let mut row_index = vec![0 as ffi::HighsInt; num_row.max(1)];
        let mut col_bound = vec![0 as ffi::HighsInt; num_col.max(1)];
        let mut row_bound = vec![0 as ffi::HighsInt; num_row.max(1)];
        let mut col_status = vec![0 as ffi::HighsInt; num_col.max(1)];
        let mut row_status = vec![0 as ffi::HighsInt; num_row.max(1)];
        // SAFETY: live instance; every array holds at least as many entries as the model
        // has columns or rows, the most HiGHS writes.
        let status = unsafe {
            ffi::Highs_getIis(
                model.as_mut_ptr(),
                &mut iis_num_col,
                &mut iis_num_row,
                col_index.as_mut_ptr(),
                row_index.as_mut_ptr(),
                col_bound.as_mut_ptr(),
                row_bound.as_mut_ptr(),
                col_status.as_mut_ptr(),
                row_status.as_mut_ptr(),
            )
        };
        if status == ffi::STATUS_ERROR || iis_num_row + iis_num_col == 0 {
            return Ok(None);
        }
        let in_conflict = |status: &[ffi::HighsInt], n: usize| -> Vec<usize> {
            (0..n)
                .filter(|&i| status[i] == IIS_STATUS_IN_CONFLICT)
                .collect()
        };
        let subset = InfeasibleSubset {
            rows: in_conflict(&row_status, num_row),
            columns: in_conflict(&col_status, num_col),
        };
        Ok((!subset.rows.is_empty() || !subset.columns.is_empty()).then_some(subset))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Milp;

    /// max x + y s.t. x + 2y ≤ 4, 3x + y ≤ 6, x, y ∈ {0..3} integer: the LP optimum is
    /// (1.6, 1.2) with 2.8; the integer optimum is 2, e.g. (1, 1).
    #[test]
    fn small_integer_program_is_optimal() {
        let mut m = Milp::default();
        let x = m.integer("x".into(), 0.0, 3.0);
        let y = m.integer("y".into(), 0.0, 3.0);
        m.add_cost(x, -1.0);
        m.add_cost(y, -1.0);
        m.row("a".into(), f64::NEG_INFINITY, vec![(x, 1.0), (y, 2.0)], 4.0);
        m.row("b".into(), f64::NEG_INFINITY, vec![(x, 3.0), (y, 1.0)], 6.0);
        let r = Highs.solve(&m, &SolveOptions::default()).unwrap();
        match r.outcome {
            Outcome::Optimal(i) => assert!((i.objective + 2.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
    }

    /// x + y + z ≥ 1.5 with x = y fixed by a row and z ≤ 0: presolve removes rows and
    /// columns, and the run alone does not report the presolved size.
    #[test]
    fn presolve_figures_come_from_a_second_presolve() {
        let mut m = Milp::default();
        let x = m.binary("x".into());
        let y = m.binary("y".into());
        let z = m.integer("z".into(), 0.0, 0.0);
        let w = m.integer("w".into(), 0.0, 5.0);
        m.add_cost(x, 1.0);
        m.add_cost(y, 2.0);
        m.add_cost(w, 1.0);
        m.row("eq".into(), 0.0, vec![(x, 1.0), (y, -1.0)], 0.0);
        m.row(
            "cover".into(),
            1.5,
            vec![(x, 1.0), (y, 1.0), (z, 1.0)],
            f64::INFINITY,
        );
        m.row("w".into(), 1.0, vec![(w, 1.0), (x, 1.0)], f64::INFINITY);
        let plain = Highs.solve(&m, &SolveOptions::default()).unwrap();
        assert_eq!(plain.stats.presolved_rows, None);
        let r = Highs
            .solve_with_presolve_figures(&m, &SolveOptions::default())
            .unwrap();
        assert_eq!(r.outcome, plain.outcome);
        let alone = Highs.presolved_size(&m, &SolveOptions::default()).unwrap();
        assert_eq!(alone, r.stats.presolved_rows.zip(r.stats.presolved_columns));
        let (rows, columns) = (
            r.stats.presolved_rows.unwrap(),
            r.stats.presolved_columns.unwrap(),
        );
        assert!(rows <= 3 && columns <= 4, "{rows} rows, {columns} columns");
        assert!(rows < 3 || columns < 4, "presolve removed nothing");
    }

    #[test]
    fn infeasible_is_reported_as_such() {
        let mut m = Milp::default();
        let x = m.binary("x".into());
        m.row("r".into(), 2.0, vec![(x, 1.0)], 3.0);
        let r = Highs.solve(&m, &SolveOptions::default()).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible);
    }

    /// x + y ≥ 3 with x, y ≤ 1 is infeasible through the row and both upper bounds; the
    /// unrelated row z ≤ 5 is not in the subset.
    #[test]
    fn an_infeasible_relaxation_gives_its_irreducible_subset() {
        let mut m = Milp::default();
        let x = m.binary("x".into());
        let y = m.binary("y".into());
        let z = m.integer("z".into(), 0.0, 10.0);
        m.row("free".into(), f64::NEG_INFINITY, vec![(z, 1.0)], 5.0);
        m.row("cover".into(), 3.0, vec![(x, 1.0), (y, 1.0)], f64::INFINITY);
        let subset = Highs
            .infeasible_subset(&m, &SolveOptions::default())
            .unwrap()
            .expect("an LP-infeasible model has an IIS");
        assert_eq!(subset.rows, vec![1]);
        assert_eq!(subset.columns, vec![0, 1]);
    }

    /// 2x = 1 with x binary is infeasible only through integrality: the relaxation is
    /// feasible, so there is no subset to report.
    #[test]
    fn an_integer_only_conflict_has_no_relaxation_subset() {
        let mut m = Milp::default();
        let x = m.binary("x".into());
        m.row("half".into(), 1.0, vec![(x, 2.0)], 1.0);
        assert_eq!(
            Highs.solve(&m, &SolveOptions::default()).unwrap().outcome,
            Outcome::Infeasible
        );
        assert_eq!(
            Highs
                .infeasible_subset(&m, &SolveOptions::default())
                .unwrap(),
            None
        );
    }

    #[test]
    fn an_interrupt_set_before_the_run_stops_it() {
        let m = knapsack();
        let flag = Arc::new(AtomicBool::new(true));
        let opts = SolveOptions {
            interrupt: Some(flag),
            ..SolveOptions::default()
        };
        let r = Highs.solve(&m, &opts).unwrap();
        assert!(
            matches!(r.outcome, Outcome::Interrupted(_)),
            "{:?}",
            r.outcome
        );
    }

    /// A knapsack big enough that presolve alone does not finish it: max Σ w_i b_i over 60
    /// binaries under one cap.
    fn knapsack() -> Milp {
        let mut m = Milp::default();
        let vars: Vec<_> = (0..60).map(|i| m.binary(format!("b{i}"))).collect();
        for (i, v) in vars.iter().enumerate() {
            m.add_cost(*v, -((i * 37 % 101) as f64 + 1.0));
        }
        let terms = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (*v, (i * 53 % 97) as f64 + 3.0))
            .collect();
        m.row("cap".into(), f64::NEG_INFINITY, terms, 500.5);
        m
    }

    #[test]
    fn a_shared_cutoff_below_the_optimum_ends_the_solve_as_nothing_better() {
        let m = knapsack();
        let optimum = match Highs.solve(&m, &SolveOptions::default()).unwrap().outcome {
            Outcome::Optimal(i) => i.objective,
            other => panic!("{other:?}"),
        };
        // Another solve of the group (in its terms, offset 10 from this model's) already
        // has a point better than anything here.
        let group = super::super::SharedCutoff::new(1e-6, None);
        group.offer(optimum + 10.0 - 1.0);
        let opts = SolveOptions {
            shared_cutoff: Some(group.for_model(10.0)),
            ..SolveOptions::default()
        };
        let r = Highs.solve(&m, &opts).unwrap();
        assert_eq!(r.outcome, Outcome::Infeasible);
        // Above the optimum the cutoff leaves the solve alone.
        let group = super::super::SharedCutoff::new(1e-6, None);
        group.offer(optimum + 10.0 + 1.0);
        let opts = SolveOptions {
            shared_cutoff: Some(group.for_model(10.0)),
            ..SolveOptions::default()
        };
        match Highs.solve(&m, &opts).unwrap().outcome {
            Outcome::Optimal(i) => assert!((i.objective - optimum).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_halted_group_interrupts_its_solves() {
        let group = super::super::SharedCutoff::new(1e-6, None);
        group.halt();
        let opts = SolveOptions {
            shared_cutoff: Some(group),
            ..SolveOptions::default()
        };
        let r = Highs.solve(&knapsack(), &opts).unwrap();
        assert!(
            matches!(r.outcome, Outcome::Interrupted(_)),
            "{:?}",
            r.outcome
        );
    }

    #[test]
    fn one_thread_may_solve_with_different_thread_counts_in_turn() {
        let m = knapsack();
        let mut objectives = Vec::new();
        for threads in [1, 2, 1] {
            let opts = SolveOptions {
                threads,
                ..SolveOptions::default()
            };
            match Highs.solve(&m, &opts).unwrap().outcome {
                Outcome::Optimal(i) => objectives.push(i.objective),
                other => panic!("threads = {threads}: {other:?}"),
            }
        }
        assert!(objectives.iter().all(|o| (o - objectives[0]).abs() < 1e-6));
    }
}
