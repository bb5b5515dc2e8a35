//! The `phong` binary: parses the command line and hands it to [`phong::cli`].

use std::process::ExitCode;

use clap::Parser;

/// Counts the heap, for `phong bench load`'s memory column.
#[global_allocator]
static ALLOCATOR: phong::bench::heap::CountingAllocator = phong::bench::heap::CountingAllocator;

fn main() -> ExitCode {
    give_mesa_a_runtime_dir();
    let cli = match phong::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(refusal) => return phong::cli::refused(&refusal),
    };
    cli.init_logging();
    phong::cli::run(cli)
}

/// Mesa says `XDG_RUNTIME_DIR is invalid or not set` on every device it makes where that
/// variable names no private folder of this user (a container, a CI job, `sudo`), so a new
/// user's first sight of a success would be two errors. phong points it at a folder of its own
/// instead, made 0700 in the temporary folder, before any thread starts (setting the
/// environment is only sound then). A usable one is left as it is.
fn give_mesa_a_runtime_dir() {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        use std::path::Path;
        // SAFETY: getuid has no preconditions and cannot fail.
        let uid = unsafe { libc::getuid() };
        let usable = |dir: &Path| {
            std::fs::metadata(dir)
                .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o777 == 0o700)
        };
        if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|dir| usable(Path::new(&dir))) {
            return;
        }
        let dir = std::env::temp_dir().join(format!("phong-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        if usable(&dir) {
            // SAFETY: main's first statement, before any thread exists to read the
            // environment meanwhile.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}
