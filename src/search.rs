//! The search over MILPs for one scenario: the decomposition by arrival step (one model per
//! arrival step t*, pruned by exposure bounds, the incumbent as cutoff) or one model over the
//! whole horizon, and the words for a proven-infeasible result. Models come from
//! [`crate::model`], every bound from the scenario's [`Analysis`]; the solver is whatever
//! [`MilpSolver`] the caller hands in.

use std::time::Instant;

use crate::analysis::{Analysis, diagnose};
use crate::model::{self, BuildOptions, ProvenInfeasible, path_cuts};
use crate::report::{PlanStatus, Report, Subproblem, SubproblemStatus};
use crate::solution::ModelSize;
use crate::solver::{MilpSolver, Outcome, SolveOptions};
use crate::trajectory::Trajectory;

/// The best point found so far, in the model it belongs to.
pub(crate) struct Best {
    /// Its objective J (the model's objective plus its offset).
    pub(crate) objective: f64,
    /// The model.
    pub(crate) built: model::Built,
    /// The solver's column values.
    pub(crate) values: Vec<f64>,
}

/// What a search over one or more MILPs found.
pub(crate) struct Search {
    pub(crate) status: PlanStatus,
    pub(crate) message: Option<String>,
    pub(crate) best: Option<Best>,
    pub(crate) best_bound: Option<f64>,
    pub(crate) nodes: u64,
    pub(crate) solve_time_s: f64,
    pub(crate) build_time_s: f64,
    pub(crate) subproblems: Vec<Subproblem>,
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
        start: Option<&Trajectory>,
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
        let initial_solution = match start {
            Some(trajectory) => {
                let (values, time_s) = start_values(&built, trajectory, base, remaining, solver)?;
                self.solve_time_s += time_s;
                values
            }
            None => None,
        };
        let remaining = deadline
            .saturating_duration_since(Instant::now())
            .as_secs_f64();
        let options = SolveOptions {
            time_limit_s: remaining,
            objective_cutoff: self
                .best
                .as_ref()
                .map(|b| b.objective - built.objective_offset),
            initial_solution,
            ..base.clone()
        };
        let result = solver.solve(&built.milp, &options)?;
        self.nodes += result.stats.nodes;
        self.solve_time_s += result.stats.time_s;
        self.subproblems.push(Subproblem {
            arrival_step,
            status: SubproblemStatus::from(&result.outcome),
            model: size,
            solve_time_s: result.stats.time_s,
            nodes: result.stats.nodes,
            root_bound: result.stats.root_bound.map(|b| b + built.objective_offset),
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

/// How far a start's states may lie from the trajectory it comes from, km (and km per step
/// for v·Δt): 1 mm, the verifier's tolerance, ten times the solver's feasibility tolerance.
const START_SLACK_KM: f64 = 1e-6;

/// Longest time a start may take to complete, seconds (it is one small MILP whose states are
/// held; typically milliseconds).
const START_TIME_LIMIT_S: f64 = 5.0;

/// A MIP start for `built` from `trajectory`, a trajectory feasible for the scenario (a
/// previous round's plan, a neighbouring weight's): the model solved with its states held
/// within [`START_SLACK_KM`] of the trajectory's, which settles every binary (cells, sides,
/// sectors, arrival) and the exposures. `None` when the trajectory cannot be a point of this
/// model (another arrival step than a fixed one, beyond the horizon) or the held model has
/// no point (e.g. a cap the trajectory breaks). Also returns the time it took.
pub(crate) fn start_values(
    built: &model::Built,
    trajectory: &Trajectory,
    base: &SolveOptions,
    remaining_s: f64,
    solver: &dyn MilpSolver,
) -> Result<(Option<Vec<f64>>, f64), crate::Error> {
    let layout = &built.layout;
    let horizon = layout.x.len().saturating_sub(1);
    let arrival = trajectory.arrival_step();
    let fixed_arrival = layout.arrival.iter().all(Option::is_none);
    let fits = if fixed_arrival {
        arrival == horizon
    } else {
        layout.arrival.get(arrival).copied().flatten().is_some()
    };
    if !fits || arrival == 0 {
        return Ok((None, 0.0));
    }
    let mut held = built.milp.clone();
    let mut hold = |var: model::Var, value: f64| {
        let c = &mut held.columns[var.0];
        c.lower = c.lower.max(value - START_SLACK_KM);
        c.upper = c.upper.min(value + START_SLACK_KM);
    };
    let dt = trajectory.dt_s;
    for (t, state) in trajectory.states.iter().enumerate().skip(1) {
        hold(layout.x[t], state.position_km[0]);
        hold(layout.y[t], state.position_km[1]);
        hold(layout.vx[t], state.velocity_kms[0] * dt);
        hold(layout.vy[t], state.velocity_kms[1] * dt);
    }
    if let Some(lambda) = layout.arrival.get(arrival).copied().flatten() {
        held.columns[lambda.0].lower = 1.0;
    }
    if held.columns.iter().any(|c| c.lower > c.upper) {
        // A state outside the model's own bounds: not a point of this model.
        return Ok((None, 0.0));
    }
    let options = SolveOptions {
        time_limit_s: START_TIME_LIMIT_S.min(0.25 * remaining_s),
        initial_solution: None,
        objective_cutoff: None,
        log: false,
        ..base.clone()
    };
    let result = solver.solve(&held, &options)?;
    Ok((
        result.outcome.incumbent().map(|i| i.values.clone()),
        result.stats.time_s,
    ))
}

/// The decomposition by arrival step: for t* = earliest..T (a `start`'s own step first, with
/// the start as its MIP start), solve the model with the
/// arrival fixed at t* (no λ, no relaxations, pruned), with the incumbent as cutoff. Exact:
/// every feasible trajectory arrives at some t*. Bounds spare solves: a t* whose own bound
/// μ1·t*·Δt + μ2·(a lower bound on its exposure) is no better than the incumbent is skipped,
/// and the search stops once the least such bound over t* and every later step reaches it.
/// The exposure bounds are the least plane values in the reachable boxes, step by step
/// ([`Analysis::least_exposure`], [`Analysis::exposure_rate_bounds`]), and, with
/// `use_path_bounds`, the cheapest path over a grid of the free space
/// ([`Analysis::path_bounds`]), which also gives each model its path inequalities.
pub(crate) fn decomposed(
    analysis: &Analysis,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    use_path_bounds: bool,
    start: Option<&Trajectory>,
) -> Result<Search, crate::Error> {
    let s = analysis.scenario();
    let path_bounds = analysis.path_bounds().filter(|_| use_path_bounds);
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(base.time_limit_s);
    let mut search = Search::new();
    let horizon = s.time.horizon_steps as usize;
    let earliest = analysis.earliest_arrival().max(1);
    let rates = analysis.exposure_rate_bounds(analysis.reach());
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
    // A start's own arrival step goes first, so that its point is the cutoff of every other
    // step; then the steps in order, as without one.
    let start_step = start
        .map(Trajectory::arrival_step)
        .filter(|a| (earliest..=horizon).contains(a));
    let order: Vec<usize> = start_step
        .into_iter()
        .chain((earliest..=horizon).filter(|&t| Some(t) != start_step))
        .collect();
    let mut solved = vec![false; horizon + 1];
    for (k, &t) in order.iter().enumerate() {
        let first_of_start = k == 0 && start_step.is_some();
        if !first_of_start
            && (!from_here_on[t].is_finite() || no_better(from_here_on[t], &search.best))
        {
            break;
        }
        let own_bound = exposure_floor[t].and_then(|floor| {
            analysis.least_exposure(t).map(|e| {
                let e = e.max(floor);
                (mu_time * dt * t as f64 + mu_risk * e, e)
            })
        });
        let skip = match own_bound {
            None => true,
            Some((lower, _)) => {
                // The budget row sums the cap's planes (the guaranteed ones by default): its
                // pre-check bounds those, not the objective's.
                no_better(lower, &search.best)
                    || s.objective.exposure_budget.is_some_and(|b| {
                        analysis
                            .least_cap_exposure(t, use_path_bounds)
                            .is_none_or(|e| e > b)
                    })
            }
        };
        if skip {
            search.subproblems.push(Subproblem::pruned(t));
            solved[t] = true;
            continue;
        }
        let build_start = Instant::now();
        let built =
            model::build_from(analysis, BuildOptions::strengthened(Some(t))).map(|mut built| {
                if let Some(paths) = path_bounds {
                    // Only points better than the incumbent (by more than the gap) matter.
                    let cutoff = search.best.as_ref().filter(|_| mu_risk > 0.0).map(|b| {
                        let wanted = b.objective - base.mip_rel_gap * b.objective.abs();
                        (wanted - mu_time * dt * t as f64) / mu_risk
                    });
                    path_cuts::add_path_cuts(&mut built, paths, t, cutoff);
                }
                built
            });
        search.build_time_s += build_start.elapsed().as_secs_f64();
        match built {
            Err(ProvenInfeasible(_)) => {
                search.subproblems.push(Subproblem::pruned(t));
                solved[t] = true;
            }
            Ok(built) => {
                let own_start = start.filter(|_| first_of_start);
                if !search.solve(built, Some(t), base, deadline, solver, own_start)? {
                    // The steps not solved yet are bounded by their floors; t itself by the
                    // solver's bound, or by its floor when the solver gave none.
                    solved[t] = search.subproblem_bound_given;
                    let unexplored = (earliest..=horizon)
                        .filter(|&u| !solved[u])
                        .filter_map(objective_floor)
                        .fold(f64::INFINITY, f64::min);
                    if unexplored.is_finite() {
                        search.best_bound =
                            Some(search.best_bound.map_or(unexplored, |b| b.min(unexplored)));
                    }
                    return Ok(search);
                }
                solved[t] = true;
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
pub(crate) fn single(
    analysis: &Analysis,
    paper: bool,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    start: Option<&Trajectory>,
) -> Result<Search, crate::Error> {
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(base.time_limit_s);
    let mut search = Search::new();
    let build_start = Instant::now();
    let options = if paper {
        BuildOptions::paper()
    } else {
        BuildOptions::canonical()
    };
    let built = model::build_from(analysis, options)
        .expect("the canonical and paper builds prove nothing infeasible");
    search.build_time_s = build_start.elapsed().as_secs_f64();
    if search.solve(built, None, base, deadline, solver, start)?
        && let Some(best) = &search.best
    {
        search.status = PlanStatus::Optimal;
        search.best_bound = Some(best.objective);
    }
    Ok(search)
}

/// Why a search found nothing: where some MILP was solved, the solver's words
/// ([`conflict_words`]); where the bounds pruned every arrival step, those bounds' words. May
/// keep the conflict's row names in `report`.
pub(crate) fn explain_infeasible(
    analysis: &Analysis,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    report: &mut Report,
) -> Result<String, crate::Error> {
    let solved_any = report
        .subproblems
        .iter()
        .any(|p| p.status != SubproblemStatus::Pruned);
    if solved_any {
        return conflict_words(analysis, base, solver, report);
    }
    let scenario = analysis.scenario();
    let budget = match scenario.objective.exposure_budget {
        Some(b) => format!(
            ", or every route that arrives then has a {} exposure above {}",
            if analysis.cap_on_own_planes() {
                "guaranteed (conservative-plane)"
            } else {
                "linearised"
            },
            diagnose::budget_words(scenario, b)
        ),
        None => String::new(),
    };
    Ok(format!(
        "no arrival step within the horizon is possible: at every step the states that can \
         still reach the target in time leave the region or cannot be reached from the start \
         (speed and acceleration limits, start velocity, obstacles){budget}, so no solver \
         run was needed"
    ))
}

/// Longest time spent looking for an irreducible infeasible subset, seconds.
const CONFLICT_TIME_LIMIT_S: f64 = 10.0;

/// The words for a proven-infeasible plan: the solver's irreducible infeasible subset of the
/// canonical model's LP relaxation (its row names kept in the report), or, when that
/// relaxation is feasible, what the quick checks can still say.
fn conflict_words(
    analysis: &Analysis,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    report: &mut Report,
) -> Result<String, crate::Error> {
    let built = model::build_from(analysis, BuildOptions::canonical())
        .expect("the canonical build proves nothing infeasible");
    let options = SolveOptions {
        time_limit_s: base.time_limit_s.min(CONFLICT_TIME_LIMIT_S),
        ..base.clone()
    };
    let fallback = diagnose::after_infeasible_solve(analysis);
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
