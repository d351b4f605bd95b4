//! # uavmilp
//!
//! UAV trajectory planning with Mixed Integer Linear Programming under radar detection risk.
//!
//! The pipeline runs one way: a [`Scenario`] (TOML, validated) → a MILP built from the
//! canonical model of MODEL.md ([`model`]) → the HiGHS solver behind a narrow interface
//! ([`solver`]) → the trajectory and its figures ([`solution`]) → an independent check
//! ([`verify`]) and outputs ([`output`]). [`plan`] runs the whole job.
//!
//! ```no_run
//! use uavmilp::{PlanOptions, Scenario, plan};
//! let scenario = Scenario::paper_fig6();
//! let report = plan(&scenario, &PlanOptions::default())?;
//! println!("{:?}: arrival after {:?} s", report.status, report.arrival_time_s());
//! assert!(report.has_verified_trajectory());
//! # Ok::<_, uavmilp::Error>(())
//! ```
#![deny(missing_docs)]
#![deny(clippy::float_cmp)]

pub mod bench;
pub mod certify;
pub mod geo;
pub mod model;
pub mod output;
mod plan;
pub mod polish;
pub mod receding;
pub mod refine;
pub mod risk;
pub mod scenario;
pub mod solution;
pub mod solver;
pub mod tradeoff;
pub mod trajectory;
pub mod verify;

pub use plan::{PlanOptions, PlanStatus, Report, Subproblem, plan, plan_with};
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
