//! Receding-horizon planning for long missions (issue #6), with a cost-to-go after
//! Bellingham, Richards & How (2002).
//!
//! (The driver loop is about 570 lines; the rest of the file's 720 are its unit tests. The
//! cost-to-go lives in `analysis/cost_to_go.rs`, the terminal rows in `model/terminal.rs`.)
//!
//! A single MILP over a mission of hundreds of steps is out of reach, so the planner solves
//! short ones: from the current state, an H-step *free-end* model
//! ([`BuildOptions::free_end`]: dynamics, limits, region, obstacles, inter-step avoidance if
//! set, exposure; no arrival) plus a terminal cost that estimates the rest of the mission;
//! it flies the first E steps and plans again. Once the target can be reached within H steps
//! ([`Analysis::earliest_arrival`] of the sub-scenario from the current state), the ordinary
//! exact planner ([`crate::plan_with`]) plans the final leg. The executed pieces are stitched
//! into one [`Trajectory`] that the same independent verifier checks against the original
//! scenario, whose `time.horizon_steps` is the mission's overall step limit.
//!
//! # Cost-to-go (`analysis/cost_to_go.rs`)
//!
//! Exit points P_j: every corner of what the model avoids (the rectangles, and the convex
//! pieces of the polygon zones and of a non-convex region's outside, all grown by
//! `model.obstacle_margin_m` as the model grows them) pushed out by a small distance (kept
//! when it lies in the region and outside every shape), and the target. Their cost-to-go c_j
//! is a shortest path to the target over the visibility graph (segments that do not pass
//! through any shape's open interior), each edge costing μ1·length/v_max + μ2·exposure, the
//! exposure sampled along the edge at the step length with the exact D flown at v_max along
//! the edge. What c_j must satisfy, and why it does with polygons too, is stated at
//! `CostToGo::of` (`analysis/cost_to_go.rs`): the graph's paths are flyable, so the
//! terminal cost never prices a route through a zone, and, up to the push-out, the time
//! part of c_j is the least time of such a route (a lower bound on the rest of the
//! mission), since the graph holds every convex corner of the avoided shapes. The terminal
//! cost of a plan ending at r_H is
//!
//!   c_j + rate·|r_H − P_j| / v_max   for the exit point chosen by binaries β_j, Σ_j β_j = 1,
//!
//! with rate = `leg_rate` = μ1 + μ2·(a floor on D over the region), so that the last leg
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
//! side of the line through r_H and P_j, which is linear in r_H since P_j is fixed); per
//! convex piece of a polygon zone (or of a non-convex region's outside) near the segment,
//! one binary per side P_j lies outside of (both ends outside that side) and two for the
//! line (`piece_visibility_rows`). To keep
//! the MILP small only the `MAX_EXIT_POINTS` (8) exit points with the smallest lower bound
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
//! snapped onto it, one within 0.1 mm inside a convex piece of a zone (or of a non-convex
//! region's outside) moved just out across that side (solver round-off; the verifier allows
//! 1 mm). Each H-step model avoids the polygon zones, the margin and the region polygon
//! as the whole-horizon model does (the same builder; with inter-step avoidance the legs
//! too). Not supported yet: waypoints, and exposure budgets (each plan would get the whole
//! mission's budget).

use std::time::Instant;

use serde::Serialize;

use crate::analysis::Analysis;
use crate::model::terminal::{self, Terminal};
use crate::model::{self, BuildOptions, Built};
use crate::observe::Observer;
use crate::plan::PlanOptions;
use crate::report::{PlanStatus, Report, Subproblem, SubproblemStatus, snake_case_words};
use crate::risk::{RiskFunction, RiskTable};
use crate::scenario::{Formulation, RecedingSettings, Scenario};
use crate::solution::{self, ModelSize};
use crate::solver::{MilpSolver, Outcome, highs::Highs};
use crate::trajectory::{State, Trajectory};
use crate::verify;

use crate::analysis::cost_to_go::CostToGo;

/// Distance within which a re-planning start is snapped onto an obstacle edge, km.
const SNAP_KM: f64 = 1e-7;
/// How far past a polygon piece's side a snapped start is put, km (0.1 µm).
const SNAP_PAST_KM: f64 = 1e-10;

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

snake_case_words!(RecedingStatus {
    Arrived => "arrived",
    StepLimit => "step_limit",
    Infeasible => "infeasible",
    TimeLimit => "time_limit",
    Interrupted => "interrupted",
    Error => "error",
});

/// What a re-plan solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum IterationKind {
    /// An H-step plan with a terminal cost.
    FreeEnd,
    /// The exact planner to the target.
    FinalLeg,
}

snake_case_words!(IterationKind {
    FreeEnd => "free_end",
    FinalLeg => "final_leg",
});

impl RecedingStatus {
    /// The status in a phrase.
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
    /// A free-end plan or the final leg.
    pub kind: IterationKind,
    /// The mission step the plan starts at.
    pub start_step: usize,
    /// Steps of the plan (H, or fewer near the step limit; the arrival step of a final leg).
    pub plan_steps: usize,
    /// Steps of it flown.
    pub steps_flown: usize,
    /// How its MILP (for a final leg, its search) ended.
    pub status: SubproblemStatus,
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
    /// How the run ended.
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

/// The free-end model of one re-plan: `analysis` is that of the sub-scenario from the current
/// state with `time.horizon_steps` ≥ `horizon`; the model has [`BuildOptions::free_end`], ends
/// at rest (v_H = 0) and carries the terminal cost (with `cost_to_go`, the exit-point choice
/// and its visibility rows; without, the straight-line time to the target).
pub(crate) fn build_free_end(
    analysis: &Analysis,
    cost_to_go: Option<&CostToGo>,
    horizon: usize,
) -> Result<(Built, Terminal), model::ProvenInfeasible> {
    let opts = BuildOptions {
        free_end: true,
        ..BuildOptions::strengthened(Some(horizon))
    };
    let mut built = model::build_from(analysis, opts)?;
    let terminal = terminal::add_terminal(&mut built, analysis.scenario(), cost_to_go, horizon);
    Ok((built, terminal))
}

/// The sub-scenario from a state with a horizon of `steps` (no `[receding]` table).
pub(crate) fn from_state(s: &Scenario, state: &State, steps: usize) -> Scenario {
    let mut sub = s.clone();
    // A plan's end point may touch an obstacle's edge only up to the solver's tolerance
    // (x = 6 − 2e-15 on the edge x = 6); the next model, whose start is fixed, would then
    // read it as a hair inside. Edges within 0.1 mm are snapped onto (the verifier allows 1 mm).
    let mut p = state.position_km;
    for o in &s.avoided_obstacles() {
        for (axis, range) in [(0, o.x_km), (1, o.y_km)] {
            for edge in range {
                if (p[axis] - edge).abs() <= SNAP_KM {
                    p[axis] = edge;
                }
            }
        }
    }
    // A hair inside a convex piece (a zone's, grown by the margin, or a non-convex region's
    // outside): moved out across its nearest side, just past the line (a point exactly on
    // a slanted line may round to either side of it).
    for piece in s.avoided_pieces() {
        if !piece.contains_strictly(p, 0.0) {
            continue;
        }
        let nearest = piece
            .edges
            .iter()
            .map(|h| {
                (
                    h.offset_km - h.normal[0] * p[0] - h.normal[1] * p[1],
                    h.normal,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((depth, n)) = nearest
            && depth <= SNAP_KM
        {
            let out = depth + SNAP_PAST_KM;
            p = [p[0] + out * n[0], p[1] + out * n[1]];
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
    if scenario.layer_count().is_some() {
        // Each plan would choose its own first layer: the seams could jump layers.
        return Err(crate::scenario::ScenarioError::Invalid {
            source_name: scenario.display_name().to_string(),
            field: "vehicle.altitude_mode".into(),
            value: "\"layers\"".into(),
            expected: "\"fixed\" or \"agl\" with receding-horizon planning (altitude layers are planned over the whole horizon)".into(),
        }
        .into());
    }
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
    let base = options.solve_options(s);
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
        let analysis = Analysis::of(&sub, &table);
        // Final leg: the exact planner, once the target may be reachable within h steps.
        if analysis.earliest_arrival() <= h {
            observer.started(iterations.len());
            let r = crate::plan::plan_with(&sub, &final_options, solver)?;
            let arrived = r.trajectory.as_ref();
            let it = Iteration {
                index: iterations.len(),
                kind: IterationKind::FinalLeg,
                start_step: flown,
                plan_steps: arrived.map_or(h, Trajectory::arrival_step),
                steps_flown: arrived.map_or(0, Trajectory::arrival_step),
                status: match r.status {
                    PlanStatus::Optimal => SubproblemStatus::Optimal,
                    PlanStatus::TimeLimit => SubproblemStatus::TimeLimit,
                    PlanStatus::Interrupted => SubproblemStatus::Interrupted,
                    PlanStatus::Infeasible => SubproblemStatus::Infeasible,
                    PlanStatus::Unbounded => SubproblemStatus::Unbounded,
                    PlanStatus::Error => SubproblemStatus::Error,
                    PlanStatus::Receding => unreachable!("plan_with never ends as receding"),
                },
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
        let (built, terminal) = match build_free_end(&analysis, ctg.as_ref(), h) {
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
            kind: IterationKind::FreeEnd,
            start_step: flown,
            plan_steps: h,
            steps_flown: 0,
            status: SubproblemStatus::from(&result.outcome),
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
        alt_m: None,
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
            status: i.status,
            model: i.model,
            solve_time_s: i.solve_time_s,
            nodes: 0,
            root_bound: None,
        })
        .collect();
    let cells = table.cells_along(&trajectory);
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
        report.objective = Some(solution::linear_objective(s, &trajectory, &exposure));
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
    use crate::model::Var;
    use crate::solver::SolveOptions;
    use crate::verify::ViolationKind;

    #[test]
    fn free_end_plans_end_at_rest_outside_the_obstacles_and_need_not_arrive() {
        let s = Scenario::from_file(std::path::Path::new(
            "benches/scenarios/richards-how-3.toml",
        ))
        .unwrap();
        let detection = RiskFunction::from_scenario(&s);
        let table = RiskTable::from_scenario(&s, &detection);
        let ctg = CostToGo::of(&s);
        let h = 8;
        let start = State {
            position_km: s.mission.start_km,
            velocity_kms: s.mission.start_velocity_kms(),
        };
        let sub = from_state(&s, &start, h);
        let analysis = Analysis::of(&sub, &table);
        let (built, terminal) = build_free_end(&analysis, Some(&ctg), h).unwrap();
        // No arrival binaries; one exit choice per offered point plus the fallback.
        assert!(built.layout.arrival.iter().all(Option::is_none));
        assert!(terminal.choices.len() >= 2);
        let result = Highs.solve(&built.milp, &SolveOptions::default()).unwrap();
        let values = &result.outcome.incumbent().expect("a plan").values;
        let tr = solution::extract(&built.layout, values, s.time.dt_s).trajectory;
        assert_eq!(tr.arrival_step(), h);
        let last = tr.states[h];
        assert!(last.velocity_kms[0].abs() < 1e-12 && last.velocity_kms[1].abs() < 1e-12);
        // Against the sub-scenario: everything holds but the arrival (the end is far from it).
        let v = verify::verify(&sub, &tr);
        let kinds: Vec<ViolationKind> = v.violations.iter().map(|x| x.kind).collect();
        assert_eq!(kinds, vec![ViolationKind::Arrival], "{:?}", v.violations);
        // Exactly one exit choice, and it is not the fallback: some corner is visible.
        let chosen: Vec<&(Option<usize>, Var)> = terminal
            .choices
            .iter()
            .filter(|(_, b)| values[b.0] > 0.5)
            .collect();
        assert_eq!(chosen.len(), 1);
        let j = chosen[0].0.expect("a visible exit point");
        let p = ctg.points[j].position_km;
        assert!(
            s.obstacles
                .iter()
                .all(|o| !crate::analysis::cost_to_go::segment_crosses(last.position_km, p, o)),
            "the chosen exit point {p:?} must be visible from {:?}",
            last.position_km
        );
    }

    /// A re-planning start a hair inside a slanted side of a zone's piece (grown by the
    /// margin) is moved just outside it; one well inside is left for the model to refuse.
    #[test]
    fn a_start_a_hair_inside_a_slanted_piece_is_moved_out() {
        let s = Scenario::from_file(std::path::Path::new(
            "benches/scenarios/receding-polygons.toml",
        ))
        .unwrap();
        let piece = s.polygons[1]
            .avoided_pieces(s.obstacle_margin_km())
            .remove(0);
        let h = piece.edges[0];
        assert!(
            h.normal[0].abs() > 0.1 && h.normal[1].abs() > 0.1,
            "slanted"
        );
        // The middle of that side, 1e-9 km inside.
        let (a, b) = (piece.vertices[0], piece.vertices[1]);
        let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let at = |depth: f64| State {
            position_km: [mid[0] - depth * h.normal[0], mid[1] - depth * h.normal[1]],
            velocity_kms: [0.0, 0.0],
        };
        assert!(piece.contains_strictly(at(1e-9).position_km, 0.0));
        let moved = from_state(&s, &at(1e-9), 4).mission.start_km;
        assert!(!piece.contains_strictly(moved, 0.0));
        let out = h.normal[0] * moved[0] + h.normal[1] * moved[1] - h.offset_km;
        assert!(out > 0.0 && out < 1e-9, "{out}");
        let (deep, kept) = (
            at(1e-3).position_km,
            from_state(&s, &at(1e-3), 4).mission.start_km,
        );
        assert!((deep[0] - kept[0]).abs() < 1e-15 && (deep[1] - kept[1]).abs() < 1e-15);
    }

    #[test]
    fn receding_words_are_the_json_names() {
        use crate::report::tests::words_agree_with_serde;
        words_agree_with_serde(RecedingStatus::ALL);
        words_agree_with_serde(IterationKind::ALL);
        assert_eq!(RecedingStatus::StepLimit.to_string(), "step_limit");
        assert_eq!(IterationKind::FinalLeg.to_string(), "final_leg");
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
