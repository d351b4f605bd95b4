//! Heading sectors in the MILP (`risk.heading_sectors = K`, a named option that changes the
//! risk model on purpose; [`crate::risk::heading`] fits the offsets Δ_ik ≥ 0).
//!
//! Per step t ≥ 1, binaries σ_{k,t} choose the sector, Σ_k σ_{k,t} = 1, and the velocity must
//! lie in the chosen cone S_k = [φ_lo, φ_hi] (width 2π/K ≤ π, so two half-planes make it):
//!
//! ```text
//! −sin φ_lo·vx + cos φ_lo·vy ≥ −M (1 − σ_k),     −sin φ_hi·vx + cos φ_hi·vy ≤ M (1 − σ_k),
//! ```
//!
//! M = √2·v̄·Δt (the velocity columns hold km per step, |v·n| ≤ |v| ≤ √2·v̄). Every velocity
//! lies in some cone, so the rows need no relaxation after arrival. The offset of the chosen
//! (cell, sector) pair enters the step's exposure row through w_{ik,t} = δ_{i,t}·σ_{k,t},
//! written w ≥ δ + σ − 1, w ≥ 0 (w ≤ δ, w ≤ σ are not needed: Δ_ik ≥ 0 and the exposure row
//! only bounds e_t from below, so a larger w never helps any objective or budget, and the least
//! w is the product). The exposure row becomes
//! e_t ≥ Δt·(plane of the chosen cell + Σ_{i,k} Δ_ik w_{ik,t}) − M_e·A_t, and the row's and
//! the column's M_e grow by Δt·max Δ so that they still void it after arrival.

use super::formulation::Builder;
use super::milp::Var;
use crate::risk::RiskTable;
use crate::risk::heading::sector_edges;

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// Adds step t's sector binaries and cone rows, and the offsets' terms to its exposure row
/// `exposure` (whose column is `e`), for the candidate cells (`cells`: cell and binary, or
/// `fixed`: the one cell). Returns how much M_e must grow (0 without sectors).
pub(super) fn add_sectors(
    b: &mut Builder,
    table: &RiskTable,
    t: usize,
    e: Var,
    cells: &[(usize, Var)],
    fixed: Option<usize>,
    exposure: &mut Vec<(Var, f64)>,
) -> f64 {
    let Some(heading) = &table.heading else {
        return 0.0;
    };
    let k_total = heading.sectors;
    let dt = b.dt();
    let m = std::f64::consts::SQRT_2 * b.s.vehicle.v_component_bound_kms() * dt;
    let (vx, vy) = (b.layout.vx[t], b.layout.vy[t]);
    let sigma: Vec<Var> = (0..k_total)
        .map(|k| b.milp.binary(format!("sector[t={t}][sector={k}]")))
        .collect();
    b.milp.row(
        format!("sector_once[t={t}]"),
        1.0,
        sigma.iter().map(|&s| (s, 1.0)).collect(),
        1.0,
    );
    for (k, &s) in sigma.iter().enumerate() {
        let (lo, hi) = sector_edges(k, k_total);
        b.milp.row(
            format!("sector_cone[t={t}][sector={k}][edge=lo]"),
            -m,
            vec![(vx, -lo.sin()), (vy, lo.cos()), (s, -m)],
            POS,
        );
        b.milp.row(
            format!("sector_cone[t={t}][sector={k}][edge=hi]"),
            NEG,
            vec![(vx, -hi.sin()), (vy, hi.cos()), (s, m)],
            m,
        );
    }
    let pairs: Vec<(usize, Option<Var>)> = match fixed {
        Some(i) if cells.is_empty() => vec![(i, None)],
        _ => cells.iter().map(|&(i, d)| (i, Some(d))).collect(),
    };
    let mut largest: f64 = 0.0;
    for (i, delta) in pairs {
        largest = largest.max(heading.max_offset(i));
        for (k, &s) in sigma.iter().enumerate() {
            let offset = heading.offsets[i][k];
            if offset <= 0.0 {
                continue;
            }
            match delta {
                // One cell: the product is σ itself.
                None => exposure.push((s, -dt * offset)),
                Some(d) => {
                    let w = b.milp.continuous(
                        format!("sector_w[t={t}][cell={i}][sector={k}]"),
                        0.0,
                        1.0,
                    );
                    b.milp.row(
                        format!("sector_w[t={t}][cell={i}][sector={k}]"),
                        -1.0,
                        vec![(w, 1.0), (d, -1.0), (s, -1.0)],
                        POS,
                    );
                    exposure.push((w, -dt * offset));
                }
            }
        }
    }
    let grow = dt * largest;
    b.milp.columns[e.0].upper += grow;
    grow
}
