//! The paper's encoding of the cells (Eqn 11 and the lines after it), as an alternative to
//! the disaggregated copies of [`super::cells`]; everything else is the canonical model.
//!
//! With the risk box [l_x, u_x] × [l_y, u_y] and the velocity box [l_v, u_v] (the speed
//! polygon's), the state is scaled to [0, 1]:
//! x = x^b (u_x − l_x) + l_x (likewise y, vx, vy). Cell i is chosen by δ_i,
//! Σ_i δ_i = 1, Σ_i lx^b_i δ_i ≤ x^b ≤ Σ_i ux^b_i δ_i (likewise y), and the products
//! W_i = V^b·δ_i are linearised by McCormick (the paper's third inequality with its sign
//! fixed): W ≤ δ, W ≤ V^b, W ≥ V^b + δ − 1, W ≥ 0. Then
//!
//! ```text
//! D_L = Σ_i A_i x^b_i + B_i y^b_i + C_i vx^b_i + D_i vy^b_i + E_i δ_i,
//! A_i = a_i (u_x − l_x), …,  E_i = e_i + a_i l_x + b_i l_y + c_i l_vx + d_i l_vy.
//! ```
//!
//! After arrival the tie between x and x^b is void (|x − (x^b (u_x − l_x) + l_x)| ≤ M·A_t),
//! as in the canonical model; the velocity ties always hold since the velocity box contains
//! every feasible velocity. This is the baseline the strengthened formulations are measured
//! against.

use super::RiskLayout;
use super::builder::Builder;
use super::milp::Var;
use crate::risk::RiskTable;

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Adds the cells, the exposure and the budget in the paper's encoding.
pub(super) fn risk(b: &mut Builder, table: &RiskTable) {
    let h = b.horizon;
    let dt = b.dt();
    let (box_x, box_y) = table.bounds_km();
    let [vbx, vby] = b.s.vehicle.velocity_box_kms();
    // Velocity columns hold km per step (see kinematics.rs): scale their box likewise.
    let ranges = [
        box_x,
        box_y,
        [vbx[0] * dt, vbx[1] * dt],
        [vby[0] * dt, vby[1] * dt],
    ];
    let v_bar = b.s.vehicle.v_component_bound_kms();
    let cell_exposures: Vec<f64> = (0..table.cells.len())
        .map(|i| {
            let c = &table.cells[i];
            dt * table.max_over(i, c.x_km, c.y_km, v_bar)
        })
        .collect();
    let m_exposure = cell_exposures.iter().copied().fold(0.0, f64::max);
    let mu_risk = b.s.objective.mu_risk;
    let mut layout = RiskLayout {
        cell: vec![Vec::new(); h + 1],
        fixed_cell: vec![None; h + 1],
        exposure: vec![None; h + 1],
        guaranteed: vec![None; h + 1],
        exposure_unit: 1.0,
    };
    // The cap's planes where they differ from the objective's (RiskTable::guaranteed).
    let cap_planes = table.guaranteed.as_deref();
    let m_cap = cap_planes.map_or(0.0, |planes| {
        dt * table
            .cells
            .iter()
            .zip(planes)
            .map(|(c, g)| g.max_over(c.x_km, c.y_km, v_bar))
            .fold(0.0, f64::max)
    });
    for t in 1..=h {
        let state = [b.layout.x[t], b.layout.y[t], b.layout.vx[t], b.layout.vy[t]];
        let names = ["x", "y", "vx", "vy"];
        // Scaled state V^b ∈ [0, 1] and its tie to the state.
        let mut scaled: Vec<Var> = Vec::with_capacity(4);
        for k in 0..4 {
            let (lo, hi) = (ranges[k][0], ranges[k][1]);
            let vb = b
                .milp
                .continuous(format!("{}_b[t={t}]", names[k]), 0.0, 1.0);
            scaled.push(vb);
            let tie = vec![(state[k], 1.0), (vb, -(hi - lo))];
            if k < 2 {
                // Positions may leave the box after arrival.
                let reach = b.reach_pos(k, t);
                let m_up = (reach.hi - lo).max(0.0);
                let m_dn = (hi - reach.lo).max(0.0);
                let mut up = tie.clone();
                up.extend(b.arrived_before(t, -m_up));
                b.milp
                    .row(format!("scale_{}[t={t}][side=hi]", names[k]), NEG, up, lo);
                let mut dn = tie;
                dn.extend(b.arrived_before(t, m_dn));
                b.milp
                    .row(format!("scale_{}[t={t}][side=lo]", names[k]), lo, dn, POS);
            } else {
                b.milp
                    .row(format!("scale_{}[t={t}]", names[k]), lo, tie, lo);
            }
        }
        let e = b
            .milp
            .continuous(format!("exposure[t={t}]"), 0.0, m_exposure);
        b.milp.add_cost(e, mu_risk);
        layout.exposure[t] = Some(e);
        let mut exposure = vec![(e, 1.0)];
        // g_t ≥ Δt·(plane' of the chosen cell) on the same W and δ (no velocity terms).
        let cap_column = cap_planes.map(|_| {
            b.milp
                .continuous(format!("exposure_guaranteed[t={t}]"), 0.0, m_cap)
        });
        layout.guaranteed[t] = cap_column;
        let mut cap_row: Vec<(Var, f64)> = cap_column.into_iter().map(|g| (g, 1.0)).collect();
        let mut once = Vec::new();
        // Per cell, its binary and its four W columns, for the extra planes' rows.
        let mut products: Vec<(usize, Var, Vec<Var>)> = Vec::new();
        let mut select = [
            [vec![(scaled[0], -1.0)], vec![(scaled[0], -1.0)]],
            [vec![(scaled[1], -1.0)], vec![(scaled[1], -1.0)]],
        ];
        for (i, cell) in table.cells.iter().enumerate() {
            let delta = b.milp.binary(format!("cell[t={t}][cell={i}]"));
            once.push((delta, 1.0));
            layout.cell[t].push((i, delta));
            // Σ lx^b_i δ_i ≤ x^b ≤ Σ ux^b_i δ_i.
            for (axis, (lo_hi, range)) in [(cell.x_km, box_x), (cell.y_km, box_y)]
                .into_iter()
                .enumerate()
            {
                let scale = |v: f64| (v - range[0]) / (range[1] - range[0]);
                select[axis][0].push((delta, scale(lo_hi[0])));
                select[axis][1].push((delta, scale(lo_hi[1])));
            }
            let p = cell.plane;
            // Per unit of V^b: the plane's slope times the range; velocity columns are per step.
            let slopes = [p.a, p.b, p.c / dt, p.d / dt];
            let mut constant = p.e;
            let g = cap_planes.map(|planes| planes[i]);
            let cap_slopes = g.map(|g| [g.a, g.b, g.c / dt, g.d / dt]);
            let mut cap_constant = g.map_or(0.0, |g| g.e);
            let mut ws = Vec::with_capacity(4);
            for k in 0..4 {
                let (lo, hi) = (ranges[k][0], ranges[k][1]);
                let w = b
                    .milp
                    .continuous(format!("w_{}[t={t}][cell={i}]", names[k]), 0.0, 1.0);
                let label = |what: &str| format!("mccormick_{}_{what}[t={t}][cell={i}]", names[k]);
                b.milp
                    .row(label("delta"), NEG, vec![(w, 1.0), (delta, -1.0)], 0.0);
                b.milp
                    .row(label("value"), NEG, vec![(w, 1.0), (scaled[k], -1.0)], 0.0);
                b.milp.row(
                    label("both"),
                    -1.0,
                    vec![(w, 1.0), (scaled[k], -1.0), (delta, -1.0)],
                    POS,
                );
                ws.push(w);
                exposure.push((w, -dt * slopes[k] * (hi - lo)));
                constant += slopes[k] * lo;
                if let Some(cs) = cap_slopes.filter(|cs| cs[k] != 0.0) {
                    cap_row.push((w, -dt * cs[k] * (hi - lo)));
                    cap_constant += cs[k] * lo;
                }
            }
            products.push((i, delta, ws));
            exposure.push((delta, -dt * constant));
            if g.is_some() {
                cap_row.push((delta, -dt * cap_constant));
            }
        }
        b.milp.row(format!("cell_once[t={t}]"), 1.0, once, 1.0);
        for (axis, label) in [(0, "x"), (1, "y")] {
            let [lower, upper] = select[axis].clone();
            // Σ lo_i δ_i − x^b ≤ 0 and Σ hi_i δ_i − x^b ≥ 0.
            b.milp.row(
                format!("cell_select[t={t}][axis={label}][side=lo]"),
                NEG,
                lower,
                0.0,
            );
            b.milp.row(
                format!("cell_select[t={t}][axis={label}][side=hi]"),
                0.0,
                upper,
                POS,
            );
        }
        let cells_t = layout.cell[t].clone();
        let sectors_m = super::heading::add_sectors(b, table, t, e, &cells_t, None, &mut exposure);
        exposure.extend(b.arrived_before(t, m_exposure + sectors_m));
        b.milp.row(format!("exposure[t={t}]"), 0.0, exposure, POS);
        // e_t is at least each extra plane and heading cut of the chosen cell too
        // (RiskTable::extra_rows), on the same W and δ.
        for k in 0..table.extra_rows() {
            let mut row = vec![(e, 1.0)];
            for (i, delta, ws) in &products {
                let p = table.extra_row_plane(*i, k);
                let slopes = [p.a, p.b, p.c / dt, p.d / dt];
                let mut constant = p.e;
                for (j, w) in ws.iter().enumerate() {
                    let (lo, hi) = (ranges[j][0], ranges[j][1]);
                    if slopes[j] != 0.0 {
                        row.push((*w, -dt * slopes[j] * (hi - lo)));
                    }
                    constant += slopes[j] * lo;
                }
                row.push((*delta, -dt * constant));
            }
            row.extend(b.arrived_before(t, m_exposure));
            b.milp
                .row(format!("exposure_lower[t={t}][plane={k}]"), 0.0, row, POS);
        }
        b.radial_rows(table, t, e);
        if cap_column.is_some() {
            cap_row.extend(b.arrived_before(t, m_cap));
            b.milp
                .row(format!("exposure_guaranteed[t={t}]"), 0.0, cap_row, POS);
        }
    }
    b.finish_risk(layout, &cell_exposures);
}
