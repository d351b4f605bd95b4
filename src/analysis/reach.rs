//! Bounds every feasible trajectory obeys, before and after arrival, from the start state and
//! the limits alone. They become column bounds and the big-M of every relaxed row, so no
//! blanket constant is needed.
//!
//! Per axis, with [v_lo, v_hi] and [u_lo, u_hi] the range of a component inside the N-gons
//! (their support functions; v_max exactly along a face normal, up to v_max / cos(π/N) at a
//! vertex): v_t ∈ [v_0 + t·u_lo·Δt, v_0 + t·u_hi·Δt] ∩ [v_lo, v_hi]; and since the dynamics give
//! r_{t+1} = r_t + (v_t + v_{t+1})·Δt/2 exactly, the position interval grows by the mean of
//! the two velocity intervals times Δt.
//!
//! The same recurrence holds for the component along any unit direction n, with the
//! polygons' supports along ±n: the **bands** do it along the speed polygon's other face
//! normals (45° among them on the usual 16-gon), where the 1-D reach equals the axes'. The
//! boxes alone let a diagonal course start √2 times too far (the box corner); with the
//! bands the reachable set is a polygon with the box's reach in every face direction.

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

/// Reachable intervals of position and velocity per axis and step t = 0..=T, and of the
/// position's component along further directions.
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
    /// n·r_t along the speed polygon's other face normals (the box alone lets a diagonal
    /// course start up to √2 times as far as it can: from rest at the paper's limits, 0.33 km
    /// after two steps).
    pub bands: Vec<Band>,
}

/// The reachable intervals of the components along one unit direction n, per step.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The direction n = (cos θ, sin θ).
    pub normal: [f64; 2],
    /// n·r_t (km).
    pub pos: Vec<Interval>,
    /// n·v_t (km/s).
    pub vel: Vec<Interval>,
}

impl Band {
    /// Whether the box [x0, x1] × [y0, y1] holds a point whose component at step t lies in
    /// the band, with `slack` km to spare.
    pub fn meets_box(&self, t: usize, x: [f64; 2], y: [f64; 2], slack: f64) -> bool {
        let [nx, ny] = self.normal;
        let centre = nx * (x[0] + x[1]) / 2.0 + ny * (y[0] + y[1]) / 2.0;
        let half = (nx.abs() * (x[1] - x[0]) + ny.abs() * (y[1] - y[0])) / 2.0;
        let band = self.pos[t.min(self.pos.len() - 1)];
        centre - half <= band.hi + slack && centre + half >= band.lo - slack
    }
}

/// Most directions besides the axes (a many-sided polygon gets every k-th face normal).
const MAX_BANDS: usize = 8;

/// The reachable intervals of one component from p0, v0 over `horizon` steps, the velocity
/// component in `v_range` and the control component in `u_range`.
fn along(
    horizon: usize,
    dt: f64,
    p0: f64,
    v0: f64,
    v_range: [f64; 2],
    u_range: [f64; 2],
) -> (Vec<Interval>, Vec<Interval>) {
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
    // Step 0 is the start itself; later steps get the rounding slack.
    let widen = |v: Vec<Interval>| -> Vec<Interval> {
        v.into_iter()
            .enumerate()
            .map(|(t, i)| if t == 0 { i } else { i.widened() })
            .collect()
    };
    (widen(pos), widen(vel))
}

/// The speed polygon's face normals θ_n = 2πn/N taken modulo π, without the axes (which
/// the boxes cover), at most [`MAX_BANDS`] of them.
fn band_angles(sides: u32) -> Vec<f64> {
    let half_turns: Vec<f64> = (0..sides)
        .map(|k| std::f64::consts::TAU * f64::from(k) / f64::from(sides))
        .map(|a| a.rem_euclid(std::f64::consts::PI))
        .collect();
    let mut angles: Vec<f64> = Vec::new();
    for a in half_turns {
        let near = |b: f64| (a - b).abs() < 1e-9 || (a - b).abs() > std::f64::consts::PI - 1e-9;
        let axis = near(0.0) || near(std::f64::consts::FRAC_PI_2);
        if !axis && !angles.iter().any(|&b| near(b)) {
            angles.push(a);
        }
    }
    angles.sort_by(f64::total_cmp);
    let every = angles.len().div_ceil(MAX_BANDS).max(1);
    angles.into_iter().step_by(every).collect()
}

impl Reach {
    /// The reachable intervals of a validated scenario.
    pub fn of(s: &Scenario) -> Reach {
        let horizon = s.time.horizon_steps as usize;
        let dt = s.time.dt_s;
        let v_box = s.vehicle.velocity_box_kms();
        let u_box = s.vehicle.control_box_kms2();
        let v0 = s.mission.start_velocity_kms();
        let p0 = s.mission.start_km;
        let (x, vx) = along(horizon, dt, p0[0], v0[0], v_box[0], u_box[0]);
        let (y, vy) = along(horizon, dt, p0[1], v0[1], v_box[1], u_box[1]);
        let bands = band_angles(s.vehicle.polygon_sides)
            .into_iter()
            .map(|theta| {
                let n = [theta.cos(), theta.sin()];
                let back = theta + std::f64::consts::PI;
                let v_range = [
                    -s.vehicle.velocity_support_kms(back),
                    s.vehicle.velocity_support_kms(theta),
                ];
                let u_range = [
                    -s.vehicle.control_support_kms2(back),
                    s.vehicle.control_support_kms2(theta),
                ];
                let (pos, vel) = along(
                    horizon,
                    dt,
                    n[0] * p0[0] + n[1] * p0[1],
                    n[0] * v0[0] + n[1] * v0[1],
                    v_range,
                    u_range,
                );
                Band {
                    normal: n,
                    pos,
                    vel,
                }
            })
            .collect();
        Reach {
            x,
            y,
            vx,
            vy,
            bands,
        }
    }

    /// The intervals of steps 0..=horizon only.
    pub fn truncated(mut self, horizon: usize) -> Reach {
        for v in [&mut self.x, &mut self.y, &mut self.vx, &mut self.vy] {
            v.truncate(horizon + 1);
        }
        for band in &mut self.bands {
            band.pos.truncate(horizon + 1);
            band.vel.truncate(horizon + 1);
        }
        self
    }

    /// Whether the box [x0, x1] × [y0, y1] meets the reachable set of step t (the axes'
    /// intervals and every band), with `slack` km to spare.
    pub fn meets_box(&self, t: usize, x: [f64; 2], y: [f64; 2], slack: f64) -> bool {
        let (rx, ry) = (
            self.x[t.min(self.x.len() - 1)],
            self.y[t.min(self.y.len() - 1)],
        );
        x[0] <= rx.hi + slack
            && x[1] >= rx.lo - slack
            && y[0] <= ry.hi + slack
            && y[1] >= ry.lo - slack
            && self.bands.iter().all(|b| b.meets_box(t, x, y, slack))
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
    /// by what can still reach the target box in the remaining steps. Per axis (and band),
    /// since r_{t*} − r_t = Σ_{s=t}^{t*−1} (v_s + v_{s+1})·Δt/2 with v_s in its forward
    /// interval, x_t ∈ [x_f − tol − Σ hi, x_f + tol − Σ lo]. `None` when some step's box is
    /// empty. `forward` is the scenario's [`Reach::of`].
    pub fn toward_arrival(s: &Scenario, forward: &Reach, arrival: usize) -> Option<Reach> {
        let dt = s.time.dt_s;
        let tol = s.mission.target_tolerance_km;
        // `target` ± `tol` is the target box's range along the component, `region` the
        // region's.
        let axis = |pos: &[Interval], vel: &[Interval], target: f64, tol: f64, region: [f64; 2]| {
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
        let [xf, yf] = s.mission.target_km;
        let x = axis(&forward.x, &forward.vx, xf, tol, s.region.x_km);
        let y = axis(&forward.y, &forward.vy, yf, tol, s.region.y_km);
        let bands: Vec<Band> = forward
            .bands
            .iter()
            .map(|b| {
                let [nx, ny] = b.normal;
                let (rx, ry) = (s.region.x_km, s.region.y_km);
                let ends = |pick: fn(f64, f64) -> f64| {
                    pick(nx * rx[0], nx * rx[1]) + pick(ny * ry[0], ny * ry[1])
                };
                Band {
                    normal: b.normal,
                    pos: axis(
                        &b.pos,
                        &b.vel,
                        nx * xf + ny * yf,
                        tol * (nx.abs() + ny.abs()),
                        [ends(f64::min), ends(f64::max)],
                    ),
                    vel: b.vel[..=arrival].to_vec(),
                }
            })
            .collect();
        let empty = x.iter().chain(&y).any(Interval::is_empty)
            || bands.iter().any(|b| b.pos.iter().any(Interval::is_empty));
        if empty {
            return None;
        }
        Some(Reach {
            x,
            y,
            vx: forward.vx[..=arrival].to_vec(),
            vy: forward.vy[..=arrival].to_vec(),
            bands,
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

    /// A trajectory from the scenario's start whose controls come from `control(t, v)` (a
    /// wish, scaled down until the velocity stays in the speed polygon), as positions and
    /// velocities per step.
    fn fly(s: &Scenario, mut control: impl FnMut(usize) -> [f64; 2]) -> Vec<([f64; 2], [f64; 2])> {
        let (dt, normals) = (s.time.dt_s, s.vehicle.polygon_directions());
        let (v_apothem, u_apothem) = (
            s.vehicle.speed_apothem_kms(),
            s.vehicle.accel_apothem_kms2(),
        );
        let inside = |p: [f64; 2], apothem: f64| {
            normals
                .iter()
                .all(|&(c, sn)| c * p[0] + sn * p[1] <= apothem * (1.0 + 1e-12))
        };
        let (mut r, mut v) = (s.mission.start_km, s.mission.start_velocity_kms());
        let mut out = vec![(r, v)];
        for t in 0..s.time.horizon_steps as usize {
            let mut u = control(t);
            assert!(inside(u, u_apothem), "a control outside its polygon");
            let next = |u: [f64; 2]| [v[0] + u[0] * dt, v[1] + u[1] * dt];
            while !inside(next(u), v_apothem) {
                u = [u[0] * 0.9, u[1] * 0.9];
                if u[0].abs() + u[1].abs() < 1e-15 {
                    u = [0.0, 0.0];
                    break;
                }
            }
            let w = next(u);
            r = [
                r[0] + (v[0] + w[0]) * dt / 2.0,
                r[1] + (v[1] + w[1]) * dt / 2.0,
            ];
            v = w;
            out.push((r, v));
        }
        out
    }

    /// Every band holds every trajectory: random controls, and full acceleration held in one
    /// direction (which rides on a band's edge when that direction is its normal).
    #[test]
    fn the_bands_hold_random_and_extreme_trajectories() {
        let mut s = Scenario::paper_fig6();
        s.mission.start_velocity_kmh = [60.0, -30.0];
        let reach = Reach::of(&s);
        assert_eq!(
            reach.bands.len(),
            6,
            "N = 16: eight normals modulo π, less the axes"
        );
        let u = s.vehicle.accel_apothem_kms2();
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut touched = 0;
        for k in 0..400 {
            let fixed = std::f64::consts::TAU * uniform();
            let trajectory = fly(&s, |_| {
                let (a, m) = if k % 2 == 0 {
                    (std::f64::consts::TAU * uniform(), u * uniform().sqrt())
                } else {
                    (fixed, u)
                };
                [m * a.cos(), m * a.sin()]
            });
            for (t, &(r, v)) in trajectory.iter().enumerate() {
                assert!(
                    reach.meets_box(t, [r[0]; 2], [r[1]; 2], 0.0),
                    "trajectory {k}, step {t}"
                );
                for b in &reach.bands {
                    let (p, w) = (
                        b.normal[0] * r[0] + b.normal[1] * r[1],
                        b.normal[0] * v[0] + b.normal[1] * v[1],
                    );
                    let (bp, bv) = (b.pos[t], b.vel[t]);
                    assert!(
                        bv.lo <= w && w <= bv.hi,
                        "velocity, trajectory {k}, step {t}"
                    );
                    assert!(
                        bp.lo <= p && p <= bp.hi,
                        "position, trajectory {k}, step {t}"
                    );
                    if (p - bp.hi).abs() < 1e-6 || (p - bp.lo).abs() < 1e-6 {
                        touched += 1;
                    }
                }
            }
        }
        assert!(
            touched > 0,
            "no trajectory reached a band's edge: the bands may be loose"
        );
    }

    /// From rest on the paper's 16-gons, 45° is a face normal: the band along it has the axes'
    /// reach, so the box's corner (√2 times as far) is cut off, and a course at full
    /// acceleration along the diagonal reaches the band's edge.
    #[test]
    fn the_diagonal_band_cuts_the_box_corner() {
        let s = Scenario::paper_fig6();
        let reach = Reach::of(&s);
        let diagonal = reach
            .bands
            .iter()
            .find(|b| (b.normal[0] - b.normal[1]).abs() < 1e-12)
            .expect("a band along 45°");
        let [x0, y0] = s.mission.start_km;
        let along0 = diagonal.normal[0] * x0 + diagonal.normal[1] * y0;
        for t in 1..=4 {
            let reach_x = reach.x[t].hi - x0;
            assert!(
                (diagonal.pos[t].hi - along0 - reach_x).abs() < 1e-6,
                "step {t}"
            );
            let corner = [reach.x[t].hi, reach.y[t].hi];
            assert!(
                !reach.meets_box(t, [corner[0]; 2], [corner[1]; 2], 1e-6),
                "step {t}"
            );
        }
        let u = s.vehicle.accel_apothem_kms2();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let course = fly(&s, |_| [u * h, u * h]);
        for (t, &(r, _)) in course.iter().enumerate().take(6) {
            let p = diagonal.normal[0] * r[0] + diagonal.normal[1] * r[1];
            assert!(
                (p - diagonal.pos[t].hi).abs() < 1e-6,
                "step {t}: {p} against {:?}",
                diagonal.pos[t]
            );
        }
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
