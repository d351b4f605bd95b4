//! The MILP formulation, built without any solver ([`milp::Milp`] is plain data).
//!
//! [`build`] turns a validated scenario and its fitted [`RiskTable`] into the canonical model
//! of MODEL.md, [`build_paper`] into the same model with the paper's cell encoding, and
//! [`build_with`] into one with exact strengthenings ([`formulation`]); [`build_from`] does
//! the same from an [`Analysis`] already at hand (the search builds many models from one).
//! [`Layout`] records which column is which so that a solution can be read back as a
//! trajectory.

pub mod formulation;
mod heading;
pub mod milp;
mod paper;
pub(crate) mod path_cuts;

pub use milp::{Column, Milp, Row, Var};

use crate::analysis::Analysis;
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

pub use formulation::{BuildOptions, ProvenInfeasible};

/// Builds the canonical model with the paper's cell encoding (Eqn 11: [0, 1] scaling and
/// McCormick products).
pub fn build_paper(scenario: &Scenario, table: &RiskTable) -> Built {
    formulation::build(&Analysis::of(scenario, table), BuildOptions::paper())
        .expect("the paper build proves nothing infeasible")
}

/// Builds the literal canonical model of MODEL.md (one MILP over the whole horizon).
pub fn build(scenario: &Scenario, table: &RiskTable) -> Built {
    formulation::build(&Analysis::of(scenario, table), BuildOptions::canonical())
        .expect("the canonical build proves nothing infeasible")
}

/// Builds the model with the given strengthenings.
pub fn build_with(
    scenario: &Scenario,
    table: &RiskTable,
    options: BuildOptions,
) -> Result<Built, ProvenInfeasible> {
    formulation::build(&Analysis::of(scenario, table), options)
}

/// Builds the model with the given strengthenings from an analysis of the scenario.
pub fn build_from(analysis: &Analysis, options: BuildOptions) -> Result<Built, ProvenInfeasible> {
    formulation::build(analysis, options)
}
