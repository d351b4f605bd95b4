//! The built-in radar-equation detection model: signal-to-noise ratio from the radar equation,
//! probability of detection from the Swerling I fluctuation model.
//!
//! # Formulas
//!
//! The monostatic radar equation gives a received signal power proportional to RCS / R⁴
//! (Skolnik, *Introduction to Radar Systems*, 3rd ed., 2001, Eqn 1.6; Richards,
//! *Fundamentals of Radar Signal Processing*, 2005, Eqn 2.17). Everything else (transmitted
//! power, antenna gain, wavelength, losses, noise) is folded into one reference point: the
//! radar sees an RCS of `rcs_ref_m2` at a slant range of `range_ref_km` with an SNR of
//! `snr_ref_db`. Then
//!
//! ```text
//! SNR(RCS, R) = SNR_ref · (RCS / RCS_ref) · (R_ref / R)⁴,   SNR_ref = 10^(snr_ref_db / 10).
//! ```
//!
//! With a square-law detector, a threshold set for a false-alarm probability P_FA and a target
//! whose RCS fluctuates from scan to scan as a chi-square with two degrees of freedom
//! (Swerling I), the single-look probability of detection has the closed form
//!
//! ```text
//! P_D = exp(−V_T / (1 + SNR)),  P_FA = exp(−V_T)   ⇒   P_D = P_FA^(1 / (1 + SNR))
//! ```
//!
//! (Swerling, "Probability of detection for fluctuating targets", IRE Trans. IT-6, 1960;
//! Skolnik, §2.8; Richards, Eqn 6.51 with one pulse). Its limits: P_D → 1 as SNR → ∞ (close in)
//! and P_D → P_FA as SNR → 0 (far out), and P_D grows monotonically with SNR.

/// One radar's radar-equation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadarEquation {
    /// SNR at the reference point, linear (not dB).
    pub snr_ref: f64,
    /// Reference slant range, km.
    pub range_ref_km: f64,
    /// Reference RCS, m².
    pub rcs_ref_m2: f64,
    /// Probability of false alarm per look, in (0, 1).
    pub p_fa: f64,
}

impl RadarEquation {
    /// The model with its reference SNR given in dB.
    pub fn from_db(snr_ref_db: f64, range_ref_km: f64, rcs_ref_m2: f64, p_fa: f64) -> Self {
        RadarEquation {
            snr_ref: 10f64.powf(snr_ref_db / 10.0),
            range_ref_km,
            rcs_ref_m2,
            p_fa,
        }
    }

    /// The linear SNR of an RCS (m²) at a slant range (km).
    pub fn snr(&self, rcs_m2: f64, range_km: f64) -> f64 {
        let q = self.range_ref_km / range_km;
        self.snr_ref * (rcs_m2 / self.rcs_ref_m2) * (q * q) * (q * q)
    }

    /// P_D of one look (Swerling I).
    pub fn pd(&self, rcs_m2: f64, range_km: f64) -> f64 {
        swerling_one(self.p_fa, self.snr(rcs_m2, range_km))
    }
}

/// Swerling I single-look probability of detection, P_FA^(1/(1+SNR)).
pub fn swerling_one(p_fa: f64, snr: f64) -> f64 {
    (p_fa.ln() / (1.0 + snr)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radar() -> RadarEquation {
        RadarEquation::from_db(13.0, 10.0, 1.0, 1e-6)
    }

    #[test]
    fn snr_scales_as_rcs_over_r_to_the_fourth() {
        let r = radar();
        let at_ref = r.snr(1.0, 10.0);
        assert!((at_ref - 10f64.powf(1.3)).abs() < 1e-12);
        assert!((r.snr(2.0, 10.0) / at_ref - 2.0).abs() < 1e-12);
        assert!((r.snr(1.0, 20.0) / at_ref - 1.0 / 16.0).abs() < 1e-12);
    }

    #[test]
    fn pd_tends_to_one_close_in_and_to_p_fa_far_out() {
        let r = radar();
        assert!(r.pd(1.0, 0.01) > 1.0 - 1e-9, "{}", r.pd(1.0, 0.01));
        let far = r.pd(1.0, 1e4);
        assert!((far - 1e-6).abs() < 1e-12, "{far}");
        // Monotone in range and RCS.
        let mut last = 1.0;
        for k in 1..200 {
            let p = r.pd(1.0, 0.25 * f64::from(k));
            assert!(
                p < last && p > 1e-6,
                "range {} km: {p}",
                0.25 * f64::from(k)
            );
            last = p;
        }
        assert!(r.pd(2.0, 12.0) > r.pd(1.0, 12.0));
    }

    #[test]
    fn swerling_one_matches_hand_values() {
        // SNR = 0: P_D = P_FA. SNR = 1: √P_FA. SNR = 9: P_FA^0.1.
        assert!((swerling_one(1e-6, 0.0) - 1e-6).abs() < 1e-18);
        assert!((swerling_one(1e-6, 1.0) - 1e-3).abs() < 1e-15);
        assert!((swerling_one(1e-6, 9.0) - 10f64.powf(-0.6)).abs() < 1e-15);
    }
}
