//! The MILP formulation, built without any solver ([`milp::Milp`] is plain data): the MILP of
//! docs/model.md, row by row, with switchable exact strengthenings.
//!
//! [`build`] turns a validated scenario and its fitted [`RiskTable`] into the canonical model,
//! [`build_paper`] into the same model with the paper's cell encoding, and [`build_with`] into
//! one with exact strengthenings ([`BuildOptions`]); [`build_from`] does the same from an
//! [`Analysis`] already at hand (the search builds many models from one). [`Layout`] records
//! which column is which so that a solution can be read back as a trajectory.
//!
//! One file per piece, each adding its rows to the state of `builder.rs`: `kinematics.rs`
//! (dynamics, limits), `mission.rs` (arrival, region, obstacles, waypoints), `cells.rs` (the
//! risk cells and exposure) or `paper.rs` (the paper's encoding of the same), `heading.rs`
//! (heading sectors, for either encoding), `layers.rs` (the cells as (cell, layer) pairs with
//! `altitude_mode = "layers"`), `path_cuts.rs` (grid-path inequalities), `splits.rs` (split
//! binaries on the cell choice, for branching) and `terminal.rs` (the terminal cost of a
//! receding-horizon plan).
//!
//! Steps t = 0..T, Δt = `dt_s`. Columns: r_t, v_t (t = 0..T, fixed at t = 0), u_t
//! (t < T), arrival binaries λ_t (t ≥ 1), obstacle side binaries δ^k_{j,t}, waypoint binaries
//! ω_{w,t}, cell binaries δ_{i,t} with disaggregated copies of x, y, vx, vy, and the exposure
//! e_t. A_t = Σ_{s<t} λ_s ("arrived before t") voids every mission constraint after arrival:
//!
//! - dynamics (Eqn 1): v_{t+1} = v_t + u_t Δt, r_{t+1} = r_t + v_t Δt + ½ u_t Δt²;
//! - N-gon limits (Eqn 2) on v_t (t ≥ 1) and u_t;
//! - arrival (Eqn 5): Σ λ_t = 1, |r_t − r_f|∞ ≤ tol + M(1 − λ_t);
//! - region: x_min − M·A_t ≤ x_t ≤ x_max + M·A_t; with a region polygon also
//!   n_e·r_t ≤ c_e + M_e·A_t per side (the polygon is convex);
//! - obstacles (Eqns 3–4, signs corrected): x_t ≤ x^k_min + Mδ₁, x_t ≥ x^k_max − Mδ₂,
//!   y_t ≤ y^k_min + Mδ₃, y_t ≥ y^k_max − Mδ₄, Σ_j δ_j ≤ 3 + A_t; with inter-step avoidance
//!   the same δ also holds r_{t−1} on that side (Richards & Turnbull 2013);
//! - ordered waypoints: Σ_t ω_{w,t} = 1, |r_t − p_w|∞ ≤ tol_w + M(1 − ω_{w,t}),
//!   Σ t·ω_w ≤ Σ t·ω_{w+1}, the last one ≤ Σ t·λ_t;
//! - cells (Eqn 11, disaggregated): Σ_i δ_{i,t} = 1, lo_i·δ_{i,t} ≤ x_{i,t} ≤ hi_i·δ_{i,t},
//!   |x_t − Σ_i x_{i,t}| ≤ M·A_t (likewise y; the velocity ties need no relaxation since
//!   |v_t| ≤ v̄ always holds);
//! - exposure: e_t ≥ Δt·Σ_i (a_i x_{i,t} + b_i y_{i,t} + c_i vx_{i,t} + d_i vy_{i,t} + e_i δ_{i,t}) − M_e·A_t, e_t ≥ 0;
//! - objective (Eqn 6): μ1·Δt·Σ t·λ_t + μ2·Σ e_t; optional budget Σ e_t ≤ B, or, with
//!   `objective.cap_on = "guaranteed"` (the default) and a fit that may under-rate the risk,
//!   Σ g_t ≤ B on a second exposure g_t ≥ Δt·Σ_i (a'_i x_{i,t} + b'_i y_{i,t} + e'_i δ_{i,t}) − M_g·A_t
//!   from the conservative planes (a', b', e') of the same cells (`RiskTable::guaranteed`):
//!   the same copies and binaries, one column and one row more per step.
//!
//! Every M is the smallest value that voids its row over the reachable set (the boxes of
//! `analysis/reach.rs`, from the scenario's [`Analysis`]), never a blanket constant.
//!
//! # Scaling
//!
//! The velocity and control columns hold v·Δt (km per step) and u·Δt² (km per step²), so
//! every dynamics coefficient is 1 or ½ and all state columns are in km; the limit rows are
//! divided by their right-hand side. The solver's absolute tolerances (about 1e-6 on a MIP
//! solution) then mean about a millimetre and a relative 1e-6 on the limits, whatever the
//! scenario's units. [`crate::solution::extract`] converts back to km/s and km/s².
//!
//! # Exact strengthenings ([`BuildOptions`])
//!
//! Each one leaves the set of feasible trajectories (up to arrival) and the optimum unchanged:
//! - **fixed arrival step** t*: no λ, no relaxation, horizon t*, objective constant μ1·t*·Δt
//!   (the building block of the decomposition by arrival step);
//! - **pruning**: every box comes from the reachable set cut by the region and, with a fixed
//!   arrival, by what can still reach the target in time (`Reach::toward_arrival`). An
//!   obstacle whose box lies wholly on one side at a step needs no row there; a side the box
//!   cannot take gets no binary; a cell the box does not meet gets no binary; a waypoint the box
//!   cannot hold gets no visit binary; one remaining choice needs no binary at all;
//! - **no idle risk**: with μ2 = 0 and no budget the risk part cannot change the optimum
//!   (the risk box covers the region), so it is left out;
//! - **no zero velocity terms**: cells whose planes have c = d = 0 (the least-squares fit)
//!   need no velocity copies.

mod builder;
mod cells;
mod heading;
mod kinematics;
mod layers;
pub mod milp;
mod mission;
mod paper;
pub(crate) mod path_cuts;
mod polygons;
pub(crate) mod splits;
pub(crate) mod terminal;

pub use milp::{Column, Milp, Row, Var};

use builder::Builder;

use crate::analysis::Analysis;
use crate::analysis::reach::Interval;
use crate::risk::RiskTable;
use crate::scenario::Scenario;

/// Where the variables of one model live.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// x_t, t = 0..=T.
    pub x: Vec<Var>,
    /// y_t, t = 0..=T.
    pub y: Vec<Var>,
    /// vx_t·Δt (km per step), t = 0..=T.
    pub vx: Vec<Var>,
    /// vy_t·Δt (km per step), t = 0..=T.
    pub vy: Vec<Var>,
    /// ux_t·Δt² (km per step²), t = 0..T.
    pub ux: Vec<Var>,
    /// uy_t·Δt² (km per step²), t = 0..T.
    pub uy: Vec<Var>,
    /// λ_t indexed by t (index 0 unused, `None` where the step cannot be the arrival).
    pub arrival: Vec<Option<Var>>,
    /// The risk part, where the model has one.
    pub risk: Option<RiskLayout>,
    /// The altitude layers, with `vehicle.altitude_mode = "layers"` (`layers.rs`).
    pub layers: Option<LayerLayout>,
}

/// Where the layer choice lives (`layers.rs`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayerLayout {
    /// The layers, m above mean sea level.
    pub alt_m: Vec<f64>,
    /// Per step t = 0..=T and layer k: the binaries whose sum is 1 when step t flies at layer
    /// k, and a constant (1 where that is the step's only choice). Empty at a step that can
    /// only come after arrival.
    pub at: Vec<Vec<(Vec<Var>, f64)>>,
}

impl LayerLayout {
    /// The layer of step t at a point of the model: the one whose indicator is largest.
    pub fn layer_at(&self, values: &[f64], t: usize) -> Option<usize> {
        self.at
            .get(t)?
            .iter()
            .enumerate()
            .map(|(k, (vars, c))| (k, c + vars.iter().map(|v| values[v.0]).sum::<f64>()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k)
    }
}

/// Where the cell and exposure variables live.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RiskLayout {
    /// Per step t, the candidate cells and their binaries δ_{i,t} (empty at t = 0, or where
    /// one cell was the only candidate).
    pub cell: Vec<Vec<(usize, Var)>>,
    /// Per step t, the cell the step is in when it was the only candidate.
    pub fixed_cell: Vec<Option<usize>>,
    /// e_t indexed by t (`None` at t = 0).
    pub exposure: Vec<Option<Var>>,
    /// The cap's own exposure g_t on the table's guaranteed planes, indexed by t, where the
    /// table has them (`RiskTable::guaranteed`; empty otherwise, and then the budget sums e_t):
    /// g_t ≥ Δt·(guaranteed plane of the chosen cell) − M·A_t, on the same cell choice and
    /// copies as e_t, no cost. The budget row sums these.
    pub guaranteed: Vec<Option<Var>>,
    /// The exposure columns hold e_t in units of this much D·s (see
    /// `Builder::finish_risk`: the rows stay well scaled whatever σ is).
    pub exposure_unit: f64,
}

/// A model and its layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Built {
    /// The MILP.
    pub milp: Milp,
    /// Which column is which.
    pub layout: Layout,
    /// Constant added to the MILP's objective to give J (μ1·t*·Δt with a fixed arrival step).
    pub objective_offset: f64,
}

pub use builder::{BuildOptions, ProvenInfeasible};

/// Builds the canonical model with the paper's cell encoding (Eqn 11: [0, 1] scaling and
/// McCormick products).
pub fn build_paper(scenario: &Scenario, table: &RiskTable) -> Built {
    assemble(&Analysis::of(scenario, table), BuildOptions::paper())
        .expect("the paper build proves nothing infeasible")
}

/// Builds the literal canonical model of docs/model.md (one MILP over the whole horizon).
pub fn build(scenario: &Scenario, table: &RiskTable) -> Built {
    assemble(&Analysis::of(scenario, table), BuildOptions::canonical())
        .expect("the canonical build proves nothing infeasible")
}

/// Builds the model with the given strengthenings.
pub fn build_with(
    scenario: &Scenario,
    table: &RiskTable,
    options: BuildOptions,
) -> Result<Built, ProvenInfeasible> {
    assemble(&Analysis::of(scenario, table), options)
}

/// Builds the model with the given strengthenings from an analysis of the scenario.
pub fn build_from(analysis: &Analysis, options: BuildOptions) -> Result<Built, ProvenInfeasible> {
    assemble(analysis, options)
}

/// Adds the grid-path inequalities of `analysis` (`path_cuts.rs`) to a model built from it
/// with the arrival fixed at `arrival`; with `exposure_cutoff`, also fixes to 0 the cells whose
/// every route exposes more. Returns the number of rows added (0 when the analysis has no
/// grid-path bounds). The optimum is unchanged.
pub fn add_path_cuts(
    built: &mut Built,
    analysis: &Analysis,
    arrival: usize,
    exposure_cutoff: Option<f64>,
) -> usize {
    analysis.path_bounds().map_or(0, |p| {
        path_cuts::add_path_cuts(built, p, arrival, exposure_cutoff)
    })
}

/// Builds the model piece by piece; with a fixed arrival step, the bounds may prove it
/// infeasible first.
fn assemble(analysis: &Analysis, opts: BuildOptions) -> Result<Built, ProvenInfeasible> {
    let (s, table) = (analysis.scenario(), analysis.table());
    let mut horizon = opts.arrival_step.unwrap_or(s.time.horizon_steps as usize);
    if opts.prune && opts.arrival_step.is_none() {
        // A step whose reachable box misses the region can only come after arrival: arrival
        // is earlier, and the steps from there on (free flight after arrival) can go.
        let forward = analysis.reach();
        let misses = |t: usize| {
            forward.x[t]
                .meet(Interval {
                    lo: s.region.x_km[0],
                    hi: s.region.x_km[1],
                })
                .is_empty()
                || forward.y[t]
                    .meet(Interval {
                        lo: s.region.y_km[0],
                        hi: s.region.y_km[1],
                    })
                    .is_empty()
        };
        if let Some(t) = (1..=horizon).find(|&t| misses(t)) {
            if t == 1 {
                return Err(ProvenInfeasible(
                    "the start velocity carries the vehicle out of the region at step 1, whatever the control".into(),
                ));
            }
            horizon = t - 1;
        }
    }
    let reach = match (opts.arrival_step, opts.prune) {
        (Some(t), true) if !opts.free_end => analysis
            .toward_arrival(t)
            .ok_or_else(|| ProvenInfeasible(format!("the target cannot be reached at step {t}")))?,
        _ => analysis.reach().clone().truncated(horizon),
    };
    let mut b = Builder {
        s,
        opts,
        horizon,
        reach,
        milp: Milp::default(),
        layout: Layout::default(),
        objective_offset: 0.0,
        visits: Vec::new(),
    };
    b.states_and_dynamics();
    b.limits();
    b.arrival();
    b.region();
    b.region_polygon();
    b.obstacles()?;
    b.polygons()?;
    b.waypoints()?;
    let idle = s.objective.mu_risk == 0.0 && s.objective.exposure_budget.is_none();
    if table.layers.is_some() {
        // Never idle: the layers' clearance rides on the (cell, layer) pairs.
        b.layered_cells(table)?;
    } else if !(opts.drop_idle_risk && idle) {
        if opts.paper_cells {
            paper::risk(&mut b, table);
        } else {
            b.cells(table);
        }
    }
    Ok(Built {
        milp: b.milp,
        layout: b.layout,
        objective_offset: b.objective_offset,
    })
}
