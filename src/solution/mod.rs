//! Reading a solver's point back as a trajectory, and the figures a solution reports
//! (docs/model.md, "What a plan reports").

use serde::Serialize;

use crate::model::{Built, Layout};
use crate::risk::probability::{StepRisk, mission_probability};
use crate::risk::{RiskModel, RiskTable};
use crate::scenario::Scenario;
use crate::trajectory::{State, Trajectory};

/// Size of a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct ModelSize {
    /// Constraints.
    pub rows: usize,
    /// Variables.
    pub columns: usize,
    /// Integer (binary) variables.
    pub binaries: usize,
}

impl ModelSize {
    /// The size of a built model.
    pub fn of(built: &Built) -> ModelSize {
        ModelSize {
            rows: built.milp.rows.len(),
            columns: built.milp.columns.len(),
            binaries: built.milp.num_integers(),
        }
    }
}

/// A trajectory read from a solution, with the cell chosen at each step.
#[derive(Debug, Clone, PartialEq)]
pub struct Extracted {
    /// The trajectory up to arrival.
    pub trajectory: Trajectory,
    /// The cell index chosen at each step t = 0..=arrival (`None` at t = 0, or without cells).
    pub cells: Vec<Option<usize>>,
}

/// Reads the trajectory up to the arrival step out of a point of the model, converting the
/// per-step velocity and control columns back to km/s and km/s².
pub fn extract(layout: &Layout, values: &[f64], dt_s: f64) -> Extracted {
    let arrival = (1..layout.arrival.len())
        .filter_map(|t| layout.arrival[t].map(|v| (t, values[v.0])))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(layout.x.len() - 1, |(t, _)| t);
    let states = (0..=arrival)
        .map(|t| State {
            position_km: [values[layout.x[t].0], values[layout.y[t].0]],
            velocity_kms: [values[layout.vx[t].0] / dt_s, values[layout.vy[t].0] / dt_s],
        })
        .collect();
    let controls_kms2 = (0..arrival)
        .map(|t| {
            let per_step = dt_s * dt_s;
            [
                values[layout.ux[t].0] / per_step,
                values[layout.uy[t].0] / per_step,
            ]
        })
        .collect();
    let cells = (0..=arrival)
        .map(|t| {
            let risk = layout.risk.as_ref()?;
            risk.fixed_cell.get(t).copied().flatten().or_else(|| {
                risk.cell
                    .get(t)?
                    .iter()
                    .max_by(|a, b| values[a.1.0].total_cmp(&values[b.1.0]))
                    .map(|&(i, _)| i)
            })
        })
        .collect();
    // With altitude layers, each step's altitude is its chosen layer's.
    let alt_m = layout.layers.as_ref().map(|l| {
        (0..=arrival)
            .map(|t| l.layer_at(values, t).map_or(f64::NAN, |k| l.alt_m[k]))
            .collect()
    });
    Extracted {
        trajectory: Trajectory {
            dt_s,
            states,
            controls_kms2,
            alt_m,
        },
        cells,
    }
}

/// [`exposure_figures`] with altitude layers: each step's plane from the table of its own
/// layer ([`RiskTable::layers`], the layer read off `Trajectory::alt_m`) and its exact risk
/// at its own altitude ([`StepRisk`]). Without layers on the table or altitudes on the
/// trajectory, [`exposure_figures`] with the scenario's risk function.
pub fn layered_exposure_figures(
    s: &Scenario,
    trajectory: &Trajectory,
    cells: &[Option<usize>],
    table: &RiskTable,
) -> ExposureFigures {
    let (Some(layers), Some(alt)) = (table.layers.as_ref(), trajectory.alt_m.as_ref()) else {
        return exposure_figures(
            trajectory,
            cells,
            table,
            &crate::risk::RiskFunction::from_scenario(s),
        );
    };
    let alt_layers = s
        .terrain
        .as_ref()
        .and_then(|t| t.loaded.as_ref())
        .map(|t| t.layers_m().to_vec())
        .unwrap_or_default();
    let models = StepRisk::of(s, trajectory);
    let mut tally = Tally::default();
    let mut escape = Some(1.0);
    for (t, st) in trajectory.states.iter().enumerate().skip(1) {
        let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
        let model = models.at(t);
        let layer = alt
            .get(t)
            .and_then(|&z| alt_layers.iter().position(|&l| (l - z).abs() <= 1e-6));
        let table_t = layer.and_then(|k| layers.get(k)).unwrap_or(table);
        let cell = cells
            .get(t)
            .copied()
            .flatten()
            .or_else(|| table_t.cell_at(x, y));
        let dl = cell.map_or(0.0, |i| table_t.value(i, x, y, vx, vy));
        let d = model.value(x, y, vx, vy);
        tally.add(dl, d, trajectory.dt_s);
        escape = match (escape, model.step_probability(x, y, vx, vy)) {
            (Some(e), Some(p)) => Some(e * (1.0 - p)),
            _ => None,
        };
    }
    ExposureFigures {
        exposure_linear: tally.linear,
        exposure_true: tally.exact,
        max_rel_linearization_error: tally.worst,
        detection_probability: escape
            .filter(|_| s.detection.has_probability())
            .map(|e| 1.0 - e),
    }
}

/// The running sums of [`exposure_figures`] and [`layered_exposure_figures`]: linearised and
/// exact exposure, and the largest relative error of D_L, step by step.
#[derive(Default)]
struct Tally {
    linear: f64,
    exact: f64,
    worst: Option<f64>,
}

impl Tally {
    /// One step with linearised risk `dl` and exact risk `d` over `dt_s`.
    fn add(&mut self, dl: f64, d: f64, dt_s: f64) {
        self.linear += dl.max(0.0) * dt_s;
        self.exact += d * dt_s;
        if d > 0.0 {
            let e = (dl - d).abs() / d;
            self.worst = Some(self.worst.map_or(e, |w| w.max(e)));
        }
    }
}

/// Exposure figures of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExposureFigures {
    /// Σ_{t=1..arrival} max(0, D_L(t))·Δt with the planes of the chosen cells.
    pub exposure_linear: f64,
    /// Σ_{t=1..arrival} D(r_t, v_t)·Δt with the exact D.
    pub exposure_true: f64,
    /// Largest |D_L − D| / D along the trajectory (`None` where D is zero everywhere on it).
    pub max_rel_linearization_error: Option<f64>,
    /// Exact probability of being detected on the mission, 1 − Π_{t=1..arrival} (1 − p_t),
    /// where the radars have P_D models (`None` with the ellipsoid's D).
    pub detection_probability: Option<f64>,
}

/// The linearised and true exposure of a trajectory. `cells` gives the chosen cell per step
/// (where the model chose one); elsewhere the cell holding the point is used.
pub fn exposure_figures<M: RiskModel + ?Sized>(
    trajectory: &Trajectory,
    cells: &[Option<usize>],
    table: &RiskTable,
    model: &M,
) -> ExposureFigures {
    let mut tally = Tally::default();
    let detection_probability = model.has_probability().then(|| {
        mission_probability(trajectory.states.iter().skip(1).filter_map(|st| {
            let ([x, y], [vx, vy]) = (st.position_km, st.velocity_kms);
            model.step_probability(x, y, vx, vy)
        }))
    });
    for (t, st) in trajectory.states.iter().enumerate().skip(1) {
        let [x, y] = st.position_km;
        let [vx, vy] = st.velocity_kms;
        let cell = cells
            .get(t)
            .copied()
            .flatten()
            .or_else(|| table.cell_at(x, y));
        let dl = cell.map_or(0.0, |i| table.value(i, x, y, vx, vy));
        let d = model.value(x, y, vx, vy);
        tally.add(dl, d, trajectory.dt_s);
    }
    ExposureFigures {
        exposure_linear: tally.linear,
        exposure_true: tally.exact,
        max_rel_linearization_error: tally.worst,
        detection_probability,
    }
}

/// J on the fitted planes at a trajectory, μ1·t_arrival + μ2·E_L (`exposure` its figures):
/// the model's objective there.
pub fn linear_objective(s: &Scenario, trajectory: &Trajectory, exposure: &ExposureFigures) -> f64 {
    s.objective
        .j(trajectory.arrival_time_s(), exposure.exposure_linear)
}

/// The scenario's display name and a short description of its size, for summaries.
pub fn scenario_line(s: &Scenario) -> String {
    format!(
        "{}: T = {} steps of {} s, {} obstacle(s), {} radar(s), {} risk cell(s), μ1 = {}, μ2 = {}",
        s.display_name(),
        s.time.horizon_steps,
        s.time.dt_s,
        s.obstacles.len() + s.polygons.len(),
        s.radars.len(),
        (s.x_breaks_km().len() - 1) * (s.y_breaks_km().len() - 1),
        s.objective.mu_time,
        s.objective.mu_risk
    )
}
