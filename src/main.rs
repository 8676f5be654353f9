//! `amr`: parse the command line, run, and turn errors into messages and exit codes.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    amr::cli::signals::default_sigpipe();
    let cli = amr::cli::Cli::parse();
    match amr::cli::execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(amr::cli::exit_code(&e))
        }
    }
}
