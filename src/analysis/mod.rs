//! Facts about a validated scenario that hold for every trajectory, computed before any model
//! is built and then read by the model builder, the search and the diagnosis: one
//! [`Analysis`] per scenario, passed by reference.
//!
//! - the reachable boxes of position and velocity per step (`reach.rs`), which give every
//!   column bound and big-M of the model;
//! - the fewest steps from the start through the waypoints to the target, in a straight line
//!   and around the obstacles over a grid of the free space (`free_space.rs`);
//! - lower bounds on the linearised exposure: per step from the boxes, and per arrival step
//!   from the cheapest path over a grid of the free space (`path_bounds.rs`, on the hop
//!   kernel of `hop_kernel.rs`);
//! - the quick infeasibility checks built on them, in words (`diagnose.rs`), with altitude
//!   layers also whether the ground walls the target off at every layer (`layer_reach.rs`);
//! - for receding-horizon planning, exit points and their cost-to-go over the visibility
//!   graph (`cost_to_go.rs`).
//!
//! Nothing here builds a MILP or calls a solver. The costlier facts (the free-space grid, the
//! grid-path bounds) are computed on first use and kept, so a caller that never asks pays
//! nothing and one that asks twice pays once.

pub(crate) mod cost_to_go;
pub(crate) mod diagnose;
mod free_space;
mod hop_kernel;
mod layer_reach;
pub(crate) mod path_bounds;
pub(crate) mod reach;

use std::sync::OnceLock;

use free_space::Walled;
use path_bounds::{GridLimits, PathBounds};
use reach::Reach;

use crate::risk::RiskTable;
use crate::scenario::Scenario;

/// The facts of one scenario and its fitted risk table (see the module docs).
#[derive(Debug)]
pub struct Analysis<'a> {
    scenario: &'a Scenario,
    table: &'a RiskTable,
    /// The boxes reachable from the start at every step t = 0..=T.
    reach: Reach,
    /// The arrival step's lower bound from reachability and the waypoint chain, with words.
    straight: OnceLock<(usize, String)>,
    /// The fewest steps around the obstacles, or the stop they wall in.
    around: OnceLock<Result<usize, Walled>>,
    /// The grid-path exposure bounds (`None`: too large a grid for the limits).
    path_bounds: OnceLock<Option<PathBounds>>,
    /// The same on the finer grid of [`GridLimits::FINE`] (`None`: no finer grid than
    /// `path_bounds`' within them).
    fine_path_bounds: OnceLock<Option<PathBounds>>,
    /// The table's guaranteed planes as a table of their own, where the cap is on them
    /// (`RiskTable::guaranteed`): what the budget pre-checks bound.
    cap_table: Option<RiskTable>,
    /// The grid-path bounds on the cap's planes (kept apart only with `cap_table`).
    cap_path_bounds: OnceLock<Option<PathBounds>>,
}

impl<'a> Analysis<'a> {
    /// The analysis of a validated scenario and its risk table (the reachable boxes at once,
    /// the rest when first asked for).
    pub fn of(scenario: &'a Scenario, table: &'a RiskTable) -> Analysis<'a> {
        Analysis {
            scenario,
            table,
            reach: Reach::of(scenario),
            straight: OnceLock::new(),
            around: OnceLock::new(),
            path_bounds: OnceLock::new(),
            fine_path_bounds: OnceLock::new(),
            cap_table: table.guaranteed.as_ref().map(|planes| RiskTable {
                cells: table
                    .cells
                    .iter()
                    .zip(planes)
                    .map(|(c, &plane)| crate::risk::Cell { plane, ..*c })
                    .collect(),
                heading: None,
                guaranteed: None,
                lower_planes: None,
                heading_cuts: None,
                layers: None,
                floor_risk: None,
                arrival_planes: Vec::new(),
                waypoint_planes: Vec::new(),
                ..table.clone()
            }),
            cap_path_bounds: OnceLock::new(),
        }
    }

    /// The planes the budget row sums: the guaranteed ones where the table has them, else the
    /// table's own.
    pub(crate) fn cap_table(&self) -> &RiskTable {
        self.cap_table.as_ref().unwrap_or(self.table)
    }

    /// True when the budget row sums planes other than the objective's.
    pub(crate) fn cap_on_own_planes(&self) -> bool {
        self.cap_table.is_some()
    }

    /// The grid-path bounds on the budget row's planes ([`Analysis::path_bounds`] when they
    /// are the objective's).
    pub(crate) fn cap_path_bounds(&self) -> Option<&PathBounds> {
        match &self.cap_table {
            None => self.path_bounds(),
            Some(cap) => self
                .cap_path_bounds
                .get_or_init(|| PathBounds::of(self.scenario, cap, &self.reach, GridLimits::QUICK))
                .as_ref(),
        }
    }

    /// A lower bound on the budget row's sum (Σ g_t, or Σ e_t when the cap is on the fit's
    /// planes) of every trajectory that arrives at step `arrival`: the boxes' least plane
    /// values, and the cheapest grid path where `with_paths`; `None` when no trajectory can
    /// arrive then (or no hop path reaches the target then).
    pub(crate) fn least_cap_exposure(&self, arrival: usize, with_paths: bool) -> Option<f64> {
        let boxes = self.toward_arrival(arrival)?;
        let rates: f64 = rate_bounds(self.scenario, self.cap_table(), &boxes)
            .iter()
            .sum();
        if !with_paths {
            return Some(rates);
        }
        match self.cap_path_bounds() {
            Some(p) => p
                .by_arrival()
                .get(arrival)
                .copied()
                .flatten()
                .map(|p| p.max(rates)),
            None => Some(rates),
        }
    }

    /// The scenario analysed.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// Its fitted risk table.
    pub fn table(&self) -> &'a RiskTable {
        self.table
    }

    /// The boxes reachable from the start at every step, before or after arrival.
    pub(crate) fn reach(&self) -> &Reach {
        &self.reach
    }

    /// The boxes of the states a trajectory arriving at step `arrival` can take
    /// ([`Reach::toward_arrival`]); `None` when none can arrive then.
    pub(crate) fn toward_arrival(&self, arrival: usize) -> Option<Reach> {
        Reach::toward_arrival(self.scenario, &self.reach, arrival)
    }

    pub(crate) fn straight(&self) -> &(usize, String) {
        self.straight
            .get_or_init(|| diagnose::arrival_lower_bound(self.scenario))
    }

    pub(crate) fn around(&self) -> &Result<usize, Walled> {
        self.around
            .get_or_init(|| free_space::least_steps_around_obstacles(self.scenario))
    }

    /// A lower bound on the arrival step: reachability from the start, the waypoint chain,
    /// and the detour the obstacles force (a very large number when they wall a stop in).
    pub fn earliest_arrival(&self) -> usize {
        let straight = self.straight().0;
        match self.around() {
            Ok(around) => straight.max(*around),
            Err(_) => usize::MAX / 2,
        }
    }

    /// The grid-path exposure bounds, on the finest grid the work and memory limits allow;
    /// `None` when even the coarsest grid exceeds them.
    pub(crate) fn path_bounds(&self) -> Option<&PathBounds> {
        self.path_bounds
            .get_or_init(|| {
                PathBounds::of(self.scenario, self.table, &self.reach, GridLimits::QUICK)
            })
            .as_ref()
    }

    /// The grid-path bounds on a finer grid ([`GridLimits::FINE`]: about five times the work
    /// of [`Analysis::path_bounds`]), for searches whose models are hard enough to pay for
    /// it; `None` when the limits allow no finer grid.
    pub(crate) fn fine_path_bounds(&self) -> Option<&PathBounds> {
        self.fine_path_bounds
            .get_or_init(|| {
                let quick = self.path_bounds().map_or(0.0, PathBounds::cells_per_step);
                // A grid no finer than the quick one is not built (it was, and thrown away).
                PathBounds::resolution(self.scenario, GridLimits::FINE)
                    .filter(|&per_step| per_step > quick)
                    .and_then(|_| {
                        PathBounds::of(self.scenario, self.table, &self.reach, GridLimits::FINE)
                    })
            })
            .as_ref()
    }

    /// Per arrival step t = 0..=T, the grid-path lower bound on the linearised exposure of
    /// every trajectory that arrives then (`None` at a step no hop path reaches the target);
    /// `None` when the grid would exceed the work and memory limits.
    pub fn exposure_floor_by_arrival(&self) -> Option<Vec<Option<f64>>> {
        self.path_bounds().map(PathBounds::by_arrival)
    }

    /// Per step t = 0..=T, a lower bound on Δt·max(0, D_L) for positions in `boxes` (cut by
    /// the region): the least plane value over the cells each box meets.
    pub(crate) fn exposure_rate_bounds(&self, boxes: &Reach) -> Vec<f64> {
        rate_bounds(self.scenario, self.table, boxes)
    }

    /// A lower bound on the linearised exposure of any trajectory that arrives at step
    /// `arrival`, from the boxes that still reach the target in time; `None` when no
    /// trajectory can arrive then.
    pub fn least_exposure(&self, arrival: usize) -> Option<f64> {
        let boxes = self.toward_arrival(arrival)?;
        Some(self.exposure_rate_bounds(&boxes).iter().sum())
    }

    /// A proof of infeasibility found without solving, in words; `None` when none is found.
    /// With an exposure budget it uses the grid-path bounds (computing them if not yet done).
    pub fn obvious_infeasibility(&self) -> Option<String> {
        diagnose::obvious_infeasibility(self)
    }
}

/// Per step, a lower bound on Δt·max(0, plane) for positions in `boxes` (cut by the region),
/// over the cells of `table` each box meets.
fn rate_bounds(s: &Scenario, table: &RiskTable, boxes: &Reach) -> Vec<f64> {
    let v_bar = s.vehicle.v_component_bound_kms();
    let (rx, ry) = (s.region.x_km, s.region.y_km);
    (0..boxes.x.len())
        .map(|t| {
            if t == 0 {
                return 0.0;
            }
            let (bx, by) = (boxes.x[t], boxes.y[t]);
            let (x0, x1) = (bx.lo.max(rx[0]), bx.hi.min(rx[1]));
            let (y0, y1) = (by.lo.max(ry[0]), by.hi.min(ry[1]));
            let least = table
                .cells
                .iter()
                .enumerate()
                .filter(|(_, c)| {
                    c.x_km[0] <= x1 && c.x_km[1] >= x0 && c.y_km[0] <= y1 && c.y_km[1] >= y0
                })
                .map(|(i, c)| {
                    let x = [c.x_km[0].max(x0), c.x_km[1].min(x1)];
                    let y = [c.y_km[0].max(y0), c.y_km[1].min(y1)];
                    table.min_over(i, x, y, v_bar)
                })
                .fold(f64::INFINITY, f64::min);
            if least.is_finite() {
                s.time.dt_s * least.max(0.0)
            } else {
                0.0
            }
        })
        .collect()
}
