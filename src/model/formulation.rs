//! The MILP of MODEL.md, row by row, with switchable exact strengthenings.
//!
//! Steps t = 0..T, Δt = `dt_s`. Columns: r_t, v_t (t = 0..T, fixed at t = 0), u_t
//! (t < T), arrival binaries λ_t (t ≥ 1), obstacle side binaries δ^k_{j,t}, waypoint binaries
//! ω_{w,t}, cell binaries δ_{i,t} with disaggregated copies of x, y, vx, vy, and the exposure
//! e_t. A_t = Σ_{s<t} λ_s ("arrived before t") voids every mission constraint after arrival:
//!
//! - dynamics (Eqn 1): v_{t+1} = v_t + u_t Δt, r_{t+1} = r_t + v_t Δt + ½ u_t Δt²;
//! - N-gon limits (Eqn 2) on v_t (t ≥ 1) and u_t;
//! - arrival (Eqn 5): Σ λ_t = 1, |r_t − r_f|∞ ≤ tol + M(1 − λ_t);
//! - region: x_min − M·A_t ≤ x_t ≤ x_max + M·A_t;
//! - obstacles (Eqns 3–4, signs corrected): x_t ≤ x^k_min + Mδ₁, x_t ≥ x^k_max − Mδ₂,
//!   y_t ≤ y^k_min + Mδ₃, y_t ≥ y^k_max − Mδ₄, Σ_j δ_j ≤ 3 + A_t; with inter-step avoidance
//!   the same δ also holds r_{t−1} on that side (Richards & Turnbull 2013);
//! - ordered waypoints: Σ_t ω_{w,t} = 1, |r_t − p_w|∞ ≤ tol_w + M(1 − ω_{w,t}),
//!   Σ t·ω_w ≤ Σ t·ω_{w+1}, the last one ≤ Σ t·λ_t;
//! - cells (Eqn 11, disaggregated): Σ_i δ_{i,t} = 1, lo_i·δ_{i,t} ≤ x_{i,t} ≤ hi_i·δ_{i,t},
//!   |x_t − Σ_i x_{i,t}| ≤ M·A_t (likewise y; the velocity ties need no relaxation since
//!   |v_t| ≤ v̄ always holds);
//! - exposure: e_t ≥ Δt·Σ_i (a_i x_{i,t} + b_i y_{i,t} + c_i vx_{i,t} + d_i vy_{i,t} + e_i δ_{i,t}) − M_e·A_t, e_t ≥ 0;
//! - objective (Eqn 6): μ1·Δt·Σ t·λ_t + μ2·Σ e_t; optional budget Σ e_t ≤ B.
//!
//! Every M is the smallest value that voids its row over the reachable set (the boxes of
//! `analysis/reach.rs`, from the scenario's [`Analysis`]), never a blanket constant.
//!
//! # Scaling
//!
//! The velocity and control columns hold v·Δt (km per step) and u·Δt² (km per step²), so
//! every dynamics coefficient is 1 or ½ and all state columns are in km; the limit rows are
//! divided by their right-hand side. The solver's absolute tolerances (about 1e-6 on a MIP
//! solution) then mean about a millimetre and a relative 1e-6 on the limits, whatever the
//! scenario's units. [`crate::solution::extract`] converts back to km/s and km/s².
//!
//! # Exact strengthenings ([`BuildOptions`])
//!
//! Each one leaves the set of feasible trajectories (up to arrival) and the optimum unchanged:
//! - **fixed arrival step** t*: no λ, no relaxation, horizon t*, objective constant μ1·t*·Δt
//!   (the building block of the decomposition by arrival step);
//! - **pruning**: every box comes from the reachable set cut by the region and, with a fixed
//!   arrival, by what can still reach the target in time (`Reach::toward_arrival`). An
//!   obstacle whose box lies wholly on one side at a step needs no row there; a side the box
//!   cannot take gets no binary; a cell the box does not meet gets no binary; a waypoint the box
//!   cannot hold gets no visit binary; one remaining choice needs no binary at all;
//! - **no idle risk**: with μ2 = 0 and no budget the risk part cannot change the optimum
//!   (the risk box covers the region), so it is left out;
//! - **no zero velocity terms**: cells whose planes have c = d = 0 (the least-squares fit)
//!   need no velocity copies.

use super::milp::{Milp, Var};
use super::{Built, Layout, RiskLayout};
use crate::analysis::Analysis;
use crate::analysis::reach::{Interval, Reach};
use crate::risk::RiskTable;
use crate::scenario::{Obstacle, Scenario};

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Which obstacle side a binary relaxes (MODEL.md's δ₁..δ₄).
const SIDES: [&str; 4] = ["left", "right", "below", "above"];

/// Exact strengthenings, each switchable so that its effect can be measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BuildOptions {
    /// Fix the arrival step (horizon = this step, no arrival binaries).
    pub arrival_step: Option<usize>,
    /// Prune binaries and tighten bounds with the reachable sets.
    pub prune: bool,
    /// Leave the risk part out when it cannot change the optimum (μ2 = 0, no budget).
    pub drop_idle_risk: bool,
    /// Leave out velocity copies of cells whose planes have no velocity terms.
    pub drop_zero_velocity_terms: bool,
    /// Encode the cells as the paper's Eqn 11 does (variables scaled to [0, 1], McCormick
    /// products W = V·δ) instead of disaggregated copies (`model/paper.rs`).
    pub paper_cells: bool,
    /// With `arrival_step: Some(H)`: a free end instead of an arrival. The model has horizon
    /// H with the dynamics, limits, region, obstacles (and inter-step avoidance if set),
    /// waypoint rows and exposure, but no target box on r_H and no λ; the time term is the
    /// constant μ1·H·Δt, and the reachable bounds are `Reach::of` truncated to H. This
    /// changes the problem on purpose: it is the building block of receding-horizon planning
    /// (`crate::receding`), which adds its own terminal cost and terminal constraint.
    pub free_end: bool,
}

impl BuildOptions {
    /// The literal canonical model of MODEL.md.
    pub fn canonical() -> BuildOptions {
        BuildOptions::default()
    }

    /// The canonical model with the cells encoded as in the paper (Eqn 11 and after).
    pub fn paper() -> BuildOptions {
        BuildOptions {
            paper_cells: true,
            ..BuildOptions::default()
        }
    }

    /// Every strengthening on, for a fixed arrival step.
    pub fn strengthened(arrival_step: Option<usize>) -> BuildOptions {
        BuildOptions {
            arrival_step,
            prune: true,
            drop_idle_risk: true,
            drop_zero_velocity_terms: true,
            paper_cells: false,
            free_end: false,
        }
    }
}

/// Why a fixed-arrival model was not built: the bounds alone prove it infeasible.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProvenInfeasible(pub String);

pub(super) struct Builder<'a> {
    pub(super) s: &'a Scenario,
    pub(super) opts: BuildOptions,
    pub(super) horizon: usize,
    pub(super) reach: Reach,
    pub(super) milp: Milp,
    pub(super) layout: Layout,
    pub(super) objective_offset: f64,
}

/// Builds the model; with a fixed arrival step, the bounds may prove it infeasible first.
pub(super) fn build(analysis: &Analysis, opts: BuildOptions) -> Result<Built, ProvenInfeasible> {
    let (s, table) = (analysis.scenario(), analysis.table());
    let mut horizon = opts.arrival_step.unwrap_or(s.time.horizon_steps as usize);
    if opts.prune && opts.arrival_step.is_none() {
        // A step whose reachable box misses the region can only come after arrival: arrival
        // is earlier, and the steps from there on (free flight after arrival) can go.
        let forward = analysis.reach();
        let misses = |t: usize| {
            forward.x[t]
                .meet(Interval {
                    lo: s.region.x_km[0],
                    hi: s.region.x_km[1],
                })
                .is_empty()
                || forward.y[t]
                    .meet(Interval {
                        lo: s.region.y_km[0],
                        hi: s.region.y_km[1],
                    })
                    .is_empty()
        };
        if let Some(t) = (1..=horizon).find(|&t| misses(t)) {
            if t == 1 {
                return Err(ProvenInfeasible(
                    "the start velocity carries the vehicle out of the region at step 1, whatever the control".into(),
                ));
            }
            horizon = t - 1;
        }
    }
    let reach = match (opts.arrival_step, opts.prune) {
        (Some(t), true) if !opts.free_end => analysis
            .toward_arrival(t)
            .ok_or_else(|| ProvenInfeasible(format!("the target cannot be reached at step {t}")))?,
        _ => {
            let mut r = analysis.reach().clone();
            for v in [&mut r.x, &mut r.y, &mut r.vx, &mut r.vy] {
                v.truncate(horizon + 1);
            }
            r
        }
    };
    let mut b = Builder {
        s,
        opts,
        horizon,
        reach,
        milp: Milp::default(),
        layout: Layout::default(),
        objective_offset: 0.0,
    };
    b.states_and_dynamics();
    b.limits();
    b.arrival();
    b.region();
    b.obstacles()?;
    b.waypoints()?;
    let idle = s.objective.mu_risk == 0.0 && s.objective.exposure_budget.is_none();
    if !(opts.drop_idle_risk && idle) {
        if opts.paper_cells {
            super::paper::risk(&mut b, table);
        } else {
            b.risk(table);
        }
    }
    Ok(Built {
        milp: b.milp,
        layout: b.layout,
        objective_offset: b.objective_offset,
    })
}

impl Builder<'_> {
    pub(super) fn dt(&self) -> f64 {
        self.s.time.dt_s
    }

    fn fixed(&self) -> bool {
        self.opts.arrival_step.is_some()
    }

    /// Terms of M·A_t = M·Σ_{s<t} λ_s (none with a fixed arrival step).
    pub(super) fn arrived_before(&self, t: usize, m: f64) -> Vec<(Var, f64)> {
        (1..t)
            .filter_map(|s| {
                self.layout
                    .arrival
                    .get(s)
                    .copied()
                    .flatten()
                    .map(|v| (v, m))
            })
            .collect()
    }

    fn pos(&self, axis: usize, t: usize) -> Var {
        if axis == 0 {
            self.layout.x[t]
        } else {
            self.layout.y[t]
        }
    }

    /// Every value the position can take at step t, before or after arrival.
    pub(super) fn reach_pos(&self, axis: usize, t: usize) -> Interval {
        if axis == 0 {
            self.reach.x[t]
        } else {
            self.reach.y[t]
        }
    }

    /// Position bounds while the mission still binds: the reachable set cut by the region.
    fn pre_arrival(&self, axis: usize, t: usize) -> Interval {
        let region = if axis == 0 {
            self.s.region.x_km
        } else {
            self.s.region.y_km
        };
        let reach = self.reach_pos(axis, t);
        if t == 0 {
            return reach;
        }
        reach.meet(Interval {
            lo: region[0],
            hi: region[1],
        })
    }

    fn states_and_dynamics(&mut self) {
        let (h, dt) = (self.horizon, self.dt());
        let u_box = self.s.vehicle.control_box_kms2();
        let u_step = dt * dt;
        let tol = self.s.mission.target_tolerance_km;
        let target = self.s.mission.target_km;
        for t in 0..=h {
            let mut r = [self.reach.x[t], self.reach.y[t]];
            if self.fixed() && !self.opts.free_end && t == h {
                // Arrival at t*: the target box is the bound (Eqn 5 with λ_{t*} = 1).
                for (a, ra) in r.iter_mut().enumerate() {
                    *ra = ra.meet(Interval {
                        lo: target[a] - tol,
                        hi: target[a] + tol,
                    });
                }
            }
            let (rvx, rvy) = (self.reach.vx[t], self.reach.vy[t]);
            let x = self
                .milp
                .continuous(format!("x[t={t}]"), r[0].lo, r[0].hi.max(r[0].lo));
            let y = self
                .milp
                .continuous(format!("y[t={t}]"), r[1].lo, r[1].hi.max(r[1].lo));
            let vx = self
                .milp
                .continuous(format!("vx[t={t}]"), rvx.lo * dt, rvx.hi * dt);
            let vy = self
                .milp
                .continuous(format!("vy[t={t}]"), rvy.lo * dt, rvy.hi * dt);
            self.layout.x.push(x);
            self.layout.y.push(y);
            self.layout.vx.push(vx);
            self.layout.vy.push(vy);
        }
        for t in 0..h {
            let ux = self.milp.continuous(
                format!("ux[t={t}]"),
                u_box[0][0] * u_step,
                u_box[0][1] * u_step,
            );
            let uy = self.milp.continuous(
                format!("uy[t={t}]"),
                u_box[1][0] * u_step,
                u_box[1][1] * u_step,
            );
            self.layout.ux.push(ux);
            self.layout.uy.push(uy);
        }
        let l = self.layout.clone();
        for t in 0..h {
            for (axis, r, v, u) in [("x", &l.x, &l.vx, &l.ux), ("y", &l.y, &l.vy, &l.uy)] {
                self.milp.row(
                    format!("dynamics_v[t={t}][axis={axis}]"),
                    0.0,
                    vec![(v[t + 1], 1.0), (v[t], -1.0), (u[t], -1.0)],
                    0.0,
                );
                self.milp.row(
                    format!("dynamics_r[t={t}][axis={axis}]"),
                    0.0,
                    vec![(r[t + 1], 1.0), (r[t], -1.0), (v[t], -1.0), (u[t], -0.5)],
                    0.0,
                );
            }
        }
    }

    fn limits(&mut self) {
        let h = self.horizon;
        let dt = self.dt();
        // Scaled so that the right-hand side is 1: the solver's absolute feasibility
        // tolerance then reads as a relative one on the limit.
        let v_step = self.s.vehicle.v_max_kms() * dt;
        let u_step = self.s.vehicle.u_max_kms2() * dt * dt;
        let dirs = self.s.vehicle.polygon_directions();
        for t in 1..=h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![
                    (self.layout.vx[t], c / v_step),
                    (self.layout.vy[t], sn / v_step),
                ];
                self.milp
                    .row(format!("speed[t={t}][n={}]", n + 1), NEG, terms, 1.0);
            }
        }
        for t in 0..h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![
                    (self.layout.ux[t], c / u_step),
                    (self.layout.uy[t], sn / u_step),
                ];
                self.milp
                    .row(format!("accel[t={t}][n={}]", n + 1), NEG, terms, 1.0);
            }
        }
    }

    fn arrival(&mut self) {
        let h = self.horizon;
        let dt = self.dt();
        let mu_time = self.s.objective.mu_time;
        self.layout.arrival = vec![None; h + 1];
        if self.fixed() {
            // The target box is already the bound of r_{t*}; the time term is a constant.
            self.objective_offset = mu_time * dt * h as f64;
            return;
        }
        let target = self.s.mission.target_km;
        let tol = self.s.mission.target_tolerance_km;
        for t in 1..=h {
            let (rx, ry) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
            let reachable = rx.lo <= target[0] + tol
                && rx.hi >= target[0] - tol
                && ry.lo <= target[1] + tol
                && ry.hi >= target[1] - tol;
            if self.opts.prune && !reachable {
                continue;
            }
            let lambda = self.milp.binary(format!("arrive[t={t}]"));
            self.milp.add_cost(lambda, mu_time * dt * t as f64);
            self.layout.arrival[t] = Some(lambda);
            self.near(&format!("arrival[t={t}]"), t, target, tol, lambda);
        }
        let all: Vec<(Var, f64)> = self
            .layout
            .arrival
            .iter()
            .flatten()
            .map(|&v| (v, 1.0))
            .collect();
        self.milp.row("arrive_once".into(), 1.0, all, 1.0);
    }

    /// |r_t − p|∞ ≤ tol + M(1 − b), with M per row from the reachable set.
    fn near(&mut self, name: &str, t: usize, p: [f64; 2], tol: f64, b: Var) {
        for (axis, label) in [(0, "x"), (1, "y")] {
            let reach = self.reach_pos(axis, t);
            let r = self.pos(axis, t);
            // x_t − p ≤ tol + M_hi(1 − b)  ⇔  x_t + M_hi·b ≤ p + tol + M_hi
            let m_hi = (reach.hi - p[axis] - tol).max(0.0);
            if m_hi > 0.0 {
                self.milp.row(
                    format!("{name}[axis={label}][side=hi]"),
                    NEG,
                    vec![(r, 1.0), (b, m_hi)],
                    p[axis] + tol + m_hi,
                );
            }
            // x_t − p ≥ −tol − M_lo(1 − b)  ⇔  x_t − M_lo·b ≥ p − tol − M_lo
            let m_lo = (p[axis] - tol - reach.lo).max(0.0);
            if m_lo > 0.0 {
                self.milp.row(
                    format!("{name}[axis={label}][side=lo]"),
                    p[axis] - tol - m_lo,
                    vec![(r, 1.0), (b, -m_lo)],
                    POS,
                );
            }
        }
    }

    fn region(&mut self) {
        for t in 1..=self.horizon {
            for (axis, label, range) in [(0, "x", self.s.region.x_km), (1, "y", self.s.region.y_km)]
            {
                let reach = self.reach_pos(axis, t);
                let r = self.pos(axis, t);
                let m_hi = reach.hi - range[1];
                if m_hi > 0.0 {
                    let mut terms = vec![(r, 1.0)];
                    terms.extend(self.arrived_before(t, -m_hi));
                    self.milp.row(
                        format!("region[t={t}][axis={label}][side=hi]"),
                        NEG,
                        terms,
                        range[1],
                    );
                }
                let m_lo = range[0] - reach.lo;
                if m_lo > 0.0 {
                    let mut terms = vec![(r, 1.0)];
                    terms.extend(self.arrived_before(t, m_lo));
                    self.milp.row(
                        format!("region[t={t}][axis={label}][side=lo]"),
                        range[0],
                        terms,
                        POS,
                    );
                }
            }
        }
    }

    /// Which sides of an obstacle the pre-arrival boxes at the given steps can take, and
    /// whether one side holds for every point of them.
    fn side_options(&self, o: &Obstacle, steps: &[usize]) -> ([bool; 4], bool) {
        let mut possible = [true; 4];
        let mut certain = [true; 4];
        for &t in steps {
            let (bx, by) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
            let sides = [
                (bx.lo <= o.x_km[0], bx.hi <= o.x_km[0]),
                (bx.hi >= o.x_km[1], bx.lo >= o.x_km[1]),
                (by.lo <= o.y_km[0], by.hi <= o.y_km[0]),
                (by.hi >= o.y_km[1], by.lo >= o.y_km[1]),
            ];
            for (j, (p, c)) in sides.into_iter().enumerate() {
                possible[j] &= p;
                certain[j] &= c;
            }
        }
        (possible, certain.iter().any(|&c| c))
    }

    fn obstacles(&mut self) -> Result<(), ProvenInfeasible> {
        let interstep = self.s.model.interstep_avoidance;
        let obstacles = self.s.obstacles.clone();
        for (k, o) in obstacles.iter().enumerate() {
            for t in 1..=self.horizon {
                let steps: Vec<usize> = if interstep { vec![t - 1, t] } else { vec![t] };
                let mut candidates = [true; 4];
                if self.opts.prune {
                    let (possible, certain) = self.side_options(o, &steps);
                    if certain {
                        continue;
                    }
                    if !possible.iter().any(|&p| p) {
                        if self.fixed() {
                            return Err(ProvenInfeasible(format!(
                                "at step {t} every reachable position is inside obstacles[{k}]"
                            )));
                        }
                        // Only arrival before t could void it: keep the full disjunction.
                    } else {
                        candidates = possible;
                    }
                }
                let count = candidates.iter().filter(|&&c| c).count();
                // One candidate side is a hard row (δ ≡ 0); non-candidates are δ ≡ 1 (no row).
                let deltas: Vec<Option<Var>> = (0..4)
                    .map(|j| {
                        (candidates[j] && count > 1).then(|| {
                            self.milp
                                .binary(format!("side[obstacle={k}][t={t}][side={}]", SIDES[j]))
                        })
                    })
                    .collect();
                for &at in &steps {
                    let name = if at == t {
                        format!("avoid[obstacle={k}][t={t}]")
                    } else {
                        format!("avoid_prev[obstacle={k}][t={t}]")
                    };
                    self.avoid_sides(&name, o, at, t, &candidates, &deltas);
                }
                if count > 1 {
                    let mut terms: Vec<(Var, f64)> =
                        deltas.iter().flatten().map(|&d| (d, 1.0)).collect();
                    terms.extend(self.arrived_before(t, -1.0));
                    self.milp.row(
                        format!("avoid_one_side[obstacle={k}][t={t}]"),
                        NEG,
                        terms,
                        count as f64 - 1.0,
                    );
                }
            }
        }
        Ok(())
    }

    /// The side rows of one obstacle for the position at step `at`, relaxed by their binaries
    /// and voided by A_`until` (the step whose arrival status governs them).
    fn avoid_sides(
        &mut self,
        name: &str,
        o: &Obstacle,
        at: usize,
        until: usize,
        candidates: &[bool; 4],
        deltas: &[Option<Var>],
    ) {
        for (j, side) in SIDES.iter().enumerate() {
            if !candidates[j] {
                continue;
            }
            let axis = j / 2;
            let below_min = j % 2 == 0; // left/below: r ≤ min; right/above: r ≥ max
            let range = if axis == 0 { o.x_km } else { o.y_km };
            let pre = self.pre_arrival(axis, at);
            let reach = self.reach_pos(axis, at);
            let r = self.pos(axis, at);
            let mut terms = vec![(r, 1.0)];
            if below_min {
                // r ≤ min + M_δ·δ + M_A·A: before arrival r ≤ pre.hi, after it r ≤ reach.hi.
                let m_delta = (pre.hi - range[0]).max(0.0);
                let m_after = (reach.hi - range[0] - m_delta).max(0.0);
                if let Some(d) = deltas[j] {
                    terms.push((d, -m_delta));
                }
                terms.extend(self.arrived_before(until, -m_after));
                self.milp
                    .row(format!("{name}[side={side}]"), NEG, terms, range[0]);
            } else {
                let m_delta = (range[1] - pre.lo).max(0.0);
                let m_after = (range[1] - reach.lo - m_delta).max(0.0);
                if let Some(d) = deltas[j] {
                    terms.push((d, m_delta));
                }
                terms.extend(self.arrived_before(until, m_after));
                self.milp
                    .row(format!("{name}[side={side}]"), range[1], terms, POS);
            }
        }
    }

    fn waypoints(&mut self) -> Result<(), ProvenInfeasible> {
        let h = self.horizon;
        let waypoints = self.s.mission.waypoints.clone();
        let mut step_terms: Vec<Vec<(Var, f64)>> = Vec::new();
        for (w, wp) in waypoints.iter().enumerate() {
            let mut once = Vec::new();
            let mut steps = Vec::new();
            for t in 1..=h {
                if self.opts.prune {
                    let (bx, by) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
                    let tol = wp.tolerance_km;
                    let p = wp.position_km;
                    if bx.lo > p[0] + tol
                        || bx.hi < p[0] - tol
                        || by.lo > p[1] + tol
                        || by.hi < p[1] - tol
                    {
                        continue;
                    }
                }
                let omega = self.milp.binary(format!("visit[waypoint={w}][t={t}]"));
                self.near(
                    &format!("waypoint[waypoint={w}][t={t}]"),
                    t,
                    wp.position_km,
                    wp.tolerance_km,
                    omega,
                );
                once.push((omega, 1.0));
                steps.push((omega, t as f64));
            }
            if once.is_empty() {
                return Err(ProvenInfeasible(format!(
                    "mission.waypoints[{w}] cannot be reached at any step up to {h}"
                )));
            }
            self.milp
                .row(format!("visit_once[waypoint={w}]"), 1.0, once, 1.0);
            step_terms.push(steps);
        }
        for w in 1..step_terms.len() {
            let mut terms = step_terms[w - 1].clone();
            terms.extend(step_terms[w].iter().map(|&(v, c)| (v, -c)));
            self.milp
                .row(format!("visit_order[waypoint={}]", w - 1), NEG, terms, 0.0);
        }
        if let Some(last) = step_terms.last() {
            let mut terms = last.clone();
            let mut rhs = 0.0;
            if self.fixed() {
                rhs = h as f64;
            } else {
                terms.extend(
                    (1..=h).filter_map(|t| self.layout.arrival[t].map(|v| (v, -(t as f64)))),
                );
            }
            self.milp
                .row("visit_before_arrival".into(), NEG, terms, rhs);
        }
        Ok(())
    }

    fn risk(&mut self, table: &RiskTable) {
        let h = self.horizon;
        let dt = self.dt();
        let v_bar = self.s.vehicle.v_component_bound_kms();
        let (box_x, box_y) = table.bounds_km();
        let mu_risk = self.s.objective.mu_risk;
        let mut layout = RiskLayout {
            cell: vec![Vec::new(); h + 1],
            fixed_cell: vec![None; h + 1],
            exposure: vec![None; h + 1],
            exposure_unit: 1.0,
        };
        for t in 1..=h {
            let (bx, by) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
            // Candidate cells: all, or (pruned) those the pre-arrival box meets.
            let candidates: Vec<usize> = (0..table.cells.len())
                .filter(|&i| {
                    if !self.opts.prune {
                        return true;
                    }
                    let c = &table.cells[i];
                    !bx.is_empty()
                        && !by.is_empty()
                        && c.x_km[0] <= bx.hi
                        && c.x_km[1] >= bx.lo
                        && c.y_km[0] <= by.hi
                        && c.y_km[1] >= by.lo
                })
                .collect();
            let with_velocity = !self.opts.drop_zero_velocity_terms
                || candidates
                    .iter()
                    .any(|&i| table.cells[i].plane.c != 0.0 || table.cells[i].plane.d != 0.0);
            // Copies live in the cell cut by the pre-arrival box (the box only when pruning).
            let cell_box = |i: usize| {
                let c = &table.cells[i];
                let (mut x, mut y) = (
                    Interval {
                        lo: c.x_km[0],
                        hi: c.x_km[1],
                    },
                    Interval {
                        lo: c.y_km[0],
                        hi: c.y_km[1],
                    },
                );
                if self.opts.prune {
                    x = x.meet(bx);
                    y = y.meet(by);
                }
                (x, y)
            };
            let d_max = candidates
                .iter()
                .map(|&i| {
                    let (x, y) = cell_box(i);
                    table.cells[i]
                        .plane
                        .max_over([x.lo, x.hi], [y.lo, y.hi], v_bar)
                })
                .fold(0.0, f64::max);
            let m_exposure = dt * d_max;
            let e = self
                .milp
                .continuous(format!("exposure[t={t}]"), 0.0, m_exposure);
            self.milp.add_cost(e, mu_risk);
            layout.exposure[t] = Some(e);
            let mut exposure = vec![(e, 1.0)];
            let mut exposure_rhs = 0.0;
            let single = candidates.len() == 1;
            if single && self.fixed() {
                // One cell and no arrival to relax: the plane applies to r_t, v_t directly.
                let i = candidates[0];
                let p = table.cells[i].plane;
                exposure.extend([
                    (self.layout.x[t], -dt * p.a),
                    (self.layout.y[t], -dt * p.b),
                    // Δt·c·vx = c·(vx·Δt): the column holds km per step.
                    (self.layout.vx[t], -p.c),
                    (self.layout.vy[t], -p.d),
                ]);
                exposure_rhs = dt * p.e;
                layout.fixed_cell[t] = Some(i);
            } else {
                let mut once = Vec::new();
                let mut tie = [vec![(self.layout.x[t], 1.0)], vec![(self.layout.y[t], 1.0)]];
                let mut tie_v = [
                    vec![(self.layout.vx[t], 1.0)],
                    vec![(self.layout.vy[t], 1.0)],
                ];
                for &i in &candidates {
                    let (cx, cy) = cell_box(i);
                    // With one candidate δ ≡ 1: the copies are plain columns in the cell.
                    let delta =
                        (!single).then(|| self.milp.binary(format!("cell[t={t}][cell={i}]")));
                    if let Some(d) = delta {
                        once.push((d, 1.0));
                    }
                    let copy = |m: &mut Milp, what: &str, r: Interval| match delta {
                        Some(d) => {
                            let v = m.continuous(
                                format!("{what}[t={t}][cell={i}]"),
                                r.lo.min(0.0),
                                r.hi.max(0.0),
                            );
                            m.row(
                                format!("{what}_lo[t={t}][cell={i}]"),
                                0.0,
                                vec![(v, 1.0), (d, -r.lo)],
                                POS,
                            );
                            m.row(
                                format!("{what}_hi[t={t}][cell={i}]"),
                                NEG,
                                vec![(v, 1.0), (d, -r.hi)],
                                0.0,
                            );
                            v
                        }
                        None => m.continuous(format!("{what}[t={t}][cell={i}]"), r.lo, r.hi),
                    };
                    let p = table.cells[i].plane;
                    let xc = copy(&mut self.milp, "cell_x", cx);
                    let yc = copy(&mut self.milp, "cell_y", cy);
                    tie[0].push((xc, -1.0));
                    tie[1].push((yc, -1.0));
                    exposure.extend([(xc, -dt * p.a), (yc, -dt * p.b)]);
                    if with_velocity {
                        let [vbx, vby] = self.s.vehicle.velocity_box_kms();
                        let step = |b: [f64; 2]| Interval {
                            lo: b[0] * dt,
                            hi: b[1] * dt,
                        };
                        let vxc = copy(&mut self.milp, "cell_vx", step(vbx));
                        let vyc = copy(&mut self.milp, "cell_vy", step(vby));
                        tie_v[0].push((vxc, -1.0));
                        tie_v[1].push((vyc, -1.0));
                        exposure.extend([(vxc, -p.c), (vyc, -p.d)]);
                    }
                    match delta {
                        Some(d) => {
                            exposure.push((d, -dt * p.e));
                            layout.cell[t].push((i, d));
                        }
                        None => {
                            exposure_rhs += dt * p.e;
                            layout.fixed_cell[t] = Some(i);
                        }
                    }
                }
                if !single {
                    self.milp.row(format!("cell_once[t={t}]"), 1.0, once, 1.0);
                }
                for (axis, label, bxx) in [(0, "x", box_x), (1, "y", box_y)] {
                    let reach = self.reach_pos(axis, t);
                    // r_t − Σ copies ∈ [reach.lo − box.hi, reach.hi − box.lo] once arrived, 0 before.
                    let m_up = (reach.hi - bxx[0]).max(0.0);
                    let m_dn = (bxx[1] - reach.lo).max(0.0);
                    let mut up = tie[axis].clone();
                    up.extend(self.arrived_before(t, -m_up));
                    self.milp.row(
                        format!("cell_tie[t={t}][axis={label}][side=hi]"),
                        NEG,
                        up,
                        0.0,
                    );
                    let mut dn = tie[axis].clone();
                    dn.extend(self.arrived_before(t, m_dn));
                    self.milp.row(
                        format!("cell_tie[t={t}][axis={label}][side=lo]"),
                        0.0,
                        dn,
                        POS,
                    );
                }
                if with_velocity {
                    for (terms, label) in tie_v.into_iter().zip(["vx", "vy"]) {
                        self.milp
                            .row(format!("cell_tie[t={t}][axis={label}]"), 0.0, terms, 0.0);
                    }
                }
            }
            let cells_t = layout.cell[t].clone();
            let sectors_m = super::heading::add_sectors(
                self,
                table,
                t,
                e,
                &cells_t,
                layout.fixed_cell[t],
                &mut exposure,
            );
            // After arrival the plane may sit anywhere in its cell: M_e voids the row.
            let m_after = if single && self.fixed() {
                0.0
            } else {
                m_exposure + sectors_m
            };
            exposure.extend(self.arrived_before(t, m_after));
            self.milp
                .row(format!("exposure[t={t}]"), exposure_rhs, exposure, POS);
        }
        self.finish_risk(layout);
    }

    /// Rescales the exposure, then adds the optional budget Σ e_t ≤ B and stores the layout.
    ///
    /// Exposure values are D × seconds: their size follows the radars' σ and range, from
    /// 1e-12 to 1e6 and beyond, and HiGHS treats matrix entries below 1e-9 as zero. So every
    /// exposure column is taken in units of S, the largest exposure any step can have
    /// (e_t = S·e'_t), and every row holding one is divided by S: the rows' coefficients are
    /// then relative to the step's largest risk, whatever the scenario's scale. The cost
    /// becomes μ2·S and the budget B/S; the optimum is unchanged.
    pub(super) fn finish_risk(&mut self, mut layout: RiskLayout) {
        let columns: Vec<Var> = layout.exposure.iter().flatten().copied().collect();
        let scale = columns
            .iter()
            .map(|e| self.milp.columns[e.0].upper)
            .fold(0.0, f64::max);
        if scale > 0.0 && scale.is_finite() {
            let is_exposure: std::collections::HashSet<Var> = columns.iter().copied().collect();
            for row in &mut self.milp.rows {
                if row.terms.iter().any(|(v, _)| is_exposure.contains(v)) {
                    for (v, c) in &mut row.terms {
                        if !is_exposure.contains(v) {
                            *c /= scale;
                        }
                    }
                    row.lower /= scale;
                    row.upper /= scale;
                }
            }
            for e in &columns {
                let c = &mut self.milp.columns[e.0];
                c.lower /= scale;
                c.upper /= scale;
                c.cost *= scale;
            }
        }
        let unit = if scale > 0.0 && scale.is_finite() {
            scale
        } else {
            1.0
        };
        layout.exposure_unit = unit;
        if let Some(budget) = self.s.objective.exposure_budget {
            let terms = columns.iter().map(|&e| (e, 1.0)).collect();
            self.milp
                .row("exposure_budget".into(), NEG, terms, budget / unit);
        }
        self.layout.risk = Some(layout);
    }
}
