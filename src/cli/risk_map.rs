//! `uavmilp risk-map`: maps of the exact detection D, the fitted D_L and their relative
//! error (the paper's Figures 4 and 5), and the fit's error per cell.

use std::process::ExitCode;

use uavmilp::output::plot;
use uavmilp::risk;

use super::args::{RiskMapArgs, load};
use super::summary;

pub(crate) fn run(args: RiskMapArgs) -> anyhow::Result<ExitCode> {
    let scenario = load(args.scenario.as_deref())?;
    let written = plot::plot_risk_maps(&scenario, &args.out, &args.format)?;
    let detection = risk::RiskFunction::from_scenario(&scenario);
    let table = risk::RiskTable::from_scenario(&scenario, &detection);
    let fit = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    println!("{}", summary::fit_grid(&table, &fit.per_cell));
    println!(
        "largest relative error of the {} fit: {:.2} % (cell {})",
        match scenario.risk.fit {
            uavmilp::scenario::FitKind::LeastSquares => "least-squares",
            uavmilp::scenario::FitKind::FivePoint => "five-point",
            uavmilp::scenario::FitKind::Conservative => "conservative",
        },
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
