//! The JSON report (schema in the README): stable field names, units in the names,
//! `null` where a figure does not exist (e.g. no trajectory).

use serde::Serialize;

use crate::report::{PlanStatus, Report, Subproblem};
use crate::scenario::Formulation;
use crate::solution::ModelSize;
use crate::verify::Verification;

/// One trajectory row of the JSON report, in the scenario's units.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrajectoryRow {
    /// Step.
    pub t: usize,
    /// t·Δt in seconds.
    pub time_s: f64,
    /// Position x in km.
    pub x_km: f64,
    /// Position y in km.
    pub y_km: f64,
    /// Velocity x in km/h.
    pub vx_kmh: f64,
    /// Velocity y in km/h.
    pub vy_kmh: f64,
    /// Control x in m/s² applied from this step to the next (`null` at arrival).
    pub ux_ms2: Option<f64>,
    /// Control y in m/s² (`null` at arrival).
    pub uy_ms2: Option<f64>,
    /// Risk cell chosen by the model at this step (`null` at t = 0).
    pub cell: Option<usize>,
    /// With `[terrain]`: the altitude above mean sea level, m (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alt_m: Option<f64>,
    /// With `[terrain]`: the ground height under the vehicle, m (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_m: Option<f64>,
}

/// The JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct JsonReport<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// The model encoding: "decomposed" or "canonical".
    pub formulation: Formulation,
    /// "optimal", "time_limit", "interrupted", "infeasible", "unbounded" or "error".
    pub status: PlanStatus,
    /// Why, where the status needs words.
    pub message: Option<&'a str>,
    /// Objective J.
    pub objective: Option<f64>,
    /// Best proven bound on J.
    pub best_bound: Option<f64>,
    /// Relative MIP gap.
    pub mip_gap: Option<f64>,
    /// Arrival step.
    pub arrival_step: Option<usize>,
    /// Arrival time in seconds.
    pub arrival_time_s: Option<f64>,
    /// Linearised exposure (D × s).
    pub exposure_linear: Option<f64>,
    /// True exposure (D × s).
    pub exposure_true: Option<f64>,
    /// Largest |D_L − D| / D along the trajectory.
    pub max_rel_linearization_error: Option<f64>,
    /// Exact mission probability of detection along the trajectory, 1 − Π (1 − p_t);
    /// `null` where no radar has a P_D model (or there is no trajectory).
    pub detection_probability: Option<f64>,
    /// Largest |D_L − D| / D over the whole grid.
    pub fit_max_rel_error: f64,
    /// Solver time in seconds.
    pub solve_time_s: f64,
    /// Risk fit and model building time in seconds.
    pub build_time_s: f64,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Size of the model that gave the trajectory.
    pub model: ModelSize,
    /// Every MILP solved (one per arrival step tried by the decomposition).
    pub subproblems: &'a [Subproblem],
    /// The verifier's verdict.
    pub verification: Option<&'a Verification>,
    /// The trajectory from t = 0 to arrival (empty without one).
    pub trajectory: Vec<TrajectoryRow>,
    /// After an infeasible solve, the rows of the solver's irreducible infeasible subset of
    /// the LP relaxation (empty where it found none).
    pub conflict_rows: &'a [String],
    /// With receding-horizon planning: the settings and every re-plan (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub receding: Option<crate::receding::RecedingJson<'a>>,
    /// With `--refine`: the criterion, the tolerance and every round (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refinement: Option<RefinementJson<'a>>,
}

/// The `refinement` section of the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct RefinementJson<'a> {
    /// "error", "probability" or "exposure".
    pub criterion: crate::refine::RefineCriterion,
    /// The tolerance on the criterion's figure.
    pub tolerance: f64,
    /// True when the last round's figure is within the tolerance.
    pub converged: bool,
    /// Why it stopped, in words.
    pub stop: &'a str,
    /// Every round, in order.
    pub rounds: &'a [crate::refine::Round],
    /// The x breakpoints of the reported round's cells, km (to plan with again:
    /// `risk.x_breaks_km`).
    pub x_breaks_km: Vec<f64>,
    /// Its y breakpoints, km (`risk.y_breaks_km`).
    pub y_breaks_km: Vec<f64>,
}

/// The trajectory of a report as rows in the scenario's units.
pub fn trajectory_rows(report: &Report) -> Vec<TrajectoryRow> {
    let Some(tr) = &report.trajectory else {
        return Vec::new();
    };
    let terrain = report
        .verification
        .as_ref()
        .and_then(|v| v.terrain.as_ref());
    tr.states
        .iter()
        .enumerate()
        .map(|(t, st)| {
            let u = tr.controls_kms2.get(t);
            TrajectoryRow {
                t,
                time_s: t as f64 * tr.dt_s,
                x_km: st.position_km[0],
                y_km: st.position_km[1],
                vx_kmh: st.velocity_kms[0] * 3600.0,
                vy_kmh: st.velocity_kms[1] * 3600.0,
                ux_ms2: u.map(|u| u[0] * 1000.0),
                uy_ms2: u.map(|u| u[1] * 1000.0),
                cell: report.cells.get(t).copied().flatten(),
                alt_m: terrain.and_then(|c| c.alt_m.get(t).copied()),
                ground_m: terrain.and_then(|c| c.ground_m.get(t).copied()),
            }
        })
        .collect()
}

impl<'a> JsonReport<'a> {
    /// The JSON view of a report.
    pub fn of(report: &'a Report) -> JsonReport<'a> {
        let exposure = report.exposure.as_ref();
        JsonReport {
            scenario: &report.scenario_name,
            formulation: report.formulation,
            status: report.status,
            message: report.message.as_deref(),
            objective: report.objective,
            best_bound: report.best_bound,
            mip_gap: report.mip_gap,
            arrival_step: report.arrival_step(),
            arrival_time_s: report.arrival_time_s(),
            exposure_linear: exposure.map(|e| e.exposure_linear),
            exposure_true: exposure.map(|e| e.exposure_true),
            max_rel_linearization_error: exposure.and_then(|e| e.max_rel_linearization_error),
            detection_probability: exposure.and_then(|e| e.detection_probability),
            fit_max_rel_error: report.fit_max_rel_error,
            solve_time_s: report.solve_time_s,
            build_time_s: report.build_time_s,
            nodes: report.nodes,
            model: report.model,
            subproblems: &report.subproblems,
            verification: report.verification.as_ref(),
            trajectory: trajectory_rows(report),
            conflict_rows: &report.conflict_rows,
            receding: None,
            refinement: None,
        }
    }
}

/// The report as pretty-printed JSON.
pub fn to_json(report: &Report) -> String {
    serde_json::to_string_pretty(&JsonReport::of(report)).expect("reports serialise")
}

/// A receding-horizon run as pretty-printed JSON: the stitched trajectory's report with a
/// `receding` section.
pub fn to_json_receding(run: &crate::receding::RecedingReport) -> String {
    let mut json = JsonReport::of(&run.report);
    json.receding = Some(run.json());
    serde_json::to_string_pretty(&json).expect("reports serialise")
}

/// A refinement as pretty-printed JSON: its final report with a `refinement` section.
pub fn to_json_refined(r: &crate::refine::Refinement) -> String {
    let mut json = JsonReport::of(&r.report);
    json.refinement = Some(RefinementJson {
        criterion: r.criterion,
        tolerance: r.tolerance,
        converged: r.converged,
        stop: &r.stop,
        rounds: &r.rounds,
        x_breaks_km: r.scenario.x_breaks_km(),
        y_breaks_km: r.scenario.y_breaks_km(),
    });
    serde_json::to_string_pretty(&json).expect("reports serialise")
}
