//! Hot reload: watching every file a scene is made of and bringing the World up to date when one
//! changes, keeping the last good scene when an edit is broken.
//!
//! Owns the file watcher (notify, debounced; folders are watched so editors that save by rename
//! or temp file still count) and the reload policy. Parsing stays in `assets` (through its
//! content-keyed cache, so only changed files are parsed again) and applying stays in
//! `ecs::spawn`; it never touches wgpu or windows.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use notify_debouncer_full::notify::{EventKind, RecursiveMode};
use notify_debouncer_full::{DebounceEventResult, Debouncer, RecommendedCache, new_debouncer};

use crate::assets::{self, AssetCache, LoadedScene};
use crate::ecs::components::{Camera, CameraRig};
use crate::ecs::spawn::{SyncReport, sync_scene};
use crate::error::Problems;
use crate::source;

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

/// What one reload did.
#[derive(Debug)]
pub enum ReloadOutcome {
    Applied {
        changed_files: Vec<PathBuf>,
        report: SyncReport,
        took: Duration,
    },
    /// The edit is broken: the World still holds the last good scene.
    Failed(Problems),
}

impl std::fmt::Display for ReloadOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Applied {
                changed_files,
                report,
                took,
            } => {
                let files: Vec<String> = changed_files
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
                write!(
                    f,
                    "reloaded {} in {:.1} ms: {} spawned, {} updated, {} despawned",
                    files.join(", "),
                    took.as_secs_f64() * 1e3,
                    report.spawned,
                    report.updated,
                    report.despawned
                )?;
                if report.camera_changed {
                    write!(f, "; the view moved to the scene's new camera")?;
                }
                Ok(())
            }
            Self::Failed(problems) => write!(f, "{problems}\n(keeping the last good scene)"),
        }
    }
}

/// The reloader as a resource of the World it keeps current, for [`apply_reload`]. The mutex
/// only makes it `Sync`: the watcher's channel is not, and one system uses it at a time.
#[derive(Resource)]
pub struct HotReload {
    reloader: std::sync::Mutex<Reloader>,
    /// What the last frame's reload did, for the viewer to show; taken by [`Self::take_outcome`].
    outcome: Option<ReloadOutcome>,
}

impl HotReload {
    pub fn new(reloader: Reloader) -> Self {
        Self {
            reloader: std::sync::Mutex::new(reloader),
            outcome: None,
        }
    }

    pub fn take_outcome(&mut self) -> Option<ReloadOutcome> {
        self.outcome.take()
    }

    /// The problems of the newest version of the scene, while it is broken.
    pub fn error(&mut self) -> Option<Problems> {
        self.reloader.get_mut().ok()?.error().cloned()
    }
}

/// Applies file changes to the World; a reload that sets the scene's camera gives the camera
/// rig that camera, so the camera system that follows starts from it.
pub fn apply_reload(world: &mut World) {
    world.resource_scope(|world, mut hot: Mut<HotReload>| {
        let Ok(reloader) = hot.reloader.get_mut() else {
            return;
        };
        let Some(outcome) = reloader.poll(world) else {
            return;
        };
        if let ReloadOutcome::Applied { report, .. } = &outcome
            && report.camera_changed
        {
            // Also the first camera of a scene that was broken at launch.
            if let Some(camera) = world.query::<&Camera>().iter(world).next().copied() {
                world.insert_resource(CameraRig::from_camera(&camera));
            }
        }
        log::info!("{outcome}");
        hot.outcome = Some(outcome);
    });
}

/// Keeps a World in step with a scene file and its assets.
pub struct Reloader {
    scene_path: PathBuf,
    cache: AssetCache,
    watcher: Option<SceneWatcher>,
    last_good: Option<LoadedScene>,
    error: Option<Problems>,
}

impl Reloader {
    /// Loads the scene into `world` and starts watching it. A scene broken at launch is watched
    /// all the same, and loads as soon as an edit fixes it.
    pub fn start(scene_path: &Path, world: &mut World, wake: impl Fn() + Send + 'static) -> Self {
        let watcher = if source::is_builtin(scene_path) {
            None
        } else {
            SceneWatcher::new(wake)
                .map_err(|e| log::warn!("hot reload is off: cannot watch files: {e}"))
                .ok()
        };
        let mut reloader = Self {
            scene_path: scene_path.to_path_buf(),
            cache: AssetCache::default(),
            watcher,
            last_good: None,
            error: None,
        };
        reloader.reload(world, Vec::new());
        reloader
    }

    /// The problems of the newest version, while it is broken.
    pub fn error(&self) -> Option<&Problems> {
        self.error.as_ref()
    }

    /// The scene the World holds, once one has loaded.
    pub fn scene(&self) -> Option<&LoadedScene> {
        self.last_good.as_ref()
    }

    /// Reloads if a watched file changed since the last call.
    pub fn poll(&mut self, world: &mut World) -> Option<ReloadOutcome> {
        let changed = self.watcher.as_ref()?.changed();
        (!changed.is_empty()).then(|| self.reload(world, changed))
    }

    /// Waits up to `timeout` for a change, then reloads.
    pub fn wait(&mut self, world: &mut World, timeout: Duration) -> Option<ReloadOutcome> {
        let changed = self.watcher.as_ref()?.wait_changed(timeout);
        (!changed.is_empty()).then(|| self.reload(world, changed))
    }

    fn reload(&mut self, world: &mut World, changed_files: Vec<PathBuf>) -> ReloadOutcome {
        let started = Instant::now();
        let result = assets::load_scene_cached(&self.scene_path, &mut self.cache);
        let outcome = match result {
            Ok(scene) => {
                let report = sync_scene(world, &scene);
                for warning in &scene.warnings {
                    log::warn!("{warning}");
                }
                self.last_good = Some(scene);
                self.error = None;
                ReloadOutcome::Applied {
                    changed_files,
                    report,
                    took: started.elapsed(),
                }
            }
            Err(problems) => {
                self.error = Some(problems.clone());
                ReloadOutcome::Failed(problems)
            }
        };
        self.rewatch();
        outcome
    }

    /// Watches the scene file, every file of the last good version, every file the newest
    /// version read, and every file it complained about (a missing texture starts to count once
    /// it appears).
    fn rewatch(&mut self) {
        let Some(watcher) = &mut self.watcher else {
            return;
        };
        let mut files = vec![self.scene_path.clone()];
        files.extend(self.last_good.iter().flat_map(|s| s.files.iter().cloned()));
        files.extend(self.cache.last_files().iter().cloned());
        files.extend(
            self.error
                .iter()
                .flat_map(|p| p.0.iter().map(|e| e.path.clone())),
        );
        watcher.watch(files);
    }
}
