//! The `uavmilp` command: a thin layer over the library (see `cli`).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(code) => cli::finish(code),
        Err(error) => {
            cli::outputs::tellln!("uavmilp: error: {error:#}");
            ExitCode::from(cli::exit_code_of(&error))
        }
    }
}
