//! The `phong` binary: parses the command line and hands it to [`phong::cli`].

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    phong::cli::run(phong::cli::Cli::parse())
}
