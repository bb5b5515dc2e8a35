//! Hot reload: watching every file a scene is made of and bringing the World up to date when one
//! changes, keeping the last good scene when an edit is broken.
//!
//! Owns the file watcher (`watcher`), the loader thread that parses on it (`loader`) and the
//! reload policy. Parsing stays in `assets` (through its content-keyed cache, so only changed
//! files are parsed again) and applying stays in `ecs::sync`, on the frame's own thread; it
//! never touches wgpu or windows.

mod loader;
mod watcher;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;

use crate::assets::{Limits, LoadProgress, LoadedScene, Overrides, ProgressReport};
use crate::core::error::Problems;
use crate::ecs::components::{FrameInput, Playback};
use crate::ecs::sync::{SyncReport, sync_scene};
use loader::{Loaded, Signal};
pub use watcher::DEBOUNCE;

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

impl ReloadOutcome {
    /// What a failed reload adds after its problems.
    pub const KEEPING: &str = "(keeping the last good scene)";
}

impl std::fmt::Display for ReloadOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Applied {
                changed_files,
                report,
                took,
            } => {
                if changed_files.is_empty() {
                    return write!(
                        f,
                        "loaded in {:.1} ms: {} entities",
                        took.as_secs_f64() * 1e3,
                        report.spawned
                    );
                }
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
            Self::Failed(problems) => write!(f, "{problems}\n{}", Self::KEEPING),
        }
    }
}

/// The reloader as non-send data of the World it keeps current, for [`apply_reload`]: the
/// watcher's channel is not `Sync`, and the reload runs on the frame's own thread.
pub struct HotReload {
    reloader: Reloader,
    /// What the reloads of the last frame did, for the viewer to show; taken by
    /// [`Self::take_outcomes`].
    outcomes: Vec<ReloadOutcome>,
}

impl HotReload {
    pub fn new(reloader: Reloader) -> Self {
        Self {
            reloader,
            outcomes: Vec::new(),
        }
    }

    pub fn take_outcomes(&mut self) -> Vec<ReloadOutcome> {
        std::mem::take(&mut self.outcomes)
    }

    /// The problems of the newest version of the scene, while it is broken.
    pub fn error(&self) -> Option<&Problems> {
        self.reloader.error()
    }

    pub fn reloader(&self) -> &Reloader {
        &self.reloader
    }
}

/// Applies finished loads to the World; a load that sets the scene's camera gives the camera
/// rig that camera, so the camera system that follows starts from it.
pub fn apply_reload(world: &mut World) {
    let Some(mut hot) = world.remove_non_send::<HotReload>() else {
        return;
    };
    let first_scene = hot.reloader.scene().is_none();
    for outcome in hot.reloader.poll(world) {
        if let ReloadOutcome::Applied { report, .. } = &outcome {
            if report.camera_changed {
                // Also the first camera of a scene that was broken at launch.
                crate::ecs::rig_from_scene_camera(world);
            }
            if first_scene {
                start_playback_now(world);
            }
            log::info!("{outcome}");
        }
        hot.outcomes.push(outcome);
    }
    world.insert_non_send(hot);
}

/// The first scene to load starts its time at this frame, however long the load took (or the
/// window was open before a scene was dropped on it).
fn start_playback_now(world: &mut World) {
    let now = world
        .get_resource::<FrameInput>()
        .map(|input| input.elapsed);
    if let (Some(now), Some(mut playback)) = (now, world.get_resource_mut::<Playback>()) {
        playback.restart(now);
    }
}

/// Keeps a World in step with a scene file and its assets, with the loading done on a thread
/// of its own.
pub struct Reloader {
    loads: Receiver<Loaded>,
    /// Stops the loader thread when the reloader goes.
    signals: Sender<Signal>,
    last_good: Option<LoadedScene>,
    error: Option<Problems>,
    progress: Arc<LoadProgress>,
}

impl Reloader {
    /// Loads the scene into `world` (waiting for that first load) and starts watching it. A
    /// scene broken at launch is watched all the same, and loads as soon as an edit fixes it.
    pub fn start(
        scene_path: &Path,
        limits: Limits,
        world: &mut World,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let mut reloader = Self::start_loading(scene_path, limits, wake);
        reloader.wait_for_first(world);
        reloader
    }

    /// Waits for the first load and applies it.
    pub fn wait_for_first(&mut self, world: &mut World) {
        if let Ok(first) = self.loads.recv() {
            self.apply(world, first);
        }
    }

    /// Starts loading and watching the scene without waiting: the first load arrives through
    /// [`Self::poll`] like every later one, so a window can show while a large model loads.
    pub fn start_loading(
        scene_path: &Path,
        limits: Limits,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        Self::start_loading_with(scene_path, limits, Overrides::default(), wake)
    }

    /// Like [`Self::start_loading`], every version loaded with the command line's `overrides`
    /// over what it says (`--color`, `--background`, `--up`, `--strict`).
    pub fn start_loading_with(
        scene_path: &Path,
        limits: Limits,
        overrides: Overrides,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let (sender, loads) = channel();
        let progress = Arc::new(LoadProgress::default());
        let signals = loader::spawn(
            scene_path,
            limits,
            overrides,
            progress.clone(),
            sender,
            wake,
        );
        Self {
            loads,
            signals,
            last_good: None,
            error: None,
            progress,
        }
    }

    /// How far the load under way has got.
    pub fn progress(&self) -> Option<ProgressReport> {
        self.progress.report()
    }

    /// Whether the first load is still under way: nothing loaded, nothing refused.
    pub fn is_loading(&self) -> bool {
        self.last_good.is_none() && self.error.is_none()
    }

    /// The problems of the newest version, while it is broken.
    pub fn error(&self) -> Option<&Problems> {
        self.error.as_ref()
    }

    /// The scene the World holds, once one has loaded.
    pub fn scene(&self) -> Option<&LoadedScene> {
        self.last_good.as_ref()
    }

    /// Applies every load finished since the last call, in order; what each did.
    pub fn poll(&mut self, world: &mut World) -> Vec<ReloadOutcome> {
        let finished: Vec<Loaded> = self.loads.try_iter().collect();
        finished
            .into_iter()
            .map(|loaded| self.apply(world, loaded))
            .collect()
    }

    /// Waits up to `timeout` for the next finished load and applies it.
    pub fn wait(&mut self, world: &mut World, timeout: Duration) -> Option<ReloadOutcome> {
        let loaded = self.loads.recv_timeout(timeout).ok()?;
        Some(self.apply(world, loaded))
    }

    fn apply(&mut self, world: &mut World, loaded: Loaded) -> ReloadOutcome {
        let started = Instant::now();
        match loaded.result {
            Ok(scene) => {
                let report = sync_scene(world, &scene);
                for warning in &scene.warnings {
                    log::warn!(
                        target: crate::core::error::DIAGNOSTICS,
                        "{}",
                        warning.diagnostic(crate::core::error::Severity::Warning)
                    );
                }
                self.last_good = Some(scene);
                self.error = None;
                ReloadOutcome::Applied {
                    changed_files: loaded.changed_files,
                    report,
                    took: loaded.took + started.elapsed(),
                }
            }
            Err(problems) => {
                self.error = Some(problems.clone());
                ReloadOutcome::Failed(problems)
            }
        }
    }
}

impl Drop for Reloader {
    fn drop(&mut self) {
        let _ = self.signals.send(Signal::Stop);
    }
}
