//! The loader thread: it watches a scene's files, loads the scene whenever one of them is
//! complete again, and hands each finished load to the frame, so parsing a large OBJ never
//! stalls a frame.
//!
//! Each load watches before it reads: the files of the version before are watched already, so a
//! change during the load is seen and loads again; files this version names for the first time
//! are watched right after, then read once more, and a load that raced an edit to one of them
//! is done again.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use super::watcher::{SceneWatcher, absolute};
use crate::assets::{self, AssetCache, Limits, LoadProgress, LoadedScene, Overrides, source};
use crate::core::error::Problems;

/// How often a load is done again when files keep changing under it, before it is handed over
/// as it is (the next change loads again anyway).
const MAX_ATTEMPTS: usize = 4;

/// What reaches the loader thread.
pub(super) enum Signal {
    /// Paths touched by a burst of file events.
    Changed(Vec<PathBuf>),
    /// The reloader is gone: stop.
    Stop,
}

/// One finished load.
pub(super) struct Loaded {
    pub result: Result<LoadedScene, Problems>,
    /// The watched files whose change started it (none for the first load).
    pub changed_files: Vec<PathBuf>,
    pub took: Duration,
}

/// Starts the thread; returns the sender that stops it. `wake` is called after each load is
/// sent, so a sleeping event loop can take it.
pub(super) fn spawn(
    scene_path: &Path,
    limits: Limits,
    overrides: Overrides,
    progress: Arc<LoadProgress>,
    loads: Sender<Loaded>,
    wake: impl Fn() + Send + 'static,
) -> Sender<Signal> {
    let (signals, incoming) = channel();
    let watcher = if source::is_builtin(scene_path) {
        None
    } else {
        SceneWatcher::new(signals.clone(), Signal::Changed)
            .map_err(|e| log::warn!("hot reload is off: cannot watch files: {e}"))
            .ok()
    };
    let mut thread = LoaderThread {
        scene_path: scene_path.to_path_buf(),
        overrides,
        cache: AssetCache::new(limits).reporting_to(progress),
        watcher,
        watched: HashSet::new(),
        named_by_absolute: HashMap::new(),
        last_good_files: Vec::new(),
    };
    let spawned = std::thread::Builder::new()
        .name("phong loader".into())
        .spawn(move || thread.run(&incoming, &loads, &wake));
    if let Err(e) = spawned {
        log::error!("cannot start the loader thread: {e}");
    }
    signals
}

struct LoaderThread {
    scene_path: PathBuf,
    /// What the command line asked over every version of the scene.
    overrides: Overrides,
    cache: AssetCache,
    watcher: Option<SceneWatcher>,
    /// The files watched, as the loads name them.
    watched: HashSet<PathBuf>,
    /// The watched files by their absolute path, which is how the watcher names them.
    named_by_absolute: HashMap<PathBuf, PathBuf>,
    last_good_files: Vec<PathBuf>,
}

/// How far below the frame's threads loads run: the weight of nice 10 is a tenth of nice 0's.
#[cfg(target_os = "linux")]
const LOAD_NICENESS: libc::c_int = 10;

/// Lowers the calling thread's priority, and so that of the threads it starts to parse a file
/// over the cores, which inherit it: a parse then takes the CPU a frame leaves, instead of half
/// of it when both want every core (lavapipe's raster threads among them).
fn yield_to_frames() {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: setpriority reads its three integer arguments and nothing else; on Linux,
        // PRIO_PROCESS with 0 names the calling thread.
        let failed = unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, LOAD_NICENESS) } != 0;
        if failed {
            log::debug!(
                "loads run at the frame's priority: {}",
                std::io::Error::last_os_error()
            );
        }
    }
}

impl LoaderThread {
    fn run(&mut self, incoming: &Receiver<Signal>, loads: &Sender<Loaded>, wake: &dyn Fn()) {
        yield_to_frames();
        self.watch(std::iter::once(self.scene_path.clone()).collect());
        let mut changed_files = Vec::new();
        loop {
            let started = Instant::now();
            let result = self.load_until_settled();
            if let Ok(scene) = &result {
                self.last_good_files = scene.files.clone();
            }
            self.cache.keep_only(&self.watched);
            let loaded = Loaded {
                result,
                changed_files: std::mem::take(&mut changed_files),
                took: started.elapsed(),
            };
            if loads.send(loaded).is_err() {
                return;
            }
            wake();
            changed_files = loop {
                let Some(paths) = self.next_change(incoming) else {
                    return;
                };
                // Saving by rename can report one edit in two bursts; bytes that are the same
                // as those loaded need no load.
                if !paths.iter().all(|p| self.cache.unchanged_since_load(p)) {
                    break paths;
                }
            };
        }
    }

    /// Waits for changes that matter and returns their paths; `None` when told to stop (or
    /// when there is nothing to watch).
    fn next_change(&self, incoming: &Receiver<Signal>) -> Option<Vec<PathBuf>> {
        let watcher = self.watcher.as_ref()?;
        loop {
            let Signal::Changed(paths) = incoming.recv().ok()? else {
                return None;
            };
            let mut relevant: Vec<PathBuf> = self.relevant(watcher, paths);
            if relevant.is_empty() {
                continue;
            }
            // Bursts queued meanwhile are taken with this one.
            loop {
                match incoming.try_recv() {
                    Ok(Signal::Changed(more)) => relevant.extend(self.relevant(watcher, more)),
                    Ok(Signal::Stop) => return None,
                    Err(_) => break,
                }
            }
            relevant.sort();
            relevant.dedup();
            return Some(relevant);
        }
    }

    /// The paths among `paths` that matter, named as the loads name them (a folder on the way
    /// to a watched file keeps its absolute path).
    fn relevant(&self, watcher: &SceneWatcher, paths: Vec<PathBuf>) -> Vec<PathBuf> {
        paths
            .into_iter()
            .filter(|p| watcher.matters(p))
            .map(|p| self.named_by_absolute.get(&p).cloned().unwrap_or(p))
            .collect()
    }

    fn load_until_settled(&mut self) -> Result<LoadedScene, Problems> {
        let mut attempt = 1;
        loop {
            let result =
                assets::load_scene_with(&self.scene_path, &mut self.cache, &self.overrides);
            let files = self.files_to_watch(&result);
            // A file new to the watcher may have changed before it was watched; and a load that
            // failed may have read a file while an editor rewrote it (a version that never
            // existed whole, not one to report): either is read again. A good load that raced
            // an edit needs nothing, as the watcher reports the edit.
            let suspect: Vec<PathBuf> = files
                .iter()
                .filter(|f| result.is_err() || !self.watched.contains(*f))
                .cloned()
                .collect();
            self.watch(files);
            let raced = self.cache.changed_since_load(&suspect);
            if raced.is_empty() || attempt == MAX_ATTEMPTS {
                return result;
            }
            log::info!(
                "{} changed while it was read; loading again",
                raced[0].display()
            );
            attempt += 1;
        }
    }

    /// The scene file, every file of the last good version, every file the newest version read
    /// or tried to read, and every file it complained about (a missing texture counts once it
    /// appears).
    fn files_to_watch(&self, result: &Result<LoadedScene, Problems>) -> HashSet<PathBuf> {
        let mut files: HashSet<PathBuf> = HashSet::from([self.scene_path.clone()]);
        files.extend(self.last_good_files.iter().cloned());
        files.extend(self.cache.last_files().iter().cloned());
        if let Err(problems) = result {
            files.extend(problems.errors.iter().map(|e| e.path.clone()));
        }
        files
    }

    fn watch(&mut self, files: HashSet<PathBuf>) {
        // Built-in files cannot change: only files on disk are watched.
        self.named_by_absolute = files
            .iter()
            .filter(|f| !source::is_builtin(f))
            .map(|f| (absolute(f), f.clone()))
            .collect();
        if let Some(watcher) = &mut self.watcher {
            watcher.watch(self.named_by_absolute.keys());
        }
        self.watched = files;
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// The nice value of each of this process's threads of that name, from /proc.
    fn niceness_of_threads_named(name: &str) -> Vec<i64> {
        let mut found = Vec::new();
        for task in std::fs::read_dir("/proc/self/task").unwrap().flatten() {
            let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
            if comm.trim() != name {
                continue;
            }
            let stat = std::fs::read_to_string(task.path().join("stat")).unwrap();
            // The fields after the parenthesised name; nice is the 19th field of the line.
            let after_name = &stat[stat.rfind(')').unwrap() + 2..];
            found.push(after_name.split(' ').nth(16).unwrap().parse().unwrap());
        }
        found
    }

    #[test]
    fn loads_run_below_the_frames_priority_and_so_do_the_threads_they_start() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("quad.obj"),
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n",
        )
        .unwrap();
        let scene = dir.path().join("scene.ron");
        std::fs::write(
            &scene,
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"quad.obj\")])",
        )
        .unwrap();
        let (loads, finished) = channel();
        let signals = spawn(
            &scene,
            Limits::default(),
            Overrides::default(),
            Arc::default(),
            loads,
            || {},
        );
        finished.recv().unwrap().result.unwrap();
        assert_eq!(
            niceness_of_threads_named("phong loader"),
            [LOAD_NICENESS as i64]
        );
        // Threads the loader thread starts, as the OBJ reader does, inherit its priority.
        let (tell, told) = channel();
        signals.send(Signal::Stop).unwrap();
        let thread = std::thread::spawn(move || {
            yield_to_frames();
            // SAFETY: getpriority reads its two integer arguments; 0 names the calling thread.
            let child = std::thread::spawn(|| unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) });
            tell.send(child.join().unwrap()).unwrap();
        });
        thread.join().unwrap();
        assert_eq!(told.recv().unwrap(), LOAD_NICENESS);
    }
}
