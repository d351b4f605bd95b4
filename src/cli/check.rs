//! `uavmilp check`: validates a scenario and shows its size, its risk fit and any obvious
//! infeasibility, without solving. A scenario the quick checks prove infeasible says so on
//! its first line and exits 1, as a solve of it would.

use std::path::Path;
use std::process::ExitCode;

use uavmilp::analysis::Analysis;
use uavmilp::model::{self, BuildOptions};
use uavmilp::scenario::Formulation;
use uavmilp::{risk, solution};

use super::args::load;
use super::outputs::{say, sayln};
use super::summary;

pub(crate) fn run(path: &Path) -> anyhow::Result<ExitCode> {
    let s = load(Some(path))?;
    let detection = risk::RiskFunction::from_scenario(&s);
    let table = risk::RiskTable::from_scenario(&s, &detection);
    let analysis = Analysis::of(&s, &table);
    let infeasible = analysis.obvious_infeasibility();
    let fit = table.fit_error(&detection, s.vehicle.v_max_kms(), 7, 16);
    match &infeasible {
        Some(cause) => sayln!("{}: infeasible: {cause}", path.display()),
        None => sayln!("{}: valid", path.display()),
    }
    sayln!("  {}", solution::scenario_line(&s));
    if s.detection.has_probability() {
        let cap = s
            .objective
            .detection_probability_max
            .map_or(String::new(), |p| {
                format!(
                    "; P_detect ≤ {p} is the budget Σ g_t ≤ {:.6e}",
                    uavmilp::risk::probability::exposure_of_probability(p)
                )
            });
        sayln!(
            "  risk: every radar has a P_D model; the cells fit g/Δt with g = −ln(1 − p) per step{cap}"
        );
    }
    say!("{}", summary::fit_grid(&table, &fit.per_cell));
    sayln!(
        "  fit error up to {:.2} % (cell {})",
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    match infeasible {
        Some(_) => Ok(ExitCode::from(super::EXIT_NO_TRAJECTORY)),
        None => {
            match s.receding {
                // What `solve` does with a [receding] table: no whole-horizon model at all.
                Some(r) => sayln!(
                    "  model: receding horizon from [receding] (as `solve` plans it): one MILP of \
                     {} steps per re-plan, {} step(s) flown from each, {}; no whole-horizon model \
                     is built",
                    r.horizon_steps,
                    r.execute_steps,
                    if r.cost_to_go {
                        "visibility-graph cost-to-go"
                    } else {
                        "straight-line time to the target as terminal cost"
                    }
                ),
                None => sayln!("  model: {}", model_line(&analysis)),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The size of what `solve` would build: with the decomposed formulation, the first MILP of
/// its search (the earliest arrival step the bounds leave); else the one whole-horizon MILP.
fn model_line(analysis: &Analysis) -> String {
    let s = analysis.scenario();
    let size = |built: &model::Built| solution::ModelSize::of(built);
    match s.model.formulation {
        Formulation::Decomposed => {
            let horizon = s.time.horizon_steps as usize;
            let first = (analysis.earliest_arrival()..=horizon).find_map(|t| {
                model::build_from(analysis, BuildOptions::strengthened(Some(t)))
                    .ok()
                    .map(|b| (t, size(&b)))
            });
            match first {
                Some((t, m)) => format!(
                    "decomposed formulation, one MILP per arrival step from step {t}; the first has \
                     {} rows, {} columns, {} binaries (before its grid-path cuts)",
                    m.rows, m.columns, m.binaries
                ),
                None => format!(
                    "decomposed formulation: the bounds prove every arrival step up to {horizon} \
                     infeasible"
                ),
            }
        }
        f => {
            let (name, options) = match f {
                Formulation::Paper => ("paper", BuildOptions::paper()),
                _ => ("canonical", BuildOptions::canonical()),
            };
            match model::build_from(analysis, options) {
                Ok(b) => {
                    let m = size(&b);
                    format!(
                        "{name} formulation, one MILP over the horizon: {} rows, {} columns, {} \
                         binaries",
                        m.rows, m.columns, m.binaries
                    )
                }
                Err(e) => format!("{name} formulation: {}", e.0),
            }
        }
    }
}
