//! The `uavmilp` command, one file per subcommand, each a thin layer over the library:
//! [`args`] reads and checks the command line, the command modules call the library and
//! write its outputs, [`summary`] words the results for people and [`progress`] draws the
//! progress bars, [`outputs`] checks and writes the output files and prints. Exit codes
//! (docs/cli.md): 0 a verified trajectory was produced (optimal or an incumbent at a limit)
//! and every output written, 1 none (infeasible, a limit without an incumbent, a solver
//! failure, a trajectory the verifier rejected, or an output that could not be written
//! after solving), 2 bad input or usage, found before any work. An error's code comes from
//! its kind, in one place: [`exit_code_of`].

mod args;
mod bench;
mod certify;
mod check;
mod front;
pub(crate) mod outputs;
mod progress;
mod risk_map;
mod solve;
mod summary;
mod sweep;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

/// Exit code of bad input or usage.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run without a verified trajectory (or, for `bench`, with formulations that
/// disagree).
pub(crate) const EXIT_NO_TRAJECTORY: u8 = 1;

/// Parses the command line and runs it.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            // A closed pipe (`uavmilp --help | head -1`) is no error to report.
            let _ = e.print();
            return Ok(ExitCode::from(code));
        }
    };
    match cli.command {
        Command::Solve(args) => solve::run(args),
        Command::Check { scenario } => check::run(&scenario),
        Command::Sweep(args) => sweep::run(args),
        Command::Front(args) => front::run(args),
        Command::RiskMap(args) => risk_map::run(args),
        Command::Bench(args) => bench::run(args),
    }
}

/// Success when `ok`, else the exit code of a run without a verified trajectory.
fn exit_code(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    }
}

/// The exit code of an error that ended a run, from its kind; the one place that decides.
///
/// - The scenario (unreadable, invalid, also after the command line's overrides) and a
///   refinement or certificate that cannot run as asked: bad input, 2.
/// - The solver or the polish failing, an export or output that could not be made or written (after
///   solving: every output's name and folder are checked before): the run produced
///   nothing usable, 1.
/// - Anything else is one of the command line's own checks of its values and files,
///   written as a plain message before any work: bad input, 2.
pub fn exit_code_of(error: &anyhow::Error) -> u8 {
    for cause in error.chain() {
        if let Some(e) = cause.downcast_ref::<uavmilp::Error>() {
            return match e {
                uavmilp::Error::Scenario(_)
                | uavmilp::Error::Refine(_)
                | uavmilp::Error::Certify(_) => EXIT_BAD_INPUT,
                uavmilp::Error::Solver(_)
                | uavmilp::Error::Polish(_)
                | uavmilp::Error::Export { .. }
                | uavmilp::Error::Output { .. } => EXIT_NO_TRAJECTORY,
            };
        }
        if cause.is::<uavmilp::ScenarioError>() {
            return EXIT_BAD_INPUT;
        }
        if cause.is::<uavmilp::solver::SolverError>() {
            return EXIT_NO_TRAJECTORY;
        }
    }
    EXIT_BAD_INPUT
}

/// The exit code of a run that ended without error: `code`, unless printing its results
/// failed (not a closed pipe: a full disk behind a redirection, say), then 1.
pub fn finish(code: ExitCode) -> ExitCode {
    if outputs::print_failed() && code == ExitCode::SUCCESS {
        ExitCode::from(EXIT_NO_TRAJECTORY)
    } else {
        code
    }
}
