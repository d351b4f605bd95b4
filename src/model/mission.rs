//! The mission's rows: arrival (Eqn 5) with its binaries λ_t, the region, the obstacles
//! (Eqns 3–4, with inter-step avoidance where set) and the ordered waypoints, each relaxed
//! after arrival by M·A_t with M from the reachable boxes.

use super::builder::{Builder, ProvenInfeasible};
use super::milp::Var;
use crate::scenario::Obstacle;

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Which obstacle side a binary relaxes (docs/model.md's δ₁..δ₄).
const SIDES: [&str; 4] = ["left", "right", "below", "above"];

impl Builder<'_> {
    pub(super) fn arrival(&mut self) {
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
    pub(super) fn near(&mut self, name: &str, t: usize, p: [f64; 2], tol: f64, b: Var) {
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

    pub(super) fn region(&mut self) {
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

    /// A region polygon's sides at every step: n_e·r_t ≤ c_e + M_e·A_t, M_e the most n_e·r
    /// exceeds c_e over the reachable box (no row where it cannot). The region is convex, so
    /// the segment between two steps inside it is inside too. (A non-convex region has no
    /// sides here: its outside is avoided piece by piece, `polygons.rs`.)
    pub(super) fn region_polygon(&mut self) {
        let sides = self.s.region.polygon_sides();
        for t in 1..=self.horizon {
            let (rx, ry) = (self.reach_pos(0, t), self.reach_pos(1, t));
            for (e, h) in sides.iter().enumerate() {
                let most = (h.normal[0] * rx.lo).max(h.normal[0] * rx.hi)
                    + (h.normal[1] * ry.lo).max(h.normal[1] * ry.hi);
                let m = most - h.offset_km;
                if m <= 0.0 {
                    continue;
                }
                let mut terms: Vec<(Var, f64)> = (0..2)
                    .filter(|&a| h.normal[a] != 0.0)
                    .map(|a| (self.pos(a, t), h.normal[a]))
                    .collect();
                terms.extend(self.arrived_before(t, -m));
                self.milp.row(
                    format!("region_polygon[t={t}][side={e}]"),
                    NEG,
                    terms,
                    h.offset_km,
                );
            }
        }
    }

    /// Which sides of an obstacle the pre-arrival boxes at the given steps can take, and
    /// whether one side holds for every point of them.
    pub(super) fn side_options(&self, o: &Obstacle, steps: &[usize]) -> ([bool; 4], bool) {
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

    pub(super) fn obstacles(&mut self) -> Result<(), ProvenInfeasible> {
        let interstep = self.s.model.interstep_avoidance;
        // Each grown by `model.obstacle_margin_m` (unchanged without one).
        let obstacles = self.s.avoided_obstacles();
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
    pub(super) fn avoid_sides(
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

    pub(super) fn waypoints(&mut self) -> Result<(), ProvenInfeasible> {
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
                self.visits.push((w, t, omega));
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
}
