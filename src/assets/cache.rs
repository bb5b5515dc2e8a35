//! Parsed files kept by path and content hash, so a reload parses again only what changed.

use std::collections::{HashMap, HashSet};
use std::hash::Hash;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::mtl::MtlFile;
use super::obj::{ObjFile, ReadOptions};
use super::source::{self, FileKind, ReadError};
use super::{Limits, LoadProgress};
use crate::core::error::InputError;
use crate::core::texture::TextureImage;

/// Parsed files by path, each with a hash of the bytes it was parsed from: a reload parses
/// again only files whose content changed, and unchanged ones keep their identity (the same
/// `Arc`), which tells the renderer it has them already.
///
/// A cache belongs to one graphics device: its [`Limits`] decide which textures and meshes load.
#[derive(Default)]
pub struct AssetCache {
    pub(super) limits: Limits,
    /// By path and the reading of its groups, which decides the parts.
    pub(super) objs: HashMap<(PathBuf, ReadOptions), (u64, Arc<ObjFile>)>,
    pub(super) mtls: HashMap<PathBuf, (u64, Arc<MtlFile>)>,
    pub(super) textures: HashMap<PathBuf, (u64, Arc<TextureImage>)>,
    pub(super) last_files: Vec<PathBuf>,
    /// What the last load saw of each file it read: the hash of its bytes, or `None` where it
    /// could not be read.
    read_log: HashMap<PathBuf, Option<u64>>,
    /// Files answered from memory instead of the disk: for fuzzing and tests of whole loads.
    memory: HashMap<PathBuf, Vec<u8>>,
    /// Where loads through this cache tell how far they have got.
    pub(super) progress: Option<Arc<LoadProgress>>,
}

impl AssetCache {
    /// Starts a load: what the last one read is forgotten.
    pub(super) fn begin_load(&mut self, scene: &Path) {
        self.read_log.clear();
        self.last_files = vec![scene.to_path_buf()];
    }

    /// Reads a file for the current load, noting what it held.
    pub(super) fn read(
        &mut self,
        path: &Path,
        kind: FileKind,
    ) -> Result<(Vec<u8>, u64), ReadError> {
        let read = if self.memory.is_empty() || source::is_builtin(path) {
            source::read_bytes(path, kind)
        } else {
            self.memory
                .get(&source::normalize(path))
                .map(|bytes| source::without_bom(bytes.clone()))
                .ok_or(ReadError::NotFound)
        };
        let hash = read.as_ref().ok().map(|bytes| content_hash(bytes));
        self.read_log.insert(path.to_path_buf(), hash);
        read.map(|bytes| (bytes, hash.unwrap_or_default()))
    }

    /// Those of `files` that the last load read and that hold something else now (or have
    /// appeared or gone since): a load that raced an edit must be done again.
    pub fn changed_since_load<'a>(
        &self,
        files: impl IntoIterator<Item = &'a PathBuf>,
    ) -> Vec<PathBuf> {
        files
            .into_iter()
            .filter(|file| self.read_log.contains_key(*file) && !self.unchanged_since_load(file))
            .cloned()
            .collect()
    }

    /// Whether `file` holds what the last load read from it (it read it, and it is still there
    /// with the same bytes, or still missing): a change to it then needs no new load.
    pub fn unchanged_since_load(&self, file: &Path) -> bool {
        self.read_log.get(file).is_some_and(|seen| {
            let now = source::read_bytes(file, FileKind::Obj)
                .ok()
                .map(|bytes| content_hash(&bytes));
            now == *seen
        })
    }

    /// Forgets what was parsed from files not in `keep`, so a long session's edits do not pile
    /// up.
    pub fn keep_only(&mut self, keep: &HashSet<PathBuf>) {
        self.objs.retain(|(path, _), _| keep.contains(path));
        self.mtls.retain(|path, _| keep.contains(path));
        self.textures.retain(|path, _| keep.contains(path));
    }

    /// A cache whose loads read `files` (path, bytes) instead of the disk; other paths are
    /// missing. Built-in paths still answer from the built-in files.
    pub fn in_memory(limits: Limits, files: impl IntoIterator<Item = (PathBuf, Vec<u8>)>) -> Self {
        Self {
            limits,
            memory: files.into_iter().collect(),
            ..Self::default()
        }
    }

    /// An empty cache for a device with these limits.
    pub fn new(limits: Limits) -> Self {
        Self {
            limits,
            ..Self::default()
        }
    }

    /// Loads through this cache report how far they have got to `progress`.
    pub fn reporting_to(mut self, progress: Arc<LoadProgress>) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Every file the last load through this cache read or tried to read, the scene file
    /// first: also after a failed load, whose fixed files hot reload must then notice.
    pub fn last_files(&self) -> &[PathBuf] {
        &self.last_files
    }
}

fn content_hash(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// Looks `key` up in `cache`, parsing `bytes` (whose hash is `hash`) with `parse` when new or
/// changed.
pub(super) fn cached<K: Hash + Eq + Clone, T>(
    cache: &mut HashMap<K, (u64, Arc<T>)>,
    key: &K,
    (bytes, hash): (Vec<u8>, u64),
    parse: impl FnOnce(&[u8]) -> Result<T, InputError>,
) -> Result<Arc<T>, InputError> {
    if let Some((known, value)) = cache.get(key)
        && *known == hash
    {
        return Ok(value.clone());
    }
    let value = Arc::new(parse(&bytes)?);
    cache.insert(key.clone(), (hash, value.clone()));
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_keeps_only_what_the_current_files_use() {
        let dir = std::env::temp_dir().join(format!("phong-cache-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n";
        std::fs::write(dir.join("a.obj"), quad).unwrap();
        std::fs::write(dir.join("b.obj"), quad).unwrap();
        let scene = dir.join("scene.ron");
        let with = |obj: &str| {
            format!("Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: {obj:?})])")
        };
        let mut cache = AssetCache::default();
        std::fs::write(&scene, with("a.obj")).unwrap();
        crate::assets::load_scene_cached(&scene, &mut cache).unwrap();
        std::fs::write(&scene, with("b.obj")).unwrap();
        crate::assets::load_scene_cached(&scene, &mut cache).unwrap();
        assert_eq!(cache.objs.len(), 2, "both versions' models are cached");
        let current: HashSet<PathBuf> = cache.last_files().iter().cloned().collect();
        cache.keep_only(&current);
        let kept: Vec<&PathBuf> = cache.objs.keys().map(|(path, _)| path).collect();
        assert_eq!(kept, [&dir.join("b.obj")]);
        assert!(cache.unchanged_since_load(&dir.join("b.obj")));
        std::fs::write(dir.join("b.obj"), format!("{quad}f 1 3 2\n")).unwrap();
        assert!(!cache.unchanged_since_load(&dir.join("b.obj")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
