//! # uavmilp
//!
//! UAV trajectory planning with Mixed Integer Linear Programming under radar detection risk.
//!
//! The pipeline runs one way: a [`Scenario`] (TOML, validated) → its fitted risk ([`risk`]) →
//! the facts every trajectory obeys, computed once ([`analysis::Analysis`]) → MILPs built from
//! the model of `docs/model.md` ([`model`]) and solved by HiGHS behind a narrow interface
//! ([`solver`]), one per arrival step or one for the whole horizon → the trajectory and its
//! figures ([`solution`]) → an independent check ([`verify`]) → a [`Report`] and its outputs
//! ([`output`]). [`plan()`] runs the whole job; `docs/architecture.md` says which module does
//! what.
//!
//! ```
//! use uavmilp::{PlanOptions, Scenario, plan};
//! let scenario = Scenario::paper_fig6();
//! let report = plan(&scenario, &PlanOptions::default())?;
//! println!("{:?}: arrival after {:?} s", report.status, report.arrival_time_s());
//! assert!(report.has_verified_trajectory());
//! # Ok::<_, uavmilp::Error>(())
//! ```
#![deny(missing_docs)]
#![deny(clippy::float_cmp)]

// The README's Rust examples run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

pub mod analysis;
pub mod certify;
pub mod geo;
pub mod model;
pub mod observe;
pub mod output;
mod plan;
pub mod polish;
pub mod receding;
pub mod refine;
mod report;
pub mod risk;
pub mod scenario;
mod search;
pub mod solution;
pub mod solver;
pub mod terrain;
pub mod tradeoff;
pub mod trajectory;
pub mod verify;

pub use plan::{PlanOptions, plan, plan_with};
pub use report::{PlanStatus, Report, Subproblem, SubproblemStatus};
pub use scenario::{Scenario, ScenarioError};
pub use trajectory::{State, Trajectory};

/// Everything that can stop a run before it has a result.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario could not be read or is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The solver could not start.
    #[error(transparent)]
    Solver(#[from] solver::SolverError),
    /// An export could not be made from this scenario and report (e.g. no `[geo]` table, or
    /// no verified trajectory for an autopilot format).
    #[error("{format} export: {message}")]
    Export {
        /// The format, e.g. "QGroundControl plan (.plan)".
        format: String,
        /// Why.
        message: String,
    },
    /// A refinement cannot run as asked (e.g. on the detection probability where the radars
    /// have no P_D model).
    #[error("{0}")]
    Refine(String),
    /// A trajectory cannot be polished (it fails the verifier, or its discrete choices
    /// cannot be read off it).
    #[error("polish: {0}")]
    Polish(String),
    /// A certificate cannot be computed as asked (e.g. no proven lower bound for the risk
    /// function, or bad limits).
    #[error("certificate: {0}")]
    Certify(String),
    /// An output could not be written.
    #[error("{path}: cannot write: {message}")]
    Output {
        /// The output path.
        path: String,
        /// The reason.
        message: String,
    },
}
