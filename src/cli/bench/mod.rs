//! `uavmilp bench`: every formulation on every scenario, interleaved, as a Markdown table
//! and JSON rows; exit 1 when the formulations disagree on an optimum.

mod harness;

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context;

use uavmilp::output;
use uavmilp::scenario::{Formulation, Scenario};

use super::args::BenchArgs;
use super::{exit_code, progress};

pub(crate) fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.time_limit.is_finite() && args.time_limit > 0.0,
        "--time-limit {}: expected a positive number of seconds",
        args.time_limit
    );
    let files = if args.scenarios.is_empty() {
        harness::scenario_files(Path::new("benches/scenarios")).context("benches/scenarios")?
    } else {
        args.scenarios.clone()
    };
    let scenarios = files
        .iter()
        .map(|f| Scenario::from_file(f))
        .collect::<Result<Vec<_>, _>>()?;
    let options = harness::BenchOptions {
        formulations: args
            .formulations
            .iter()
            .map(|&f| Formulation::from(f))
            .collect(),
        repeats: args.repeats.max(1),
        time_limit_s: args.time_limit,
    };
    let rows = harness::run(&scenarios, &options, &progress::Lines);
    let table = harness::markdown(&rows, &options);
    print!("{table}");
    if let Some(path) = &args.out {
        output::write_atomic(path, table.as_bytes())?;
    }
    if let Some(path) = &args.json {
        output::write_atomic(path, harness::json(&rows).as_bytes())?;
    }
    let disagreements = harness::check_agreement(&rows);
    for d in &disagreements {
        eprintln!("uavmilp: formulations disagree: {d}");
    }
    Ok(exit_code(disagreements.is_empty()))
}
