//! `amr`: parse the command line, run, and turn errors into messages and exit codes.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    amr::train::stop::default_sigpipe();
    let cli = amr::cli::Cli::parse();
    match amr::cli::execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                amr::Error::NonFinite { .. } | amr::Error::Recording(_) => ExitCode::from(1),
                amr::Error::Interrupted { signal, .. } => {
                    ExitCode::from(amr::train::stop::exit_code(signal))
                }
                _ => ExitCode::from(2),
            }
        }
    }
}
