//! The `phong` binary: parses the command line and hands it to [`phong::cli`].

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = phong::cli::Cli::parse();
    cli.init_logging();
    phong::cli::run(cli)
}
