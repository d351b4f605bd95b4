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

/// Why a front could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum FrontError {
    /// One of the solves did not end optimal.
    #[error("the {what} solve ended {status:?}: {message}")]
    NotOptimal {
        /// Which solve.
        what: String,
        /// Its status.
        status: PlanStatus,
        /// Its message.
        message: String,
    },
    /// Planning failed.
    #[error(transparent)]
    Plan(#[from] crate::Error),
}

fn optimal(what: &str, r: Report) -> Result<Report, FrontError> {
    if r.status == PlanStatus::Optimal && r.has_verified_trajectory() {
        Ok(r)
    } else {
        Err(FrontError::NotOptimal {
            what: what.to_string(),
            status: r.status,
            message: r.message.clone().unwrap_or_default(),
        })
    }
}

/// Least exposure among trajectories that arrive by step `arrival` (horizon cut to it).
fn least_exposure_by(
    s: &Scenario,
    arrival: usize,
    options: &PlanOptions,
) -> Result<Report, FrontError> {
    let mut q = s.clone();
    q.time.horizon_steps = arrival as u32;
    q.objective.mu_time = 0.0;
    q.objective.mu_risk = 1.0;
    q.objective.exposure_budget = None;
    q.objective.cap_on = CapOn::Fit;
    optimal(
        &format!("least exposure by step {arrival}"),
        plan(&q, options)?,
    )
}

/// Earliest arrival among trajectories whose linearised exposure is at most `budget`.
fn fastest_within(s: &Scenario, budget: f64, options: &PlanOptions) -> Result<Report, FrontError> {
    let mut q = s.clone();
    q.objective.mu_time = 1.0;
    q.objective.mu_risk = 0.0;
    q.objective.exposure_budget = Some(budget);
    q.objective.cap_on = CapOn::Fit;
    optimal(
        &format!("fastest within budget {budget:e}"),
        plan(&q, options)?,
    )
}

fn point(budget: Option<f64>, report: Report) -> FrontPoint {
    let e = report
        .exposure
        .expect("an optimal report has exposure figures");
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
pub fn front(
    scenario: &Scenario,
    inner: usize,
    options: &PlanOptions,
    observer: &dyn Observer<FrontPoint>,
) -> Result<Vec<FrontPoint>, FrontError> {
    let dt = scenario.time.dt_s;
    let steps = |r: &Report| r.arrival_step().expect("optimal reports have a trajectory");
    // Fastest, then the least exposure among the fastest.
    observer.started(0);
    let fastest = fastest_within_none(scenario, options)?;
    let fast = point(None, least_exposure_by(scenario, steps(&fastest), options)?);
    observer.finished(0, &fast);
    // Least exposure within the horizon, then the earliest arrival with that exposure.
    observer.started(1);
    let calm = least_exposure_by(scenario, scenario.time.horizon_steps as usize, options)?;
    let e_min = calm.exposure.expect("optimal").exposure_linear;
    let calm = fastest_within(scenario, e_min * (1.0 + 1e-7) + 1e-15, options)?;
    let calm = point(None, least_exposure_by(scenario, steps(&calm), options)?);
    observer.finished(1, &calm);
    let e_max = fast.exposure_linear;
    let budgets: Vec<f64> = (1..=inner)
        .map(|k| e_min + (e_max - e_min) * k as f64 / (inner + 1) as f64)
        .filter(|b| *b > e_min && *b < e_max)
        .collect();
    let inner_points: Vec<Result<FrontPoint, FrontError>> = budgets
        .par_iter()
        .enumerate()
        .map(|(k, &b)| {
            observer.started(2 + k);
            let r = fastest_within(scenario, b, options)?;
            let r = least_exposure_by(scenario, steps(&r), options)?;
            let p = point(Some(b), r);
            observer.finished(2 + k, &p);
            Ok(p)
        })
        .collect();
    let mut points = vec![fast, calm];
    for p in inner_points {
        points.push(p?);
    }
    points.sort_by(|a, b| a.arrival_time_s.total_cmp(&b.arrival_time_s));
    // Two budgets can land on the same point: keep one per arrival time.
    points.dedup_by(|b, a| (a.arrival_time_s - b.arrival_time_s).abs() < 0.5 * dt);
    mark_supported(&mut points);
    Ok(points)
}

fn fastest_within_none(s: &Scenario, options: &PlanOptions) -> Result<Report, FrontError> {
    let mut q = s.clone();
    q.objective.mu_time = 1.0;
    q.objective.mu_risk = 0.0;
    q.objective.exposure_budget = None;
    q.objective.cap_on = CapOn::Fit;
    optimal("fastest", plan(&q, options)?)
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
            solve_time_s: r.solve_time_s,
            supported,
        }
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
        "{parameter:>10}  {:<11} {:>9} {:>13} {:>13} {:>9} {:>8}{}\n",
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
            "{:>10}  {:<11} {:>9} {:>13} {:>13} {:>9} {:>7.2}s{}\n",
            fmt(r.parameter, &|v| format!("{v:.4e}")),
            r.status.word(),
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
