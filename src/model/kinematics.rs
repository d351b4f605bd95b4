//! The vehicle's motion: state and control columns with their reachable bounds, the dynamics
//! (Eqn 1), v_{t+1} = v_t + u_t Δt, r_{t+1} = r_t + v_t Δt + ½ u_t Δt², and the N-gon limits
//! (Eqn 2) on v_t (t ≥ 1) and u_t, each row divided by its right-hand side.

use super::builder::Builder;
use crate::analysis::reach::Interval;

const NEG: f64 = f64::NEG_INFINITY;

impl Builder<'_> {
    pub(super) fn states_and_dynamics(&mut self) {
        let (h, dt) = (self.horizon, self.dt());
        let u_box = self.s.vehicle.control_box_kms2();
        let u_step = dt * dt;
        let tol = self.s.mission.target_tolerance_km;
        let target = self.s.mission.target_km;
        for t in 0..=h {
            let mut r = [self.reach.x[t], self.reach.y[t]];
            if self.fixed() && !self.opts.free_end && t == h {
                // Arrival at t*: the target box is the bound (Eqn 5 with λ_{t*} = 1).
                for (a, ra) in r.iter_mut().enumerate() {
                    *ra = ra.meet(Interval {
                        lo: target[a] - tol,
                        hi: target[a] + tol,
                    });
                }
            }
            let (rvx, rvy) = (self.reach.vx[t], self.reach.vy[t]);
            let x = self
                .milp
                .continuous(format!("x[t={t}]"), r[0].lo, r[0].hi.max(r[0].lo));
            let y = self
                .milp
                .continuous(format!("y[t={t}]"), r[1].lo, r[1].hi.max(r[1].lo));
            let vx = self
                .milp
                .continuous(format!("vx[t={t}]"), rvx.lo * dt, rvx.hi * dt);
            let vy = self
                .milp
                .continuous(format!("vy[t={t}]"), rvy.lo * dt, rvy.hi * dt);
            self.layout.x.push(x);
            self.layout.y.push(y);
            self.layout.vx.push(vx);
            self.layout.vy.push(vy);
        }
        for t in 0..h {
            let ux = self.milp.continuous(
                format!("ux[t={t}]"),
                u_box[0][0] * u_step,
                u_box[0][1] * u_step,
            );
            let uy = self.milp.continuous(
                format!("uy[t={t}]"),
                u_box[1][0] * u_step,
                u_box[1][1] * u_step,
            );
            self.layout.ux.push(ux);
            self.layout.uy.push(uy);
        }
        let l = self.layout.clone();
        for t in 0..h {
            for (axis, r, v, u) in [("x", &l.x, &l.vx, &l.ux), ("y", &l.y, &l.vy, &l.uy)] {
                self.milp.row(
                    format!("dynamics_v[t={t}][axis={axis}]"),
                    0.0,
                    vec![(v[t + 1], 1.0), (v[t], -1.0), (u[t], -1.0)],
                    0.0,
                );
                self.milp.row(
                    format!("dynamics_r[t={t}][axis={axis}]"),
                    0.0,
                    vec![(r[t + 1], 1.0), (r[t], -1.0), (v[t], -1.0), (u[t], -0.5)],
                    0.0,
                );
            }
        }
    }

    pub(super) fn limits(&mut self) {
        let h = self.horizon;
        let dt = self.dt();
        // Scaled so that the right-hand side is 1: the solver's absolute feasibility
        // tolerance then reads as a relative one on the limit.
        let v_step = self.s.vehicle.speed_apothem_kms() * dt;
        let u_step = self.s.vehicle.accel_apothem_kms2() * dt * dt;
        let dirs = self.s.vehicle.polygon_directions();
        for t in 1..=h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![
                    (self.layout.vx[t], c / v_step),
                    (self.layout.vy[t], sn / v_step),
                ];
                self.milp
                    .row(format!("speed[t={t}][n={}]", n + 1), NEG, terms, 1.0);
            }
        }
        for t in 0..h {
            for (n, (c, sn)) in dirs.iter().enumerate() {
                let terms = vec![
                    (self.layout.ux[t], c / u_step),
                    (self.layout.uy[t], sn / u_step),
                ];
                self.milp
                    .row(format!("accel[t={t}][n={}]", n + 1), NEG, terms, 1.0);
            }
        }
    }
}
