//! Bounds every feasible trajectory obeys, before and after arrival, from the start state and
//! the limits alone. They become column bounds and the big-M of every relaxed row, so no
//! blanket constant is needed.
//!
//! Per axis, with [v_lo, v_hi] and [u_lo, u_hi] the range of a component inside the N-gons
//! (their support functions; v_max exactly along a face normal, up to v_max / cos(π/N) at a
//! vertex): v_t ∈ [v_0 + t·u_lo·Δt, v_0 + t·u_hi·Δt] ∩ [v_lo, v_hi]; and since the dynamics give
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

/// Relative widening of every derived bound, so that round-off in the recurrences never
/// cuts off a point that lies exactly on a bound (e.g. a target reachable only at full
/// acceleration). At 1e-9 HiGHS's presolve declared such an exactly tight model infeasible
/// (a regression test in tests/feasible.rs flies one); 1e-7 (0.1 mm per km) leaves it room.
const ROUNDING_SLACK: f64 = 1e-7;

impl Interval {
    /// The interval grown by the rounding slack, relative to its magnitude.
    fn widened(self) -> Interval {
        let pad = |v: f64| ROUNDING_SLACK * (1.0 + v.abs());
        Interval {
            lo: self.lo - pad(self.lo),
            hi: self.hi + pad(self.hi),
        }
    }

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
        let v_box = s.vehicle.velocity_box_kms();
        let u_box = s.vehicle.control_box_kms2();
        let v0 = s.mission.start_velocity_kms();
        let axis = |p0: f64, v0: f64, v_range: [f64; 2], u_range: [f64; 2]| {
            let mut pos = vec![Interval { lo: p0, hi: p0 }];
            let mut vel = vec![Interval { lo: v0, hi: v0 }];
            for t in 1..=horizon {
                let steps = t as f64 * dt;
                // A valid start velocity lies in the polygon, so v_0 is inside [v_lo, v_hi].
                let v = Interval {
                    lo: (v0 + steps * u_range[0]).max(v_range[0]).min(v0),
                    hi: (v0 + steps * u_range[1]).min(v_range[1]).max(v0),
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
        let (x, vx) = axis(s.mission.start_km[0], v0[0], v_box[0], u_box[0]);
        let (y, vy) = axis(s.mission.start_km[1], v0[1], v_box[1], u_box[1]);
        // Step 0 is the start itself; later steps get the rounding slack.
        let widen = |v: Vec<Interval>| -> Vec<Interval> {
            v.into_iter()
                .enumerate()
                .map(|(t, i)| if t == 0 { i } else { i.widened() })
                .collect()
        };
        Reach {
            x: widen(x),
            y: widen(y),
            vx: widen(vx),
            vy: widen(vy),
        }
    }
}

impl Interval {
    /// The intersection; may be empty (lo > hi).
    pub fn meet(&self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    /// True when the interval holds no point.
    pub fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}

impl Reach {
    /// The states a trajectory can take when it arrives at step `arrival`, with every mission
    /// constraint binding up to it: the reachable set from the start, cut by the region and
    /// by what can still reach the target box in the remaining steps. Per axis, since
    /// r_{t*} − r_t = Σ_{s=t}^{t*−1} (v_s + v_{s+1})·Δt/2 with v_s in its forward interval,
    /// x_t ∈ [x_f − tol − Σ hi, x_f + tol − Σ lo]. `None` when some step's box is empty.
    /// `forward` is the scenario's [`Reach::of`].
    pub fn toward_arrival(s: &Scenario, forward: &Reach, arrival: usize) -> Option<Reach> {
        let dt = s.time.dt_s;
        let tol = s.mission.target_tolerance_km;
        let axis = |pos: &[Interval], vel: &[Interval], target: f64, region: [f64; 2]| {
            let mut out = vec![Interval { lo: 0.0, hi: 0.0 }; arrival + 1];
            let (mut sum_lo, mut sum_hi) = (0.0, 0.0);
            for t in (0..=arrival).rev() {
                if t < arrival {
                    sum_lo += (vel[t].lo + vel[t + 1].lo) * dt / 2.0;
                    sum_hi += (vel[t].hi + vel[t + 1].hi) * dt / 2.0;
                }
                let back = Interval {
                    lo: target - tol - sum_hi,
                    hi: target + tol - sum_lo,
                }
                .widened();
                let mut b = pos[t].meet(back);
                if t > 0 {
                    b = b.meet(Interval {
                        lo: region[0],
                        hi: region[1],
                    });
                }
                out[t] = b;
            }
            out
        };
        let x = axis(
            &forward.x,
            &forward.vx,
            s.mission.target_km[0],
            s.region.x_km,
        );
        let y = axis(
            &forward.y,
            &forward.vy,
            s.mission.target_km[1],
            s.region.y_km,
        );
        if x.iter().chain(&y).any(Interval::is_empty) {
            return None;
        }
        Some(Reach {
            x,
            y,
            vx: forward.vx[..=arrival].to_vec(),
            vy: forward.vy[..=arrival].to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_rest_the_bounds_follow_the_closed_form_until_the_speed_limit() {
        let s = Scenario::paper_fig6();
        let r = Reach::of(&s);
        // N = 16 has a face normal along ±x: the component bounds are u_max and v_max.
        let (dt, u, v) = (s.time.dt_s, s.vehicle.u_max_kms2(), s.vehicle.v_max_kms());
        // While |v| < v_max: x_t − x_0 ≤ u Δt² t² / 2 (constant acceleration from rest).
        let t = 1.0;
        assert!((r.x[1].hi - (-4.0 + u * dt * dt * t * t / 2.0)).abs() < 1e-6);
        assert!((r.vx[1].hi - u * dt).abs() < 1e-6);
        // Far out the speed saturates and the interval grows by v̄ Δt per step.
        let n = r.x.len() - 1;
        assert!((r.x[n].hi - r.x[n - 1].hi - v * dt).abs() < 1e-6);
        assert!((r.vx[n].lo + v).abs() < 1e-6);
    }

    #[test]
    fn polygon_component_ranges_follow_the_faces_and_vertices() {
        let mut s = Scenario::paper_fig6();
        s.vehicle.polygon_sides = 8;
        let [bx, by] = s.vehicle.velocity_box_kms();
        let v = s.vehicle.v_max_kms();
        // φ = 0, π/2, π, 3π/2 are face normals of the octagon: exactly v_max.
        for b in [bx[1], -bx[0], by[1], -by[0]] {
            assert!((b - v).abs() < 1e-15, "{b}");
        }
        s.vehicle.polygon_sides = 3;
        let [bx, _] = s.vehicle.velocity_box_kms();
        // Triangle with a face normal at 0 and a vertex at π: v_max and 2·v_max.
        assert!(
            (bx[1] - v).abs() < 1e-15 && (bx[0] + 2.0 * v).abs() < 1e-15,
            "{bx:?}"
        );
    }

    #[test]
    fn toward_arrival_pins_the_last_step_to_the_target_and_keeps_the_start() {
        let s = Scenario::paper_fig6();
        assert!(
            Reach::toward_arrival(&s, &Reach::of(&s), 5).is_none(),
            "7 km cannot be flown in 5 steps"
        );
        let r = Reach::toward_arrival(&s, &Reach::of(&s), 11).expect("11 steps reach the target");
        assert!((r.x[11].lo - 1.1).abs() < 1e-6 && (r.x[11].hi - 1.1).abs() < 1e-6);
        assert!((r.x[0].lo + 4.0).abs() < 1e-6 && (r.x[0].hi + 4.0).abs() < 1e-6);
        let forward = Reach::of(&s);
        for t in 0..=11 {
            assert!(r.x[t].lo >= forward.x[t].lo - 1e-12 && r.x[t].hi <= forward.x[t].hi + 1e-12);
        }
    }
}
