//! `phong bench`: measurements printed as tables, each next to a baseline taken in the same run
//! on the same machine, so the figures read as ratios rather than absolute promises.
//!
//! Owns the measuring loops and the scenes they generate; the work measured is the engine's own
//! (the real file watcher, the reloader, the loader, the renderer). One file per benchmark.

mod bare;
mod entities;
mod frame;
pub mod heap;
mod load;
mod many_cubes;
mod moving;
mod reload;

use std::time::Duration;

pub use entities::entities;
pub use frame::frame_cost;
pub use load::{generated_obj, obj_loading};
pub use many_cubes::{many_parts_obj, write_many_cubes};
pub use moving::{moving_frame_cost, orbit_shadow_cost};
pub use reload::{TextureEdits, reload_latency};

fn ms(duration: Duration) -> f64 {
    duration.as_secs_f64() * 1e3
}

/// The CPU time every thread of this process has used so far, in ms: on a software adapter,
/// which rasterizes on the CPU's cores, a frame's work, steadier than its wall time on a shared
/// machine. Zero where the clock is missing.
fn process_cpu_ms() -> f64 {
    #[cfg(target_os = "linux")]
    {
        let mut now = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec, which `now` is.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut now) } == 0 {
            return now.tv_sec as f64 * 1e3 + now.tv_nsec as f64 / 1e6;
        }
    }
    0.0
}

/// The sample at percentile `p` (nearest rank) of `samples`, which must not be empty.
fn percentile(samples: &[f64], p: f64) -> f64 {
    let mut sorted = samples.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank]
}

/// Starts the count of [`peak_rss_mb`] again from what the process holds now (Linux 4.0 on;
/// elsewhere the peak stays the process's).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The most memory this process has held at once (Linux's VmHWM) since the last
/// [`reset_peak_rss`], in MB; `None` where there is no such count.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1e3)
}
