//! Exact-risk polish (`solve --polish`): from a verified trajectory, keep its discrete choices
//! and minimise the exact objective over the continuous states and controls.
//!
//! # Problem
//!
//! The arrival step T*, one side per (step, obstacle) and the step of every waypoint are
//! read off the given trajectory and kept (the side that holds with the largest margin, with
//! inter-step avoidance one that holds at both ends of the segment, as the MILP's rows ask).
//! With those fixed, every constraint of docs/model.md is linear (dynamics, speed and acceleration
//! polygons, region, the kept obstacle sides, waypoint and target boxes), and the objective
//!
//! ```text
//! J = μ1·T*·Δt + μ2·Σ_{t=1..T*} f(r_t, v_t)·Δt      (f: the exact D, or g/Δt with P_D models)
//! ```
//!
//! is smooth wherever v_t ≠ 0. A budget (`exposure_budget`, `detection_probability_max` as
//! −ln(1 − p)) is the smooth constraint Σ f·Δt ≤ B.
//!
//! # Method: sequential linear programming with a trust region
//!
//! Each iteration linearises f at the current trajectory with its exact gradient (closed form
//! for D and for the radar equation; central differences for tabulated RCS or P_D) and solves
//! the LP "minimise the linearised J subject to the linear constraints, the linearised budget
//! and |z − z_k|∞ ≤ ρ" through the crate's solver interface (HiGHS). The LP's controls are
//! integrated exactly to give the candidate, which is **accepted only if** the verifier passes
//! it, its exact budget holds and its exact J is lower; then ρ doubles when the decrease was
//! at least half the predicted one. A rejected step quarters ρ. It stops when ρ or the
//! predicted decrease is negligible, or at the iteration or time cap. So every accepted
//! iterate is feasible and J never rises: the result is at least as good as the start.
//!
//! When the start breaks the exact budget (a trajectory of a MILP whose fit under-estimates
//! the risk), a first phase minimises the exact exposure alone by the same method until the
//! budget holds; if it cannot, the result says so and keeps the start.
//!
//! Variables are scaled to km (velocities in km per step, controls in km per step²), and the
//! polygon rows are drawn 5e-7 of their limit inside, so that the LP's tolerances stay
//! inside the verifier's.

use std::time::Instant;

use serde::Serialize;

use crate::model::Milp;
use crate::model::milp::Var;
use crate::risk::probability::{PD_CAP, ProbabilityModel, RiskModel, effective_exposure_budget};
use crate::risk::{DetectionModel, RiskFunction};
use crate::scenario::Scenario;
use crate::solver::{MilpSolver, Outcome, SolveOptions, highs::Highs};
use crate::trajectory::{State, Trajectory};
use crate::verify::{self, Verification};

/// Limits of a polish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishOptions {
    /// Largest number of LPs solved.
    pub max_iterations: usize,
    /// Initial trust-region radius, km (positions; velocities in km per step, controls in
    /// km per step²).
    pub initial_radius_km: f64,
    /// Stop once the radius is below this, km.
    pub min_radius_km: f64,
    /// Wall-clock limit, seconds.
    pub time_limit_s: f64,
}

impl Default for PolishOptions {
    fn default() -> Self {
        PolishOptions {
            max_iterations: 200,
            initial_radius_km: 0.25,
            min_radius_km: 1e-6,
            time_limit_s: 30.0,
        }
    }
}

/// What a polish did.
#[derive(Debug, Clone, Serialize)]
pub struct Polished {
    /// The polished trajectory (the start when nothing was accepted).
    pub trajectory: Trajectory,
    /// Exact J of the start.
    pub objective_before: f64,
    /// Exact J of the result.
    pub objective_after: f64,
    /// Exact exposure Σ f·Δt of the start.
    pub exposure_before: f64,
    /// Exact exposure of the result.
    pub exposure_after: f64,
    /// LPs solved.
    pub iterations: usize,
    /// Steps accepted.
    pub accepted: usize,
    /// True when the result passes the verifier and meets the exact budget (if any).
    pub feasible: bool,
    /// Why it stopped, in words.
    pub stop: String,
    /// Wall-clock time, seconds.
    pub time_s: f64,
    /// The verifier's verdict on the result.
    #[serde(skip)]
    pub verification: Verification,
}

/// A trajectory taken as it is, as a [`Polished`] with nothing accepted: its exact J and
/// exposure, the verifier's verdict and the exact budget (the certificate's upper bound where
/// no polish runs, e.g. with `[terrain]`); `why` says so in `stop`.
pub fn unpolished(s: &Scenario, trajectory: &Trajectory, why: &str) -> Polished {
    let clock = Instant::now();
    let exposure = verify::true_exposure(s, trajectory);
    let verification = verify::verify(s, trajectory);
    let feasible =
        verification.passed && effective_exposure_budget(s).is_none_or(|b| exposure <= b);
    let objective = exact_objective(s, trajectory);
    Polished {
        trajectory: trajectory.clone(),
        objective_before: objective,
        objective_after: objective,
        exposure_before: exposure,
        exposure_after: exposure,
        iterations: 0,
        accepted: 0,
        feasible,
        stop: why.to_string(),
        time_s: clock.elapsed().as_secs_f64(),
        verification,
    }
}

/// Exact J = μ1·t_arrival + μ2·Σ f·Δt of a trajectory.
pub fn exact_objective(s: &Scenario, trajectory: &Trajectory) -> f64 {
    s.objective.j(
        trajectory.arrival_time_s(),
        verify::true_exposure(s, trajectory),
    )
}

/// The gradient of the risk function with respect to (x, y, vx, vy) (v in km/s).
pub fn gradient(model: &RiskFunction, x: f64, y: f64, vx: f64, vy: f64) -> [f64; 4] {
    match model {
        RiskFunction::Ellipsoid(m) => detection_gradient(m, x, y, vx, vy),
        RiskFunction::Probability(m) => match probability_gradient(m, x, y, vx, vy) {
            Some(g) => g,
            None => central_differences(model, x, y, vx, vy),
        },
    }
}

/// σ·A/R⁴ of one radar (A the aspect factor) and its gradient in (x, y, vx, vy).
fn aspect_over_r4(rx: f64, ry: f64, h: f64, k: f64, vx: f64, vy: f64) -> (f64, [f64; 4]) {
    let r_sq = rx * rx + ry * ry + h * h;
    let r4 = r_sq * r_sq;
    let s = vx * vx + vy * vy;
    if s <= 0.0 {
        // At rest: broadside, A = 1; no direction to differentiate.
        let c = -4.0 / (r4 * r_sq);
        return (1.0 / r4, [c * rx, c * ry, 0.0, 0.0]);
    }
    let dot = rx * vx + ry * vy;
    let cos_sq = dot * dot / (r_sq * s);
    let (cos_sq, capped) = if cos_sq > 1.0 {
        (1.0, true)
    } else {
        (cos_sq, false)
    };
    let a = ((1.0 - cos_sq) + k * k * cos_sq).max(1e-300).sqrt();
    let da_dc = if capped {
        0.0
    } else {
        -(1.0 - k * k) / (2.0 * a)
    };
    let w = 2.0 * dot / (r_sq * s);
    let dc = [
        w * (vx - dot * rx / r_sq),
        w * (vy - dot * ry / r_sq),
        w * (rx - dot * vx / s),
        w * (ry - dot * vy / s),
    ];
    let value = a / r4;
    let g4 = -4.0 * a / (r4 * r_sq);
    (
        value,
        [
            da_dc * dc[0] / r4 + g4 * rx,
            da_dc * dc[1] / r4 + g4 * ry,
            da_dc * dc[2] / r4,
            da_dc * dc[3] / r4,
        ],
    )
}

fn detection_gradient(m: &DetectionModel, x: f64, y: f64, vx: f64, vy: f64) -> [f64; 4] {
    let mut g = [0.0; 4];
    for r in &m.radars {
        let (_, d) = aspect_over_r4(x - r.x_km, y - r.y_km, r.h_km, m.axis_ratio, vx, vy);
        for (gi, di) in g.iter_mut().zip(d) {
            *gi += r.sigma * di;
        }
    }
    g
}

/// The closed-form gradient of g/Δt for radar equations with the ellipsoid signature.
fn probability_gradient(
    m: &ProbabilityModel,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
) -> Option<[f64; 4]> {
    let ((broadside_m2, axis_ratio), radars) = m.ellipsoid_equations()?;
    let mut g = [0.0; 4];
    for (r, eq) in radars {
        let (q, dq) = aspect_over_r4(x - r.x_km, y - r.y_km, r.h_km, axis_ratio, vx, vy);
        // SNR = κ·A/R⁴, P_D = exp(L/(1 + SNR)), g = −ln(1 − P_D).
        let kappa = eq.snr_ref * broadside_m2 / eq.rcs_ref_m2 * eq.range_ref_km.powi(4);
        let snr = kappa * q;
        let l = eq.p_fa.ln();
        let pd = (l / (1.0 + snr)).exp();
        if pd >= PD_CAP {
            continue;
        }
        let dpd_dsnr = pd * (-l) / ((1.0 + snr) * (1.0 + snr));
        let dg = dpd_dsnr / (1.0 - pd) * kappa / m.dt_s;
        for (gi, di) in g.iter_mut().zip(dq) {
            *gi += dg * di;
        }
    }
    Some(g)
}

fn central_differences(model: &RiskFunction, x: f64, y: f64, vx: f64, vy: f64) -> [f64; 4] {
    let hp = 1e-6;
    let hv = 1e-6 * (vx.hypot(vy)).max(1e-6);
    let f = |a: f64, b: f64, c: f64, d: f64| model.value(a, b, c, d);
    [
        (f(x + hp, y, vx, vy) - f(x - hp, y, vx, vy)) / (2.0 * hp),
        (f(x, y + hp, vx, vy) - f(x, y - hp, vx, vy)) / (2.0 * hp),
        (f(x, y, vx + hv, vy) - f(x, y, vx - hv, vy)) / (2.0 * hv),
        (f(x, y, vx, vy + hv) - f(x, y, vx, vy - hv)) / (2.0 * hv),
    ]
}

/// Why a trajectory cannot be polished.
fn refuse(why: String) -> crate::Error {
    crate::Error::Polish(why)
}

/// The discrete choices kept: per step t = 1..=T*, a box [lo, hi] per coordinate that the
/// region, the kept obstacle sides, the waypoints and the target give.
struct Boxes {
    x: Vec<[f64; 2]>,
    y: Vec<[f64; 2]>,
}

/// Reads the discrete choices off a verified trajectory (module docs).
fn kept_choices(s: &Scenario, tr: &Trajectory) -> Result<Boxes, crate::Error> {
    let n = tr.arrival_step();
    let tol = verify::Tolerances::for_scenario(s).position_km;
    let mut x = vec![s.region.x_km; n + 1];
    let mut y = vec![s.region.y_km; n + 1];
    let narrow = |b: &mut [f64; 2], lo: f64, hi: f64| {
        b[0] = b[0].max(lo);
        b[1] = b[1].min(hi);
    };
    let pos = |t: usize| tr.states[t].position_km;
    for t in 1..=n {
        for (k, o) in s.avoided_obstacles().iter().enumerate() {
            // Margins of the four sides: x ≤ x_min, x ≥ x_max, y ≤ y_min, y ≥ y_max.
            let margin = |p: [f64; 2]| {
                [
                    o.x_km[0] - p[0],
                    p[0] - o.x_km[1],
                    o.y_km[0] - p[1],
                    p[1] - o.y_km[1],
                ]
            };
            let here = margin(pos(t));
            let both: [f64; 4] = if s.model.interstep_avoidance {
                let before = margin(pos(t - 1));
                std::array::from_fn(|j| here[j].min(before[j]))
            } else {
                here
            };
            let (side, m) = both
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .expect("four sides");
            if m < -tol {
                return Err(refuse(format!(
                    "step {t}: no side of obstacles[{k}] holds{} (the trajectory is not one the MILP can give)",
                    if s.model.interstep_avoidance {
                        " at both ends of the segment"
                    } else {
                        ""
                    }
                )));
            }
            match side {
                0 => narrow(&mut x[t], f64::NEG_INFINITY, o.x_km[0]),
                1 => narrow(&mut x[t], o.x_km[1], f64::INFINITY),
                2 => narrow(&mut y[t], f64::NEG_INFINITY, o.y_km[0]),
                _ => narrow(&mut y[t], o.y_km[1], f64::INFINITY),
            }
            if s.model.interstep_avoidance && t > 1 {
                match side {
                    0 => narrow(&mut x[t - 1], f64::NEG_INFINITY, o.x_km[0]),
                    1 => narrow(&mut x[t - 1], o.x_km[1], f64::INFINITY),
                    2 => narrow(&mut y[t - 1], f64::NEG_INFINITY, o.y_km[0]),
                    _ => narrow(&mut y[t - 1], o.y_km[1], f64::INFINITY),
                }
            }
        }
    }
    // Waypoints at the verifier's earliest greedy steps.
    let mut from = 1;
    for (w, wp) in s.mission.waypoints.iter().enumerate() {
        let reach = wp.tolerance_km + tol;
        let d = |t: usize| {
            let p = pos(t);
            (p[0] - wp.position_km[0])
                .abs()
                .max((p[1] - wp.position_km[1]).abs())
        };
        let Some(t) = (from..=n).find(|&t| d(t) <= reach) else {
            return Err(refuse(format!("waypoints[{w}] is not visited in order")));
        };
        from = t;
        let (p, r) = (wp.position_km, wp.tolerance_km);
        narrow(&mut x[t], p[0] - r, p[0] + r);
        narrow(&mut y[t], p[1] - r, p[1] + r);
    }
    let (p, r) = (s.mission.target_km, s.mission.target_tolerance_km);
    narrow(&mut x[n], p[0] - r, p[0] + r);
    narrow(&mut y[n], p[1] - r, p[1] + r);
    Ok(Boxes { x, y })
}

/// Integrates controls from the start state (zero-order hold, exactly as the verifier).
fn integrate(start: State, controls: &[[f64; 2]], dt: f64) -> Trajectory {
    let mut states = vec![start];
    for u in controls {
        let st = *states.last().expect("the start");
        let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
        states.push(State {
            position_km: [
                x + vx * dt + 0.5 * u[0] * dt * dt,
                y + vy * dt + 0.5 * u[1] * dt * dt,
            ],
            velocity_kms: [vx + u[0] * dt, vy + u[1] * dt],
        });
    }
    Trajectory {
        dt_s: dt,
        states,
        controls_kms2: controls.to_vec(),
        alt_m: None,
    }
}

/// The linearisation of one iteration: ∇f per state, the weight of the exposure in the LP's
/// objective (μ2, or 1 when restoring the budget), and the room B − Σ f·Δt left under the
/// budget, where the budget row is wanted.
struct Linearised {
    grads: Vec<[f64; 4]>,
    objective_weight: f64,
    budget_room: Option<f64>,
}

/// Inner margin of the polygon rows, relative to their limit.
const POLYGON_MARGIN: f64 = 5e-7;

/// The LP of one iteration: minimise Σ weight·∇f·Δz (in scaled units) within the trust
/// region; `budget` is (B − Σ f_k·Δt) on Σ ∇f·Δz·Δt, where there is one. Returns the new
/// controls (km/s²) and the predicted change of the linear objective.
fn step_lp(
    s: &Scenario,
    tr: &Trajectory,
    boxes: &Boxes,
    lin: &Linearised,
    radius_km: f64,
    solver: &dyn MilpSolver,
) -> Option<(Vec<[f64; 2]>, f64)> {
    let Linearised {
        grads,
        objective_weight,
        budget_room,
    } = lin;
    let (objective_weight, budget_room) = (*objective_weight, *budget_room);
    let n = tr.arrival_step();
    let dt = s.time.dt_s;
    let mut lp = Milp::default();
    let dirs = s.vehicle.polygon_directions();
    let v_lim = s.vehicle.v_max_kms() * dt * (1.0 - POLYGON_MARGIN);
    let u_lim = s.vehicle.u_max_kms2() * dt * dt * (1.0 - POLYGON_MARGIN);
    // Scaled columns: position km, velocity km/step, control km/step².
    let around = |value: f64, bound: [f64; 2]| {
        let lo = (value - radius_km).max(bound[0]);
        let hi = (value + radius_km).min(bound[1]);
        if lo <= hi { (lo, hi) } else { (value, value) }
    };
    let free = [f64::NEG_INFINITY, f64::INFINITY];
    let mut pos: Vec<[Var; 2]> = Vec::with_capacity(n + 1);
    let mut vel: Vec<[Var; 2]> = Vec::with_capacity(n + 1);
    let mut ctl: Vec<[Var; 2]> = Vec::with_capacity(n);
    for t in 0..=n {
        let st = tr.states[t];
        let fixed = t == 0;
        let mut col = |name: String, v: f64, b: [f64; 2]| {
            let (lo, hi) = if fixed { (v, v) } else { around(v, b) };
            lp.continuous(name, lo, hi)
        };
        pos.push([
            col(format!("x[{t}]"), st.position_km[0], boxes.x[t]),
            col(format!("y[{t}]"), st.position_km[1], boxes.y[t]),
        ]);
        vel.push([
            col(format!("vx[{t}]"), st.velocity_kms[0] * dt, free),
            col(format!("vy[{t}]"), st.velocity_kms[1] * dt, free),
        ]);
    }
    for t in 0..n {
        let u = tr.controls_kms2[t];
        ctl.push([
            lp.continuous(
                format!("ux[{t}]"),
                u[0] * dt * dt - radius_km,
                u[0] * dt * dt + radius_km,
            ),
            lp.continuous(
                format!("uy[{t}]"),
                u[1] * dt * dt - radius_km,
                u[1] * dt * dt + radius_km,
            ),
        ]);
    }
    for t in 0..n {
        for c in 0..2 {
            // v_{t+1} = v_t + u_t;  r_{t+1} = r_t + v_t + ½ u_t  (scaled).
            lp.row(
                format!("vel[{t}][{c}]"),
                0.0,
                vec![(vel[t + 1][c], 1.0), (vel[t][c], -1.0), (ctl[t][c], -1.0)],
                0.0,
            );
            lp.row(
                format!("pos[{t}][{c}]"),
                0.0,
                vec![
                    (pos[t + 1][c], 1.0),
                    (pos[t][c], -1.0),
                    (vel[t][c], -1.0),
                    (ctl[t][c], -0.5),
                ],
                0.0,
            );
        }
    }
    for (j, &(c, sn)) in dirs.iter().enumerate() {
        for (t, v) in vel.iter().enumerate().skip(1) {
            lp.row(
                format!("speed[{t}][{j}]"),
                f64::NEG_INFINITY,
                vec![(v[0], c), (v[1], sn)],
                v_lim,
            );
        }
        for (t, u) in ctl.iter().enumerate() {
            lp.row(
                format!("accel[{t}][{j}]"),
                f64::NEG_INFINITY,
                vec![(u[0], c), (u[1], sn)],
                u_lim,
            );
        }
    }
    // Linearised objective and budget: ∇f in (km, km/s) → scaled (km, km/step).
    let mut predicted = 0.0;
    let mut budget_terms = Vec::new();
    let mut budget_shift = 0.0;
    for t in 1..=n {
        let g = grads[t];
        let st = tr.states[t];
        let coefs = [
            (pos[t][0], g[0], st.position_km[0]),
            (pos[t][1], g[1], st.position_km[1]),
            (vel[t][0], g[2] / dt, st.velocity_kms[0] * dt),
            (vel[t][1], g[3] / dt, st.velocity_kms[1] * dt),
        ];
        for (var, coef, at) in coefs {
            lp.add_cost(var, objective_weight * coef * dt);
            predicted -= objective_weight * coef * dt * at;
            budget_terms.push((var, coef * dt));
            budget_shift += coef * dt * at;
        }
    }
    if let Some(room) = budget_room {
        lp.row(
            "budget".into(),
            f64::NEG_INFINITY,
            budget_terms,
            room + budget_shift,
        );
    }
    let options = SolveOptions {
        time_limit_s: 10.0,
        ..SolveOptions::default()
    };
    let result = solver.solve(&lp, &options).ok()?;
    let Outcome::Optimal(inc) = result.outcome else {
        return None;
    };
    predicted += inc.objective;
    let controls = ctl
        .iter()
        .map(|u| {
            [
                inc.values[u[0].0] / (dt * dt),
                inc.values[u[1].0] / (dt * dt),
            ]
        })
        .collect();
    Some((controls, predicted))
}

/// Polishes a verified trajectory on the exact risk (module docs) with HiGHS.
///
/// # Errors
///
/// [`crate::Error::Polish`] when the start fails the verifier or its discrete choices cannot
/// be read off it.
pub fn polish(
    s: &Scenario,
    start: &Trajectory,
    options: &PolishOptions,
) -> Result<Polished, crate::Error> {
    polish_with(s, start, options, &Highs)
}

/// As [`polish`], with a given LP solver.
pub fn polish_with(
    s: &Scenario,
    start: &Trajectory,
    options: &PolishOptions,
    solver: &dyn MilpSolver,
) -> Result<Polished, crate::Error> {
    if s.terrain.is_some() {
        return Err(refuse(
            "not with [terrain]: the masked risk jumps at the shadows' edges, where its gradient says nothing"
                .to_string(),
        ));
    }
    let clock = Instant::now();
    // Every constraint is the verifier's to judge but the cap: restoring a broken cap is this
    // method's first phase, and every accepted step is tested on the exact budget below.
    let without_cap_check = {
        let mut q = s.clone();
        q.objective.cap_on = crate::scenario::CapOn::Fit;
        q
    };
    let first = verify::verify(&without_cap_check, start);
    if !first.passed {
        return Err(refuse(format!(
            "the trajectory to polish fails the verifier: {}",
            first
                .violations
                .first()
                .map_or(String::new(), |v| v.message.clone())
        )));
    }
    let boxes = kept_choices(s, start)?;
    let model = RiskFunction::from_scenario(s);
    let budget = effective_exposure_budget(s);
    let dt = s.time.dt_s;
    let exposure = |tr: &Trajectory| verify::true_exposure(s, tr);
    let within = |e: f64| budget.is_none_or(|b| e <= b);
    let objective_before = exact_objective(s, start);
    let exposure_before = exposure(start);
    let mut current = start.clone();
    let (mut j, mut e) = (objective_before, exposure_before);
    let mut radius = options.initial_radius_km;
    let (mut iterations, mut accepted) = (0, 0);
    let stop = loop {
        // Phase 1 (budget broken): the exposure alone; phase 2: J with the budget row.
        let restoring = !within(e);
        if !restoring && s.objective.mu_risk == 0.0 && budget.is_none() {
            break "nothing to polish: μ2 = 0 and no budget (J is the arrival time, fixed)"
                .to_string();
        }
        if radius < options.min_radius_km {
            break format!("trust region below {} km", options.min_radius_km);
        }
        if iterations >= options.max_iterations {
            break format!("iteration cap of {}", options.max_iterations);
        }
        if clock.elapsed().as_secs_f64() > options.time_limit_s {
            break format!("time limit of {} s", options.time_limit_s);
        }
        let grads: Vec<[f64; 4]> = current
            .states
            .iter()
            .map(|st| {
                let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
                gradient(&model, x, y, vx, vy)
            })
            .collect();
        let (weight, room) = if restoring {
            (1.0, None)
        } else {
            (s.objective.mu_risk, budget.map(|b| b - e))
        };
        iterations += 1;
        let lin = Linearised {
            grads,
            objective_weight: weight,
            budget_room: room,
        };
        let Some((controls, predicted)) = step_lp(s, &current, &boxes, &lin, radius, solver) else {
            radius /= 4.0;
            continue;
        };
        let goal = if restoring { e } else { j };
        if -predicted <= 1e-12 * goal.abs().max(1e-300) {
            if restoring {
                break "cannot meet the exact budget: no descent of the exposure left".to_string();
            }
            break "converged: no predicted decrease left".to_string();
        }
        let candidate = integrate(current.states[0], &controls, dt);
        let (cj, ce) = (exact_objective(s, &candidate), exposure(&candidate));
        let better = if restoring {
            ce < e
        } else {
            cj < j && within(ce)
        };
        if better && verify::verify(&without_cap_check, &candidate).passed {
            let actual = if restoring { e - ce } else { j - cj };
            if actual >= 0.5 * -predicted {
                radius *= 2.0;
            }
            current = candidate;
            j = cj;
            e = ce;
            accepted += 1;
        } else {
            radius /= 4.0;
        }
    };
    let verification = verify::verify(s, &current);
    let feasible = verification.passed && within(e);
    Ok(Polished {
        objective_after: j,
        exposure_after: e,
        trajectory: current,
        objective_before,
        exposure_before,
        iterations,
        accepted,
        feasible,
        stop,
        time_s: clock.elapsed().as_secs_f64(),
        verification,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::RadarSite;
    use crate::risk::probability::{PdModel, Signature};

    #[test]
    fn the_gradient_of_d_matches_finite_differences() {
        let m = DetectionModel {
            radars: vec![
                RadarSite {
                    x_km: 0.3,
                    y_km: -0.2,
                    h_km: 1.5,
                    sigma: 1.0,
                },
                RadarSite {
                    x_km: -2.0,
                    y_km: 1.0,
                    h_km: 2.0,
                    sigma: 0.7,
                },
            ],
            axis_ratio: 0.5,
            terrain: None,
        };
        let f = RiskFunction::Ellipsoid(m.clone());
        for (x, y, vx, vy) in [
            (1.0, 2.0, 0.03, -0.01),
            (-0.5, 0.1, -0.02, 0.02),
            (0.3, -0.2, 0.04, 0.0),
        ] {
            let g = detection_gradient(&m, x, y, vx, vy);
            let n = central_differences(&f, x, y, vx, vy);
            for i in 0..4 {
                assert!(
                    (g[i] - n[i]).abs() <= 1e-5 * (g[i].abs() + n[i].abs()) + 1e-12,
                    "{i}: {} against {}",
                    g[i],
                    n[i]
                );
            }
        }
    }

    #[test]
    fn the_gradient_of_the_radar_equation_rate_matches_finite_differences() {
        use crate::risk::probability::ProbabilityRadar;
        use crate::risk::radar_equation::RadarEquation;
        let m = ProbabilityModel {
            radars: vec![ProbabilityRadar {
                x_km: 0.0,
                y_km: 0.0,
                h_km: 1.5,
                pd: PdModel::RadarEquation(RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6)),
            }],
            signature: Signature::Ellipsoid {
                broadside_m2: 1.0,
                axis_ratio: 0.5,
            },
            dt_s: 20.0,
            terrain: None,
        };
        let g = probability_gradient(&m, 12.0, 5.0, 0.03, -0.01).unwrap();
        let f = RiskFunction::Probability(m);
        let n = central_differences(&f, 12.0, 5.0, 0.03, -0.01);
        for i in 0..4 {
            assert!(
                (g[i] - n[i]).abs() <= 1e-4 * (g[i].abs() + n[i].abs()) + 1e-15,
                "{i}: {} against {}",
                g[i],
                n[i]
            );
        }
    }
}
