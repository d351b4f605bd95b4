//! The whole job for one scenario: fit the risk, build the model, look for obvious causes of
//! infeasibility, solve, read the trajectory back, compute its figures and verify it.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use crate::model::bounds::Reach;
use crate::model::path_cuts::PathBounds;
use crate::model::{self, BuildOptions, ProvenInfeasible, diagnose};
use crate::risk::{RiskFunction, RiskTable, probability};
use crate::scenario::{Formulation, Scenario};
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
    /// The encoding (overrides `model.formulation`).
    pub formulation: Option<Formulation>,
    /// Leave out the grid-path exposure bounds and their inequalities in the decomposed
    /// search (an exact strengthening, on by default; off to measure what it brings).
    pub without_path_bounds: bool,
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

/// Plans a validated scenario with the default solver.
pub fn plan(scenario: &Scenario, options: &PlanOptions) -> Result<Report, crate::Error> {
    plan_with(scenario, options, &Highs)
}

/// The best point found so far, in the model it belongs to.
struct Best {
    objective: f64,
    built: model::Built,
    values: Vec<f64>,
}

/// What a search over one or more MILPs found.
struct Search {
    status: PlanStatus,
    message: Option<String>,
    best: Option<Best>,
    best_bound: Option<f64>,
    nodes: u64,
    solve_time_s: f64,
    build_time_s: f64,
    subproblems: Vec<Subproblem>,
    /// Whether the last solve that stopped the search reported a bound.
    subproblem_bound_given: bool,
}

impl Search {
    fn new() -> Search {
        Search {
            status: PlanStatus::Infeasible,
            message: None,
            best: None,
            best_bound: None,
            nodes: 0,
            solve_time_s: 0.0,
            build_time_s: 0.0,
            subproblems: Vec::new(),
            subproblem_bound_given: false,
        }
    }

    /// Solves one model; returns false when the search must stop (limit, interrupt, error).
    fn solve(
        &mut self,
        built: model::Built,
        arrival_step: Option<usize>,
        base: &SolveOptions,
        deadline: Instant,
        solver: &dyn MilpSolver,
    ) -> Result<bool, crate::Error> {
        let remaining = deadline
            .saturating_duration_since(Instant::now())
            .as_secs_f64();
        let size = ModelSize::of(&built);
        if remaining <= 0.0 {
            self.status = PlanStatus::TimeLimit;
            // Nothing bounds this model: its step keeps only its floor.
            self.subproblem_bound_given = false;
            return Ok(false);
        }
        let options = SolveOptions {
            time_limit_s: remaining,
            objective_cutoff: self
                .best
                .as_ref()
                .map(|b| b.objective - built.objective_offset),
            ..base.clone()
        };
        let result = solver.solve(&built.milp, &options)?;
        self.nodes += result.stats.nodes;
        self.solve_time_s += result.stats.time_s;
        self.subproblems.push(Subproblem {
            arrival_step,
            status: result.outcome.status_word().to_string(),
            model: size,
            solve_time_s: result.stats.time_s,
            nodes: result.stats.nodes,
        });
        let offset = built.objective_offset;
        if let Some(inc) = result.outcome.incumbent() {
            let objective = inc.objective + offset;
            if self.best.as_ref().is_none_or(|b| objective < b.objective) {
                self.best = Some(Best {
                    objective,
                    values: inc.values.clone(),
                    built,
                });
            }
        }
        let (status, go_on) = match &result.outcome {
            Outcome::Optimal(_) | Outcome::Infeasible => (None, true),
            Outcome::TimeLimit(_) => (Some(PlanStatus::TimeLimit), false),
            Outcome::Interrupted(_) => (Some(PlanStatus::Interrupted), false),
            Outcome::Unbounded => (Some(PlanStatus::Unbounded), false),
            Outcome::Failed(why) => {
                self.message = Some(why.clone());
                (Some(PlanStatus::Error), false)
            }
        };
        if let Some(st) = status {
            self.status = st;
            // What this model could still have found below its bound.
            let bound = result.stats.best_bound.map(|b| b + offset);
            self.subproblem_bound_given = bound.is_some();
            self.best_bound = match (self.best_bound, bound) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        Ok(go_on)
    }
}

/// The decomposition by arrival step: for t* = earliest..T, solve the model with the
/// arrival fixed at t* (no λ, no relaxations, pruned), with the incumbent as cutoff. Exact:
/// every feasible trajectory arrives at some t*. Bounds spare solves: a t* whose own bound
/// μ1·t*·Δt + μ2·(a lower bound on its exposure) is no better than the incumbent is skipped,
/// and the search stops once the least such bound over t* and every later step reaches it.
/// The exposure bounds are the least plane values in the reachable boxes, step by step
/// ([`diagnose::least_exposure`], [`diagnose::exposure_rate_bounds`]), and the cheapest
/// path over a grid of the free space ([`PathBounds`]), which also gives each model its path
/// inequalities.
fn search_decomposed(
    s: &Scenario,
    table: &RiskTable,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    path_bounds: Option<&PathBounds>,
) -> Result<Search, crate::Error> {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(base.time_limit_s);
    let mut search = Search::new();
    let horizon = s.time.horizon_steps as usize;
    let earliest = diagnose::earliest_arrival(s).max(1);
    let rates = diagnose::exposure_rate_bounds(s, table, &Reach::of(s));
    let paths = path_bounds.map_or_else(|| vec![Some(0.0); horizon + 1], |p| p.by_arrival());
    let (mu_time, mu_risk, dt) = (s.objective.mu_time, s.objective.mu_risk, s.time.dt_s);
    // Per arrival step, a lower bound on its exposure from the forward boxes and from the
    // cheapest grid path (None: no arrival then); and from those, per step, the least
    // objective any arrival at that step or later can have.
    let mut forward = 0.0;
    let exposure_floor: Vec<Option<f64>> = (0..=horizon)
        .map(|t| {
            forward += rates.get(t).copied().unwrap_or(0.0);
            paths[t].map(|p| p.max(forward))
        })
        .collect();
    let objective_floor =
        |t: usize| exposure_floor[t].map(|e| mu_time * dt * t as f64 + mu_risk * e);
    let mut from_here_on = vec![f64::INFINITY; horizon + 2];
    for t in (0..=horizon).rev() {
        from_here_on[t] = from_here_on[t + 1].min(objective_floor(t).unwrap_or(f64::INFINITY));
    }
    let no_better = |lower: f64, best: &Option<Best>| {
        // Within the gap of the incumbent is as good as it.
        best.as_ref()
            .is_some_and(|b| lower >= b.objective - base.mip_rel_gap * b.objective.abs())
    };
    for t in earliest..=horizon {
        if !from_here_on[t].is_finite() || no_better(from_here_on[t], &search.best) {
            break;
        }
        let own_bound = exposure_floor[t].and_then(|floor| {
            diagnose::least_exposure(s, table, t).map(|e| {
                let e = e.max(floor);
                (mu_time * dt * t as f64 + mu_risk * e, e)
            })
        });
        let skip = match own_bound {
            None => true,
            Some((lower, e)) => {
                no_better(lower, &search.best) || s.objective.exposure_budget.is_some_and(|b| e > b)
            }
        };
        if skip {
            search.subproblems.push(Subproblem {
                arrival_step: Some(t),
                status: "pruned".into(),
                model: ModelSize::default(),
                solve_time_s: 0.0,
                nodes: 0,
            });
            continue;
        }
        let build_start = Instant::now();
        let built =
            model::build_with(s, table, BuildOptions::strengthened(Some(t))).map(|mut built| {
                if let Some(paths) = path_bounds {
                    // Only points better than the incumbent (by more than the gap) matter.
                    let cutoff = search.best.as_ref().filter(|_| mu_risk > 0.0).map(|b| {
                        let wanted = b.objective - base.mip_rel_gap * b.objective.abs();
                        (wanted - mu_time * dt * t as f64) / mu_risk
                    });
                    paths.add_cuts(&mut built, t, cutoff);
                }
                built
            });
        search.build_time_s += build_start.elapsed().as_secs_f64();
        match built {
            Err(ProvenInfeasible(_)) => search.subproblems.push(Subproblem {
                arrival_step: Some(t),
                status: "pruned".into(),
                model: ModelSize::default(),
                solve_time_s: 0.0,
                nodes: 0,
            }),
            Ok(built) => {
                if !search.solve(built, Some(t), base, deadline, solver)? {
                    // Arrival steps after t are bounded by their floors; t itself by the
                    // solver's bound, or by its floor when the solver gave none.
                    let bounded = search.subproblem_bound_given;
                    let unexplored = if bounded {
                        from_here_on[t + 1]
                    } else {
                        from_here_on[t]
                    };
                    if unexplored.is_finite() {
                        search.best_bound =
                            Some(search.best_bound.map_or(unexplored, |b| b.min(unexplored)));
                    }
                    return Ok(search);
                }
            }
        }
    }
    if let Some(best) = &search.best {
        search.status = PlanStatus::Optimal;
        search.best_bound = Some(best.objective);
    }
    Ok(search)
}

/// One MILP over the whole horizon: the canonical model, or its paper encoding.
fn search_single(
    s: &Scenario,
    table: &RiskTable,
    paper: bool,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
) -> Result<Search, crate::Error> {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(base.time_limit_s);
    let mut search = Search::new();
    let build_start = Instant::now();
    let built = if paper {
        model::build_paper(s, table)
    } else {
        model::build(s, table)
    };
    search.build_time_s = build_start.elapsed().as_secs_f64();
    if search.solve(built, None, base, deadline, solver)?
        && let Some(best) = &search.best
    {
        search.status = PlanStatus::Optimal;
        search.best_bound = Some(best.objective);
    }
    Ok(search)
}

/// Longest time spent looking for an irreducible infeasible subset, seconds.
const CONFLICT_TIME_LIMIT_S: f64 = 10.0;

/// The words for a proven-infeasible plan: the solver's irreducible infeasible subset of the
/// canonical model's LP relaxation (its row names kept in the report), or, when that
/// relaxation is feasible, what the quick checks can still say.
fn explain_infeasible(
    scenario: &Scenario,
    table: &RiskTable,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    report: &mut Report,
) -> Result<String, crate::Error> {
    let built = model::build(scenario, table);
    let options = SolveOptions {
        time_limit_s: base.time_limit_s.min(CONFLICT_TIME_LIMIT_S),
        ..base.clone()
    };
    let fallback = diagnose::after_infeasible_solve(scenario, table);
    let Some(subset) = solver.infeasible_subset(&built.milp, &options)? else {
        return Ok(format!(
            "{fallback}. The model's LP relaxation is feasible, so the conflict lies in the \
             integer choices (which side of each obstacle, which cell, which arrival step)"
        ));
    };
    let rows: Vec<&str> = subset
        .rows
        .iter()
        .map(|&r| built.milp.rows[r].name.as_str())
        .collect();
    let columns: Vec<&str> = subset
        .columns
        .iter()
        .map(|&c| built.milp.columns[c].name.as_str())
        .collect();
    report.conflict_rows = rows.iter().map(|r| r.to_string()).collect();
    Ok(format!(
        "the solver proved that no trajectory meets every constraint, and that even the LP \
         relaxation does not: {}",
        diagnose::explain_conflict(&rows, &columns)
    ))
}

/// Plans a validated scenario with a given solver.
pub fn plan_with(
    scenario: &Scenario,
    options: &PlanOptions,
    solver: &dyn MilpSolver,
) -> Result<Report, crate::Error> {
    // `objective.detection_probability_max` is the exposure budget −ln(1 − p) on Σ g_t.
    let budgeted;
    let scenario = match probability::effective_exposure_budget(scenario) {
        Some(b) if scenario.objective.exposure_budget != Some(b) => {
            budgeted = Scenario {
                objective: crate::scenario::Objective {
                    exposure_budget: Some(b),
                    ..scenario.objective.clone()
                },
                ..scenario.clone()
            };
            &budgeted
        }
        _ => scenario,
    };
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
    let table = RiskTable::from_scenario(scenario, &detection);
    let fit_error = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    let fit_time_s = fit_start.elapsed().as_secs_f64();
    let formulation = options.formulation.unwrap_or(scenario.model.formulation);
    let mut report = Report::unsolved(scenario, formulation);
    report.build_time_s = fit_time_s;
    report.fit_max_rel_error = fit_error.max_rel_error;
    // The grid-path bounds, once for the pre-checks and the search: wanted by a budget, and
    // by the decomposed search unless switched off or the exposure cannot change the optimum
    // (no risk weight, no budget).
    let bounds_start = Instant::now();
    let budget = scenario.objective.exposure_budget.is_some();
    let for_search = formulation == Formulation::Decomposed
        && !options.without_path_bounds
        && (scenario.objective.mu_risk != 0.0 || budget);
    let path_bounds = (budget || for_search)
        .then(|| PathBounds::of(scenario, &table))
        .flatten();
    report.build_time_s += bounds_start.elapsed().as_secs_f64();
    if let Some(cause) =
        diagnose::obvious_infeasibility_with(scenario, &table, path_bounds.as_ref())
    {
        report.message = Some(cause);
        return Ok(report);
    }
    let base = SolveOptions {
        time_limit_s: options.time_limit_s.unwrap_or(scenario.solver.time_limit_s),
        mip_rel_gap: options.mip_rel_gap.unwrap_or(scenario.solver.mip_rel_gap),
        threads: options.threads.max(1),
        log: options.log,
        initial_solution: None,
        interrupt: options.interrupt.clone(),
        random_seed: 0,
        objective_cutoff: None,
    };
    let search = match formulation {
        Formulation::Decomposed => search_decomposed(
            scenario,
            &table,
            &base,
            solver,
            path_bounds.as_ref().filter(|_| for_search),
        )?,
        Formulation::Canonical => search_single(scenario, &table, false, &base, solver)?,
        Formulation::Paper => search_single(scenario, &table, true, &base, solver)?,
    };
    report.status = search.status;
    report.message = search.message;
    report.nodes = search.nodes;
    report.solve_time_s = search.solve_time_s;
    report.build_time_s += search.build_time_s;
    report.subproblems = search.subproblems;
    report.best_bound = search.best_bound;
    if report.status == PlanStatus::Infeasible {
        let solved_any = report.subproblems.iter().any(|p| p.status != "pruned");
        report.message = Some(if solved_any {
            explain_infeasible(scenario, &table, &base, solver, &mut report)?
        } else {
            let budget = match scenario.objective.exposure_budget {
                Some(b) => format!(
                    ", or every route that arrives then has a linearised exposure above {}",
                    diagnose::budget_words(scenario, b)
                ),
                None => String::new(),
            };
            format!(
                "no arrival step within the horizon is possible: at every step the states that can \
                 still reach the target in time leave the region or cannot be reached from the start \
                 (speed and acceleration limits, start velocity, obstacles){budget}, so no solver \
                 run was needed"
            )
        });
    }
    if let Some(best) = search.best {
        report.model = ModelSize::of(&best.built);
        let extracted = solution::extract(&best.built.layout, &best.values, scenario.time.dt_s);
        report.objective = Some(best.objective);
        report.mip_gap = report
            .best_bound
            .map(|b| ((best.objective - b) / best.objective.abs().max(1e-12)).max(0.0));
        report.exposure = Some(solution::exposure_figures(
            &extracted.trajectory,
            &extracted.cells,
            &table,
            &detection,
        ));
        report.verification = Some(verify::verify(scenario, &extracted.trajectory));
        report.trajectory = Some(extracted.trajectory);
        report.cells = extracted.cells;
    } else if let Some(last) = report.subproblems.last() {
        report.model = last.model;
    }
    Ok(report)
}
