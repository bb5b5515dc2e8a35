//! The `phong` binary: parses the command line and hands it to [`phong::cli`].

use std::process::ExitCode;

use clap::Parser;

/// Counts the heap, for `phong bench load`'s memory column.
#[global_allocator]
static ALLOCATOR: phong::bench::heap::CountingAllocator = phong::bench::heap::CountingAllocator;

fn main() -> ExitCode {
    let cli = phong::cli::Cli::parse();
    cli.init_logging();
    phong::cli::run(cli)
}
