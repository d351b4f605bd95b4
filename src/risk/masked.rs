//! The lower proxy of the masked risk over a cell (issue #15): a smooth function that lies on
//! or below the masked risk at every position, altitude, heading and speed of the cell, to
//! which the optimistic fit ([`super::optimistic`]) fits its proven planes when the risk
//! function has terrain. The mirror image of [`super::RiskModel::upper_proxy`].
//!
//! # Construction
//!
//! The masked risk is a sum over radars, f = Σ_i f_i, of D_i (ellipsoid) or of the looks
//! g_i/Δt = −ln(1 − min(P_D,i, cap))/Δt (P_D models; g adds over radars as D does). Radar i
//! contributes
//!
//! - **its unmasked term**, where the whole cell is proven visible from it at every altitude
//!   the vehicle may fly there ([`crate::terrain::Terrain::box_visible`]: sight margins at a
//!   quadtree of points plus a proven Lipschitz bound of the margin in the position), taken
//!   at the least over the cell's heights |h| ∈ [h_lo, h_hi] above the antenna
//!   ([`crate::terrain::Terrain::height_range_km`]); everywhere in the cell its true term is
//!   the unmasked one at a height in that range, so at least this;
//! - **its floor** otherwise: 0 for D, the look at zero signal −ln(1 − P_FA)/Δt for the radar
//!   equation (Swerling I: P_D = P_FA^(1/(1+SNR)) ≥ P_FA). The true term is the floor where
//!   the radar is masked and its unmasked value, which is at least the floor, where not.
//!
//! Each term is at most the radar's true term, and the terms add, so the proxy lies below f.
//! (A cell straddling a shadow's edge gets the floor for that radar over the whole cell.)
//!
//! **The heights and the heading.** For one radar at fixed position and heading, with
//! u = |ρ|² + h² and c = (1 − k²)(ρ·v̂)² (k = b/a), D ∝ √(sin²β + k² cos²β)/R⁴ = √(u − c)/u^{5/2},
//! whose derivative in u has the sign of 5c − 4u: D rises and then falls with u, so its least
//! value over an interval of heights is at one of its ends — but *which* end depends on the
//! heading (nose-on at small k, D can rise with height), so neither end alone is a bound.
//! [`LowerProxy`]'s value takes the smaller of the two ends per state (the radar equation's
//! look is increasing in the SNR, which is proportional to D, so the same holds), and its
//! proven box bound ([`super::optimistic`]'s interval bound) takes cos²β's largest value at
//! the least |h|, its smallest at the largest |h|, and the range at the largest |h|: below
//! the term at every height of the interval, whatever the heading. The optimistic planes'
//! constants come from those box bounds only, so the planes lie below the proxy and hence
//! below the masked risk.

use super::detection::{DetectionModel, RadarSite, least_abs, single_radar};
use super::optimistic::{Headings, ROUND_OFF, look_lower_bound, radar_lower_bound};
use super::probability::{
    PD_CAP, PdModel, ProbabilityModel, ProbabilityRadar, RiskFunction, RiskModel,
};

/// What one radar contributes to a cell's lower proxy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Term {
    /// Proven visible over the whole cell: its unmasked term, least over the heights
    /// |h| from `h_km[0]` to `h_km[1]` above its antenna.
    Seen {
        /// The least and largest |h| over the cell, km.
        h_km: [f64; 2],
    },
    /// Not proven visible: its floor (0 for D, the false-alarm look for P_D models).
    Floor,
}

/// The lower proxy of a masked risk function over one cell (module docs).
#[derive(Debug, Clone)]
pub struct LowerProxy {
    /// The scenario's function (its terrain is not read here).
    function: RiskFunction,
    /// One term per radar.
    pub terms: Vec<Term>,
}

impl LowerProxy {
    /// The proxy of `function` over the cell x_km × y_km; `None` without terrain.
    pub fn of(function: &RiskFunction, x_km: [f64; 2], y_km: [f64; 2]) -> Option<LowerProxy> {
        let terrain = match function {
            RiskFunction::Ellipsoid(m) => m.terrain.as_ref(),
            RiskFunction::Probability(m) => m.terrain.as_ref(),
        }?;
        let terms = (0..terrain.antennas.len())
            .map(|i| {
                if terrain.box_visible(i, x_km, y_km) {
                    let [lo, hi] = terrain.height_range_km(i, x_km, y_km);
                    Term::Seen {
                        h_km: [least_abs([lo, hi]), lo.abs().max(hi.abs())],
                    }
                } else {
                    Term::Floor
                }
            })
            .collect();
        Some(LowerProxy {
            function: function.clone(),
            terms,
        })
    }

    /// The number of radars proven visible over the cell.
    pub fn seen(&self) -> usize {
        self.terms
            .iter()
            .filter(|t| matches!(t, Term::Seen { .. }))
            .count()
    }
}

/// D of radar r at the smaller of the two ends of a height interval (module docs).
fn least_d(r: &RadarSite, k: f64, h: [f64; 2], x: f64, y: f64, vx: f64, vy: f64) -> f64 {
    h.map(|h_km| single_radar(&RadarSite { h_km, ..*r }, k, x, y, vx, vy))
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// The look −ln(1 − min(P_D, cap)) of a radar at zero signal: its floor.
pub(crate) fn floor_look(r: &ProbabilityRadar) -> f64 {
    -(-floor_pd(r).min(PD_CAP)).ln_1p()
}

/// P_D at zero signal (the detector's false-alarm floor).
pub(crate) fn floor_pd(r: &ProbabilityRadar) -> f64 {
    match &r.pd {
        PdModel::RadarEquation(m) => m.pd(0.0, 1.0),
        PdModel::Table(t) => t.pd(0.0, 1.0),
    }
}

fn ellipsoid_value(m: &DetectionModel, terms: &[Term], x: f64, y: f64, vx: f64, vy: f64) -> f64 {
    m.radars
        .iter()
        .zip(terms)
        .map(|(r, t)| match t {
            Term::Seen { h_km } => least_d(r, m.axis_ratio, *h_km, x, y, vx, vy),
            Term::Floor => 0.0,
        })
        .sum()
}

fn probability_value(
    m: &ProbabilityModel,
    terms: &[Term],
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
) -> f64 {
    let g: f64 = m
        .radars
        .iter()
        .zip(terms)
        .map(|(r, t)| match t {
            Term::Seen { h_km } => h_km
                .map(|h| -(-m.look_at(r, h, x, y, vx, vy).min(PD_CAP)).ln_1p())
                .into_iter()
                .fold(f64::INFINITY, f64::min),
            Term::Floor => floor_look(r),
        })
        .sum();
    g / m.dt_s
}

impl RiskModel for LowerProxy {
    fn value(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        match &self.function {
            RiskFunction::Ellipsoid(m) => ellipsoid_value(m, &self.terms, x_km, y_km, vx, vy),
            RiskFunction::Probability(m) => probability_value(m, &self.terms, x_km, y_km, vx, vy),
        }
    }

    fn has_probability(&self) -> bool {
        self.function.has_probability()
    }

    fn lower_bound(&self, x_km: [f64; 2], y_km: [f64; 2], headings: Headings) -> Option<f64> {
        match &self.function {
            RiskFunction::Ellipsoid(m) => Some(
                ROUND_OFF
                    * m.radars
                        .iter()
                        .zip(&self.terms)
                        .map(|(r, t)| match t {
                            Term::Seen { h_km } => {
                                radar_lower_bound(r, m.axis_ratio, *h_km, x_km, y_km, headings)
                            }
                            Term::Floor => 0.0,
                        })
                        .sum::<f64>(),
            ),
            RiskFunction::Probability(m) => {
                let (signature, radars) = m.ellipsoid_equations()?;
                let g: f64 = radars
                    .into_iter()
                    .zip(&self.terms)
                    .map(|((r, eq), t)| match t {
                        Term::Seen { h_km } => {
                            look_lower_bound(r, eq, signature, *h_km, x_km, y_km, headings)
                        }
                        Term::Floor => floor_look(r),
                    })
                    .sum();
                Some(ROUND_OFF * g / m.dt_s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::risk::probability::Signature;

    fn radar(axis_ratio: f64) -> DetectionModel {
        DetectionModel {
            radars: vec![RadarSite {
                x_km: 0.0,
                y_km: 0.0,
                h_km: 0.0,
                sigma: 1.0,
            }],
            axis_ratio,
            terrain: None,
        }
    }

    #[test]
    fn a_kept_radar_is_below_its_d_at_every_height_of_the_range_and_heading() {
        // At a small axis ratio D can rise with height nose-on: neither end alone bounds it.
        for k in [0.1, 0.5, 1.5] {
            let m = radar(k);
            let h = [0.05, 0.35];
            let p = LowerProxy {
                function: RiskFunction::Ellipsoid(m.clone()),
                terms: vec![Term::Seen { h_km: h }],
            };
            let (bx, by) = ([0.5, 1.1], [-0.3, 0.4]);
            let mut rose = false;
            for i in 0..=12 {
                for j in 0..=12 {
                    let x = bx[0] + (bx[1] - bx[0]) * i as f64 / 12.0;
                    let y = by[0] + (by[1] - by[0]) * j as f64 / 12.0;
                    for a in 0..72 {
                        let th = std::f64::consts::TAU * a as f64 / 72.0;
                        let (vx, vy) = (th.cos(), th.sin());
                        let under = p.value(x, y, vx, vy);
                        let at = |hk: f64| {
                            single_radar(
                                &RadarSite {
                                    h_km: hk,
                                    ..m.radars[0]
                                },
                                k,
                                x,
                                y,
                                vx,
                                vy,
                            )
                        };
                        rose |= at(h[1]) > at(h[0]);
                        for n in 0..=40 {
                            let hk = h[0] + (h[1] - h[0]) * n as f64 / 40.0;
                            assert!(
                                under <= at(hk) * (1.0 + 1e-12),
                                "k {k} ({x}, {y}, {th}) h {hk}"
                            );
                        }
                    }
                }
            }
            // The proven box bound lies below the proxy on the box.
            let lb = p
                .lower_bound(bx, by, Headings::Within([0.0, std::f64::consts::TAU]))
                .unwrap();
            assert!(lb > 0.0 && lb <= p.value(bx[1], by[0], 1.0, 0.0));
            if k < 0.2 {
                assert!(rose, "k {k}: D should rise with height somewhere nose-on");
            }
        }
    }

    #[test]
    fn a_floored_radar_adds_nothing_to_d_and_its_false_alarm_look_with_p_d() {
        let m = radar(0.5);
        let p = LowerProxy {
            function: RiskFunction::Ellipsoid(m),
            terms: vec![Term::Floor],
        };
        assert!(p.value(1.0, 1.0, 1.0, 0.0).abs() < 1e-300);
        let pr = ProbabilityRadar {
            x_km: 0.0,
            y_km: 0.0,
            h_km: 0.5,
            pd: PdModel::RadarEquation(super::super::radar_equation::RadarEquation::from_db(
                13.0, 10.0, 1.0, 1e-6,
            )),
        };
        // Swerling I at zero signal: P_D = P_FA.
        assert!((floor_pd(&pr) - 1e-6).abs() < 1e-15);
        let pm = ProbabilityModel {
            radars: vec![pr],
            signature: Signature::Ellipsoid {
                broadside_m2: 1.0,
                axis_ratio: 0.5,
            },
            dt_s: 20.0,
            terrain: None,
        };
        let p = LowerProxy {
            function: RiskFunction::Probability(pm.clone()),
            terms: vec![Term::Floor],
        };
        let floor = -(-1e-6_f64).ln_1p() / 20.0;
        assert!((p.value(1.0, 1.0, 1.0, 0.0) - floor).abs() < 1e-18);
        // And the look at any signal is at least the floor.
        assert!(pm.g(3.0, 4.0, 1.0, 0.0) / 20.0 >= floor);
    }
}
