//! The state of one model being built: the scenario, the options, the reachable boxes its
//! bounds and big-M come from, and the MILP and layout so far; the helpers every piece uses
//! (the arrival relaxation M·A_t, the pre-arrival boxes), and the exposure's scaling and
//! budget that close the risk part of either cell encoding.

use super::milp::{Milp, Var};
use super::{Layout, RiskLayout};
use crate::analysis::reach::{Interval, Reach};
use crate::scenario::Scenario;

const NEG: f64 = f64::NEG_INFINITY;

/// Exact strengthenings, each switchable so that its effect can be measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BuildOptions {
    /// Fix the arrival step (horizon = this step, no arrival binaries).
    pub arrival_step: Option<usize>,
    /// Prune binaries and tighten bounds with the reachable sets.
    pub prune: bool,
    /// Leave the risk part out when it cannot change the optimum (μ2 = 0, no budget).
    pub drop_idle_risk: bool,
    /// Leave out velocity copies of cells whose planes have no velocity terms.
    pub drop_zero_velocity_terms: bool,
    /// Encode the cells as the paper's Eqn 11 does (variables scaled to [0, 1], McCormick
    /// products W = V·δ) instead of disaggregated copies (`model/paper.rs`).
    pub paper_cells: bool,
    /// With `arrival_step: Some(H)`: a free end instead of an arrival. The model has horizon
    /// H with the dynamics, limits, region, obstacles (and inter-step avoidance if set),
    /// waypoint rows and exposure, but no target box on r_H and no λ; the time term is the
    /// constant μ1·H·Δt, and the reachable bounds are `Reach::of` truncated to H. This
    /// changes the problem on purpose: it is the building block of receding-horizon planning
    /// (`crate::receding`), which adds its own terminal cost and terminal constraint.
    pub free_end: bool,
}

impl BuildOptions {
    /// The literal canonical model of docs/model.md.
    pub fn canonical() -> BuildOptions {
        BuildOptions::default()
    }

    /// The canonical model with the cells encoded as in the paper (Eqn 11 and after).
    pub fn paper() -> BuildOptions {
        BuildOptions {
            paper_cells: true,
            ..BuildOptions::default()
        }
    }

    /// Every strengthening on, for a fixed arrival step.
    pub fn strengthened(arrival_step: Option<usize>) -> BuildOptions {
        BuildOptions {
            arrival_step,
            prune: true,
            drop_idle_risk: true,
            drop_zero_velocity_terms: true,
            paper_cells: false,
            free_end: false,
        }
    }
}

/// Why a fixed-arrival model was not built: the bounds alone prove it infeasible.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProvenInfeasible(pub String);

/// One model being built (see the module docs of [`crate::model`]).
pub(super) struct Builder<'a> {
    pub(super) s: &'a Scenario,
    pub(super) opts: BuildOptions,
    pub(super) horizon: usize,
    pub(super) reach: Reach,
    pub(super) milp: Milp,
    pub(super) layout: Layout,
    pub(super) objective_offset: f64,
    /// The waypoint visit binaries (waypoint, step, ω_{w,t}), as `mission.rs` adds them.
    pub(super) visits: Vec<(usize, usize, Var)>,
}

impl Builder<'_> {
    pub(super) fn dt(&self) -> f64 {
        self.s.time.dt_s
    }

    pub(super) fn fixed(&self) -> bool {
        self.opts.arrival_step.is_some()
    }

    /// Terms of M·A_t = M·Σ_{s<t} λ_s (none with a fixed arrival step).
    pub(super) fn arrived_before(&self, t: usize, m: f64) -> Vec<(Var, f64)> {
        (1..t)
            .filter_map(|s| {
                self.layout
                    .arrival
                    .get(s)
                    .copied()
                    .flatten()
                    .map(|v| (v, m))
            })
            .collect()
    }

    pub(super) fn pos(&self, axis: usize, t: usize) -> Var {
        if axis == 0 {
            self.layout.x[t]
        } else {
            self.layout.y[t]
        }
    }

    /// Every value the position can take at step t, before or after arrival.
    pub(super) fn reach_pos(&self, axis: usize, t: usize) -> Interval {
        if axis == 0 {
            self.reach.x[t]
        } else {
            self.reach.y[t]
        }
    }

    /// Position bounds while the mission still binds: the reachable set cut by the region.
    pub(super) fn pre_arrival(&self, axis: usize, t: usize) -> Interval {
        let region = if axis == 0 {
            self.s.region.x_km
        } else {
            self.s.region.y_km
        };
        let reach = self.reach_pos(axis, t);
        if t == 0 {
            return reach;
        }
        reach.meet(Interval {
            lo: region[0],
            hi: region[1],
        })
    }

    /// Rescales the exposure, then adds the optional budget Σ e_t ≤ B (Σ g_t ≤ B on the
    /// guaranteed columns where the layout has them) and stores the layout.
    ///
    /// Exposure values are D × seconds: their size follows the radars' σ and range, from
    /// 1e-12 to 1e6 and beyond, and HiGHS treats matrix entries below 1e-9 as zero. So every
    /// exposure column is taken in units of S (e_t = S·e'_t), and every row holding one is
    /// divided by S: the rows' coefficients are then relative to S, whatever the scenario's
    /// scale. The cost becomes μ2·S and the budget B/S; the optimum is unchanged.
    ///
    /// S is the median of `cell_exposures`, the largest exposure of each step's candidate
    /// cells: the size of a step's exposure on a typical route. Not the largest of them: beside
    /// a radar at low altitude (and next to terrain shadows) the cells' exposures span seven
    /// orders and more, and in units of the largest the optimum's exposures fell to 1e-6, ten
    /// times HiGHS's feasibility tolerance, and the far cells' plane coefficients below 1e-9:
    /// HiGHS then returned an "optimal" point 1.3 % below the model's optimum, or called a
    /// feasible model infeasible (`tests/it/terrain_bounds.rs`, the hills scenario). The near
    /// cells' coefficients grow instead, which HiGHS's own scaling handles.
    pub(super) fn finish_risk(&mut self, mut layout: RiskLayout, cell_exposures: &[f64]) {
        let objective_columns: Vec<Var> = layout.exposure.iter().flatten().copied().collect();
        let cap_columns: Vec<Var> = layout.guaranteed.iter().flatten().copied().collect();
        let columns: Vec<Var> = objective_columns
            .iter()
            .chain(&cap_columns)
            .copied()
            .collect();
        let scale = median_positive(cell_exposures).unwrap_or_else(|| {
            columns
                .iter()
                .map(|e| self.milp.columns[e.0].upper)
                .fold(0.0, f64::max)
        });
        if scale > 0.0 && scale.is_finite() {
            let is_exposure: std::collections::HashSet<Var> = columns.iter().copied().collect();
            for row in &mut self.milp.rows {
                if row.terms.iter().any(|(v, _)| is_exposure.contains(v)) {
                    for (v, c) in &mut row.terms {
                        if !is_exposure.contains(v) {
                            *c /= scale;
                        }
                    }
                    row.lower /= scale;
                    row.upper /= scale;
                }
            }
            for e in &columns {
                let c = &mut self.milp.columns[e.0];
                c.lower /= scale;
                c.upper /= scale;
                c.cost *= scale;
            }
        }
        let unit = if scale > 0.0 && scale.is_finite() {
            scale
        } else {
            1.0
        };
        layout.exposure_unit = unit;
        if let Some(budget) = self.s.objective.exposure_budget {
            // The cap sums the guaranteed columns where the table has them (`RiskTable::guaranteed`).
            let summed = if cap_columns.is_empty() {
                &objective_columns
            } else {
                &cap_columns
            };
            let terms = summed.iter().map(|&e| (e, 1.0)).collect();
            self.milp
                .row("exposure_budget".into(), NEG, terms, budget / unit);
        }
        self.layout.risk = Some(layout);
    }
}

/// The median of the positive finite values, if any.
fn median_positive(values: &[f64]) -> Option<f64> {
    let mut positive: Vec<f64> = values
        .iter()
        .copied()
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    positive.sort_by(f64::total_cmp);
    positive.get(positive.len() / 2).copied()
}
