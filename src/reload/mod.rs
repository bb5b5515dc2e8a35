//! Hot reload: watching every file a scene is made of and bringing the World up to date when one
//! changes, keeping the last good scene when an edit is broken.
//!
//! Owns the file watcher (`watcher`) and the reload policy. Parsing stays in `assets` (through
//! its content-keyed cache, so only changed files are parsed again) and applying stays in
//! `ecs::sync`; it never touches wgpu or windows.

mod watcher;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;

use crate::assets::{self, AssetCache, Limits, LoadedScene, source};
use crate::core::error::Problems;
use crate::ecs::components::{Camera, CameraRig};
use crate::ecs::sync::{SyncReport, sync_scene};
pub use watcher::DEBOUNCE;
use watcher::SceneWatcher;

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

/// The reloader as non-send data of the World it keeps current, for [`apply_reload`]: the
/// watcher's channel is not `Sync`, and the reload runs on the frame's own thread.
pub struct HotReload {
    reloader: Reloader,
    /// What the last frame's reload did, for the viewer to show; taken by [`Self::take_outcome`].
    outcome: Option<ReloadOutcome>,
}

impl HotReload {
    pub fn new(reloader: Reloader) -> Self {
        Self {
            reloader,
            outcome: None,
        }
    }

    pub fn take_outcome(&mut self) -> Option<ReloadOutcome> {
        self.outcome.take()
    }

    /// The problems of the newest version of the scene, while it is broken.
    pub fn error(&self) -> Option<&Problems> {
        self.reloader.error()
    }
}

/// Applies file changes to the World; a reload that sets the scene's camera gives the camera
/// rig that camera, so the camera system that follows starts from it.
pub fn apply_reload(world: &mut World) {
    let Some(mut hot) = world.remove_non_send::<HotReload>() else {
        return;
    };
    if let Some(outcome) = hot.reloader.poll(world) {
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
    }
    world.insert_non_send(hot);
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
    pub fn start(
        scene_path: &Path,
        limits: Limits,
        world: &mut World,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let watcher = if source::is_builtin(scene_path) {
            None
        } else {
            SceneWatcher::new(wake)
                .map_err(|e| log::warn!("hot reload is off: cannot watch files: {e}"))
                .ok()
        };
        let mut reloader = Self {
            scene_path: scene_path.to_path_buf(),
            cache: AssetCache::new(limits),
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
