//! Raw bindings to the C API of HiGHS 1.16.0, built from the sources vendored in `HiGHS/`
//! by the `cc` crate (see `build.rs` and `README.md`).
//!
//! This crate stands in for the crates.io `highs-sys` (through `[patch.crates-io]` in the
//! workspace), so it keeps that crate's names: the functions and `kHighs*` constants of
//! `highs_c_api.h` as bindgen writes them, plus the short constant names the `highs` crate
//! uses, each defined as the header's own constant so that they cannot drift apart.
#![allow(non_upper_case_globals)]
#![allow(non_camel_case_types)]
#![allow(non_snake_case)]
#![allow(missing_docs)]

#[allow(clippy::all, unsafe_op_in_unsafe_fn, rustdoc::all)]
mod bindings {
    include!("bindings.rs");
}
pub use bindings::*;

pub const MODEL_STATUS_NOTSET: HighsInt = kHighsModelStatusNotset;
pub const MODEL_STATUS_LOAD_ERROR: HighsInt = kHighsModelStatusLoadError;
pub const MODEL_STATUS_MODEL_ERROR: HighsInt = kHighsModelStatusModelError;
pub const MODEL_STATUS_PRESOLVE_ERROR: HighsInt = kHighsModelStatusPresolveError;
pub const MODEL_STATUS_SOLVE_ERROR: HighsInt = kHighsModelStatusSolveError;
pub const MODEL_STATUS_POSTSOLVE_ERROR: HighsInt = kHighsModelStatusPostsolveError;
pub const MODEL_STATUS_MODEL_EMPTY: HighsInt = kHighsModelStatusModelEmpty;
pub const MODEL_STATUS_OPTIMAL: HighsInt = kHighsModelStatusOptimal;
pub const MODEL_STATUS_INFEASIBLE: HighsInt = kHighsModelStatusInfeasible;
pub const MODEL_STATUS_UNBOUNDED_OR_INFEASIBLE: HighsInt = kHighsModelStatusUnboundedOrInfeasible;
pub const MODEL_STATUS_UNBOUNDED: HighsInt = kHighsModelStatusUnbounded;
pub const MODEL_STATUS_OBJECTIVE_BOUND: HighsInt = kHighsModelStatusObjectiveBound;
pub const MODEL_STATUS_OBJECTIVE_TARGET: HighsInt = kHighsModelStatusObjectiveTarget;
pub const MODEL_STATUS_REACHED_TIME_LIMIT: HighsInt = kHighsModelStatusTimeLimit;
pub const MODEL_STATUS_REACHED_ITERATION_LIMIT: HighsInt = kHighsModelStatusIterationLimit;
pub const MODEL_STATUS_UNKNOWN: HighsInt = kHighsModelStatusUnknown;
pub const MODEL_STATUS_REACHED_SOLUTION_LIMIT: HighsInt = kHighsModelStatusSolutionLimit;
pub const MODEL_STATUS_REACHED_INTERRUPT: HighsInt = kHighsModelStatusInterrupt;
pub const MODEL_STATUS_REACHED_MEMORY_LIMIT: HighsInt = kHighsModelStatusMemoryLimit;
pub const MODEL_STATUS_HIGHS_INTERRUPT: HighsInt = kHighsModelStatusHighsInterrupt;
pub const MODEL_STATUS_MIN: HighsInt = MODEL_STATUS_NOTSET;
pub const MODEL_STATUS_MAX: HighsInt = MODEL_STATUS_HIGHS_INTERRUPT;

pub const STATUS_OK: HighsInt = kHighsStatusOk;
pub const STATUS_WARNING: HighsInt = kHighsStatusWarning;
pub const STATUS_ERROR: HighsInt = kHighsStatusError;

pub const SOLUTION_STATUS_NONE: HighsInt = kHighsSolutionStatusNone;
pub const SOLUTION_STATUS_INFEASIBLE: HighsInt = kHighsSolutionStatusInfeasible;
pub const SOLUTION_STATUS_FEASIBLE: HighsInt = kHighsSolutionStatusFeasible;

pub const MATRIX_FORMAT_NONE: HighsInt = 0;
pub const MATRIX_FORMAT_COLUMN_WISE: HighsInt = kHighsMatrixFormatColwise;
pub const MATRIX_FORMAT_ROW_WISE: HighsInt = kHighsMatrixFormatRowwise;

pub const OBJECTIVE_SENSE_MINIMIZE: HighsInt = kHighsObjSenseMinimize;
pub const OBJECTIVE_SENSE_MAXIMIZE: HighsInt = kHighsObjSenseMaximize;

pub const VAR_TYPE_CONTINUOUS: HighsInt = kHighsVarTypeContinuous;
pub const VAR_TYPE_INTEGER: HighsInt = kHighsVarTypeInteger;
pub const VAR_TYPE_SEMI_CONTINUOUS: HighsInt = kHighsVarTypeSemiContinuous;
pub const VAR_TYPE_SEMI_INTEGER: HighsInt = kHighsVarTypeSemiInteger;
pub const VAR_TYPE_IMPLICIT_INTEGER: HighsInt = kHighsVarTypeImplicitInteger;
