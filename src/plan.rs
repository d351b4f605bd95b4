//! The whole job for one scenario, one stage after the other:
//!
//! validate (the budget as the scenario states it) → fit the risk ([`crate::risk`]) → analyse
//! ([`Analysis`]: reachable boxes, free space, exposure bounds, quick infeasibility checks) →
//! search ([`crate::search`]: build and solve one MILP per arrival step, or one for the whole
//! horizon) → extract the trajectory ([`crate::solution`]) → verify it ([`crate::verify`]) →
//! the [`Report`].

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use crate::analysis::Analysis;
use crate::report::{PlanStatus, Report};
use crate::risk::{RiskFunction, RiskTable, probability};
use crate::scenario::{Formulation, Scenario};
use crate::search::{self, Best};
use crate::solution::{self, ModelSize};
use crate::solver::{MilpSolver, SolveOptions, highs::Highs};
use crate::verify;

/// Options of one planning run; `None` takes the scenario's `[solver]` value.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    /// Wall-clock limit of the solve in seconds.
    pub time_limit_s: Option<f64>,
    /// Relative MIP gap.
    pub mip_rel_gap: Option<f64>,
    /// Solver threads (0 or 1: one thread, the deterministic default). With 2 or more the
    /// decomposed search solves two arrival steps at once, one thread each
    /// ([`MilpSolver::fork`]); the optimum is the same.
    pub threads: usize,
    /// Print the solver's log on stderr.
    pub log: bool,
    /// The solver's random seed (0 by default). Another seed gives another search tree to
    /// the same optimum: for measuring a change over several trees, since one tree misleads.
    pub random_seed: i32,
    /// Set to true from elsewhere (Ctrl-C) to stop the solve and keep its incumbent.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// The encoding (overrides `model.formulation`).
    pub formulation: Option<Formulation>,
    /// Leave out the grid-path exposure bounds and their inequalities in the decomposed
    /// search (an exact strengthening, on by default; off to measure what it brings).
    pub without_path_bounds: bool,
    /// Leave out the split binaries on each step's cell choice in the decomposed search
    /// (`model/splits.rs`: exact, on by default, smaller trees on grids with many cells per
    /// step; off to measure what they bring).
    pub without_cell_splits: bool,
    /// A trajectory feasible for the scenario to start from (a MIP start: a previous
    /// refinement or certificate round's plan, a neighbouring weight's). It settles one model
    /// at once and is the cutoff of the others, so it only saves time: the optimum is the
    /// same (up to the gap). Ignored where it is not a point of the model (e.g. it breaks a
    /// cap this scenario has).
    pub start: Option<crate::Trajectory>,
    /// Never hand a [`start`](PlanOptions::start) from one plan to the next in runs of many
    /// plans (refinement and certificate rounds, sweeps, fronts): to measure what the warm
    /// starts bring.
    pub without_warm_starts: bool,
    /// A table fitted earlier with the same fit on the same risk function (the previous
    /// certificate round's): cells with the same box keep its proven planes instead of being
    /// fitted again ([`RiskTable::from_scenario_reusing`]).
    pub earlier_table: Option<Arc<RiskTable>>,
    /// A moment the whole run (fit, analysis and search) must end by: the search's limit is
    /// then the lesser of `time_limit_s` and what is left after fitting (a caller with one
    /// budget for many runs, e.g. the certificate's rounds, need not guess the fitting time).
    pub finish_by: Option<Instant>,
    /// A level of J the caller needs the bound to reach (the certificate's (1 − TOL)·UB).
    /// Whenever the incumbent lies above it by less than the gap would give up (but not ten
    /// times less), the decomposed search settles its steps at the target instead
    /// ([`crate::solver::settling_level`]); if the final J lies that close, the bound is the
    /// target ([`Report::solved_to_gap`] the smaller gap): the same optimum, a tighter bound.
    pub bound_target: Option<f64>,
    /// With the optimistic fit, let the grid-path floors charge each grid cell the exact
    /// risk's proven least value where it lies above the planes' ([`RiskTable::floor_risk`]):
    /// the MILP is then a relaxation of the exact-risk problem, not of its own planes, and its
    /// optimum a tighter lower bound on the exact one (the certificate's rounds). Its objective
    /// may then exceed the planes' J of its trajectory. Ignored with other fits, terrain (no
    /// proven bound) and altitude layers.
    pub exact_floors: bool,
    /// Branch-and-bound nodes the searches before this one took on the same problem (a
    /// certificate's or a refinement's earlier rounds): counted toward the decomposed
    /// search's move to its finer floors, which, where they reach its threshold and the start
    /// is a point of the model, then comes before the first solve. The optimum is the same;
    /// the hard start's step is solved on the tighter floors.
    pub prior_nodes: u64,
}

impl PlanOptions {
    /// These options with `start` as the MIP start, unless warm starts are off.
    pub(crate) fn starting_from(&self, start: Option<&crate::Trajectory>) -> PlanOptions {
        PlanOptions {
            start: start.filter(|_| !self.without_warm_starts).cloned(),
            ..self.clone()
        }
    }
}

impl PlanOptions {
    /// The solver options of a run on `s`: these options where set, else the scenario's.
    pub(crate) fn solve_options(&self, s: &Scenario) -> SolveOptions {
        SolveOptions {
            time_limit_s: self.time_limit_s.unwrap_or(s.solver.time_limit_s),
            mip_rel_gap: self.mip_rel_gap.unwrap_or(s.solver.mip_rel_gap),
            threads: self.threads.max(1),
            log: self.log,
            initial_solution: None,
            interrupt: self.interrupt.clone(),
            random_seed: self.random_seed,
            objective_cutoff: None,
            shared_cutoff: None,
        }
    }
}

/// Plans a validated scenario with the default solver.
pub fn plan(scenario: &Scenario, options: &PlanOptions) -> Result<Report, crate::Error> {
    plan_with(scenario, options, &Highs)
}

/// The scenario with `objective.detection_probability_max` stated as the exposure budget
/// −ln(1 − p) on Σ g_t (borrowed as it is when there is nothing to restate).
fn with_effective_budget(scenario: &Scenario) -> std::borrow::Cow<'_, Scenario> {
    match probability::effective_exposure_budget(scenario) {
        Some(b) if scenario.objective.exposure_budget != Some(b) => {
            std::borrow::Cow::Owned(Scenario {
                objective: crate::scenario::Objective {
                    exposure_budget: Some(b),
                    ..scenario.objective.clone()
                },
                ..scenario.clone()
            })
        }
        _ => std::borrow::Cow::Borrowed(scenario),
    }
}

/// Planes on or below the exact risk over the box `centre` ± `tol` (the target's or a
/// waypoint's; padded to a metre a side) and every velocity the MILP may take (the speed
/// polygon's corners, with room for the solver's tolerances, as the heading cuts have it):
/// [`crate::risk::optimistic::box_planes`].
fn box_planes(
    s: &Scenario,
    detection: &RiskFunction,
    table: &RiskTable,
    [x, y]: [f64; 2],
    tol: f64,
) -> Vec<crate::risk::fit::Plane> {
    use crate::risk::optimistic;
    let (rx, ry) = table.bounds_km();
    let floor_tol = optimistic::REGION_REL_TOL * optimistic::region_scale(detection, rx, ry);
    optimistic::box_planes(
        detection,
        [x - tol, x + tol],
        [y - tol, y + tol],
        s.vehicle.v_max_kms(),
        s.vehicle.v_component_bound_kms() * (1.0 + 1e-6),
        floor_tol,
    )
}

/// Plans a validated scenario with a given solver.
pub fn plan_with(
    scenario: &Scenario,
    options: &PlanOptions,
    solver: &dyn MilpSolver,
) -> Result<Report, crate::Error> {
    // Validate: the budget in the one form the model reads.
    let scenario = &*with_effective_budget(scenario);
    let formulation = options.formulation.unwrap_or(scenario.model.formulation);
    let mut report = Report::unsolved(scenario, formulation);

    // Fit the risk.
    let fit_start = Instant::now();
    let detection = RiskFunction::from_scenario(scenario);
    if scenario.risk.fit == crate::scenario::FitKind::Optimistic
        && !crate::risk::optimistic::provable(&detection)
    {
        // Validation refuses such files; this catches a fit set after reading.
        return Err(crate::Error::Certify(
            crate::risk::optimistic::NOT_PROVABLE.into(),
        ));
    }
    let mut table =
        RiskTable::from_scenario_reusing(scenario, &detection, options.earlier_table.as_deref());
    // With terrain the masked risk has no box bound (`RiskModel::lower_bound`): nothing to add.
    if options.exact_floors
        && scenario.risk.fit == crate::scenario::FitKind::Optimistic
        && scenario.terrain.is_none()
        && table.layers.is_none()
    {
        table.arrival_planes = box_planes(
            scenario,
            &detection,
            &table,
            scenario.mission.target_km,
            scenario.mission.target_tolerance_km,
        );
        table.waypoint_planes = scenario
            .mission
            .waypoints
            .iter()
            .map(|w| box_planes(scenario, &detection, &table, w.position_km, w.tolerance_km))
            .collect();
        table.floor_risk = Some(detection.clone());
    }
    let table = Arc::new(table);
    let fit_error = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    report.build_time_s = fit_start.elapsed().as_secs_f64();
    report.fit_max_rel_error = fit_error.max_rel_error;
    if let Some(layers) = &table.layers {
        // Each layer's planes against the risk at its own altitude.
        for (k, t) in layers.iter().enumerate() {
            let at = RiskFunction::from_scenario(&scenario.at_layer(k));
            let e = t.fit_error(&at, scenario.vehicle.v_max_kms(), 7, 16);
            report.fit_max_rel_error = report.fit_max_rel_error.max(e.max_rel_error);
        }
        report.build_time_s = fit_start.elapsed().as_secs_f64();
    }
    report.table = Some(Arc::clone(&table));

    // Analyse, once for the pre-checks and the search. The grid-path bounds are wanted by a
    // budget, and by the decomposed search unless switched off or the exposure cannot change
    // the optimum (no risk weight, no budget): computed here, timed with the build.
    let analysis_start = Instant::now();
    let analysis = Analysis::of(scenario, &table);
    let budget = scenario.objective.exposure_budget.is_some();
    let path_bounds_in_search = formulation == Formulation::Decomposed
        && !options.without_path_bounds
        && (scenario.objective.mu_risk != 0.0 || budget);
    if budget || path_bounds_in_search {
        analysis.path_bounds();
    }
    report.build_time_s += analysis_start.elapsed().as_secs_f64();
    if let Some(cause) = analysis.obvious_infeasibility() {
        report.message = Some(cause);
        return Ok(report);
    }

    if table.layers.is_some() && formulation == Formulation::Paper {
        return Err(crate::Error::Scenario(crate::ScenarioError::Invalid {
            source_name: scenario.display_name().to_string(),
            field: "model.formulation".into(),
            value: "\"paper\"".into(),
            expected: "\"decomposed\" or \"canonical\" with altitude_mode = \"layers\" (the paper's cell encoding has no layers)".into(),
        }));
    }

    // Search.
    let mut base = options.solve_options(scenario);
    if let Some(end) = options.finish_by {
        let left_s = end.saturating_duration_since(Instant::now()).as_secs_f64();
        base.time_limit_s = base.time_limit_s.min(left_s);
    }
    let start = options.start.as_ref();
    let found = match formulation {
        Formulation::Decomposed => search::decomposed(
            &analysis,
            &base,
            solver,
            search::Strengthenings {
                path_bounds: path_bounds_in_search,
                cell_splits: !options.without_cell_splits,
            },
            start,
            options.bound_target,
            options.prior_nodes,
        )?,
        Formulation::Canonical => search::single(&analysis, false, &base, solver, start)?,
        Formulation::Paper => search::single(&analysis, true, &base, solver, start)?,
    };
    report.status = found.status;
    report.message = found.message;
    report.nodes = found.nodes;
    report.solve_time_s = found.solve_time_s;
    report.build_time_s += found.build_time_s;
    report.subproblems = found.subproblems;
    report.best_bound = found.best_bound;
    report.solved_to_gap = Some(found.mip_rel_gap);
    if report.status == PlanStatus::Infeasible {
        let message = search::explain_infeasible(&analysis, &base, solver, &mut report)?;
        report.message = Some(message);
    }

    // Extract, verify, report.
    match found.best {
        Some(best) => record_best(&mut report, best, &analysis, &detection),
        None => {
            if let Some(last) = report.subproblems.last() {
                report.model = last.model;
            }
        }
    }
    Ok(report)
}

/// Reads the best point back as a trajectory, with its figures and the verifier's verdict.
fn record_best(report: &mut Report, best: Best, analysis: &Analysis, detection: &RiskFunction) {
    let scenario = analysis.scenario();
    report.model = ModelSize::of(&best.built);
    let extracted = solution::extract(&best.built.layout, &best.values, scenario.time.dt_s);
    report.objective = Some(best.objective);
    report.mip_gap = report
        .best_bound
        .map(|b| ((best.objective - b) / best.objective.abs().max(1e-12)).max(0.0));
    report.exposure = Some(if analysis.table().layers.is_some() {
        solution::layered_exposure_figures(
            scenario,
            &extracted.trajectory,
            &extracted.cells,
            analysis.table(),
        )
    } else {
        solution::exposure_figures(
            &extracted.trajectory,
            &extracted.cells,
            analysis.table(),
            detection,
        )
    });
    report.verification = Some(verify::verify(scenario, &extracted.trajectory));
    report.trajectory = Some(extracted.trajectory);
    report.cells = extracted.cells;
    if let Some(doubt) = objective_doubt(scenario, analysis.table(), report) {
        report.message = Some(match report.message.take() {
            Some(m) => format!("{m}; {doubt}"),
            None => doubt,
        });
    }
}

/// Where the solver's J is not its trajectory's value on the fitted planes, μ1·t + μ2·E_L, by
/// more than 1e-6 of it (1e-6 absolute below 1): why, in words. The two agree on every
/// well-scaled model (the exposure column at its least, e_t = max(0, D_L)·Δt, at any point a
/// solver returns as a leaf's optimum); a difference means the model was too badly scaled for the solver's tolerances and
/// its optimum is in doubt (docs/results.md, "the exposure unit"). A J above the value only
/// counts for an optimal plan: an incumbent left at a time limit may keep slack in e_t, and a
/// certificate round's exact floors (`RiskTable::floor_risk`: the arrival and waypoint planes,
/// the path rows on the exact risk) lift the exposure above the planes by design. Not with
/// radial wedges, whose range term the model may charge at a range beyond the true one (less
/// than E_L counts).
fn objective_doubt(s: &Scenario, table: &RiskTable, report: &Report) -> Option<String> {
    if table.radial.is_some() {
        return None;
    }
    let j = report.objective?;
    let value =
        solution::linear_objective(s, report.trajectory.as_ref()?, report.exposure.as_ref()?);
    let tol = 1e-6 * value.abs().max(1.0);
    let above_counts = report.status == PlanStatus::Optimal && table.floor_risk.is_none();
    let doubted = j < value - tol || (above_counts && j > value + tol);
    doubted.then(|| {
        format!(
            "the solver's J = {j:.6} is not its trajectory's value on the fitted planes, {value:.6} \
             (μ1·t + μ2·E_L): the model was too badly scaled for the solver's tolerances, so the \
             trajectory is verified but its optimality is in doubt"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper scenario's J is its trajectory's value; a J 1e-4 below it is doubted, one
    /// above it only for an optimal plan.
    #[test]
    fn a_j_that_is_not_its_trajectorys_value_is_doubted() {
        let s = Scenario::paper_fig6();
        let mut r = plan(&s, &PlanOptions::default()).expect("plans");
        assert!(r.message.is_none(), "{:?}", r.message);
        let table = r.table.clone().expect("the fitted table");
        assert_eq!(objective_doubt(&s, &table, &r), None);
        let j = r.objective.unwrap();
        r.objective = Some(j * (1.0 - 1e-4));
        let doubt = objective_doubt(&s, &table, &r).expect("doubted");
        assert!(doubt.contains("optimality is in doubt"), "{doubt}");
        // Above the value: doubted when optimal, not for an incumbent left at a limit.
        r.objective = Some(j * (1.0 + 1e-4));
        assert!(objective_doubt(&s, &table, &r).is_some());
        // With the exact floors (a certificate's round) the exposure may lie above the planes
        // by design: above is no doubt, below still is.
        let mut floored = (*table).clone();
        floored.floor_risk = Some(RiskFunction::from_scenario(&s));
        assert_eq!(objective_doubt(&s, &floored, &r), None);
        r.objective = Some(j * (1.0 - 1e-4));
        assert!(objective_doubt(&s, &floored, &r).is_some());
        r.objective = Some(j * (1.0 + 1e-4));
        r.status = PlanStatus::TimeLimit;
        assert_eq!(objective_doubt(&s, &table, &r), None);
    }
}
