//! Plans the paper's scenario (Figure 6) through the library, prints its figures and writes
//! a plot: `cargo run --release --example plan_paper [OUT.svg|OUT.png]` (default
//! `paper-fig6.svg` in the current folder).

use std::path::PathBuf;
use std::process::ExitCode;

use uavmilp::output::plot::{self, Track};
use uavmilp::{PlanOptions, PlanStatus, Scenario, plan};

fn main() -> Result<ExitCode, uavmilp::Error> {
    let out = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("paper-fig6.svg"), PathBuf::from);
    let scenario = Scenario::paper_fig6();
    let report = plan(&scenario, &PlanOptions::default())?;

    println!("status      {:?}", report.status);
    if let (Some(objective), Some(bound)) = (report.objective, report.best_bound) {
        println!("objective   {objective:.6} (bound {bound:.6})");
    }
    if let Some(arrival) = report.arrival_time_s() {
        println!("arrival     {arrival} s");
    }
    if let Some(exposure) = &report.exposure {
        println!(
            "exposure    linearised {:.6e}, true {:.6e} D·s",
            exposure.exposure_linear, exposure.exposure_true
        );
    }
    println!(
        "verifier    {}",
        if report.has_verified_trajectory() {
            "passed"
        } else {
            "FAILED"
        }
    );

    let tracks = [Track {
        label: "μ2 = 2.7e4".to_string(),
        report: &report,
    }];
    plot::plot_trajectories(&scenario, &tracks, &out)?;
    println!("plot        {}", out.display());

    let good = report.status == PlanStatus::Optimal && report.has_verified_trajectory();
    Ok(if good {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
