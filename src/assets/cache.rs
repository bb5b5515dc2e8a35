//! Parsed files kept by path and content hash, so a reload parses again only what changed.

use std::collections::{HashMap, HashSet};
use std::hash::Hash;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::mtl::MtlFile;
use super::obj::{self, ObjFile, ReadOptions};
use super::source::{self, FileKind, ReadError, Source};
use super::texture::ImageUse;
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
    /// By path and how a map reads it.
    pub(super) textures: HashMap<(PathBuf, ImageUse), (u64, Arc<TextureImage>)>,
    pub(super) last_files: Vec<PathBuf>,
    /// What the last load saw of each file it read: the hash of its bytes, or `None` where it
    /// could not be read.
    read_log: HashMap<PathBuf, Option<u64>>,
    /// Files answered from memory instead of the disk: for fuzzing and tests of whole loads.
    memory: HashMap<PathBuf, Vec<u8>>,
    /// Where loads through this cache tell how far they have got.
    pub(super) progress: Option<Arc<LoadProgress>>,
    /// Loads through this cache read every model unlit: see [`Self::drawing_nothing`].
    pub(super) unlit: bool,
}

impl AssetCache {
    /// Starts a load: what the last one read is forgotten.
    pub(super) fn begin_load(&mut self, scene: &Path) {
        self.read_log.clear();
        self.last_files = vec![scene.to_path_buf()];
    }

    /// Like [`Self::read`], and where `path` is not there, the one file beside it whose name
    /// differs only in case (as models made on Windows name their files): its bytes, and which
    /// file that was.
    pub(super) fn read_as_named(
        &mut self,
        path: &Path,
        kind: FileKind,
    ) -> Result<(Vec<u8>, u64, Option<std::path::PathBuf>), ReadError> {
        match self.read(path, kind) {
            Err(ReadError::NotFound) => match super::source::differing_in_case(path) {
                Some(other) => self
                    .read(&other, kind)
                    .map(|(bytes, hash)| (bytes, hash, Some(other))),
                None => Err(ReadError::NotFound),
            },
            read => read.map(|(bytes, hash)| (bytes, hash, None)),
        }
    }

    /// Reads a file for the current load, noting what it held.
    pub(super) fn read(
        &mut self,
        path: &Path,
        kind: FileKind,
    ) -> Result<(Vec<u8>, u64), ReadError> {
        let read = self.open(path, kind).and_then(Source::read_all);
        let hash = read.as_ref().ok().map(|bytes| content_hash(bytes));
        self.read_log.insert(path.to_path_buf(), hash);
        read.map(|bytes| (bytes, hash.unwrap_or_default()))
    }

    /// The OBJ at `path` read as `options` say, noting what the file held: what was parsed
    /// before when the file still holds the same bytes, else parsed again as it is read (see
    /// [`obj::read_obj`]), never held whole.
    pub(super) fn obj(
        &mut self,
        path: &Path,
        options: ReadOptions,
    ) -> Result<Arc<ObjFile>, ObjError> {
        let key = (path.to_path_buf(), options);
        let opened = self.open(path, FileKind::Obj);
        let mut source = match opened {
            Ok(source) => source,
            Err(e) => {
                self.read_log.insert(path.to_path_buf(), None);
                return Err(ObjError::Read(e));
            }
        };
        if let Some((known, parsed)) = self.objs.get(&key) {
            let hash = hash_of(&mut source);
            if hash.as_ref().is_ok_and(|hash| hash == known) {
                self.read_log.insert(path.to_path_buf(), Some(*known));
                return Ok(parsed.clone());
            }
            source = self.open(path, FileKind::Obj).map_err(ObjError::Read)?;
        }
        let size = source.len();
        let mut hashing = Hashing::new(source);
        let progress = self.progress.as_deref();
        let parsed = obj::read_obj(&mut hashing, size, path, options, progress);
        // A file that stops at a bad line is still read to its end: its hash must be the whole
        // file's, for `unchanged_since_load` to compare.
        let hash = hashing.finish();
        self.read_log
            .insert(path.to_path_buf(), hash.as_ref().ok().copied());
        let hash = hash.map_err(|e| ObjError::Read(ReadError::Io(e)))?;
        let parsed = Arc::new(parsed.map_err(ObjError::Parse)?);
        self.objs.insert(key, (hash, parsed.clone()));
        Ok(parsed)
    }

    /// `path` opened as a stream, from memory where this cache answers from memory.
    fn open(&self, path: &Path, kind: FileKind) -> Result<Source, ReadError> {
        if self.memory.is_empty() || source::is_builtin(path) {
            source::open(path, kind)
        } else {
            self.memory
                .get(&source::normalize(path))
                .map(|bytes| Source::from_bytes(bytes.clone()))
                .ok_or(ReadError::NotFound)
        }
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
            let now = source::open(file, FileKind::Obj)
                .ok()
                .and_then(|mut source| hash_of(&mut source).ok());
            now == *seen
        })
    }

    /// Forgets what was parsed from files not in `keep`, so a long session's edits do not pile
    /// up.
    pub fn keep_only(&mut self, keep: &HashSet<PathBuf>) {
        self.objs.retain(|(path, _), _| keep.contains(path));
        self.mtls.retain(|path, _| keep.contains(path));
        self.textures.retain(|(path, _), _| keep.contains(path));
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

    /// For a load nothing is drawn from (`check`, `inspect`, `init`): models are read unlit
    /// ([`ReadOptions::unlit`]) whatever normals the scene asks for. Parts, triangles, bounds,
    /// colours, the framing camera and warnings are the same either way; smoothing and welding
    /// were half of what a bare model's load cost (`phong check` of the bunny: 86–95 ms with
    /// them, 46–47 read flat; tobj's whole process loading it, 48–50), and a vertex for each
    /// corner made the framing fit a pass over six times the positions there are.
    pub fn drawing_nothing(limits: Limits) -> Self {
        Self {
            unlit: true,
            ..Self::new(limits)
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

/// Why an OBJ could not be had.
pub(super) enum ObjError {
    Read(ReadError),
    Parse(InputError),
}

fn content_hash(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// The [`content_hash`] of what `source` has left, read a block at a time.
fn hash_of(source: &mut Source) -> std::io::Result<u64> {
    Hashing::new(source).finish()
}

/// A reader that hashes what is read through it, as [`content_hash`] hashes bytes in memory.
struct Hashing<R> {
    source: R,
    hasher: xxhash_rust::xxh3::Xxh3,
}

impl<R: Read> Hashing<R> {
    fn new(source: R) -> Self {
        Self {
            source,
            hasher: xxhash_rust::xxh3::Xxh3::new(),
        }
    }

    /// Reads what is left and gives the hash of everything read.
    fn finish(mut self) -> std::io::Result<u64> {
        std::io::copy(&mut self, &mut std::io::sink())?;
        Ok(self.hasher.digest())
    }
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.source.read(buf)?;
        self.hasher.update(&buf[..n]);
        Ok(n)
    }
}

/// Looks `key` up in `cache`, parsing `bytes` (whose hash is `hash`) with `parse` when new or
/// changed.
pub(super) fn cached<K: Hash + Eq + Clone, T, E>(
    cache: &mut HashMap<K, (u64, Arc<T>)>,
    key: &K,
    (bytes, hash): (Vec<u8>, u64),
    parse: impl FnOnce(&[u8]) -> Result<T, E>,
) -> Result<Arc<T>, E> {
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
    fn a_stream_hashes_as_its_bytes_do() {
        // Scenes and textures are hashed whole, OBJs as they stream: a file must hash the same
        // both ways, or hot reload would see an edit that never happened.
        let bytes: Vec<u8> = (0..3_000_000u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        for len in [0, 1, 240, 4096, 1 << 20, bytes.len()] {
            let mut source = Source::from_bytes(bytes[..len].to_vec());
            assert_eq!(
                hash_of(&mut source).unwrap(),
                content_hash(&bytes[..len]),
                "{len} bytes"
            );
        }
    }

    #[test]
    fn a_file_that_stops_the_reading_early_is_still_known_unchanged() {
        // The bad line is in the first window of a file of many: the reading stops there, and
        // the hash must still be the whole file's, or every check would call it edited and
        // hot reload would load it again and again.
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("bad.obj");
        let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
        text.push_str(&"v 0.5 0.5 0.5\n".repeat(1_000_000));
        std::fs::write(&obj, &text).unwrap();
        let scene = dir.path().join("scene.ron");
        std::fs::write(
            &scene,
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"bad.obj\")])",
        )
        .unwrap();
        let mut cache = AssetCache::default();
        let problems = crate::assets::load_scene_cached(&scene, &mut cache).unwrap_err();
        assert!(problems.to_string().contains("bad.obj:4"), "{problems}");
        assert!(cache.unchanged_since_load(&obj));
        assert!(cache.changed_since_load(cache.last_files()).is_empty());
    }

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
