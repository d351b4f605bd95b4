//! Probability of detection and the risk function the MILP linearises.
//!
//! # From per-look probabilities to a sum the MILP can carry
//!
//! Each radar r takes one look per time step (independent looks; docs/model.md's steps t = 1..arrival,
//! the start state not counted, as for the exposure). Its probability of detection at step t is
//! P_D,r(t) = P_D,r(RCS_r(t), R_r(t)) from its model: the radar equation with Swerling I
//! ([`super::radar_equation`]) or a table ([`super::table::PdTable`]). The vehicle escapes step t
//! with probability Π_r (1 − P_D,r(t)) = 1 − p_t and the whole mission with Π_t (1 − p_t), so
//!
//! ```text
//! P_detect = 1 − Π_t (1 − p_t),    −ln(1 − P_detect) = Σ_t g_t,   g_t = −ln(1 − p_t) = Σ_r −ln(1 − P_D,r(t)).
//! ```
//!
//! g adds over steps *and* over radars, exactly as D does, so it goes through the same cell
//! fitting and exposure rows: with P_D models the function fitted per cell is the **rate**
//! ρ = g / Δt (per second), and the MILP's exposure e_t ≥ Δt·ρ_L(t) is the linearised g_t.
//! The exposure is then dimensionless ("nepers of non-detection"), the true exposure is
//! −ln(1 − P_detect), and `objective.detection_probability_max = p` is the budget
//! Σ_t e_t ≤ −ln(1 − p) (with a conservative fit a guaranteed bound: P_detect ≤ p).
//!
//! **Coexistence with the ellipsoid D:** a scenario has either D (no P_D model: the paper's
//! model, unchanged) or g (every radar has a P_D model). Mixing is rejected when the scenario
//! is read: D is a risk density in the paper's arbitrary scale and cannot be added to a
//! probability. The JSON's `detection_probability` is `null` with D.
//!
//! P_D is capped at 1 − 1e-9 inside g (g ≤ 20.7 per look) so that a table entry of exactly 1
//! stays finite; the reported P_detect uses the uncapped probabilities.
//!
//! # The vehicle's signature and the angles
//!
//! The vehicle flies level along its velocity v at height h above the radar; the line of sight
//! from the vehicle to the radar is s = (x_R − x, y_R − y, −h). In the vehicle frame:
//! - **azimuth** θ = atan2(s_y, s_x) − atan2(v_y, v_x) in degrees, [0, 360): 0 = the nose,
//!   90 = the left side, 180 = the tail, counter-clockwise seen from above;
//! - **elevation** φ = −atan(h / |ρ|) in degrees, in [−90, 0): −90 = straight below.
//!
//! The RCS is either the ellipsoid's, RCS = rcs_broadside_m2 · √(sin²β + (b/a)² cos²β) with
//! cos²β = (ρ·v)² / (R²|v|²) as in D (so the radar-equation SNR is proportional to D), or the
//! tabulated T_RCS(θ, φ). At |v| = 0 the heading is undefined: the ellipsoid takes sin²β = 1
//! as docs/model.md does, the table θ = 90° (broadside).

use std::sync::Arc;

use super::detection::DetectionModel;
use super::radar_equation::RadarEquation;
use super::table::{PdTable, RcsTable};
use crate::scenario::{RadarModelKind, Scenario};

/// Largest P_D used inside g = −ln(1 − P_D): keeps g finite (≤ 20.7) where a table says 1.
pub const PD_CAP: f64 = 1.0 - 1e-9;

/// A risk function of position (km) and velocity (any unit: only the direction counts),
/// fitted per cell by the plane fits.
pub trait RiskModel {
    /// The value: D, or the rate g/Δt per second with P_D models.
    fn value(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64;

    /// The probability of being detected in one step at this state, where the model has P_D.
    fn step_probability(&self, _x_km: f64, _y_km: f64, _vx: f64, _vy: f64) -> Option<f64> {
        None
    }

    /// True when [`RiskModel::step_probability`] gives a probability.
    fn has_probability(&self) -> bool {
        false
    }

    /// A model that bounds this one from above at every heading over the box of positions,
    /// smooth enough for the conservative fit's bound between samples, where this one is not
    /// (terrain masking: the unmasked model at the box's least |h|); `None`: this one.
    fn upper_proxy(&self, _x_km: [f64; 2], _y_km: [f64; 2]) -> Option<RiskFunction> {
        None
    }

    /// A model on or below this one at every position, altitude and velocity of the cell,
    /// with a proven box bound, where this one has none (terrain masking:
    /// [`super::masked::LowerProxy`]); `None`: this one. The optimistic fit is fitted to it.
    fn lower_proxy(&self, _x_km: [f64; 2], _y_km: [f64; 2]) -> Option<super::masked::LowerProxy> {
        None
    }

    /// A proven lower bound of the value over a closed box of positions (km) and the given
    /// velocities, where the model has one ([`super::optimistic`]); `None` otherwise.
    fn lower_bound(
        &self,
        _x_km: [f64; 2],
        _y_km: [f64; 2],
        _headings: super::optimistic::Headings,
    ) -> Option<f64> {
        None
    }
}

impl RiskModel for DetectionModel {
    fn value(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        self.d(x_km, y_km, vx, vy)
    }

    fn upper_proxy(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<RiskFunction> {
        self.unmasked_upper(x_km, y_km).map(RiskFunction::Ellipsoid)
    }

    fn lower_proxy(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<super::masked::LowerProxy> {
        self.terrain.as_ref()?;
        super::masked::LowerProxy::of(&RiskFunction::Ellipsoid(self.clone()), x_km, y_km)
    }

    fn lower_bound(
        &self,
        x_km: [f64; 2],
        y_km: [f64; 2],
        headings: super::optimistic::Headings,
    ) -> Option<f64> {
        // Masked: no bound is proven between samples (a shadow may fall between them).
        if self.terrain.is_some() {
            return None;
        }
        Some(super::optimistic::detection_lower_bound(
            self, x_km, y_km, headings,
        ))
    }
}

/// The vehicle's radar cross-section as a function of the line of sight.
#[derive(Debug, Clone, PartialEq)]
pub enum Signature {
    /// The paper's ellipsoid: broadside RCS in m² and axis ratio b/a.
    Ellipsoid {
        /// RCS seen broadside (β = 90°), m².
        broadside_m2: f64,
        /// b/a: nose-on over broadside.
        axis_ratio: f64,
    },
    /// A tabulated T_RCS(azimuth, elevation).
    Table(Arc<RcsTable>),
}

/// A P_D model of one radar.
#[derive(Debug, Clone, PartialEq)]
pub enum PdModel {
    /// Radar equation and Swerling I.
    RadarEquation(RadarEquation),
    /// A tabulated P_D(RCS, R).
    Table(Arc<PdTable>),
}

/// A radar with a P_D model.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilityRadar {
    /// Ground position x, km.
    pub x_km: f64,
    /// Ground position y, km.
    pub y_km: f64,
    /// Height of the vehicle above the radar, km.
    pub h_km: f64,
    /// Its P_D model.
    pub pd: PdModel,
}

/// Radars with P_D models and the vehicle's signature.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbabilityModel {
    /// The radars.
    pub radars: Vec<ProbabilityRadar>,
    /// The vehicle's RCS.
    pub signature: Signature,
    /// Step length Δt in seconds (one look per radar per step).
    pub dt_s: f64,
    /// The terrain, where the scenario has one: each radar's h comes from the heights, and a
    /// masked radar's look is its floor, P_D at zero signal (its false-alarm probability).
    pub terrain: Option<Arc<crate::terrain::Terrain>>,
}

impl Signature {
    /// RCS in m² seen by a radar at offset (rx, ry) = vehicle − radar, h below, with velocity v.
    pub fn rcs_m2(&self, rx: f64, ry: f64, h: f64, vx: f64, vy: f64) -> f64 {
        let speed_sq = vx * vx + vy * vy;
        match self {
            Signature::Ellipsoid {
                broadside_m2,
                axis_ratio,
            } => {
                let range_sq = rx * rx + ry * ry + h * h;
                let cos_sq = if speed_sq > 0.0 {
                    let dot = rx * vx + ry * vy;
                    (dot * dot / (range_sq * speed_sq)).min(1.0)
                } else {
                    0.0
                };
                broadside_m2 * ((1.0 - cos_sq) + axis_ratio * axis_ratio * cos_sq).sqrt()
            }
            Signature::Table(t) => {
                let (az, el) = angles_deg(rx, ry, h, vx, vy);
                t.rcs_m2(az, el)
            }
        }
    }
}

/// Azimuth and elevation in degrees of the radar seen from the vehicle (module docs), for a
/// vehicle at offset (rx, ry) = vehicle − radar, h above it, flying along v.
pub fn angles_deg(rx: f64, ry: f64, h: f64, vx: f64, vy: f64) -> (f64, f64) {
    let elevation = -h.atan2(rx.hypot(ry)).to_degrees();
    let azimuth = if vx * vx + vy * vy > 0.0 {
        ((-ry).atan2(-rx) - vy.atan2(vx))
            .to_degrees()
            .rem_euclid(360.0)
    } else {
        90.0
    };
    (azimuth, elevation)
}

/// Every radar of a model with its radar equation ([`ProbabilityModel::ellipsoid_equations`]).
pub(crate) type EquationRadars<'a> = Vec<(&'a ProbabilityRadar, &'a RadarEquation)>;

impl ProbabilityModel {
    /// The closed form the proofs and gradients need: the ellipsoid's (broadside RCS m², b/a)
    /// and every radar's radar equation, in the radars' order; `None` where the signature or a
    /// radar is tabulated.
    pub(crate) fn ellipsoid_equations(&self) -> Option<((f64, f64), EquationRadars<'_>)> {
        let Signature::Ellipsoid {
            broadside_m2,
            axis_ratio,
        } = &self.signature
        else {
            return None;
        };
        let radars = self
            .radars
            .iter()
            .map(|r| match &r.pd {
                PdModel::RadarEquation(eq) => Some((r, eq)),
                PdModel::Table(_) => None,
            })
            .collect::<Option<Vec<_>>>()?;
        Some(((*broadside_m2, *axis_ratio), radars))
    }

    /// P_D of radar `r` for the vehicle at (x, y) with velocity v.
    pub fn look(&self, r: &ProbabilityRadar, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        self.look_at(r, r.h_km, x_km, y_km, vx, vy)
    }

    /// P_D of radar `r` for the vehicle h km above it at (x, y) with velocity v.
    pub(crate) fn look_at(
        &self,
        r: &ProbabilityRadar,
        h: f64,
        x_km: f64,
        y_km: f64,
        vx: f64,
        vy: f64,
    ) -> f64 {
        let (rx, ry) = (x_km - r.x_km, y_km - r.y_km);
        let rcs = self.signature.rcs_m2(rx, ry, h, vx, vy);
        let range = (rx * rx + ry * ry + h * h).sqrt();
        match &r.pd {
            PdModel::RadarEquation(m) => m.pd(rcs, range),
            PdModel::Table(t) => t.pd(rcs, range),
        }
    }

    /// P_D of radar i at the state, the terrain's masking and heights included.
    pub fn look_terrain(&self, i: usize, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        let r = &self.radars[i];
        match &self.terrain {
            None => self.look_at(r, r.h_km, x_km, y_km, vx, vy),
            Some(t) => match t.sight(i, x_km, y_km) {
                Some(h) => self.look_at(r, h, x_km, y_km, vx, vy),
                // No echo: the detector's floor, P_D at zero signal.
                None => super::masked::floor_pd(r),
            },
        }
    }

    /// The model without its terrain, each radar's h the one of least |h| over the box
    /// (see `DetectionModel::unmasked_upper`; with the ellipsoid signature the SNR is
    /// proportional to D, so the same bound holds). `None` without terrain.
    pub fn unmasked_upper(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<ProbabilityModel> {
        let t = self.terrain.as_ref()?;
        Some(ProbabilityModel {
            radars: self
                .radars
                .iter()
                .enumerate()
                .map(|(i, r)| ProbabilityRadar {
                    h_km: super::detection::least_abs(t.height_range_km(i, x_km, y_km)),
                    ..r.clone()
                })
                .collect(),
            signature: self.signature.clone(),
            dt_s: self.dt_s,
            terrain: None,
        })
    }

    /// g = Σ_r −ln(1 − min(P_D,r, [`PD_CAP`])) for one step.
    pub fn g(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        (0..self.radars.len())
            .map(|i| -(-self.look_terrain(i, x_km, y_km, vx, vy).min(PD_CAP)).ln_1p())
            .sum()
    }

    /// p = 1 − Π_r (1 − P_D,r) for one step.
    pub fn p(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        1.0 - (0..self.radars.len())
            .map(|i| 1.0 - self.look_terrain(i, x_km, y_km, vx, vy))
            .product::<f64>()
    }
}

/// The risk function of a scenario: the paper's D, or the detection rate g/Δt.
#[derive(Debug, Clone, PartialEq)]
pub enum RiskFunction {
    /// D summed over radars (docs/model.md), no probability.
    Ellipsoid(DetectionModel),
    /// Radars with P_D models; the value is g/Δt per second.
    Probability(ProbabilityModel),
}

/// The risk function at every state of a trajectory: with `altitude_mode = "layers"` the one
/// at the state's own altitude (`Trajectory::alt_m`, [`Scenario::at_altitude`]), otherwise
/// the scenario's at every state.
#[derive(Debug, Clone)]
pub struct StepRisk {
    /// The distinct functions.
    functions: Vec<RiskFunction>,
    /// Per state, the index of its function.
    index: Vec<usize>,
}

impl StepRisk {
    /// The functions of `tr`'s states. With layers and no altitudes on the trajectory, the
    /// scenario's own (its lowest layer; the verifier reports the missing altitudes).
    pub fn of(s: &Scenario, tr: &crate::trajectory::Trajectory) -> StepRisk {
        let layered = s.layer_count().is_some();
        match tr.alt_m.as_ref().filter(|_| layered) {
            None => StepRisk {
                functions: vec![RiskFunction::from_scenario(s)],
                index: vec![0; tr.states.len()],
            },
            Some(alt) => {
                let mut seen: Vec<u64> = Vec::new();
                let mut functions = Vec::new();
                let index = (0..tr.states.len())
                    .map(|t| {
                        let z = alt.get(t).copied().unwrap_or(f64::NAN);
                        match seen.iter().position(|&b| b == z.to_bits()) {
                            Some(i) => i,
                            None => {
                                seen.push(z.to_bits());
                                functions.push(RiskFunction::from_scenario(&s.at_altitude(z)));
                                functions.len() - 1
                            }
                        }
                    })
                    .collect();
                StepRisk { functions, index }
            }
        }
    }

    /// The function at state t.
    pub fn at(&self, t: usize) -> &RiskFunction {
        &self.functions[self.index[t]]
    }
}

impl RiskFunction {
    /// The risk function of a validated scenario (tables loaded when it was read).
    ///
    /// # Panics
    ///
    /// When a table the scenario names was not loaded: a scenario built in code that names
    /// tables must be read through [`Scenario::from_toml_str`] or [`Scenario::from_file`].
    pub fn from_scenario(s: &Scenario) -> RiskFunction {
        if !s.detection.has_probability() {
            return RiskFunction::Ellipsoid(DetectionModel::from_scenario(s));
        }
        let loaded = s.detection.loaded.as_deref();
        let signature = match &s.detection.rcs_table {
            Some(_) => Signature::Table(Arc::new(
                loaded
                    .and_then(|l| l.rcs.clone())
                    .expect("detection.rcs_table was loaded when the scenario was read"),
            )),
            None => Signature::Ellipsoid {
                broadside_m2: s.detection.rcs_broadside_m2,
                axis_ratio: s.vehicle.rcs_axis_ratio,
            },
        };
        let radars = s
            .radars
            .iter()
            .zip(&s.detection.radars)
            .enumerate()
            .map(|(i, (radar, m))| ProbabilityRadar {
                x_km: radar.position_km[0],
                y_km: radar.position_km[1],
                h_km: s.vehicle.altitude_km - radar.elevation_km,
                pd: match m.model {
                    RadarModelKind::Table => PdModel::Table(Arc::new(
                        loaded.and_then(|l| l.pd.get(i).cloned().flatten()).expect(
                            "detection.radars[i].pd_table was loaded when the scenario was read",
                        ),
                    )),
                    _ => PdModel::RadarEquation(RadarEquation::from_db(
                        m.snr_ref_db.unwrap_or(0.0),
                        m.range_ref_km.unwrap_or(1.0),
                        m.rcs_ref_m2.unwrap_or(1.0),
                        m.p_fa.unwrap_or(0.5),
                    )),
                },
            })
            .collect();
        RiskFunction::Probability(ProbabilityModel {
            radars,
            signature,
            dt_s: s.time.dt_s,
            terrain: s.terrain.as_ref().and_then(|t| t.loaded.clone()),
        })
    }

    /// The largest value over 360 one-degree headings at a position (for heat maps).
    pub fn worst_heading(&self, x_km: f64, y_km: f64) -> f64 {
        (0..360)
            .map(|deg| {
                let th = f64::from(deg).to_radians();
                self.value(x_km, y_km, th.cos(), th.sin())
            })
            .fold(0.0, f64::max)
    }
}

impl RiskModel for RiskFunction {
    fn value(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> f64 {
        match self {
            RiskFunction::Ellipsoid(m) => m.d(x_km, y_km, vx, vy),
            RiskFunction::Probability(m) => m.g(x_km, y_km, vx, vy) / m.dt_s,
        }
    }

    fn step_probability(&self, x_km: f64, y_km: f64, vx: f64, vy: f64) -> Option<f64> {
        match self {
            RiskFunction::Ellipsoid(_) => None,
            RiskFunction::Probability(m) => Some(m.p(x_km, y_km, vx, vy)),
        }
    }

    /// True when the value is the detection rate g/Δt (every radar has a P_D model).
    fn has_probability(&self) -> bool {
        matches!(self, RiskFunction::Probability(_))
    }

    fn lower_bound(
        &self,
        x_km: [f64; 2],
        y_km: [f64; 2],
        headings: super::optimistic::Headings,
    ) -> Option<f64> {
        match self {
            RiskFunction::Ellipsoid(m) => m.lower_bound(x_km, y_km, headings),
            RiskFunction::Probability(m) if m.terrain.is_some() => None,
            RiskFunction::Probability(m) => {
                super::optimistic::probability_lower_bound(m, x_km, y_km, headings)
            }
        }
    }

    fn lower_proxy(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<super::masked::LowerProxy> {
        super::masked::LowerProxy::of(self, x_km, y_km)
    }

    fn upper_proxy(&self, x_km: [f64; 2], y_km: [f64; 2]) -> Option<RiskFunction> {
        match self {
            RiskFunction::Ellipsoid(m) => m.upper_proxy(x_km, y_km),
            RiskFunction::Probability(m) => {
                m.unmasked_upper(x_km, y_km).map(RiskFunction::Probability)
            }
        }
    }
}

/// Mission probability of detection 1 − Π_t (1 − p_t) over per-step probabilities.
pub fn mission_probability(step_probabilities: impl IntoIterator<Item = f64>) -> f64 {
    1.0 - step_probabilities
        .into_iter()
        .map(|p| 1.0 - p)
        .product::<f64>()
}

/// The additive exposure g = −ln(1 − p) of a detection probability p.
pub fn exposure_of_probability(p: f64) -> f64 {
    -(-p).ln_1p()
}

/// The detection probability p = 1 − e^(−g) of an additive exposure g.
pub fn probability_of_exposure(g: f64) -> f64 {
    -(-g).exp_m1()
}

/// The exposure budget a scenario's `detection_probability_max` p stands for, −ln(1 − p),
/// combined with `exposure_budget` (the smaller binds).
pub fn effective_exposure_budget(s: &Scenario) -> Option<f64> {
    let from_p = s
        .objective
        .detection_probability_max
        .map(exposure_of_probability);
    match (s.objective.exposure_budget, from_p) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(signature: Signature, h: f64) -> ProbabilityModel {
        ProbabilityModel {
            radars: vec![ProbabilityRadar {
                x_km: 0.0,
                y_km: 0.0,
                h_km: h,
                pd: PdModel::RadarEquation(RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6)),
            }],
            signature,
            dt_s: 20.0,
            terrain: None,
        }
    }

    #[test]
    fn angles_in_the_vehicle_frame() {
        // Vehicle east of the radar flying west: the radar is ahead (azimuth 0).
        let (az, el) = angles_deg(5.0, 0.0, 5.0, -1.0, 0.0);
        assert!(az.abs() < 1e-12 && (el + 45.0).abs() < 1e-12, "{az} {el}");
        // Flying north: the radar (west) is on the left, 90°.
        let (az, _) = angles_deg(5.0, 0.0, 1.0, 0.0, 1.0);
        assert!((az - 90.0).abs() < 1e-12, "{az}");
        // Flying east: behind, 180°; flying south: on the right, 270°.
        assert!((angles_deg(5.0, 0.0, 1.0, 1.0, 0.0).0 - 180.0).abs() < 1e-12);
        assert!((angles_deg(5.0, 0.0, 1.0, 0.0, -1.0).0 - 270.0).abs() < 1e-12);
        // Straight above: −90°.
        assert!((angles_deg(0.0, 0.0, 1.0, 1.0, 0.0).1 + 90.0).abs() < 1e-12);
    }

    #[test]
    fn ellipsoid_signature_makes_snr_proportional_to_d() {
        let sig = Signature::Ellipsoid {
            broadside_m2: 1.0,
            axis_ratio: 0.5,
        };
        let d = DetectionModel {
            radars: vec![super::super::RadarSite {
                x_km: 0.0,
                y_km: 0.0,
                h_km: 2.0,
                sigma: 1.0,
            }],
            axis_ratio: 0.5,
            terrain: None,
        };
        let eq = RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6);
        for (x, y, vx, vy) in [
            (3.0, 1.0, 1.0, 0.2),
            (-1.0, 0.5, 0.0, 1.0),
            (0.0, 0.0, 1.0, 1.0),
        ] {
            let r = (x * x + y * y + 4.0_f64).sqrt();
            let snr = eq.snr(sig.rcs_m2(x, y, 2.0, vx, vy), r);
            let ratio = snr / d.d(x, y, vx, vy);
            assert!((ratio / (eq.snr_ref * 1e4) - 1.0).abs() < 1e-12, "{ratio}");
        }
    }

    #[test]
    fn g_is_minus_log_of_escape_and_adds_over_radars() {
        let mut m = model(
            Signature::Ellipsoid {
                broadside_m2: 1.0,
                axis_ratio: 0.5,
            },
            1.0,
        );
        let (x, y, vx, vy) = (8.0, 3.0, 0.02, 0.01);
        let p = m.p(x, y, vx, vy);
        assert!((m.g(x, y, vx, vy) - (-(1.0 - p).ln())).abs() < 1e-12);
        let single = m.g(x, y, vx, vy);
        m.radars.push(m.radars[0].clone());
        assert!((m.g(x, y, vx, vy) - 2.0 * single).abs() < 1e-12);
        assert!((m.p(x, y, vx, vy) - (1.0 - (1.0 - p) * (1.0 - p))).abs() < 1e-12);
        // Close in P_D → 1 (capped in g), far out → P_FA.
        m.radars.pop();
        assert!(m.p(0.0, 0.0, 1.0, 0.0) > 0.9999);
        assert!(m.g(0.0, 0.0, 1.0, 0.0) <= -(1.0 - PD_CAP).ln() + 1e-9);
        assert!((m.p(1e4, 0.0, 1.0, 0.0) - 1e-6).abs() < 1e-10);
    }

    #[test]
    fn mission_probability_multiplies_escapes() {
        let p = mission_probability([0.1, 0.2, 0.0]);
        assert!((p - (1.0 - 0.9 * 0.8)).abs() < 1e-15);
        let g: f64 = [0.1_f64, 0.2, 0.0].iter().map(|p| -(1.0 - p).ln()).sum();
        assert!((1.0 - (-g).exp() - p).abs() < 1e-15);
    }
}
