//! The `uavmilp` command: a thin layer over the library (see `cli`).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(code) => code,
        Err(error) => {
            eprintln!("uavmilp: error: {error:#}");
            ExitCode::from(cli::EXIT_BAD_INPUT)
        }
    }
}
