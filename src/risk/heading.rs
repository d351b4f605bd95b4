//! Heading sectors (`risk.heading_sectors = K`): the risk per (cell, sector).
//!
//! D is even in the velocity, so a plane linear in (vx, vy) fitted honestly has no heading
//! term (MODEL.md): Eqn 11 cannot see the aspect angle. With K sectors the heading θ of the
//! velocity lies in one of K cones S_k = [θ_k − π/K, θ_k + π/K], θ_k = 2πk/K, and cell i
//! carries one plane per sector, sharing the slopes:
//!
//! ```text
//! D_L(x, y, v) = a_i·x + b_i·y + e_i + Δ_ik   for v ∈ S_k,   Δ_ik ≥ 0,
//! ```
//!
//! a_i, b_i from the canonical least-squares fit, e_i + Δ_ik the mean of D − a_i x − b_i y
//! over the cell's 3 × 3 positions × 8 headings spread over the sector (at the sector's
//! centre ± (j + ½)/8 of its width); the least sector's offset is folded into e_i so that
//! every Δ_ik ≥ 0 and the plane alone is a lower bound of D_L (the bounds of the decomposition
//! stay valid). `model/heading.rs` encodes the sector choice with binaries. On a boundary
//! between two sectors, and at v = 0, the velocity lies in both (all) and the smaller offset
//! counts, as the MILP chooses.

use super::Cell;
use super::probability::RiskModel;

/// The per-sector offsets of every cell.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingOffsets {
    /// K.
    pub sectors: usize,
    /// Δ_ik ≥ 0 of cell i and sector k is `offsets[i][k]`.
    pub offsets: Vec<Vec<f64>>,
}

/// The two edges (radians) of sector k of K: θ_k ∓ π/K.
pub fn sector_edges(k: usize, sectors: usize) -> (f64, f64) {
    let width = std::f64::consts::TAU / sectors as f64;
    let centre = width * k as f64;
    (centre - width / 2.0, centre + width / 2.0)
}

/// True when v lies in the (closed) cone of sector k, with a relative slack for round-off:
/// counter-clockwise of the lower edge and clockwise of the upper one.
pub fn in_sector(k: usize, sectors: usize, vx: f64, vy: f64) -> bool {
    let (lo, hi) = sector_edges(k, sectors);
    let slack = 1e-7 * vx.hypot(vy);
    let left_of = |phi: f64| -phi.sin() * vx + phi.cos() * vy;
    left_of(lo) >= -slack && left_of(hi) <= slack
}

impl HeadingOffsets {
    /// Fits the sector constants of every cell and folds the least one into its plane.
    pub fn fit<M: RiskModel + ?Sized>(
        model: &M,
        cells: &mut [Cell],
        sectors: usize,
    ) -> HeadingOffsets {
        let per_sector = 8;
        let offsets = cells
            .iter_mut()
            .map(|cell| {
                let raw: Vec<f64> = (0..sectors)
                    .map(|k| {
                        let (lo, hi) = sector_edges(k, sectors);
                        let mut sum = 0.0;
                        let mut n = 0.0;
                        for fx in [0.0, 0.5, 1.0] {
                            for fy in [0.0, 0.5, 1.0] {
                                let x = cell.x_km[0] + fx * (cell.x_km[1] - cell.x_km[0]);
                                let y = cell.y_km[0] + fy * (cell.y_km[1] - cell.y_km[0]);
                                for j in 0..per_sector {
                                    let f = (j as f64 + 0.5) / per_sector as f64;
                                    let th = lo + f * (hi - lo);
                                    let (vx, vy) = (th.cos(), th.sin());
                                    sum +=
                                        model.value(x, y, vx, vy) - cell.plane.eval(x, y, 0.0, 0.0);
                                    n += 1.0;
                                }
                            }
                        }
                        sum / n
                    })
                    .collect();
                let least = raw.iter().copied().fold(f64::INFINITY, f64::min);
                cell.plane.e += least;
                raw.iter().map(|r| r - least).collect()
            })
            .collect();
        HeadingOffsets { sectors, offsets }
    }

    /// Δ of cell i for velocity v: the least offset among the sectors that hold v.
    pub fn offset(&self, i: usize, vx: f64, vy: f64) -> f64 {
        (0..self.sectors)
            .filter(|&k| in_sector(k, self.sectors, vx, vy))
            .map(|k| self.offsets[i][k])
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest offset of cell i.
    pub fn max_offset(&self, i: usize) -> f64 {
        self.offsets[i].iter().copied().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_heading_is_in_a_sector_and_boundaries_in_two() {
        for k_total in [2, 3, 4, 8, 12] {
            for deg in 0..360 {
                let th = f64::from(deg).to_radians() + 0.01;
                let (vx, vy) = (th.cos(), th.sin());
                let n = (0..k_total)
                    .filter(|&k| in_sector(k, k_total, vx, vy))
                    .count();
                assert_eq!(n, 1, "K = {k_total}, {deg}°");
            }
            // The edge between sector 0 and 1.
            let (_, hi) = sector_edges(0, k_total);
            let (vx, vy) = (hi.cos(), hi.sin());
            assert!(in_sector(0, k_total, vx, vy) && in_sector(1 % k_total, k_total, vx, vy));
            // v = 0 is in every sector.
            assert!((0..k_total).all(|k| in_sector(k, k_total, 0.0, 0.0)));
        }
    }
}
