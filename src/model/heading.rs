//! Heading sectors in the MILP (`risk.heading_sectors = K`, a named option that changes the
//! risk model on purpose; [`crate::risk::heading`] fits the offsets Δ_ik ≥ 0).
//!
//! Per step t ≥ 1, binaries σ_{k,t} choose the sector, Σ_k σ_{k,t} = 1, and the velocity must
//! lie in the chosen cone S_k = [φ_lo, φ_hi] (width 2π/K ≤ π), two half-planes:
//!
//! ```text
//! −sin φ_lo·vx + cos φ_lo·vy ≥ −M_lo (1 − σ_k),     −sin φ_hi·vx + cos φ_hi·vy ≤ M_hi (1 − σ_k),
//! ```
//!
//! each M the speed polygon's support along the row's normal (the least M that voids the row
//! for every feasible velocity; the velocity columns hold km per step). With K ≥ 3 the table
//! also has the choice *at rest* ([`crate::risk::heading`]), binary σ_r: a moving sector adds
//! c_k·v ≥ ρ − M(1 − σ_k) (c_k its centre) and the rest choice c_k·v ≤ ρ + M(1 − σ_r) for
//! every k, again with the support as M. Every velocity lies in some choice, so nothing needs
//! relaxing after arrival. (The convex hull of the disjunction, one velocity copy per choice,
//! is exact too and its relaxation no weaker, but measured slower: 37 s against 22 s on
//! `scenarios/heading-low-altitude.toml`, the larger LP costing more than the fewer nodes.)
//!
//! The offset of the chosen (cell, sector) pair enters the step's exposure row through
//! w_{ik,t} = δ_{i,t}·σ_{k,t} (k over the choices, at rest included). Where the step chooses
//! among several cells, Σ_i δ_{i,t} = 1 holds (`cell_once`, before and after arrival) as does Σ_k σ_{k,t} = 1, and the product of
//! two such assignment vectors is written exactly by the transportation rows
//!
//! ```text
//! Σ_k w_{ik,t} = δ_{i,t}  (every cell i),   Σ_i w_{ik,t} = σ_{k,t}  (every sector k),   w ≥ 0:
//! ```
//!
//! for binary δ and σ, w_{ik} ≤ min(δ_i, σ_k) leaves only the pair (i, k) with δ_i = σ_k = 1,
//! whose row then forces w_{ik} = 1. The relaxation is much tighter than w ≥ δ + σ − 1 (which
//! lets every w be 0 at fractional δ or σ). The exposure row becomes
//! e_t ≥ Δt·(plane of the chosen cell + Σ_{i,k} Δ_ik w_{ik,t}) − M_e·A_t, and the row's and
//! the column's M_e grow by Δt·max Δ so that they still void it after arrival. With one
//! candidate cell the product is σ itself.

use super::builder::Builder;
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
    // One binary per choice: the K moving sectors, then "at rest" where the table has it.
    let choices = k_total + usize::from(heading.has_rest());
    let offset = |i: usize, j: usize| {
        if j < k_total {
            heading.offsets[i][j]
        } else {
            heading.rest_offsets[i]
        }
    };
    let sigma: Vec<Var> = (0..choices)
        .map(|j| {
            b.milp.binary(if j < k_total {
                format!("sector[t={t}][sector={j}]")
            } else {
                format!("sector[t={t}][rest]")
            })
        })
        .collect();
    b.milp.row(
        format!("sector_once[t={t}]"),
        1.0,
        sigma.iter().map(|&s| (s, 1.0)).collect(),
        1.0,
    );
    // ρ in km per step (0 without the rest choice).
    big_m_cones(b, t, &sigma, k_total, heading.rest_speed_kms * dt);
    let mut largest: f64 = 0.0;
    if cells.is_empty() {
        // One cell: the product is σ itself.
        if let Some(i) = fixed {
            largest = heading.max_offset(i);
            for (j, &s) in sigma.iter().enumerate() {
                if offset(i, j) > 0.0 {
                    exposure.push((s, -dt * offset(i, j)));
                }
            }
        }
    } else {
        let mut per_choice: Vec<Vec<(Var, f64)>> = sigma.iter().map(|&s| vec![(s, -1.0)]).collect();
        for &(i, d) in cells {
            largest = largest.max(heading.max_offset(i));
            let mut per_cell = vec![(d, -1.0)];
            for (j, terms) in per_choice.iter_mut().enumerate() {
                let w =
                    b.milp
                        .continuous(format!("sector_w[t={t}][cell={i}][choice={j}]"), 0.0, 1.0);
                per_cell.push((w, 1.0));
                terms.push((w, 1.0));
                if offset(i, j) > 0.0 {
                    exposure.push((w, -dt * offset(i, j)));
                }
            }
            b.milp.row(
                format!("sector_w_cell[t={t}][cell={i}]"),
                0.0,
                per_cell,
                0.0,
            );
        }
        for (j, terms) in per_choice.into_iter().enumerate() {
            b.milp.row(
                format!("sector_w_choice[t={t}][choice={j}]"),
                0.0,
                terms,
                0.0,
            );
        }
    }
    let grow = dt * largest;
    b.milp.columns[e.0].upper += grow;
    grow
}

/// The choices by big-M rows on the velocity itself, each M the polygon's support.
fn big_m_cones(b: &mut Builder, t: usize, sigma: &[Var], k_total: usize, rho: f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let dt = b.dt();
    let (vx, vy) = (b.layout.vx[t], b.layout.vy[t]);
    let support = |b: &Builder, theta: f64| b.s.vehicle.velocity_support_kms(theta) * dt;
    for (j, &s) in sigma.iter().enumerate() {
        if j == k_total {
            for k in 0..k_total {
                let (lo, hi) = sector_edges(k, k_total);
                let c = (lo + hi) / 2.0;
                let m = (support(b, c) - rho).max(0.0);
                b.milp.row(
                    format!("sector_rest[t={t}][sector={k}]"),
                    NEG,
                    vec![(vx, c.cos()), (vy, c.sin()), (s, m)],
                    rho + m,
                );
            }
            continue;
        }
        let (lo, hi) = sector_edges(j, k_total);
        let m_lo = support(b, lo - FRAC_PI_2);
        let m_hi = support(b, hi + FRAC_PI_2);
        b.milp.row(
            format!("sector_cone[t={t}][sector={j}][edge=lo]"),
            -m_lo,
            vec![(vx, -lo.sin()), (vy, lo.cos()), (s, -m_lo)],
            POS,
        );
        b.milp.row(
            format!("sector_cone[t={t}][sector={j}][edge=hi]"),
            NEG,
            vec![(vx, -hi.sin()), (vy, hi.cos()), (s, m_hi)],
            m_hi,
        );
        if rho > 0.0 {
            let c = (lo + hi) / 2.0;
            let m = rho + support(b, c + PI);
            b.milp.row(
                format!("sector_moving[t={t}][sector={j}]"),
                rho - m,
                vec![(vx, c.cos()), (vy, c.sin()), (s, -m)],
                POS,
            );
        }
    }
}
