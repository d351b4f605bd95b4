//! The canonical MILP of MODEL.md, row by row.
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
//! Every M is the smallest value that voids its row over the reachable set ([`Reach`]), so
//! the LP relaxation is as tight as this formulation allows.

use super::bounds::{Interval, Reach};
use super::milp::{Milp, Var};
use super::{Built, Layout, RiskLayout};
use crate::risk::RiskTable;
use crate::scenario::Scenario;

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Which obstacle side a binary relaxes (MODEL.md's δ₁..δ₄).
const SIDES: [&str; 4] = ["left", "right", "below", "above"];

struct Builder<'a> {
    s: &'a Scenario,
    reach: Reach,
    milp: Milp,
    layout: Layout,
}

/// Builds the canonical MILP for a validated scenario and its fitted risk table.
pub fn build(s: &Scenario, table: &RiskTable) -> Built {
    let reach = Reach::of(s);
    let mut b = Builder {
        s,
        reach,
        milp: Milp::default(),
        layout: Layout::default(),
    };
    b.states_and_dynamics();
    b.limits();
    b.arrival();
    b.region();
    b.obstacles();
    b.waypoints();
    b.risk(table);
    Built {
        milp: b.milp,
        layout: b.layout,
    }
}

impl Builder<'_> {
    fn horizon(&self) -> usize {
        self.s.time.horizon_steps as usize
    }

    fn dt(&self) -> f64 {
        self.s.time.dt_s
    }

    /// Terms of M·A_t = M·Σ_{s<t} λ_s.
    fn arrived_before(&self, t: usize, m: f64) -> Vec<(Var, f64)> {
        (1..t)
            .filter_map(|s| self.layout.arrival[s].map(|v| (v, m)))
            .collect()
    }

    /// Position bounds while the mission still binds: the reachable set cut by the region.
    fn pre_arrival(&self, axis: usize, t: usize) -> Interval {
        let (reach, region) = if axis == 0 {
            (self.reach.x[t], self.s.region.x_km)
        } else {
            (self.reach.y[t], self.s.region.y_km)
        };
        Interval {
            lo: reach.lo.max(region[0]),
            hi: reach.hi.min(region[1]),
        }
    }

    fn pos(&self, axis: usize, t: usize) -> Var {
        if axis == 0 {
            self.layout.x[t]
        } else {
            self.layout.y[t]
        }
    }

    fn reach_pos(&self, axis: usize, t: usize) -> Interval {
        if axis == 0 {
            self.reach.x[t]
        } else {
            self.reach.y[t]
        }
    }

    fn states_and_dynamics(&mut self) {
        let (h, dt) = (self.horizon(), self.dt());
        let u_bar = self.s.vehicle.u_component_bound_kms2();
        for t in 0..=h {
            let (rx, ry, rvx, rvy) = (
                self.reach.x[t],
                self.reach.y[t],
                self.reach.vx[t],
                self.reach.vy[t],
            );
            let x = self.milp.continuous(format!("x[t={t}]"), rx.lo, rx.hi);
            let y = self.milp.continuous(format!("y[t={t}]"), ry.lo, ry.hi);
            let vx = self.milp.continuous(format!("vx[t={t}]"), rvx.lo, rvx.hi);
            let vy = self.milp.continuous(format!("vy[t={t}]"), rvy.lo, rvy.hi);
            self.layout.x.push(x);
            self.layout.y.push(y);
            self.layout.vx.push(vx);
            self.layout.vy.push(vy);
        }
        for t in 0..h {
            let ux = self.milp.continuous(format!("ux[t={t}]"), -u_bar, u_bar);
            let uy = self.milp.continuous(format!("uy[t={t}]"), -u_bar, u_bar);
            self.layout.ux.push(ux);
            self.layout.uy.push(uy);
        }
        let l = self.layout.clone();
        for t in 0..h {
            for (axis, r, v, u) in [("x", &l.x, &l.vx, &l.ux), ("y", &l.y, &l.vy, &l.uy)] {
                self.milp.row(
                    format!("dynamics_v[t={t}][axis={axis}]"),
                    0.0,
                    vec![(v[t + 1], 1.0), (v[t], -1.0), (u[t], -dt)],
                    0.0,
                );
                self.milp.row(
                    format!("dynamics_r[t={t}][axis={axis}]"),
                    0.0,
                    vec![
                        (r[t + 1], 1.0),
                        (r[t], -1.0),
                        (v[t], -dt),
                        (u[t], -0.5 * dt * dt),
                    ],
                    0.0,
                );
            }
        }
    }

    fn limits(&mut self) {
        let h = self.horizon();
        let (v_max, u_max) = (self.s.vehicle.v_max_kms(), self.s.vehicle.u_max_kms2());
        let dirs = self.s.vehicle.polygon_directions();
        for t in 1..=h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![(self.layout.vx[t], *c), (self.layout.vy[t], *sn)];
                self.milp
                    .row(format!("speed[t={t}][n={}]", n + 1), NEG, terms, v_max);
            }
        }
        for t in 0..h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![(self.layout.ux[t], *c), (self.layout.uy[t], *sn)];
                self.milp
                    .row(format!("accel[t={t}][n={}]", n + 1), NEG, terms, u_max);
            }
        }
    }

    fn arrival(&mut self) {
        let h = self.horizon();
        let dt = self.dt();
        let mu_time = self.s.objective.mu_time;
        self.layout.arrival = vec![None; h + 1];
        for t in 1..=h {
            let lambda = self.milp.binary(format!("arrive[t={t}]"));
            self.milp.add_cost(lambda, mu_time * dt * t as f64);
            self.layout.arrival[t] = Some(lambda);
        }
        let all: Vec<(Var, f64)> = self
            .layout
            .arrival
            .iter()
            .flatten()
            .map(|&v| (v, 1.0))
            .collect();
        self.milp.row("arrive_once".into(), 1.0, all, 1.0);
        let target = self.s.mission.target_km;
        let tol = self.s.mission.target_tolerance_km;
        for t in 1..=h {
            let lambda = self.layout.arrival[t].expect("every step has an arrival binary");
            self.near(&format!("arrival[t={t}]"), t, target, tol, lambda);
        }
    }

    /// |r_t − p|∞ ≤ tol + M(1 − b), with M per row from the reachable set.
    fn near(&mut self, name: &str, t: usize, p: [f64; 2], tol: f64, b: Var) {
        for (axis, label) in [(0, "x"), (1, "y")] {
            let reach = self.reach_pos(axis, t);
            let r = self.pos(axis, t);
            // x_t − p ≤ tol + M_hi(1 − b)  ⇔  x_t + M_hi·b ≤ p + tol + M_hi
            let m_hi = (reach.hi - p[axis] - tol).max(0.0);
            self.milp.row(
                format!("{name}[axis={label}][side=hi]"),
                NEG,
                vec![(r, 1.0), (b, m_hi)],
                p[axis] + tol + m_hi,
            );
            // x_t − p ≥ −tol − M_lo(1 − b)  ⇔  x_t − M_lo·b ≥ p − tol − M_lo
            let m_lo = (p[axis] - tol - reach.lo).max(0.0);
            self.milp.row(
                format!("{name}[axis={label}][side=lo]"),
                p[axis] - tol - m_lo,
                vec![(r, 1.0), (b, -m_lo)],
                POS,
            );
        }
    }

    fn region(&mut self) {
        let h = self.horizon();
        for t in 1..=h {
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

    fn obstacles(&mut self) {
        let h = self.horizon();
        let interstep = self.s.model.interstep_avoidance;
        for (k, o) in self.s.obstacles.iter().enumerate() {
            for t in 1..=h {
                let deltas: Vec<Var> = SIDES
                    .iter()
                    .map(|side| {
                        self.milp
                            .binary(format!("side[obstacle={k}][t={t}][side={side}]"))
                    })
                    .collect();
                self.avoid_sides(&format!("avoid[obstacle={k}][t={t}]"), o, t, t, &deltas);
                if interstep {
                    self.avoid_sides(
                        &format!("avoid_prev[obstacle={k}][t={t}]"),
                        o,
                        t - 1,
                        t,
                        &deltas,
                    );
                }
                let mut terms: Vec<(Var, f64)> = deltas.iter().map(|&d| (d, 1.0)).collect();
                terms.extend(self.arrived_before(t, -1.0));
                self.milp.row(
                    format!("avoid_one_side[obstacle={k}][t={t}]"),
                    NEG,
                    terms,
                    3.0,
                );
            }
        }
    }

    /// The four side rows of one obstacle for the position at step `at`, relaxed by `deltas`
    /// and voided by A_`until` (the step whose arrival status governs them).
    fn avoid_sides(
        &mut self,
        name: &str,
        o: &crate::scenario::Obstacle,
        at: usize,
        until: usize,
        deltas: &[Var],
    ) {
        for (j, side) in SIDES.iter().enumerate() {
            let axis = j / 2;
            let upper_side = j % 2 == 0; // left/below: r ≤ min; right/above: r ≥ max
            let range = if axis == 0 { o.x_km } else { o.y_km };
            let pre = self.pre_arrival(axis, at);
            let reach = self.reach_pos(axis, at);
            let r = self.pos(axis, at);
            if upper_side {
                // r ≤ min + M_δ·δ + M_A·A: before arrival r ≤ pre.hi, after it r ≤ reach.hi.
                let m_delta = (pre.hi - range[0]).max(0.0);
                let m_after = (reach.hi - range[0] - m_delta).max(0.0);
                let mut terms = vec![(r, 1.0), (deltas[j], -m_delta)];
                terms.extend(self.arrived_before(until, -m_after));
                self.milp
                    .row(format!("{name}[side={side}]"), NEG, terms, range[0]);
            } else {
                let m_delta = (range[1] - pre.lo).max(0.0);
                let m_after = (range[1] - reach.lo - m_delta).max(0.0);
                let mut terms = vec![(r, 1.0), (deltas[j], m_delta)];
                terms.extend(self.arrived_before(until, m_after));
                self.milp
                    .row(format!("{name}[side={side}]"), range[1], terms, POS);
            }
        }
    }

    fn waypoints(&mut self) {
        let h = self.horizon();
        let waypoints = self.s.mission.waypoints.clone();
        let mut step_terms: Vec<Vec<(Var, f64)>> = Vec::new();
        for (w, wp) in waypoints.iter().enumerate() {
            let mut once = Vec::new();
            let mut steps = Vec::new();
            for t in 1..=h {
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
            terms.extend((1..=h).filter_map(|t| self.layout.arrival[t].map(|v| (v, -(t as f64)))));
            self.milp
                .row("visit_before_arrival".into(), NEG, terms, 0.0);
        }
    }

    fn risk(&mut self, table: &RiskTable) {
        let h = self.horizon();
        let dt = self.dt();
        let v_bar = self.s.vehicle.v_component_bound_kms();
        let (box_x, box_y) = table.bounds_km();
        let d_max = table
            .cells
            .iter()
            .map(|c| c.plane.max_over(c.x_km, c.y_km, v_bar))
            .fold(0.0, f64::max);
        let m_exposure = dt * d_max;
        let mu_risk = self.s.objective.mu_risk;
        let mut layout = RiskLayout {
            cell: vec![Vec::new(); h + 1],
            exposure: vec![None; h + 1],
        };
        for t in 1..=h {
            let mut once = Vec::new();
            let mut tie = [vec![(self.layout.x[t], 1.0)], vec![(self.layout.y[t], 1.0)]];
            let mut tie_v = [
                vec![(self.layout.vx[t], 1.0)],
                vec![(self.layout.vy[t], 1.0)],
            ];
            let e = self
                .milp
                .continuous(format!("exposure[t={t}]"), 0.0, m_exposure);
            self.milp.add_cost(e, mu_risk);
            let mut exposure = vec![(e, 1.0)];
            for (i, cell) in table.cells.iter().enumerate() {
                let delta = self.milp.binary(format!("cell[t={t}][cell={i}]"));
                once.push((delta, 1.0));
                let copy = |m: &mut Milp, what: &str, lo: f64, hi: f64| {
                    let v =
                        m.continuous(format!("{what}[t={t}][cell={i}]"), lo.min(0.0), hi.max(0.0));
                    m.row(
                        format!("{what}_lo[t={t}][cell={i}]"),
                        0.0,
                        vec![(v, 1.0), (delta, -lo)],
                        POS,
                    );
                    m.row(
                        format!("{what}_hi[t={t}][cell={i}]"),
                        NEG,
                        vec![(v, 1.0), (delta, -hi)],
                        0.0,
                    );
                    v
                };
                let xc = copy(&mut self.milp, "cell_x", cell.x_km[0], cell.x_km[1]);
                let yc = copy(&mut self.milp, "cell_y", cell.y_km[0], cell.y_km[1]);
                let vxc = copy(&mut self.milp, "cell_vx", -v_bar, v_bar);
                let vyc = copy(&mut self.milp, "cell_vy", -v_bar, v_bar);
                tie[0].push((xc, -1.0));
                tie[1].push((yc, -1.0));
                tie_v[0].push((vxc, -1.0));
                tie_v[1].push((vyc, -1.0));
                let p = cell.plane;
                exposure.extend([
                    (xc, -dt * p.a),
                    (yc, -dt * p.b),
                    (vxc, -dt * p.c),
                    (vyc, -dt * p.d),
                    (delta, -dt * p.e),
                ]);
                layout.cell[t].push(delta);
            }
            self.milp.row(format!("cell_once[t={t}]"), 1.0, once, 1.0);
            for (axis, label, bx) in [(0, "x", box_x), (1, "y", box_y)] {
                let reach = self.reach_pos(axis, t);
                // r_t − Σ copies ∈ [reach.lo − box.hi, reach.hi − box.lo] once arrived, 0 before.
                let m_up = (reach.hi - bx[0]).max(0.0);
                let m_dn = (bx[1] - reach.lo).max(0.0);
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
            for (terms, label) in tie_v.into_iter().zip(["vx", "vy"]) {
                self.milp
                    .row(format!("cell_tie[t={t}][axis={label}]"), 0.0, terms, 0.0);
            }
            exposure.extend(self.arrived_before(t, m_exposure));
            self.milp
                .row(format!("exposure[t={t}]"), 0.0, exposure, POS);
            layout.exposure[t] = Some(e);
        }
        if let Some(budget) = self.s.objective.exposure_budget {
            let terms = layout
                .exposure
                .iter()
                .flatten()
                .map(|&e| (e, 1.0))
                .collect();
            self.milp.row("exposure_budget".into(), NEG, terms, budget);
        }
        self.layout.risk = Some(layout);
    }
}
