//! What phong does when told to stop (SIGINT, SIGTERM, SIGHUP): removes the files it had not
//! finished writing, says which, and exits with the shell's code for the signal (128 + its
//! number: 130, 143, 129). Frames already written are whole files and stay; a GIF grows in a
//! temporary file put in place only when it is finished, so an interrupted one is removed and
//! never appears.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crate::core::terminal;

/// Starts the thread that meets the signals. Without it (it could not be started) a signal
/// ends phong as it would end any program, unfinished files left behind, which is said.
pub fn remove_unfinished_files_on_stop() {
    let started = Signals::new([SIGINT, SIGTERM, SIGHUP]).and_then(|mut signals| {
        std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    stop(signal);
                }
            })
    });
    if let Err(e) = started {
        log::warn!("cannot meet signals, so a stopped render may leave .phong-* files: {e}");
    }
}

fn stop(signal: i32) -> ! {
    let name = match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "SIGHUP",
    };
    for destination in crate::output::remove_unfinished() {
        terminal::eprint(&format!(
            "phong: stopped by {name}: {} was not finished and is not written",
            destination.display()
        ));
    }
    // SAFETY: _exit ends the process at once, which is the point: exit() would run the graphics
    // driver's exit handlers while another thread may be inside it. Everything phong printed
    // has been flushed, line by line.
    unsafe { libc::_exit(128 + signal) }
}
