//! `uavmilp bench`: every formulation on every scenario, interleaved, as a Markdown table
//! and JSON rows; exit 1 when the formulations disagree on an optimum. With `--certify TOL`,
//! each named scenario's certificate instead ([`certificates`]).

mod certificates;
mod harness;

use std::path::Path;
use std::process::ExitCode;

use uavmilp::scenario::{Formulation, Scenario};

use super::args::BenchArgs;
use super::outputs::{self, Kind, Outputs, say, tellln};
use super::{exit_code, progress};

/// The suite `bench` runs without scenario files, relative to the current folder.
const SUITE: &str = "benches/scenarios";

pub(crate) fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.time_limit.is_finite() && args.time_limit > 0.0,
        "--time-limit {}: expected a positive number of seconds",
        args.time_limit
    );
    anyhow::ensure!(
        args.repeats >= 1,
        "--repeats {}: expected at least 1 run of each formulation on each scenario",
        args.repeats
    );
    let mut outputs = Outputs::default();
    outputs.add("--out", args.out.as_ref(), Kind::Text);
    outputs.add("--json", args.json.as_ref(), Kind::Text);
    outputs.check()?;
    if let Some(tolerance) = args.certify {
        return run_certificates(&args, tolerance);
    }
    let files = if args.scenarios.is_empty() {
        harness::scenario_files(Path::new(SUITE)).map_err(|e| {
            let cwd = std::env::current_dir()
                .map_or_else(|_| "the current folder".into(), |d| d.display().to_string());
            anyhow::anyhow!(
                "{SUITE}: {e}: without scenario files `bench` runs every .toml in {SUITE}/ \
                 relative to the current folder ({cwd}); run it from the repository's root, or \
                 name the files (`uavmilp bench path/to/*.toml`)"
            )
        })?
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
        repeats: args.repeats,
        time_limit_s: args.time_limit,
        threads: args.threads,
    };
    let rows = harness::run(&scenarios, &options, &progress::Lines);
    let table = harness::markdown(&rows, &options);
    print_and_write(&args, &table, || harness::json(&rows))?;
    let disagreements = harness::check_agreement(&rows);
    for d in &disagreements {
        tellln!("uavmilp: formulations disagree: {d}");
    }
    Ok(exit_code(disagreements.is_empty()))
}

/// `bench --certify TOL FILES...`: the certificates, their table and JSON.
fn run_certificates(args: &BenchArgs, tolerance: f64) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        tolerance.is_finite() && (0.0..1.0).contains(&tolerance),
        "--certify {tolerance}: expected a relative gap in [0, 1), such as 0.05"
    );
    anyhow::ensure!(
        !args.scenarios.is_empty(),
        "--certify: name the scenario files to certify (`uavmilp bench --certify 0.05 \
         path/to/*.toml`); the suite in {SUITE}/ is for comparing formulations"
    );
    let scenarios = args
        .scenarios
        .iter()
        .map(|f| Scenario::from_file(f))
        .collect::<Result<Vec<_>, _>>()?;
    let rows = certificates::run(&scenarios, tolerance, args.time_limit, args.threads, &|r| {
        tellln!(
            "certificate {}: gap {} after {} round(s), {:.1} s; {}",
            r.scenario,
            r.gap
                .map_or_else(|| "none".into(), |g| format!("{:.3} %", 100.0 * g)),
            r.rounds,
            r.time_s,
            r.error.as_deref().unwrap_or(&r.stop)
        );
    });
    let table = certificates::markdown(&rows, args.time_limit, args.threads);
    print_and_write(args, &table, || certificates::json(&rows))?;
    Ok(exit_code(rows.iter().all(|r| r.error.is_none())))
}

/// Prints the Markdown table and writes it to `--out` and the JSON rows to `--json`.
fn print_and_write(
    args: &BenchArgs,
    table: &str,
    json: impl FnOnce() -> String,
) -> anyhow::Result<()> {
    say!("{table}");
    let mut written = Vec::new();
    if let Some(path) = &args.out {
        written.push((path.clone(), table.as_bytes().to_vec()));
    }
    if let Some(path) = &args.json {
        written.push((path.clone(), json().into_bytes()));
    }
    outputs::write(written)?;
    Ok(())
}
