//! The file watcher: notify, debounced, watching folders so editors that save by rename or temp
//! file still count, and reporting which of the watched files changed.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use notify_debouncer_full::notify::{EventKind, RecursiveMode};
use notify_debouncer_full::{DebounceEventResult, Debouncer, RecommendedCache, new_debouncer};

use crate::assets::source;

/// How long a file must be quiet before its change is taken: editors write in bursts.
pub const DEBOUNCE: Duration = Duration::from_millis(50);

/// Watches the folders of a set of files and reports which of those files changed.
pub struct SceneWatcher {
    debouncer: Debouncer<notify_debouncer_full::notify::RecommendedWatcher, RecommendedCache>,
    events: mpsc::Receiver<Vec<PathBuf>>,
    folders: HashSet<PathBuf>,
    files: HashSet<PathBuf>,
}

impl SceneWatcher {
    /// `wake` is called from the watcher's thread after each burst of changes (the viewer
    /// passes its event-loop proxy, so it can sleep until something happens).
    pub fn new(wake: impl Fn() + Send + 'static) -> notify_debouncer_full::notify::Result<Self> {
        let (sender, events) = mpsc::channel();
        let debouncer = new_debouncer(DEBOUNCE, None, move |result: DebounceEventResult| {
            let Ok(events) = result else { return };
            let paths: Vec<PathBuf> = events
                .iter()
                .filter(|e| !matches!(e.kind, EventKind::Access(_)))
                .flat_map(|e| e.paths.iter().cloned())
                .collect();
            if !paths.is_empty() && sender.send(paths).is_ok() {
                wake();
            }
        })?;
        Ok(Self {
            debouncer,
            events,
            folders: HashSet::new(),
            files: HashSet::new(),
        })
    }

    /// Watches exactly these files (built-in ones cannot change and are skipped).
    pub fn watch(&mut self, files: impl IntoIterator<Item = PathBuf>) {
        self.files = files
            .into_iter()
            .filter(|f| !source::is_builtin(f))
            .map(|f| absolute(&f))
            .collect();
        let folders: HashSet<PathBuf> = self
            .files
            .iter()
            .filter_map(|f| f.parent().map(Path::to_path_buf))
            .collect();
        for gone in self.folders.difference(&folders) {
            let _ = self.debouncer.unwatch(gone);
        }
        for folder in folders.difference(&self.folders) {
            if let Err(e) = self.debouncer.watch(folder, RecursiveMode::NonRecursive) {
                log::warn!("cannot watch {}: {e}", folder.display());
            }
        }
        self.folders = folders;
    }

    /// The watched files that changed since the last call, without waiting.
    pub fn changed(&self) -> Vec<PathBuf> {
        self.collect(self.events.try_iter())
    }

    /// Like [`Self::changed`], waiting up to `timeout` for a first change.
    pub fn wait_changed(&self, timeout: Duration) -> Vec<PathBuf> {
        let deadline = Instant::now() + timeout;
        loop {
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                return Vec::new();
            };
            match self.events.recv_timeout(left) {
                Ok(first) => {
                    let changed =
                        self.collect(std::iter::once(first).chain(self.events.try_iter()));
                    if !changed.is_empty() {
                        return changed;
                    }
                }
                Err(_) => return Vec::new(),
            }
        }
    }

    fn collect(&self, batches: impl Iterator<Item = Vec<PathBuf>>) -> Vec<PathBuf> {
        let mut changed: Vec<PathBuf> = batches
            .flatten()
            .map(|p| absolute(&p))
            .filter(|p| self.files.contains(p))
            .collect();
        changed.sort();
        changed.dedup();
        changed
    }
}

fn absolute(path: &Path) -> PathBuf {
    source::normalize(&std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()))
}
