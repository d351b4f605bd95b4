//! The exact detection function D of docs/model.md (the paper's Eqn 10 with its exponent fixed).
//!
//! For a radar at ground position (x_R, y_R), the vehicle h km above it, ρ = (x − x_R, y − y_R),
//! slant range R = √(|ρ|² + h²) and velocity v:
//!
//! ```text
//! cos²β = (ρ·v)² / (R² |v|²),   sin²β = 1 − cos²β,
//! D = σ · √(sin²β + (b/a)² cos²β) / R⁴
//! ```
//!
//! β is the angle between the line of sight and the (horizontal) velocity; at |v| = 0,
//! sin²β = 1. Several radars add.

use std::sync::Arc;

use crate::scenario::Scenario;
use crate::terrain::Terrain;

/// One radar as the detection function sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadarSite {
    /// Ground position x in km.
    pub x_km: f64,
    /// Ground position y in km.
    pub y_km: f64,
    /// Height of the vehicle above the radar in km (altitude − elevation), > 0.
    pub h_km: f64,
    /// Scale σ.
    pub sigma: f64,
}

/// D summed over radars for a vehicle of given axis ratio b/a.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionModel {
    /// The radars.
    pub radars: Vec<RadarSite>,
    /// Ellipsoid axis ratio b/a.
    pub axis_ratio: f64,
    /// The terrain, where the scenario has one: each radar's h then comes from the vehicle's
    /// and the antenna's heights, and a radar the ground masks adds nothing
    /// ([`crate::terrain`]).
    pub terrain: Option<Arc<Terrain>>,
}

impl DetectionModel {
    /// The model of a (validated) scenario.
    pub fn from_scenario(s: &Scenario) -> DetectionModel {
        DetectionModel {
            radars: s
                .radars
                .iter()
                .map(|r| RadarSite {
                    x_km: r.position_km[0],
                    y_km: r.position_km[1],
                    h_km: s.vehicle.altitude_km - r.elevation_km,
                    sigma: r.sigma,
                })
                .collect(),
            axis_ratio: s.vehicle.rcs_axis_ratio,
            terrain: s.terrain.as_ref().and_then(|t| t.loaded.clone()),
        }
    }

    /// Radar i as it sees a vehicle at (x, y): its site with the vehicle's height above the
    /// antenna, or `None` where the ground masks the vehicle.
    pub fn site_at(&self, i: usize, x_km: f64, y_km: f64) -> Option<RadarSite> {
        let r = self.radars[i];
        match &self.terrain {
            None => Some(r),
            Some(t) => t.sight(i, x_km, y_km).map(|h_km| RadarSite { h_km, ..r }),
        }
    }

    /// The model without its terrain, each radar's h the one of least |h| over the box of
    /// positions: where every aspect's D falls with |h| (the worst heading's σ·max(1, b/a)/R⁴
    /// does), its worst-heading envelope bounds the masked D from above on the box (used by
    /// the conservative fit, `risk::conservative`). `None` without terrain.
    pub fn unmasked_upper(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<DetectionModel> {
        let t = self.terrain.as_ref()?;
        Some(DetectionModel {
            radars: self
                .radars
                .iter()
                .enumerate()
                .map(|(i, r)| RadarSite {
                    h_km: least_abs(t.height_range_km(i, x_km, y_km)),
                    ..*r
                })
                .collect(),
            axis_ratio: self.axis_ratio,
            terrain: None,
        })
    }

    /// D at position (x, y) km with velocity (vx, vy) in any unit (only the direction counts).
    pub fn d(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        if self.terrain.is_none() {
            return self
                .radars
                .iter()
                .map(|r| single_radar(r, self.axis_ratio, x_km, y_km, vx, vy))
                .sum();
        }
        (0..self.radars.len())
            .filter_map(|i| self.site_at(i, x_km, y_km))
            .map(|r| single_radar(&r, self.axis_ratio, x_km, y_km, vx, vy))
            .sum()
    }

    /// The largest D over headings at a position, searched over 360 one-degree headings
    /// (for the heat maps; not used by the model).
    pub fn worst_heading(&self, x_km: f64, y_km: f64) -> f64 {
        (0..360)
            .map(|deg| {
                let th = f64::from(deg).to_radians();
                self.d(x_km, y_km, th.cos(), th.sin())
            })
            .fold(0.0, f64::max)
    }
}

/// The least |h| over an interval [lo, hi] of heights.
pub(crate) fn least_abs([lo, hi]: [f64; 2]) -> f64 {
    if lo <= 0.0 && hi >= 0.0 {
        0.0
    } else {
        lo.abs().min(hi.abs())
    }
}

pub(crate) fn single_radar(
    r: &RadarSite,
    axis_ratio: f64,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
) -> f64 {
    let (rx, ry) = (x - r.x_km, y - r.y_km);
    let range_sq = rx * rx + ry * ry + r.h_km * r.h_km;
    let speed_sq = vx * vx + vy * vy;
    let cos_sq = if speed_sq > 0.0 {
        let dot = rx * vx + ry * vy;
        (dot * dot / (range_sq * speed_sq)).min(1.0)
    } else {
        0.0
    };
    let sin_sq = 1.0 - cos_sq;
    r.sigma * (sin_sq + axis_ratio * axis_ratio * cos_sq).sqrt() / (range_sq * range_sq)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_radar(h: f64, ratio: f64) -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.0,
                y_km: 0.0,
                h_km: h,
                sigma: 1.0,
            }],
            axis_ratio: ratio,
            terrain: None,
        }
    }

    #[test]
    fn straight_above_at_ten_km_is_1e_minus_4() {
        let m = one_radar(10.0, 0.5);
        for th in [0.0_f64, 1.0, 2.5] {
            let d = m.d(0.0, 0.0, th.cos(), th.sin());
            assert!((d - 1e-4).abs() < 1e-16, "{d}");
        }
        assert!((m.d(0.0, 0.0, 0.0, 0.0) - 1e-4).abs() < 1e-16);
    }

    #[test]
    fn nose_on_over_broadside_is_the_axis_ratio() {
        // Far out, the line of sight is almost horizontal: β → 0 when flying radially.
        let m = one_radar(1e-6, 0.5);
        let nose = m.d(100.0, 0.0, -1.0, 0.0);
        let broad = m.d(100.0, 0.0, 0.0, 1.0);
        assert!((nose / broad - 0.5).abs() < 1e-9, "{}", nose / broad);
        // At altitude the exact ratio is √(sin²β + k² cos²β) with cos²β = ρ²/R².
        let m = one_radar(10.0, 0.5);
        let (x, h) = (10.0_f64, 10.0_f64);
        let cos_sq = x * x / (x * x + h * h);
        let expected = ((1.0 - cos_sq) + 0.25 * cos_sq).sqrt();
        let ratio = m.d(x, 0.0, 1.0, 0.0) / m.d(x, 0.0, 0.0, 1.0);
        assert!((ratio - expected).abs() < 1e-12);
    }

    #[test]
    fn symmetric_in_velocity_sign_and_rotation() {
        let m = one_radar(3.0, 0.3);
        let a = m.d(2.0, 1.0, 0.3, -0.7);
        assert!((a - m.d(2.0, 1.0, -0.3, 0.7)).abs() < 1e-18);
        // Rotating position and velocity together by 90° about the radar changes nothing.
        assert!((a - m.d(-1.0, 2.0, 0.7, 0.3)).abs() < 1e-15 * a.abs().max(1.0));
        // Mirror in x.
        assert!((a - m.d(-2.0, 1.0, -0.3, -0.7)).abs() < 1e-18);
    }

    #[test]
    fn radars_add() {
        let mut m = one_radar(10.0, 0.5);
        let single = m.d(1.0, 2.0, 1.0, 0.0);
        m.radars.push(m.radars[0]);
        assert!((m.d(1.0, 2.0, 1.0, 0.0) - 2.0 * single).abs() < 1e-18);
    }

    #[test]
    fn worst_heading_is_broadside_for_a_flat_ellipsoid() {
        let m = one_radar(2.0, 0.5);
        let broadside = m.d(3.0, 0.0, 0.0, 1.0);
        assert!((m.worst_heading(3.0, 0.0) - broadside).abs() < 1e-15);
    }
}
