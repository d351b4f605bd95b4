//! The `uavmilp` command, one file per subcommand, each a thin layer over the library:
//! [`args`] reads and checks the command line, the command modules call the library and
//! write its outputs, [`summary`] words the results for people and [`progress`] draws the
//! progress bars. Exit codes: 0 a verified trajectory was produced (optimal or an incumbent
//! at a limit), 1 none (infeasible, a limit without an incumbent, a solver failure, or a
//! trajectory the verifier rejected), 2 bad input or usage.

mod args;
mod bench;
mod check;
mod front;
mod progress;
mod risk_map;
mod solve;
mod summary;
mod sweep;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

/// Exit code of bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run without a verified trajectory (or, for `bench`, with formulations that
/// disagree).
pub(crate) const EXIT_NO_TRAJECTORY: u8 = 1;

/// Parses the command line and runs it.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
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
