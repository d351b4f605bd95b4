//! Heading sectors (`risk.heading_sectors = K`): the risk per (cell, sector).
//!
//! D is even in the velocity, so a plane linear in (vx, vy) fitted honestly has no heading
//! term (docs/model.md): Eqn 11 cannot see the aspect angle. With K sectors the heading θ of the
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
//! between two sectors the velocity lies in both and the smaller offset counts, as the MILP
//! chooses.
//!
//! **At rest.** The exact D takes sin²β = 1 at |v| = 0 (docs/model.md): a vehicle at rest shows
//! its broadside, whatever the sector. So that no plan buys the nose-on offset by stopping,
//! with K ≥ 3 a velocity counts as moving in sector k only if its component along the
//! sector's centre is at least ρ = 5 % of v_max (c_k·v ≥ ρ), and a further choice, *at rest*,
//! holds the velocities with c_k·v ≤ ρ for every k (the K-gon of inscribed radius ρ round 0)
//! and carries the offset of D at v = 0 (the mean over the same 3 × 3 positions, ≥ 0). The
//! sector nearest to v's direction maximises c_k·v, so every velocity lies in a moving sector
//! or at rest. With K = 2 the sectors are half-planes, no linear row separates 0 from them, and
//! v = 0 lies in both (the smaller offset counts).

use super::Cell;
use super::probability::RiskModel;

/// The per-sector offsets of every cell.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingOffsets {
    /// K.
    pub sectors: usize,
    /// Δ_ik ≥ 0 of cell i and sector k is `offsets[i][k]`.
    pub offsets: Vec<Vec<f64>>,
    /// With K ≥ 3, the offset of cell i at rest is `rest_offsets[i]` (empty with K = 2).
    pub rest_offsets: Vec<f64>,
    /// ρ: the least component along its sector's centre of a velocity moving in that sector,
    /// km/s (0 with K = 2).
    pub rest_speed_kms: f64,
}

/// ρ as a fraction of v_max.
pub const REST_FRACTION: f64 = 0.05;

/// The unit centre direction of sector k of K.
pub fn sector_centre(k: usize, sectors: usize) -> (f64, f64) {
    let (lo, hi) = sector_edges(k, sectors);
    let c = (lo + hi) / 2.0;
    (c.cos(), c.sin())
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
    /// Fits the sector constants of every cell and folds the least one into its plane;
    /// `v_max_kms` sets ρ.
    pub fn fit<M: RiskModel + ?Sized>(
        model: &M,
        cells: &mut [Cell],
        sectors: usize,
        v_max_kms: f64,
    ) -> HeadingOffsets {
        let per_sector = 8;
        let positions = |cell: &Cell| {
            let mut p = Vec::with_capacity(9);
            for fx in [0.0, 0.5, 1.0] {
                for fy in [0.0, 0.5, 1.0] {
                    p.push((
                        cell.x_km[0] + fx * (cell.x_km[1] - cell.x_km[0]),
                        cell.y_km[0] + fy * (cell.y_km[1] - cell.y_km[0]),
                    ));
                }
            }
            p
        };
        let offsets: Vec<Vec<f64>> = cells
            .iter_mut()
            .map(|cell| {
                let raw: Vec<f64> = (0..sectors)
                    .map(|k| {
                        let (lo, hi) = sector_edges(k, sectors);
                        let mut sum = 0.0;
                        let mut n = 0.0;
                        for (x, y) in positions(cell) {
                            for j in 0..per_sector {
                                let f = (j as f64 + 0.5) / per_sector as f64;
                                let th = lo + f * (hi - lo);
                                let (vx, vy) = (th.cos(), th.sin());
                                sum += model.value(x, y, vx, vy) - cell.plane.eval(x, y, 0.0, 0.0);
                                n += 1.0;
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
        let with_rest = sectors >= 3;
        let rest_offsets = if with_rest {
            cells
                .iter()
                .map(|cell| {
                    let p = positions(cell);
                    let mean = p
                        .iter()
                        .map(|&(x, y)| {
                            model.value(x, y, 0.0, 0.0) - cell.plane.eval(x, y, 0.0, 0.0)
                        })
                        .sum::<f64>()
                        / p.len() as f64;
                    mean.max(0.0)
                })
                .collect()
        } else {
            Vec::new()
        };
        HeadingOffsets {
            sectors,
            offsets,
            rest_offsets,
            rest_speed_kms: if with_rest {
                REST_FRACTION * v_max_kms
            } else {
                0.0
            },
        }
    }

    /// True when the table has the choice "at rest" (K ≥ 3).
    pub fn has_rest(&self) -> bool {
        !self.rest_offsets.is_empty()
    }

    /// True when v moves in sector k: in its cone and, with K ≥ 3, c_k·v ≥ ρ (up to round-off).
    pub fn moves_in(&self, k: usize, vx: f64, vy: f64) -> bool {
        let (cx, cy) = sector_centre(k, self.sectors);
        let slack = 1e-7 * (vx.hypot(vy) + self.rest_speed_kms);
        in_sector(k, self.sectors, vx, vy)
            && (!self.has_rest() || cx * vx + cy * vy >= self.rest_speed_kms - slack)
    }

    /// True when v counts as at rest: K ≥ 3 and c_k·v ≤ ρ for every k (up to round-off).
    pub fn at_rest(&self, vx: f64, vy: f64) -> bool {
        let slack = 1e-7 * (vx.hypot(vy) + self.rest_speed_kms);
        self.has_rest()
            && (0..self.sectors).all(|k| {
                let (cx, cy) = sector_centre(k, self.sectors);
                cx * vx + cy * vy <= self.rest_speed_kms + slack
            })
    }

    /// Δ of cell i for velocity v: the least offset among the choices that hold v.
    pub fn offset(&self, i: usize, vx: f64, vy: f64) -> f64 {
        let moving = (0..self.sectors)
            .filter(|&k| self.moves_in(k, vx, vy))
            .map(|k| self.offsets[i][k]);
        let rest = self
            .at_rest(vx, vy)
            .then(|| self.rest_offsets[i])
            .into_iter();
        moving.chain(rest).fold(f64::INFINITY, f64::min)
    }

    /// The largest offset of cell i, at rest included.
    pub fn max_offset(&self, i: usize) -> f64 {
        let rest = self.rest_offsets.get(i).copied().unwrap_or(0.0);
        self.offsets[i].iter().copied().fold(rest, f64::max)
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
            // v = 0 is in every cone.
            assert!((0..k_total).all(|k| in_sector(k, k_total, 0.0, 0.0)));
        }
    }

    fn offsets(k_total: usize) -> HeadingOffsets {
        HeadingOffsets {
            sectors: k_total,
            offsets: vec![(0..k_total).map(|k| 1.0 + k as f64).collect()],
            rest_offsets: if k_total >= 3 { vec![10.0] } else { Vec::new() },
            rest_speed_kms: if k_total >= 3 { 0.005 } else { 0.0 },
        }
    }

    #[test]
    fn every_velocity_moves_in_a_sector_or_is_at_rest_and_rest_is_never_nose_on() {
        for k_total in [3, 4, 8, 12] {
            let h = offsets(k_total);
            // v = 0 only at rest: the rest offset, not the cheapest sector's.
            assert!(h.at_rest(0.0, 0.0));
            assert!((0..k_total).all(|k| !h.moves_in(k, 0.0, 0.0)));
            assert!((h.offset(0, 0.0, 0.0) - 10.0).abs() < 1e-12);
            for deg in 0..360 {
                let th = f64::from(deg).to_radians() + 0.003;
                for speed in [1e-4, 0.003, 0.00499, 0.00501, 0.0055, 0.01, 0.1] {
                    let (vx, vy) = (speed * th.cos(), speed * th.sin());
                    let moving = (0..k_total).filter(|&k| h.moves_in(k, vx, vy)).count();
                    assert!(
                        moving + usize::from(h.at_rest(vx, vy)) >= 1,
                        "K {k_total} {deg}° {speed}"
                    );
                    // Faster than ρ/cos(π/K): always moving; slower than ρ: always at rest.
                    let cos = (std::f64::consts::PI / k_total as f64).cos();
                    if speed > 0.005 / cos {
                        assert!(!h.at_rest(vx, vy) && moving >= 1);
                    }
                    if speed < 0.005 {
                        assert!(h.at_rest(vx, vy) && moving == 0);
                    }
                }
            }
        }
        // K = 2: no rest choice; v = 0 lies in both half-planes.
        let h = offsets(2);
        assert!(!h.at_rest(0.0, 0.0));
        assert!((h.offset(0, 0.0, 0.0) - 1.0).abs() < 1e-12);
    }
}
