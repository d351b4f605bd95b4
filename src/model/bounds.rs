//! Bounds every feasible trajectory obeys, before and after arrival, from the start state and
//! the limits alone. They become column bounds and the big-M of every relaxed row, so no
//! blanket constant is needed.
//!
//! Per axis, with v̄ = v_max / cos(π/N) and ū = u_max / cos(π/N) the largest component inside
//! the N-gons: |v_t − v_0| ≤ t·ū·Δt and |v_t| ≤ v̄; and since the dynamics give
//! r_{t+1} = r_t + (v_t + v_{t+1})·Δt/2 exactly, the position interval grows by the mean of
//! the two velocity intervals times Δt.

use crate::scenario::Scenario;

/// An interval [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// The largest distance from `p` to a point of the interval.
    pub fn max_distance_from(&self, p: f64) -> f64 {
        (self.hi - p).max(p - self.lo).max(0.0)
    }
}

/// Reachable intervals of position and velocity per axis and step t = 0..=T.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// x_t.
    pub x: Vec<Interval>,
    /// y_t.
    pub y: Vec<Interval>,
    /// vx_t (km/s).
    pub vx: Vec<Interval>,
    /// vy_t (km/s).
    pub vy: Vec<Interval>,
}

impl Reach {
    /// The reachable intervals of a validated scenario.
    pub fn of(s: &Scenario) -> Reach {
        let horizon = s.time.horizon_steps as usize;
        let dt = s.time.dt_s;
        let v_bar = s.vehicle.v_component_bound_kms();
        let u_bar = s.vehicle.u_component_bound_kms2();
        let v0 = s.mission.start_velocity_kms();
        let axis = |p0: f64, v0: f64| {
            let mut pos = vec![Interval { lo: p0, hi: p0 }];
            let mut vel = vec![Interval { lo: v0, hi: v0 }];
            for t in 1..=horizon {
                let spread = t as f64 * u_bar * dt;
                let v = Interval {
                    lo: (v0 - spread).max(-v_bar).min(v0),
                    hi: (v0 + spread).min(v_bar).max(v0),
                };
                let (pv, pp) = (vel[t - 1], pos[t - 1]);
                pos.push(Interval {
                    lo: pp.lo + (pv.lo + v.lo) * dt / 2.0,
                    hi: pp.hi + (pv.hi + v.hi) * dt / 2.0,
                });
                vel.push(v);
            }
            (pos, vel)
        };
        let (x, vx) = axis(s.mission.start_km[0], v0[0]);
        let (y, vy) = axis(s.mission.start_km[1], v0[1]);
        Reach { x, y, vx, vy }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_rest_the_bounds_follow_the_closed_form_until_the_speed_limit() {
        let s = Scenario::paper_fig6();
        let r = Reach::of(&s);
        let (dt, u, v) = (
            s.time.dt_s,
            s.vehicle.u_component_bound_kms2(),
            s.vehicle.v_component_bound_kms(),
        );
        // While |v| < v̄: x_t − x_0 ≤ ū Δt² t² / 2 (constant acceleration from rest).
        let t = 1.0;
        assert!((r.x[1].hi - (-4.0 + u * dt * dt * t * t / 2.0)).abs() < 1e-12);
        assert!((r.vx[1].hi - u * dt).abs() < 1e-15);
        // Far out the speed saturates and the interval grows by v̄ Δt per step.
        let n = r.x.len() - 1;
        assert!((r.x[n].hi - r.x[n - 1].hi - v * dt).abs() < 1e-12);
        assert!((r.vx[n].lo + v).abs() < 1e-15);
    }
}
