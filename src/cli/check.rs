//! `uavmilp check`: validates a scenario and shows its size, its risk fit and any obvious
//! infeasibility, without solving.

use std::path::Path;
use std::process::ExitCode;

use uavmilp::{model, risk, solution};

use super::args::load;
use super::outputs::{say, sayln};
use super::summary;

pub(crate) fn run(path: &Path) -> anyhow::Result<ExitCode> {
    let s = load(Some(path))?;
    let detection = risk::RiskFunction::from_scenario(&s);
    let table = risk::RiskTable::from_scenario(&s, &detection);
    let built = model::build(&s, &table);
    let size = solution::ModelSize::of(&built);
    let fit = table.fit_error(&detection, s.vehicle.v_max_kms(), 7, 16);
    sayln!("{}: valid", path.display());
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
        "  model: {} rows, {} columns, {} binaries; fit error up to {:.2} % (cell {})",
        size.rows,
        size.columns,
        size.binaries,
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    if let Some(cause) = uavmilp::analysis::Analysis::of(&s, &table).obvious_infeasibility() {
        sayln!("  infeasible: {cause}");
    }
    Ok(ExitCode::SUCCESS)
}
