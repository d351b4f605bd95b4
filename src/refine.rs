//! Iterative refinement of the risk cells along the planned trajectory (`--refine TOL`).
//!
//! Round k plans the scenario with its current breakpoints ([`crate::plan()`], unchanged), then
//! looks at the largest relative error |D_L − D| / D along the trajectory (docs/model.md, "What a
//! solution reports"). If it is at most TOL the refinement has converged. Otherwise every cell
//! that holds a step with an error above TOL (and that a smaller cell can still improve, see
//! below) is halved in x and in y — its midpoints become
//! explicit breakpoints `risk.x_breaks_km` / `risk.y_breaks_km`, so the grid stays a grid and
//! the model stays the canonical one (docs/model.md allows any breakpoints) — and the scenario is
//! planned again. Each round is reported.
//!
//! It stops without converging, and says why, when
//! - every step whose error is above TOL is already within 5 % of the error its fit leaves with
//!   any cell size: the fit's plane on a tiny cell around the step (0.1 % of the step's cell)
//!   still misses D at the trajectory's heading by more than TOL. This is the heading error: the least-squares fit has no velocity terms (D
//!   is even in v), so as its cells shrink it tends to the mean of D over its 8 sample headings,
//!   not to D at the heading flown; the conservative fit tends to the worst heading;
//! - the next split would exceed the cap on breakpoints per axis or the round cap;
//! - a round finds no trajectory (infeasible, or a limit without an incumbent); the result is
//!   then the last round that had one.
//!
//! # On the detection probability (`--refine-on probability`)
//!
//! The largest relative error is a poor criterion for a probability: far from the radars g is
//! tiny and harmless for P_detect, but its relative error is huge and a finer grid there buys
//! nothing. With [`RefineCriterion::Probability`] (radars with P_D models only) the round's
//! figure is the relative error of the mission's detection probability,
//!
//! ```text
//! |P_true − P_lin| / P_true,   P_true = 1 − Π_t (1 − p_t) (exact),   P_lin = 1 − exp(−Σ_t max(0, g_L,t)),
//! ```
//!
//! P_lin being what the MILP believes (its exposure Σ e_t is Σ g_L; a budget
//! `detection_probability_max = p` is P_lin ≤ p). Relative rather than absolute so that TOL
//! means the same at P = 50 % and at P = 1e-6, and so that a budget p is kept in truth within
//! p·(1 + TOL). Since P = 1 − e^{−G} is concave in G = Σ g, |ΔP|/P ≤ |ΔG|/G roughly: the error
//! of the whole sum counts, which the steps that carry most of g dominate. So the cells split
//! are those of the steps whose absolute error |max(0, g_L,t) − g_t| exceeds an even share
//! TOL·G_true/n of the allowed error (n steps; when none does, the step with the largest
//! error), skipping steps already at their fit's floor as above.

use serde::Serialize;

use crate::observe::Observer;
use crate::plan::{PlanOptions, plan};
use crate::report::{PlanStatus, Report};
use crate::risk::{RiskFunction, RiskModel, RiskTable};
use crate::scenario::MAX_CELLS_PER_AXIS;
use crate::scenario::Scenario;

/// A step whose error is within this factor of its limit error counts as at its floor.
///
/// (The criteria's module docs continue here.)
///
/// # On the exposure (`--refine-on exposure`), and shadows
///
/// With terrain masking (`[terrain]`) the risk jumps where a shadow begins, and a cell that
/// straddles a shadow's edge gets a plane between the two sides: it under-rates the visible
/// side and over-rates the masked one, and the MILP steers into the under-rated parts. The
/// largest relative error cannot see the over-rated steps (D = 0 there), nor weigh the steps
/// by what they carry. [`RefineCriterion::Exposure`] takes the relative error of the whole
/// exposure, |E_true − E_lin| / E_true with E = Σ_t max(0, D_L,t)·Δt and Σ_t D_t·Δt, as its
/// figure, and splits the cells of the steps whose absolute error |max(0, D_L,t) − D_t|·Δt
/// exceeds an even share TOL·E_true/n of it (n steps; when none does, the step with the
/// largest), masked steps (D = 0, a plane above 0) included: the cells follow the shadows'
/// edges where the plan flies. (The grid stays a tensor grid: a split adds a breakpoint
/// across the whole region, not only at the edge; see docs/terrain.md.)
const FLOOR_MARGIN: f64 = 1.05;

/// What a refinement drives below its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RefineCriterion {
    /// The largest relative error |D_L − D| / D along the trajectory (the default).
    #[default]
    Error,
    /// The relative error of the mission's detection probability, |P_true − P_lin| / P_true
    /// (module docs); only where every radar has a P_D model.
    Probability,
    /// The relative error of the whole exposure, |E_true − E_lin| / E_true (module docs, "On
    /// the exposure"): the criterion for masked risk, where a cell straddling a shadow's edge
    /// under-rates one side and over-rates the other.
    Exposure,
}

/// Limits of a refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// Stop when the criterion's figure is at most this.
    pub tolerance: f64,
    /// Which figure the tolerance applies to.
    pub criterion: RefineCriterion,
    /// Largest number of planning rounds (the first, unrefined one included).
    pub max_rounds: usize,
    /// Largest number of cells per axis.
    pub max_cells_per_axis: usize,
}

impl RefineOptions {
    /// The defaults for a tolerance on the largest relative error: 8 rounds, up to 64 cells
    /// per axis.
    pub fn new(tolerance: f64) -> RefineOptions {
        RefineOptions {
            tolerance,
            criterion: RefineCriterion::Error,
            max_rounds: 8,
            max_cells_per_axis: 64.min(MAX_CELLS_PER_AXIS as usize),
        }
    }
}

/// One round: the grid it planned with and what came out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Round {
    /// 0 for the unrefined grid.
    pub round: usize,
    /// Cells [nx, ny].
    pub cells: [usize; 2],
    /// How the plan ended.
    pub status: PlanStatus,
    /// Largest |D_L − D| / D along the trajectory.
    pub max_rel_error: Option<f64>,
    /// Linearised exposure Σ max(0, D_L)·Δt.
    pub exposure_linear: Option<f64>,
    /// True exposure Σ D·Δt.
    pub exposure_true: Option<f64>,
    /// Exact P_detect where the radars have P_D models.
    pub detection_probability: Option<f64>,
    /// P_detect as the model sees it, 1 − exp(−Σ max(0, g_L)), where the radars have P_D
    /// models.
    pub detection_probability_linear: Option<f64>,
    /// |P_true − P_lin| / P_true, where the radars have P_D models and P_true > 0.
    pub probability_rel_error: Option<f64>,
    /// Arrival time, s.
    pub arrival_time_s: Option<f64>,
    /// Binaries of the model that gave the trajectory.
    pub binaries: usize,
    /// Solver time, s.
    pub solve_time_s: f64,
}

impl Round {
    /// |E_true − E_lin| / E_true, where E_true > 0.
    pub fn exposure_rel_error(&self) -> Option<f64> {
        match (self.exposure_true, self.exposure_linear) {
            (Some(t), Some(l)) if t > 0.0 => Some((t - l).abs() / t),
            _ => None,
        }
    }

    fn of(round: usize, s: &Scenario, r: &Report) -> Round {
        let e = r.exposure.as_ref();
        let p_true = e.and_then(|e| e.detection_probability);
        let p_lin = e
            .filter(|e| e.detection_probability.is_some())
            .map(|e| crate::risk::probability::probability_of_exposure(e.exposure_linear));
        Round {
            round,
            cells: [s.x_breaks_km().len() - 1, s.y_breaks_km().len() - 1],
            status: r.status,
            max_rel_error: e.and_then(|e| e.max_rel_linearization_error),
            exposure_linear: e.map(|e| e.exposure_linear),
            exposure_true: e.map(|e| e.exposure_true),
            detection_probability: p_true,
            detection_probability_linear: p_lin,
            probability_rel_error: match (p_true, p_lin) {
                (Some(p), Some(l)) if p > 0.0 => Some((p - l).abs() / p),
                _ => None,
            },
            arrival_time_s: r.arrival_time_s(),
            binaries: r.model.binaries,
            solve_time_s: r.solve_time_s,
        }
    }
}

/// What a refinement did.
#[derive(Debug, Clone)]
pub struct Refinement {
    /// Every round, in order.
    pub rounds: Vec<Round>,
    /// The last round's report, or the last one with a trajectory when the last round found
    /// none.
    pub report: Report,
    /// The scenario of that round (with its breakpoints).
    pub scenario: Scenario,
    /// The criterion and tolerance it ran with.
    pub criterion: RefineCriterion,
    /// The tolerance.
    pub tolerance: f64,
    /// True when the last round's figure is within the tolerance.
    pub converged: bool,
    /// Why it stopped, in words.
    pub stop: String,
}

/// Refines the cells along the trajectory until the criterion's figure is at most the
/// tolerance (module docs); iteration k of `observer` is round k.
///
/// # Errors
///
/// [`crate::Error::Refine`] for the probability criterion on a scenario whose radars have no
/// P_D model; otherwise what [`plan`] returns.
pub fn refine(
    scenario: &Scenario,
    plan_options: &PlanOptions,
    options: &RefineOptions,
    observer: &dyn Observer<Round>,
) -> Result<Refinement, crate::Error> {
    if options.criterion == RefineCriterion::Probability
        && !RiskFunction::from_scenario(scenario).has_probability()
    {
        return Err(crate::Error::Refine(
            "--refine-on probability: the radars of this scenario have no P_D model (they are the \
             ellipsoid D, not a probability); give every radar one in [[detection.radars]] \
             (model = \"radar-equation\" or \"table\"), or refine on the error \
             (--refine-on error)"
                .into(),
        ));
    }
    let mut s = scenario.clone();
    let mut rounds = Vec::new();
    // The last round that gave a trajectory, kept in case a finer grid gives none.
    let mut last_good: Option<(Report, Scenario)> = None;
    // The previous round's trajectory is a point of the next, finer model (only the cells
    // differ): its MIP start.
    let mut previous: Option<crate::Trajectory> = None;
    // The nodes of the rounds so far: a round after hard ones starts on the finer floors.
    let mut prior_nodes = 0;
    loop {
        observer.started(rounds.len());
        let report = plan(
            &s,
            &PlanOptions {
                prior_nodes,
                ..plan_options.starting_from(previous.as_ref())
            },
        )?;
        prior_nodes += report.nodes;
        if report.trajectory.is_some() {
            previous = report.trajectory.clone();
        }
        let round = Round::of(rounds.len(), &s, &report);
        observer.finished(round.round, &round);
        rounds.push(round);
        match next_grid(
            &s,
            &report,
            &rounds[rounds.len() - 1],
            options,
            rounds.len(),
        ) {
            Ok((xs, ys)) => {
                let finer = Scenario {
                    risk: crate::scenario::Risk {
                        x_breaks_km: Some(xs),
                        y_breaks_km: Some(ys),
                        ..s.risk.clone()
                    },
                    ..s.clone()
                };
                last_good = Some((report, std::mem::replace(&mut s, finer)));
            }
            Err((converged, mut stop)) => {
                let (report, scenario) = match last_good {
                    Some(good) if report.trajectory.is_none() => {
                        stop.push_str(&format!(
                            "; the result is round {}'s, the last with a trajectory",
                            rounds.len() - 2
                        ));
                        good
                    }
                    _ => (report, s),
                };
                return Ok(Refinement {
                    rounds,
                    report,
                    scenario,
                    criterion: options.criterion,
                    tolerance: options.tolerance,
                    converged,
                    stop,
                });
            }
        }
    }
}

/// The breakpoints of the next round, or (converged, why) when the refinement stops.
fn next_grid(
    s: &Scenario,
    report: &Report,
    round: &Round,
    options: &RefineOptions,
    rounds_done: usize,
) -> Result<(Vec<f64>, Vec<f64>), (bool, String)> {
    let tol = options.tolerance;
    let probability = options.criterion == RefineCriterion::Probability;
    let exposure = options.criterion == RefineCriterion::Exposure;
    // Both weigh the steps by their absolute error against an even share of the sum.
    let by_share = probability || exposure;
    let Some(trajectory) = report.trajectory.as_ref() else {
        return Err((
            false,
            format!(
                "round {} found no trajectory ({})",
                rounds_done - 1,
                report.status.word()
            ),
        ));
    };
    let (figure, what) = if probability {
        (
            round.probability_rel_error,
            "relative error of the detection probability",
        )
    } else if exposure {
        (round.exposure_rel_error(), "relative error of the exposure")
    } else {
        (
            report.exposure.and_then(|e| e.max_rel_linearization_error),
            "largest relative error along the trajectory",
        )
    };
    match figure {
        None => {
            return Err((
                true,
                "no radar sees the trajectory: nothing to refine".into(),
            ));
        }
        Some(e) if e <= tol => {
            return Err((
                true,
                format!(
                    "converged: {what} {:.2} % ≤ {:.2} %",
                    100.0 * e,
                    100.0 * tol
                ),
            ));
        }
        Some(_) => {}
    }
    let model = RiskFunction::from_scenario(s);
    // The cells the round's plan was fitted on.
    let table = report
        .table
        .clone()
        .unwrap_or_else(|| std::sync::Arc::new(RiskTable::from_scenario(s, &model)));
    let dt = trajectory.dt_s;
    // Every step seen by a radar: (t, its cell, D, D_L).
    let steps: Vec<(usize, usize, f64, f64)> = trajectory
        .states
        .iter()
        .enumerate()
        .skip(1)
        .filter_map(|(t, st)| {
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            let d = model.value(x, y, vx, vy);
            let i = report.cell_at_step(&table, t, [x, y])?;
            let dl = table.value(i, x, y, vx, vy);
            // With the exposure criterion a masked step the plane over-rates counts too.
            (d > 0.0 || (exposure && dl > 0.0)).then_some((t, i, d, dl))
        })
        .collect();
    let wanted: Vec<(usize, usize, f64, f64)> = if by_share {
        // An even share of the allowed error of Σ g, or else the worst step.
        let share = tol * round.exposure_true.unwrap_or(0.0) / steps.len().max(1) as f64;
        let abs = |&(_, _, d, dl): &(usize, usize, f64, f64)| (dl.max(0.0) - d).abs() * dt;
        let over: Vec<_> = steps.iter().copied().filter(|st| abs(st) > share).collect();
        if over.is_empty() {
            steps
                .iter()
                .copied()
                .max_by(|a, b| abs(a).total_cmp(&abs(b)))
                .into_iter()
                .collect()
        } else {
            over
        }
    } else {
        steps
            .iter()
            .copied()
            .filter(|&(_, _, d, dl)| (dl - d).abs() / d > tol)
            .collect()
    };
    let (mut xs, mut ys) = (s.x_breaks_km(), s.y_breaks_km());
    let mut floor_worst: Option<(usize, f64)> = None;
    let mut split = 0;
    for (t, i, d, dl) in wanted {
        let cell = table.cells[i];
        if d <= 0.0 {
            // Masked, over-rated: a cell shrunk to the step follows the shadow (D_L → 0).
            split += halve_cell(&mut xs, &mut ys, cell.x_km, cell.y_km);
            continue;
        }
        let error = (dl - d).abs() / d;
        // Split while a smaller cell can still help: the error is clearly above what the fit
        // leaves on a cell shrunk to a point (and, on the error criterion, that floor is
        // above the tolerance: below it a split can still reach the tolerance).
        let floor = limit_error(s, &model, cell.x_km, cell.y_km, &trajectory.states[t]);
        if (by_share || floor > tol) && error <= FLOOR_MARGIN * floor {
            if floor_worst.is_none_or(|(_, f)| floor > f) {
                floor_worst = Some((t, floor));
            }
            continue;
        }
        split += halve_cell(&mut xs, &mut ys, cell.x_km, cell.y_km);
    }
    if split == 0 {
        return Err((
            false,
            match floor_worst {
                Some((t, f)) => format!(
                    "cannot reach {:.2} %: at step {t} even a cell shrunk to a point leaves {:.2} % error with the {} fit \
                     (its plane cannot follow D at the heading flown; a finer grid does not remove this)",
                    100.0 * tol,
                    100.0 * f,
                    s.risk.fit
                ),
                None => "no cell along the trajectory can be split further".into(),
            },
        ));
    }
    xs.sort_by(f64::total_cmp);
    ys.sort_by(f64::total_cmp);
    if xs.len() - 1 > options.max_cells_per_axis || ys.len() - 1 > options.max_cells_per_axis {
        return Err((
            false,
            format!(
                "stopped at the cap of {} cells per axis (the next split needs {} × {})",
                options.max_cells_per_axis,
                xs.len() - 1,
                ys.len() - 1
            ),
        ));
    }
    if rounds_done >= options.max_rounds {
        return Err((
            false,
            format!("stopped at the cap of {} rounds", options.max_rounds),
        ));
    }
    Ok((xs, ys))
}

/// Adds the midpoints of a cell as breakpoints (unsorted; those already there are skipped) and
/// returns how many were added. The cell splitting of the refinement, shared with the
/// certificate (`crate::certify`).
pub(crate) fn halve_cell(
    xs: &mut Vec<f64>,
    ys: &mut Vec<f64>,
    x_km: [f64; 2],
    y_km: [f64; 2],
) -> usize {
    let mut added = 0;
    for (breaks, range) in [(xs, x_km), (ys, y_km)] {
        let mid = (range[0] + range[1]) / 2.0;
        if !breaks
            .iter()
            .any(|&b| (b - mid).abs() <= 1e-9 * (1.0 + mid.abs()))
        {
            breaks.push(mid);
            added += 1;
        }
    }
    added
}

/// The relative error at one state of the scenario's fit on a cell shrunk to 0.1 % of the
/// given one around the state's position: the error no refinement can remove.
fn limit_error(
    s: &Scenario,
    model: &RiskFunction,
    x_km: [f64; 2],
    y_km: [f64; 2],
    st: &crate::trajectory::State,
) -> f64 {
    let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
    let half = 5e-4 * (x_km[1] - x_km[0]).max(y_km[1] - y_km[0]);
    let mut tiny = s.clone();
    tiny.risk.x_breaks_km = Some(vec![x - half, x + half]);
    tiny.risk.y_breaks_km = Some(vec![y - half, y + half]);
    let table = RiskTable::from_scenario(&tiny, model);
    let d = model.value(x, y, vx, vy);
    (table.value(0, x, y, vx, vy) - d).abs() / d
}
