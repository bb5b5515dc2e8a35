//! How far a load has got: the file being read and the share of it parsed, for a window to
//! show while a large model loads. Written by the loading thread, read by any other.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Shared between the thread that loads and the one that shows progress; cheap to update, so
/// a parser can report after every piece it reads.
#[derive(Debug, Default)]
pub struct LoadProgress {
    file: Mutex<Option<PathBuf>>,
    done: AtomicU64,
    total: AtomicU64,
}

/// The file being loaded and the share of it done, 0 to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressReport {
    pub file: PathBuf,
    pub share: f64,
}

impl LoadProgress {
    /// A file starts being parsed, `total` bytes of work to do.
    pub fn start(&self, file: &Path, total: usize) {
        self.done.store(0, Ordering::Relaxed);
        self.total.store(total as u64, Ordering::Relaxed);
        if let Ok(mut current) = self.file.lock() {
            *current = Some(file.to_path_buf());
        }
    }

    /// `bytes` more of the current file's work are done; parsers on several threads add to one
    /// count.
    pub fn add(&self, bytes: usize) {
        self.done.fetch_add(bytes as u64, Ordering::Relaxed);
    }

    pub fn report(&self) -> Option<ProgressReport> {
        let file = self.file.lock().ok()?.clone()?;
        let total = self.total.load(Ordering::Relaxed);
        let done = self.done.load(Ordering::Relaxed);
        let share = if total == 0 {
            0.0
        } else {
            (done as f64 / total as f64).min(1.0)
        };
        Some(ProgressReport { file, share })
    }
}
