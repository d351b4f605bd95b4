//! The search over MILPs for one scenario: the decomposition by arrival step (one model per
//! arrival step t*, pruned by exposure bounds, the incumbent as cutoff) or one model over the
//! whole horizon, and the words for a proven-infeasible result. Models come from
//! [`crate::model`], every bound from the scenario's [`Analysis`]; the solver is whatever
//! [`MilpSolver`] the caller hands in.

use std::time::Instant;

use crate::analysis::path_bounds::PathBounds;
use crate::analysis::{Analysis, diagnose};
use crate::model::{self, BuildOptions, ProvenInfeasible, path_cuts};
use crate::report::{PlanStatus, Report, Subproblem, SubproblemStatus};
use crate::solution::ModelSize;
use crate::solver::{
    MilpSolver, Outcome, SharedCutoff, SolveOptions, SolveResult, settling_gap, settling_level,
};
use crate::trajectory::Trajectory;
use std::borrow::Cow;
use std::sync::OnceLock;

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
    /// The relative gap the solves were run to (at the end: the one the bound reached).
    pub(crate) mip_rel_gap: f64,
    /// Whether a solve (or the clock) has stopped the search; its status is then final.
    stopped: bool,
}

impl Search {
    fn new(mip_rel_gap: f64) -> Search {
        Search {
            status: PlanStatus::Infeasible,
            message: None,
            best: None,
            best_bound: None,
            nodes: 0,
            solve_time_s: 0.0,
            build_time_s: 0.0,
            subproblems: Vec::new(),
            mip_rel_gap,
            stopped: false,
        }
    }

    /// What a single MILP's search proves below a best objective `j`: it was solved only to
    /// the gap, so no more than j less the gap. An optimal search run to `--gap 0.002` thus
    /// reports a 0.2 % gap, not none. (The decomposed search's steps settle at
    /// [`StepSearch::level`], which a bound target may lift.)
    fn proven_bound(&self, j: f64) -> f64 {
        j - self.mip_rel_gap * j.abs()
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
        let initial_solution = match start {
            Some(trajectory) => {
                let (values, time_s) =
                    start_values(&built, trajectory, base, remaining_s(deadline), solver)?;
                self.solve_time_s += time_s;
                values
            }
            None => None,
        };
        let cutoff = self.best.as_ref().map(|b| b.objective);
        let Some(options) = step_options(&built, base, deadline, cutoff, initial_solution, None)
        else {
            self.out_of_time();
            return Ok(false);
        };
        let result = solver.solve(&built.milp, &options)?;
        Ok(self.record(built, arrival_step, result).0)
    }

    /// The search ran out of time before a model could start.
    fn out_of_time(&mut self) {
        if !self.stopped {
            self.status = PlanStatus::TimeLimit;
            self.stopped = true;
        }
    }

    /// Takes one solve's result into the search: its figures, its point if it is the best
    /// so far, and, where it stopped the search (limit, interrupt, error), the search's
    /// status (the first stop's) and its bound. Returns whether the search goes on, and
    /// whether the solve bounded its model (so that its step needs no floor).
    fn record(
        &mut self,
        built: model::Built,
        arrival_step: Option<usize>,
        result: SolveResult,
    ) -> (bool, bool) {
        self.nodes += result.stats.nodes;
        self.solve_time_s += result.stats.time_s;
        self.subproblems.push(Subproblem {
            arrival_step,
            status: SubproblemStatus::from(&result.outcome),
            model: ModelSize::of(&built),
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
                if !self.stopped {
                    self.message = Some(why.clone());
                }
                (Some(PlanStatus::Error), false)
            }
        };
        let mut bound_given = go_on;
        if let Some(st) = status {
            if !self.stopped {
                self.status = st;
                self.stopped = true;
            }
            // What this model could still have found below its bound.
            let bound = result.stats.best_bound.map(|b| b + offset);
            bound_given = bound.is_some();
            self.best_bound = match (self.best_bound, bound) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
        }
        (go_on, bound_given)
    }
}

/// Seconds left until `deadline`.
fn remaining_s(deadline: Instant) -> f64 {
    deadline
        .saturating_duration_since(Instant::now())
        .as_secs_f64()
}

/// The options of one model's solve: the time left, the cutoff from the best objective so
/// far (J, the model's objective plus its offset), a MIP start and a shared cutoff; `None`
/// when no time is left.
fn step_options(
    built: &model::Built,
    base: &SolveOptions,
    deadline: Instant,
    best_objective: Option<f64>,
    initial_solution: Option<Vec<f64>>,
    shared: Option<&SharedCutoff>,
) -> Option<SolveOptions> {
    let remaining = remaining_s(deadline);
    (remaining > 0.0).then(|| SolveOptions {
        time_limit_s: remaining,
        mip_rel_gap: shared.map_or(base.mip_rel_gap, SharedCutoff::solver_gap),
        objective_cutoff: best_objective.map(|b| b - built.objective_offset),
        initial_solution,
        shared_cutoff: shared.map(|c| c.for_model(built.objective_offset)),
        ..base.clone()
    })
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
        shared_cutoff: None,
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
/// the start as its MIP start and first incumbent), solve the model with the
/// arrival fixed at t* (no λ, no relaxations, pruned), with the incumbent as cutoff. Exact:
/// every feasible trajectory arrives at some t*. Bounds spare solves: a t* whose own bound
/// μ1·t*·Δt + μ2·(a lower bound on its exposure) is no better than the incumbent is skipped,
/// and the search stops once the least such bound over t* and every later step reaches it.
/// The exposure bounds are the least plane values in the reachable boxes, step by step
/// ([`Analysis::least_exposure`], [`Analysis::exposure_rate_bounds`]), and, with
/// `with.path_bounds`, the cheapest path over a grid of the free space
/// ([`Analysis::path_bounds`]), which also gives each model its path inequalities. With
/// `with.cell_splits` each model gets the split binaries of `model/splits.rs` to branch on.
///
/// With `base.threads` ≥ 2 and a solver that can [`fork`](MilpSolver::fork), two arrival
/// steps are solved at a time (each solve on one thread), sharing their incumbent as it
/// improves: a solve stops as soon as its bound reaches the other's best
/// ([`SharedCutoff`]). The optimum is the same; which of two equally good trajectories is
/// reported, and the figures, may then vary from run to run.
///
/// With a `bound_target` (a level of J the caller needs the bound to reach), whenever the
/// incumbent lies above it by a relative δ below the gap (and at least a tenth of it), the
/// steps are settled at the target instead of within the gap: those solved before, at a
/// higher incumbent, were settled at a level no lower ([`settling_level`]), so the bound
/// reaches the target if the final incumbent lies that close above it. The solves then run
/// under a cutoff of their own (one worker) or the shared one, which applies the level.
///
/// `prior_nodes` counts the branch-and-bound nodes of the searches before this one on the
/// same problem (a certificate's or a refinement's earlier rounds) toward the move to the
/// finer floors ([`FINE_BOUNDS_AFTER_NODES`]); where they reach it and a start gives an
/// incumbent, the move comes before the first solve, so that the start's own step, which
/// holds the incumbent and is the hardest to settle, is solved on the finer floors too.
pub(crate) fn decomposed(
    analysis: &Analysis,
    base: &SolveOptions,
    solver: &dyn MilpSolver,
    with: Strengthenings,
    start: Option<&Trajectory>,
    bound_target: Option<f64>,
    prior_nodes: u64,
) -> Result<Search, crate::Error> {
    let fork = (base.threads >= 2).then(|| solver.fork()).flatten();
    // With two solves at once, each has one solver thread: the two solves are the parallelism.
    let one_thread = SolveOptions {
        threads: 1,
        ..base.clone()
    };
    let base = if fork.is_some() { &one_thread } else { base };
    let steps = StepSearch::new(analysis, base, with, start, bound_target, prior_nodes);
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(base.time_limit_s);
    let mut shared = Shared {
        search: Search::new(base.mip_rel_gap),
        next: 0,
        settled: vec![false; steps.horizon + 1],
        seeded: None,
    };
    // A start gives the search its first incumbent before any step is solved: its own step's
    // model with the start as a point of it (the MIP start of that step's solve).
    if let (Some(trajectory), Some(&t)) = (start, steps.order.first()) {
        steps.seed(&mut shared, t, trajectory, solver, deadline)?;
        if let Some(best) = shared.search.best.as_ref().map(|b| b.objective) {
            let refine_start = Instant::now();
            let moved = steps.refine_floors(prior_nodes, Some(best));
            shared.search.build_time_s += refine_start.elapsed().as_secs_f64();
            if moved {
                // Its model again, on the finer floors.
                steps.seed(&mut shared, t, trajectory, solver, deadline)?;
            }
        }
    }
    // The cutoff the solves settle by: shared by two workers, or one worker's own where a
    // target asks for levels HiGHS's gap rule cannot apply.
    let cutoff = SharedCutoff::new(base.mip_rel_gap, bound_target);
    if let Some(best) = &shared.search.best {
        cutoff.offer(best.objective);
    }
    let search = match fork {
        None => {
            let mut shared = shared;
            let own = bound_target.is_some().then_some(&cutoff);
            steps.work(&mut Locked::Alone(&mut shared), solver, deadline, own)?;
            shared
        }
        Some(other) => {
            // Solve time is wall-clock here: the two workers' solves overlap.
            let solve_time_before_s = shared.search.solve_time_s;
            let phase = Instant::now();
            let lock = std::sync::Mutex::new(shared);
            let work = &|solver: &dyn MilpSolver| {
                let result =
                    steps.work(&mut Locked::Shared(&lock), solver, deadline, Some(&cutoff));
                // Whatever ended this worker ends the other's solve too.
                if lock.lock().expect("no worker panicked").search.stopped || result.is_err() {
                    cutoff.halt();
                }
                result
            };
            let (a, b) = std::thread::scope(|scope| {
                let other = scope.spawn(move || work(&*other));
                let here = work(solver);
                (
                    here,
                    other.join().expect("the second worker does not panic"),
                )
            });
            a?;
            b?;
            let mut shared = lock.into_inner().expect("no worker panicked");
            shared.search.solve_time_s = solve_time_before_s + phase.elapsed().as_secs_f64();
            shared
                .search
                .subproblems
                .sort_by_key(|p| p.arrival_step.unwrap_or(0));
            shared
        }
    };
    Ok(steps.finish(search))
}

/// The decomposed search's exact strengthenings that can be switched (both on by default).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Strengthenings {
    /// The grid-path floors and each model's path inequalities.
    pub(crate) path_bounds: bool,
    /// Each model's split binaries on its cell choice (`model/splits.rs`).
    pub(crate) cell_splits: bool,
}

/// The arrival-step search's fixed parts: its floors, its order and how to build a step's
/// model.
struct StepSearch<'a> {
    analysis: &'a Analysis<'a>,
    base: &'a SolveOptions,
    horizon: usize,
    earliest: usize,
    /// The steps in the order they are taken: a start's own step first.
    order: Vec<usize>,
    /// Whether each model gets split binaries on its cell choice.
    cell_splits: bool,
    /// Whether `order` begins with a start's step.
    start_first: bool,
    /// The floors and path inequalities every search starts with.
    quick: Floors<'a>,
    /// Those of the finer grid, once the search has proven hard ([`FINE_BOUNDS_AFTER_NODES`];
    /// `Some(None)`: the limits allow no finer grid, the quick floors stay).
    fine: OnceLock<Option<Floors<'a>>>,
    /// The level of J the caller needs the bound to reach, if any ([`settling_level`]).
    bound_target: Option<f64>,
    /// Nodes of the searches before this one on the same problem, counted toward the move.
    prior_nodes: u64,
}

/// After this many branch-and-bound nodes over the steps solved so far, the search moves to
/// the grid-path bounds of the finer grid ([`Analysis::fine_path_bounds`]) for the steps
/// left, and with an incumbent on to those of its corridor on a grid twice as fine again
/// ([`PathBounds::finer_within`]): their floors prune more steps, their inequalities lift
/// each model's root bound and fix more cells to 0. Counting nodes, not seconds, keeps a
/// one-thread search reproducible.
/// The paper scenario takes about 120 nodes in all and never pays for the finer grid; on the
/// paper's geometry at 1.5 km with μ2 = 100 the move comes after step 15 and the search
/// takes a quarter of the time.
const FINE_BOUNDS_AFTER_NODES: u64 = 200;

/// Lower bounds on each arrival step and the path inequalities they come from.
struct Floors<'a> {
    /// The analysis's grid-path bounds, or the search's own corridor on a finer grid.
    path_bounds: Option<Cow<'a, PathBounds>>,
    /// Per step, a lower bound on the exposure of an arrival then (`None`: no arrival).
    exposure_floor: Vec<Option<f64>>,
    /// Per step, the least objective floor of an arrival at that step or later.
    from_here_on: Vec<f64>,
}

impl<'a> Floors<'a> {
    /// The floors from the forward boxes and, where given, the cheapest grid paths; never
    /// below `at_least` (another valid floor per step, from a coarser grid).
    fn new(
        analysis: &Analysis,
        path_bounds: Option<Cow<'a, PathBounds>>,
        at_least: Option<&[Option<f64>]>,
    ) -> Floors<'a> {
        let s = analysis.scenario();
        let horizon = s.time.horizon_steps as usize;
        let rates = analysis.exposure_rate_bounds(analysis.reach());
        let paths = path_bounds
            .as_ref()
            .map_or_else(|| vec![Some(0.0); horizon + 1], |p| p.by_arrival());
        // Per arrival step, a lower bound on its exposure from the forward boxes and from
        // the cheapest grid path (None: no arrival then); and from those, per step, the least
        // objective any arrival at that step or later can have.
        let mut forward = 0.0;
        let exposure_floor: Vec<Option<f64>> = (0..=horizon)
            .map(|t| {
                forward += rates.get(t).copied().unwrap_or(0.0);
                let other = at_least.and_then(|f| f[t]).unwrap_or(0.0);
                paths[t].map(|p| p.max(forward).max(other))
            })
            .collect();
        let mut floors = Floors {
            path_bounds,
            exposure_floor,
            from_here_on: vec![f64::INFINITY; horizon + 2],
        };
        for t in (0..=horizon).rev() {
            floors.from_here_on[t] = floors.from_here_on[t + 1]
                .min(floors.objective_floor(s, t).unwrap_or(f64::INFINITY));
        }
        floors
    }

    /// The objective floor of an arrival at step t: μ1·t·Δt + μ2·(exposure floor).
    fn objective_floor(&self, s: &crate::scenario::Scenario, t: usize) -> Option<f64> {
        let o = &s.objective;
        self.exposure_floor[t].map(|e| o.mu_time * s.time.dt_s * t as f64 + o.mu_risk * e)
    }
}

/// What the workers of one search share: the search so far, the next step to take, which
/// steps are settled (solved, pruned, or bounded by a stopped solve), and a start's step
/// with its model and point, for the worker that takes it.
struct Shared {
    search: Search,
    next: usize,
    settled: Vec<bool>,
    seeded: Option<(usize, model::Built, Option<Vec<f64>>)>,
}

/// The shared state, held by the one worker or behind the workers' lock.
enum Locked<'s> {
    Alone(&'s mut Shared),
    Shared(&'s std::sync::Mutex<Shared>),
}

impl Locked<'_> {
    fn with<R>(&mut self, f: impl FnOnce(&mut Shared) -> R) -> R {
        match self {
            Locked::Alone(shared) => f(shared),
            Locked::Shared(lock) => f(&mut lock.lock().expect("no worker panicked")),
        }
    }
}

/// What a worker does next.
enum Next {
    /// Build and solve this step's model, with the best objective so far as its cutoff.
    Solve(usize, Option<f64>),
    /// Solve the start's step on the model and MIP start (if the start is a point of it)
    /// already at hand.
    SolveSeeded(usize, Box<model::Built>, Option<Vec<f64>>),
    /// Nothing left: every remaining step is bounded, or the search stopped.
    Done,
}

impl<'a> StepSearch<'a> {
    fn new(
        analysis: &'a Analysis<'a>,
        base: &'a SolveOptions,
        with: Strengthenings,
        start: Option<&Trajectory>,
        bound_target: Option<f64>,
        prior_nodes: u64,
    ) -> StepSearch<'a> {
        let s = analysis.scenario();
        let path_bounds = analysis.path_bounds().filter(|_| with.path_bounds);
        let horizon = s.time.horizon_steps as usize;
        let earliest = analysis.earliest_arrival().max(1);
        let mut steps = StepSearch {
            analysis,
            base,
            horizon,
            earliest,
            order: Vec::new(),
            cell_splits: with.cell_splits,
            start_first: false,
            quick: Floors::new(analysis, path_bounds.map(Cow::Borrowed), None),
            fine: OnceLock::new(),
            bound_target,
            prior_nodes,
        };
        // A start's own arrival step goes first, its point being the first incumbent; then
        // the steps in order, the small early models giving the later, larger ones their
        // cutoffs.
        let start_step = start
            .map(Trajectory::arrival_step)
            .filter(|a| (earliest..=horizon).contains(a));
        steps.order = start_step
            .into_iter()
            .chain((earliest..=horizon).filter(|&t| Some(t) != start_step))
            .collect();
        steps.start_first = start_step.is_some();
        steps
    }

    /// Builds the start's step t and takes the start as a point of it: the search's first
    /// incumbent (where it is one, and none is better), and the model and MIP start that
    /// step's solve takes (none where the build proves the step empty).
    fn seed(
        &self,
        shared: &mut Shared,
        t: usize,
        trajectory: &Trajectory,
        solver: &dyn MilpSolver,
        deadline: Instant,
    ) -> Result<(), crate::Error> {
        let build_start = Instant::now();
        let built = self.build(t, None);
        shared.search.build_time_s += build_start.elapsed().as_secs_f64();
        shared.seeded = None;
        if let Ok(built) = built {
            let (values, time_s) =
                start_values(&built, trajectory, self.base, remaining_s(deadline), solver)?;
            shared.search.solve_time_s += time_s;
            if let Some(values) = &values {
                let objective = built.milp.objective(values) + built.objective_offset;
                if shared
                    .search
                    .best
                    .as_ref()
                    .is_none_or(|b| objective < b.objective)
                {
                    shared.search.best = Some(Best {
                        objective,
                        built: built.clone(),
                        values: values.clone(),
                    });
                }
            }
            shared.seeded = Some((t, built, values));
        }
        Ok(())
    }

    /// The floors in use: the finer grid's once the search has moved to it.
    fn floors(&self) -> &Floors<'a> {
        self.fine
            .get()
            .and_then(Option::as_ref)
            .unwrap_or(&self.quick)
    }

    /// Moves to the finer grid's floors when the search has proven hard (at most once;
    /// a worker arriving while the other computes them waits for them), and with an
    /// incumbent `best_objective` on to those of the corridor it leaves on a grid finer
    /// still ([`PathBounds::finer_within`]): they bound only the points better than the
    /// incumbent's settling level, which is all the search asks of its floors (every later
    /// incumbent, and so every later level, is lower).
    /// Returns whether this call changed the floors in use.
    fn refine_floors(&self, nodes_so_far: u64, best_objective: Option<f64>) -> bool {
        // Without path bounds (switched off, or too large a grid) there is nothing to refine.
        if self.quick.path_bounds.is_none()
            || nodes_so_far < FINE_BOUNDS_AFTER_NODES
            || self.fine.get().is_some()
        {
            return false;
        }
        self.fine
            .get_or_init(|| {
                let analysis = self.analysis;
                let fine = analysis.fine_path_bounds()?;
                let floors = Floors::new(
                    analysis,
                    Some(Cow::Borrowed(fine)),
                    Some(&self.quick.exposure_floor),
                );
                let s = analysis.scenario();
                let cutoffs = best_objective.and_then(|b| {
                    (0..=self.horizon)
                        .map(|t| self.exposure_cutoff(b, t))
                        .collect::<Option<Vec<f64>>>()
                });
                let finer = cutoffs
                    .and_then(|c| fine.finer_within(s, analysis.table(), analysis.reach(), &c));
                match finer {
                    Some(finer) => Some(Floors::new(
                        analysis,
                        Some(Cow::Owned(finer)),
                        Some(&floors.exposure_floor),
                    )),
                    None => Some(floors),
                }
            })
            .is_some()
    }

    /// Per arrival step, the exposure (D·s) below which a trajectory arriving then lies below
    /// `best_objective`'s settling level; `None` without a risk weight.
    fn exposure_cutoff(&self, best_objective: f64, t: usize) -> Option<f64> {
        let s = self.analysis.scenario();
        let o = &s.objective;
        (o.mu_risk > 0.0).then(|| {
            let wanted = self.level(best_objective);
            (wanted - o.mu_time * s.time.dt_s * t as f64) / o.mu_risk
        })
    }

    fn objective_floor(&self, t: usize) -> Option<f64> {
        self.floors().objective_floor(self.analysis.scenario(), t)
    }

    /// Within the gap of the incumbent is as good as it (or at the bound target, where that
    /// lies just within the gap: [`settling_level`]).
    fn no_better(&self, lower: f64, best: &Option<Best>) -> bool {
        best.as_ref()
            .is_some_and(|b| lower >= self.level(b.objective))
    }

    /// The level a bound must reach to settle a step against a best objective J: J less the
    /// gap, or a bound target lying just within it ([`settling_level`]). What an optimal
    /// search proves (HiGHS measures its gap on the model's objective without the arrival
    /// step's constant time term, which only makes it the tighter on J).
    fn level(&self, best_objective: f64) -> f64 {
        settling_level(best_objective, self.base.mip_rel_gap, self.bound_target)
    }

    /// The model of arrival step t with its path inequalities and split binaries;
    /// `best_objective` (J) spares the cells whose every route is worse.
    fn build(
        &self,
        t: usize,
        best_objective: Option<f64>,
    ) -> Result<model::Built, ProvenInfeasible> {
        model::build_from(self.analysis, BuildOptions::strengthened(Some(t))).map(|mut built| {
            if let Some(paths) = self.floors().path_bounds.as_deref() {
                // Only points better than the incumbent (by more than the gap) matter.
                let cutoff = best_objective.and_then(|b| self.exposure_cutoff(b, t));
                path_cuts::add_path_cuts(&mut built, paths, t, cutoff);
            }
            if self.cell_splits {
                // After the path inequalities: the splits divide only the cells they leave.
                model::splits::add_cell_splits(&mut built, self.analysis.table());
            }
            built
        })
    }

    /// The next step to solve, settling on the way the steps the bounds prune.
    fn next(&self, shared: &mut Shared) -> Next {
        let s = self.analysis.scenario();
        let (mu_time, mu_risk, dt) = (s.objective.mu_time, s.objective.mu_risk, s.time.dt_s);
        while !shared.search.stopped && shared.next < self.order.len() {
            let k = shared.next;
            let t = self.order[k];
            let first_of_start = k == 0 && self.start_first;
            let floors = self.floors();
            if !first_of_start
                && (!floors.from_here_on[t].is_finite()
                    || self.no_better(floors.from_here_on[t], &shared.search.best))
            {
                // Every later step is bounded too.
                shared.next = self.order.len();
                break;
            }
            shared.next += 1;
            if let Some((seeded_t, built, values)) = shared.seeded.take() {
                debug_assert_eq!(seeded_t, t, "the start's step goes first");
                return Next::SolveSeeded(t, Box::new(built), values);
            }
            let own_bound = floors.exposure_floor[t].and_then(|floor| {
                self.analysis
                    .least_exposure(t)
                    .map(|e| mu_time * dt * t as f64 + mu_risk * e.max(floor))
            });
            let skip = match own_bound {
                None => true,
                Some(lower) => {
                    // The budget row sums the cap's planes (the guaranteed ones by default):
                    // its pre-check bounds those, not the objective's.
                    self.no_better(lower, &shared.search.best)
                        || s.objective.exposure_budget.is_some_and(|b| {
                            self.analysis
                                .least_cap_exposure(t, floors.path_bounds.is_some())
                                .is_none_or(|e| e > b)
                        })
                }
            };
            if skip {
                shared.search.subproblems.push(Subproblem::pruned(t));
                shared.settled[t] = true;
                continue;
            }
            return Next::Solve(t, shared.search.best.as_ref().map(|b| b.objective));
        }
        Next::Done
    }

    /// One worker: takes steps until none is left, solving each with `solver`.
    fn work(
        &self,
        locked: &mut Locked<'_>,
        solver: &dyn MilpSolver,
        deadline: Instant,
        shared_cutoff: Option<&SharedCutoff>,
    ) -> Result<(), crate::Error> {
        loop {
            let (t, built, cutoff, initial) = match locked.with(|shared| self.next(shared)) {
                Next::Done => return Ok(()),
                // Not cut off by its own start: the start is a point of this very model.
                Next::SolveSeeded(t, built, values) => (t, *built, None, values),
                Next::Solve(t, best) => {
                    let build_start = Instant::now();
                    let built = self.build(t, best);
                    let build_time_s = build_start.elapsed().as_secs_f64();
                    locked.with(|shared| shared.search.build_time_s += build_time_s);
                    match built {
                        Ok(built) => (t, built, Some(best), None),
                        Err(ProvenInfeasible(_)) => {
                            locked.with(|shared| {
                                shared.search.subproblems.push(Subproblem::pruned(t));
                                shared.settled[t] = true;
                            });
                            continue;
                        }
                    }
                }
            };
            // `cutoff`: None for the start's step, else the best objective when it was taken.
            // The start's step is left to HiGHS's own gap rule, unless a bound target asks
            // for the cutoff's levels (the start is then the group's best already).
            let own_cutoff = shared_cutoff.filter(|c| cutoff.is_some() || c.target.is_some());
            let Some(options) = step_options(
                &built,
                self.base,
                deadline,
                cutoff.flatten(),
                initial,
                own_cutoff,
            ) else {
                locked.with(|shared| shared.search.out_of_time());
                return Ok(());
            };
            let result = solver.solve(&built.milp, &options)?;
            let (go_on, nodes_so_far, best) = locked.with(|shared| {
                let (go_on, bounded) = shared.search.record(built, Some(t), result);
                shared.settled[t] = bounded;
                let best = shared.search.best.as_ref().map(|b| b.objective);
                if let (Some(c), Some(best)) = (shared_cutoff, best) {
                    c.offer(best);
                }
                (go_on, shared.search.nodes, best)
            });
            if !go_on {
                return Ok(());
            }
            // The finer floors are part of building the models that follow; once they are
            // in place, the solve loop neither times nor locks for them.
            if self.fine.get().is_none() {
                let refine_start = Instant::now();
                self.refine_floors(nodes_so_far + self.prior_nodes, best);
                let refine_time_s = refine_start.elapsed().as_secs_f64();
                locked.with(|shared| shared.search.build_time_s += refine_time_s);
            }
        }
    }

    /// The search's end: optimal when nothing stopped it; else its bound is the least of the
    /// stopped solves' bounds, the floors of the steps left unsettled and the best objective's
    /// settling level (the settled steps were solved to that level, not further).
    fn finish(&self, shared: Shared) -> Search {
        let Shared {
            mut search,
            settled,
            ..
        } = shared;
        if search.stopped {
            let unexplored = (self.earliest..=self.horizon)
                .filter(|&u| !settled[u])
                .filter_map(|u| self.objective_floor(u))
                .fold(f64::INFINITY, f64::min);
            if unexplored.is_finite() {
                search.best_bound =
                    Some(search.best_bound.map_or(unexplored, |b| b.min(unexplored)));
            }
            if let Some(best) = &search.best {
                let settled = self.level(best.objective);
                search.best_bound = Some(search.best_bound.map_or(settled, |b| b.min(settled)));
            }
        } else if let Some(best) = &search.best {
            search.status = PlanStatus::Optimal;
            search.best_bound = Some(self.level(best.objective));
        }
        // The gap the bound reached: the one asked, or less where a bound target tightened it.
        if let Some(best) = &search.best {
            search.mip_rel_gap =
                settling_gap(best.objective, self.base.mip_rel_gap, self.bound_target);
        }
        search
    }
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
    let mut search = Search::new(base.mip_rel_gap);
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
        search.best_bound = Some(search.proven_bound(best.objective));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanOptions;
    use crate::scenario::Scenario;

    /// Once hard, a search with an incumbent moves to the floors of its corridor, on a grid
    /// twice as fine as the finer grid's. With an incumbent 1 % worse than the paper
    /// optimum, the optimum is one of the points the floors must bound: its step's floor
    /// stays at or below its objective, and never below the quick floor.
    #[test]
    fn a_hard_search_with_an_incumbent_moves_to_its_corridor() {
        let s = Scenario::paper_fig6();
        let report = crate::plan(&s, &PlanOptions::default()).expect("plans");
        let (j, arrival) = (report.objective.unwrap(), report.arrival_step().unwrap());
        let detection = crate::risk::DetectionModel::from_scenario(&s);
        let table = crate::risk::RiskTable::from_scenario(&s, &detection);
        let analysis = Analysis::of(&s, &table);
        let base = SolveOptions::default();
        let with = Strengthenings {
            path_bounds: true,
            cell_splits: true,
        };
        let steps = StepSearch::new(&analysis, &base, with, None, None, 0);
        let incumbent = 1.01 * j;
        steps.refine_floors(FINE_BOUNDS_AFTER_NODES - 1, Some(incumbent));
        assert!(steps.fine.get().is_none(), "not hard yet");
        steps.refine_floors(FINE_BOUNDS_AFTER_NODES, Some(incumbent));
        let fine = analysis.fine_path_bounds().expect("a finer grid");
        let corridor = steps.floors().path_bounds.as_deref().expect("path bounds");
        assert!((corridor.cells_per_step() - 2.0 * fine.cells_per_step()).abs() < 1e-12);
        let floor = steps
            .objective_floor(arrival)
            .expect("a floor at the optimum's step");
        let quick = steps.quick.objective_floor(&s, arrival).unwrap();
        assert!(
            floor <= j * (1.0 + 1e-9),
            "floor {floor} above the optimum {j}"
        );
        assert!(floor >= quick, "floor {floor} below the quick {quick}");
    }

    /// A backend that solves the first `real` models with HiGHS, then reports every other as
    /// stopped at a limit with a bound far above any objective (a solve cut short while its
    /// tree holds only poor nodes): what the search may then claim is the settled steps'.
    struct StopsAfter {
        real: usize,
        solves: std::cell::Cell<usize>,
    }

    impl crate::solver::MilpSolver for StopsAfter {
        fn solve(
            &self,
            milp: &crate::model::Milp,
            options: &SolveOptions,
        ) -> Result<crate::solver::SolveResult, crate::solver::SolverError> {
            let n = self.solves.get();
            self.solves.set(n + 1);
            if n < self.real {
                return crate::solver::highs::Highs.solve(milp, options);
            }
            Ok(crate::solver::SolveResult {
                outcome: crate::solver::Outcome::TimeLimit(None),
                stats: crate::solver::SolveStats {
                    best_bound: Some(1e9),
                    ..Default::default()
                },
            })
        }
    }

    /// The small low-altitude mission of the integration tests, planned to `gap`.
    fn small_at_gap(gap: f64) -> (Scenario, PlanOptions) {
        let s = Scenario::from_file(std::path::Path::new("tests/data/low-altitude-small.toml"))
            .unwrap();
        let options = PlanOptions {
            mip_rel_gap: Some(gap),
            ..PlanOptions::default()
        };
        (s, options)
    }

    /// The steps solved before a stop were proven only to the gap: the bound of a stopped
    /// search is at most the best objective less it. (In the backend's world the stopped
    /// step holds nothing below its bound, so the optimum is the settled steps', and they
    /// were solved to within the gap of the best, no closer.)
    #[test]
    fn a_stopped_search_claims_no_more_than_the_gap_of_its_settled_steps() {
        let gap = 1e-2;
        let (s, options) = small_at_gap(gap);
        // Its search solves four steps: the last one stops.
        let solver = StopsAfter {
            real: 3,
            solves: std::cell::Cell::new(0),
        };
        let report = crate::plan_with(&s, &options, &solver).expect("plans");
        assert_eq!(solver.solves.get(), 4, "the search reached its fourth step");
        assert_eq!(report.status, crate::PlanStatus::TimeLimit);
        let (j, bound) = (report.objective.unwrap(), report.best_bound.unwrap());
        assert!(bound <= j * (1.0 - gap) + 1e-9, "bound {bound}, J {j}");
    }

    /// An optimal search run to a loose gap proves that gap, not an exact optimum: its bound
    /// and gap say so (they once read "gap 0.00 %", bound = J).
    #[test]
    fn an_optimal_search_at_a_loose_gap_reports_that_gap() {
        let gap = 1e-2;
        let (s, options) = small_at_gap(gap);
        let report = crate::plan(&s, &options).expect("plans");
        assert_eq!(report.status, crate::PlanStatus::Optimal);
        let (j, bound) = (report.objective.unwrap(), report.best_bound.unwrap());
        assert!(bound <= j * (1.0 - gap) + 1e-9, "bound {bound}, J {j}");
        let reported = report.mip_gap.expect("an optimal plan has a gap");
        assert!(reported >= gap * (1.0 - 1e-9), "gap {reported}");
    }

    /// The scenario's plan proven to a gap of 0 (the bound-target tests' reference).
    fn proven_exactly(s: &Scenario) -> crate::Report {
        let exact = PlanOptions {
            mip_rel_gap: Some(0.0),
            ..PlanOptions::default()
        };
        crate::plan(s, &exact).expect("plans")
    }

    /// Started from its own optimum with a target 0.1 % below it and a 0.2 % gap, the paper
    /// scenario is proven to 0.1 %: same optimum, the bound J·(1 − gap) at the target. (The
    /// start is the exact optimum: from a start only within the gap of it, the search may find
    /// a better incumbent, and the bound then stops at its J·(1 − gap), below the target.)
    #[test]
    fn a_bound_target_proves_the_steps_to_the_gap_it_needs() {
        let s = Scenario::paper_fig6();
        let first = proven_exactly(&s);
        let optimum = first.objective.expect("an optimum");
        let loose = PlanOptions {
            mip_rel_gap: Some(2e-3),
            ..PlanOptions::default()
        };
        let target = optimum * (1.0 - 1e-3);
        let aimed = crate::plan(
            &s,
            &PlanOptions {
                bound_target: Some(target),
                ..loose.starting_from(first.trajectory.as_ref())
            },
        )
        .expect("plans");
        assert_eq!(aimed.status, crate::PlanStatus::Optimal);
        let gap = aimed.solved_to_gap.expect("a gap");
        assert!((gap - 1e-3).abs() < 1e-6, "{gap}");
        let j = aimed.objective.unwrap();
        assert!(j <= optimum + 1e-6, "{j} above the start's {optimum}");
        assert!(j * (1.0 - gap) >= target - 1e-6, "{j}, gap {gap}");
    }

    /// Started from a worse trajectory (the fastest plan, μ2 = 0), with a target 0.1 % below
    /// the optimum and a 0.2 % gap, the paper scenario is proven to the target: the steps'
    /// levels follow the incumbent down to the optimum (a gap tightened from the start alone
    /// would end at J·(1 − 0.2 %), below the target).
    #[test]
    fn a_bound_target_is_reached_from_a_start_worse_than_the_optimum() {
        let s = Scenario::paper_fig6();
        let optimum = proven_exactly(&s).objective.expect("an optimum");
        let mut fastest = s.clone();
        fastest.objective.mu_risk = 0.0;
        let start = crate::plan(&fastest, &PlanOptions::default()).expect("plans");
        let start_j = crate::polish::exact_objective(&s, start.trajectory.as_ref().unwrap());
        assert!(
            start_j > optimum * 1.01,
            "start {start_j}, optimum {optimum}"
        );
        let target = optimum * (1.0 - 1e-3);
        // One worker (the search's own cutoff applies the levels) and two (the shared one).
        for threads in [1, 2] {
            let aimed = crate::plan(
                &s,
                &PlanOptions {
                    mip_rel_gap: Some(2e-3),
                    bound_target: Some(target),
                    threads,
                    ..PlanOptions::default().starting_from(start.trajectory.as_ref())
                },
            )
            .expect("plans");
            assert_eq!(aimed.status, crate::PlanStatus::Optimal);
            let j = aimed.objective.unwrap();
            assert!(
                j <= optimum * (1.0 + 1e-6),
                "{threads}: {j} above {optimum}"
            );
            let bound = aimed.best_bound.expect("a bound");
            assert!(
                bound >= target - 1e-6,
                "{threads}: bound {bound} below {target}"
            );
            let gap = aimed.solved_to_gap.expect("a gap");
            assert!(
                gap < 2e-3 && j * (1.0 - gap) >= target - 1e-6,
                "{j}, gap {gap}"
            );
        }
    }

    /// A search that follows hard ones (`prior_nodes`) from a start moves to the finer floors
    /// before its first solve: the 1.5 km, μ2 = 20 plan from its own optimum reaches the same
    /// optimum, and the start's step, solved first, has a model whose corridor of the finer
    /// floors left fewer cell binaries (87 against 119 when measured), where the search
    /// without prior nodes never moves (it takes under 200 nodes).
    #[test]
    fn a_search_after_hard_ones_takes_the_finer_floors_from_its_first_solve() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("benches/scenarios/low-1500m-mu20.toml");
        let s = Scenario::from_file(&path).expect("the bench scenario reads");
        let first = crate::plan(&s, &PlanOptions::default()).expect("plans");
        let from = |prior_nodes| {
            crate::plan(
                &s,
                &PlanOptions {
                    prior_nodes,
                    ..PlanOptions::default().starting_from(first.trajectory.as_ref())
                },
            )
            .expect("plans")
        };
        let (fresh, after) = (from(0), from(super::FINE_BOUNDS_AFTER_NODES));
        assert!(
            fresh.nodes < super::FINE_BOUNDS_AFTER_NODES,
            "{}",
            fresh.nodes
        );
        let (j0, j1) = (fresh.objective.unwrap(), after.objective.unwrap());
        assert_eq!(after.status, crate::PlanStatus::Optimal);
        assert!((j0 - j1).abs() <= 1e-6 * j0, "{j0} against {j1}");
        let start_step = first.arrival_step();
        let binaries = |r: &crate::Report| {
            let p = &r.subproblems[0];
            assert_eq!(p.arrival_step, start_step, "the start's step goes first");
            p.model.binaries
        };
        assert!(
            binaries(&after) < binaries(&fresh),
            "{} against {}",
            binaries(&after),
            binaries(&fresh)
        );
    }
}
