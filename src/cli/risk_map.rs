//! `uavmilp risk-map`: maps of the exact detection D, the fitted D_L and their relative
//! error (the paper's Figures 4 and 5), and the fit's error per cell.

use std::process::ExitCode;

use uavmilp::output::plot;
use uavmilp::risk;

use super::args::{RiskMapArgs, load};
use super::outputs::sayln;
use super::summary;

pub(crate) fn run(args: RiskMapArgs) -> anyhow::Result<ExitCode> {
    let scenario = load(args.scenario.as_deref())?;
    let format = args.format.trim_start_matches('.').to_ascii_lowercase();
    anyhow::ensure!(
        format == "svg" || format == "png",
        "--format {}: expected svg or png",
        args.format
    );
    // The folder is made if missing: the nearest part of it that exists must be a folder.
    let existing = args
        .out
        .ancestors()
        .find(|a| a.exists() || a.as_os_str().is_empty());
    if let Some(a) = existing.filter(|a| !a.as_os_str().is_empty()) {
        anyhow::ensure!(
            a.is_dir(),
            "--out {}: {} is not a folder",
            args.out.display(),
            a.display()
        );
    }
    let written = plot::plot_risk_maps(&scenario, &args.out, &args.format)?;
    let detection = risk::RiskFunction::from_scenario(&scenario);
    let table = risk::RiskTable::from_scenario(&scenario, &detection);
    let fit = table.fit_error(&detection, scenario.vehicle.v_max_kms(), 7, 16);
    sayln!("{}", summary::fit_grid(&table, &fit.per_cell));
    sayln!(
        "largest relative error of the {} fit: {:.2} % (cell {})",
        scenario.risk.fit,
        100.0 * fit.max_rel_error,
        fit.worst_cell
    );
    for path in written {
        sayln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
