//! Receding-horizon planning for long missions (issue #6), with a cost-to-go after
//! Bellingham, Richards & How (2002).
//!
//! A single MILP over a mission of hundreds of steps is out of reach, so the planner solves
//! short ones: from the current state, an H-step *free-end* model
//! ([`BuildOptions::free_end`]: dynamics, limits, region, obstacles, inter-step avoidance if
//! set, exposure; no arrival) plus a terminal cost that estimates the rest of the mission;
//! it flies the first E steps and plans again. Once the target can be reached within H steps
//! ([`diagnose::earliest_arrival`] of the sub-scenario from the current state), the ordinary
//! exact planner ([`crate::plan_with`]) plans the final leg. The executed pieces are stitched
//! into one [`Trajectory`] that the same independent verifier checks against the original
//! scenario, whose `time.horizon_steps` is the mission's overall step limit.
//!
//! # Cost-to-go ([`CostToGo`])
//!
//! Exit points P_j: every obstacle corner pushed out diagonally by a margin (kept when it
//! lies in the region and outside every obstacle), and the target. Their cost-to-go c_j is a
//! shortest path to the target over the visibility graph (segments that do not pass through
//! any obstacle's open interior), each edge costing μ1·length/v_max + μ2·exposure, the
//! exposure sampled along the edge at the step length with the exact D flown at v_max along
//! the edge. The terminal cost of a plan ending at r_H is
//!
//!   c_j + rate·|r_H − P_j| / v_max   for the exit point chosen by binaries β_j, Σ_j β_j = 1,
//!
//! with rate = [`leg_rate`] = μ1 + μ2·(a floor on D over the region), so that the last leg
//! r_H → P_j carries at least its least risk, and |·| bounded below by a 16-sided polygon
//! (d ≥ n_k·(r_H − P_j) − M_j(1 − β_j), M_j the largest distance from P_j to the reachable box
//! of r_H; the polygon underestimates the distance by at most 2 %).
//!
//! **Visibility** (what makes the cost-to-go work: without it the cheapest choice is
//! always the target itself, by the triangle inequality, and the terminal cost collapses to
//! the straight-line time): when β_j = 1, the whole segment r_H → P_j must miss every
//! obstacle's open interior. This is enforced exactly, by the separating axis theorem (see
//! `visibility_rows`): per exit point and obstacle near the segment, up to four binaries
//! (both ends on one side of the obstacle along x or y, or the obstacle's four corners on one
//! side of the line through r_H and P_j, which is linear in r_H since P_j is fixed). To keep
//! the MILP small only the [`MAX_EXIT_POINTS`] exit points with the smallest lower bound
//! c_j + rate·dist(box, P_j)/v_max among those seen from at least one of 7 × 7 sample points
//! of the end box are offered (the best visible one may be left out: a heuristic), plus a
//! fallback choice (no exit point, cost: the largest c_j plus the region's diagonal at the
//! rate) that keeps the model feasible when none is visible.
//!
//! Without cost-to-go (`cost_to_go = false`, `--no-cost-to-go`) the terminal cost is
//! rate·|r_H − r_f| / v_max only (no exit points, no graph): the comparison the issue asks
//! for.
//!
//! # Safety
//!
//! Every free-end plan ends at rest, v_H = 0 (the speed polygon holds 0, so the vehicle can
//! hold r_H with u = 0 indefinitely in this model; r_H obeys the region and obstacle rows).
//! So after flying E ≤ H steps the vehicle always has a known safe continuation (the rest of
//! the plan, then holding), and the next free-end model is feasible (that continuation,
//! padded with holding steps, satisfies it; with inter-step avoidance as well). What is
//! guaranteed is therefore: every executed step satisfies the scenario's constraints (the
//! verifier checks them) and each iteration starts from a state with a feasible plan. What
//! is not: arrival within the step limit (the cost-to-go is an estimate; the planner stops
//! with [`RecedingStatus::StepLimit`]), and a plan within the time limit when the solver
//! finds none (the planner stops with [`RecedingStatus::TimeLimit`]; the vehicle would
//! then fly the rest of the previous plan to rest). A real vehicle cannot hover if it is a
//! fixed-wing aircraft: the model's hold-at-rest is the terminal set this model offers, a
//! loiter circle is not modelled. A re-planning start within 0.1 mm of an obstacle edge is
//! snapped onto it (solver round-off; the verifier allows 1 mm). Not supported yet:
//! waypoints, and exposure budgets (each plan would get the whole mission's budget).

use std::time::Instant;

use serde::Serialize;

use crate::model::bounds::Interval;
use crate::model::{self, BuildOptions, Built, Var, diagnose};
use crate::observe::Observer;
use crate::plan::{PlanOptions, PlanStatus, Report, Subproblem};
use crate::risk::{RiskFunction, RiskModel, RiskTable};
use crate::scenario::{Formulation, RecedingSettings, Scenario};
use crate::solution::{self, ModelSize};
use crate::solver::{MilpSolver, Outcome, SolveOptions, highs::Highs};
use crate::trajectory::{State, Trajectory};
use crate::verify;

/// Most exit points offered to one MILP (those with the smallest lower bounds).
pub const MAX_EXIT_POINTS: usize = 8;
/// Distance within which a re-planning start is snapped onto an obstacle edge, km.
const SNAP_KM: f64 = 1e-7;
/// Sample points per axis of the end box used to choose which exit points to offer.
const VISIBILITY_SAMPLES: usize = 7;
/// Sides of the polygon that bounds the Euclidean distance from below.
const DISTANCE_SIDES: usize = 16;

/// Receding-horizon settings (the `[receding]` table or `--receding H:E`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecedingOptions {
    /// Steps H of each MILP.
    pub horizon_steps: usize,
    /// Steps E flown from each plan (1 ≤ E ≤ H).
    pub execute_steps: usize,
    /// Visibility-graph cost-to-go (true) or straight-line time to the target (false).
    pub cost_to_go: bool,
}

impl From<RecedingSettings> for RecedingOptions {
    fn from(r: RecedingSettings) -> RecedingOptions {
        RecedingOptions {
            horizon_steps: r.horizon_steps as usize,
            execute_steps: r.execute_steps as usize,
            cost_to_go: r.cost_to_go,
        }
    }
}

impl RecedingOptions {
    /// Parses `H:E` (two integers, 1 ≤ E ≤ H ≤ 2000), with cost-to-go on.
    pub fn parse(text: &str) -> Result<RecedingOptions, String> {
        let bad = || {
            format!(
                "--receding {text}: expected H:E, two integers with 1 ≤ E ≤ H ≤ {} \
                 (H steps per plan, E of them flown before re-planning), e.g. 12:4",
                crate::scenario::MAX_HORIZON_STEPS
            )
        };
        let (h, e) = text.split_once(':').ok_or_else(bad)?;
        let h: u32 = h.trim().parse().map_err(|_| bad())?;
        let e: u32 = e.trim().parse().map_err(|_| bad())?;
        let settings = RecedingSettings {
            horizon_steps: h,
            execute_steps: e,
            cost_to_go: true,
        };
        crate::scenario::validate_receding(&settings, 0).map_err(|_| bad())?;
        Ok(settings.into())
    }
}

/// How a receding-horizon run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RecedingStatus {
    /// The final leg reached the target.
    Arrived,
    /// The mission's step limit (`time.horizon_steps`) was used up before arrival.
    StepLimit,
    /// An iteration's MILP was proven infeasible.
    Infeasible,
    /// An iteration hit its time limit without any plan.
    TimeLimit,
    /// Interrupted (Ctrl-C).
    Interrupted,
    /// The solver failed or reported an unbounded objective.
    Error,
}

impl RecedingStatus {
    /// The status in words.
    pub fn word(self) -> &'static str {
        match self {
            RecedingStatus::Arrived => "arrived",
            RecedingStatus::StepLimit => "step limit reached before arrival",
            RecedingStatus::Infeasible => "an iteration was infeasible",
            RecedingStatus::TimeLimit => "an iteration hit its time limit without a plan",
            RecedingStatus::Interrupted => "interrupted",
            RecedingStatus::Error => "solver error",
        }
    }
}

/// One re-plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iteration {
    /// 0, 1, …
    pub index: usize,
    /// "free_end" (an H-step plan with terminal cost) or "final_leg" (the exact planner to
    /// the target).
    pub kind: &'static str,
    /// The mission step the plan starts at.
    pub start_step: usize,
    /// Steps of the plan (H, or fewer near the step limit; the arrival step of a final leg).
    pub plan_steps: usize,
    /// Steps of it flown.
    pub steps_flown: usize,
    /// "optimal", "time_limit", "infeasible", … (the solver's word).
    pub status: String,
    /// Solver time, seconds (all MILPs of a final leg).
    pub solve_time_s: f64,
    /// Model building time, seconds.
    pub build_time_s: f64,
    /// Relative MIP gap of the plan, where known.
    pub mip_gap: Option<f64>,
    /// The plan's objective (with its terminal cost), where there is a plan.
    pub objective: Option<f64>,
    /// The terminal cost of a free-end plan.
    pub terminal_cost: Option<f64>,
    /// The exit point chosen, km (`None`: the target without cost-to-go, or the fallback).
    pub exit_point_km: Option<[f64; 2]>,
    /// Euclidean distance from the position reached to the target, km.
    pub distance_to_go_km: f64,
    /// Model size.
    pub model: ModelSize,
}

/// What a receding-horizon run found.
#[derive(Debug, Clone)]
pub struct RecedingReport {
    /// How it ended.
    pub status: RecedingStatus,
    /// Why, in words, where the status needs it.
    pub message: Option<String>,
    /// The settings.
    pub options: RecedingOptions,
    /// Every re-plan.
    pub iterations: Vec<Iteration>,
    /// The stitched trajectory as an ordinary report against the original scenario: its
    /// verification is the independent verifier's verdict on the whole mission.
    pub report: Report,
}

impl RecedingReport {
    /// Median and largest solve time over the iterations, seconds.
    pub fn solve_time_median_max_s(&self) -> (f64, f64) {
        let mut t: Vec<f64> = self.iterations.iter().map(|i| i.solve_time_s).collect();
        t.sort_by(f64::total_cmp);
        if t.is_empty() {
            return (0.0, 0.0);
        }
        let n = t.len();
        let median = if n % 2 == 1 {
            t[n / 2]
        } else {
            (t[n / 2 - 1] + t[n / 2]) / 2.0
        };
        (median, t[n - 1])
    }
}

/// The `receding` section of the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct RecedingJson<'a> {
    /// H.
    pub horizon_steps: usize,
    /// E.
    pub execute_steps: usize,
    /// Visibility-graph cost-to-go (true) or straight-line time to the target (false).
    pub cost_to_go: bool,
    /// "arrived", "step_limit", "infeasible", "time_limit", "interrupted" or "error".
    pub status: RecedingStatus,
    /// Why, where the status needs it.
    pub message: Option<&'a str>,
    /// Step length Δt, seconds (to compare the solve times with).
    pub dt_s: f64,
    /// Median solve time over the iterations, seconds.
    pub solve_time_median_s: f64,
    /// Largest solve time over the iterations, seconds.
    pub solve_time_max_s: f64,
    /// Every re-plan.
    pub iterations: &'a [Iteration],
}

impl RecedingReport {
    /// The JSON section of this run.
    pub fn json(&self) -> RecedingJson<'_> {
        let (median, max) = self.solve_time_median_max_s();
        RecedingJson {
            horizon_steps: self.options.horizon_steps,
            execute_steps: self.options.execute_steps,
            cost_to_go: self.options.cost_to_go,
            status: self.status,
            message: self.message.as_deref(),
            dt_s: self.report.trajectory.as_ref().map_or(0.0, |t| t.dt_s),
            solve_time_median_s: median,
            solve_time_max_s: max,
            iterations: &self.iterations,
        }
    }
}

/// An exit point and its cost-to-go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExitPoint {
    /// Position, km.
    pub position_km: [f64; 2],
    /// μ1·time + μ2·exposure of the cheapest visibility-graph path to the target.
    pub cost: f64,
}

/// The exit points of a scenario with their cost-to-go (Bellingham et al. 2002).
#[derive(Debug, Clone, PartialEq)]
pub struct CostToGo {
    /// Exit points connected to the target; the target itself (cost 0) is the last one.
    pub points: Vec<ExitPoint>,
}

/// The cost per second of the last leg r_H → P_j: μ1 + μ2·D_floor, with D_floor a lower bound
/// on the exact D anywhere in the region, Σ_radars σ·min(1, b/a) / R_max⁴ (R_max the largest
/// slant range from the region to the radar; 0 with the radars' P_D models). Without the risk part a plan with μ2 > 0 would
/// see every step towards the target cost exposure now and save none later, and hold back.
pub fn leg_rate(s: &Scenario) -> f64 {
    if !matches!(RiskFunction::from_scenario(s), RiskFunction::Ellipsoid(_)) {
        // P_D models: no closed-form floor here; 0 is a valid one.
        return s.objective.mu_time;
    }
    let ratio = s.vehicle.rcs_axis_ratio.min(1.0);
    let floor: f64 = s
        .radars
        .iter()
        .map(|r| {
            let h = s.vehicle.altitude_km - r.elevation_km;
            let dx = (s.region.x_km[0] - r.position_km[0])
                .abs()
                .max((s.region.x_km[1] - r.position_km[0]).abs());
            let dy = (s.region.y_km[0] - r.position_km[1])
                .abs()
                .max((s.region.y_km[1] - r.position_km[1]).abs());
            let range_sq = dx * dx + dy * dy + h * h;
            r.sigma * ratio / (range_sq * range_sq)
        })
        .sum();
    s.objective.mu_time + s.objective.mu_risk * floor
}

/// True when the segment a → b passes through the open interior of the rectangle (shrunk by
/// a hair, so that a segment along an edge or through a corner does not count).
pub fn segment_crosses(a: [f64; 2], b: [f64; 2], o: &crate::scenario::Obstacle) -> bool {
    crate::verify::segment_crosses(o, a, b, 1e-9)
}

impl CostToGo {
    /// The exit points of a validated scenario and their cost-to-go by Dijkstra from the
    /// target over the visibility graph.
    pub fn of(s: &Scenario) -> CostToGo {
        let v = s.vehicle.v_max_kms();
        let step_km = v * s.time.dt_s;
        let margin = (0.02 * step_km).max(0.01);
        let inside_region = |p: [f64; 2]| {
            p[0] >= s.region.x_km[0]
                && p[0] <= s.region.x_km[1]
                && p[1] >= s.region.y_km[0]
                && p[1] <= s.region.y_km[1]
        };
        let mut nodes: Vec<[f64; 2]> = Vec::new();
        for o in &s.obstacles {
            for (x, dx) in [(o.x_km[0], -margin), (o.x_km[1], margin)] {
                for (y, dy) in [(o.y_km[0], -margin), (o.y_km[1], margin)] {
                    let p = [x + dx, y + dy];
                    let free = s.obstacles.iter().all(|k| {
                        !(p[0] >= k.x_km[0]
                            && p[0] <= k.x_km[1]
                            && p[1] >= k.y_km[0]
                            && p[1] <= k.y_km[1])
                    });
                    if inside_region(p) && free {
                        nodes.push(p);
                    }
                }
            }
        }
        nodes.push(s.mission.target_km);
        let detection = RiskFunction::from_scenario(s);
        let (mu_time, mu_risk) = (s.objective.mu_time, s.objective.mu_risk);
        let edge = |a: [f64; 2], b: [f64; 2]| -> Option<f64> {
            if s.obstacles.iter().any(|o| segment_crosses(a, b, o)) {
                return None;
            }
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let time = len / v;
            let mut cost = mu_time * time;
            if mu_risk > 0.0 && len > 0.0 {
                let n = (len / step_km).ceil().max(1.0) as usize;
                let dt = time / n as f64;
                let vel = [v * (b[0] - a[0]) / len, v * (b[1] - a[1]) / len];
                let exposure: f64 = (0..n)
                    .map(|i| {
                        let f = (i as f64 + 0.5) / n as f64;
                        let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                        detection.value(p[0], p[1], vel[0], vel[1]) * dt
                    })
                    .sum();
                cost += mu_risk * exposure;
            }
            Some(cost)
        };
        let n = nodes.len();
        let target = n - 1;
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[target] = 0.0;
        for _ in 0..n {
            let Some(u) = (0..n)
                .filter(|&i| !done[i] && dist[i].is_finite())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
            else {
                break;
            };
            done[u] = true;
            for w in 0..n {
                if !done[w]
                    && let Some(c) = edge(nodes[u], nodes[w])
                    && dist[u] + c < dist[w]
                {
                    dist[w] = dist[u] + c;
                }
            }
        }
        let mut points: Vec<ExitPoint> = (0..target)
            .filter(|&i| dist[i].is_finite())
            .map(|i| ExitPoint {
                position_km: nodes[i],
                cost: dist[i],
            })
            .collect();
        points.push(ExitPoint {
            position_km: s.mission.target_km,
            cost: 0.0,
        });
        CostToGo { points }
    }
}

/// Where the terminal cost lives in a free-end model.
#[derive(Debug, Clone)]
pub struct Terminal {
    /// Per offered exit point, its index in [`CostToGo::points`] (`None`: the fallback)
    /// and its binary β (empty without cost-to-go).
    pub choices: Vec<(Option<usize>, Var)>,
}

/// The free-end model of one re-plan: `s` is the sub-scenario from the current state with
/// `time.horizon_steps` ≥ `horizon`; the model has [`BuildOptions::free_end`], ends at rest
/// (v_H = 0) and carries the terminal cost (with `cost_to_go`, the exit-point choice and its
/// visibility rows; without, the straight-line time to the target).
pub fn build_free_end(
    s: &Scenario,
    table: &RiskTable,
    cost_to_go: Option<&CostToGo>,
    horizon: usize,
) -> Result<(Built, Terminal), model::ProvenInfeasible> {
    let opts = BuildOptions {
        free_end: true,
        ..BuildOptions::strengthened(Some(horizon))
    };
    let mut built = model::build_with(s, table, opts)?;
    let terminal = add_terminal(&mut built, s, cost_to_go, horizon);
    Ok((built, terminal))
}

/// The sub-scenario from a state with a horizon of `steps` (no `[receding]` table).
pub fn from_state(s: &Scenario, state: &State, steps: usize) -> Scenario {
    let mut sub = s.clone();
    // A plan's end point may touch an obstacle's edge only up to the solver's tolerance
    // (x = 6 − 2e-15 on the edge x = 6); the next model, whose start is fixed, would then
    // read it as a hair inside. Edges within 0.1 mm are snapped onto (the verifier allows 1 mm).
    let mut p = state.position_km;
    for o in &s.obstacles {
        for (axis, range) in [(0, o.x_km), (1, o.y_km)] {
            for edge in range {
                if (p[axis] - edge).abs() <= SNAP_KM {
                    p[axis] = edge;
                }
            }
        }
    }
    sub.mission.start_km = p;
    sub.mission.start_velocity_kmh = [
        state.velocity_kms[0] * 3600.0,
        state.velocity_kms[1] * 3600.0,
    ];
    sub.time.horizon_steps = steps as u32;
    sub.receding = None;
    sub
}

/// Adds d ≥ n_k·(r_H − p) − m·(1 − β) for the polygon's directions (no β: m = 0).
fn distance_rows(
    milp: &mut model::Milp,
    name: &str,
    xy: (Var, Var),
    d: Var,
    p: [f64; 2],
    beta: Option<(Var, f64)>,
) {
    for k in 0..DISTANCE_SIDES {
        let phi = std::f64::consts::TAU * k as f64 / DISTANCE_SIDES as f64;
        let (c, sn) = (phi.cos(), phi.sin());
        // d − c·x − s·y (+ m·β ≥ … ) ≥ −c·p_x − s·p_y − m
        let mut terms = vec![(d, 1.0), (xy.0, -c), (xy.1, -sn)];
        let mut rhs = -c * p[0] - sn * p[1];
        if let Some((b, m)) = beta {
            terms.push((b, -m));
            rhs -= m;
        }
        milp.row(format!("{name}[n={k}]"), rhs, terms, f64::INFINITY);
    }
}

/// Adds the terminal cost (and its exit-point choice and visibility rows) to a free-end
/// model of horizon h, and pins v_h = 0.
fn add_terminal(built: &mut Built, sub: &Scenario, ctg: Option<&CostToGo>, h: usize) -> Terminal {
    let milp = &mut built.milp;
    let layout = &built.layout;
    for v in [layout.vx[h], layout.vy[h]] {
        milp.columns[v.0].lower = 0.0;
        milp.columns[v.0].upper = 0.0;
    }
    let (xh, yh) = (layout.x[h], layout.y[h]);
    let bx = Interval {
        lo: milp.columns[xh.0].lower,
        hi: milp.columns[xh.0].upper,
    };
    let by = Interval {
        lo: milp.columns[yh.0].lower,
        hi: milp.columns[yh.0].upper,
    };
    let v = sub.vehicle.v_max_kms();
    let mu_time = leg_rate(sub);
    let far = |p: [f64; 2]| {
        let dx = bx.max_distance_from(p[0]);
        let dy = by.max_distance_from(p[1]);
        (dx * dx + dy * dy).sqrt()
    };
    let near = |p: [f64; 2]| {
        let dx = (bx.lo - p[0]).max(p[0] - bx.hi).max(0.0);
        let dy = (by.lo - p[1]).max(p[1] - by.hi).max(0.0);
        (dx * dx + dy * dy).sqrt()
    };
    let target = sub.mission.target_km;
    let Some(ctg) = ctg else {
        let d = milp.continuous("terminal_distance".into(), 0.0, far(target));
        milp.add_cost(d, mu_time / v);
        distance_rows(milp, "terminal_distance", (xh, yh), d, target, None);
        return Terminal {
            choices: Vec::new(),
        };
    };
    // Sample points of the end box (cut by the region, outside the obstacles): an exit point
    // none of them sees is not offered.
    let cut = |b: Interval, r: [f64; 2]| Interval {
        lo: b.lo.max(r[0]),
        hi: b.hi.min(r[1]),
    };
    let (sx, sy) = (cut(bx, sub.region.x_km), cut(by, sub.region.y_km));
    let samples: Vec<[f64; 2]> = (0..VISIBILITY_SAMPLES)
        .flat_map(|i| (0..VISIBILITY_SAMPLES).map(move |k| (i, k)))
        .map(|(i, k)| {
            let f = |n: usize| n as f64 / (VISIBILITY_SAMPLES - 1) as f64;
            [
                sx.lo + f(i) * (sx.hi - sx.lo),
                sy.lo + f(k) * (sy.hi - sy.lo),
            ]
        })
        .filter(|q| {
            sub.obstacles
                .iter()
                .all(|o| !o.contains_strictly(q[0], q[1], 0.0))
        })
        .collect();
    let seen = |p: [f64; 2]| {
        samples
            .iter()
            .any(|&q| sub.obstacles.iter().all(|o| !segment_crosses(q, p, o)))
    };
    let mut order: Vec<(f64, usize)> = ctg
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| seen(p.position_km))
        .map(|(j, p)| (p.cost + mu_time * near(p.position_km) / v, j))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    order.truncate(MAX_EXIT_POINTS);
    let width = |r: [f64; 2]| r[1] - r[0];
    let region_diagonal = width(sub.region.x_km).hypot(width(sub.region.y_km));
    let worst = ctg.points.iter().map(|p| p.cost).fold(0.0, f64::max);
    let d_max = ctg
        .points
        .iter()
        .map(|p| far(p.position_km))
        .fold(0.0, f64::max);
    let d = milp.continuous("terminal_distance".into(), 0.0, d_max);
    milp.add_cost(d, mu_time / v);
    let mut choices = Vec::new();
    let mut once = Vec::new();
    for &(_, j) in &order {
        let p = ctg.points[j];
        let beta = milp.binary(format!("exit[point={j}]"));
        milp.add_cost(beta, p.cost);
        once.push((beta, 1.0));
        choices.push((Some(j), beta));
        let m = far(p.position_km);
        distance_rows(
            milp,
            &format!("terminal_distance[point={j}]"),
            (xh, yh),
            d,
            p.position_km,
            Some((beta, m)),
        );
        visibility_rows(
            milp,
            j,
            beta,
            p.position_km,
            (bx, by),
            (xh, yh),
            &sub.obstacles,
        );
    }
    // The fallback keeps the model feasible when no offered exit point is visible.
    let fallback = milp.binary("exit[none]".into());
    milp.add_cost(fallback, worst + mu_time * region_diagonal / v);
    once.push((fallback, 1.0));
    choices.push((None, fallback));
    milp.row("exit_once".into(), 1.0, once, 1.0);
    Terminal { choices }
}

/// When β = 1, the segment r_H → P misses every obstacle's open interior. By the separating
/// axis theorem a segment and an open rectangle are disjoint exactly when one of these
/// holds: both ends left of it (r_x ≤ x_min, possible only when P_x ≤ x_min), right, below,
/// above, or all four corners c on one side of the line through r_H and P, i.e.
/// f_c(r) = (P − r) × (c − r) ≥ 0 for every c, or ≤ 0 for every c. The product's r_x·r_y terms
/// cancel, so f_c is linear in r: f_c(r) = P_x c_y − P_y c_x + r_x (P_y − c_y) + r_y (c_x − P_x).
/// One binary γ per condition, Σ γ ≥ β, big-M from the box of r_H; obstacles outside the
/// bounding box of (box ∪ {P}), or certainly separated over the box, need no rows.
fn visibility_rows(
    milp: &mut model::Milp,
    j: usize,
    beta: Var,
    p: [f64; 2],
    (bx, by): (Interval, Interval),
    (xh, yh): (Var, Var),
    obstacles: &[crate::scenario::Obstacle],
) {
    let (neg, pos) = (f64::NEG_INFINITY, f64::INFINITY);
    let hull_x = Interval {
        lo: bx.lo.min(p[0]),
        hi: bx.hi.max(p[0]),
    };
    let hull_y = Interval {
        lo: by.lo.min(p[1]),
        hi: by.hi.max(p[1]),
    };
    for (k, o) in obstacles.iter().enumerate() {
        if o.x_km[1] <= hull_x.lo
            || o.x_km[0] >= hull_x.hi
            || o.y_km[1] <= hull_y.lo
            || o.y_km[0] >= hull_y.hi
        {
            continue;
        }
        let corners = [
            [o.x_km[0], o.y_km[0]],
            [o.x_km[1], o.y_km[0]],
            [o.x_km[0], o.y_km[1]],
            [o.x_km[1], o.y_km[1]],
        ];
        // f_c(r) = a·r_x + b·r_y + k0, and its range over the box.
        let planes: Vec<(f64, f64, f64, f64, f64)> = corners
            .iter()
            .map(|c| {
                let (a, b, k0) = (p[1] - c[1], c[0] - p[0], p[0] * c[1] - p[1] * c[0]);
                let ends = |i: Interval, w: f64| {
                    let (u, v) = (w * i.lo, w * i.hi);
                    (u.min(v), u.max(v))
                };
                let (ax0, ax1) = ends(bx, a);
                let (by0, by1) = ends(by, b);
                (a, b, k0, ax0 + by0 + k0, ax1 + by1 + k0)
            })
            .collect();
        // Axis conditions that P allows: (axis, below, certain over the box).
        let mut axis = Vec::new();
        if p[0] <= o.x_km[0] {
            axis.push((0, true, bx.hi <= o.x_km[0]));
        }
        if p[0] >= o.x_km[1] {
            axis.push((0, false, bx.lo >= o.x_km[1]));
        }
        if p[1] <= o.y_km[0] {
            axis.push((1, true, by.hi <= o.y_km[0]));
        }
        if p[1] >= o.y_km[1] {
            axis.push((1, false, by.lo >= o.y_km[1]));
        }
        let left_certain = planes.iter().all(|f| f.3 >= 0.0);
        let right_certain = planes.iter().all(|f| f.4 <= 0.0);
        if left_certain || right_certain || axis.iter().any(|a| a.2) {
            continue;
        }
        let name = format!("visible[point={j}][obstacle={k}]");
        let mut any = vec![(beta, -1.0)];
        for &(ax, below, _) in &axis {
            let gamma = milp.binary(format!("{name}[axis={ax}][below={below}]"));
            any.push((gamma, 1.0));
            let (col, box_, range) = if ax == 0 {
                (xh, bx, o.x_km)
            } else {
                (yh, by, o.y_km)
            };
            if below {
                let m = (box_.hi - range[0]).max(0.0);
                milp.row(
                    format!("{name}[axis={ax}][below=true]"),
                    neg,
                    vec![(col, 1.0), (gamma, m)],
                    range[0] + m,
                );
            } else {
                let m = (range[1] - box_.lo).max(0.0);
                milp.row(
                    format!("{name}[axis={ax}][below=false]"),
                    range[1] - m,
                    vec![(col, 1.0), (gamma, -m)],
                    pos,
                );
            }
        }
        // The two sides of the line: every f_c ≥ 0, or every f_c ≤ 0.
        for (side, sign) in [("left", 1.0), ("right", -1.0)] {
            let possible = planes
                .iter()
                .all(|f| if sign > 0.0 { f.4 >= 0.0 } else { f.3 <= 0.0 });
            if !possible {
                continue;
            }
            let gamma = milp.binary(format!("{name}[line={side}]"));
            any.push((gamma, 1.0));
            for (c, f) in planes.iter().enumerate() {
                // sign·f_c(r) ≥ −M(1 − γ), M = max(0, −min over the box of sign·f_c).
                let least = if sign > 0.0 { f.3 } else { -f.4 };
                let m = (-least).max(0.0);
                milp.row(
                    format!("{name}[line={side}][corner={c}]"),
                    -sign * f.2 - m,
                    vec![(xh, sign * f.0), (yh, sign * f.1), (gamma, -m)],
                    pos,
                );
            }
        }
        if any.len() == 1 {
            // No condition can hold: P is never visible from the box past this obstacle.
            milp.columns[beta.0].upper = 0.0;
        } else {
            milp.row(format!("{name}[some_axis]"), 0.0, any, pos);
        }
    }
}

/// Plans a validated scenario by receding horizon with the default solver.
pub fn plan_receding(
    scenario: &Scenario,
    receding: &RecedingOptions,
    options: &PlanOptions,
    observer: &dyn Observer<Iteration>,
) -> Result<RecedingReport, crate::Error> {
    plan_receding_with(scenario, receding, options, &Highs, observer)
}

/// Plans a validated scenario by receding horizon with a given solver. Iteration k of
/// `observer` is `iterations[k]` of the result (the steps flown so far are the sum of the
/// finished iterations' `steps_flown`).
pub fn plan_receding_with(
    scenario: &Scenario,
    receding: &RecedingOptions,
    options: &PlanOptions,
    solver: &dyn MilpSolver,
    observer: &dyn Observer<Iteration>,
) -> Result<RecedingReport, crate::Error> {
    let s = scenario;
    let settings = RecedingSettings {
        horizon_steps: receding.horizon_steps as u32,
        execute_steps: receding.execute_steps as u32,
        cost_to_go: receding.cost_to_go,
    };
    crate::scenario::validate_receding(&settings, s.mission.waypoints.len()).map_err(|issue| {
        crate::scenario::ScenarioError::Invalid {
            source_name: s.display_name().to_string(),
            field: issue.field,
            value: issue.value,
            expected: issue.expected,
        }
    })?;
    if crate::risk::probability::effective_exposure_budget(s).is_some() {
        // Each H-step model would get the whole mission's budget: not the same problem.
        return Err(crate::scenario::ScenarioError::Invalid {
            source_name: s.display_name().to_string(),
            field: "objective.exposure_budget".into(),
            value: format!("{:?}", s.objective.exposure_budget),
            expected: "no exposure budget or detection_probability_max: receding-horizon \
                       planning cannot split a mission budget over its plans yet"
                .into(),
        }
        .into());
    }
    let limit = s.time.horizon_steps as usize;
    let (h_max, e_max) = (receding.horizon_steps, receding.execute_steps);
    let detection = RiskFunction::from_scenario(s);
    let table = RiskTable::from_scenario(s, &detection);
    let fit_error = table.fit_error(&detection, s.vehicle.v_max_kms(), 7, 16);
    let ctg_start = Instant::now();
    let ctg = receding.cost_to_go.then(|| CostToGo::of(s));
    let ctg_time = ctg_start.elapsed().as_secs_f64();
    let base = SolveOptions {
        time_limit_s: options.time_limit_s.unwrap_or(s.solver.time_limit_s),
        mip_rel_gap: options.mip_rel_gap.unwrap_or(s.solver.mip_rel_gap),
        threads: options.threads.max(1),
        log: options.log,
        initial_solution: None,
        interrupt: options.interrupt.clone(),
        random_seed: 0,
        objective_cutoff: None,
    };
    let final_options = PlanOptions {
        formulation: Some(Formulation::Decomposed),
        ..options.clone()
    };
    let dist_to_go = |st: &State| {
        let t = s.mission.target_km;
        (st.position_km[0] - t[0]).hypot(st.position_km[1] - t[1])
    };
    let mut states = vec![State {
        position_km: s.mission.start_km,
        velocity_kms: s.mission.start_velocity_kms(),
    }];
    let mut controls: Vec<[f64; 2]> = Vec::new();
    let mut iterations: Vec<Iteration> = Vec::new();
    let mut status = RecedingStatus::StepLimit;
    let mut message = None;
    let mut all_optimal = true;
    loop {
        let flown = states.len() - 1;
        let left = limit - flown;
        if left == 0 {
            message = Some(format!(
                "the mission's step limit time.horizon_steps = {limit} was used up {:.3} km \
                 from the target",
                dist_to_go(&states[flown])
            ));
            break;
        }
        let h = h_max.min(left);
        let here = states[flown];
        let sub = from_state(s, &here, h);
        // Final leg: the exact planner, once the target may be reachable within h steps.
        if diagnose::earliest_arrival(&sub) <= h {
            observer.started(iterations.len());
            let r = crate::plan::plan_with(&sub, &final_options, solver)?;
            let arrived = r.trajectory.as_ref();
            let it = Iteration {
                index: iterations.len(),
                kind: "final_leg",
                start_step: flown,
                plan_steps: arrived.map_or(h, Trajectory::arrival_step),
                steps_flown: arrived.map_or(0, Trajectory::arrival_step),
                status: match r.status {
                    PlanStatus::Optimal => "optimal",
                    PlanStatus::TimeLimit => "time_limit",
                    PlanStatus::Interrupted => "interrupted",
                    PlanStatus::Infeasible => "infeasible",
                    PlanStatus::Unbounded => "unbounded",
                    PlanStatus::Error => "error",
                    PlanStatus::Receding => "receding",
                }
                .to_string(),
                solve_time_s: r.solve_time_s,
                build_time_s: r.build_time_s,
                mip_gap: r.mip_gap,
                objective: r.objective,
                terminal_cost: None,
                exit_point_km: None,
                distance_to_go_km: arrived
                    .and_then(|t| t.states.last())
                    .map_or(dist_to_go(&here), dist_to_go),
                model: r.model,
            };
            if let Some(tr) = arrived {
                all_optimal &= r.status == PlanStatus::Optimal;
                states.extend_from_slice(&tr.states[1..]);
                controls.extend_from_slice(&tr.controls_kms2);
                observer.finished(it.index, &it);
                iterations.push(it);
                status = RecedingStatus::Arrived;
                break;
            }
            observer.finished(it.index, &it);
            iterations.push(it);
            match r.status {
                PlanStatus::Interrupted => {
                    status = RecedingStatus::Interrupted;
                    break;
                }
                PlanStatus::Error | PlanStatus::Unbounded => {
                    status = RecedingStatus::Error;
                    message = r.message;
                    break;
                }
                // Not reachable after all (the test is a lower bound): plan a free end.
                _ => {}
            }
        }
        let build_start = Instant::now();
        let (built, terminal) = match build_free_end(&sub, &table, ctg.as_ref(), h) {
            Ok(b) => b,
            Err(model::ProvenInfeasible(why)) => {
                status = RecedingStatus::Infeasible;
                message = Some(format!(
                    "iteration {} (from step {flown}): {why}",
                    iterations.len()
                ));
                break;
            }
        };
        let build_time_s = build_start.elapsed().as_secs_f64();
        observer.started(iterations.len());
        let result = solver.solve(&built.milp, &base)?;
        let incumbent = result.outcome.incumbent().cloned();
        let mut it = Iteration {
            index: iterations.len(),
            kind: "free_end",
            start_step: flown,
            plan_steps: h,
            steps_flown: 0,
            status: result.outcome.status_word().to_string(),
            solve_time_s: result.stats.time_s,
            build_time_s,
            mip_gap: result.stats.mip_gap,
            objective: incumbent
                .as_ref()
                .map(|i| i.objective + built.objective_offset),
            terminal_cost: None,
            exit_point_km: None,
            distance_to_go_km: dist_to_go(&here),
            model: ModelSize::of(&built),
        };
        let Some(inc) = incumbent else {
            status = match result.outcome {
                Outcome::Infeasible => RecedingStatus::Infeasible,
                Outcome::TimeLimit(_) => RecedingStatus::TimeLimit,
                Outcome::Interrupted(_) => RecedingStatus::Interrupted,
                _ => RecedingStatus::Error,
            };
            message = Some(match &result.outcome {
                Outcome::Failed(why) => why.clone(),
                _ => format!(
                    "iteration {} (from step {flown}): {}; the vehicle would fly the rest of the \
                     previous plan, which ends at rest",
                    iterations.len(),
                    status.word()
                ),
            });
            observer.finished(it.index, &it);
            iterations.push(it);
            break;
        };
        if matches!(result.outcome, Outcome::Interrupted(_)) {
            // Ctrl-C: stop here rather than fly a plan cut short.
            status = RecedingStatus::Interrupted;
            observer.finished(it.index, &it);
            iterations.push(it);
            break;
        }
        all_optimal &= matches!(result.outcome, Outcome::Optimal(_));
        let plan = solution::extract(&built.layout, &inc.values, s.time.dt_s).trajectory;
        let e = e_max.min(h);
        states.extend_from_slice(&plan.states[1..=e]);
        controls.extend_from_slice(&plan.controls_kms2[..e]);
        it.steps_flown = e;
        it.distance_to_go_km = dist_to_go(&plan.states[e]);
        let term_vars = |values: &[f64]| {
            built
                .milp
                .columns
                .iter()
                .zip(values)
                .filter(|(c, _)| c.name.starts_with("exit[") || c.name == "terminal_distance")
                .map(|(c, v)| c.cost * v)
                .sum::<f64>()
        };
        it.terminal_cost = Some(term_vars(&inc.values));
        it.exit_point_km = terminal
            .choices
            .iter()
            .find(|(_, b)| inc.values[b.0] > 0.5)
            .and_then(|(j, _)| {
                j.map(|j| ctg.as_ref().map_or([0.0; 2], |c| c.points[j].position_km))
            });
        observer.finished(it.index, &it);
        iterations.push(it);
    }
    let trajectory = Trajectory {
        dt_s: s.time.dt_s,
        states,
        controls_kms2: controls,
    };
    let mut report = Report::unsolved(s, Formulation::Decomposed);
    report.fit_max_rel_error = fit_error.max_rel_error;
    report.build_time_s = ctg_time + iterations.iter().map(|i| i.build_time_s).sum::<f64>();
    report.solve_time_s = iterations.iter().map(|i| i.solve_time_s).sum();
    report.model = iterations
        .iter()
        .map(|i| i.model)
        .max_by_key(|m| m.binaries)
        .unwrap_or_default();
    report.subproblems = iterations
        .iter()
        .map(|i| Subproblem {
            arrival_step: None,
            status: i.status.clone(),
            model: i.model,
            solve_time_s: i.solve_time_s,
            nodes: 0,
        })
        .collect();
    let cells: Vec<Option<usize>> = trajectory
        .states
        .iter()
        .enumerate()
        .map(|(t, st)| {
            (t > 0)
                .then(|| table.cell_at(st.position_km[0], st.position_km[1]))
                .flatten()
        })
        .collect();
    let exposure = solution::exposure_figures(&trajectory, &cells, &table, &detection);
    report.status = match status {
        RecedingStatus::Arrived | RecedingStatus::StepLimit => PlanStatus::Receding,
        RecedingStatus::TimeLimit => PlanStatus::TimeLimit,
        RecedingStatus::Infeasible => PlanStatus::Infeasible,
        RecedingStatus::Interrupted => PlanStatus::Interrupted,
        RecedingStatus::Error => PlanStatus::Error,
    };
    report.message = Some(match (&message, status) {
        (Some(m), _) => m.clone(),
        (None, RecedingStatus::Arrived) => format!(
            "receding horizon H = {h_max}, E = {e_max} ({}): {} MILP plan(s){}; the stitched \
             trajectory is not a proven optimum of the whole mission",
            if receding.cost_to_go {
                "visibility-graph cost-to-go"
            } else {
                "no cost-to-go: straight-line time to the target"
            },
            iterations.len(),
            if all_optimal {
                ", each optimal"
            } else {
                ", some stopped at a limit"
            }
        ),
        (None, st) => st.word().to_string(),
    });
    if trajectory.states.len() > 1 {
        report.objective = Some(
            s.objective.mu_time * trajectory.arrival_time_s()
                + s.objective.mu_risk * exposure.exposure_linear,
        );
        report.exposure = Some(exposure);
        report.verification = Some(verify::verify(s, &trajectory));
        report.cells = cells;
        report.trajectory = Some(trajectory);
    }
    Ok(RecedingReport {
        status,
        message,
        options: *receding,
        iterations,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Milp;
    use crate::scenario::Obstacle;

    fn square() -> Obstacle {
        Obstacle {
            x_km: [0.0, 1.0],
            y_km: [0.0, 1.0],
        }
    }

    #[test]
    fn segments_through_the_interior_cross_and_edges_do_not() {
        let o = square();
        assert!(segment_crosses([-1.0, 0.5], [2.0, 0.5], &o));
        assert!(segment_crosses([-1.0, -1.0], [2.0, 2.0], &o));
        // Along an edge, through a corner only, or outside: no crossing.
        assert!(!segment_crosses([-1.0, 0.0], [2.0, 0.0], &o));
        assert!(!segment_crosses([-1.0, 1.0], [1.0, -1.0], &o));
        assert!(!segment_crosses([-1.0, 2.0], [2.0, 2.0], &o));
        assert!(!segment_crosses([1.0, 0.0], [1.0, 1.0], &o));
    }

    #[test]
    fn the_cost_to_go_goes_round_a_wall_between_a_corner_and_the_target() {
        let mut s = Scenario::paper_fig6();
        s.objective.mu_risk = 0.0;
        s.mission.target_km = [2.0, -5.5];
        let ctg = CostToGo::of(&s);
        let v = s.vehicle.v_max_kms();
        // The target is the last point, at cost 0; the corner north-west of the obstacle
        // (−1, −2) sees the target only round the obstacle's west side.
        assert_eq!(ctg.points.last().map(|p| p.cost), Some(0.0));
        let nw = ctg
            .points
            .iter()
            .find(|p| p.position_km[0] < -1.0 && p.position_km[1] > -2.0)
            .expect("the north-west corner is an exit point");
        let straight = (nw.position_km[0] - 2.0).hypot(nw.position_km[1] + 5.5) / v;
        assert!(nw.cost > straight * 1.05, "{} vs {straight}", nw.cost);
        // Every cost is at least the straight-line time (triangle inequality).
        for p in &ctg.points {
            let d = (p.position_km[0] - 2.0).hypot(p.position_km[1] + 5.5) / v;
            assert!(p.cost >= d - 1e-9);
        }
    }

    /// The visibility rows admit r exactly when the segment r → P misses the obstacles: a
    /// fixed r and β = 1 in a MILP of only those rows, against [`segment_crosses`].
    #[test]
    fn visibility_rows_are_exact_on_random_segments() {
        use crate::solver::{MilpSolver, highs::Highs};
        let obstacles = vec![
            Obstacle {
                x_km: [1.0, 2.0],
                y_km: [0.0, 3.0],
            },
            Obstacle {
                x_km: [3.0, 5.0],
                y_km: [1.0, 1.5],
            },
        ];
        // A small deterministic generator (no extra dependency).
        let mut seed = 12345u64;
        let mut next = |lo: f64, hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut seen, mut hidden) = (0, 0);
        for case in 0..120 {
            let free = |q: [f64; 2]| {
                obstacles
                    .iter()
                    .all(|o| !o.contains_strictly(q[0], q[1], 0.0))
            };
            let (r, p) = loop {
                let r = [next(-1.0, 6.0), next(-1.0, 4.0)];
                let p = [next(-1.0, 6.0), next(-1.0, 4.0)];
                if free(r) && free(p) {
                    break (r, p);
                }
            };
            let mut milp = Milp::default();
            let box_x = Interval { lo: -1.0, hi: 6.0 };
            let box_y = Interval { lo: -1.0, hi: 4.0 };
            let x = milp.continuous("x".into(), r[0], r[0]);
            let y = milp.continuous("y".into(), r[1], r[1]);
            let beta = milp.binary("beta".into());
            milp.columns[beta.0].lower = 1.0;
            visibility_rows(&mut milp, 0, beta, p, (box_x, box_y), (x, y), &obstacles);
            let result = Highs.solve(&milp, &SolveOptions::default()).unwrap();
            let feasible = result.outcome.incumbent().is_some();
            let visible = obstacles.iter().all(|o| !segment_crosses(r, p, o));
            assert_eq!(feasible, visible, "case {case}: r = {r:?}, P = {p:?}");
            if visible {
                seen += 1;
            } else {
                hidden += 1;
            }
        }
        assert!(seen > 20 && hidden > 20, "{seen} visible, {hidden} hidden");
    }

    #[test]
    fn bad_receding_arguments_say_what_is_expected() {
        assert_eq!(
            RecedingOptions::parse("12:4"),
            Ok(RecedingOptions {
                horizon_steps: 12,
                execute_steps: 4,
                cost_to_go: true
            })
        );
        for bad in ["12", "4:12", "0:0", "a:b", "12:0", "3000:1", "-1:1"] {
            let e = RecedingOptions::parse(bad).unwrap_err();
            assert!(e.contains("expected H:E"), "{bad}: {e}");
        }
    }
}
