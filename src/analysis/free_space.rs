//! Connectivity of the free space at the step length: a proof that no trajectory can reach the
//! target (or a waypoint) around the obstacles, or in fewer than a given number of steps.
//!
//! Between two samples the vehicle moves by (v_t + v_{t+1})·Δt/2, the mean of two velocities
//! inside the speed polygon, so by at most L = Δt·v_max / cos(π/N) (the polygon's
//! circumradius). Every sample before arrival lies in the region and outside every obstacle's
//! open interior. Cover the region with a grid of closed cells and call a cell *blocked* when
//! it lies inside one obstacle's open interior: a sample can never be in a blocked cell, and
//! two consecutive samples lie in cells at most L apart. So the fewest grid hops of length
//! ≤ L from the start's cell to a cell meeting the target's box is a lower bound on the
//! arrival step, and no hop path at all proves that the obstacles wall the start or the
//! target in. The bound ignores the acceleration limit and the start velocity (those are
//! in [`Reach`](super::reach::Reach)); it only ever under-estimates, so the proof is exact.
//! The obstacles are the model's: rectangles grown by `model.obstacle_margin_m`, polygon
//! zones (and their grown convex pieces); a cell wholly outside one side of a convex region
//! polygon, or wholly inside the outside of a non-convex one, is blocked too.

use std::collections::VecDeque;

use crate::scenario::Scenario;

/// Largest number of cells per axis (the grid is at most this squared).
pub(super) const MAX_CELLS_PER_AXIS: usize = 240;

/// The grid over the region with blocked cells and the hop stencil.
#[derive(Debug, Clone)]
pub struct FreeSpace {
    pub(super) x_breaks: Vec<f64>,
    pub(super) y_breaks: Vec<f64>,
    pub(super) blocked: Vec<bool>,
    /// Cell offsets (di, dj) whose closed cells are at most one step length apart.
    pub(super) stencil: Vec<(isize, isize)>,
}

/// Hop counts from a set of cells; `None` where no hop path reaches.
#[derive(Debug, Clone)]
pub struct Hops(Vec<Option<usize>>);

/// Why a stop cannot be reached, with the obstacles that wall it in.
#[derive(Debug, Clone, PartialEq)]
pub struct Walled {
    /// The dotted field of the stop that is cut off from the one before it, or the start.
    pub field: String,
    /// True when the start's side is the enclosed one (its hop component is the smaller).
    pub start_side_enclosed: bool,
    /// Indices of the obstacles bordering the enclosed component.
    pub obstacles: Vec<usize>,
}

impl FreeSpace {
    /// The grid of a validated scenario: cells of about a quarter step, as long as the grid
    /// stays small (a hop may span up to L plus two cell diagonals, so finer cells give a
    /// tighter bound).
    pub fn of(s: &Scenario) -> FreeSpace {
        FreeSpace::with_resolution(s, 4.0, MAX_CELLS_PER_AXIS)
    }

    /// (nx, ny) of the grid [`FreeSpace::with_resolution`] builds, without building it.
    pub(super) fn cells_per_axis(s: &Scenario, per_step: f64, max_cells: usize) -> (usize, usize) {
        let step_km = s.time.dt_s * s.vehicle.v_component_bound_kms();
        let cells = |extent: f64| {
            let wanted = (per_step * extent / step_km).ceil();
            (wanted.max(1.0) as usize).min(max_cells.max(1))
        };
        (
            cells(s.region.x_km[1] - s.region.x_km[0]),
            cells(s.region.y_km[1] - s.region.y_km[0]),
        )
    }

    /// The grid with about `per_step` cells per step length along each axis, and at most
    /// `max_cells` per axis.
    pub fn with_resolution(s: &Scenario, per_step: f64, max_cells: usize) -> FreeSpace {
        let step_km = s.time.dt_s * s.vehicle.v_component_bound_kms();
        let [x0, x1] = s.region.x_km;
        let [y0, y1] = s.region.y_km;
        let (nx, ny) = FreeSpace::cells_per_axis(s, per_step, max_cells);
        let breaks = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
            (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .collect()
        };
        let x_breaks = breaks(x0, x1, nx);
        let y_breaks = breaks(y0, y1, ny);
        let mut blocked = vec![false; nx * ny];
        // What the model keeps the vehicle out of: the obstacles grown by the margin, the
        // zones' grown pieces, and the outside of a region polygon (convex: past one side;
        // not: inside its outside zone).
        let obstacles = s.avoided_obstacles();
        let margin = s.obstacle_margin_km();
        let pieces: Vec<_> = if margin > 0.0 {
            s.polygons
                .iter()
                .flat_map(|z| z.avoided_pieces(margin))
                .collect()
        } else {
            Vec::new()
        };
        let region_sides = s.region.polygon_sides();
        // A non-convex region: a cell wholly inside its (open) outside is blocked.
        let outside = s.region.outside_zone();
        for j in 0..ny {
            for i in 0..nx {
                let (cx, cy) = (
                    [x_breaks[i], x_breaks[i + 1]],
                    [y_breaks[j], y_breaks[j + 1]],
                );
                let corners = [
                    [cx[0], cy[0]],
                    [cx[1], cy[0]],
                    [cx[0], cy[1]],
                    [cx[1], cy[1]],
                ];
                blocked[j * nx + i] = obstacles.iter().any(|o| {
                    o.x_km[0] < cx[0] && cx[1] < o.x_km[1] && o.y_km[0] < cy[0] && cy[1] < o.y_km[1]
                }) || s.polygons.iter().any(|z| z.contains_box(cx, cy))
                    || outside.as_ref().is_some_and(|z| z.contains_box(cx, cy))
                    || pieces
                        .iter()
                        .any(|p| corners.iter().all(|&c| p.contains_strictly(c, 0.0)))
                    || region_sides.iter().any(|h| {
                        corners
                            .iter()
                            .all(|c| h.normal[0] * c[0] + h.normal[1] * c[1] > h.offset_km)
                    });
            }
        }
        let (hx, hy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
        // Closed cells di apart along x are (|di| − 1)·hx apart (0 for neighbours).
        let reach_x = (step_km / hx).floor() as isize + 1;
        let reach_y = (step_km / hy).floor() as isize + 1;
        let mut stencil = Vec::new();
        for dj in -reach_y..=reach_y {
            for di in -reach_x..=reach_x {
                let gx = (di.unsigned_abs().saturating_sub(1)) as f64 * hx;
                let gy = (dj.unsigned_abs().saturating_sub(1)) as f64 * hy;
                // The slack keeps the bound a bound under round-off.
                if gx.hypot(gy) <= step_km * (1.0 + 1e-9) && (di, dj) != (0, 0) {
                    stencil.push((di, dj));
                }
            }
        }
        FreeSpace {
            x_breaks,
            y_breaks,
            blocked,
            stencil,
        }
    }

    pub(super) fn nx(&self) -> usize {
        self.x_breaks.len() - 1
    }

    pub(super) fn ny(&self) -> usize {
        self.y_breaks.len() - 1
    }

    /// The cells whose closed boxes meet the box |r − p|∞ ≤ tol.
    pub fn cells_meeting(&self, p: [f64; 2], tol: f64) -> Vec<usize> {
        self.cells_in_box([p[0] - tol, p[0] + tol], [p[1] - tol, p[1] + tol])
    }

    /// The cells whose closed boxes meet the closed box x × y.
    pub fn cells_in_box(&self, x: [f64; 2], y: [f64; 2]) -> Vec<usize> {
        let (Some((i0, i1)), Some((j0, j1))) = (
            span(&self.x_breaks, x[0], x[1]),
            span(&self.y_breaks, y[0], y[1]),
        ) else {
            return Vec::new();
        };
        let nx = self.nx();
        (j0..=j1)
            .flat_map(|j| (i0..=i1).map(move |i| j * nx + i))
            .collect()
    }

    /// Fewest hops from any of `sources` to every cell, through free cells only. A blocked
    /// cell gets a count (it may be a goal that the arrival sample reaches) but is never
    /// left again.
    pub fn hops_from(&self, sources: &[usize]) -> Hops {
        let (nx, ny) = (self.nx() as isize, self.ny() as isize);
        let mut hops = vec![None; self.blocked.len()];
        let mut queue = VecDeque::new();
        for &c in sources {
            if hops[c].is_none() {
                hops[c] = Some(0);
                queue.push_back(c);
            }
        }
        while let Some(c) = queue.pop_front() {
            let here = hops[c].expect("queued cells have a count");
            if self.blocked[c] && here > 0 {
                continue;
            }
            let (i, j) = ((c % nx as usize) as isize, (c / nx as usize) as isize);
            for &(di, dj) in &self.stencil {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= nx || b >= ny {
                    continue;
                }
                let n = (b * nx + a) as usize;
                if hops[n].is_none() {
                    hops[n] = Some(here + 1);
                    queue.push_back(n);
                }
            }
        }
        Hops(hops)
    }

    /// The obstacles with a blocked cell within one hop of a cell that `hops` reaches.
    fn bordering(&self, s: &Scenario, hops: &Hops) -> Vec<usize> {
        let nx = self.nx() as isize;
        let ny = self.ny() as isize;
        let mut wall = vec![false; self.blocked.len()];
        for (c, h) in hops.0.iter().enumerate() {
            if h.is_none() || self.blocked[c] {
                continue;
            }
            let (i, j) = ((c as isize) % nx, (c as isize) / nx);
            for &(di, dj) in &self.stencil {
                let (a, b) = (i + di, j + dj);
                if a >= 0 && b >= 0 && a < nx && b < ny && self.blocked[(b * nx + a) as usize] {
                    wall[(b * nx + a) as usize] = true;
                }
            }
        }
        let mut out: Vec<usize> = Vec::new();
        for (c, _) in wall.iter().enumerate().filter(|(_, w)| **w) {
            let (i, j) = (c % self.nx(), c / self.nx());
            let (cx, cy) = (
                [self.x_breaks[i], self.x_breaks[i + 1]],
                [self.y_breaks[j], self.y_breaks[j + 1]],
            );
            for (k, o) in s.avoided_obstacles().iter().enumerate() {
                let inside = o.x_km[0] < cx[0]
                    && cx[1] < o.x_km[1]
                    && o.y_km[0] < cy[0]
                    && cy[1] < o.y_km[1];
                if inside && !out.contains(&k) {
                    out.push(k);
                }
            }
        }
        out.sort_unstable();
        out
    }
}

/// The indices [first, last] of the intervals between `breaks` that meet [lo, hi].
pub(super) fn span(breaks: &[f64], lo: f64, hi: f64) -> Option<(usize, usize)> {
    let m = breaks.len() - 1;
    let first = (0..m).find(|&i| breaks[i + 1] >= lo)?;
    let last = (0..m).rev().find(|&i| breaks[i] <= hi)?;
    (first <= last).then_some((first, last))
}

impl Hops {
    /// The fewest hops to any of `cells`.
    pub fn least_to(&self, cells: &[usize]) -> Option<usize> {
        cells.iter().filter_map(|&c| self.0[c]).min()
    }

    fn reached(&self) -> usize {
        self.0.iter().filter(|h| h.is_some()).count()
    }
}

/// A stop of the mission: the start, a waypoint or the target, as a box and its field name.
struct Stop {
    centre: [f64; 2],
    tolerance_km: f64,
    field: String,
}

fn stops(s: &Scenario) -> Vec<Stop> {
    let m = &s.mission;
    let mut out = vec![Stop {
        centre: m.start_km,
        tolerance_km: 0.0,
        field: "mission.start_km".into(),
    }];
    for (w, wp) in m.waypoints.iter().enumerate() {
        out.push(Stop {
            centre: wp.position_km,
            tolerance_km: wp.tolerance_km,
            field: format!("mission.waypoints[{w}]"),
        });
    }
    out.push(Stop {
        centre: m.target_km,
        tolerance_km: m.target_tolerance_km,
        field: "mission.target_km".into(),
    });
    out
}

/// The fewest steps any trajectory needs around the obstacles, start → waypoints in order →
/// target (a lower bound on the arrival step), or the stop that no trajectory can reach.
pub fn least_steps_around_obstacles(s: &Scenario) -> Result<usize, Walled> {
    let space = FreeSpace::of(s);
    let stops = stops(s);
    let mut total = 0usize;
    for pair in stops.windows(2) {
        let from = space.cells_meeting(pair[0].centre, pair[0].tolerance_km);
        let to = space.cells_meeting(pair[1].centre, pair[1].tolerance_km);
        let forward = space.hops_from(&from);
        match forward.least_to(&to) {
            Some(h) => total += h,
            None => {
                let backward = space.hops_from(&to);
                let start_side_enclosed = forward.reached() <= backward.reached();
                let enclosed = if start_side_enclosed {
                    &forward
                } else {
                    &backward
                };
                return Err(Walled {
                    field: if start_side_enclosed {
                        pair[0].field.clone()
                    } else {
                        pair[1].field.clone()
                    },
                    start_side_enclosed,
                    obstacles: space.bordering(s, enclosed),
                });
            }
        }
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Obstacle;

    /// The step length L the grid is built for, km.
    fn step_km(s: &Scenario) -> f64 {
        s.time.dt_s * s.vehicle.v_component_bound_kms()
    }

    /// A U-shaped region: the cells wholly in its notch are blocked, the bound sees the way
    /// round the notch (more steps than across the box), and stays below the optimum's 17.
    #[test]
    fn the_notch_of_a_u_shaped_region_is_blocked() {
        let s =
            Scenario::from_file(std::path::Path::new("benches/scenarios/region-u.toml")).unwrap();
        let space = FreeSpace::of(&s);
        let notch = space.cells_meeting([3.0, 3.25], 0.0);
        assert!(!notch.is_empty());
        assert!(notch.iter().all(|&c| space.blocked[c]));
        let arm = space.cells_meeting([1.0, 3.0], 0.0);
        assert!(arm.iter().all(|&c| !space.blocked[c]));
        let mut boxed = s.clone();
        boxed.region.polygon_km = None;
        let (u, across) = (
            least_steps_around_obstacles(&s).unwrap(),
            least_steps_around_obstacles(&boxed).unwrap(),
        );
        assert!(u > across && u <= 17, "{u} vs {across}");
    }

    fn open_field() -> Scenario {
        let mut s = Scenario::paper_fig6();
        s.obstacles.clear();
        s.mission.waypoints.clear();
        s
    }

    fn ring_around(s: &mut Scenario, p: [f64; 2], inner: f64, thickness: f64) {
        let (a, b) = (inner, inner + thickness);
        let rect = |x: [f64; 2], y: [f64; 2]| Obstacle {
            x_km: [p[0] + x[0], p[0] + x[1]],
            y_km: [p[1] + y[0], p[1] + y[1]],
        };
        // Four overlapping bars: no gap at the corners.
        s.obstacles = vec![
            rect([-b, b], [a, b]),
            rect([-b, b], [-b, -a]),
            rect([-b, -a], [-b, b]),
            rect([a, b], [-b, b]),
        ];
    }

    #[test]
    fn without_obstacles_the_bound_is_at_most_the_straight_line_steps() {
        let s = open_field();
        let steps = least_steps_around_obstacles(&s).expect("open field");
        let d = ((s.mission.target_km[0] - s.mission.start_km[0])
            .hypot(s.mission.target_km[1] - s.mission.start_km[1])
            - s.mission.target_tolerance_km)
            .max(0.0);
        let straight = (d / step_km(&s)).ceil() as usize;
        assert!(
            steps <= straight,
            "{steps} hops > {straight} straight steps"
        );
        // A hop spans at most L plus two cell diagonals (cells of a quarter step here).
        let width = s.region.x_km[1] - s.region.x_km[0];
        let height = s.region.y_km[1] - s.region.y_km[0];
        let cell = (width / (4.0 * width / step_km(&s)).ceil())
            .hypot(height / (4.0 * height / step_km(&s)).ceil())
            / std::f64::consts::SQRT_2;
        let longest_hop = step_km(&s) + 2.0 * std::f64::consts::SQRT_2 * cell;
        let floor = (d / longest_hop).floor() as usize;
        assert!(steps >= floor, "{steps} hops < {floor}");
    }

    #[test]
    fn a_thick_ring_around_the_start_walls_it_in() {
        let mut s = open_field();
        let step = step_km(&s);
        let start = s.mission.start_km;
        // Three steps thick: wider than a step even where the grid's cells overhang it.
        ring_around(&mut s, start, 0.5 * step, 3.0 * step);
        let walled = least_steps_around_obstacles(&s).expect_err("walled in");
        assert_eq!(walled.field, "mission.start_km");
        assert!(walled.start_side_enclosed);
        assert_eq!(walled.obstacles, vec![0, 1, 2, 3]);
    }

    #[test]
    fn a_ring_thinner_than_a_step_can_be_jumped_over() {
        // Samples only are kept out (no inter-step avoidance): a bar thinner than one step
        // does not wall anything in, and the check must not claim it does.
        let mut s = open_field();
        let step = step_km(&s);
        let start = s.mission.start_km;
        ring_around(&mut s, start, 0.5 * step, 0.4 * step);
        assert!(least_steps_around_obstacles(&s).is_ok());
    }

    #[test]
    fn a_wall_with_a_gap_forces_a_detour_and_raises_the_bound() {
        let mut s = open_field();
        let step = step_km(&s);
        let before = least_steps_around_obstacles(&s).unwrap();
        // A thick wall across the straight line, open only near the region's top edge.
        let [y0, y1] = s.region.y_km;
        let mid = [
            0.5 * (s.mission.start_km[0] + s.mission.target_km[0]),
            0.5 * (s.mission.start_km[1] + s.mission.target_km[1]),
        ];
        s.obstacles = vec![Obstacle {
            x_km: [mid[0] - 1.5 * step, mid[0] + 1.5 * step],
            y_km: [y0 - 1.0, y1 - 2.0 * step],
        }];
        let after = least_steps_around_obstacles(&s).unwrap();
        assert!(after > before, "{after} ≤ {before}");
    }
}
