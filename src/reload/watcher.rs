//! The file watcher: notify, debounced, watching folders (so editors that save by rename or
//! temp file still count) and, for a file whose folder does not exist yet, the nearest folder
//! above it that does (so creating the folder is seen too).
//!
//! Only events that mean a file is complete count: a write closed, a file renamed into place,
//! created or removed. A long write in progress is not read half-way, where the platform tells
//! when a write ends (Linux); elsewhere modifications count too.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Sender;
use std::time::Duration;

use notify_debouncer_full::notify::event::{AccessKind, AccessMode, ModifyKind};
use notify_debouncer_full::notify::{self, EventKind, EventKindMask, RecursiveMode};
use notify_debouncer_full::{
    Config, DebounceEventResult, Debouncer, RecommendedCache, new_debouncer_opt,
};

use crate::assets::source;

/// How long a file must be quiet before its change is taken: editors write in bursts.
pub const DEBOUNCE: Duration = Duration::from_millis(50);

/// Watches the folders of a set of files and sends the paths of changes to a channel.
pub struct SceneWatcher {
    debouncer: Debouncer<notify_debouncer_full::notify::RecommendedWatcher, RecommendedCache>,
    folders: HashSet<PathBuf>,
    files: HashSet<PathBuf>,
}

impl SceneWatcher {
    /// Each burst of changes goes to `changes` as the paths it touched, turned by `wrap` into
    /// what the channel carries.
    pub fn new<T: Send + 'static>(
        changes: Sender<T>,
        wrap: impl Fn(Vec<PathBuf>) -> T + Send + 'static,
    ) -> notify_debouncer_full::notify::Result<Self> {
        let kinds = EventKindMask::CREATE
            | EventKindMask::REMOVE
            | EventKindMask::MODIFY_NAME
            | EventKindMask::MODIFY_DATA
            | EventKindMask::ACCESS_CLOSE;
        let config = Config::default()
            .with_timeout(DEBOUNCE)
            .with_notify_config(notify::Config::default().with_event_kinds(kinds));
        let handler = move |result: DebounceEventResult| {
            let Ok(events) = result else { return };
            let paths: Vec<PathBuf> = events
                .iter()
                .filter(|e| completes_a_file(&e.kind))
                .flat_map(|e| e.paths.iter().map(|p| absolute(p)))
                .collect();
            if !paths.is_empty() {
                let _ = changes.send(wrap(paths));
            }
        };
        let debouncer = new_debouncer_opt(config, handler, RecommendedCache::new())?;
        Ok(Self {
            debouncer,
            folders: HashSet::new(),
            files: HashSet::new(),
        })
    }

    /// Watches exactly these files, given as [`absolute`] paths.
    pub fn watch<'a>(&mut self, files: impl IntoIterator<Item = &'a PathBuf>) {
        self.files = files.into_iter().cloned().collect();
        let folders: HashSet<PathBuf> = self
            .files
            .iter()
            .filter_map(|f| nearest_existing_folder(f))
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

    /// Whether a change at `path` matters: it is a watched file, or a folder on the way to one
    /// (made, removed or renamed), after which the folders to watch change too.
    pub fn matters(&self, path: &Path) -> bool {
        self.files.contains(path) || self.files.iter().any(|file| file.starts_with(path))
    }
}

fn completes_a_file(kind: &EventKind) -> bool {
    match kind {
        EventKind::Create(_) | EventKind::Remove(_) => true,
        EventKind::Modify(ModifyKind::Name(_)) => true,
        EventKind::Access(AccessKind::Close(AccessMode::Write)) => true,
        // Linux says when a write is closed; elsewhere a modification is all there is.
        EventKind::Modify(ModifyKind::Data(_) | ModifyKind::Any) => !cfg!(target_os = "linux"),
        _ => false,
    }
}

/// The file's folder, or the nearest folder above it that exists.
fn nearest_existing_folder(file: &Path) -> Option<PathBuf> {
    file.ancestors()
        .skip(1)
        .find(|folder| folder.is_dir())
        .map(Path::to_path_buf)
}

pub fn absolute(path: &Path) -> PathBuf {
    source::normalize(&std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()))
}
