//! The MILP formulation, built without any solver ([`milp::Milp`] is plain data).
//!
//! [`build`] turns a validated scenario and its fitted [`RiskTable`] into the canonical model
//! of MODEL.md ([`canonical`]); [`Layout`] records which column is which so that a solution
//! can be read back as a trajectory.

pub mod bounds;
pub mod canonical;
pub mod diagnose;
pub mod milp;

pub use milp::{Column, Milp, Row, Var};

use crate::risk::RiskTable;
use crate::scenario::Scenario;

/// Where the variables of one model live.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// x_t, t = 0..=T.
    pub x: Vec<Var>,
    /// y_t, t = 0..=T.
    pub y: Vec<Var>,
    /// vx_t (km/s), t = 0..=T.
    pub vx: Vec<Var>,
    /// vy_t (km/s), t = 0..=T.
    pub vy: Vec<Var>,
    /// ux_t (km/s²), t = 0..T.
    pub ux: Vec<Var>,
    /// uy_t (km/s²), t = 0..T.
    pub uy: Vec<Var>,
    /// λ_t indexed by t (index 0 unused, `None` where the step cannot be the arrival).
    pub arrival: Vec<Option<Var>>,
    /// The risk part, where the model has one.
    pub risk: Option<RiskLayout>,
}

/// Where the cell and exposure variables live.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RiskLayout {
    /// δ_{i,t}: `cell[t][i]` (empty at t = 0).
    pub cell: Vec<Vec<Var>>,
    /// e_t indexed by t (`None` at t = 0).
    pub exposure: Vec<Option<Var>>,
}

/// A model and its layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Built {
    /// The MILP.
    pub milp: Milp,
    /// Which column is which.
    pub layout: Layout,
}

/// Builds the canonical model.
pub fn build(scenario: &Scenario, table: &RiskTable) -> Built {
    canonical::build(scenario, table)
}
