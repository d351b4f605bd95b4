//! Altitude layers (`vehicle.altitude_mode = "layers"`, issue #15): the risk cells become
//! (cell, layer) pairs, in the disaggregated encoding of `cells.rs`.
//!
//! Layers z_0 < … < z_{L−1} (m above mean sea level), a risk table per layer fitted to the
//! masked risk at its altitude ([`RiskTable::layers`]). Per step t ≥ 1 the pairs P_t are the
//! (cell i, layer k) with i a candidate cell of the step and z_k at or above the floor of the
//! cell's box (cut by the pre-arrival box when pruning), the floor being `clearance_m` over
//! the highest ground within one step's reach L of the box
//! ([`crate::terrain::Terrain::layer_floor_m`]); a pair below it gets no binary. Then, as in
//! `cells.rs`,
//!
//! ```text
//! Σ_{(i,k)∈P_t} δ_{ik,t} = 1,   lo_i·δ_{ik,t} ≤ x_{ik,t} ≤ hi_i·δ_{ik,t} (likewise y, vx, vy),
//! |x_t − Σ x_{ik,t}| ≤ M·A_t,   e_t ≥ Δt·Σ (a_ik x_{ik,t} + b_ik y_{ik,t} + c_ik vx_{ik,t}
//!                                      + d_ik vy_{ik,t} + e_ik δ_{ik,t}) − M_e·A_t,
//! ```
//!
//! the plane (a, b, c, d, e)_ik that of cell i in layer k's table. The step flies at layer k
//! when Λ_{k,t} = Σ_i δ_{ik,t} = 1. At t = 0 binaries Λ_{k,0} (Σ = 1) choose among the layers
//! that clear the start's reach. One layer up or down at most per step:
//!
//! ```text
//! Λ_{k,t} ≤ Λ_{k−1,t−1} + Λ_{k,t−1} + Λ_{k+1,t−1} + A_t     (every layer k, t ≥ 1),
//! ```
//!
//! voided after arrival. Validation (`scenario/terrain.rs`) refuses layers whose one-layer
//! change exceeds `climb_rate_ms`·Δt or `descent_rate_ms`·Δt, so these rows are the rate limit
//! too. The clearance along the legs: each leg is at most L long and within L of both its
//! ends, its altitude is at least the lower of its two layers, and each layer clears the
//! highest ground within L of its own step.
//!
//! Not here: heading sectors, exposure caps and the paper's encoding (validation refuses them
//! with layers).

use super::builder::{Builder, ProvenInfeasible};
use super::milp::{Milp, Var};
use super::{LayerLayout, RiskLayout};
use crate::analysis::reach::Interval;
use crate::risk::RiskTable;

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Slack on a layer against its floor, m (the floor is a sum of heights read from the grid).
const FLOOR_TOL_M: f64 = 1e-9;

impl Builder<'_> {
    /// The risk part with altitude layers (module docs).
    pub(super) fn layered_cells(&mut self, table: &RiskTable) -> Result<(), ProvenInfeasible> {
        let tables = table
            .layers
            .as_ref()
            .expect("a layered table with altitude_mode = \"layers\"");
        let terrain = self
            .s
            .terrain
            .as_ref()
            .and_then(|t| t.loaded.clone())
            .expect("layers need a loaded terrain");
        let alt = terrain.layers_m().to_vec();
        let n_layers = alt.len();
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
        // Per step and layer: the binaries whose sum is Λ_{k,t}, and a constant (1 where the
        // step's only pair is in layer k); an empty Vec where the step has no layer (after
        // arrival only).
        let mut at: Vec<Vec<(Vec<Var>, f64)>> = vec![Vec::new(); h + 1];

        // Step 0: the layers that clear the start.
        let [sx, sy] = self.s.mission.start_km;
        let floor0 = terrain
            .layer_floor_m([sx, sx], [sy, sy])
            .expect("layers flight");
        let clear0: Vec<usize> = (0..n_layers)
            .filter(|&k| alt[k] >= floor0 - FLOOR_TOL_M)
            .collect();
        at[0] = vec![(Vec::new(), 0.0); n_layers];
        match clear0.as_slice() {
            [] => {
                return Err(ProvenInfeasible(format!(
                    "no altitude layer clears the ground within a step's reach of the start by terrain.clearance_m (a layer of {floor0:.1} m is needed)"
                )));
            }
            [k] => at[0][*k].1 = 1.0,
            many => {
                let mut once = Vec::new();
                for &k in many {
                    let v = self.milp.binary(format!("layer[t=0][layer={k}]"));
                    at[0][k].0.push(v);
                    once.push((v, 1.0));
                }
                self.milp.row("layer_once[t=0]".into(), 1.0, once, 1.0);
            }
        }

        #[allow(clippy::needless_range_loop)] // t indexes the builder's columns as well
        for t in 1..=h {
            let candidates = self.candidate_cells(table, t);
            let pruned = self.pruning_box(t);
            let cell_box = |i: usize| super::cells::cell_box(table, i, pruned);
            // The (cell, layer) pairs whose layer clears the cell's reach.
            let pairs: Vec<(usize, usize)> = candidates
                .iter()
                .flat_map(|&i| {
                    let (x, y) = cell_box(i);
                    let floor = terrain
                        .layer_floor_m([x.lo, x.hi], [y.lo, y.hi])
                        .expect("layers flight");
                    let alt = &alt;
                    (0..n_layers)
                        .filter(move |&k| alt[k] >= floor - FLOOR_TOL_M)
                        .map(move |k| (i, k))
                })
                .collect();
            if pairs.is_empty() {
                if self.fixed() {
                    return Err(ProvenInfeasible(format!(
                        "at step {t} no altitude layer clears the ground within a step's reach of any cell the vehicle can be in by terrain.clearance_m"
                    )));
                }
                // The step can only come after arrival: A_t ≥ 1.
                let terms = self.arrived_before(t, 1.0);
                self.milp.row(format!("layer_none[t={t}]"), 1.0, terms, POS);
                continue;
            }
            at[t] = vec![(Vec::new(), 0.0); n_layers];
            let with_velocity = !self.opts.drop_zero_velocity_terms
                || pairs.iter().any(|&(i, k)| {
                    let p = tables[k].cells[i].plane;
                    p.c != 0.0 || p.d != 0.0
                });
            let d_max = pairs
                .iter()
                .map(|&(i, k)| {
                    let (x, y) = cell_box(i);
                    let d = tables[k].max_over(i, [x.lo, x.hi], [y.lo, y.hi], v_bar);
                    cell_exposures.push(dt * d);
                    d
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
            let single = pairs.len() == 1;
            let mut once = Vec::new();
            let mut tie = [vec![(self.layout.x[t], 1.0)], vec![(self.layout.y[t], 1.0)]];
            let mut tie_v = [
                vec![(self.layout.vx[t], 1.0)],
                vec![(self.layout.vy[t], 1.0)],
            ];
            for &(i, k) in &pairs {
                let (cx, cy) = cell_box(i);
                let name = format!("[t={t}][cell={i}][layer={k}]");
                let delta = (!single).then(|| self.milp.binary(format!("cell{name}")));
                if let Some(d) = delta {
                    once.push((d, 1.0));
                }
                let copy = |m: &mut Milp, what: &str, r: Interval| {
                    super::cells::cell_copy(m, what, &name, r, delta)
                };
                let p = tables[k].cells[i].plane;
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
                        at[t][k].0.push(d);
                    }
                    None => {
                        exposure_rhs += dt * p.e;
                        layout.fixed_cell[t] = Some(i);
                        at[t][k].1 = 1.0;
                    }
                }
            }
            if !single {
                self.milp.row(format!("cell_once[t={t}]"), 1.0, once, 1.0);
            }
            self.cell_ties(
                "cell_tie",
                t,
                tie,
                with_velocity.then_some(tie_v),
                (box_x, box_y),
            );
            exposure.extend(self.arrived_before(t, m_exposure));
            self.milp
                .row(format!("exposure[t={t}]"), exposure_rhs, exposure, POS);
        }

        // One layer up or down at most per step, while the mission binds.
        for t in 1..=h {
            if at[t].is_empty() || at[t - 1].is_empty() {
                continue;
            }
            for k in 0..n_layers {
                let (now, now_c) = &at[t][k];
                if now.is_empty() && *now_c == 0.0 {
                    continue;
                }
                let mut terms: Vec<(Var, f64)> = now.iter().map(|&v| (v, 1.0)).collect();
                let mut rhs = -now_c;
                let near = k.saturating_sub(1)..=(k + 1).min(n_layers - 1);
                for (before, c) in &at[t - 1][near] {
                    terms.extend(before.iter().map(|&v| (v, -1.0)));
                    rhs += c;
                }
                terms.extend(self.arrived_before(t, -1.0));
                if terms.is_empty() && rhs >= 0.0 {
                    continue;
                }
                if terms.is_empty() && self.fixed() {
                    return Err(ProvenInfeasible(format!(
                        "step {t} can only fly at layer {k}, more than one layer from every layer step {} can fly at",
                        t - 1
                    )));
                }
                self.milp
                    .row(format!("layer_step[t={t}][layer={k}]"), NEG, terms, rhs);
            }
        }
        self.layout.layers = Some(LayerLayout { alt_m: alt, at });
        self.finish_risk(layout, &cell_exposures);
        Ok(())
    }
}
