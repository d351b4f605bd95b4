//! The time-versus-risk trade-off: a sweep over risk weights (Figure 6) and the Pareto front
//! of arrival time against exposure by the ε-constraint method.
//!
//! A weighted sum μ1·t + μ2·E only finds *supported* Pareto points (those on the lower
//! convex hull of the front); the ε-constraint method finds all of them: minimise the arrival
//! time subject to `exposure_budget = ε`, then minimise the exposure among trajectories that
//! arrive by that time, which makes each point Pareto-optimal (no other trajectory is at least
//! as good in both and better in one). The front is anchored at its two extremes: the fastest
//! trajectory (μ2 = 0) with the least exposure among the fastest, and the least exposure
//! within the horizon with the earliest arrival among those.
//!
//! # Caps
//!
//! The front's budgets ε are points on its own axis, the linearised exposure of the
//! scenario's fit, so its solves enforce them on that fit (`objective.cap_on = "fit"`, as is
//! any `detection_probability_max` the scenario states there): a point's true exposure may lie
//! above its ε ([`caps_line`] says so under the table). A sweep keeps the scenario's cap and
//! its `cap_on` (by default `"guaranteed"`: every point keeps the cap in truth).

use rayon::prelude::*;
use serde::Serialize;

use crate::observe::Observer;
use crate::plan::{PlanOptions, plan};
use crate::report::{PlanStatus, Report};
use crate::scenario::{CapOn, Scenario};

/// One solve of a sweep or a front.
#[derive(Debug, Clone)]
pub struct Point {
    /// The risk weight μ2 (sweep) or the exposure budget ε (front) that produced it.
    pub parameter: f64,
    /// The planning result.
    pub report: Report,
}

/// Solves the scenario once per risk weight, in parallel (one solver thread each).
/// Iteration k of `observer` is the solve of `weights[k]`; they run in parallel, so they may
/// end in any order. Results come back in the order of `weights`.
pub fn sweep(
    scenario: &Scenario,
    weights: &[f64],
    options: &PlanOptions,
    observer: &dyn Observer<Point>,
) -> Result<Vec<Point>, crate::Error> {
    weights
        .par_iter()
        .enumerate()
        .map(|(index, &mu)| {
            observer.started(index);
            let mut s = scenario.clone();
            s.objective.mu_risk = mu;
            let report = plan(&s, options)?;
            let point = Point {
                parameter: mu,
                report,
            };
            observer.finished(index, &point);
            Ok(point)
        })
        .collect()
}

/// One Pareto point: arrival time and linearised exposure, and how it was found.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// The budget ε of the first solve (`None` for the extremes).
    pub budget: Option<f64>,
    /// Arrival time in seconds.
    pub arrival_time_s: f64,
    /// Linearised exposure (the objective of the ε-constraint), D·s.
    pub exposure_linear: f64,
    /// True exposure along the trajectory, D·s.
    pub exposure_true: f64,
    /// True when some weighted sum μ1·t + μ2·E has this point as optimum (it lies on the
    /// lower convex hull of the front).
    pub supported: bool,
    /// The trajectory's report.
    pub report: Report,
}

/// The Pareto front as far as it was computed: its points, sorted by arrival time, and one
/// note per solve that gave no trajectory (a limit without an incumbent, an infeasible budget)
/// or only one not proven optimal.
#[derive(Debug, Clone)]
pub struct Front {
    /// The points found, each with its report (status and gap included); a point from a solve
    /// stopped at a limit is a verified trajectory, not a proven Pareto point.
    pub points: Vec<FrontPoint>,
    /// What did not end optimal, in words (e.g. "the least exposure by step 24 solve stopped
    /// at the time limit (gap 3.2 %)").
    pub notes: Vec<String>,
}

impl Front {
    /// True when every solve ended optimal: the points are then proven Pareto-optimal.
    pub fn is_complete(&self) -> bool {
        self.notes.is_empty()
    }
}

/// Why a front could not be computed at all.
#[derive(Debug, thiserror::Error)]
pub enum FrontError {
    /// Not one solve gave a verified trajectory.
    #[error("no point of the front was found: {}", notes.join("; "))]
    NoPoint {
        /// What each solve that failed said.
        notes: Vec<String>,
    },
    /// Planning failed.
    #[error(transparent)]
    Plan(#[from] crate::Error),
}

/// An inner budget's point, where one was found, and the notes of its solves.
type InnerPoint = (Option<FrontPoint>, Vec<String>);

/// Relative slack on a budget set to the least exposure found, for the re-solve that looks for
/// the earliest arrival at that exposure. The least exposure is proven only within the MIP gap
/// (1e-6 by default) and the re-solve's rows hold within HiGHS's feasibility tolerance (1e-7
/// per row on rows of order one, up to ~1e-6 of a mission's total); a budget at the value
/// itself is then infeasible by round-off. Ten times the sum keeps the re-solve feasible and
/// costs nothing a plot or a table shows.
const LEAST_EXPOSURE_BUDGET_SLACK: f64 = 2e-5;

/// One solve of the front: a verified trajectory (optimal, or the best found at a limit, with
/// a note saying so), or the note of why there is none.
fn solve(
    what: &str,
    q: &Scenario,
    options: &PlanOptions,
    notes: &mut Vec<String>,
) -> Result<Option<Report>, crate::Error> {
    let r = plan(q, options)?;
    let gap = r
        .mip_gap
        .filter(|g| g.is_finite())
        .map(|g| format!(" (gap {:.2} %)", 100.0 * g))
        .unwrap_or_default();
    let why = r
        .message
        .as_deref()
        .filter(|m| !m.is_empty())
        .map(|m| format!(": {m}"))
        .unwrap_or_default();
    if r.has_verified_trajectory() {
        if r.status != PlanStatus::Optimal {
            notes.push(format!(
                "the {what} solve ended {}{gap}; its point is kept but not proven",
                r.status.word()
            ));
        }
        Ok(Some(r))
    } else {
        notes.push(format!(
            "the {what} solve ended {}{gap}{why}",
            r.status.word()
        ));
        Ok(None)
    }
}

/// Least exposure among trajectories that arrive by step `arrival` (horizon cut to it).
fn least_exposure_by(
    s: &Scenario,
    arrival: usize,
    options: &PlanOptions,
    notes: &mut Vec<String>,
) -> Result<Option<Report>, crate::Error> {
    let mut q = s.clone();
    q.time.horizon_steps = arrival as u32;
    q.objective.mu_time = 0.0;
    q.objective.mu_risk = 1.0;
    q.objective.exposure_budget = None;
    q.objective.cap_on = CapOn::Fit;
    solve(
        &format!("least exposure by step {arrival}"),
        &q,
        options,
        notes,
    )
}

/// Earliest arrival among trajectories whose linearised exposure is at most `budget` (`None`:
/// no budget, the fastest trajectory).
fn fastest_within(
    s: &Scenario,
    budget: Option<f64>,
    options: &PlanOptions,
    notes: &mut Vec<String>,
) -> Result<Option<Report>, crate::Error> {
    let mut q = s.clone();
    q.objective.mu_time = 1.0;
    q.objective.mu_risk = 0.0;
    q.objective.exposure_budget = budget;
    q.objective.cap_on = CapOn::Fit;
    let what = budget.map_or("fastest".to_string(), |b| {
        format!("fastest within budget {}", readable(b))
    });
    solve(&what, &q, options, notes)
}

/// The point of the earliest arrival within `budget`, with the least exposure at that arrival
/// (the two ε-constraint solves); `None` where the first found nothing. When the second finds
/// nothing the first's trajectory stands for the point.
///
/// `start`, a trajectory within `budget` (the least-exposure extreme's), is the first solve's
/// MIP start; the first's trajectory is the second's.
fn pareto_point(
    s: &Scenario,
    budget: Option<f64>,
    options: &PlanOptions,
    notes: &mut Vec<String>,
    start: Option<&crate::Trajectory>,
) -> Result<Option<Report>, crate::Error> {
    let Some(first) = fastest_within(s, budget, &options.starting_from(start), notes)? else {
        return Ok(None);
    };
    let arrival = first
        .arrival_step()
        .expect("a verified report has a trajectory");
    let second = options.starting_from(first.trajectory.as_ref());
    Ok(Some(
        least_exposure_by(s, arrival, &second, notes)?.unwrap_or(first),
    ))
}

fn point(budget: Option<f64>, report: Report) -> FrontPoint {
    let e = report
        .exposure
        .expect("a verified report has exposure figures");
    FrontPoint {
        budget,
        arrival_time_s: report.arrival_time_s().unwrap_or(f64::NAN),
        exposure_linear: e.exposure_linear,
        exposure_true: e.exposure_true,
        supported: false,
        report,
    }
}

/// The Pareto front of arrival time against linearised exposure with `inner` budgets spread
/// evenly between the two extremes (plus the extremes). Points are sorted by arrival time,
/// duplicates removed. Iterations of `observer`: 0 the fastest extreme, 1 the least-exposure
/// extreme, then one per inner budget (in parallel); a finished point is not yet marked
/// `supported` (that needs the whole front).
///
/// A solve that ends without a trajectory (a time limit with no incumbent, say) costs its point,
/// not the front: the points found are returned with a note per solve that did not end optimal.
/// The inner budgets need both extremes; without one of them only the other is returned.
pub fn front(
    scenario: &Scenario,
    inner: usize,
    options: &PlanOptions,
    observer: &dyn Observer<FrontPoint>,
) -> Result<Front, FrontError> {
    let dt = scenario.time.dt_s;
    let mut notes = Vec::new();
    // Fastest, then the least exposure among the fastest.
    observer.started(0);
    let fast = pareto_point(scenario, None, options, &mut notes, None)?.map(|r| point(None, r));
    if let Some(p) = &fast {
        observer.finished(0, p);
    }
    // Least exposure within the horizon, then the earliest arrival with that exposure.
    observer.started(1);
    let horizon = scenario.time.horizon_steps as usize;
    let from_fast = options.starting_from(fast.as_ref().and_then(|p| p.report.trajectory.as_ref()));
    let calm = match least_exposure_by(scenario, horizon, &from_fast, &mut notes)? {
        None => None,
        Some(least) => {
            let e_min = least.exposure.as_ref().expect("verified").exposure_linear;
            let budget = e_min * (1.0 + LEAST_EXPOSURE_BUDGET_SLACK);
            let start = least.trajectory.clone();
            Some(
                pareto_point(scenario, Some(budget), options, &mut notes, start.as_ref())?
                    .unwrap_or(least),
            )
        }
    }
    .map(|r| point(None, r));
    if let Some(p) = &calm {
        observer.finished(1, p);
    }
    let mut points: Vec<FrontPoint> = fast.iter().chain(calm.iter()).cloned().collect();
    if let (Some(fast), Some(calm)) = (&fast, &calm) {
        let (e_min, e_max) = (calm.exposure_linear, fast.exposure_linear);
        // A budget within the solver's tolerances of the least exposure is that extreme again
        // (and may be infeasible by round-off): where the fastest route is also the least
        // exposed (the paper's scenario), the front is that one point.
        let floor = e_min * (1.0 + LEAST_EXPOSURE_BUDGET_SLACK);
        let budgets: Vec<f64> = (1..=inner)
            .map(|k| e_min + (e_max - e_min) * k as f64 / (inner + 1) as f64)
            .filter(|b| *b > floor && *b < e_max)
            .collect();
        let inner_points: Vec<Result<InnerPoint, crate::Error>> = budgets
            .par_iter()
            .enumerate()
            .map(|(k, &b)| {
                observer.started(2 + k);
                let mut notes = Vec::new();
                // The least-exposure point is within every inner budget.
                let start = calm.report.trajectory.as_ref();
                let p = pareto_point(scenario, Some(b), options, &mut notes, start)?
                    .map(|r| point(Some(b), r));
                if let Some(p) = &p {
                    observer.finished(2 + k, p);
                }
                Ok((p, notes))
            })
            .collect();
        for result in inner_points {
            let (p, more) = result?;
            points.extend(p);
            notes.extend(more);
        }
    }
    if points.is_empty() {
        return Err(FrontError::NoPoint { notes });
    }
    points.sort_by(|a, b| a.arrival_time_s.total_cmp(&b.arrival_time_s));
    // Two budgets can land on the same point: keep one per arrival time.
    points.dedup_by(|b, a| (a.arrival_time_s - b.arrival_time_s).abs() < 0.5 * dt);
    mark_supported(&mut points);
    Ok(Front { points, notes })
}

/// Marks the points on the lower convex hull of (arrival time, exposure): exactly those a
/// weighted sum with μ1, μ2 ≥ 0 can reach. Points must be sorted by time.
fn mark_supported(points: &mut [FrontPoint]) {
    let mut hull: Vec<usize> = Vec::new();
    for i in 0..points.len() {
        while hull.len() >= 2 {
            let (a, b) = (&points[hull[hull.len() - 2]], &points[hull[hull.len() - 1]]);
            let c = &points[i];
            // b lies on or above the segment a–c: not strictly below, drop it.
            let cross = (b.arrival_time_s - a.arrival_time_s)
                * (c.exposure_linear - a.exposure_linear)
                - (b.exposure_linear - a.exposure_linear) * (c.arrival_time_s - a.arrival_time_s);
            if cross <= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(i);
    }
    for i in hull {
        points[i].supported = true;
    }
}

/// A row of the sweep or front table, for JSON and the printed table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// μ2 (sweep) or ε (front; `null` at the extremes).
    pub parameter: Option<f64>,
    /// Status word.
    pub status: PlanStatus,
    /// Arrival time in seconds.
    pub arrival_time_s: Option<f64>,
    /// Linearised exposure, D·s.
    pub exposure_linear: Option<f64>,
    /// True exposure, D·s.
    pub exposure_true: Option<f64>,
    /// Largest relative linearisation error along the trajectory.
    pub max_rel_linearization_error: Option<f64>,
    /// Relative MIP gap where the solve stopped before proving optimality.
    pub mip_gap: Option<f64>,
    /// Solver time in seconds.
    pub solve_time_s: f64,
    /// Front only: a weighted-sum optimum as well.
    pub supported: Option<bool>,
}

impl Row {
    /// The row of a report.
    pub fn of(parameter: Option<f64>, r: &Report, supported: Option<bool>) -> Row {
        let e = r.exposure.as_ref();
        Row {
            parameter,
            status: r.status,
            arrival_time_s: r.arrival_time_s(),
            exposure_linear: e.map(|e| e.exposure_linear),
            exposure_true: e.map(|e| e.exposure_true),
            max_rel_linearization_error: e.and_then(|e| e.max_rel_linearization_error),
            mip_gap: r.mip_gap.filter(|_| r.status != PlanStatus::Optimal),
            solve_time_s: r.solve_time_s,
            supported,
        }
    }
}

/// A weight or budget as people write it: 0, 25, 27000, 0.5; scientific notation only for
/// the very large or small (1.7779e-9, not 1.7778852390719243e-9; 8, not 8.0000e0).
fn readable(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// The line printed under a front's (`front: true`) or a sweep's table saying which planes
/// its caps were enforced on; `None` for a sweep of a scenario without a cap.
pub fn caps_line(scenario: &Scenario, front: bool) -> Option<String> {
    if front {
        return Some(
            "caps: the budgets ε are enforced on the fit's linearised exposure (cap_on = \"fit\"), \
             not guaranteed: compare E true"
                .into(),
        );
    }
    crate::risk::probability::effective_exposure_budget(scenario)?;
    Some(match scenario.objective.cap_on {
        CapOn::Guaranteed => {
            "caps: the scenario's cap is enforced on conservative planes (cap_on = \"guaranteed\"): it holds in truth".into()
        }
        CapOn::Fit => {
            "caps: the scenario's cap is enforced on the fit (cap_on = \"fit\"): a plan may break it in truth".into()
        }
    })
}

/// A plain-text table of rows under a header naming the parameter.
pub fn table(parameter: &str, rows: &[Row]) -> String {
    let fmt = |v: Option<f64>, p: &dyn Fn(f64) -> String| v.map_or("—".to_string(), p);
    let mut out = format!(
        "{parameter:>10}  {:<16} {:>9} {:>13} {:>13} {:>9} {:>8}{}\n",
        "status",
        "arrival",
        "E linear",
        "E true",
        "lin.err",
        "solve",
        if rows.iter().any(|r| r.supported.is_some()) {
            "  supported"
        } else {
            ""
        }
    );
    for r in rows {
        out.push_str(&format!(
            "{:>10}  {:<16} {:>9} {:>13} {:>13} {:>9} {:>7.2}s{}\n",
            fmt(r.parameter, &readable),
            match r.mip_gap.filter(|g| g.is_finite()) {
                Some(gap) => format!("{} {:.2}%", r.status.word(), 100.0 * gap),
                None => r.status.word().to_string(),
            },
            fmt(r.arrival_time_s, &|v| format!("{v:.0} s")),
            fmt(r.exposure_linear, &|v| format!("{v:.6e}")),
            fmt(r.exposure_true, &|v| format!("{v:.6e}")),
            fmt(r.max_rel_linearization_error, &|v| format!(
                "{:.2} %",
                100.0 * v
            )),
            r.solve_time_s,
            match r.supported {
                Some(true) => "  yes",
                Some(false) => "  no",
                None => "",
            }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fp(t: f64, e: f64) -> FrontPoint {
        let mut s = Scenario::paper_fig6();
        s.name = Some("dummy".into());
        FrontPoint {
            budget: None,
            arrival_time_s: t,
            exposure_linear: e,
            exposure_true: e,
            supported: false,
            report: Report::unsolved(&s, crate::scenario::Formulation::Decomposed),
        }
    }

    #[test]
    fn supported_points_are_the_lower_convex_hull() {
        // (0,10) (1,4) (2,3) (3,0.5): (2,3) lies above the segment (1,4)–(3,0.5)? The
        // segment at t = 2 is at 2.25 < 3, so (2,3) is unsupported.
        let mut pts = vec![fp(0.0, 10.0), fp(1.0, 4.0), fp(2.0, 3.0), fp(3.0, 0.5)];
        mark_supported(&mut pts);
        let flags: Vec<bool> = pts.iter().map(|p| p.supported).collect();
        assert_eq!(flags, vec![true, true, false, true]);
    }
}
