//! A certified gap to the exact-risk optimum (`solve --certify TOL`): a driver over
//! [`crate::plan()`] and [`crate::polish`].
//!
//! # What is certified
//!
//! The exact-risk problem is docs/model.md's problem with the exact risk function f in the
//! objective, J = μ1·t_arrival + μ2·Σ_{t=1..arrival} f(r_t, v_t)·Δt, and in the budget where
//! there is one. Its optimum J* is bracketed by
//!
//! - **LB**, the best bound of the MILP over the optimistic fit (`risk::optimistic`): that MILP
//!   is a relaxation of the exact problem, so its optimum, and any bound the solver proves on
//!   it, is ≤ J*. The bound taken is min(best bound, objective·(1 − mip_rel_gap)), because the
//!   planner calls an incumbent within the gap optimal. Each round's LB is valid, so the
//!   certificate keeps the largest;
//! - **UB**, the exact J of the best trajectory found that passes the verifier and meets the
//!   exact budget: the polished ([`crate::polish`]) trajectories of the scenario's own fit
//!   (round 0, when that fit is not the optimistic one) and of every round's optimistic MILP.
//!   With `[terrain]` nothing is polished (the masked risk jumps at the shadows' edges): the
//!   UB is the verifier's exact masked J of those MILP trajectories themselves, and the
//!   optimistic planes are fitted to each cell's lower proxy ([`crate::risk::masked`]).
//!
//! The gap is (UB − LB)/UB.
//!
//! # Rounds
//!
//! Each round plans with the optimistic fit, polishes its trajectory, and then halves
//! (`refine::halve_cell`) the cells where that trajectory loses most of the bound: per
//! step the deficit μ2·Δt·(f − max(0, D_L)) ≥ 0, summed per cell; the cells holding 80 % of
//! the total deficit are split. Since UB ≤ J_exact(LB trajectory) and LB ≈ its MILP value,
//! the deficit is what keeps the gap open when the MILP is solved to optimality. It stops
//! when the gap is at most TOL (converged), or at the round cap, the cells-per-axis cap, the
//! time limit (the whole certificate's), or when a round finds no trajectory, saying which.
//! Before splitting, each step of that trajectory flown across the radial direction gets a
//! **heading cut** in its cell ([`optimistic::heading_cut`]: a plane with velocity terms proven
//! below f at every velocity; without heading sectors and terrain), and the splits follow the
//! deficits the cuts leave; a round whose cuts take a quarter of the deficit splits nothing
//! (the next keeps the grid). Cells inherit their parent's cuts (proven on the parent, they hold
//! on every part of it). Heading sectors (`risk.heading_sectors`) are kept as the scenario sets
//! them.

use std::time::Instant;

use serde::Serialize;

use crate::plan::{PlanOptions, plan};
use crate::polish::{PolishOptions, Polished, polish};
use crate::report::{PlanStatus, Report};
use crate::risk::{RiskFunction, RiskModel, RiskTable, optimistic};
use crate::scenario::CapOn;
use crate::scenario::{FitKind, Scenario};
use crate::solution;
use crate::verify;

/// Limits of a certificate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyOptions {
    /// Stop when (UB − LB)/UB is at most this.
    pub tolerance: f64,
    /// Largest number of optimistic rounds.
    pub max_rounds: usize,
    /// Largest number of cells per axis.
    pub max_cells_per_axis: usize,
    /// Wall-clock limit of the whole certificate, seconds.
    pub time_limit_s: f64,
    /// Limits of each polish (its time limit is also capped by what is left).
    pub polish: PolishOptions,
    /// Add heading cuts where the lower-bound trajectories fly across the radial direction
    /// ([`optimistic::heading_cut`]; without heading sectors and terrain only).
    pub heading_cuts: bool,
    /// Plan the lower bounds with the radial bound on this many wedges
    /// (`risk.radial_wedges`, [`crate::risk::radial`]; one radar, no terrain, no altitude
    /// layers), where the scenario does not set it itself.
    pub radial_wedges: Option<usize>,
}

impl CertifyOptions {
    /// Defaults: 8 rounds, up to 64 cells per axis, 120 s.
    pub fn new(tolerance: f64) -> CertifyOptions {
        CertifyOptions {
            tolerance,
            max_rounds: 8,
            max_cells_per_axis: 64,
            time_limit_s: 120.0,
            polish: PolishOptions::default(),
            heading_cuts: true,
            radial_wedges: None,
        }
    }
}

/// Why a certificate stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// The gap is within the tolerance.
    Converged,
    /// The round cap.
    Rounds,
    /// The next refinement would exceed the cells-per-axis cap.
    Size,
    /// The time limit.
    Time,
    /// A round's MILP found no trajectory (infeasible, or a limit without one).
    NoTrajectory,
    /// Interrupted from outside.
    Interrupted,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stop::Converged => "converged",
            Stop::Rounds => "round limit",
            Stop::Size => "size limit",
            Stop::Time => "time limit",
            Stop::NoTrajectory => "no trajectory",
            Stop::Interrupted => "interrupted",
        })
    }
}

/// One round of the certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateRound {
    /// 0 for the first optimistic MILP.
    pub round: usize,
    /// Cells [nx, ny] of the optimistic grid.
    pub cells: [usize; 2],
    /// Binaries of the optimistic model that gave the trajectory.
    pub binaries: usize,
    /// Heading cuts of the round's table (all cells).
    pub heading_cuts: usize,
    /// True for a round that re-solved the previous round's model, unchanged, to the tighter
    /// gap the tolerance needed (that round's optimum lay just above the target).
    pub proof_only: bool,
    /// How the optimistic MILP ended.
    pub status: PlanStatus,
    /// This round's lower bound.
    pub lower_bound: Option<f64>,
    /// The best upper bound after this round.
    pub upper_bound: Option<f64>,
    /// Exact J of the optimistic MILP's trajectory before and after its polish.
    pub trajectory_exact: Option<f64>,
    /// Exact J of that trajectory after its polish (where it became feasible).
    pub polished_exact: Option<f64>,
    /// Solver time of the optimistic MILP, s.
    pub solve_time_s: f64,
    /// Build and fit time of the optimistic MILP, s.
    pub build_time_s: f64,
    /// Time of the polish, s.
    pub polish_time_s: f64,
}

/// What a certificate found.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The best lower bound on the exact-risk optimum.
    pub lower_bound: Option<f64>,
    /// Exact J of the reported trajectory.
    pub upper_bound: Option<f64>,
    /// (UB − LB)/UB.
    pub gap: Option<f64>,
    /// True when the gap is within the tolerance.
    pub converged: bool,
    /// Why it stopped.
    pub stop: Stop,
    /// Why, in words.
    pub stop_words: String,
    /// The tolerance asked for.
    pub tolerance: f64,
    /// Round 0's plan with the scenario's own fit: its exact J before and after the polish.
    pub own_fit: Option<(FitKind, f64, Option<f64>)>,
    /// Every optimistic round.
    pub rounds: Vec<CertificateRound>,
    /// The report of the UB trajectory (the trajectory polished, its figures recomputed),
    /// or the last round's report when no UB was found.
    pub report: Report,
    /// The polish that gave the UB trajectory.
    pub polished: Option<Polished>,
    /// Wall-clock time, s.
    pub time_s: f64,
}

/// The JSON `certificate` section.
#[derive(Debug, Serialize)]
struct CertificateJson<'a> {
    lower_bound: Option<f64>,
    upper_bound: Option<f64>,
    gap: Option<f64>,
    converged: bool,
    stop: Stop,
    stop_reason: &'a str,
    tolerance: f64,
    time_s: f64,
    rounds: &'a [CertificateRound],
}

impl Certificate {
    /// The JSON report: the UB trajectory's report with a `certificate` section and, where a
    /// polish gave it, a `polish` section.
    pub fn to_json(&self) -> String {
        let mut value = serde_json::to_value(crate::output::json::JsonReport::of(&self.report))
            .expect("reports serialise");
        let section = CertificateJson {
            lower_bound: self.lower_bound,
            upper_bound: self.upper_bound,
            gap: self.gap,
            converged: self.converged,
            stop: self.stop,
            stop_reason: &self.stop_words,
            tolerance: self.tolerance,
            time_s: self.time_s,
            rounds: &self.rounds,
        };
        if let serde_json::Value::Object(map) = &mut value {
            map.insert(
                "certificate".into(),
                serde_json::to_value(section).expect("certificates serialise"),
            );
            if let Some(p) = &self.polished {
                map.insert(
                    "polish".into(),
                    serde_json::to_value(p).expect("polishes serialise"),
                );
            }
        }
        serde_json::to_string_pretty(&value).expect("reports serialise")
    }

    /// The gap in words ("4.967 %"); `None` without both bounds.
    fn gap_words(&self) -> Option<String> {
        self.gap.map(|g| format!("{:.3} %", 100.0 * g))
    }

    /// The summary line: LB, UB, gap, rounds and why it stopped.
    pub fn summary_line(&self) -> String {
        let num = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.6}"));
        format!(
            "LB {}, UB {}, gap {}, {} round(s), {:.1} s; {}",
            num(self.lower_bound),
            num(self.upper_bound),
            self.gap_words().unwrap_or_else(|| "unknown".into()),
            self.rounds.len(),
            self.time_s,
            self.stop_words
        )
    }

    /// The status of the certified plan: the bracket on the exact-risk optimum decides, not
    /// the status of the MILP its trajectory came from (that MILP's optimum is of its own fit).
    pub fn status_line(&self) -> String {
        let gap = self.gap_words().unwrap_or_else(|| "an unknown gap".into());
        if self.converged {
            format!(
                "certified: exact J within {gap} of the exact-risk optimum (tolerance {} %)",
                100.0 * self.tolerance
            )
        } else {
            format!(
                "NOT certified to {} %: exact J within {gap} of the exact-risk optimum ({})",
                100.0 * self.tolerance,
                self.stop_words
            )
        }
    }
}

/// A valid lower bound on the optimum of the MILP a report comes from (module docs).
/// The objective less its gap counts only for a solve proven optimal: a trajectory found
/// before a limit bounds nothing from below.
pub fn lower_bound_of(report: &Report, mip_rel_gap: f64) -> Option<f64> {
    let relaxed = report
        .objective
        .filter(|_| report.status == PlanStatus::Optimal)
        .map(|j| j - mip_rel_gap * j.abs());
    match (report.best_bound, relaxed) {
        (Some(b), Some(j)) => Some(b.min(j)),
        (b, j) => b.or(j),
    }
}

/// The report of a polished trajectory: the trajectory replaced, J the exact one, the
/// exposure figures (with the scenario's own fit for the linearised one) and the
/// verification recomputed.
pub fn polished_report(s: &Scenario, report: &Report, polished: &Polished) -> Report {
    let model = RiskFunction::from_scenario(s);
    let table = RiskTable::from_scenario(s, &model);
    let tr = polished.trajectory.clone();
    let cells = table.cells_along(&tr);
    let mut out = report.clone();
    out.exposure = Some(solution::exposure_figures(&tr, &cells, &table, &model));
    out.verification = Some(verify::verify(s, &tr));
    out.objective = Some(polished.objective_after);
    // The MILP's bound was on its own, linearised objective, not on the exact J.
    out.best_bound = None;
    out.mip_gap = None;
    out.cells = cells;
    out.trajectory = Some(tr);
    out
}

/// The per-cell deficit Δt·(f − max(0, D_L)) along a trajectory of the optimistic model.
fn deficits(
    s: &Scenario,
    table: &RiskTable,
    model: &RiskFunction,
    report: &Report,
) -> Vec<(usize, f64)> {
    let Some(tr) = &report.trajectory else {
        return Vec::new();
    };
    let mut per_cell = vec![0.0; table.cells.len()];
    for (t, st) in tr.states.iter().enumerate().skip(1) {
        let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
        let Some(i) = report.cell_at_step(table, t, st.position_km) else {
            continue;
        };
        let d = model.value(x, y, vx, vy) - table.value(i, x, y, vx, vy).max(0.0);
        per_cell[i] += s.time.dt_s * d.max(0.0);
    }
    let mut cells: Vec<(usize, f64)> = per_cell
        .into_iter()
        .enumerate()
        .filter(|(_, d)| *d > 0.0)
        .collect();
    cells.sort_by(|a, b| b.1.total_cmp(&a.1));
    cells
}

/// Heading cuts ([`optimistic::heading_cut`]) along a trajectory of the optimistic model: per
/// step, for the cell that holds it, the cut through its state when that beats the cell's
/// D_L there.
fn heading_cuts(
    s: &Scenario,
    table: &RiskTable,
    model: &RiskFunction,
    report: &Report,
) -> Vec<(usize, crate::risk::fit::Plane)> {
    use rayon::prelude::*;
    let Some(tr) = &report.trajectory else {
        return Vec::new();
    };
    // Every velocity the MILP may take (the speed polygon's corners), with room for the
    // solver's tolerances.
    let speed = s.vehicle.v_component_bound_kms() * (1.0 + 1e-6);
    let (bx, by) = table.bounds_km();
    let floor_tol = optimistic::REGION_REL_TOL * optimistic::region_scale(model, bx, by);
    let steps: Vec<(usize, [f64; 2], [f64; 2])> = tr
        .states
        .iter()
        .enumerate()
        .skip(1)
        .filter_map(|(t, st)| {
            let i = report.cell_at_step(table, t, st.position_km)?;
            Some((i, st.position_km, st.velocity_kms))
        })
        .collect();
    steps
        .par_iter()
        .filter_map(|&(i, [x, y], [vx, vy])| {
            let c = &table.cells[i];
            let current = table.value(i, x, y, vx, vy).max(0.0);
            let cut = optimistic::heading_cut(
                model,
                c.x_km,
                c.y_km,
                (x, y),
                (vx, vy),
                speed,
                floor_tol,
                current,
            )?;
            Some((i, cut))
        })
        .collect()
}

/// Polishes a report's verified trajectory and keeps it as the UB when it is feasible and
/// better than the best so far.
fn consider(
    s: &Scenario,
    report: &Report,
    limits: PolishOptions,
    best: &mut Option<(f64, Report, Polished)>,
) -> Result<Option<Polished>, crate::Error> {
    let Some(tr) = report
        .trajectory
        .as_ref()
        .filter(|_| report.has_verified_trajectory())
    else {
        return Ok(None);
    };
    // With terrain there is no polish (its gradient says nothing at a shadow's edge): the
    // trajectory's own exact masked J is the upper bound.
    let p = if s.terrain.is_some() {
        crate::polish::unpolished(
            s,
            tr,
            "not polished with [terrain]: the exact masked J of the MILP's trajectory",
        )
    } else {
        polish(s, tr, &limits)?
    };
    if p.feasible && best.as_ref().is_none_or(|b| p.objective_after < b.0) {
        *best = Some((p.objective_after, report.clone(), p.clone()));
    }
    Ok(Some(p))
}

/// Share of the total deficit whose cells are split each round.
const SPLIT_SHARE: f64 = 0.8;

/// A round whose heading cuts take at least this share of the lower-bound trajectory's deficit
/// splits no cell: the next round plans on the same grid with the cuts.
const CUTS_ONLY_SHARE: f64 = 0.25;

/// Certifies a scenario (module docs); `on_round` sees each round as it ends.
///
/// # Errors
///
/// [`crate::Error::Certify`] for a bad tolerance or a risk function with no proven lower
/// bound; otherwise what [`plan`] and [`polish`] return.
pub fn certify(
    scenario: &Scenario,
    plan_options: &PlanOptions,
    options: &CertifyOptions,
    on_round: &dyn Fn(&CertificateRound),
) -> Result<Certificate, crate::Error> {
    let clock = Instant::now();
    if !(options.tolerance.is_finite() && options.tolerance >= 0.0 && options.tolerance < 1.0) {
        return Err(crate::Error::Certify(format!(
            "tolerance {}: expected a relative gap in [0, 1), such as 0.01",
            options.tolerance
        )));
    }
    if !(options.time_limit_s.is_finite() && options.time_limit_s > 0.0) {
        return Err(crate::Error::Certify(format!(
            "time limit {} s: expected a positive number of seconds",
            options.time_limit_s
        )));
    }
    if scenario.terrain.is_some() && scenario.risk.heading_sectors.is_some() {
        return Err(crate::Error::Certify(
            "risk.heading_sectors with [terrain]: the optimistic sector offsets are not built on \
             the lower proxies of the masked risk; certify without heading sectors"
                .into(),
        ));
    }
    if let Some(k) = options.radial_wedges {
        if let Some(expected) = crate::risk::radial::unfit_wedge_count(k) {
            return Err(crate::Error::Certify(format!(
                "radial wedges {k}: expected {expected}"
            )));
        }
        if let Some(why) = crate::risk::radial::refusal(scenario) {
            return Err(crate::Error::Certify(format!("radial wedges: {why}")));
        }
    }
    let model = RiskFunction::from_scenario(scenario);
    if !optimistic::provable(&model) {
        return Err(crate::Error::Certify(optimistic::NOT_PROVABLE.into()));
    }
    // The cuts are proven on the exact risk at every heading: not on the masked risk's
    // lower proxies, and the sector offsets are refitted each round (not reused with cuts).
    let cut_headings = options.heading_cuts
        && scenario.terrain.is_none()
        && scenario.risk.heading_sectors.is_none();
    let gap_of = |lb: Option<f64>, ub: Option<f64>| match (lb, ub) {
        (Some(l), Some(u)) if u.abs() > 0.0 => Some(((u - l) / u.abs()).max(0.0)),
        (Some(_), Some(_)) => Some(0.0),
        _ => None,
    };
    let remaining = || options.time_limit_s - clock.elapsed().as_secs_f64();
    // A MILP solved to a fifth of the tolerance loses at most that much of the bound and
    // stops much earlier than at the scenario's gap (unless --gap asks for another).
    let mip_gap = plan_options
        .mip_rel_gap
        .unwrap_or_else(|| scenario.solver.mip_rel_gap.max(options.tolerance / 5.0));
    let plan_options = &PlanOptions {
        mip_rel_gap: Some(mip_gap),
        ..plan_options.clone()
    };
    let polish_limits = |left: f64| PolishOptions {
        time_limit_s: options.polish.time_limit_s.min(left.max(0.5)),
        ..options.polish
    };
    // The best UB so far: (exact J, its report, its polish).
    let mut best: Option<(f64, Report, Polished)> = None;
    let mut last_report: Option<Report> = None;
    let mut own_fit = None;
    if scenario.risk.fit != FitKind::Optimistic {
        let own = |q: &Scenario, share: f64| {
            plan(
                q,
                &PlanOptions {
                    time_limit_s: Some(share * remaining()),
                    ..plan_options.clone()
                },
            )
        };
        let mut report = own(scenario, 0.2)?;
        if report.trajectory.is_none() && scenario.objective.cap_on == CapOn::Guaranteed {
            // The guaranteed planes may leave no route under the cap on a coarse grid; any
            // trajectory will do as a start, since the polish enforces the exact cap itself.
            let mut on_fit = scenario.clone();
            on_fit.objective.cap_on = CapOn::Fit;
            report = own(&on_fit, 0.2)?;
        }
        let p = consider(
            scenario,
            &report,
            polish_limits(0.1 * remaining()),
            &mut best,
        )?;
        if let Some(tr) = &report.trajectory {
            own_fit = Some((
                scenario.risk.fit,
                crate::polish::exact_objective(scenario, tr),
                p.as_ref().filter(|p| p.feasible).map(|p| p.objective_after),
            ));
        }
        last_report = Some(report);
    }
    let mut s = scenario.clone();
    s.risk.fit = FitKind::Optimistic;
    if let Some(k) = options.radial_wedges
        && s.risk.radial_wedges.is_none()
    {
        s.risk.radial_wedges = Some(k as u32);
    }
    // The lower bound needs a relaxation of the exact cap: a cap on planes never above the
    // exact risk is one (every trajectory within the exact cap is within it), a cap on the
    // guaranteed planes (cap_on = "guaranteed", which never under-rate the risk) is not.
    s.objective.cap_on = CapOn::Fit;
    let mut lower: Option<f64> = None;
    let mut lower_table: Option<std::sync::Arc<RiskTable>> = None;
    let mut rounds = Vec::new();
    // What the round's polish took last time (the first: a guess), and what its fit and
    // build will take: the last round's per cell, times this round's cells.
    let mut polish_estimate_s: f64 = 1.0;
    let mut build_per_cell_s = 0.0;
    // Whether this round re-solves the last round's model to a tighter gap.
    let mut proof_only = false;
    // The nodes of the searches so far on this geometry: the own fit's plan, then the rounds.
    let mut prior_nodes = last_report.as_ref().map_or(0, |r| r.nodes);
    let (stop, words) = loop {
        // The round's plan (fit, build and MILP) may run until what its polish needs is left;
        // it starts only if its fit leaves the MILP at least a second (a fit is not stopped
        // halfway: one that cannot end in time would overrun the limit).
        let polish_reserve_s = (1.5 * polish_estimate_s + 0.5).min(options.polish.time_limit_s);
        let solve_s = remaining() - polish_reserve_s;
        let cells = (s.x_breaks_km().len() - 1) * (s.y_breaks_km().len() - 1);
        let build_estimate_s = 1.5 * build_per_cell_s * cells as f64;
        if solve_s - build_estimate_s < 1.0 {
            break (
                Stop::Time,
                format!("time limit of {} s", options.time_limit_s),
            );
        }
        // The last plan's trajectory (the previous round's, or the own fit's) is a point
        // of this model (only the cells and their planes differ): its MIP start.
        let start = last_report.as_ref().and_then(|r| r.trajectory.as_ref());
        let report = plan(
            &s,
            &PlanOptions {
                time_limit_s: Some(solve_s),
                finish_by: Some(Instant::now() + std::time::Duration::from_secs_f64(solve_s)),
                // The previous lower-bound round's proven planes serve its unsplit cells.
                earlier_table: lower_table.clone(),
                // A round whose start lies just above what the tolerance needs is proven
                // that much further (0.1 % of the tolerance to spare against round-off).
                bound_target: best
                    .as_ref()
                    .map(|b| (1.0 - 0.999 * options.tolerance) * b.0),
                // Floors on the exact risk where it lies above the planes: still a
                // relaxation of the exact problem, and a much tighter one at low altitude.
                exact_floors: true,
                // The earlier rounds' searches tell how hard this one is.
                prior_nodes,
                ..plan_options.starting_from(start)
            },
        )?;
        lower_table = report.table.clone();
        prior_nodes += report.nodes;
        let lb = lower_bound_of(&report, report.solved_to_gap.unwrap_or(mip_gap));
        if let Some(l) = lb {
            lower = Some(lower.map_or(l, |x: f64| x.max(l)));
        }
        let exact = report
            .trajectory
            .as_ref()
            .map(|tr| crate::polish::exact_objective(scenario, tr));
        let polish_start = Instant::now();
        let p = consider(scenario, &report, polish_limits(remaining()), &mut best)?;
        let round = CertificateRound {
            round: rounds.len(),
            cells: [s.x_breaks_km().len() - 1, s.y_breaks_km().len() - 1],
            binaries: report.model.binaries,
            heading_cuts: report.table.as_ref().map_or(0, |t| t.heading_cut_count()),
            proof_only,
            status: report.status,
            lower_bound: lb,
            upper_bound: best.as_ref().map(|b| b.0),
            trajectory_exact: exact,
            polished_exact: p.as_ref().filter(|p| p.feasible).map(|p| p.objective_after),
            solve_time_s: report.solve_time_s,
            build_time_s: report.build_time_s,
            polish_time_s: polish_start.elapsed().as_secs_f64(),
        };
        polish_estimate_s = round.polish_time_s;
        build_per_cell_s = round.build_time_s / (round.cells[0] * round.cells[1]).max(1) as f64;
        on_round(&round);
        rounds.push(round);
        let status = report.status;
        let had_trajectory = report.trajectory.is_some();
        // The cells this round's plan was fitted on (a refit would double the fitting time).
        let table = report
            .table
            .clone()
            .unwrap_or_else(|| std::sync::Arc::new(RiskTable::from_scenario(&s, &model)));
        last_report = Some(report);
        let gap = gap_of(lower, best.as_ref().map(|b| b.0));
        if gap.is_some_and(|g| g <= options.tolerance) {
            break (
                Stop::Converged,
                format!(
                    "converged: gap {:.3} % ≤ {:.3} %",
                    100.0 * gap.unwrap_or(0.0),
                    100.0 * options.tolerance
                ),
            );
        }
        if status == PlanStatus::Interrupted {
            break (Stop::Interrupted, "interrupted".into());
        }
        if remaining() <= 0.0 || status == PlanStatus::TimeLimit {
            break (
                Stop::Time,
                format!("time limit of {} s", options.time_limit_s),
            );
        }
        if !had_trajectory {
            break (
                Stop::NoTrajectory,
                format!(
                    "round {} found no trajectory ({})",
                    rounds.len() - 1,
                    status.word()
                ),
            );
        }
        if rounds.len() >= options.max_rounds {
            break (
                Stop::Rounds,
                format!("round limit of {}", options.max_rounds),
            );
        }
        let this_report = last_report.as_ref().expect("this round's report");
        // A round whose optimum lies just above the bound the tolerance needs, by less than
        // the rounds' gap gives up, is solved once more as it is, from its own trajectory: the
        // search then proves every step to the smaller gap that reaches the target
        // (`PlanOptions::bound_target`), which certifies unless a better point turns up.
        // Refining instead would cost a larger model for what a tighter proof gives.
        let target = best
            .as_ref()
            .map(|b| (1.0 - 0.999 * options.tolerance) * b.0);
        let round_gap = this_report.solved_to_gap.unwrap_or(mip_gap);
        if !proof_only
            && status == PlanStatus::Optimal
            && crate::solver::tightened_gap(target, this_report.objective, round_gap).is_some()
        {
            proof_only = true;
            continue;
        }
        proof_only = false;
        // Heading cuts where the trajectory flew across the radial; the deficits that decide
        // the splits are then those the cuts leave.
        let cuts = if cut_headings {
            heading_cuts(&s, &table, &model, this_report)
        } else {
            Vec::new()
        };
        let cuts_added = cuts.len();
        let deficit_before: f64 = deficits(&s, &table, &model, this_report)
            .iter()
            .map(|c| c.1)
            .sum();
        let table = if cuts.is_empty() {
            table
        } else {
            let mut t = (*table).clone();
            for (i, cut) in cuts {
                t.add_heading_cut(i, cut);
            }
            let t = std::sync::Arc::new(t);
            lower_table = Some(t.clone());
            t
        };
        let wanted = deficits(&s, &table, &model, this_report);
        let total: f64 = wanted.iter().map(|c| c.1).sum();
        // Where the cuts take a large share of the deficit, the next round keeps the grid: the
        // cuts cost rows, splits cost binaries, and a round with both was measured slowest.
        let cuts_only =
            cuts_added > 0 && deficit_before - total >= CUTS_ONLY_SHARE * deficit_before;
        // Split the cells that carry SPLIT_SHARE of the deficit.
        let (mut xs, mut ys) = (s.x_breaks_km(), s.y_breaks_km());
        let mut covered = 0.0;
        let mut added = 0;
        if !cuts_only {
            for &(i, d) in &wanted {
                if covered >= SPLIT_SHARE * total {
                    break;
                }
                covered += d;
                let c = table.cells[i];
                added += crate::refine::halve_cell(&mut xs, &mut ys, c.x_km, c.y_km);
            }
        }
        if added == 0 && cuts_added == 0 {
            break (
                Stop::Rounds,
                "nothing left to refine: the lower-bound trajectory loses nothing to the fit \
                 (the gap is the MILP's own)"
                    .into(),
            );
        }
        xs.sort_by(f64::total_cmp);
        ys.sort_by(f64::total_cmp);
        if xs.len() - 1 > options.max_cells_per_axis || ys.len() - 1 > options.max_cells_per_axis {
            break (
                Stop::Size,
                format!(
                    "size limit of {} cells per axis (the next split needs {} × {})",
                    options.max_cells_per_axis,
                    xs.len() - 1,
                    ys.len() - 1
                ),
            );
        }
        s.risk.x_breaks_km = Some(xs);
        s.risk.y_breaks_km = Some(ys);
    };
    let upper = best.as_ref().map(|b| b.0);
    let gap = gap_of(lower, upper);
    let (report, polished) = match (best, last_report) {
        (Some((_, report, p)), _) => {
            let mut report = polished_report(scenario, &report, &p);
            // The exact J's bracket: the certificate's.
            report.best_bound = lower;
            report.mip_gap = gap;
            (report, Some(p))
        }
        (None, Some(mut report)) => {
            // No polished trajectory met the exact constraints: the last MILP's trajectory is
            // judged against the scenario as stated (its cap included), not the relaxed one.
            report.verification = report
                .trajectory
                .as_ref()
                .map(|tr| crate::verify::verify(scenario, tr));
            (report, None)
        }
        (None, None) => {
            return Err(crate::Error::Certify(format!(
                "the time limit of {} s ran out before any MILP was solved",
                options.time_limit_s
            )));
        }
    };
    Ok(Certificate {
        lower_bound: lower,
        upper_bound: upper,
        gap,
        converged: stop == Stop::Converged,
        stop,
        stop_words: words,
        tolerance: options.tolerance,
        own_fit,
        rounds,
        report,
        polished,
        time_s: clock.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Formulation;

    #[test]
    fn a_trajectory_found_before_a_limit_is_no_lower_bound() {
        let s = Scenario::paper_fig6();
        let mut report = Report::unsolved(&s, Formulation::Canonical);
        report.objective = Some(700.0);
        report.status = PlanStatus::TimeLimit;
        assert_eq!(lower_bound_of(&report, 1e-3), None);
        report.best_bound = Some(650.0);
        assert_eq!(lower_bound_of(&report, 1e-3), Some(650.0));
        report.status = PlanStatus::Optimal;
        report.best_bound = None;
        let lb = lower_bound_of(&report, 1e-3).expect("an optimum bounds itself");
        assert!((lb - 699.3).abs() < 1e-9, "{lb}");
    }
}
