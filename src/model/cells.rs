//! The risk cells in the disaggregated encoding (Eqn 11, disaggregated): per step t ≥ 1,
//! Σ_i δ_{i,t} = 1, lo_i·δ_{i,t} ≤ x_{i,t} ≤ hi_i·δ_{i,t}, |x_t − Σ_i x_{i,t}| ≤ M·A_t (likewise
//! y; the velocity ties need no relaxation since |v_t| ≤ v̄ always holds), and the exposure
//! e_t ≥ Δt·Σ_i (a_i x_{i,t} + b_i y_{i,t} + c_i vx_{i,t} + d_i vy_{i,t} + e_i δ_{i,t}) − M_e·A_t,
//! e_t ≥ 0, with the heading sectors' offsets ([`super::heading`]) where the table has them.
//! The extra lower planes and heading cuts add one row each, e_t ≥ Δt·Σ_i plane_{k,i}(copies);
//! the radial bound (`risk::radial`) its own wedge choice and e_t ≥ Δt·Σ_k ε_k
//! ([`Builder::radial_rows`]).
//! Where the table has the exact risk (a certificate's round), the arrival step of a
//! fixed-arrival model also meets e_T ≥ Δt·p(r_T, v_T) for each of
//! [`RiskTable::arrival_planes`], and a step that may visit waypoint w meets
//! e_t ≥ Δt·p(r_t, v_t) − M(1 − ω_{w,t}) for each of [`RiskTable::waypoint_planes`].
//! When zero velocity terms are dropped, only the cells with velocity terms get velocity
//! copies; the others share one copy of the rest, within the velocity box times their
//! binaries' sum.
//! The paper's own encoding of the same cells is [`super::paper`].

use super::builder::Builder;
use super::milp::{Milp, Var};
use super::{RiskLayout, heading};
use crate::analysis::reach::Interval;
use crate::risk::fit::Plane;
use crate::risk::{RiskTable, radial};

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

impl Builder<'_> {
    pub(super) fn cells(&mut self, table: &RiskTable) {
        let h = self.horizon;
        let dt = self.dt();
        let v_bar = self.s.vehicle.v_component_bound_kms();
        let (box_x, box_y) = table.bounds_km();
        let mu_risk = self.s.objective.mu_risk;
        let mut layout = RiskLayout {
            cell: vec![Vec::new(); h + 1],
            fixed_cell: vec![None; h + 1],
            exposure: vec![None; h + 1],
            guaranteed: vec![None; h + 1],
            exposure_unit: 1.0,
        };
        // The largest exposure of each step's candidate cells: the unit of the exposure
        // columns is their median (`Builder::finish_risk`).
        let mut cell_exposures = Vec::new();
        // The cap's planes where they differ from the objective's (RiskTable::guaranteed).
        let cap_planes = table.guaranteed.as_deref();
        for t in 1..=h {
            let candidates = self.candidate_cells(table, t);
            // Which candidates' copies carry the velocity: all, unless zero velocity terms
            // are dropped; then those with velocity terms (heading cuts), the others sharing one
            // copy of the rest of the velocity.
            let all_velocity = !self.opts.drop_zero_velocity_terms;
            let wants_velocity = |i: usize| all_velocity || table.has_velocity_terms(i);
            let with_velocity = candidates.iter().any(|&i| wants_velocity(i));
            // Copies live in the cell cut by the pre-arrival box (the box only when pruning).
            let pruned = self.pruning_box(t);
            let cell_box = |i: usize| cell_box(table, i, pruned);
            let d_max = candidates
                .iter()
                .map(|&i| {
                    let (x, y) = cell_box(i);
                    let d = table.max_over(i, [x.lo, x.hi], [y.lo, y.hi], v_bar);
                    cell_exposures.push(dt * d);
                    d
                })
                .fold(0.0, f64::max);
            // At a fixed arrival the position lies in the target box: where the table has the
            // exact risk (a certificate's round), planes proven below it on that box bound the
            // step far more closely than the cells' planes (`RiskTable::arrival_planes`). The
            // MILP stays a relaxation of the exact-risk problem.
            let at_arrival = self.fixed() && !self.opts.free_end && t == h;
            let arrival_planes: &[Plane] = if at_arrival {
                &table.arrival_planes
            } else {
                &[]
            };

            // Likewise a waypoint's planes at a step that may visit it, relaxed by M(1 − ω).
            let visits: Vec<(usize, Var)> = self
                .visits
                .iter()
                .filter(|&&(w, at, _)| {
                    at == t && table.waypoint_planes.get(w).is_some_and(|p| !p.is_empty())
                })
                .map(|&(w, _, omega)| (w, omega))
                .collect();
            let box_of =
                |p: [f64; 2], tol: f64| ([p[0] - tol, p[0] + tol], [p[1] - tol, p[1] + tol]);
            let mission = &self.s.mission;
            let (tx, ty) = box_of(mission.target_km, mission.target_tolerance_km);
            let m_exposure = arrival_planes
                .iter()
                .map(|p| dt * p.max_over(tx, ty, v_bar))
                .chain(visits.iter().flat_map(|&(w, _)| {
                    let (bx, by) = box_of(
                        mission.waypoints[w].position_km,
                        mission.waypoints[w].tolerance_km,
                    );
                    table.waypoint_planes[w]
                        .iter()
                        .map(move |p| dt * p.max_over(bx, by, v_bar))
                }))
                .fold(dt * d_max, f64::max);
            // Largest guaranteed exposure of the step over the candidate cells: its column's
            // bound and the M that voids its row after arrival (the copies stay in their cell).
            let m_cap = cap_planes.map_or(0.0, |planes| {
                dt * candidates
                    .iter()
                    .map(|&i| {
                        let (x, y) = cell_box(i);
                        planes[i].max_over([x.lo, x.hi], [y.lo, y.hi], v_bar)
                    })
                    .fold(0.0, f64::max)
            });
            let e = self
                .milp
                .continuous(format!("exposure[t={t}]"), 0.0, m_exposure);
            self.milp.add_cost(e, mu_risk);
            layout.exposure[t] = Some(e);
            let mut exposure = vec![(e, 1.0)];
            let mut exposure_rhs = 0.0;
            // The guaranteed exposure's row g_t ≥ Δt·(plane' of the chosen cell), built alongside.
            let mut cap_row: Vec<(Var, f64)> = Vec::new();
            let mut cap_rhs = 0.0;
            let single = candidates.len() == 1;
            // Where the copies of each candidate cell live, for the extra rows: (cell, x copy,
            // y copy, velocity copies where the copies have one, its binary); with one cell and
            // no arrival, r_t and v_t themselves.
            let mut copies: Vec<Copies> = Vec::new();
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
                copies.push(Copies {
                    cell: i,
                    x: self.layout.x[t],
                    y: self.layout.y[t],
                    v: Some((self.layout.vx[t], self.layout.vy[t])),
                    delta: None,
                });
                if let Some(g) = cap_planes.map(|planes| planes[i]) {
                    cap_row.extend([
                        (self.layout.x[t], -dt * g.a),
                        (self.layout.y[t], -dt * g.b),
                        (self.layout.vx[t], -g.c),
                        (self.layout.vy[t], -g.d),
                    ]);
                    cap_rhs = dt * g.e;
                }
                layout.fixed_cell[t] = Some(i);
            } else {
                let mut once = Vec::new();
                let mut tie = [vec![(self.layout.x[t], 1.0)], vec![(self.layout.y[t], 1.0)]];
                let mut tie_v = [
                    vec![(self.layout.vx[t], 1.0)],
                    vec![(self.layout.vy[t], 1.0)],
                ];
                let [vbx, vby] = self.s.vehicle.velocity_box_kms();
                let step = |b: [f64; 2]| Interval {
                    lo: b[0] * dt,
                    hi: b[1] * dt,
                };
                let v_step = [step(vbx), step(vby)];
                // The binaries of the cells whose copies have no velocity.
                let mut without_velocity: Vec<Var> = Vec::new();
                for &i in &candidates {
                    let (cx, cy) = cell_box(i);
                    // With one candidate δ ≡ 1: the copies are plain columns in the cell.
                    let delta =
                        (!single).then(|| self.milp.binary(format!("cell[t={t}][cell={i}]")));
                    if let Some(d) = delta {
                        once.push((d, 1.0));
                    }
                    let name = format!("[t={t}][cell={i}]");
                    let copy =
                        |m: &mut Milp, what: &str, r: Interval| cell_copy(m, what, &name, r, delta);
                    let p = table.cells[i].plane;
                    let xc = copy(&mut self.milp, "cell_x", cx);
                    let yc = copy(&mut self.milp, "cell_y", cy);
                    tie[0].push((xc, -1.0));
                    tie[1].push((yc, -1.0));
                    let mut copy_of = Copies {
                        cell: i,
                        x: xc,
                        y: yc,
                        v: None,
                        delta,
                    };
                    exposure.extend([(xc, -dt * p.a), (yc, -dt * p.b)]);
                    let g = cap_planes.map(|planes| planes[i]);
                    if let Some(g) = g {
                        // Conservative planes have no velocity terms (risk::conservative).
                        debug_assert!(g.c == 0.0 && g.d == 0.0);
                        cap_row.extend([(xc, -dt * g.a), (yc, -dt * g.b)]);
                    }
                    if wants_velocity(i) {
                        let vxc = copy(&mut self.milp, "cell_vx", v_step[0]);
                        let vyc = copy(&mut self.milp, "cell_vy", v_step[1]);
                        tie_v[0].push((vxc, -1.0));
                        tie_v[1].push((vyc, -1.0));
                        exposure.extend([(vxc, -p.c), (vyc, -p.d)]);
                        copy_of.v = Some((vxc, vyc));
                    } else if let Some(d) = delta {
                        without_velocity.push(d);
                    }
                    copies.push(copy_of);
                    match delta {
                        Some(d) => {
                            exposure.push((d, -dt * p.e));
                            if let Some(g) = g {
                                cap_row.push((d, -dt * g.e));
                            }
                            layout.cell[t].push((i, d));
                        }
                        None => {
                            exposure_rhs += dt * p.e;
                            if let Some(g) = g {
                                cap_rhs += dt * g.e;
                            }
                            layout.fixed_cell[t] = Some(i);
                        }
                    }
                }
                if !single {
                    self.milp.row(format!("cell_once[t={t}]"), 1.0, once, 1.0);
                }
                if with_velocity && !without_velocity.is_empty() {
                    // One copy of v_t for all the cells without their own, in the velocity box
                    // times their binaries' sum (0 when a cell with a copy is chosen).
                    for (axis, label) in [(0, "vx"), (1, "vy")] {
                        let r = v_step[axis];
                        let rest = self.milp.continuous(
                            format!("cell_{label}_rest[t={t}]"),
                            r.lo.min(0.0),
                            r.hi.max(0.0),
                        );
                        let mut lo = vec![(rest, 1.0)];
                        let mut hi = vec![(rest, 1.0)];
                        for &d in &without_velocity {
                            lo.push((d, -r.lo));
                            hi.push((d, -r.hi));
                        }
                        self.milp
                            .row(format!("cell_{label}_rest_lo[t={t}]"), 0.0, lo, POS);
                        self.milp
                            .row(format!("cell_{label}_rest_hi[t={t}]"), NEG, hi, 0.0);
                        tie_v[axis].push((rest, -1.0));
                    }
                }
                self.cell_ties(
                    "cell_tie",
                    t,
                    tie,
                    with_velocity.then_some(tie_v),
                    (box_x, box_y),
                );
            }
            let cells_t = layout.cell[t].clone();
            let sectors_m = heading::add_sectors(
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
            // e_t is at least each extra plane and heading cut of the chosen cell too
            // (RiskTable::extra_rows).
            for k in 0..table.extra_rows() {
                let mut row = vec![(e, 1.0)];
                let mut rhs = 0.0;
                for c in &copies {
                    let p = table.extra_row_plane(c.cell, k);
                    row.extend([(c.x, -dt * p.a), (c.y, -dt * p.b)]);
                    if p.c != 0.0 || p.d != 0.0 {
                        // Δt·c·vx = c·(vx·Δt), as in the exposure row.
                        let (vxc, vyc) = c.v.expect("cells with velocity terms have copies of v");
                        row.extend([(vxc, -p.c), (vyc, -p.d)]);
                    }
                    match c.delta {
                        Some(d) => row.push((d, -dt * p.e)),
                        None => rhs += dt * p.e,
                    }
                }
                row.extend(self.arrived_before(t, m_after));
                self.milp
                    .row(format!("exposure_lower[t={t}][plane={k}]"), rhs, row, POS);
            }
            for (k, p) in arrival_planes.iter().enumerate() {
                self.exposure_at_least(
                    format!("exposure_arrival[t={t}][plane={k}]"),
                    t,
                    e,
                    p,
                    None,
                );
            }
            for &(w, omega) in &visits {
                let (rx, ry) = (self.reach_pos(0, t), self.reach_pos(1, t));
                for (k, p) in table.waypoint_planes[w].iter().enumerate() {
                    // M: the plane's largest value wherever the step can be, so that the row
                    // is void when the step does not visit.
                    let m = dt * p.max_over([rx.lo, rx.hi], [ry.lo, ry.hi], v_bar).max(0.0);
                    let name = format!("exposure_waypoint[waypoint={w}][t={t}][plane={k}]");
                    self.exposure_at_least(name, t, e, p, Some((omega, m)));
                }
            }
            self.radial_rows(table, t, e);
            if cap_planes.is_some() {
                let g = self
                    .milp
                    .continuous(format!("exposure_guaranteed[t={t}]"), 0.0, m_cap);
                layout.guaranteed[t] = Some(g);
                let mut row = vec![(g, 1.0)];
                row.extend(cap_row);
                let m_after = if single && self.fixed() { 0.0 } else { m_cap };
                row.extend(self.arrived_before(t, m_after));
                self.milp
                    .row(format!("exposure_guaranteed[t={t}]"), cap_rhs, row, POS);
            }
        }
        self.finish_risk(layout, &cell_exposures);
    }
}

impl Builder<'_> {
    /// The row e_t ≥ Δt·p(r_t, v_t), on r_t and v_t themselves (Δt·c·vx = c·(vx·Δt): the
    /// velocity columns hold km per step), or with `relaxed` = (ω, M) the row
    /// e_t ≥ Δt·p(r_t, v_t) − M(1 − ω).
    fn exposure_at_least(
        &mut self,
        name: String,
        t: usize,
        e: Var,
        p: &Plane,
        relaxed: Option<(Var, f64)>,
    ) {
        let dt = self.dt();
        let mut row = vec![
            (e, 1.0),
            (self.layout.x[t], -dt * p.a),
            (self.layout.y[t], -dt * p.b),
            (self.layout.vx[t], -p.c),
            (self.layout.vy[t], -p.d),
        ];
        let mut rhs = dt * p.e;
        if let Some((omega, m)) = relaxed {
            row.push((omega, -m));
            rhs -= m;
        }
        self.milp.row(name, rhs, row, POS);
    }

    /// The radial bound's rows of step t (`risk::radial`, where the table has one): a binary
    /// per wedge the step's box meets, copies of the position in the chosen wedge, a range
    /// r_k ≤ c_k·d_k / cos(Δψ/2) and ≤ r_max, ε_k ≥ max(0, each line at r_k), all homogeneous
    /// in the binary (a wedge not chosen has all zero), and e_t ≥ Δt·Σ_k ε_k until arrival.
    pub(super) fn radial_rows(&mut self, table: &RiskTable, t: usize, e: Var) {
        let Some(bound) = &table.radial else {
            return;
        };
        let dt = self.dt();
        let (box_x, box_y) = table.bounds_km();
        let whole = (
            Interval {
                lo: box_x[0],
                hi: box_x[1],
            },
            Interval {
                lo: box_y[0],
                hi: box_y[1],
            },
        );
        let (bx, by) = match self.pruning_box(t) {
            Some((x, y)) => (x.meet(whole.0), y.meet(whole.1)),
            None => whole,
        };
        if bx.is_empty() || by.is_empty() {
            return;
        }
        // Candidates: the wedges that meet the box shrunk by a hair. Every point p of the box
        // lies within √2 hairs of a point q of one of them, wedge k, and each wedge is widened
        // by three hairs in its rows: the side rows lose at most |p − q| from q's, and
        // |d_p|·cos(Δψ/2) ≤ c_k·d_p + (1 + cos(Δψ/2))·|p − q|, so p may still take r = |d_p|.
        // A wedge meeting the box only in a sliver of the reach bounds' slack (1e-7 km) is left
        // out, which spares HiGHS degenerate slivers it may call infeasible at its tolerance.
        let shrink = |r: Interval| {
            let (lo, hi) = (r.lo + radial::HAIR_KM, r.hi - radial::HAIR_KM);
            if lo <= hi {
                [lo, hi]
            } else {
                [(r.lo + r.hi) / 2.0; 2]
            }
        };
        let wedges = bound.wedges_meeting(shrink(bx), shrink(by));
        if wedges.is_empty() {
            return;
        }
        let widen = radial::WIDEN_KM;
        let [rx, ry] = bound.radar_km;
        let cos_half = bound.half_width_rad().cos();
        let mut once = Vec::new();
        let mut tie = [vec![(self.layout.x[t], 1.0)], vec![(self.layout.y[t], 1.0)]];
        let mut exposure = vec![(e, 1.0)];
        for &k in &wedges {
            let name = format!("[t={t}][wedge={k}]");
            let z = if wedges.len() == 1 {
                self.milp.continuous(format!("wedge{name}"), 1.0, 1.0)
            } else {
                self.milp.binary(format!("wedge{name}"))
            };
            once.push((z, 1.0));
            let xw = cell_copy(&mut self.milp, "wedge_x", &name, bx, Some(z));
            let yw = cell_copy(&mut self.milp, "wedge_y", &name, by, Some(z));
            tie[0].push((xw, -1.0));
            tie[1].push((yw, -1.0));
            // d = (xw − x_R·z, yw − y_R·z) between the wedge's two rays, widened:
            // cross(u_lo, d) ≥ −w·z and cross(d, u_hi) ≥ −w·z.
            let [lo, hi, c] = bound.directions(k);
            self.milp.row(
                format!("wedge_side_lo{name}"),
                0.0,
                vec![(xw, -lo.1), (yw, lo.0), (z, lo.1 * rx - lo.0 * ry + widen)],
                POS,
            );
            self.milp.row(
                format!("wedge_side_hi{name}"),
                0.0,
                vec![(xw, hi.1), (yw, -hi.0), (z, hi.0 * ry - hi.1 * rx + widen)],
                POS,
            );
            let r = self
                .milp
                .continuous(format!("wedge_range{name}"), 0.0, bound.r_max_km);
            self.milp.row(
                format!("wedge_range_max{name}"),
                NEG,
                vec![(r, 1.0), (z, -bound.r_max_km)],
                0.0,
            );
            // r·cos(Δψ/2) ≤ c·d + w: a point of the box may still take r = |d| (above).
            self.milp.row(
                format!("wedge_range{name}"),
                NEG,
                vec![
                    (r, cos_half),
                    (xw, -c.0),
                    (yw, -c.1),
                    (z, c.0 * rx + c.1 * ry - widen),
                ],
                0.0,
            );
            let eps = self
                .milp
                .continuous(format!("wedge_risk{name}"), 0.0, bound.at_range(0.0));
            for (j, &[slope, at_zero]) in bound.lines.iter().enumerate() {
                self.milp.row(
                    format!("wedge_line{name}[line={j}]"),
                    0.0,
                    vec![(eps, 1.0), (r, -slope), (z, -at_zero)],
                    POS,
                );
            }
            exposure.push((eps, -dt));
        }
        self.milp.row(format!("wedge_once[t={t}]"), 1.0, once, 1.0);
        self.cell_ties("wedge_tie", t, tie, None, (box_x, box_y));
        // Once arrived the copies may sit anywhere in the box, where the least charge is at
        // most L at the box's nearest range.
        let m_after = dt * bound.max_over([bx.lo, bx.hi], [by.lo, by.hi]);
        exposure.extend(self.arrived_before(t, m_after));
        self.milp
            .row(format!("exposure_radial[t={t}]"), 0.0, exposure, POS);
    }
}

/// Where one candidate cell's copies of step t's state live, for the extra exposure rows.
struct Copies {
    cell: usize,
    x: Var,
    y: Var,
    /// (vx, vy) copies, where the step's copies carry the velocity.
    v: Option<(Var, Var)>,
    delta: Option<Var>,
}

/// One disaggregated copy of a state column for a cell: in [r.lo, r.hi]·δ when the cell has
/// a binary δ, a plain column in r when it is the step's only candidate. `name` ends the
/// column's and rows' names (e.g. `[t=3][cell=12]`).
pub(super) fn cell_copy(
    m: &mut Milp,
    what: &str,
    name: &str,
    r: Interval,
    delta: Option<Var>,
) -> Var {
    match delta {
        Some(d) => {
            let v = m.continuous(format!("{what}{name}"), r.lo.min(0.0), r.hi.max(0.0));
            m.row(
                format!("{what}_lo{name}"),
                0.0,
                vec![(v, 1.0), (d, -r.lo)],
                POS,
            );
            m.row(
                format!("{what}_hi{name}"),
                NEG,
                vec![(v, 1.0), (d, -r.hi)],
                0.0,
            );
            v
        }
        None => m.continuous(format!("{what}{name}"), r.lo, r.hi),
    }
}

/// Where cell i's copies live: the cell cut by the pre-arrival box when pruning (`pruned`).
pub(super) fn cell_box(
    table: &RiskTable,
    i: usize,
    pruned: Option<(Interval, Interval)>,
) -> (Interval, Interval) {
    let c = &table.cells[i];
    let (x, y) = (
        Interval {
            lo: c.x_km[0],
            hi: c.x_km[1],
        },
        Interval {
            lo: c.y_km[0],
            hi: c.y_km[1],
        },
    );
    match pruned {
        Some((bx, by)) => (x.meet(bx), y.meet(by)),
        None => (x, y),
    }
}

impl Builder<'_> {
    /// The pre-arrival box of step t when pruning (`None` otherwise): what cell copies are
    /// cut by ([`cell_box`]).
    pub(super) fn pruning_box(&self, t: usize) -> Option<(Interval, Interval)> {
        self.opts
            .prune
            .then(|| (self.pre_arrival(0, t), self.pre_arrival(1, t)))
    }

    /// Step t's candidate cells: all, or (pruned) those the pre-arrival box meets that also
    /// meet the reachable bands.
    pub(super) fn candidate_cells(&self, table: &RiskTable, t: usize) -> Vec<usize> {
        let (bx, by) = (self.pre_arrival(0, t), self.pre_arrival(1, t));
        (0..table.cells.len())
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
                    && self
                        .reach
                        .bands
                        .iter()
                        .all(|b| b.meets_box(t, c.x_km, c.y_km, 0.0))
            })
            .collect()
    }

    /// The rows tying step t's state to the sum of its cell copies: `tie[axis]` holds r_t
    /// and −1 on each position copy, `tie_v` likewise for the velocity where the copies have
    /// one; `bounds` is the risk box; `what` begins the rows' names. Once arrived the position
    /// may leave the cells' boxes.
    pub(super) fn cell_ties(
        &mut self,
        what: &str,
        t: usize,
        tie: [Vec<(Var, f64)>; 2],
        tie_v: Option<[Vec<(Var, f64)>; 2]>,
        (box_x, box_y): ([f64; 2], [f64; 2]),
    ) {
        for (axis, label, bxx) in [(0, "x", box_x), (1, "y", box_y)] {
            let reach = self.reach_pos(axis, t);
            // r_t − Σ copies ∈ [reach.lo − box.hi, reach.hi − box.lo] once arrived, 0 before.
            let m_up = (reach.hi - bxx[0]).max(0.0);
            let m_dn = (bxx[1] - reach.lo).max(0.0);
            let mut up = tie[axis].clone();
            up.extend(self.arrived_before(t, -m_up));
            self.milp.row(
                format!("{what}[t={t}][axis={label}][side=hi]"),
                NEG,
                up,
                0.0,
            );
            let mut dn = tie[axis].clone();
            dn.extend(self.arrived_before(t, m_dn));
            self.milp.row(
                format!("{what}[t={t}][axis={label}][side=lo]"),
                0.0,
                dn,
                POS,
            );
        }
        for (terms, label) in tie_v.into_iter().flatten().zip(["vx", "vy"]) {
            self.milp
                .row(format!("{what}[t={t}][axis={label}]"), 0.0, terms, 0.0);
        }
    }
}
