//! Heading sectors in the MILP (`risk.heading_sectors = K`, a named option that changes the
//! risk model on purpose; [`crate::risk::heading`] fits the offsets Δ_ik ≥ 0).
//!
//! Per step t ≥ 1, binaries σ_{k,t} choose the sector, Σ_k σ_{k,t} = 1, and the velocity must
//! lie in the chosen cone S_k = [φ_lo, φ_hi] (width 2π/K ≤ π). The disjunction "v ∈ S_k ∩ P
//! for the chosen k" (P the speed polygon) is written as its convex hull (Balas 1985): one
//! copy v^k of the velocity per sector,
//!
//! ```text
//! v = Σ_k v^k,   −sin φ_lo·v^k_x + cos φ_lo·v^k_y ≥ 0,   −sin φ_hi·v^k_x + cos φ_hi·v^k_y ≤ 0,
//! cos φ_n·v^k_x + sin φ_n·v^k_y ≤ v_max·σ_k   for the polygon sides n that bound S_k ∩ P,
//! ```
//!
//! so σ_k = 0 forces v^k = 0 and σ_k = 1 puts v in S_k ∩ P: the same set of velocities as two
//! big-M rows per cone, with an LP relaxation no weaker. A side n bounds S_k ∩ P only if its
//! normal φ_n is within π/N of the cone (the side nearest to a direction θ is the one that
//! limits the polygon along θ). With K ≥ 3 the table also has the choice *at rest*
//! ([`crate::risk::heading`]): a moving sector adds c_k·v^k ≥ ρ·σ_k (c_k its centre), and the
//! rest copy v^r obeys c_k·v^r ≤ ρ·σ_r for every k, which for σ_r = 0 forces v^r = 0. Every
//! velocity lies in some choice, so nothing needs relaxing after arrival.
//!
//! The offset of the chosen (cell, sector) pair enters the step's exposure row through
//! w_{ik,t} = δ_{i,t}·σ_{k,t} (k over the choices, at rest included). Where the step chooses among several cells, Σ_i δ_{i,t} = 1
//! holds (`cell_once`, before and after arrival) as does Σ_k σ_{k,t} = 1, and the product of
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

use super::formulation::Builder;
use super::milp::Var;
use crate::risk::RiskTable;
use crate::risk::heading::{sector_centre, sector_edges};

const NEG: f64 = f64::NEG_INFINITY;
const POS: f64 = f64::INFINITY;

/// The polygon sides (their normals' angles, radians) that bound the cone [lo, hi] ∩ P.
fn bounding_sides(lo: f64, hi: f64, sides: u32) -> Vec<f64> {
    use std::f64::consts::{PI, TAU};
    let (centre, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
    (1..=sides)
        .map(|n| TAU * f64::from(n) / f64::from(sides))
        .filter(|phi| {
            let off = (phi - centre + PI).rem_euclid(TAU) - PI;
            off.abs() <= half + PI / f64::from(sides) + 1e-9
        })
        .collect()
}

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
    let v_step = b.s.vehicle.v_max_kms() * dt;
    let v_bound = b.s.vehicle.v_component_bound_kms() * dt;
    let sides = b.s.vehicle.polygon_sides;
    let (vx, vy) = (b.layout.vx[t], b.layout.vy[t]);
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
    // ρ·Δt over the row scale v_max·Δt.
    let rest = if heading.has_rest() {
        heading.rest_speed_kms / b.s.vehicle.v_max_kms()
    } else {
        0.0
    };
    let mut sum_x = vec![(vx, 1.0)];
    let mut sum_y = vec![(vy, 1.0)];
    for (j, &s) in sigma.iter().enumerate() {
        let label = if j < k_total {
            format!("sector={j}")
        } else {
            "rest".to_string()
        };
        let name = |what: &str| format!("sector_{what}[t={t}][{label}]");
        let cx = b.milp.continuous(name("vx"), -v_bound, v_bound);
        let cy = b.milp.continuous(name("vy"), -v_bound, v_bound);
        sum_x.push((cx, -1.0));
        sum_y.push((cy, -1.0));
        if j == k_total {
            // At rest: c_k·v ≤ ρ·σ for every sector centre c_k (σ = 0 forces v^rest = 0).
            for k in 0..k_total {
                let (ux, uy) = sector_centre(k, k_total);
                b.milp.row(
                    format!("sector_rest[t={t}][sector={k}]"),
                    NEG,
                    vec![(cx, ux / v_step), (cy, uy / v_step), (s, -rest)],
                    0.0,
                );
            }
            continue;
        }
        let (lo, hi) = sector_edges(j, k_total);
        b.milp.row(
            format!("sector_cone[t={t}][sector={j}][edge=lo]"),
            0.0,
            vec![(cx, -lo.sin()), (cy, lo.cos())],
            POS,
        );
        b.milp.row(
            format!("sector_cone[t={t}][sector={j}][edge=hi]"),
            NEG,
            vec![(cx, -hi.sin()), (cy, hi.cos())],
            0.0,
        );
        if rest > 0.0 {
            // Moving: at least ρ along the sector's centre.
            let (ux, uy) = sector_centre(j, k_total);
            b.milp.row(
                format!("sector_moving[t={t}][sector={j}]"),
                0.0,
                vec![(cx, ux / v_step), (cy, uy / v_step), (s, -rest)],
                POS,
            );
        }
        for phi in bounding_sides(lo, hi, sides) {
            // Scaled by v_max·Δt like the speed rows of formulation.rs.
            b.milp.row(
                format!(
                    "sector_speed[t={t}][sector={j}][n={}]",
                    (phi / std::f64::consts::TAU * f64::from(sides)).round()
                ),
                NEG,
                vec![
                    (cx, phi.cos() / v_step),
                    (cy, phi.sin() / v_step),
                    (s, -1.0),
                ],
                0.0,
            );
        }
    }
    b.milp
        .row(format!("sector_sum[t={t}][axis=vx]"), 0.0, sum_x, 0.0);
    b.milp
        .row(format!("sector_sum[t={t}][axis=vy]"), 0.0, sum_y, 0.0);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sides_kept_bound_the_cone_as_the_whole_polygon_does() {
        // Along every direction of the cone the nearest side, which limits the polygon, is kept.
        for (k_total, sides) in [(2, 4), (4, 16), (8, 16), (3, 7), (12, 8)] {
            for k in 0..k_total {
                let (lo, hi) = sector_edges(k, k_total);
                let kept = bounding_sides(lo, hi, sides);
                assert!(
                    kept.len() < sides as usize || k_total <= 2,
                    "{k_total} {sides}"
                );
                for j in 0..=100 {
                    let th = lo + (hi - lo) * f64::from(j) / 100.0;
                    let extent = |normals: &mut dyn Iterator<Item = f64>| {
                        normals
                            .map(|phi| (th - phi).cos())
                            .filter(|c| *c > 1e-12)
                            .map(|c| 1.0 / c)
                            .fold(f64::INFINITY, f64::min)
                    };
                    let all = extent(
                        &mut (1..=sides)
                            .map(|n| std::f64::consts::TAU * f64::from(n) / f64::from(sides)),
                    );
                    let some = extent(&mut kept.iter().copied());
                    assert!((all - some).abs() < 1e-12, "K {k_total} N {sides} θ {th}");
                }
            }
        }
    }
}
