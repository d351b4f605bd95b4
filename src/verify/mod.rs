//! Independent verification of a trajectory against its scenario.
//!
//! (One file, a little over 700 lines, on purpose: each check and its message sit side by side,
//! and its tests are in `tests.rs`.)
//!
//! The verifier reads only the [`Scenario`] and the [`Trajectory`]; it never looks at the MILP or
//! the solver, so a wrong model or a wrong extraction of the solution shows up here. It checks
//! the constraints of docs/model.md ("Constraints"), each binding from step 1 up to and including the
//! arrival step (the last state; nothing after arrival exists in a trajectory):
//!
//! - **Shape** — at least one state, one control fewer than states, `dt_s` equal to the
//!   scenario's Δt (relative 1e-9), arrival step ≤ `horizon_steps`, every number finite.
//! - **Start** — r₀ and v₀ are the mission's start position and start velocity.
//! - **Dynamics** — zero-order-hold double integrator, v_{t+1} = v_t + u_t Δt,
//!   r_{t+1} = r_t + v_t Δt + ½ u_t Δt², per component.
//! - **Speed and acceleration limits** — the N-gon of Eqn 2, vx cos φ_n + vy sin φ_n ≤ v_max for
//!   t = 1..=arrival and the same for every control with u_max; the worst side is reported.
//! - **Region** — the closed planning box, t = 1..=arrival, and a region polygon; a leg
//!   leaving a non-convex region polygon between samples is treated as a leg through an
//!   obstacle (listed as a crossing, a violation with inter-step avoidance).
//! - **Obstacles** — open rectangles (touching is allowed), at the samples t = 1..=arrival.
//!   The straight segments between consecutive samples t−1 → t are checked too; a segment
//!   through an obstacle's interior is always listed in [`Verification::segment_crossings`],
//!   but it is a violation only when the scenario asks for inter-step avoidance
//!   (`model.interstep_avoidance`), since the canonical model constrains only the samples.
//! - **Arrival** — the arrival step is ≥ 1 and its position lies within
//!   `target_tolerance_km` of the target per axis (∞-norm, Eqn 5).
//! - **Cap** — with a stated cap (`objective.exposure_budget`, `detection_probability_max`),
//!   the exact exposure Σ D(r_t, v_t) Δt (or the exact P_detect) is at most the cap (relative
//!   1e-6); above it is a violation with `objective.cap_on = "guaranteed"` (the default, whose
//!   model guarantees it) and a warning ([`Verification::cap_excess`]) with `"fit"`.
//! - **Waypoints** — in order, at steps 1 ≤ s₁ ≤ s₂ ≤ … ≤ arrival, each within its tolerance per
//!   axis; the earliest greedy assignment decides (it succeeds whenever any assignment does).
//!
//! # Tolerances
//!
//! A solver returns numbers that satisfy its rows only up to its feasibility tolerance, so every
//! comparison allows a small slack ([`Tolerances`], default 1e-6 km = 1 mm on positions,
//! 1e-8 km/s = 0.01 mm/s on velocities, and 1e-6 of v_max or u_max on the polygon limits). The
//! slacks are far below anything that matters physically and far above the round-off of
//! integrating a trajectory in `f64`. [`verify`] uses [`Tolerances::for_scenario`], which
//! widens the velocity slack to 1 mm per step (1e-6 km / Δt) because the model's velocity
//! columns are in km per step; the solver is run ten times tighter than these slacks. Tolerance zones widen what is allowed: boxes grow by the
//! position slack, obstacles shrink by it.
//!
//! Besides the checks, [`Verification`] carries the true exposure Σ_{t=1..arrival} D(r_t, v_t) Δt
//! with the exact detection function ([`true_exposure`]), the largest speed and the largest
//! acceleration.

use serde::Serialize;

use crate::risk::RiskModel;
use crate::risk::probability::{StepRisk, effective_exposure_budget, exposure_of_probability};
use crate::scenario::{CapOn, Obstacle, Scenario};
use crate::trajectory::Trajectory;

pub mod terrain;
#[cfg(test)]
mod tests;

/// Relative tolerance on the step length: a trajectory carries Δt copied from the scenario, so
/// anything but round-off is a different time grid.
const DT_REL_TOL: f64 = 1e-9;

/// Slack allowed in each comparison.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Positions, km, per component (dynamics, start, region, obstacles, target, waypoints).
    /// Default 1e-6 km (1 mm).
    pub position_km: f64,
    /// Velocities, km/s, per component (dynamics, start). Default 1e-8 km/s (0.01 mm/s).
    pub velocity_kms: f64,
    /// Speed and acceleration polygon limits, relative to v_max and u_max. Default 1e-6.
    pub limit_rel: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            position_km: 1e-6,
            velocity_kms: 1e-8,
            limit_rel: 1e-6,
        }
    }
}

impl Tolerances {
    /// The tolerances for a scenario's time step. The model holds velocities as km per step,
    /// so the solver's residual on a velocity row is a length; per second it is that length
    /// over Δt. Positions and limits keep the defaults.
    pub fn for_scenario(s: &Scenario) -> Tolerances {
        let default = Tolerances::default();
        Tolerances {
            velocity_kms: default.velocity_kms.max(default.position_km / s.time.dt_s),
            ..default
        }
    }
}

/// What a violation is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// The start state differs from the mission's start.
    Start,
    /// A state does not follow from the previous state and control.
    Dynamics,
    /// A velocity lies outside the speed polygon.
    SpeedLimit,
    /// A control lies outside the acceleration polygon.
    AccelerationLimit,
    /// A position lies outside the planning region.
    Region,
    /// A sampled position lies inside an obstacle.
    Obstacle,
    /// The segment between two consecutive samples passes through an obstacle.
    ObstacleSegment,
    /// The last state is not at the target, or there is no step after the start.
    Arrival,
    /// A waypoint is not visited in order before arrival.
    Waypoint,
    /// The trajectory is malformed: counts, step length, horizon, non-finite numbers.
    Shape,
    /// The exact exposure (or exact P_detect) lies above the scenario's stated cap
    /// (`exposure_budget`, `detection_probability_max`).
    Cap,
    /// With `[terrain]`: a sample or a leg clears the ground by less than
    /// `terrain.clearance_m` ([`terrain`]).
    Clearance,
    /// With altitude layers: a step's altitude is missing or no layer, or changes by more
    /// than one layer or faster than the climb or descent rate ([`terrain`]).
    Altitude,
}

/// One failed check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// What failed.
    pub kind: ViolationKind,
    /// The step it failed at (a state's or a control's index; for a segment, its end step),
    /// where the failure belongs to one step.
    pub step: Option<usize>,
    /// Human-readable account naming the step and the amounts, in the paper's units.
    pub message: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The outcome of [`verify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// True when there are no violations.
    pub passed: bool,
    /// Every failed check, in the order: shape, start, dynamics, limits, region, obstacles,
    /// segments (with inter-step avoidance), arrival, waypoints, cap (with
    /// `objective.cap_on = "guaranteed"`, the default).
    pub violations: Vec<Violation>,
    /// The exact exposure or P_detect above the stated cap, whatever `objective.cap_on` says
    /// (kind [`ViolationKind::Cap`]): also in `violations` with `cap_on = "guaranteed"`, only
    /// here (a warning) with `cap_on = "fit"`, which accepts that risk.
    pub cap_excess: Option<Violation>,
    /// Segments between consecutive samples that pass through an obstacle's interior, whether
    /// or not the scenario forbids them (kind [`ViolationKind::ObstacleSegment`]), or that
    /// leave a non-convex region polygon (kind [`ViolationKind::Region`]).
    pub segment_crossings: Vec<Violation>,
    /// Σ_{t=1..arrival} D(r_t, v_t) Δt with the exact D (D × seconds); with P_D models,
    /// Σ g_t = −ln(1 − P_detect).
    pub exposure_true: f64,
    /// Exact mission probability of detection 1 − Π (1 − p_t), where the radars have P_D
    /// models (`None` with the ellipsoid's D).
    pub detection_probability: Option<f64>,
    /// Largest Euclidean speed over t = 1..=arrival, km/h.
    pub max_speed_kmh: f64,
    /// Largest Euclidean acceleration over the controls, m/s².
    pub max_accel_ms2: f64,
    /// With `[terrain]`: the least clearance, the masked share per radar and the per-step
    /// altitudes ([`terrain::TerrainCheck`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub terrain: Option<terrain::TerrainCheck>,
}

/// Verifies a trajectory with the default [`Tolerances`].
pub fn verify(scenario: &Scenario, trajectory: &Trajectory) -> Verification {
    verify_with(scenario, trajectory, &Tolerances::for_scenario(scenario))
}

/// Verifies a trajectory against every constraint of the scenario, with the given slack.
pub fn verify_with(scenario: &Scenario, trajectory: &Trajectory, tol: &Tolerances) -> Verification {
    let mut c = Checker {
        s: scenario,
        tr: trajectory,
        tol,
        violations: Vec::new(),
        crossings: Vec::new(),
    };
    // With no states there is nothing else to look at.
    if c.shape() {
        c.start();
        c.dynamics();
        c.speed_limit();
        c.acceleration_limit();
        c.region();
        c.obstacles();
        c.polygons();
        c.margins();
        c.segments();
        c.arrival();
        c.waypoints();
    }
    let terrain = terrain::check(scenario, trajectory).map(|(check, short)| {
        for (kind, step, message) in short {
            c.push(kind, Some(step), message);
        }
        check
    });
    let states = trajectory.states.get(1..).unwrap_or(&[]);
    let max_speed_kmh = states
        .iter()
        .map(|st| norm(st.velocity_kms) * 3600.0)
        .fold(0.0, f64::max);
    let max_accel_ms2 = trajectory
        .controls_kms2
        .iter()
        .map(|&u| norm(u) * 1000.0)
        .fold(0.0, f64::max);
    let exposure_true = true_exposure(scenario, trajectory);
    let detection_probability = detection_probability(scenario, trajectory);
    let cap_excess = cap_excess(scenario, exposure_true, detection_probability);
    if let Some(v) = cap_excess
        .as_ref()
        .filter(|_| scenario.objective.cap_on == CapOn::Guaranteed)
    {
        c.violations.push(v.clone());
    }
    Verification {
        passed: c.violations.is_empty(),
        cap_excess,
        exposure_true,
        detection_probability,
        max_speed_kmh,
        max_accel_ms2,
        violations: c.violations,
        segment_crossings: c.crossings,
        terrain,
    }
}

/// Relative slack on a cap: the solver meets the budget row only up to its feasibility
/// tolerance (about 1e-7 of the exposure unit, the median candidate cell's exposure,
/// `Builder::finish_risk`).
const CAP_REL_TOL: f64 = 1e-6;

/// The exact figures against the stated cap, where they exceed it: the exposure against
/// `exposure_budget` and −ln(1 − p) of `detection_probability_max` (the smaller binds; the
/// two tests are one, since the exact exposure is −ln(1 − P_detect) with P_D models).
fn cap_excess(s: &Scenario, exposure_true: f64, p_detect: Option<f64>) -> Option<Violation> {
    let cap = effective_exposure_budget(s)?;
    if exposure_true <= cap * (1.0 + CAP_REL_TOL) {
        return None;
    }
    let how = match s.objective.cap_on {
        CapOn::Guaranteed => "objective.cap_on = \"guaranteed\"",
        CapOn::Fit => {
            "objective.cap_on = \"fit\": the cap was enforced on the fitted planes, which under-rate the risk here"
        }
    };
    let mut figures = Vec::new();
    if let (Some(p_max), Some(p)) = (s.objective.detection_probability_max, p_detect)
        && p > p_max * (1.0 + CAP_REL_TOL)
    {
        figures.push(format!(
            "exact P_detect {:.4} % above the cap objective.detection_probability_max = {} %",
            100.0 * p,
            num(100.0 * p_max)
        ));
    }
    // A budget that only restates p (`plan` does so) is the same test: said once, as p.
    let from_p = s
        .objective
        .detection_probability_max
        .map(exposure_of_probability);
    if let Some(b) = s.objective.exposure_budget.filter(|&b| Some(b) != from_p)
        && exposure_true > b * (1.0 + CAP_REL_TOL)
    {
        figures.push(format!(
            "exact exposure {exposure_true:.6e} above the cap objective.exposure_budget = {b:e}"
        ));
    }
    if figures.is_empty() {
        // The cap came from p alone and the probability is not at hand: say it on the exposure.
        figures.push(format!(
            "exact exposure {exposure_true:.6e} above the cap {cap:e}"
        ));
    }
    Some(Violation {
        kind: ViolationKind::Cap,
        step: None,
        message: format!("cap: {} ({how})", figures.join("; ")),
    })
}

/// True exposure Σ_{t=1..arrival} D(r_t, v_t) Δt with the exact detection function D and the
/// scenario's Δt (docs/model.md, "What a plan reports"). The start state is not counted.
/// With P_D models for the radars, D is the detection rate g/Δt and this sum is
/// Σ g_t = −ln(1 − P_detect) ([`crate::risk::probability`]).
/// With altitude layers, each state's risk is the masked risk at its own altitude
/// (`Trajectory::alt_m`; [`crate::risk::probability::StepRisk`]).
pub fn true_exposure(scenario: &Scenario, trajectory: &Trajectory) -> f64 {
    let models = StepRisk::of(scenario, trajectory);
    let dt = scenario.time.dt_s;
    trajectory
        .states
        .iter()
        .enumerate()
        .skip(1)
        .map(|(t, st)| {
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            models.at(t).value(x, y, vx, vy) * dt
        })
        .sum()
}

/// The exact probability of being detected on the mission, 1 − Π_{t=1..arrival} (1 − p_t),
/// from the radars' P_D models; `None` with the ellipsoid's D. The start state is not counted.
pub fn detection_probability(scenario: &Scenario, trajectory: &Trajectory) -> Option<f64> {
    let models = StepRisk::of(scenario, trajectory);
    let escape = trajectory
        .states
        .iter()
        .enumerate()
        .skip(1)
        .map(|(t, st)| {
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            models.at(t).step_probability(x, y, vx, vy).map(|p| 1.0 - p)
        })
        .product::<Option<f64>>()?;
    Some(1.0 - escape)
}

/// Runs the checks and collects what fails.
struct Checker<'a> {
    s: &'a Scenario,
    tr: &'a Trajectory,
    tol: &'a Tolerances,
    violations: Vec<Violation>,
    crossings: Vec<Violation>,
}

impl Checker<'_> {
    /// A leg that leaves the region or cuts an obstacle between samples: always a crossing,
    /// and a violation too where the scenario forbids it (inter-step avoidance).
    fn crossing(&mut self, v: Violation, forbidden: bool) {
        if forbidden {
            self.violations.push(v.clone());
        }
        self.crossings.push(v);
    }

    fn push(&mut self, kind: ViolationKind, step: Option<usize>, message: String) {
        self.violations.push(Violation {
            kind,
            step,
            message,
        });
    }

    fn arrival_step(&self) -> usize {
        self.tr.arrival_step()
    }

    /// Shape checks; false when there is no state at all.
    fn shape(&mut self) -> bool {
        let n = self.tr.states.len();
        if n == 0 {
            self.push(
                ViolationKind::Shape,
                None,
                "the trajectory has no states; it must hold at least the start and the arrival step"
                    .to_string(),
            );
            return false;
        }
        let arrival = n - 1;
        let controls = self.tr.controls_kms2.len();
        if controls != arrival {
            self.push(
                ViolationKind::Shape,
                None,
                format!(
                    "the trajectory has {n} states (arrival step {arrival}) and {controls} controls; \
                     expected {arrival} controls, one per step before arrival"
                ),
            );
        }
        let (dt, want) = (self.tr.dt_s, self.s.time.dt_s);
        // Negated so that a NaN step length fails too.
        let same_dt = (dt - want).abs() <= DT_REL_TOL * want.abs();
        if !same_dt {
            self.push(
                ViolationKind::Shape,
                None,
                format!(
                    "the trajectory's step length is {} s; the scenario's is {} s",
                    num(dt),
                    num(want)
                ),
            );
        }
        let horizon = self.s.time.horizon_steps as usize;
        if arrival > horizon {
            self.push(
                ViolationKind::Shape,
                Some(arrival),
                format!(
                    "step {arrival}: the arrival step is beyond the horizon of {horizon} steps"
                ),
            );
        }
        for (t, st) in self.tr.states.iter().enumerate() {
            let finite = st
                .position_km
                .iter()
                .chain(st.velocity_kms.iter())
                .all(|v| v.is_finite());
            if !finite {
                self.push(
                    ViolationKind::Shape,
                    Some(t),
                    format!(
                        "step {t}: the state has a non-finite number: position {} km, velocity {} km/s",
                        pt(st.position_km),
                        pt(st.velocity_kms)
                    ),
                );
            }
        }
        for (t, u) in self.tr.controls_kms2.iter().enumerate() {
            if !u.iter().all(|v| v.is_finite()) {
                self.push(
                    ViolationKind::Shape,
                    Some(t),
                    format!(
                        "step {t}: the control has a non-finite number: {} km/s²",
                        pt(*u)
                    ),
                );
            }
        }
        true
    }

    fn start(&mut self) {
        let st = self.tr.states[0];
        let (r0, v0) = (self.s.mission.start_km, self.s.mission.start_velocity_kms());
        let dr = dist_inf(st.position_km, r0);
        let dv = dist_inf(st.velocity_kms, v0);
        if dr > self.tol.position_km {
            self.push(
                ViolationKind::Start,
                Some(0),
                format!(
                    "step 0: position {} km is {} km (per axis) from the mission's start {} km",
                    pt(st.position_km),
                    num(dr),
                    pt(r0)
                ),
            );
        }
        if dv > self.tol.velocity_kms {
            self.push(
                ViolationKind::Start,
                Some(0),
                format!(
                    "step 0: velocity {} km/h is {} km/h (per axis) from the mission's start velocity {} km/h",
                    pt(kmh(st.velocity_kms)),
                    num(dv * 3600.0),
                    pt(self.s.mission.start_velocity_kmh)
                ),
            );
        }
    }

    fn dynamics(&mut self) {
        // The model's Δt, not the trajectory's: a differing Δt is already a shape violation.
        let dt = self.s.time.dt_s;
        let steps = self.tr.controls_kms2.len().min(self.arrival_step());
        for t in 0..steps {
            let (cur, next) = (self.tr.states[t], self.tr.states[t + 1]);
            let u = self.tr.controls_kms2[t];
            let ([x, y], [vx, vy]) = (cur.position_km, cur.velocity_kms);
            let v_pred = [vx + u[0] * dt, vy + u[1] * dt];
            let r_pred = [
                x + vx * dt + 0.5 * u[0] * dt * dt,
                y + vy * dt + 0.5 * u[1] * dt * dt,
            ];
            let dr = dist_inf(next.position_km, r_pred);
            let dv = dist_inf(next.velocity_kms, v_pred);
            let mut parts = Vec::new();
            if dr > self.tol.position_km {
                parts.push(format!(
                    "position {} km is {} km (per axis) from {} km",
                    pt(next.position_km),
                    num(dr),
                    pt(r_pred)
                ));
            }
            if dv > self.tol.velocity_kms {
                parts.push(format!(
                    "velocity {} km/h is {} km/h (per axis) from {} km/h",
                    pt(kmh(next.velocity_kms)),
                    num(dv * 3600.0),
                    pt(kmh(v_pred))
                ));
            }
            if !parts.is_empty() {
                self.push(
                    ViolationKind::Dynamics,
                    Some(t + 1),
                    format!(
                        "step {}: {}, the values that step {t} and its control {} m/s² give",
                        t + 1,
                        parts.join("; "),
                        pt([u[0] * 1000.0, u[1] * 1000.0])
                    ),
                );
            }
        }
    }

    fn speed_limit(&mut self) {
        let v_max = self.s.vehicle.speed_apothem_kms();
        let dirs = self.s.vehicle.polygon_directions();
        let slack = self.tol.limit_rel * v_max;
        for t in 1..self.tr.states.len() {
            let v = self.tr.states[t].velocity_kms;
            if let Some((excess, phi)) = polygon_excess(&dirs, v, v_max)
                && excess > slack
            {
                self.push(
                    ViolationKind::SpeedLimit,
                    Some(t),
                    format!(
                        "step {t}: velocity {} km/h (speed {} km/h) exceeds the {}-sided speed polygon \
                         of {} km/h by {} km/h, worst on the side at {}°",
                        pt(kmh(v)),
                        num(norm(v) * 3600.0),
                        dirs.len(),
                        num(self.s.vehicle.v_max_kmh),
                        num(excess * 3600.0),
                        num(phi)
                    ),
                );
            }
        }
    }

    fn acceleration_limit(&mut self) {
        let u_max = self.s.vehicle.accel_apothem_kms2();
        let dirs = self.s.vehicle.polygon_directions();
        let slack = self.tol.limit_rel * u_max;
        for (t, &u) in self.tr.controls_kms2.iter().enumerate() {
            if let Some((excess, phi)) = polygon_excess(&dirs, u, u_max)
                && excess > slack
            {
                self.push(
                    ViolationKind::AccelerationLimit,
                    Some(t),
                    format!(
                        "step {t}: control {} m/s² (magnitude {} m/s²) exceeds the {}-sided \
                         acceleration polygon of {} m/s² by {} m/s², worst on the side at {}°",
                        pt([u[0] * 1000.0, u[1] * 1000.0]),
                        num(norm(u) * 1000.0),
                        dirs.len(),
                        num(self.s.vehicle.u_max_ms2),
                        num(excess * 1000.0),
                        num(phi)
                    ),
                );
            }
        }
    }

    fn region(&mut self) {
        let (xr, yr) = (self.s.region.x_km, self.s.region.y_km);
        for t in 1..self.tr.states.len() {
            let [x, y] = self.tr.states[t].position_km;
            // Distance outside the box, per axis (negative inside).
            let out = (xr[0] - x).max(x - xr[1]).max(yr[0] - y).max(y - yr[1]);
            if out > self.tol.position_km {
                self.push(
                    ViolationKind::Region,
                    Some(t),
                    format!(
                        "step {t}: position {} km is {} km outside the region x ∈ {}, y ∈ {} km",
                        pt([x, y]),
                        num(out),
                        range(xr),
                        range(yr)
                    ),
                );
            }
            if let Some(out) = self.s.region.polygon_excess_km([x, y])
                && out > self.tol.position_km
            {
                self.push(
                    ViolationKind::Region,
                    Some(t),
                    format!(
                        "step {t}: position {} km is {} km outside the region polygon",
                        pt([x, y]),
                        num(out),
                    ),
                );
            }
        }
        // A non-convex region: a leg between two samples inside it may still leave it.
        let Some(outside) = self.s.region.outside_zone() else {
            return;
        };
        let forbidden = self.s.model.interstep_avoidance;
        for t in 1..self.tr.states.len() {
            let (a, b) = (
                self.tr.states[t - 1].position_km,
                self.tr.states[t].position_km,
            );
            let Some((s0, s1)) = outside.segment_inside(a, b, self.tol.position_km) else {
                continue;
            };
            let at = |s: f64| [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
            let (p, q) = (at(s0), at(s1));
            let v = Violation {
                kind: ViolationKind::Region,
                step: Some(t),
                message: format!(
                    "step {t}: the segment from step {} at {} km to step {t} at {} km leaves the \
                     region polygon for {} km, from {} to {} km",
                    t - 1,
                    pt(a),
                    pt(b),
                    num(norm([q[0] - p[0], q[1] - p[1]])),
                    pt(p),
                    pt(q)
                ),
            };
            self.crossing(v, forbidden);
        }
    }

    /// With `model.obstacle_margin_m`: every sample, and every segment between samples,
    /// at least the margin (less the tolerance) from every obstacle, by the exact distance
    /// (the model's grown shapes hold more than the margin: it passes these).
    fn margins(&mut self) {
        let margin = self.s.obstacle_margin_km();
        if margin <= 0.0 {
            return;
        }
        let need = margin - self.tol.position_km;
        let margin_m = self.s.model.obstacle_margin_m;
        let zones: Vec<(String, crate::scenario::PolygonZone)> = self
            .s
            .obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| (format!("obstacles[{k}] {}", describe(o)), o.as_zone()))
            .chain(
                self.s
                    .polygons
                    .iter()
                    .enumerate()
                    .map(|(k, z)| (z.label(k), z.clone())),
            )
            .collect();
        let forbidden = self.s.model.interstep_avoidance;
        for t in 1..self.tr.states.len() {
            let (a, b) = (
                self.tr.states[t - 1].position_km,
                self.tr.states[t].position_km,
            );
            for (label, z) in &zones {
                let d = -z.depth_km(b);
                if d < need {
                    self.push(
                        ViolationKind::Obstacle,
                        Some(t),
                        format!(
                            "step {t}: position {} km is {} km from {label}, within model.obstacle_margin_m = {} m",
                            pt(b),
                            num(d.max(0.0)),
                            num(margin_m)
                        ),
                    );
                }
                let c = z.clearance_km(a, b);
                if c < need && d >= need && -z.depth_km(a) >= need {
                    let v = Violation {
                        kind: ViolationKind::ObstacleSegment,
                        step: Some(t),
                        message: format!(
                            "step {t}: the segment from step {} at {} km to step {t} at {} km comes within {} km of {label}, within model.obstacle_margin_m = {} m",
                            t - 1,
                            pt(a),
                            pt(b),
                            num(c),
                            num(margin_m)
                        ),
                    };
                    self.crossing(v, forbidden);
                }
            }
        }
    }

    fn obstacles(&mut self) {
        let margin = self.tol.position_km;
        for t in 1..self.tr.states.len() {
            let [x, y] = self.tr.states[t].position_km;
            for (k, o) in self.s.obstacles.iter().enumerate() {
                if o.contains_strictly(x, y, margin) {
                    self.push(
                        ViolationKind::Obstacle,
                        Some(t),
                        format!(
                            "step {t}: position {} km is {} km inside obstacles[{k}] {}",
                            pt([x, y]),
                            num(depth(o, [x, y])),
                            describe(o)
                        ),
                    );
                }
            }
        }
    }

    fn polygons(&mut self) {
        let margin = self.tol.position_km;
        for t in 1..self.tr.states.len() {
            let p = self.tr.states[t].position_km;
            for (k, z) in self.s.polygons.iter().enumerate() {
                if z.contains_strictly(p[0], p[1], margin) {
                    self.push(
                        ViolationKind::Obstacle,
                        Some(t),
                        format!(
                            "step {t}: position {} km is {} km inside {}",
                            pt(p),
                            num(z.depth_km(p)),
                            z.label(k),
                        ),
                    );
                }
            }
        }
        let forbidden = self.s.model.interstep_avoidance;
        for t in 1..self.tr.states.len() {
            let (a, b) = (
                self.tr.states[t - 1].position_km,
                self.tr.states[t].position_km,
            );
            for (k, z) in self.s.polygons.iter().enumerate() {
                let Some((s0, s1)) = z.segment_inside(a, b, margin) else {
                    continue;
                };
                let at = |s: f64| [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
                let (p, q) = (at(s0), at(s1));
                let v = Violation {
                    kind: ViolationKind::ObstacleSegment,
                    step: Some(t),
                    message: format!(
                        "step {t}: the segment from step {} at {} km to step {t} at {} km passes \
                         through {} for {} km, from {} to {} km",
                        t - 1,
                        pt(a),
                        pt(b),
                        z.label(k),
                        num(norm([q[0] - p[0], q[1] - p[1]])),
                        pt(p),
                        pt(q)
                    ),
                };
                self.crossing(v, forbidden);
            }
        }
    }

    fn segments(&mut self) {
        let margin = self.tol.position_km;
        let forbidden = self.s.model.interstep_avoidance;
        for t in 1..self.tr.states.len() {
            let (a, b) = (
                self.tr.states[t - 1].position_km,
                self.tr.states[t].position_km,
            );
            for (k, o) in self.s.obstacles.iter().enumerate() {
                let Some((s0, s1)) = clip_open(o, a, b, margin) else {
                    continue;
                };
                let at = |s: f64| [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
                let (p, q) = (at(s0), at(s1));
                let v = Violation {
                    kind: ViolationKind::ObstacleSegment,
                    step: Some(t),
                    message: format!(
                        "step {t}: the segment from step {} at {} km to step {t} at {} km passes \
                         through obstacles[{k}] {} for {} km, from {} to {} km",
                        t - 1,
                        pt(a),
                        pt(b),
                        describe(o),
                        num(norm([q[0] - p[0], q[1] - p[1]])),
                        pt(p),
                        pt(q)
                    ),
                };
                self.crossing(v, forbidden);
            }
        }
    }

    fn arrival(&mut self) {
        let arrival = self.arrival_step();
        if arrival == 0 {
            self.push(
                ViolationKind::Arrival,
                Some(0),
                "step 0: the trajectory ends at the start; arrival is at a step t ≥ 1".to_string(),
            );
            return;
        }
        let r = self.tr.states[arrival].position_km;
        let target = self.s.mission.target_km;
        let reach = self.s.mission.target_tolerance_km;
        let d = dist_inf(r, target);
        if d > reach + self.tol.position_km {
            self.push(
                ViolationKind::Arrival,
                Some(arrival),
                format!(
                    "step {arrival} (arrival): position {} km is {} km (per axis) from the target {} km; \
                     the tolerance is {} km",
                    pt(r),
                    num(d),
                    pt(target),
                    num(reach)
                ),
            );
        }
    }

    fn waypoints(&mut self) {
        let arrival = self.arrival_step();
        // Earliest step the next waypoint may use: s_w ≥ 1 and s_w ≥ s_{w−1}.
        let mut from = 1;
        let mut previous: Option<(usize, usize)> = None;
        for (w, wp) in self.s.mission.waypoints.iter().enumerate() {
            let reach = wp.tolerance_km + self.tol.position_km;
            let dist = |t: usize| dist_inf(self.tr.states[t].position_km, wp.position_km);
            // Greedy earliest visits: any feasible assignment can be moved earlier to this one.
            if let Some(t) = (from..=arrival).find(|&t| dist(t) <= reach) {
                from = t;
                previous = Some((w, t));
                continue;
            }
            let closest = (from..=arrival)
                .map(|t| (t, dist(t)))
                .filter(|(_, d)| d.is_finite())
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let after = match previous {
                Some((pw, pt)) => format!(" (after waypoints[{pw}], visited at step {pt})"),
                None => String::new(),
            };
            let nearest = match closest {
                Some((t, d)) => format!("; the closest is step {t} at {} km", num(d)),
                None => String::new(),
            };
            let later = if w + 1 < self.s.mission.waypoints.len() {
                "; later waypoints are not checked"
            } else {
                ""
            };
            self.push(
                ViolationKind::Waypoint,
                None,
                format!(
                    "waypoints[{w}] at {} km (tolerance {} km per axis) is not visited at any step \
                     {from}..={arrival}{after}{nearest}{later}",
                    pt(wp.position_km),
                    num(wp.tolerance_km)
                ),
            );
            return;
        }
    }
}

/// The largest excess of `vx cos φ + vy sin φ` over `limit` among the polygon's sides, with the
/// side's angle φ in degrees; `None` for a polygon without sides or non-finite input.
fn polygon_excess(dirs: &[(f64, f64)], v: [f64; 2], limit: f64) -> Option<(f64, f64)> {
    dirs.iter()
        .enumerate()
        .map(|(n, &(c, s))| {
            let phi = 360.0 * (n + 1) as f64 / dirs.len() as f64;
            (v[0] * c + v[1] * s - limit, phi)
        })
        .filter(|(e, _)| e.is_finite())
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// True when the segment a → b passes through the obstacle's open interior shrunk by
/// `margin_km` (running along an edge or through a corner does not count). The one segment
/// test of the crate: the verifier's, the receding planner's visibility and the tests use it.
pub fn segment_crosses(o: &Obstacle, a: [f64; 2], b: [f64; 2], margin_km: f64) -> bool {
    clip_open(o, a, b, margin_km).is_some()
}

/// The part of segment a → b (as fractions s0 < s1 of its length) that lies in the obstacle
/// shrunk by `margin`, when the segment passes through that shrunk rectangle's open interior.
/// Liang–Barsky clipping against the closed shrunk rectangle; by convexity, the clipped piece
/// meets the open interior exactly when its midpoint lies in it, so a segment that runs along an
/// edge or through a corner (touching) does not count.
fn clip_open(o: &Obstacle, a: [f64; 2], b: [f64; 2], margin: f64) -> Option<(f64, f64)> {
    let (x0, x1) = (o.x_km[0] + margin, o.x_km[1] - margin);
    let (y0, y1) = (o.y_km[0] + margin, o.y_km[1] - margin);
    // An obstacle thinner than twice the margin has no interior left.
    if !(x0 < x1 && y0 < y1) {
        return None;
    }
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    // Each pair (p, q) is one side: the point at s is inside it when p·s ≤ q.
    for (p, q) in [
        (-d[0], a[0] - x0),
        (d[0], x1 - a[0]),
        (-d[1], a[1] - y0),
        (d[1], y1 - a[1]),
    ] {
        if p < 0.0 {
            lo = lo.max(q / p);
        } else if p > 0.0 {
            hi = hi.min(q / p);
        } else if q < 0.0 {
            // Parallel to this side and outside it.
            return None;
        }
    }
    // f64::max and f64::min drop NaN quotients, so lo and hi are numbers.
    if lo > hi {
        return None;
    }
    let s = 0.5 * (lo + hi);
    let mid = [a[0] + s * d[0], a[1] + s * d[1]];
    o.contains_strictly(mid[0], mid[1], margin)
        .then_some((lo, hi))
}

/// How far a point lies inside a rectangle: the distance to its nearest side.
fn depth(o: &Obstacle, p: [f64; 2]) -> f64 {
    (p[0] - o.x_km[0])
        .min(o.x_km[1] - p[0])
        .min(p[1] - o.y_km[0])
        .min(o.y_km[1] - p[1])
}

fn describe(o: &Obstacle) -> String {
    format!("(x ∈ {}, y ∈ {} km)", range(o.x_km), range(o.y_km))
}

fn dist_inf(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

fn kmh(v: [f64; 2]) -> [f64; 2] {
    [v[0] * 3600.0, v[1] * 3600.0]
}

/// A number for a message: plain with up to six decimals in the usual range, else scientific.
fn num(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || a < f64::MIN_POSITIVE {
        return format!("{x}");
    }
    if (1e-3..1e6).contains(&a) {
        let s = format!("{x:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.3e}")
    }
}

fn pt(p: [f64; 2]) -> String {
    format!("({}, {})", num(p[0]), num(p[1]))
}

fn range(r: [f64; 2]) -> String {
    format!("[{}, {}]", num(r[0]), num(r[1]))
}
